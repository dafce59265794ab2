//! Operators, casts and math built-ins with GPU semantics, each computed and rounded in f32.
//! The semantics table is in the module docs of `eval`; comments here give the spec reason.
//!
//! Every function returns `Err(message)` (never panics) for operand types it does not handle;
//! the caller adds the function and expression context.

use super::value::Value;
use naga::{BinaryOperator, MathFunction, RelationalFunction, ScalarKind, UnaryOperator};

type R<T> = Result<T, String>;

/// Applies `f` to each component of a scalar, vector or matrix.
fn map1(v: &Value, f: &mut dyn FnMut(&Value) -> R<Value>) -> R<Value> {
    match v {
        Value::Vector(cs) => Ok(Value::Vector(cs.iter().map(f).collect::<R<_>>()?)),
        Value::Matrix(cs) => Ok(Value::Matrix(
            cs.iter().map(|c| map1(c, f)).collect::<R<_>>()?,
        )),
        Value::Array(_) => Err("an array operand".to_string()),
        Value::Struct(_) => Err("a struct operand".to_string()),
        scalar => f(scalar),
    }
}

/// Component-wise over operands that are each a scalar or a vector of one common size
/// (scalars are broadcast, as naga's IR allows for `vector op scalar`).
fn map_n(args: &[&Value], f: &mut dyn FnMut(&[&Value]) -> R<Value>) -> R<Value> {
    let mut size = None;
    for a in args {
        match a {
            Value::Vector(cs) => match size {
                None => size = Some(cs.len()),
                Some(n) if n != cs.len() => {
                    return Err(format!("vectors of sizes {n} and {}", cs.len()))
                }
                _ => {}
            },
            Value::Struct(_) | Value::Array(_) | Value::Matrix(_) => {
                return Err(format!("a {} operand", a.describe()))
            }
            _ => {}
        }
    }
    let component = |a: &'_ Value, i: usize| -> Value {
        match a {
            Value::Vector(cs) => cs[i].clone(),
            s => s.clone(),
        }
    };
    match size {
        None => f(args),
        Some(n) => {
            let mut out = Vec::with_capacity(n);
            for i in 0..n {
                let comps: Vec<Value> = args.iter().map(|a| component(a, i)).collect();
                let refs: Vec<&Value> = comps.iter().collect();
                out.push(f(&refs)?);
            }
            Ok(Value::Vector(out))
        }
    }
}

fn f32_of(v: &Value) -> R<f32> {
    match v {
        Value::F32(x) => Ok(*x),
        other => Err(format!("expected f32, got {}", other.describe())),
    }
}

/// The f32 components of a float vector (or scalar).
fn f32s(v: &Value) -> R<Vec<f32>> {
    v.to_f32s()
        .ok_or_else(|| format!("expected an f32 vector, got {}", v.describe()))
}

fn bool_of(v: &Value) -> R<bool> {
    match v {
        Value::Bool(b) => Ok(*b),
        other => Err(format!("expected bool, got {}", other.describe())),
    }
}

/// Unary operators: negate (integers wrap: WGSL two's complement), logical and bitwise not.
pub(super) fn unary(op: UnaryOperator, v: &Value) -> R<Value> {
    map1(v, &mut |c| {
        Ok(match (op, c) {
            (UnaryOperator::Negate, Value::F32(x)) => Value::F32(-x),
            (UnaryOperator::Negate, Value::I32(x)) => Value::I32(x.wrapping_neg()),
            (UnaryOperator::LogicalNot, Value::Bool(b)) => Value::Bool(!b),
            (UnaryOperator::BitwiseNot, Value::I32(x)) => Value::I32(!x),
            (UnaryOperator::BitwiseNot, Value::U32(x)) => Value::U32(!x),
            (op, c) => return Err(format!("unary {op:?} on {}", c.describe())),
        })
    })
}

/// Binary operators, component-wise with scalar broadcast; for matrices the linear-algebra
/// products and component-wise sums.
pub(super) fn binary(op: BinaryOperator, a: &Value, b: &Value) -> R<Value> {
    if matches!(a, Value::Matrix(_)) || matches!(b, Value::Matrix(_)) {
        return matrix_binary(op, a, b);
    }
    map_n(&[a, b], &mut |xs| binary_scalar(op, xs[0], xs[1]))
}

