//! The reference shader evaluator (the `shader-eval` crate): every supported construct and
//! built-in, in WGSL and GLSL, against Rust f32 arithmetic where the semantics agree and against
//! hand-derived GPU values where they do not; the two languages bit-identical; unsupported
//! constructs, bad arguments and runaway programs reported as errors.

use shader_eval::{Language, Program, Value, CALL_DEPTH_CAP, LOOP_ITERATION_CAP};

fn f(x: f32) -> Value {
    Value::F32(x)
}

fn v3(x: f32, y: f32, z: f32) -> Value {
    Value::vec_f32(&[x, y, z])
}

/// Calls `name` with f32 arguments and returns the f32 result.
fn call_f32(p: &Program, name: &str, args: &[f32]) -> f32 {
    let args: Vec<Value> = args.iter().map(|&x| f(x)).collect();
    match p.call(name, &args) {
        Ok(Value::F32(x)) => x,
        other => panic!("{name}{args:?}: expected an f32, got {other:?}"),
    }
}

/// Equal bits, or both NaN (NaN payloads are not part of any contract).
fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn assert_f32s(got: &Value, want: &[f32], what: &str) {
    let g = got
        .to_f32s()
        .unwrap_or_else(|| panic!("{what}: not f32s: {got:?}"));
    assert_eq!(g.len(), want.len(), "{what}: {g:?} vs {want:?}");
    for (a, b) in g.iter().zip(want) {
        assert!(same(*a, *b), "{what}: got {g:?}, want {want:?}");
    }
}

fn err_of(r: shader_eval::Result<Value>) -> String {
    match r {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => e.to_string(),
    }
}

/// Sample inputs: ordinary values, signed zeros, a denormal, huge values, infinities, NaN.
const SAMPLES: &[f32] = &[
    -3.5,
    -1.0,
    -0.5,
    -0.0,
    0.0,
    1e-40,
    0.25,
    0.5,
    1.0,
    2.5,
    7.0,
    88.0,
    1e30,
    -1e30,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
];

// ---------------------------------------------------------------------------------------------
// Scalar operators and built-ins: one function per construct, same names in both languages.

const SCALAR_WGSL: &str = r#"
fn op_add(a: f32, b: f32) -> f32 { return a + b; }
fn op_sub(a: f32, b: f32) -> f32 { return a - b; }
fn op_mul(a: f32, b: f32) -> f32 { return a * b; }
fn op_div(a: f32, b: f32) -> f32 { return a / b; }
fn op_neg(a: f32) -> f32 { return -a; }
fn op_rem(a: f32, b: f32) -> f32 { return a % b; }
fn b_abs(x: f32) -> f32 { return abs(x); }
fn b_sqrt(x: f32) -> f32 { return sqrt(x); }
fn b_inversesqrt(x: f32) -> f32 { return inverseSqrt(x); }
fn b_exp(x: f32) -> f32 { return exp(x); }
fn b_exp2(x: f32) -> f32 { return exp2(x); }
fn b_log(x: f32) -> f32 { return log(x); }
fn b_log2(x: f32) -> f32 { return log2(x); }
fn b_sin(x: f32) -> f32 { return sin(x); }
fn b_cos(x: f32) -> f32 { return cos(x); }
fn b_tan(x: f32) -> f32 { return tan(x); }
fn b_asin(x: f32) -> f32 { return asin(x); }
fn b_acos(x: f32) -> f32 { return acos(x); }
fn b_atan(x: f32) -> f32 { return atan(x); }
fn b_sinh(x: f32) -> f32 { return sinh(x); }
fn b_cosh(x: f32) -> f32 { return cosh(x); }
fn b_tanh(x: f32) -> f32 { return tanh(x); }
fn b_asinh(x: f32) -> f32 { return asinh(x); }
fn b_acosh(x: f32) -> f32 { return acosh(x); }
fn b_atanh(x: f32) -> f32 { return atanh(x); }
fn b_radians(x: f32) -> f32 { return radians(x); }
fn b_degrees(x: f32) -> f32 { return degrees(x); }
fn b_fract(x: f32) -> f32 { return fract(x); }
fn b_floor(x: f32) -> f32 { return floor(x); }
fn b_ceil(x: f32) -> f32 { return ceil(x); }
fn b_round(x: f32) -> f32 { return round(x); }
fn b_trunc(x: f32) -> f32 { return trunc(x); }
fn b_sign(x: f32) -> f32 { return sign(x); }
fn b_saturate(x: f32) -> f32 { return saturate(x); }
fn b_min(a: f32, b: f32) -> f32 { return min(a, b); }
fn b_max(a: f32, b: f32) -> f32 { return max(a, b); }
fn b_pow(a: f32, b: f32) -> f32 { return pow(a, b); }
fn b_step(edge: f32, x: f32) -> f32 { return step(edge, x); }
fn b_atan2(y: f32, x: f32) -> f32 { return atan2(y, x); }
fn b_clamp(x: f32, lo: f32, hi: f32) -> f32 { return clamp(x, lo, hi); }
fn b_mix(a: f32, b: f32, t: f32) -> f32 { return mix(a, b, t); }
fn b_smoothstep(lo: f32, hi: f32, x: f32) -> f32 { return smoothstep(lo, hi, x); }
fn b_fma(a: f32, b: f32, c: f32) -> f32 { return fma(a, b, c); }
"#;

const SCALAR_GLSL: &str = r#"
float op_add(float a, float b) { return a + b; }
float op_sub(float a, float b) { return a - b; }
float op_mul(float a, float b) { return a * b; }
float op_div(float a, float b) { return a / b; }
float op_neg(float a) { return -a; }
float op_mod(float a, float b) { return mod(a, b); }
float b_abs(float x) { return abs(x); }
float b_sqrt(float x) { return sqrt(x); }
float b_inversesqrt(float x) { return inversesqrt(x); }
float b_exp(float x) { return exp(x); }
float b_exp2(float x) { return exp2(x); }
float b_log(float x) { return log(x); }
float b_log2(float x) { return log2(x); }
float b_sin(float x) { return sin(x); }
float b_cos(float x) { return cos(x); }
float b_tan(float x) { return tan(x); }
float b_asin(float x) { return asin(x); }
float b_acos(float x) { return acos(x); }
float b_atan(float x) { return atan(x); }
float b_sinh(float x) { return sinh(x); }
float b_cosh(float x) { return cosh(x); }
float b_tanh(float x) { return tanh(x); }
float b_asinh(float x) { return asinh(x); }
float b_acosh(float x) { return acosh(x); }
float b_atanh(float x) { return atanh(x); }
float b_radians(float x) { return radians(x); }
float b_degrees(float x) { return degrees(x); }
float b_fract(float x) { return fract(x); }
float b_floor(float x) { return floor(x); }
float b_ceil(float x) { return ceil(x); }
float b_round(float x) { return round(x); }
float b_trunc(float x) { return trunc(x); }
float b_sign(float x) { return sign(x); }
float b_saturate(float x) { return clamp(x, 0.0, 1.0); }
float b_min(float a, float b) { return min(a, b); }
float b_max(float a, float b) { return max(a, b); }
float b_pow(float a, float b) { return pow(a, b); }
float b_step(float edge, float x) { return step(edge, x); }
float b_atan2(float y, float x) { return atan(y, x); }
float b_clamp(float x, float lo, float hi) { return clamp(x, lo, hi); }
float b_mix(float a, float b, float t) { return mix(a, b, t); }
float b_smoothstep(float lo, float hi, float x) { return smoothstep(lo, hi, x); }
float b_fma(float a, float b, float c) { return fma(a, b, c); }
"#;

/// IEEE 754-2019 minimumNumber/maximumNumber (a NaN operand is dropped, -0 < +0): GPU min/max.
/// Written out because Rust's `f32::min`/`max` leave the sign of a zero result unspecified.
fn min_num(a: f32, b: f32) -> f32 {
    match (a.is_nan(), b.is_nan()) {
        (true, _) => b,
        (_, true) => a,
        _ if a == b => f32::from_bits(a.to_bits() | b.to_bits()),
        _ => {
            if a < b {
                a
            } else {
                b
            }
        }
    }
}

fn max_num(a: f32, b: f32) -> f32 {
    match (a.is_nan(), b.is_nan()) {
        (true, _) => b,
        (_, true) => a,
        _ if a == b => f32::from_bits(a.to_bits() & b.to_bits()),
        _ => {
            if a > b {
                a
            } else {
                b
            }
        }
    }
}

type F1 = fn(f32) -> f32;
type F2 = fn(f32, f32) -> f32;
type F3 = fn(f32, f32, f32) -> f32;

/// Built-ins whose GPU semantics equal these Rust f32 expressions.
fn unary_cases() -> Vec<(&'static str, F1)> {
    vec![
        ("op_neg", |x| -x),
        ("b_abs", f32::abs),
        ("b_sqrt", f32::sqrt),
        ("b_inversesqrt", |x| 1.0 / x.sqrt()),
        ("b_exp", f32::exp),
        ("b_exp2", f32::exp2),
        ("b_log", f32::ln),
        ("b_log2", f32::log2),
        ("b_sin", f32::sin),
        ("b_cos", f32::cos),
        ("b_tan", f32::tan),
        ("b_asin", f32::asin),
        ("b_acos", f32::acos),
        ("b_atan", f32::atan),
        ("b_sinh", f32::sinh),
        ("b_cosh", f32::cosh),
        ("b_tanh", f32::tanh),
        ("b_asinh", f32::asinh),
        ("b_acosh", f32::acosh),
        ("b_atanh", f32::atanh),
        ("b_radians", f32::to_radians),
        ("b_degrees", f32::to_degrees),
        ("b_fract", |x| x - x.floor()),
        ("b_floor", f32::floor),
        ("b_ceil", f32::ceil),
        ("b_round", f32::round_ties_even),
        ("b_trunc", f32::trunc),
        ("b_saturate", |x| min_num(max_num(x, 0.0), 1.0)),
    ]
}

fn binary_cases() -> Vec<(&'static str, F2)> {
    vec![
        ("op_add", |a, b| a + b),
        ("op_sub", |a, b| a - b),
        ("op_mul", |a, b| a * b),
        ("op_div", |a, b| a / b),
        ("b_min", min_num),
        ("b_max", max_num),
        // The GLSL/WGSL precision definition of pow.
        ("b_pow", |a, b| (b * a.log2()).exp2()),
        ("b_atan2", f32::atan2),
    ]
}

fn ternary_cases() -> Vec<(&'static str, F3)> {
    vec![
        ("b_clamp", |x, lo, hi| min_num(max_num(x, lo), hi)),
        ("b_mix", |a, b, t| a * (1.0 - t) + b * t),
        ("b_fma", |a, b, c| a * b + c),
    ]
}

fn scalar_programs() -> (Program, Program) {
    (
        Program::from_wgsl(SCALAR_WGSL).expect("scalar WGSL"),
        Program::from_glsl(SCALAR_GLSL).expect("scalar GLSL"),
    )
}

