//! Values the evaluator computes with, and how they match naga types.

use naga::{Handle, Module, ScalarKind, TypeInner};
use std::fmt;

/// A shader value: a 32-bit scalar, a vector of scalars, an f32 matrix, a fixed-size array or
/// a struct. 16/64-bit types and runtime-sized arrays are not supported.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    F32(f32),
    I32(i32),
    U32(u32),
    Bool(bool),
    /// 2 to 4 scalars of one type.
    Vector(Vec<Value>),
    /// 2 to 4 columns, each a `Vector` of f32 (column-major, as in WGSL and GLSL).
    Matrix(Vec<Value>),
    /// Elements of a fixed-size array.
    Array(Vec<Value>),
    /// Struct members in declaration order.
    Struct(Vec<Value>),
}

impl Value {
    /// A `Value::Vector` of f32 components.
    pub fn vec_f32(components: &[f32]) -> Value {
        Value::Vector(components.iter().map(|&x| Value::F32(x)).collect())
    }

    /// The f32 inside a `Value::F32`.
    pub fn as_f32(&self) -> Option<f32> {
        match self {
            Value::F32(x) => Some(*x),
            _ => None,
        }
    }

    /// The f32 components of an f32, a vector of f32, a matrix (column by column) or an array
    /// of those, in memory order; `None` for anything holding a non-f32.
    pub fn to_f32s(&self) -> Option<Vec<f32>> {
        match self {
            Value::F32(x) => Some(vec![*x]),
            Value::Vector(cs) => cs.iter().map(Value::as_f32).collect(),
            Value::Matrix(cs) | Value::Array(cs) => {
                let mut out = Vec::new();
                for c in cs {
                    out.extend(c.to_f32s()?);
                }
                Some(out)
            }
            _ => None,
        }
    }

    /// Bit-for-bit equality (NaN equals NaN of the same bits; 0.0 differs from -0.0).
    pub fn bits_eq(&self, other: &Value) -> bool {
        match (self, other) {
            (Value::F32(a), Value::F32(b)) => a.to_bits() == b.to_bits(),
            (Value::Vector(a), Value::Vector(b))
            | (Value::Matrix(a), Value::Matrix(b))
            | (Value::Array(a), Value::Array(b))
            | (Value::Struct(a), Value::Struct(b)) => {
                a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.bits_eq(y))
            }
            _ => self == other,
        }
    }

    /// A short type-and-value description for error messages, e.g. `i32 3`, `vec3<f32>`.
    pub fn describe(&self) -> String {
        match self {
            Value::F32(x) => format!("f32 {x}"),
            Value::I32(x) => format!("i32 {x}"),
            Value::U32(x) => format!("u32 {x}"),
            Value::Bool(x) => format!("bool {x}"),
            Value::Vector(cs) => match cs.first() {
                Some(c) => format!("vec{}<{}>", cs.len(), c.scalar_name()),
                None => "empty vector".to_string(),
            },
            Value::Matrix(cs) => match cs.first() {
                Some(Value::Vector(rows)) => format!("mat{}x{}<f32>", cs.len(), rows.len()),
                _ => "malformed matrix".to_string(),
            },
            Value::Array(xs) => match xs.first() {
                Some(x) => format!("array<{}, {}>", x.describe_type(), xs.len()),
                None => "empty array".to_string(),
            },
            Value::Struct(ms) => format!("struct with {} member(s)", ms.len()),
        }
    }

    /// The type part of [`Value::describe`]: `f32`, `vec3<f32>`, ...
    fn describe_type(&self) -> String {
        match self {
            Value::F32(_) | Value::I32(_) | Value::U32(_) | Value::Bool(_) => {
                self.scalar_name().to_string()
            }
            other => other.describe(),
        }
    }

    fn scalar_name(&self) -> &'static str {
        match self {
            Value::F32(_) => "f32",
            Value::I32(_) => "i32",
            Value::U32(_) => "u32",
            Value::Bool(_) => "bool",
            Value::Vector(_) => "vector",
            Value::Matrix(_) => "matrix",
            Value::Array(_) => "array",
            Value::Struct(_) => "struct",
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::F32(x) => write!(f, "{x}"),
            Value::I32(x) => write!(f, "{x}i"),
            Value::U32(x) => write!(f, "{x}u"),
            Value::Bool(x) => write!(f, "{x}"),
            Value::Vector(cs) | Value::Matrix(cs) | Value::Array(cs) | Value::Struct(cs) => {
                let (open, close) = match self {
                    Value::Vector(_) => ("vec(", ")"),
                    Value::Matrix(_) => ("mat(", ")"),
                    Value::Array(_) => ("[", "]"),
                    _ => ("{", "}"),
                };
                f.write_str(open)?;
                for (i, c) in cs.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{c}")?;
                }
                f.write_str(close)
            }
        }
    }
}

/// Whether `v` has the naga scalar type `scalar` (32-bit, or bool).
pub(super) fn matches_scalar(scalar: naga::Scalar, v: &Value) -> bool {
    matches!(
        (scalar.kind, scalar.width, v),
        (ScalarKind::Float, 4, Value::F32(_))
            | (ScalarKind::Sint, 4, Value::I32(_))
            | (ScalarKind::Uint, 4, Value::U32(_))
            | (ScalarKind::Bool, _, Value::Bool(_))
    )
}

/// Whether `v` is a value of naga type `ty` (structurally).
pub(super) fn matches_type(module: &Module, ty: Handle<naga::Type>, v: &Value) -> bool {
    matches_inner(module, &module.types[ty].inner, v)
}