/// `matrix +- matrix`, `matrix * scalar`, `matrix * vector`, `vector * matrix`,
/// `matrix * matrix`. Sums run left to right over the shared dimension, each step rounded.
fn matrix_binary(op: BinaryOperator, a: &Value, b: &Value) -> R<Value> {
    use BinaryOperator as B;
    let columns = |m: &[Value]| m.iter().map(f32s).collect::<R<Vec<Vec<f32>>>>();
    match (op, a, b) {
        (B::Add | B::Subtract, Value::Matrix(x), Value::Matrix(y)) if x.len() == y.len() => {
            let sum = x.iter().zip(y).map(|(c, d)| binary(op, c, d));
            Ok(Value::Matrix(sum.collect::<R<_>>()?))
        }
        (B::Multiply, Value::Matrix(m), Value::F32(_)) => Ok(Value::Matrix(
            m.iter().map(|c| binary(op, c, b)).collect::<R<_>>()?,
        )),
        (B::Multiply, Value::F32(_), Value::Matrix(m)) => Ok(Value::Matrix(
            m.iter().map(|c| binary(op, a, c)).collect::<R<_>>()?,
        )),
        (B::Multiply, Value::Matrix(m), Value::Vector(_)) => {
            Ok(Value::vec_f32(&mat_vec(&columns(m)?, &f32s(b)?)?))
        }
        (B::Multiply, Value::Vector(_), Value::Matrix(m)) => {
            let v = f32s(a)?;
            let mut out = Vec::with_capacity(m.len());
            for c in columns(m)? {
                same_len(&v, &c)?;
                out.push(fdot(&v, &c));
            }
            Ok(Value::vec_f32(&out))
        }
        (B::Multiply, Value::Matrix(x), Value::Matrix(y)) => {
            let left = columns(x)?;
            let mut out = Vec::with_capacity(y.len());
            for c in columns(y)? {
                out.push(Value::vec_f32(&mat_vec(&left, &c)?));
            }
            Ok(Value::Matrix(out))
        }
        _ => Err(format!("{op:?} on {} and {}", a.describe(), b.describe())),
    }
}

/// `M * v` for M given by columns: `col0 * v0 + col1 * v1 + ...`, left to right.
fn mat_vec(cols: &[Vec<f32>], v: &[f32]) -> R<Vec<f32>> {
    let rows = cols.first().map_or(0, Vec::len);
    if cols.len() != v.len() || rows == 0 || cols.iter().any(|c| c.len() != rows) {
        return Err(format!(
            "a {}-column matrix times a vec{}",
            cols.len(),
            v.len()
        ));
    }
    Ok((0..rows)
        .map(|r| {
            let mut s = cols[0][r] * v[0];
            for k in 1..cols.len() {
                s += cols[k][r] * v[k];
            }
            s
        })
        .collect())
}

/// Determinant of a square matrix given by columns, by cofactor expansion along the first
/// row, terms summed left to right.
fn determinant(cols: &[Vec<f32>]) -> f32 {
    let n = cols.len();
    if n == 1 {
        return cols[0][0];
    }
    let mut det = 0.0f32;
    for j in 0..n {
        // The minor without column j and row 0.
        let minor: Vec<Vec<f32>> = (0..n)
            .filter(|&k| k != j)
            .map(|k| cols[k][1..].to_vec())
            .collect();
        let term = cols[j][0] * determinant(&minor);
        det = match j {
            0 => term,
            _ if j % 2 == 1 => det - term,
            _ => det + term,
        };
    }
    det
}