#[test]
fn scalar_builtins_match_rust_f32_where_semantics_agree() {
    let (wgsl, glsl) = scalar_programs();
    for p in [&wgsl, &glsl] {
        for (name, rust) in unary_cases() {
            for &x in SAMPLES {
                let got = call_f32(p, name, &[x]);
                assert!(same(got, rust(x)), "{name}({x}) = {got}, want {}", rust(x));
            }
        }
        for (name, rust) in binary_cases() {
            for &a in SAMPLES {
                for &b in SAMPLES {
                    let got = call_f32(p, name, &[a, b]);
                    assert!(
                        same(got, rust(a, b)),
                        "{name}({a}, {b}) = {got}, want {}",
                        rust(a, b)
                    );
                }
            }
        }
        for (name, rust) in ternary_cases() {
            for &a in SAMPLES {
                for &b in SAMPLES {
                    for &c in &[-1.0f32, 0.0, 0.3, 1.0, 2.0, f32::NAN] {
                        let got = call_f32(p, name, &[a, b, c]);
                        let want = rust(a, b, c);
                        assert!(
                            same(got, want),
                            "{name}({a}, {b}, {c}) = {got}, want {want}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn scalar_programs_are_bit_identical_in_wgsl_and_glsl() {
    let (wgsl, glsl) = scalar_programs();
    let mut names: Vec<String> = wgsl.function_names();
    names.retain(|n| n != "op_rem");
    assert_eq!(names.len(), 42);
    let mut compared = 0;
    for name in &names {
        let arity = match name.as_str() {
            n if unary_cases().iter().any(|(u, _)| *u == n) || n == "b_sign" => 1,
            "b_clamp" | "b_mix" | "b_smoothstep" | "b_fma" => 3,
            _ => 2,
        };
        let grid: Vec<Vec<f32>> = match arity {
            1 => SAMPLES.iter().map(|&x| vec![x]).collect(),
            2 => SAMPLES
                .iter()
                .flat_map(|&a| SAMPLES.iter().map(move |&b| vec![a, b]))
                .collect(),
            _ => SAMPLES
                .iter()
                .flat_map(|&a| SAMPLES.iter().map(move |&b| vec![a, b, 0.75]))
                .collect(),
        };
        for args in grid {
            let a = call_f32(&wgsl, name, &args);
            let b = call_f32(&glsl, name, &args);
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{name}{args:?}: WGSL {a} vs GLSL {b}"
            );
            compared += 1;
        }
    }
    assert!(compared > 2000);
}

#[test]
fn pow_of_negative_base_is_nan_and_zero_base_follows_exp2_log2() {
    let (wgsl, glsl) = scalar_programs();
    for p in [&wgsl, &glsl] {
        // Rust's powf(-2, 2) is 4; GPUs (exp2(y * log2(x))) give NaN.
        assert!(call_f32(p, "b_pow", &[-2.0, 2.0]).is_nan());
        assert!(call_f32(p, "b_pow", &[-0.5, 3.0]).is_nan());
        assert!(call_f32(p, "b_pow", &[-1e-30, 0.5]).is_nan());
        assert_eq!(call_f32(p, "b_pow", &[0.0, 2.0]), 0.0);
        assert_eq!(call_f32(p, "b_pow", &[0.0, -1.0]), f32::INFINITY);
        assert!(call_f32(p, "b_pow", &[0.0, 0.0]).is_nan());
        assert_eq!(call_f32(p, "b_pow", &[2.0, 3.0]), 8.0);
        assert_eq!(call_f32(p, "b_pow", &[4.0, 0.5]), 2.0);
        assert_eq!(call_f32(p, "b_pow", &[1.0, 1e30]), 1.0);
    }
}

#[test]
fn clamp_with_lo_above_hi_and_nan_follows_min_max_definition() {
    let (wgsl, glsl) = scalar_programs();
    for p in [&wgsl, &glsl] {
        // WGSL: clamp(x, lo, hi) = min(max(x, lo), hi), so lo > hi yields hi.
        assert_eq!(call_f32(p, "b_clamp", &[0.5, 3.0, 1.0]), 1.0);
        assert_eq!(call_f32(p, "b_clamp", &[5.0, 3.0, 1.0]), 1.0);
        assert_eq!(call_f32(p, "b_clamp", &[-5.0, 3.0, 1.0]), 1.0);
        // minNum/maxNum: the NaN operand is dropped.
        assert_eq!(call_f32(p, "b_clamp", &[f32::NAN, 0.0, 1.0]), 0.0);
        assert_eq!(call_f32(p, "b_saturate", &[f32::NAN]), 0.0);
        assert_eq!(call_f32(p, "b_min", &[f32::NAN, 1.0]), 1.0);
        assert_eq!(call_f32(p, "b_min", &[1.0, f32::NAN]), 1.0);
        assert_eq!(call_f32(p, "b_max", &[f32::NAN, -1.0]), -1.0);
        assert_eq!(call_f32(p, "b_max", &[-1.0, f32::NAN]), -1.0);
        assert!(call_f32(p, "b_max", &[f32::NAN, f32::NAN]).is_nan());
        // Signed zeros order as -0 < +0.
        assert_eq!(
            call_f32(p, "b_saturate", &[-0.0]).to_bits(),
            0.0f32.to_bits()
        );
        assert_eq!(
            call_f32(p, "b_min", &[0.0, -0.0]).to_bits(),
            (-0.0f32).to_bits()
        );
        assert_eq!(
            call_f32(p, "b_min", &[-0.0, 0.0]).to_bits(),
            (-0.0f32).to_bits()
        );
        assert_eq!(
            call_f32(p, "b_max", &[-0.0, 0.0]).to_bits(),
            0.0f32.to_bits()
        );
        assert_eq!(
            call_f32(p, "b_max", &[0.0, -0.0]).to_bits(),
            0.0f32.to_bits()
        );
        assert_eq!(call_f32(p, "b_saturate", &[1e30]), 1.0);
        assert_eq!(call_f32(p, "b_saturate", &[-0.25]), 0.0);
    }
}

#[test]
fn sign_round_step_smoothstep_inversesqrt_exp_edges() {
    let (wgsl, glsl) = scalar_programs();
    for p in [&wgsl, &glsl] {
        // sign(+-0) and sign(NaN) are +0 on lavapipe/llvmpipe (Rust's signum gives 1 and NaN).
        assert_eq!(call_f32(p, "b_sign", &[0.0]).to_bits(), 0);
        assert_eq!(call_f32(p, "b_sign", &[-0.0]).to_bits(), 0);
        assert_eq!(call_f32(p, "b_sign", &[f32::NAN]).to_bits(), 0);
        assert_eq!(call_f32(p, "b_sign", &[-3.5]), -1.0);
        assert_eq!(call_f32(p, "b_sign", &[1e-40]), 1.0);
        assert_eq!(call_f32(p, "b_sign", &[f32::NEG_INFINITY]), -1.0);
        // round: ties to even (Rust's round goes away from zero).
        assert_eq!(call_f32(p, "b_round", &[2.5]), 2.0);
        assert_eq!(call_f32(p, "b_round", &[3.5]), 4.0);
        assert_eq!(
            call_f32(p, "b_round", &[-0.5]).to_bits(),
            (-0.0f32).to_bits()
        );
        // step(edge, x) = edge <= x.
        assert_eq!(call_f32(p, "b_step", &[1.0, 1.0]), 1.0);
        assert_eq!(call_f32(p, "b_step", &[1.0, 0.999]), 0.0);
        assert_eq!(call_f32(p, "b_step", &[0.0, f32::NAN]), 0.0);
        // smoothstep: Hermite on the clamped ramp.
        assert_eq!(call_f32(p, "b_smoothstep", &[0.0, 1.0, 0.5]), 0.5);
        assert_eq!(call_f32(p, "b_smoothstep", &[0.0, 2.0, 0.5]), 0.15625);
        assert_eq!(call_f32(p, "b_smoothstep", &[0.0, 1.0, -3.0]), 0.0);
        assert_eq!(call_f32(p, "b_smoothstep", &[0.0, 1.0, 3.0]), 1.0);
        // lo = hi: (x - lo) / 0 is +-inf or NaN, clamped to 1, 0 or (NaN dropped) 0.
        assert_eq!(call_f32(p, "b_smoothstep", &[1.0, 1.0, 2.0]), 1.0);
        assert_eq!(call_f32(p, "b_smoothstep", &[1.0, 1.0, 0.0]), 0.0);
        assert_eq!(call_f32(p, "b_smoothstep", &[1.0, 1.0, 1.0]), 0.0);
        // lo > hi: the reversed ramp.
        assert_eq!(call_f32(p, "b_smoothstep", &[1.0, 0.0, 0.25]), 0.84375);
        assert_eq!(call_f32(p, "b_inversesqrt", &[0.0]), f32::INFINITY);
        assert_eq!(call_f32(p, "b_inversesqrt", &[4.0]), 0.5);
        assert!(call_f32(p, "b_inversesqrt", &[-1.0]).is_nan());
        assert_eq!(call_f32(p, "b_exp", &[89.0]), f32::INFINITY);
        assert_eq!(call_f32(p, "b_exp", &[-110.0]), 0.0);
        assert_eq!(call_f32(p, "b_log", &[0.0]), f32::NEG_INFINITY);
        assert!(call_f32(p, "b_log", &[-1.0]).is_nan());
        assert_eq!(call_f32(p, "b_fract", &[-1.25]), 0.75);
        // fma is not fused (as on lavapipe/llvmpipe): (1 + 2^-23)(1 - 2^-23) rounds to 1, so the
        // result is 0, not the exact -2^-46.
        let e = f32::EPSILON;
        assert_eq!(call_f32(p, "b_fma", &[1.0 + e, 1.0 - e, -1.0]).to_bits(), 0);
    }
}

#[test]
fn float_remainder_is_wgsl_truncated_and_glsl_mod_is_floored() {
    let (wgsl, glsl) = scalar_programs();
    for &a in SAMPLES {
        for &b in SAMPLES {
            let want = a - b * (a / b).trunc();
            let got = call_f32(&wgsl, "op_rem", &[a, b]);
            assert!(same(got, want), "{a} % {b} = {got}, want {want}");
            let want = a - b * (a / b).floor();
            let got = call_f32(&glsl, "op_mod", &[a, b]);
            assert!(same(got, want), "mod({a}, {b}) = {got}, want {want}");
        }
    }
    assert_eq!(call_f32(&wgsl, "op_rem", &[-7.0, 3.0]), -1.0);
    assert_eq!(call_f32(&glsl, "op_mod", &[-7.0, 3.0]), 2.0);
}

// ---------------------------------------------------------------------------------------------
// Vectors, swizzles, structs, locals, control flow and calls: the same program in both languages.

const PROGRAM_WGSL: &str = r#"
struct Light {
    dir: vec3<f32>,
    color: vec3<f32>,
    intensity: f32,
}

const SCALE: f32 = 0.5;
const OFFSETS = vec3<f32>(1.0, 2.0, 3.0);
const COUNT: i32 = 3;

fn v_dot(a: vec3<f32>, b: vec3<f32>) -> f32 { return dot(a, b); }
fn v_length(a: vec3<f32>) -> f32 { return length(a); }
fn v_normalize(a: vec3<f32>) -> vec3<f32> { return normalize(a); }
fn v_distance(a: vec3<f32>, b: vec3<f32>) -> f32 { return distance(a, b); }
fn v_cross(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> { return cross(a, b); }
fn v_reflect(i: vec3<f32>, n: vec3<f32>) -> vec3<f32> { return reflect(i, n); }
fn v_faceforward(n: vec3<f32>, i: vec3<f32>, r: vec3<f32>) -> vec3<f32> { return faceForward(n, i, r); }
fn v_refract(i: vec3<f32>, n: vec3<f32>, eta: f32) -> vec3<f32> { return refract(i, n, eta); }
fn v_arith(a: vec3<f32>, b: vec3<f32>, s: f32) -> vec3<f32> { return (a + b) * s - a / b + (-b) * a; }
fn v_swizzle(a: vec4<f32>) -> vec4<f32> { return a.wzyx + vec4<f32>(a.xy, a.zz) * 2.0; }
fn v_splat(x: f32) -> vec3<f32> { return vec3<f32>(x) + OFFSETS; }
fn v_compose(a: vec2<f32>, z: f32) -> vec4<f32> { return vec4<f32>(a, z, a.x * z); }
fn v_select(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> { return select(b, a, a < b); }
fn v_any_all(a: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(f32(any(a > vec3<f32>(0.0))), f32(all(a > vec3<f32>(0.0))));
}
fn v_mix(a: vec3<f32>, b: vec3<f32>, t: f32) -> vec3<f32> { return mix(a, b, vec3<f32>(t)); }
fn v_clamp(a: vec3<f32>) -> vec3<f32> { return clamp(a, vec3<f32>(0.0), vec3<f32>(1.0)) + abs(a) + max(a, vec3<f32>(0.5)); }
fn v_index(a: vec3<f32>, i: i32) -> f32 { return a[i]; }
fn v_store(a: vec3<f32>, x: f32) -> vec3<f32> {
    var v = a;
    v.y = x;
    v[2] = v.x + x;
    return v;
}
fn v_nan_checks(x: f32) -> vec2<f32> {
    return vec2<f32>(f32(x != x), f32(abs(x) > 3.0e38));
}

fn shade(l: Light, n: vec3<f32>) -> vec3<f32> {
    return l.color * (max(dot(n, l.dir), 0.0) * l.intensity);
}
fn make_light(x: f32) -> Light {
    var l: Light;
    l.dir = normalize(vec3<f32>(x, 1.0, 0.0));
    l.color = vec3<f32>(1.0, 0.5, 0.25);
    l.intensity = x * 2.0;
    return l;
}
fn light_roundtrip(x: f32) -> vec3<f32> {
    let l = make_light(x);
    return shade(l, vec3<f32>(0.0, 1.0, 0.0)) + l.dir * l.intensity;
}

fn k_use(x: f32) -> f32 { return x * SCALE + OFFSETS.y + f32(COUNT); }

fn order(x: f32) -> f32 {
    var v = x;
    let before = v;
    v = v * 3.0;
    let after = v;
    v = 100.0;
    return before * 10.0 + after;
}

fn cf_if(x: f32) -> f32 {
    if (x < 0.0) {
        return -1.0;
    } else if (x == 0.0) {
        return 0.0;
    }
    return 1.0;
}
fn cf_for(n: i32) -> f32 {
    var s = 0.0;
    for (var i = 0; i < n; i++) {
        if (i == 3) {
            continue;
        }
        s += f32(i);
    }
    return s;
}
fn cf_while(x: f32) -> f32 {
    var y = x;
    var k = 0;
    while (y > 1.0) {
        y = y * 0.5;
        k += 1;
        if (k >= 10) {
            break;
        }
    }
    return y + f32(k) * 100.0;
}
fn cf_switch(a: i32) -> f32 {
    var r = 0.0;
    switch a {
        case 0: { r = 10.0; }
        case 1, 2: { r = 20.0; }
        default: { r = 30.0; }
    }
    return r;
}
fn cf_select(x: f32, y: f32) -> f32 { return select(y, x, x > y); }
fn cf_logic(x: f32) -> f32 { return f32(x > 0.0 && 1.0 / x > 0.5) + 2.0 * f32(x < -1.0 || x > 1.0) + 4.0 * f32(!(x == 0.0)); }

fn sq(x: f32) -> f32 { return x * x; }
fn hyp(a: f32, b: f32) -> f32 { return sqrt(sq(a) + sq(b)); }
fn nested(x: f32) -> f32 { return hyp(sq(x), hyp(x, 1.0)); }

fn bump(p: ptr<function, f32>, by: f32) { *p = *p + by; }
fn bump_y(v: ptr<function, vec3<f32>>) { (*v).y += 1.0; }
fn use_pointers(x: f32) -> vec3<f32> {
    var t = x;
    bump(&t, 2.0);
    bump(&t, 0.5);
    var v = vec3<f32>(t, t, t);
    bump_y(&v);
    let q = &v;
    (*q).z = 7.0;
    return v;
}

fn i_div(a: i32, b: i32) -> i32 { return a / b; }
fn i_rem(a: i32, b: i32) -> i32 { return a % b; }
fn i_ops(a: i32, b: i32) -> vec4<i32> { return vec4<i32>(a + b, a - b, a * b, -a); }
fn i_bits(a: i32, b: i32) -> vec4<i32> { return vec4<i32>(a & b, a | b, a ^ b, ~a); }
fn i_shift(a: i32, b: u32) -> vec2<i32> { return vec2<i32>(a << b, a >> b); }
fn i_builtins(a: i32, b: i32) -> vec4<i32> { return vec4<i32>(abs(a), min(a, b), max(a, b), clamp(a, -5, 5)); }
fn i_sign(a: i32) -> i32 { return sign(a); }
fn u_ops(a: u32, b: u32) -> vec4<u32> { return vec4<u32>(a / b, a % b, a - b, a >> b); }
fn c_casts(x: f32) -> vec4<i32> { return vec4<i32>(i32(x), i32(u32(x)), i32(x > 0.5), i32(bitcast<u32>(x) >> 23u)); }
fn c_from_int(a: i32, u: u32, b: bool) -> vec3<f32> { return vec3<f32>(f32(a), f32(u), f32(b)); }
fn c_int_to_uint(a: i32) -> u32 { return u32(a); }
fn c_bitcast(x: f32) -> u32 { return bitcast<u32>(x); }
"#;

const PROGRAM_GLSL: &str = r#"
#version 300 es
precision highp float;
precision highp int;

struct Light {
    vec3 dir;
    vec3 color;
    float intensity;
};

const float SCALE = 0.5;
const vec3 OFFSETS = vec3(1.0, 2.0, 3.0);
const int COUNT = 3;

float v_dot(vec3 a, vec3 b) { return dot(a, b); }
float v_length(vec3 a) { return length(a); }
vec3 v_normalize(vec3 a) { return normalize(a); }
float v_distance(vec3 a, vec3 b) { return distance(a, b); }
vec3 v_cross(vec3 a, vec3 b) { return cross(a, b); }
vec3 v_reflect(vec3 i, vec3 n) { return reflect(i, n); }
vec3 v_faceforward(vec3 n, vec3 i, vec3 r) { return faceforward(n, i, r); }
vec3 v_refract(vec3 i, vec3 n, float eta) { return refract(i, n, eta); }
vec3 v_arith(vec3 a, vec3 b, float s) { return (a + b) * s - a / b + (-b) * a; }
vec4 v_swizzle(vec4 a) { return a.wzyx + vec4(a.xy, a.zz) * 2.0; }
vec3 v_splat(float x) { return vec3(x) + OFFSETS; }
vec4 v_compose(vec2 a, float z) { return vec4(a, z, a.x * z); }
vec3 v_select(vec3 a, vec3 b) { return mix(b, a, lessThan(a, b)); }
vec2 v_any_all(vec3 a) {
    return vec2(float(any(greaterThan(a, vec3(0.0)))), float(all(greaterThan(a, vec3(0.0)))));
}
vec3 v_mix(vec3 a, vec3 b, float t) { return mix(a, b, vec3(t)); }
vec3 v_clamp(vec3 a) { return clamp(a, vec3(0.0), vec3(1.0)) + abs(a) + max(a, vec3(0.5)); }
float v_index(vec3 a, int i) { return a[i]; }
vec3 v_store(vec3 a, float x) {
    vec3 v = a;
    v.y = x;
    v[2] = v.x + x;
    return v;
}
vec2 v_nan_checks(float x) {
    return vec2(float(x != x), float(abs(x) > 3.0e38));
}

vec3 shade(Light l, vec3 n) {
    return l.color * (max(dot(n, l.dir), 0.0) * l.intensity);
}
Light make_light(float x) {
    Light l;
    l.dir = normalize(vec3(x, 1.0, 0.0));
    l.color = vec3(1.0, 0.5, 0.25);
    l.intensity = x * 2.0;
    return l;
}
vec3 light_roundtrip(float x) {
    Light l = make_light(x);
    return shade(l, vec3(0.0, 1.0, 0.0)) + l.dir * l.intensity;
}

float k_use(float x) { return x * SCALE + OFFSETS.y + float(COUNT); }

float order(float x) {
    float v = x;
    float before = v;
    v = v * 3.0;
    float after = v;
    v = 100.0;
    return before * 10.0 + after;
}

float cf_if(float x) {
    if (x < 0.0) {
        return -1.0;
    } else if (x == 0.0) {
        return 0.0;
    }
    return 1.0;
}
float cf_for(int n) {
    float s = 0.0;
    for (int i = 0; i < n; i++) {
        if (i == 3) {
            continue;
        }
        s += float(i);
    }
    return s;
}
float cf_while(float x) {
    float y = x;
    int k = 0;
    while (y > 1.0) {
        y = y * 0.5;
        k += 1;
        if (k >= 10) {
            break;
        }
    }
    return y + float(k) * 100.0;
}
float cf_switch(int a) {
    float r = 0.0;
    switch (a) {
        case 0: r = 10.0; break;
        case 1:
        case 2: r = 20.0; break;
        default: r = 30.0; break;
    }
    return r;
}
float cf_select(float x, float y) { return x > y ? x : y; }
float cf_logic(float x) { return float(x > 0.0 && 1.0 / x > 0.5) + 2.0 * float(x < -1.0 || x > 1.0) + 4.0 * float(!(x == 0.0)); }

float sq(float x) { return x * x; }
float hyp(float a, float b) { return sqrt(sq(a) + sq(b)); }
float nested(float x) { return hyp(sq(x), hyp(x, 1.0)); }

int i_div(int a, int b) { return a / b; }
ivec4 i_ops(int a, int b) { return ivec4(a + b, a - b, a * b, -a); }
ivec4 i_bits(int a, int b) { return ivec4(a & b, a | b, a ^ b, ~a); }
int i_sign(int a) { return sign(a); }
ivec4 i_builtins(int a, int b) { return ivec4(abs(a), min(a, b), max(a, b), clamp(a, -5, 5)); }
uint c_int_to_uint(int a) { return uint(a); }
uint c_bitcast(float x) { return floatBitsToUint(x); }
vec3 c_from_int(int a, uint u, bool b) { return vec3(float(a), float(u), float(b)); }

void twice(inout float y) { y *= 2.0; }
void split(float x, out float whole, out float part) { whole = floor(x); part = x - whole; }
float use_inout(float x) {
    float t = x;
    twice(t);
    twice(t);
    return t;
}
float use_out(float x) {
    float a;
    float b;
    split(x, a, b);
    return a * 10.0 + b;
}
"#;

fn programs() -> (Program, Program) {
    (
        Program::from_source(Language::Wgsl, PROGRAM_WGSL).expect("program WGSL"),
        Program::from_source(Language::Glsl, PROGRAM_GLSL).expect("program GLSL"),
    )
}

#[test]
fn vector_builtins_give_exact_values() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        let c = |n: &str, a: &[Value]| p.call(n, a).unwrap();
        assert_eq!(
            c("v_dot", &[v3(1.0, 2.0, 3.0), v3(4.0, -5.0, 6.0)]),
            f(12.0)
        );
        assert_eq!(c("v_length", &[v3(3.0, 4.0, 12.0)]), f(13.0));
        assert_eq!(
            c("v_distance", &[v3(4.0, 6.0, 12.0), v3(1.0, 2.0, 0.0)]),
            f(13.0)
        );
        assert_f32s(
            &c("v_normalize", &[v3(3.0, 0.0, 4.0)]),
            &[0.6, 0.0, 0.8],
            "normalize",
        );
        // normalize of the zero vector is 0/0 = NaN on GPUs.
        assert_f32s(
            &c("v_normalize", &[v3(0.0, 0.0, 0.0)]),
            &[f32::NAN, f32::NAN, f32::NAN],
            "normalize(0)",
        );
        assert_f32s(
            &c("v_cross", &[v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0)]),
            &[0.0, 0.0, 1.0],
            "cross",
        );
        assert_f32s(
            &c("v_cross", &[v3(1.0, 2.0, 3.0), v3(4.0, 5.0, 6.0)]),
            &[-3.0, 6.0, -3.0],
            "cross",
        );
        assert_f32s(
            &c("v_reflect", &[v3(1.0, -1.0, 0.0), v3(0.0, 1.0, 0.0)]),
            &[1.0, 1.0, 0.0],
            "reflect",
        );
        let n = v3(0.0, 1.0, 0.0);
        assert_f32s(
            &c("v_faceforward", &[n.clone(), v3(0.0, -1.0, 0.0), n.clone()]),
            &[0.0, 1.0, 0.0],
            "faceforward",
        );
        assert_f32s(
            &c("v_faceforward", &[n.clone(), v3(0.0, 1.0, 0.0), n.clone()]),
            &[-0.0, -1.0, -0.0],
            "faceforward",
        );
        // refract straight through with eta 1, and total internal reflection (k < 0) gives 0.
        assert_f32s(
            &c("v_refract", &[v3(0.0, -1.0, 0.0), n.clone(), f(1.0)]),
            &[0.0, -1.0, 0.0],
            "refract",
        );
        assert_f32s(
            &c("v_refract", &[v3(0.8, -0.6, 0.0), n.clone(), f(1.5)]),
            &[0.0, 0.0, 0.0],
            "refract TIR",
        );
    }
}

#[test]
fn vector_arithmetic_swizzle_splat_compose_select_match_rust() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        let c = |n: &str, a: &[Value]| p.call(n, a).unwrap();
        let (a, b, s) = ([1.5f32, -2.0, 0.1], [3.0f32, 0.7, -4.0], 0.3f32);
        let want: Vec<f32> = (0..3)
            .map(|i| (a[i] + b[i]) * s - a[i] / b[i] + (-b[i]) * a[i])
            .collect();
        assert_f32s(
            &c("v_arith", &[Value::vec_f32(&a), Value::vec_f32(&b), f(s)]),
            &want,
            "arith",
        );
        let q = [1.0f32, 2.0, 3.0, 4.0];
        assert_f32s(
            &c("v_swizzle", &[Value::vec_f32(&q)]),
            &[6.0, 7.0, 8.0, 7.0],
            "swizzle",
        );
        assert_f32s(&c("v_splat", &[f(0.5)]), &[1.5, 2.5, 3.5], "splat");
        assert_f32s(
            &c("v_compose", &[Value::vec_f32(&[1.0, 2.0]), f(3.0)]),
            &[1.0, 2.0, 3.0, 3.0],
            "compose",
        );
        assert_f32s(
            &c("v_select", &[v3(1.0, 5.0, -1.0), v3(2.0, 4.0, -1.0)]),
            &[1.0, 4.0, -1.0],
            "select",
        );
        assert_f32s(
            &c("v_any_all", &[v3(1.0, -5.0, 2.0)]),
            &[1.0, 0.0],
            "any/all",
        );
        assert_f32s(
            &c("v_any_all", &[v3(1.0, 5.0, 2.0)]),
            &[1.0, 1.0],
            "any/all",
        );
        assert_f32s(
            &c("v_any_all", &[v3(-1.0, -5.0, f32::NAN)]),
            &[0.0, 0.0],
            "any/all",
        );
        let t = 0.3f32;
        let want: Vec<f32> = (0..3).map(|i| a[i] * (1.0 - t) + b[i] * t).collect();
        assert_f32s(
            &c("v_mix", &[Value::vec_f32(&a), Value::vec_f32(&b), f(t)]),
            &want,
            "mix",
        );
        let want: Vec<f32> = a
            .iter()
            .map(|&x| min_num(max_num(x, 0.0), 1.0) + x.abs() + max_num(x, 0.5))
            .collect();
        assert_f32s(&c("v_clamp", &[Value::vec_f32(&a)]), &want, "clamp");
        for i in 0..3 {
            assert_eq!(
                c("v_index", &[Value::vec_f32(&a), Value::I32(i)]),
                f(a[i as usize])
            );
        }
        assert_f32s(
            &c("v_store", &[v3(1.0, 2.0, 3.0), f(10.0)]),
            &[1.0, 10.0, 11.0],
            "store",
        );
        assert_f32s(&c("v_nan_checks", &[f(f32::NAN)]), &[1.0, 0.0], "nan");
        assert_f32s(&c("v_nan_checks", &[f(f32::INFINITY)]), &[0.0, 1.0], "inf");
        assert_f32s(&c("v_nan_checks", &[f(2.0)]), &[0.0, 0.0], "finite");
    }
}

#[test]
fn dynamic_index_out_of_range_is_an_error_not_a_guess() {
    let p = Program::from_wgsl(
        "fn pick(a: vec3<f32>, i: i32) -> f32 { return a[i]; }\n\
         fn outer_pick(i: i32) -> f32 { return pick(vec3<f32>(1.0), i) * 2.0; }",
    )
    .unwrap();
    assert_eq!(p.call("outer_pick", &[Value::I32(2)]).unwrap(), f(2.0));
    let e = err_of(p.call("outer_pick", &[Value::I32(7)]));
    assert!(
        e.starts_with("function 'pick' (called from 'outer_pick'): expression [")
            && e.ends_with("(Access): index 7 out of range 0..3"),
        "{e}"
    );
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        for i in [3, -1, 1000] {
            let e = err_of(p.call("v_index", &[v3(1.0, 2.0, 3.0), Value::I32(i)]));
            assert!(e.contains("out of range") && e.contains("v_index"), "{e}");
        }
    }
}

#[test]
fn structs_pass_in_and_out_of_functions() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        let light = p
            .make_struct(
                "Light",
                &[
                    ("color", v3(1.0, 0.5, 0.25)),
                    ("dir", v3(0.0, 1.0, 0.0)),
                    ("intensity", f(2.0)),
                ],
            )
            .unwrap();
        assert_eq!(
            light,
            Value::Struct(vec![v3(0.0, 1.0, 0.0), v3(1.0, 0.5, 0.25), f(2.0)])
        );
        let out = p.call("shade", &[light, v3(0.6, 0.8, 0.0)]).unwrap();
        assert_f32s(&out, &[1.6, 0.8, 0.4], "shade");
        let made = p.call("make_light", &[f(1.0)]).unwrap();
        let inv = 1.0f32 / 2.0f32.sqrt();
        assert_f32s(
            p.field(&made, "Light", "dir").unwrap(),
            &[inv, inv, 0.0],
            "dir",
        );
        assert_eq!(p.field(&made, "Light", "intensity").unwrap(), &f(2.0));
        let d = 1.0f32 / 2.0f32.sqrt();
        // shade = color * (max(dot((0,1,0), dir), 0) * 2) plus dir * 2.
        let want = [
            d * 2.0 + d * 2.0,
            0.5 * (d * 2.0) + d * 2.0,
            0.25 * (d * 2.0),
        ];
        assert_f32s(
            &p.call("light_roundtrip", &[f(1.0)]).unwrap(),
            &want,
            "roundtrip",
        );
        // Struct helper errors.
        let e = p
            .make_struct("Light", &[("dir", v3(0.0, 1.0, 0.0))])
            .unwrap_err();
        assert!(e.to_string().contains("'color' not given"), "{e}");
        let e = p.make_struct("Light", &[("colour", f(1.0))]).unwrap_err();
        assert!(e.to_string().contains("no field 'colour'"), "{e}");
        let e = p
            .make_struct(
                "Light",
                &[
                    ("dir", f(1.0)),
                    ("color", v3(1.0, 1.0, 1.0)),
                    ("intensity", f(1.0)),
                ],
            )
            .unwrap_err();
        assert!(e.to_string().contains("'dir' must be vec3<f32>"), "{e}");
        assert!(p
            .make_struct("Lamp", &[])
            .unwrap_err()
            .to_string()
            .contains("no struct type named 'Lamp'"));
        assert!(p.field(&f(1.0), "Light", "dir").is_err());
    }
}