pub(super) fn matches_inner(module: &Module, inner: &TypeInner, v: &Value) -> bool {
    match (inner, v) {
        (TypeInner::Scalar(s), _) => matches_scalar(*s, v),
        (TypeInner::Vector { size, scalar }, Value::Vector(cs)) => {
            cs.len() == *size as usize && cs.iter().all(|c| matches_scalar(*scalar, c))
        }
        (
            TypeInner::Matrix {
                columns,
                rows,
                scalar,
            },
            Value::Matrix(cs),
        ) => {
            cs.len() == *columns as usize
                && cs.iter().all(|c| {
                    matches_inner(
                        module,
                        &TypeInner::Vector {
                            size: *rows,
                            scalar: *scalar,
                        },
                        c,
                    )
                })
        }
        (TypeInner::Array { base, size, .. }, Value::Array(xs)) => {
            array_len(*size) == Some(xs.len()) && xs.iter().all(|x| matches_type(module, *base, x))
        }
        (TypeInner::Struct { members, .. }, Value::Struct(ms)) => {
            members.len() == ms.len()
                && members
                    .iter()
                    .zip(ms)
                    .all(|(m, v)| matches_type(module, m.ty, v))
        }
        _ => false,
    }
}

/// WGSL-style name of a naga type, for messages: `f32`, `vec3<f32>`, `struct Params`.
pub(super) fn type_name(module: &Module, ty: Handle<naga::Type>) -> String {
    let t = &module.types[ty];
    match (&t.inner, &t.name) {
        (TypeInner::Struct { .. }, Some(name)) => format!("struct {name}"),
        (inner, _) => inner_name(module, inner),
    }
}

pub(super) fn inner_name(module: &Module, inner: &TypeInner) -> String {
    match inner {
        TypeInner::Scalar(s) => scalar_type_name(*s),
        TypeInner::Vector { size, scalar } => {
            format!("vec{}<{}>", *size as u8, scalar_type_name(*scalar))
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } => format!(
            "mat{}x{}<{}>",
            *columns as u8,
            *rows as u8,
            scalar_type_name(*scalar)
        ),
        TypeInner::Struct { .. } => "struct".to_string(),
        TypeInner::Array { base, size, .. } => match array_len(*size) {
            Some(n) => format!("array<{}, {n}>", type_name(module, *base)),
            None => format!(
                "array<{}> (runtime- or override-sized)",
                type_name(module, *base)
            ),
        },
        TypeInner::Pointer { base, .. } => format!("ptr<{}>", type_name(module, *base)),
        TypeInner::ValuePointer { scalar, .. } => format!("ptr<{}>", scalar_type_name(*scalar)),
        TypeInner::Atomic(s) => format!("atomic<{}>", scalar_type_name(*s)),
        TypeInner::Image { .. } => "texture".to_string(),
        TypeInner::Sampler { .. } => "sampler".to_string(),
        other => format!("{other:?}"),
    }
}

pub(super) fn scalar_type_name(s: naga::Scalar) -> String {
    match (s.kind, s.width) {
        (ScalarKind::Float, w) => format!("f{}", w as u32 * 8),
        (ScalarKind::Sint, w) => format!("i{}", w as u32 * 8),
        (ScalarKind::Uint, w) => format!("u{}", w as u32 * 8),
        (ScalarKind::Bool, _) => "bool".to_string(),
        (ScalarKind::AbstractInt, _) => "abstract-int".to_string(),
        (ScalarKind::AbstractFloat, _) => "abstract-float".to_string(),
    }
}

/// Largest fixed-size array the evaluator materialises (shader arrays are small; a bigger one
/// is refused rather than allocated).
pub(super) const MAX_ARRAY_LEN: usize = 1 << 16;

/// The length of a fixed-size array, `None` for runtime- or override-sized ones.
pub(super) fn array_len(size: naga::ArraySize) -> Option<usize> {
    match size {
        naga::ArraySize::Constant(n) => Some(n.get() as usize),
        _ => None,
    }
}

/// The zero value of a supported type (uninitialised locals, `ZeroValue`).
pub(super) fn zero_value(module: &Module, ty: Handle<naga::Type>) -> Result<Value, String> {
    zero_inner(module, &module.types[ty].inner)
}

pub(super) fn zero_inner(module: &Module, inner: &TypeInner) -> Result<Value, String> {
    Ok(match inner {
        TypeInner::Scalar(s) => zero_scalar(*s)?,
        TypeInner::Vector { size, scalar } => {
            Value::Vector(vec![zero_scalar(*scalar)?; *size as usize])
        }
        TypeInner::Matrix {
            columns,
            rows,
            scalar,
        } if scalar.kind == ScalarKind::Float && scalar.width == 4 => Value::Matrix(vec![
            Value::Vector(vec![Value::F32(0.0); *rows as usize]);
            *columns as usize
        ]),
        TypeInner::Array { base, size, .. } => match array_len(*size) {
            Some(n) if n <= MAX_ARRAY_LEN => Value::Array(vec![zero_value(module, *base)?; n]),
            _ => return Err(format!("type {}", inner_name(module, inner))),
        },
        TypeInner::Struct { members, .. } => Value::Struct(
            members
                .iter()
                .map(|m| zero_value(module, m.ty))
                .collect::<Result<_, _>>()?,
        ),
        other => return Err(format!("type {}", inner_name(module, other))),
    })
}

fn zero_scalar(s: naga::Scalar) -> Result<Value, String> {
    Ok(match (s.kind, s.width) {
        (ScalarKind::Float, 4) => Value::F32(0.0),
        (ScalarKind::Sint, 4) => Value::I32(0),
        (ScalarKind::Uint, 4) => Value::U32(0),
        (ScalarKind::Bool, _) => Value::Bool(false),
        _ => return Err(format!("scalar type {}", scalar_type_name(s))),
    })
}