fn binary_scalar(op: BinaryOperator, a: &Value, b: &Value) -> R<Value> {
    use BinaryOperator as B;
    use Value::{Bool, F32, I32, U32};
    let bad = || format!("{op:?} on {} and {}", a.describe(), b.describe());
    Ok(match (a, b) {
        (F32(x), F32(y)) => {
            let (x, y) = (*x, *y);
            match op {
                B::Add => F32(x + y),
                B::Subtract => F32(x - y),
                B::Multiply => F32(x * y),
                B::Divide => F32(x / y),
                // WGSL: e1 % e2 = e1 - e2 * trunc(e1 / e2), each step rounded (not Rust's
                // exact fmod).
                B::Modulo => F32(x - y * (x / y).trunc()),
                B::Equal => Bool(x == y),
                B::NotEqual => Bool(x != y),
                B::Less => Bool(x < y),
                B::LessEqual => Bool(x <= y),
                B::Greater => Bool(x > y),
                B::GreaterEqual => Bool(x >= y),
                _ => return Err(bad()),
            }
        }
        (I32(x), I32(y)) => {
            let (x, y) = (*x, *y);
            match op {
                B::Add => I32(x.wrapping_add(y)),
                B::Subtract => I32(x.wrapping_sub(y)),
                B::Multiply => I32(x.wrapping_mul(y)),
                // WGSL: division by zero and MIN / -1 give the dividend; remainder gives 0.
                B::Divide => I32(x.checked_div(y).unwrap_or(x)),
                B::Modulo => I32(x.checked_rem(y).unwrap_or(0)),
                B::And => I32(x & y),
                B::InclusiveOr => I32(x | y),
                B::ExclusiveOr => I32(x ^ y),
                B::ShiftLeft => I32(x.wrapping_shl(y as u32)),
                B::ShiftRight => I32(x.wrapping_shr(y as u32)),
                _ => compare(op, &x, &y).ok_or_else(bad)?,
            }
        }
        (U32(x), U32(y)) => {
            let (x, y) = (*x, *y);
            match op {
                B::Add => U32(x.wrapping_add(y)),
                B::Subtract => U32(x.wrapping_sub(y)),
                B::Multiply => U32(x.wrapping_mul(y)),
                B::Divide => U32(x.checked_div(y).unwrap_or(x)),
                B::Modulo => U32(x.checked_rem(y).unwrap_or(0)),
                B::And => U32(x & y),
                B::InclusiveOr => U32(x | y),
                B::ExclusiveOr => U32(x ^ y),
                // WGSL: a runtime shift amount is taken modulo the bit width.
                B::ShiftLeft => U32(x.wrapping_shl(y)),
                B::ShiftRight => U32(x.wrapping_shr(y)),
                _ => compare(op, &x, &y).ok_or_else(bad)?,
            }
        }
        (I32(x), U32(y)) => match op {
            B::ShiftLeft => I32(x.wrapping_shl(*y)),
            // Arithmetic shift for signed values.
            B::ShiftRight => I32(x.wrapping_shr(*y)),
            _ => return Err(bad()),
        },
        (U32(x), I32(y)) => match op {
            B::ShiftLeft => U32(x.wrapping_shl(*y as u32)),
            B::ShiftRight => U32(x.wrapping_shr(*y as u32)),
            _ => return Err(bad()),
        },
        (Bool(x), Bool(y)) => {
            let (x, y) = (*x, *y);
            Bool(match op {
                B::Equal => x == y,
                B::NotEqual => x != y,
                B::LogicalAnd | B::And => x && y,
                B::LogicalOr | B::InclusiveOr => x || y,
                B::ExclusiveOr => x ^ y,
                _ => return Err(bad()),
            })
        }
        _ => return Err(bad()),
    })
}

fn compare<T: PartialOrd>(op: BinaryOperator, x: &T, y: &T) -> Option<Value> {
    use BinaryOperator as B;
    Some(Value::Bool(match op {
        B::Equal => x == y,
        B::NotEqual => x != y,
        B::Less => x < y,
        B::LessEqual => x <= y,
        B::Greater => x > y,
        B::GreaterEqual => x >= y,
        _ => return None,
    }))
}

/// `select(reject, accept, condition)`: a scalar condition picks whole values, a vector
/// condition picks per component.
pub(super) fn select(condition: &Value, accept: &Value, reject: &Value) -> R<Value> {
    match condition {
        Value::Bool(c) => Ok(if *c { accept } else { reject }.clone()),
        Value::Vector(_) => map_n(&[condition, accept, reject], &mut |xs| {
            Ok(if bool_of(xs[0])? { xs[1] } else { xs[2] }.clone())
        }),
        other => Err(format!("select condition {}", other.describe())),
    }
}

/// `all`, `any` (bool vectors or scalars), `isNan`, `isInf` (component-wise).
pub(super) fn relational(fun: RelationalFunction, v: &Value) -> R<Value> {
    let bools = |v: &Value| -> R<Vec<bool>> {
        match v {
            Value::Vector(cs) => cs.iter().map(bool_of).collect(),
            s => Ok(vec![bool_of(s)?]),
        }
    };
    match fun {
        RelationalFunction::All => Ok(Value::Bool(bools(v)?.iter().all(|&b| b))),
        RelationalFunction::Any => Ok(Value::Bool(bools(v)?.iter().any(|&b| b))),
        RelationalFunction::IsNan => map1(v, &mut |c| Ok(Value::Bool(f32_of(c)?.is_nan()))),
        RelationalFunction::IsInf => map1(v, &mut |c| Ok(Value::Bool(f32_of(c)?.is_infinite()))),
    }
}