#[test]
fn constants_locals_and_load_after_store_order() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        assert_eq!(call_f32(p, "k_use", &[4.0]), 4.0 * 0.5 + 2.0 + 3.0);
        // `before` is loaded before the store, `after` after it; the last store is not seen.
        assert_eq!(call_f32(p, "order", &[2.0]), 2.0 * 10.0 + 6.0);
    }
}

#[test]
fn control_flow_if_loops_switch_select_logic() {
    let (wgsl, glsl) = programs();
    let ci = |p: &Program, n: &str, a: i32| match p.call(n, &[Value::I32(a)]).unwrap() {
        Value::F32(x) => x,
        other => panic!("{other:?}"),
    };
    for p in [&wgsl, &glsl] {
        assert_eq!(call_f32(p, "cf_if", &[-2.0]), -1.0);
        assert_eq!(call_f32(p, "cf_if", &[0.0]), 0.0);
        assert_eq!(call_f32(p, "cf_if", &[3.0]), 1.0);
        assert_eq!(call_f32(p, "cf_if", &[f32::NAN]), 1.0);
        assert_eq!(ci(p, "cf_for", 0), 0.0);
        assert_eq!(ci(p, "cf_for", 3), 3.0);
        assert_eq!(ci(p, "cf_for", 6), (1 + 2 + 4 + 5) as f32);
        assert_eq!(call_f32(p, "cf_while", &[0.5]), 0.5);
        assert_eq!(call_f32(p, "cf_while", &[8.0]), 1.0 + 300.0);
        assert_eq!(call_f32(p, "cf_while", &[1e30]), 1e30 / 1024.0 + 1000.0);
        assert_eq!(ci(p, "cf_switch", 0), 10.0);
        assert_eq!(ci(p, "cf_switch", 1), 20.0);
        assert_eq!(ci(p, "cf_switch", 2), 20.0);
        assert_eq!(ci(p, "cf_switch", -7), 30.0);
        assert_eq!(call_f32(p, "cf_select", &[1.0, 2.0]), 2.0);
        assert_eq!(call_f32(p, "cf_select", &[3.0, 2.0]), 3.0);
        assert_eq!(call_f32(p, "cf_logic", &[1.0]), 1.0 + 4.0);
        assert_eq!(call_f32(p, "cf_logic", &[4.0]), 2.0 + 4.0);
        assert_eq!(call_f32(p, "cf_logic", &[-2.0]), 2.0 + 4.0);
        assert_eq!(call_f32(p, "cf_logic", &[0.0]), 0.0);
    }
}

#[test]
fn user_function_calls_nest_and_glsl_out_parameters_write_back() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        assert_eq!(call_f32(p, "hyp", &[3.0, 4.0]), 5.0);
        let x = 1.7f32;
        let inner = (x * x + 1.0).sqrt();
        assert_eq!(
            call_f32(p, "nested", &[x]),
            ((x * x) * (x * x) + inner * inner).sqrt()
        );
    }
    assert_f32s(
        &wgsl.call("use_pointers", &[f(1.0)]).unwrap(),
        &[3.5, 4.5, 7.0],
        "pointers",
    );
    let e = err_of(wgsl.call("bump", &[f(1.0), f(1.0)]));
    assert!(e.contains("bump") && e.contains("pointer parameter"), "{e}");
    assert_eq!(call_f32(&glsl, "use_inout", &[1.5]), 6.0);
    assert_eq!(call_f32(&glsl, "use_out", &[2.25]), 20.25);
    assert_eq!(call_f32(&glsl, "use_out", &[-0.5]), -10.0 + 0.5);
    let e = err_of(glsl.call("twice", &[f(1.0)]));
    assert!(e.contains("twice") && e.contains("out/inout"), "{e}");
}

#[test]
fn integer_arithmetic_follows_wgsl_definitions() {
    let (wgsl, glsl) = programs();
    let i = Value::I32;
    let u = Value::U32;
    let iv = |xs: [i32; 4]| Value::Vector(xs.iter().map(|&x| Value::I32(x)).collect());
    // Division by zero gives the dividend, MIN / -1 gives MIN; the remainder gives 0 (WGSL).
    assert_eq!(wgsl.call("i_div", &[i(7), i(0)]).unwrap(), i(7));
    assert_eq!(
        wgsl.call("i_div", &[i(i32::MIN), i(-1)]).unwrap(),
        i(i32::MIN)
    );
    assert_eq!(wgsl.call("i_div", &[i(-7), i(2)]).unwrap(), i(-3));
    assert_eq!(wgsl.call("i_rem", &[i(7), i(0)]).unwrap(), i(0));
    assert_eq!(wgsl.call("i_rem", &[i(i32::MIN), i(-1)]).unwrap(), i(0));
    assert_eq!(wgsl.call("i_rem", &[i(-7), i(2)]).unwrap(), i(-1));
    let uv = |xs: [u32; 4]| Value::Vector(xs.iter().map(|&x| Value::U32(x)).collect());
    assert_eq!(wgsl.call("u_ops", &[u(7), u(0)]).unwrap(), uv([7, 0, 7, 7]));
    assert_eq!(wgsl.call("u_ops", &[u(7), u(2)]).unwrap(), uv([3, 1, 5, 1]));
    // Shift amounts are taken mod 32 at run time.
    assert_eq!(
        wgsl.call("u_ops", &[u(8), u(33)]).unwrap(),
        uv([0, 8, 8u32.wrapping_sub(33), 4])
    );
    assert_eq!(
        wgsl.call("i_shift", &[i(-8), u(1)]).unwrap(),
        Value::Vector(vec![i(-16), i(-4)])
    );
    assert_eq!(
        wgsl.call("i_shift", &[i(3), u(33)]).unwrap(),
        Value::Vector(vec![i(6), i(1)])
    );
    for p in [&wgsl, &glsl] {
        assert_eq!(p.call("i_div", &[i(-7), i(2)]).unwrap(), i(-3));
        assert_eq!(
            p.call("i_ops", &[i(i32::MAX), i(2)]).unwrap(),
            iv([i32::MIN + 1, i32::MAX - 2, -2, -i32::MAX])
        );
        assert_eq!(
            p.call("i_ops", &[i(i32::MIN), i(1)]).unwrap(),
            iv([i32::MIN + 1, i32::MAX, i32::MIN, i32::MIN])
        );
        assert_eq!(
            p.call("i_bits", &[i(12), i(10)]).unwrap(),
            iv([8, 14, 6, !12])
        );
        assert_eq!(
            p.call("i_builtins", &[i(-9), i(4)]).unwrap(),
            iv([9, -9, 4, -5])
        );
        assert_eq!(
            p.call("i_builtins", &[i(i32::MIN), i(4)]).unwrap(),
            iv([i32::MIN, i32::MIN, 4, -5])
        );
        for (a, want) in [(-7, -1), (0, 0), (3, 1), (i32::MIN, -1)] {
            assert_eq!(p.call("i_sign", &[i(a)]).unwrap(), i(want));
        }
        assert_eq!(p.call("c_int_to_uint", &[i(-1)]).unwrap(), u(u32::MAX));
        assert_eq!(p.call("c_bitcast", &[f(1.0)]).unwrap(), u(0x3f80_0000));
        assert_eq!(p.call("c_bitcast", &[f(-0.0)]).unwrap(), u(0x8000_0000));
        assert_eq!(
            p.call("c_from_int", &[i(-3), u(4_000_000_001), Value::Bool(true)])
                .unwrap(),
            Value::vec_f32(&[-3.0, 4_000_000_001u32 as f32, 1.0])
        );
    }
    // f32 -> i32 truncates toward zero and saturates; f32 -> u32 saturates at 0.
    let c = |x: f32| wgsl.call("c_casts", &[f(x)]).unwrap();
    assert_eq!(c(2.7), iv([2, 2, 1, 128]));
    assert_eq!(c(-2.7), iv([-2, 0, 0, 256 + 128]));
    assert_eq!(c(1e10), iv([i32::MAX, -1, 1, 160]));
    assert_eq!(c(-1e10), iv([i32::MIN, 0, 0, 256 + 160]));
}