/// Value conversion (`As`) of each component to `kind`.
pub(super) fn convert(v: &Value, kind: ScalarKind, width: u8) -> R<Value> {
    map1(v, &mut |c| convert_scalar(c, kind, width))
}

fn convert_scalar(c: &Value, kind: ScalarKind, width: u8) -> R<Value> {
    use Value::{Bool, F32, I32, U32};
    Ok(match (kind, width) {
        (ScalarKind::Float, 4) => F32(match c {
            F32(x) => *x,
            I32(x) => *x as f32,
            U32(x) => *x as f32,
            Bool(b) => f32::from(u8::from(*b)),
            other => return Err(format!("conversion of {} to f32", other.describe())),
        }),
        // f32 -> int: round toward zero, saturating at the type's range; NaN -> 0 (WGSL leaves
        // NaN indeterminate; this is Rust's `as`).
        (ScalarKind::Sint, 4) => I32(match c {
            F32(x) => *x as i32,
            I32(x) => *x,
            // WGSL i32(u32) reinterprets the bits.
            U32(x) => *x as i32,
            Bool(b) => i32::from(*b),
            other => return Err(format!("conversion of {} to i32", other.describe())),
        }),
        (ScalarKind::Uint, 4) => U32(match c {
            F32(x) => *x as u32,
            I32(x) => *x as u32,
            U32(x) => *x,
            Bool(b) => u32::from(*b),
            other => return Err(format!("conversion of {} to u32", other.describe())),
        }),
        (ScalarKind::Bool, _) => Bool(match c {
            F32(x) => *x != 0.0,
            I32(x) => *x != 0,
            U32(x) => *x != 0,
            Bool(b) => *b,
            other => return Err(format!("conversion of {} to bool", other.describe())),
        }),
        _ => return Err(format!("conversion to a {width}-byte {kind:?}")),
    })
}

/// Bit reinterpretation between 32-bit scalars (component-wise).
pub(super) fn bitcast(v: &Value, kind: ScalarKind) -> R<Value> {
    map1(v, &mut |c| {
        let bits = match c {
            Value::F32(x) => x.to_bits(),
            Value::I32(x) => *x as u32,
            Value::U32(x) => *x,
            other => return Err(format!("bitcast of {}", other.describe())),
        };
        Ok(match kind {
            ScalarKind::Float => Value::F32(f32::from_bits(bits)),
            ScalarKind::Sint => Value::I32(bits as i32),
            ScalarKind::Uint => Value::U32(bits),
            other => return Err(format!("bitcast to {other:?}")),
        })
    })
}

/// Number of arguments of the math built-ins this evaluator implements; `None` = unsupported.
/// `Outer` (GLSL `outerProduct`) is left out on purpose: naga 31 types its result with columns
/// and rows swapped relative to GLSL, so any answer would be a guess.
pub(super) fn math_arity(fun: MathFunction) -> Option<usize> {
    use MathFunction as M;
    Some(match fun {
        M::Abs
        | M::Saturate
        | M::Cos
        | M::Cosh
        | M::Sin
        | M::Sinh
        | M::Tan
        | M::Tanh
        | M::Acos
        | M::Asin
        | M::Atan
        | M::Asinh
        | M::Acosh
        | M::Atanh
        | M::Radians
        | M::Degrees
        | M::Ceil
        | M::Floor
        | M::Round
        | M::Fract
        | M::Trunc
        | M::Exp
        | M::Exp2
        | M::Log
        | M::Log2
        | M::Length
        | M::Normalize
        | M::Sign
        | M::Sqrt
        | M::InverseSqrt
        | M::Transpose
        | M::Determinant => 1,
        M::Min
        | M::Max
        | M::Atan2
        | M::Pow
        | M::Dot
        | M::Cross
        | M::Distance
        | M::Reflect
        | M::Step => 2,
        M::Clamp | M::FaceForward | M::Refract | M::Fma | M::Mix | M::SmoothStep => 3,
        _ => return None,
    })
}