// ---------------------------------------------------------------------------------------------
// Refusals: unsupported constructs, bad calls, runaway programs, bad sources.

fn unsupported_error(lang: Language, src: &str, name: &str, args: &[Value]) -> String {
    let p = Program::from_source(lang, src).unwrap_or_else(|e| panic!("{src}\n{e}"));
    err_of(p.call(name, args))
}

#[test]
fn unsupported_constructs_are_refused_with_the_construct_and_function_named() {
    let texture = r#"
        @group(0) @binding(0) var tex: texture_2d<f32>;
        @group(0) @binding(1) var samp: sampler;
        fn sample_it(u: f32) -> f32 {
            if (u > 100.0) {
                return textureSample(tex, samp, vec2<f32>(u, u)).x;
            }
            return u;
        }
    "#;
    // Refused up front, even though this argument never reaches the sample.
    let e = unsupported_error(Language::Wgsl, texture, "sample_it", &[f(0.5)]);
    assert!(
        e.contains("sample_it") && e.contains("texture sampling"),
        "{e}"
    );

    let atomic = r#"
        @group(0) @binding(0) var<storage, read_write> counter: atomic<u32>;
        fn bump(x: f32) -> f32 { return f32(atomicAdd(&counter, 1u)) + x; }
    "#;
    let e = unsupported_error(Language::Wgsl, atomic, "bump", &[f(1.0)]);
    assert!(e.contains("bump") && e.contains("atomic"), "{e}");

    let derivative = "fn d(x: f32) -> f32 { return dpdx(x); }";
    let e = unsupported_error(Language::Wgsl, derivative, "d", &[f(1.0)]);
    assert!(e.contains("'d'") && e.contains("derivative"), "{e}");

    let discard = "fn k(x: f32) -> f32 { if (x < 0.0) { discard; } return x; }";
    let e = unsupported_error(Language::Wgsl, discard, "k", &[f(1.0)]);
    assert!(e.contains("'k'") && e.contains("discard"), "{e}");

    let half = "enable f16;\nfn h(x: f32) -> f32 { let y = f16(x); return f32(y * y); }";
    let e = unsupported_error(Language::Wgsl, half, "h", &[f(1.0)]);
    assert!(e.contains("'h'") && e.contains("f16"), "{e}");

    let modf = "fn fr(x: f32) -> f32 { return modf(x).fract; }";
    let e = unsupported_error(Language::Wgsl, modf, "fr", &[f(1.5)]);
    assert!(e.contains("'fr'") && e.contains("Modf"), "{e}");

    let uniform = r#"
        struct U { k: f32 }
        @group(0) @binding(0) var<uniform> params: U;
        fn r(x: f32) -> f32 { return params.k * x; }
    "#;
    let e = unsupported_error(Language::Wgsl, uniform, "r", &[f(1.0)]);
    assert!(
        e.contains("global variable 'params'") && e.contains("uniform"),
        "{e}"
    );

    let over = "override k: f32 = 2.0; fn o(x: f32) -> f32 { return x * k; }";
    let e = unsupported_error(Language::Wgsl, over, "o", &[f(1.0)]);
    assert!(e.contains("'o'") && e.contains("override"), "{e}");

    // naga types outerProduct's result with rows and columns swapped relative to GLSL: refused.
    let outer = "mat2 op(vec2 c, vec2 r) { return outerProduct(c, r); }";
    let e = unsupported_error(Language::Glsl, outer, "op", &[v2(1.0, 2.0), v2(3.0, 4.0)]);
    assert!(e.contains("'op'") && e.contains("Outer"), "{e}");

    let builtin = "fn bits(x: u32) -> u32 { return countOneBits(x); }";
    let e = unsupported_error(Language::Wgsl, builtin, "bits", &[Value::U32(5)]);
    assert!(e.contains("'bits'") && e.contains("CountOneBits"), "{e}");

    let storage = r#"
        @group(0) @binding(0) var<storage, read> xs: array<f32>;
        fn a(i: i32) -> f32 { return xs[i]; }
    "#;
    let e = unsupported_error(Language::Wgsl, storage, "a", &[Value::I32(1)]);
    assert!(
        e.contains("'a'") && e.contains("global variable 'xs'") && e.contains("storage"),
        "{e}"
    );

    let glsl_texture = r#"
        layout(set = 0, binding = 0) uniform texture2D tex;
        layout(set = 0, binding = 1) uniform sampler samp;
        float lookup(vec2 uv) { return texture(sampler2D(tex, samp), uv).r; }
    "#;
    let e = unsupported_error(
        Language::Glsl,
        glsl_texture,
        "lookup",
        &[Value::vec_f32(&[0.0, 0.0])],
    );
    assert!(e.contains("lookup") && e.contains("texture"), "{e}");

    // A supported function calling an unsupported one names both.
    let callee =
        "fn d(x: f32) -> f32 { return dpdx(x); } fn outer(x: f32) -> f32 { return d(x) + 1.0; }";
    let e = unsupported_error(Language::Wgsl, callee, "outer", &[f(1.0)]);
    assert!(
        e.contains("'outer' calls 'd'") && e.contains("derivative"),
        "{e}"
    );
    // ... while supported functions of the same module still run.
    let p = Program::from_wgsl(&format!(
        "{callee} fn fine(x: f32) -> f32 {{ return x * 2.0; }}"
    ))
    .unwrap();
    assert_eq!(call_f32(&p, "fine", &[1.5]), 3.0);
}

#[test]
fn bad_calls_are_errors_naming_function_and_parameter() {
    let (wgsl, glsl) = programs();
    for p in [&wgsl, &glsl] {
        let e = err_of(p.call("hyp", &[f(1.0)]));
        assert!(
            e.contains("'hyp' takes 2 argument(s)") && e.contains("got 1"),
            "{e}"
        );
        let e = err_of(p.call("hyp", &[f(1.0), Value::I32(2)]));
        assert!(
            e.contains("'hyp'")
                && e.contains("argument 1 ('b') must be f32")
                && e.contains("i32 2"),
            "{e}"
        );
        let e = err_of(p.call("v_dot", &[Value::vec_f32(&[1.0, 2.0]), v3(1.0, 2.0, 3.0)]));
        assert!(
            e.contains("must be vec3<f32>") && e.contains("vec2<f32>"),
            "{e}"
        );
        let e = err_of(p.call("no_such_fn", &[]));
        assert!(
            e.contains("no function named 'no_such_fn'") && e.contains("hyp"),
            "{e}"
        );
        let e = err_of(p.call("shade", &[f(1.0), v3(0.0, 0.0, 1.0)]));
        assert!(e.contains("must be struct Light"), "{e}");
    }
}

#[test]
fn glsl_overloads_resolve_by_argument_types_and_void_results_are_errors() {
    let p = Program::from_glsl(
        "float twice_of(float x) { return 2.0 * x; }\n\
         vec2 twice_of(vec2 x) { return 2.0 * x; }\n\
         void nothing(float x) { float y = x; }\n",
    )
    .unwrap();
    assert_eq!(
        p.function_names(),
        vec!["twice_of".to_string(), "nothing".to_string()]
    );
    assert_eq!(p.call("twice_of", &[f(1.5)]).unwrap(), f(3.0));
    assert_eq!(
        p.call("twice_of", &[Value::vec_f32(&[1.0, -2.0])]).unwrap(),
        Value::vec_f32(&[2.0, -4.0])
    );
    let e = err_of(p.call("twice_of", &[Value::I32(1)]));
    assert!(e.contains("twice_of") && e.contains("i32 1"), "{e}");
    let e = err_of(p.call("nothing", &[f(1.0)]));
    assert!(e.contains("'nothing' returns no value"), "{e}");
}

#[test]
fn loop_iteration_and_call_depth_caps_stop_runaway_programs() {
    let spin = r#"
        fn spin(x: f32) -> f32 {
            var y = x;
            loop {
                y = y + 1.0;
                if (y < 0.0) { break; }
            }
            return y;
        }
        fn bounded(n: i32) -> i32 {
            var i = 0;
            loop {
                i += 2;
                continuing { break if i >= n; }
            }
            return i;
        }
    "#;
    let p = Program::from_wgsl(spin).unwrap();
    let e = err_of(p.call("spin", &[f(1.0)]));
    assert!(
        e.contains("spin") && e.contains(&format!("more than {LOOP_ITERATION_CAP}")),
        "{e}"
    );
    // break-if loops run normally, and the same loop runs if it terminates.
    assert_eq!(p.call("bounded", &[Value::I32(7)]).unwrap(), Value::I32(8));
    assert_eq!(call_f32(&p, "spin", &[-10.5]), -9.5);
    // A budget-sized loop is still allowed.
    let n = (LOOP_ITERATION_CAP as i32) - 10;
    assert_eq!(
        p.call("bounded", &[Value::I32(2 * n)]).unwrap(),
        Value::I32(2 * n)
    );

    // A call chain level0 <- level1 <- ... : allowed up to the depth cap, refused past it.
    let mut chain = String::from("fn level0(x: f32) -> f32 { return x + 1.0; }\n");
    for i in 1..(CALL_DEPTH_CAP + 5) {
        chain.push_str(&format!(
            "fn level{i}(x: f32) -> f32 {{ return level{}(x) + 1.0; }}\n",
            i - 1
        ));
    }
    let p = Program::from_wgsl(&chain).unwrap();
    let deepest_ok = CALL_DEPTH_CAP - 1;
    assert_eq!(
        call_f32(&p, &format!("level{deepest_ok}"), &[0.0]),
        CALL_DEPTH_CAP as f32
    );
    let e = err_of(p.call(&format!("level{CALL_DEPTH_CAP}"), &[f(0.0)]));
    assert!(e.contains("call depth exceeds"), "{e}");
    // The chain is named once, outermost caller first, with its middle elided.
    assert!(
        e.starts_with(&format!(
            "function 'level0' (called from 'level{CALL_DEPTH_CAP}' > "
        )),
        "{e}"
    );
    assert!(e.contains("more ...") && e.len() < 300, "{e}");

    // Recursion never reaches the evaluator: WGSL and naga's validator reject it.
    assert!(Program::from_wgsl("fn r(x: f32) -> f32 { return r(x); }").is_err());
    assert!(Program::from_glsl("float r(float x) { return x > 0.0 ? r(x - 1.0) : 0.0; }").is_err());
}

#[test]
fn bad_sources_are_reported_with_the_language() {
    let e = Program::from_wgsl("fn broken( -> f32 {")
        .unwrap_err()
        .to_string();
    assert!(e.contains("WGSL parse error"), "{e}");
    let e = Program::from_glsl("float broken( { return 1.0; }")
        .unwrap_err()
        .to_string();
    assert!(e.contains("GLSL parse error"), "{e}");
    let e = Program::from_wgsl("fn t(x: f32) -> f32 { return x + 1u; }")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("WGSL"), "{e}");
}

#[test]
fn glsl_version_lines_are_replaced_and_names_listed() {
    let body = "float twice_it(float x) { return 2.0 * x; }\n";
    for header in [
        "",
        "#version 300 es\nprecision highp float;\n",
        "#version 330 core\n",
    ] {
        let p = Program::from_glsl(&format!("{header}{body}")).unwrap();
        assert_eq!(p.function_names(), vec!["twice_it".to_string()]);
        assert_eq!(call_f32(&p, "twice_it", &[1.25]), 2.5);
    }
    // A whole shader keeps its own main (a commented-out one does not count).
    // Its globals do not stop the functions that do not use them (naga's glsl-in lists every
    // global in every function).
    let whole = "#version 330 core\nout vec4 color;\n\
                 layout(std140, binding = 0) uniform Params { float k; };\n\
                 float helper(float x) { return x + 0.5; }\n\
                 float scaled(float x) { return k * x; }\n\
                 void main() { color = vec4(helper(1.0) + scaled(2.0)); }\n";
    let p = Program::from_glsl(whole).unwrap();
    assert_eq!(
        p.function_names(),
        vec!["helper".to_string(), "scaled".to_string()]
    );
    assert_eq!(call_f32(&p, "helper", &[1.0]), 1.5);
    let e = err_of(p.call("scaled", &[f(1.0)]));
    assert!(e.contains("'scaled'") && e.contains("uniform"), "{e}");
    let commented = format!("// void main() {{ }}\n/* void main() */ {body}");
    assert_eq!(
        call_f32(&Program::from_glsl(&commented).unwrap(), "twice_it", &[3.0]),
        6.0
    );
    let (wgsl, glsl) = programs();
    let w = wgsl.function_names();
    let g = glsl.function_names();
    for name in ["v_dot", "shade", "make_light", "cf_switch", "i_div"] {
        assert!(
            w.iter().any(|n| n == name) && g.iter().any(|n| n == name),
            "{name}"
        );
    }
    assert!(!g.iter().any(|n| n == "main"));
}