/// `pow` as GLSL/WGSL define its precision: `exp2(y * log2(x))`, so a negative base gives NaN
/// (as llvmpipe/lavapipe do; Rust's `powf(-2, 2)` would give 4), `pow(0, y<0)` = inf and
/// `pow(0, 0)` = NaN.
pub fn gpu_pow(x: f32, y: f32) -> f32 {
    (y * x.log2()).exp2()
}

/// `min`: IEEE 754 minimumNumber: a NaN operand yields the other one, and -0 < +0. Written
/// out because Rust's `f32::min` leaves the zero sign unspecified (it differs between inlined
/// and out-of-line code), and results must be deterministic to compare bit for bit.
pub fn gpu_min(x: f32, y: f32) -> f32 {
    if x.is_nan() {
        y
    } else if y.is_nan() || x < y {
        x
    } else if y < x {
        y
    } else if x.is_sign_negative() {
        x
    } else {
        y
    }
}

/// `max`: IEEE 754 maximumNumber: a NaN operand yields the other one, and +0 > -0.
pub fn gpu_max(x: f32, y: f32) -> f32 {
    if x.is_nan() {
        y
    } else if y.is_nan() || x > y {
        x
    } else if y > x {
        y
    } else if x.is_sign_positive() {
        x
    } else {
        y
    }
}

/// `clamp` as WGSL defines it for every lo, hi: `min(max(x, lo), hi)` (hi when lo > hi).
pub fn gpu_clamp(x: f32, lo: f32, hi: f32) -> f32 {
    gpu_min(gpu_max(x, lo), hi)
}