#[test]
fn shared_program_is_bit_identical_in_wgsl_and_glsl() {
    let (wgsl, glsl) = programs();
    let mut compared = 0;
    let xs = [-2.5f32, -0.0, 0.0, 0.3, 1.0, 7.25, 1e20, f32::NAN];
    for &x in &xs {
        for &y in &xs {
            let cases: Vec<(&str, Vec<Value>)> = vec![
                ("v_arith", vec![v3(x, y, 1.0), v3(y, x, -3.0), f(x)]),
                ("v_normalize", vec![v3(x, y, 0.5)]),
                ("v_length", vec![v3(x, y, x)]),
                ("v_distance", vec![v3(x, y, x), v3(y, 1.0, x)]),
                ("v_reflect", vec![v3(x, y, 1.0), v3(0.0, 0.6, 0.8)]),
                ("v_mix", vec![v3(x, 0.0, y), v3(y, 1.0, x), f(0.25)]),
                ("v_select", vec![v3(x, y, 1.0), v3(y, x, 1.0)]),
                ("light_roundtrip", vec![f(x)]),
                ("cf_select", vec![f(x), f(y)]),
                ("cf_logic", vec![f(x)]),
                ("nested", vec![f(y)]),
                ("order", vec![f(x)]),
                ("cf_while", vec![f(y)]),
            ];
            for (name, args) in cases {
                let a = wgsl.call(name, &args).unwrap();
                let b = glsl.call(name, &args).unwrap();
                assert!(a.bits_eq(&b), "{name}({args:?}): WGSL {a} vs GLSL {b}");
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 64 * 13);
}

// ---------------------------------------------------------------------------------------------
// The shipped snippets (their dense-grid agreement with the f64 model is in tests/snippets.rs).

fn shipped(lang: Language) -> Program {
    let file = match lang {
        Language::Wgsl => "curvature_lighting.wgsl",
        Language::Glsl => "curvature_lighting.glsl",
    };
    // The snippets curvbake ships, at the workspace root (this crate is `crates/shader-eval`).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shader_snippets")
        .join(file);
    let src = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Program::from_source(lang, &src).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn shipped_snippets_parse_and_give_expected_values() {
    for lang in [Language::Wgsl, Language::Glsl] {
        let p = shipped(lang);
        for name in [
            "curv_diffuse_gain",
            "curv_ambient_attenuation",
            "curv_from_baked",
        ] {
            assert!(
                p.function_names().iter().any(|n| n == name),
                "{lang:?}: {name}"
            );
        }
        let gain = |c: f32, alpha: f32, mu: f32, sigma: f32| {
            call_f32(&p, "curv_diffuse_gain", &[c, alpha, mu, sigma])
        };
        // G_D = 1 + alpha exp(-(C + mu)^2 / sigma): its peak 1 + alpha at C = -mu, 1 for
        // alpha = 0, exp(-1) one "width" away.
        assert_eq!(gain(0.0, 0.5, 0.0, 1.0), 1.5);
        assert_eq!(gain(-0.3, 0.8, 0.3, 0.05), 1.8);
        assert_eq!(gain(2.0, 0.0, 0.0, 1.0), 1.0);
        assert_eq!(gain(1.0, 1.0, 0.0, 1.0), 1.0 + (-1.0f32).exp());
        assert!((gain(1.0, 1.0, 0.0, 4.0) as f64 - (1.0 + (-0.25f64).exp())).abs() < 1e-6);
        assert_eq!(gain(100.0, 1.0, 0.0, 1.0), 1.0);
        let att = |c: f32, lambda: f32, gamma: f32| {
            call_f32(&p, "curv_ambient_attenuation", &[c, lambda, gamma])
        };
        // A_A = 1 - clamp(lambda C, 0, 1)^(2 gamma).
        assert_eq!(att(0.5, 1.0, 1.0), 0.75);
        assert_eq!(att(0.25, 1.0, 0.25), 0.5);
        assert_eq!(att(0.25, 2.0, 0.5), 0.5);
        assert_eq!(att(0.0, 1.0, 1.0), 1.0);
        // A negative base would be NaN in pow(); the snippet never lets one through.
        assert_eq!(att(-5.0, 1.0, 1.0), 1.0);
        assert_eq!(att(0.5, -1.0, 0.7), 1.0);
        assert_eq!(att(1.0, 1.0, 1.0), 0.0);
        assert_eq!(att(50.0, 1.0, 0.3), 0.0);
        let baked = |h: f32, scale: f32| call_f32(&p, "curv_from_baked", &[h, scale]);
        // C = -H * scale: convex (H > 0) becomes C < 0.
        assert_eq!(baked(2.0, 0.5), -1.0);
        assert_eq!(baked(-0.25, 4.0), 1.0);
        assert_eq!(baked(3.0, 1.0), -3.0);
        assert!(baked(1e38, 1e3).is_finite() && baked(1e38, 1e3) < 0.0);
    }
}

#[test]
fn shipped_snippets_are_finite_and_bit_identical_in_wgsl_and_glsl() {
    let (wgsl, glsl) = (shipped(Language::Wgsl), shipped(Language::Glsl));
    let cs = [
        -3e38f32, -1e30, -10.0, -1.0, -0.25, -1e-30, -0.0, 0.0, 1e-40, 1e-30, 0.1, 0.5, 1.0, 2.0,
        1e30, 3e38,
    ];
    let params = [0.0f32, 1e-30, 1e-6, 0.1, 0.5, 1.0, 3.0, 1e30];
    let mut compared = 0;
    let mut check = |name: &str, args: &[f32]| {
        let a = call_f32(&wgsl, name, args);
        let b = call_f32(&glsl, name, args);
        assert!(a.is_finite(), "{name}{args:?} = {a}");
        assert_eq!(
            a.to_bits(),
            b.to_bits(),
            "{name}{args:?}: WGSL {a} vs GLSL {b}"
        );
        compared += 1;
    };
    for &c in &cs {
        for &x in &params {
            for &y in &params {
                check("curv_diffuse_gain", &[c, x, -y, y]);
                check("curv_diffuse_gain", &[c, -x, y, x]);
                check("curv_ambient_attenuation", &[c, x, y]);
                check("curv_ambient_attenuation", &[c, -x, y]);
                check("curv_from_baked", &[c, x]);
                check("curv_from_baked", &[c, -y]);
            }
        }
    }
    assert_eq!(compared, cs.len() * params.len() * params.len() * 6);
}

// ---------------------------------------------------------------------------------------------
// The GPU-semantics table, shared with tests/python/test_eval_semantics_gpu.py, which checks the
// same cases on lavapipe and llvmpipe.

/// A value of tests/eval_semantics.json: a number or "nan", "inf", "-inf", "-0".
fn table_value(v: &serde_json::Value) -> f32 {
    match v {
        serde_json::Value::Number(n) => n.as_f64().expect("number") as f32,
        serde_json::Value::String(s) => match s.as_str() {
            "nan" => f32::NAN,
            "inf" => f32::INFINITY,
            "-inf" => f32::NEG_INFINITY,
            "-0" => -0.0,
            other => panic!("bad table value {other}"),
        },
        other => panic!("bad table value {other}"),
    }
}

#[test]
fn gpu_semantics_table_cases_give_the_expected_values_in_both_languages() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/eval_semantics.json");
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let cases = table["cases"].as_array().unwrap();
    assert!(cases.len() >= 50, "{} cases", cases.len());
    let mut wgsl = String::new();
    let mut glsl = String::new();
    for (i, case) in cases.iter().enumerate() {
        if let Some(e) = case["wgsl"].as_str() {
            wgsl.push_str(&format!(
                "fn case{i}(a: f32, b: f32, c: f32) -> f32 {{ return {e}; }}\n"
            ));
        }
        if let Some(e) = case["glsl"].as_str() {
            glsl.push_str(&format!(
                "float case{i}(float a, float b, float c) {{ return {e}; }}\n"
            ));
        }
    }
    let wgsl = Program::from_wgsl(&wgsl).unwrap();
    let glsl = Program::from_glsl(&glsl).unwrap();
    let mut checked = 0;
    for (i, case) in cases.iter().enumerate() {
        let name = case["name"].as_str().unwrap();
        let args: Vec<f32> = case["args"]
            .as_array()
            .unwrap()
            .iter()
            .map(table_value)
            .collect();
        let want = table_value(&case["expect"]);
        let mut results = Vec::new();
        for (lang, p) in [("wgsl", &wgsl), ("glsl", &glsl)] {
            if case[lang].is_null() {
                continue;
            }
            let got = call_f32(p, &format!("case{i}"), &args);
            let ok = if want.is_nan() {
                got.is_nan()
            } else {
                got.to_bits() == want.to_bits()
            };
            assert!(
                ok,
                "{name} ({lang}, {args:?}): got {got:e}, table says {want:e}"
            );
            results.push(got);
            checked += 1;
        }
        if let [a, b] = results[..] {
            assert_eq!(a.to_bits(), b.to_bits(), "{name}: WGSL and GLSL differ");
        }
    }
    assert!(checked >= 95, "{checked}");
}

// ---------------------------------------------------------------------------------------------
// Matrices and fixed-size arrays.

const MATRIX_WGSL: &str = r#"
const WEIGHTS = array<f32, 4>(0.5, 0.25, 2.0, 4.0);
struct Kernel { taps: array<vec2<f32>, 2>, gain: f32 }

fn m_vec(a: vec2<f32>, b: vec2<f32>, v: vec2<f32>) -> vec2<f32> { return mat2x2<f32>(a, b) * v; }
fn v_mat(a: vec2<f32>, b: vec2<f32>, v: vec2<f32>) -> vec2<f32> { return v * mat2x2<f32>(a, b); }
fn m_mat(a: vec2<f32>, b: vec2<f32>, c: vec2<f32>, d: vec2<f32>) -> mat2x2<f32> {
    return mat2x2<f32>(a, b) * mat2x2<f32>(c, d);
}
fn m_sum(a: vec2<f32>, b: vec2<f32>, s: f32) -> mat2x2<f32> {
    let m = mat2x2<f32>(a, b);
    return m + m * s - 2.0 * m;
}
fn m_tbn(t: vec3<f32>, b: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> { return mat3x3<f32>(t, b, n) * v; }
fn m_rect(a: vec3<f32>, b: vec3<f32>, v: vec2<f32>) -> vec3<f32> { return mat2x3<f32>(a, b) * v; }
fn m_transpose(a: vec3<f32>, b: vec3<f32>) -> mat3x2<f32> { return transpose(mat2x3<f32>(a, b)); }
fn m_det2(a: vec2<f32>, b: vec2<f32>) -> f32 { return determinant(mat2x2<f32>(a, b)); }
fn m_det3(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 { return determinant(mat3x3<f32>(a, b, c)); }
fn m_det4(a: vec4<f32>, b: vec4<f32>, c: vec4<f32>, d: vec4<f32>) -> f32 {
    return determinant(mat4x4<f32>(a, b, c, d));
}
fn m_store(x: f32) -> mat2x2<f32> {
    var m = mat2x2<f32>();
    m[1][0] = x;
    m[0] = vec2<f32>(1.0, 2.0);
    return m;
}
fn m_index(a: vec2<f32>, b: vec2<f32>, i: i32) -> vec2<f32> { let m = mat2x2<f32>(a, b); return m[i]; }

fn a_sum(n: i32) -> f32 {
    var s = 0.0;
    for (var i = 0; i < n; i++) {
        s += WEIGHTS[i];
    }
    return s;
}
fn a_local(x: f32, i: i32) -> f32 {
    var xs = array<f32, 3>(x, 2.0 * x, 3.0 * x);
    xs[1] = -1.0;
    return xs[i];
}
fn a_zero(i: i32) -> f32 { var xs: array<f32, 5>; xs[4] = 9.0; return xs[i]; }
fn a_kernel(k: Kernel) -> f32 { return (k.taps[0].y + k.taps[1].x) * k.gain; }
fn a_make(x: f32) -> Kernel {
    var k: Kernel;
    k.taps[1] = vec2<f32>(x, -x);
    k.gain = 3.0;
    return k;
}
"#;

const MATRIX_GLSL: &str = r#"
const float WEIGHTS[4] = float[4](0.5, 0.25, 2.0, 4.0);
struct Kernel { vec2 taps[2]; float gain; };

vec2 m_vec(vec2 a, vec2 b, vec2 v) { return mat2(a, b) * v; }
vec2 v_mat(vec2 a, vec2 b, vec2 v) { return v * mat2(a, b); }
mat2 m_mat(vec2 a, vec2 b, vec2 c, vec2 d) { return mat2(a, b) * mat2(c, d); }
mat2 m_sum(vec2 a, vec2 b, float s) {
    mat2 m = mat2(a, b);
    return m + m * s - 2.0 * m;
}
vec3 m_tbn(vec3 t, vec3 b, vec3 n, vec3 v) { return mat3(t, b, n) * v; }
vec3 m_rect(vec3 a, vec3 b, vec2 v) { return mat2x3(a, b) * v; }
mat3x2 m_transpose(vec3 a, vec3 b) { return transpose(mat2x3(a, b)); }
float m_det2(vec2 a, vec2 b) { return determinant(mat2(a, b)); }
float m_det3(vec3 a, vec3 b, vec3 c) { return determinant(mat3(a, b, c)); }
float m_det4(vec4 a, vec4 b, vec4 c, vec4 d) { return determinant(mat4(a, b, c, d)); }
mat2 m_store(float x) {
    mat2 m = mat2(0.0);
    m[1][0] = x;
    m[0] = vec2(1.0, 2.0);
    return m;
}
vec2 m_index(vec2 a, vec2 b, int i) { mat2 m = mat2(a, b); return m[i]; }

float a_sum(int n) {
    float s = 0.0;
    for (int i = 0; i < n; i++) {
        s += WEIGHTS[i];
    }
    return s;
}
float a_local(float x, int i) {
    float xs[3] = float[3](x, 2.0 * x, 3.0 * x);
    xs[1] = -1.0;
    return xs[i];
}
float a_kernel(Kernel k) { return (k.taps[0].y + k.taps[1].x) * k.gain; }
"#;

fn v2(x: f32, y: f32) -> Value {
    Value::vec_f32(&[x, y])
}

fn v4(x: f32, y: f32, z: f32, w: f32) -> Value {
    Value::vec_f32(&[x, y, z, w])
}

fn matrix_programs() -> (Program, Program) {
    (
        Program::from_wgsl(MATRIX_WGSL).expect("matrix WGSL"),
        Program::from_glsl(MATRIX_GLSL).expect("matrix GLSL"),
    )
}

#[test]
fn matrices_multiply_transpose_and_take_determinants_column_major() {
    let (wgsl, glsl) = matrix_programs();
    for p in [&wgsl, &glsl] {
        let c = |n: &str, a: &[Value]| p.call(n, a).unwrap();
        // Columns a = (1, 2), b = (3, 4): M = [[1, 3], [2, 4]] (rows), M v = v.x a + v.y b.
        let (a, b) = (v2(1.0, 2.0), v2(3.0, 4.0));
        assert_f32s(
            &c("m_vec", &[a.clone(), b.clone(), v2(5.0, 6.0)]),
            &[23.0, 34.0],
            "M v",
        );
        assert_f32s(
            &c("v_mat", &[a.clone(), b.clone(), v2(5.0, 6.0)]),
            &[17.0, 39.0],
            "v M",
        );
        // [[1, 3], [2, 4]] * [[5, 7], [6, 8]] = [[23, 31], [34, 46]], as columns.
        let mm = c("m_mat", &[a.clone(), b.clone(), v2(5.0, 6.0), v2(7.0, 8.0)]);
        assert_eq!(mm, Value::Matrix(vec![v2(23.0, 34.0), v2(31.0, 46.0)]));
        let s = 0.75f32;
        let want: Vec<f32> = [1.0f32, 2.0, 3.0, 4.0]
            .iter()
            .map(|&x| x + x * s - 2.0 * x)
            .collect();
        assert_f32s(
            &c("m_sum", &[a.clone(), b.clone(), f(s)]),
            &want,
            "M + M s - 2 M",
        );
        // A TBN basis maps tangent-space (x, y, z) to x t + y b + z n.
        let (t, bt, n) = (v3(0.0, 0.0, -1.0), v3(0.0, 1.0, 0.0), v3(1.0, 0.0, 0.0));
        assert_f32s(
            &c("m_tbn", &[t, bt, n, v3(2.0, 3.0, 4.0)]),
            &[4.0, 3.0, -2.0],
            "TBN",
        );
        assert_f32s(
            &c(
                "m_rect",
                &[v3(1.0, 2.0, 3.0), v3(4.0, 5.0, 6.0), v2(1.0, -1.0)],
            ),
            &[-3.0, -3.0, -3.0],
            "mat2x3 * vec2",
        );
        assert_eq!(
            c("m_transpose", &[v3(1.0, 2.0, 3.0), v3(4.0, 5.0, 6.0)]),
            Value::Matrix(vec![v2(1.0, 4.0), v2(2.0, 5.0), v2(3.0, 6.0)])
        );
        assert_eq!(c("m_det2", &[a.clone(), b.clone()]), f(-2.0));
        let (x, y, z) = (v3(2.0, 0.0, 1.0), v3(1.0, 3.0, 2.0), v3(1.0, 1.0, 1.0));
        // Columns (2,0,1), (1,3,2), (1,1,1) are rows (2,1,1), (0,3,1), (1,2,1):
        // 2 (3 - 2) - 1 (0 - 1) + 1 (0 - 3) = 0.
        assert_eq!(c("m_det3", &[x, y, z]), f(0.0));
        assert_eq!(
            c(
                "m_det3",
                &[v3(1.0, 0.0, 0.0), v3(0.0, 2.0, 0.0), v3(5.0, 7.0, 3.0)]
            ),
            f(6.0)
        );
        let det4 = c(
            "m_det4",
            &[
                v4(1.0, 0.0, 2.0, -1.0),
                v4(3.0, 0.0, 0.0, 5.0),
                v4(2.0, 1.0, 4.0, -3.0),
                v4(1.0, 0.0, 5.0, 0.0),
            ],
        );
        // Rows (1,3,2,1), (0,0,1,0), (2,0,4,5), (-1,5,-3,0); expanding along row 2 gives
        // -det[(1,3,1), (2,0,5), (-1,5,0)] = -(1(0-25) - 3(0+5) + 1(10-0)) = 30.
        assert_eq!(det4, f(30.0));
        assert_eq!(
            c("m_store", &[f(7.0)]),
            Value::Matrix(vec![v2(1.0, 2.0), v2(7.0, 0.0)])
        );
        assert_eq!(c("m_index", &[a.clone(), b.clone(), Value::I32(1)]), b);
        let e = err_of(p.call("m_index", &[a.clone(), b.clone(), Value::I32(2)]));
        assert!(e.contains("m_index") && e.contains("out of range"), "{e}");
        // Matrix arguments are checked like any other.
        let e = err_of(p.call("m_det2", &[a.clone(), v3(1.0, 2.0, 3.0)]));
        assert!(e.contains("must be vec2<f32>"), "{e}");
    }
}

#[test]
fn fixed_size_arrays_index_store_and_pass_in_structs() {
    let (wgsl, glsl) = matrix_programs();
    for p in [&wgsl, &glsl] {
        let ci = |n: &str, i: i32| p.call(n, &[Value::I32(i)]).unwrap();
        assert_eq!(ci("a_sum", 0), f(0.0));
        assert_eq!(ci("a_sum", 2), f(0.75));
        assert_eq!(ci("a_sum", 4), f(6.75));
        let e = err_of(p.call("a_sum", &[Value::I32(5)]));
        assert!(
            e.contains("a_sum") && e.contains("index 4 out of range 0..4"),
            "{e}"
        );
        let local = |x: f32, i: i32| p.call("a_local", &[f(x), Value::I32(i)]).unwrap();
        assert_eq!(local(1.5, 0), f(1.5));
        assert_eq!(local(1.5, 1), f(-1.0));
        assert_eq!(local(1.5, 2), f(4.5));
        let kernel = p
            .make_struct(
                "Kernel",
                &[
                    ("gain", f(2.0)),
                    ("taps", Value::Array(vec![v2(1.0, 2.0), v2(3.0, 4.0)])),
                ],
            )
            .unwrap();
        assert_eq!(p.call("a_kernel", &[kernel]).unwrap(), f(10.0));
        let e = p
            .make_struct(
                "Kernel",
                &[("gain", f(2.0)), ("taps", Value::Array(vec![v2(1.0, 2.0)]))],
            )
            .unwrap_err();
        assert!(
            e.to_string().contains("'taps' must be array<vec2<f32>, 2>"),
            "{e}"
        );
    }
    assert_eq!(wgsl.call("a_zero", &[Value::I32(4)]).unwrap(), f(9.0));
    assert_eq!(wgsl.call("a_zero", &[Value::I32(0)]).unwrap(), f(0.0));
    let k = wgsl.call("a_make", &[f(1.5)]).unwrap();
    assert_eq!(
        wgsl.field(&k, "Kernel", "taps").unwrap(),
        &Value::Array(vec![v2(0.0, 0.0), v2(1.5, -1.5)])
    );
    assert_eq!(wgsl.field(&k, "Kernel", "gain").unwrap(), &f(3.0));
}

#[test]
fn matrix_and_array_programs_are_bit_identical_in_wgsl_and_glsl() {
    let (wgsl, glsl) = matrix_programs();
    let xs = [-2.5f32, -0.0, 0.1, 1.0, 3.7, 1e20, f32::NAN];
    let mut compared = 0;
    for &x in &xs {
        for &y in &xs {
            let cases: Vec<(&str, Vec<Value>)> = vec![
                ("m_vec", vec![v2(x, y), v2(y, 0.3), v2(1.7, x)]),
                ("v_mat", vec![v2(x, y), v2(y, 0.3), v2(1.7, x)]),
                ("m_mat", vec![v2(x, y), v2(y, 0.3), v2(1.7, x), v2(0.9, y)]),
                ("m_sum", vec![v2(x, y), v2(y, 0.3), f(x)]),
                (
                    "m_tbn",
                    vec![v3(x, y, 0.2), v3(y, 0.3, x), v3(0.1, x, y), v3(x, 1.0, y)],
                ),
                ("m_det3", vec![v3(x, y, 0.2), v3(y, 0.3, x), v3(0.1, x, y)]),
                (
                    "m_det4",
                    vec![
                        v4(x, y, 0.2, 1.0),
                        v4(y, 0.3, x, 2.0),
                        v4(0.1, x, y, 3.0),
                        v4(x, 1.0, y, 0.5),
                    ],
                ),
                ("a_local", vec![f(x), Value::I32(2)]),
            ];
            for (name, args) in cases {
                let a = wgsl.call(name, &args).unwrap();
                let b = glsl.call(name, &args).unwrap();
                assert!(a.bits_eq(&b), "{name}({args:?}): WGSL {a} vs GLSL {b}");
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 49 * 8);
}

#[test]
fn programs_are_shareable_across_threads_with_identical_results() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Program>();
    assert_send_sync::<Value>();
    // One parsed program serves many threads (e.g. a rayon grid); no call mutates it.
    let (wgsl, _) = programs();
    let one = wgsl.call("light_roundtrip", &[f(0.37)]).unwrap();
    let results: Vec<Value> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| s.spawn(|| wgsl.call("light_roundtrip", &[f(0.37)]).unwrap()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(results.iter().all(|r| r.bits_eq(&one)));
}

#[test]
fn private_globals_are_per_call_state_starting_from_their_initialisers() {
    let wgsl = Program::from_wgsl(
        "var<private> counter: f32 = 1.0;\n\
         var<private> table: array<f32, 3> = array<f32, 3>(0.5, 1.5, 2.5);\n\
         var<private> unset: vec2<f32>;\n\
         fn bump(by: f32) { counter += by; }\n\
         fn bump_ptr(p: ptr<private, f32>) { *p = *p * 2.0; }\n\
         fn run(x: f32, i: i32) -> f32 {\n\
             bump(x);\n\
             bump_ptr(&counter);\n\
             table[i] = table[i] + counter;\n\
             unset.y = 4.0;\n\
             return table[i] + unset.x + unset.y;\n\
         }",
    )
    .unwrap();
    // counter = (1 + 2) * 2 = 6; table[1] = 1.5 + 6; + 0 + 4.
    let run = |x: f32, i: i32| wgsl.call("run", &[f(x), Value::I32(i)]).unwrap();
    assert_eq!(run(2.0, 1), f(11.5));
    // Every call is a fresh invocation: the same answer again, not an accumulated one.
    assert_eq!(run(2.0, 1), f(11.5));
    assert_eq!(run(0.5, 2), f(2.5 + 3.0 + 4.0));
    let e = err_of(wgsl.call("run", &[f(1.0), Value::I32(3)]));
    assert!(
        e.contains("'run'") && e.contains("index 3 out of range 0..3"),
        "{e}"
    );

    // GLSL globals without `const` are private in naga's IR.
    let glsl = Program::from_glsl(
        "vec3 LUMA = vec3(0.25, 0.5, 0.125);\n\
         float state;\n\
         float luma(vec3 c) { return dot(c, LUMA); }\n\
         float accumulate(float x) { state += x; state += x; return state; }\n",
    )
    .unwrap();
    assert_eq!(glsl.call("luma", &[v3(4.0, 2.0, 8.0)]).unwrap(), f(3.0));
    assert_eq!(glsl.call("accumulate", &[f(1.25)]).unwrap(), f(2.5));
    assert_eq!(glsl.call("accumulate", &[f(1.25)]).unwrap(), f(2.5));
}