/// `sign`: 1 above 0, -1 below, +0 otherwise (for -0 and NaN too, as lavapipe and llvmpipe
/// give; Rust's `signum` gives 1 for +0 and NaN for NaN).
fn fsign(x: f32) -> f32 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `smoothstep(lo, hi, x)` as WGSL/GLSL define it, without special-casing lo >= hi.
pub fn gpu_smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = gpu_clamp((x - lo) / (hi - lo), 0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// `dot` as a left-to-right sum of rounded products (no fusing); 0 for empty operands.
fn fdot(a: &[f32], b: &[f32]) -> f32 {
    let mut products = a.iter().zip(b).map(|(x, y)| x * y);
    let first = products.next().unwrap_or(0.0);
    products.fold(first, |s, p| s + p)
}

fn same_len(a: &[f32], b: &[f32]) -> R<()> {
    if a.len() == b.len() && !a.is_empty() {
        Ok(())
    } else {
        Err(format!("vectors of sizes {} and {}", a.len(), b.len()))
    }
}

/// Evaluates a supported math built-in (see [`math_arity`]) on evaluated arguments.
pub(super) fn math(fun: MathFunction, args: &[&Value]) -> R<Value> {
    use MathFunction as M;
    let Some(arity) = math_arity(fun) else {
        return Err(format!("built-in {fun:?}"));
    };
    if args.len() != arity {
        return Err(format!(
            "built-in {fun:?} with {} argument(s), expected {arity}",
            args.len()
        ));
    }
    let f1 = |g: fn(f32) -> f32| map1(args[0], &mut |c| Ok(Value::F32(g(f32_of(c)?))));
    let f2 = |g: fn(f32, f32) -> f32| {
        map_n(args, &mut |c| {
            Ok(Value::F32(g(f32_of(c[0])?, f32_of(c[1])?)))
        })
    };
    let f3 = |g: fn(f32, f32, f32) -> f32| {
        map_n(args, &mut |c| {
            Ok(Value::F32(g(f32_of(c[0])?, f32_of(c[1])?, f32_of(c[2])?)))
        })
    };
    match fun {
        M::Abs => map1(args[0], &mut |c| {
            Ok(match c {
                Value::F32(x) => Value::F32(x.abs()),
                // WGSL: abs(i32::MIN) is i32::MIN (two's complement wrap).
                Value::I32(x) => Value::I32(x.wrapping_abs()),
                Value::U32(x) => Value::U32(*x),
                other => return Err(format!("abs of {}", other.describe())),
            })
        }),
        M::Min | M::Max => map_n(args, &mut |c| {
            let min = fun == M::Min;
            Ok(match (c[0], c[1]) {
                (Value::F32(x), Value::F32(y)) => Value::F32(if min {
                    gpu_min(*x, *y)
                } else {
                    gpu_max(*x, *y)
                }),
                (Value::I32(x), Value::I32(y)) => {
                    Value::I32(if min { *x.min(y) } else { *x.max(y) })
                }
                (Value::U32(x), Value::U32(y)) => {
                    Value::U32(if min { *x.min(y) } else { *x.max(y) })
                }
                (a, b) => return Err(format!("{fun:?} of {} and {}", a.describe(), b.describe())),
            })
        }),
        M::Clamp => map_n(args, &mut |c| {
            Ok(match (c[0], c[1], c[2]) {
                (Value::F32(x), Value::F32(lo), Value::F32(hi)) => {
                    Value::F32(gpu_clamp(*x, *lo, *hi))
                }
                // Same min(max()) definition for integers.
                (Value::I32(x), Value::I32(lo), Value::I32(hi)) => {
                    Value::I32((*x).max(*lo).min(*hi))
                }
                (Value::U32(x), Value::U32(lo), Value::U32(hi)) => {
                    Value::U32((*x).max(*lo).min(*hi))
                }
                (a, _, _) => return Err(format!("clamp of {}", a.describe())),
            })
        }),
        M::Saturate => f1(|x| gpu_clamp(x, 0.0, 1.0)),
        M::Cos => f1(f32::cos),
        M::Cosh => f1(f32::cosh),
        M::Sin => f1(f32::sin),
        M::Sinh => f1(f32::sinh),
        M::Tan => f1(f32::tan),
        M::Tanh => f1(f32::tanh),
        M::Acos => f1(f32::acos),
        M::Asin => f1(f32::asin),
        M::Atan => f1(f32::atan),
        M::Asinh => f1(f32::asinh),
        M::Acosh => f1(f32::acosh),
        M::Atanh => f1(f32::atanh),
        // naga's Atan2 is atan2(y, x) with y first.
        M::Atan2 => f2(f32::atan2),
        M::Radians => f1(f32::to_radians),
        M::Degrees => f1(f32::to_degrees),
        M::Ceil => f1(f32::ceil),
        M::Floor => f1(f32::floor),
        // WGSL round: ties to even (GLSL lets ties go either way).
        M::Round => f1(f32::round_ties_even),
        // WGSL/GLSL: fract(x) = x - floor(x), rounded once (can be 1.0 for tiny negative x).
        M::Fract => f1(|x| x - x.floor()),
        M::Trunc => f1(f32::trunc),
        M::Exp => f1(f32::exp),
        M::Exp2 => f1(f32::exp2),
        M::Log => f1(f32::ln),
        M::Log2 => f1(f32::log2),
        M::Pow => f2(gpu_pow),
        M::Sqrt => f1(f32::sqrt),
        // 1 / sqrt(x), two roundings: inf at 0, NaN below 0.
        M::InverseSqrt => f1(|x| 1.0 / x.sqrt()),
        M::Sign => map1(args[0], &mut |c| {
            Ok(match c {
                Value::F32(x) => Value::F32(fsign(*x)),
                Value::I32(x) => Value::I32(x.signum()),
                other => return Err(format!("sign of {}", other.describe())),
            })
        }),
        // a * b + c with two roundings: lavapipe and llvmpipe do not fuse (measured); the specs
        // allow either.
        M::Fma => f3(|a, b, c| a * b + c),
        // GLSL: mix(x, y, a) = x * (1 - a) + y * a; a may be a scalar with vector x, y.
        M::Mix => f3(|x, y, a| x * (1.0 - a) + y * a),
        // WGSL: step(edge, x) = 1 if edge <= x else 0 (naga: arg = edge, arg1 = x).
        M::Step => f2(|edge, x| if edge <= x { 1.0 } else { 0.0 }),
        M::SmoothStep => f3(gpu_smoothstep),
        other => geometric(other, args),
    }
}

/// The vector and matrix built-ins of [`math`] (dot .. determinant), on checked arguments.
fn geometric(fun: MathFunction, args: &[&Value]) -> R<Value> {
    use MathFunction as M;
    match fun {
        M::Dot => match (args[0], args[1]) {
            (Value::Vector(a), Value::Vector(b)) if a.len() == b.len() => {
                match (a.first(), b.first()) {
                    (Some(Value::I32(_)), _) | (Some(Value::U32(_)), _) => {
                        let mut s = Value::I32(0);
                        if let Some(Value::U32(_)) = a.first() {
                            s = Value::U32(0);
                        }
                        for (x, y) in a.iter().zip(b) {
                            let p = binary_scalar(BinaryOperator::Multiply, x, y)?;
                            s = binary_scalar(BinaryOperator::Add, &s, &p)?;
                        }
                        Ok(s)
                    }
                    _ => {
                        let (a, b) = (f32s(args[0])?, f32s(args[1])?);
                        Ok(Value::F32(fdot(&a, &b)))
                    }
                }
            }
            (a, b) => Err(format!("dot of {} and {}", a.describe(), b.describe())),
        },
        M::Cross => {
            let (a, b) = (f32s(args[0])?, f32s(args[1])?);
            if a.len() != 3 || b.len() != 3 {
                return Err("cross of non-vec3 operands".to_string());
            }
            Ok(Value::vec_f32(&[
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]))
        }
        M::Length => match args[0] {
            Value::F32(x) => Ok(Value::F32(x.abs())),
            v => {
                let a = f32s(v)?;
                Ok(Value::F32(fdot(&a, &a).sqrt()))
            }
        },
        M::Distance => {
            let (a, b) = (f32s(args[0])?, f32s(args[1])?);
            same_len(&a, &b)?;
            if a.len() == 1 {
                return Ok(Value::F32((a[0] - b[0]).abs()));
            }
            let d: Vec<f32> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
            Ok(Value::F32(fdot(&d, &d).sqrt()))
        }
        // normalize(v) = v / length(v): the zero vector gives 0/0 = NaN, as on GPUs.
        M::Normalize => match args[0] {
            Value::F32(x) => Ok(Value::F32(x / x.abs())),
            v => {
                let a = f32s(v)?;
                let len = fdot(&a, &a).sqrt();
                Ok(Value::vec_f32(
                    &a.iter().map(|x| x / len).collect::<Vec<_>>(),
                ))
            }
        },
        // faceForward(N, I, Nref) = dot(Nref, I) < 0 ? N : -N.
        M::FaceForward => {
            let (n, i, nref) = (f32s(args[0])?, f32s(args[1])?, f32s(args[2])?);
            same_len(&n, &i)?;
            same_len(&n, &nref)?;
            let keep = fdot(&nref, &i) < 0.0;
            let out: Vec<f32> = n.iter().map(|x| if keep { *x } else { -x }).collect();
            Ok(Value::vec_f32(&out))
        }
        // reflect(I, N) = I - 2 * dot(N, I) * N.
        M::Reflect => {
            let (i, n) = (f32s(args[0])?, f32s(args[1])?);
            same_len(&i, &n)?;
            let d = fdot(&n, &i);
            let out: Vec<f32> = i.iter().zip(&n).map(|(x, m)| x - 2.0 * d * m).collect();
            Ok(Value::vec_f32(&out))
        }
        // refract(I, N, eta): k = 1 - eta^2 (1 - dot(N, I)^2); 0 if k < 0, else
        // eta I - (eta dot(N, I) + sqrt(k)) N.
        M::Refract => {
            let (i, n) = (f32s(args[0])?, f32s(args[1])?);
            same_len(&i, &n)?;
            let eta = f32_of(args[2])?;
            let d = fdot(&n, &i);
            let k = 1.0 - eta * eta * (1.0 - d * d);
            let out: Vec<f32> = if k < 0.0 {
                vec![0.0; i.len()]
            } else {
                let s = eta * d + k.sqrt();
                i.iter().zip(&n).map(|(x, m)| eta * x - s * m).collect()
            };
            Ok(Value::vec_f32(&out))
        }
        M::Transpose => match args[0] {
            Value::Matrix(m) => {
                let cols = m.iter().map(f32s).collect::<R<Vec<Vec<f32>>>>()?;
                let rows = cols.first().map_or(0, Vec::len);
                Ok(Value::Matrix(
                    (0..rows)
                        .map(|r| Value::vec_f32(&cols.iter().map(|c| c[r]).collect::<Vec<_>>()))
                        .collect(),
                ))
            }
            other => Err(format!("transpose of {}", other.describe())),
        },
        M::Determinant => match args[0] {
            Value::Matrix(m) => {
                let cols = m.iter().map(f32s).collect::<R<Vec<Vec<f32>>>>()?;
                if cols.is_empty() || cols.iter().any(|c| c.len() != cols.len()) {
                    return Err(format!("determinant of {}", args[0].describe()));
                }
                Ok(Value::F32(determinant(&cols)))
            }
            other => Err(format!("determinant of {}", other.describe())),
        },
        _ => Err(format!("built-in {fun:?}")),
    }
}
