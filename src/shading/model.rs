//! The curvature lighting model (Seipel, Liu, Ericsson) in f64: the reference the snippets are
//! checked against.
//!
//! Paper form, with `C` positive in concave regions:
//! - diffuse gain `G_D(C) = 1 + alpha * exp(-(C + mu)^2 / sigma)` scales the Lambert term;
//! - ambient attenuation `A_A(C) = 1 - (lambda * C)^(2 * gamma)` scales the ambient term;
//! - specular is unchanged: `shaded = ambient * A_A + diffuse * G_D * max(dot(N, L), 0) + specular`.
//!
//! Safe form (what this file and both snippets compute, operation for operation, so that every
//! output is finite for every finite input in f32 on any GPU):
//! - `G_D`: `s = sqrt(max(sigma, SIGMA_MIN))`, `r = clamp(C/2 + mu/2, -5 s, 5 s) / s`,
//!   `G_D = 1 + alpha * exp(-4 r^2)`. `4 r^2 = (C + mu)^2 / sigma`, so this is the paper's value
//!   for `sigma >= SIGMA_MIN` except that the exponent is floored at -100 (a change below
//!   `3.8e-44 * |alpha|`). Halving before adding keeps `C + mu` from overflowing; the clamp keeps
//!   `(C + mu)^2` from overflowing and `exp` from underflowing into denormals.
//! - `A_A`: `x = clamp(lambda * C, 0, 1)` (with `C` first clamped to [-1, 1] when `|lambda| > 1`,
//!   which leaves `x` unchanged and keeps the product finite), `A_A = 1` when `x < X_MIN`, else
//!   `max(1 - x^(2 * max(gamma, GAMMA_MIN)), 0)`. So `A_A = 1` where `lambda * C <= 0`, `0` where
//!   `lambda * C >= 1`, the paper's value in between. GPUs leave `pow` undefined for a negative or
//!   zero base (lavapipe/llvmpipe return NaN), hence the clamp and the `X_MIN` cut, which also
//!   makes the result independent of denormal flushing.
//! - `C = curv_from_baked(H, scale) = -H * scale`, saturated at `+-C_MAX`.

use super::effects::{AmbientAttenuation, DiffuseGain, Effects};

/// `sigma` is raised to at least this before use (a zero or negative bell width has no meaning).
pub const SIGMA_MIN: f64 = 1e-6;
/// `gamma` is raised to at least this before use; `gamma <= 0` would make `A_A` <= 0 or infinite.
pub const GAMMA_MIN: f64 = 1e-3;
/// `lambda * C` below this counts as 0 (`A_A = 1`): keeps `pow` away from 0 and denormals.
/// 1e-37 is inside the range GLSL ES 3.00 guarantees for highp (2^-126..2^126).
pub const X_MIN: f64 = 1e-37;
/// `curv_from_baked` saturates at +-this (below 2^126, GLSL ES highp's guaranteed range).
pub const C_MAX: f64 = 1e37;
/// Floor of `G_D`'s exponent: `|r| <= R_MAX` so `exp(-4 r^2) >= exp(-100)`.
pub const R_MAX: f64 = 5.0;

/// The model's `C` (positive in concave regions) from a baked mean curvature `h` (positive on
/// convex regions) and the bake's normalisation `scale`: `-h * scale`, saturated at `+-C_MAX`
/// without an overflowing product. Cost: a few flops.
pub fn curv_from_baked(h: f64, scale: f64) -> f64 {
    let bound = C_MAX / scale.abs().max(1.0);
    -(h.clamp(-bound, bound) * scale)
}

/// The mean curvature `H` a curvature map texel decodes to: `r * k[0] + g * k[1] + k[2]`
/// (`texel`: the sampled red and green; `k`: the map's recorded coefficients, see
/// `texture::encode`), in the safe form: the channels saturated to [0, 1], each coefficient
/// clamped to `+-C_MAX`, so the result is finite for finite inputs. Cost: a few flops.
pub fn map_decode(texel: [f64; 2], k: [f64; 3]) -> f64 {
    let t = texel.map(|x| if x > 0.0 { x.min(1.0) } else { 0.0 });
    let w = k.map(|x| x.clamp(-C_MAX, C_MAX));
    t[0] * w[0] + t[1] * w[1] + w[2]
}

/// Diffuse gain `G_D(C) = 1 + alpha * exp(-(C + mu)^2 / sigma)` in the safe form (module docs):
/// `sigma` guarded to `>= SIGMA_MIN`, exponent floored at -100. Finite for finite inputs.
pub fn diffuse_gain(c: f64, alpha: f64, mu: f64, sigma: f64) -> f64 {
    let s = sigma.max(SIGMA_MIN).sqrt();
    let r = (0.5 * c + 0.5 * mu).clamp(-R_MAX * s, R_MAX * s) / s;
    1.0 + alpha * (-4.0 * r * r).exp()
}

/// Ambient attenuation `A_A(C) = 1 - clamp(lambda * C, 0, 1)^(2 * gamma)` in the safe form
/// (module docs): 1 for `lambda * C < X_MIN`, 0 for `lambda * C >= 1`, `gamma` guarded to
/// `>= GAMMA_MIN`. Result in [0, 1] for finite inputs.
pub fn ambient_attenuation(c: f64, lambda: f64, gamma: f64) -> f64 {
    let cc = if lambda.abs() > 1.0 {
        c.clamp(-1.0, 1.0)
    } else {
        c
    };
    let x = (lambda * cc).clamp(0.0, 1.0);
    if x < X_MIN {
        1.0
    } else {
        // The max is a no-op here (x <= 1); the snippets need it where a GPU's pow(x ~ 1, y)
        // overshoots 1 within its error bound.
        (1.0 - x.powf(2.0 * gamma.max(GAMMA_MIN))).max(0.0)
    }
}

/// The standard (Blinn-Phong-style) combination without curvature:
/// `ambient + diffuse * max(dot(n, l), 0) + specular`, per channel. `n`, `l` unit vectors.
pub fn standard(
    n: [f64; 3],
    l: [f64; 3],
    ambient: [f64; 3],
    diffuse: [f64; 3],
    specular: [f64; 3],
) -> [f64; 3] {
    let ndl = lambert(n, l);
    std::array::from_fn(|i| ambient[i] + diffuse[i] * ndl + specular[i])
}

/// Shaded colour with only the effects `effects` calls for:
/// `ambient * A_A(c) + diffuse * (G_D(c) * max(dot(n, l), 0)) + specular`, with `A_A` (resp.
/// `G_D`) left out, not set to 1, when not called for; so a material that calls for none shades
/// exactly (bit for bit) as [`standard`]. Same operation order as the snippets' `curv_shade`.
pub fn shade(
    c: f64,
    n: [f64; 3],
    l: [f64; 3],
    ambient: [f64; 3],
    diffuse: [f64; 3],
    specular: [f64; 3],
    effects: &Effects,
) -> [f64; 3] {
    let ndl = lambert(n, l);
    let gd = effects
        .diffuse_gain
        .map(|DiffuseGain { alpha, mu, sigma }| diffuse_gain(c, alpha, mu, sigma));
    let aa = effects
        .ambient_attenuation
        .map(|AmbientAttenuation { lambda, gamma }| ambient_attenuation(c, lambda, gamma));
    std::array::from_fn(|i| {
        let a = match aa {
            Some(aa) => ambient[i] * aa,
            None => ambient[i],
        };
        let d = match gd {
            Some(gd) => diffuse[i] * (gd * ndl),
            None => diffuse[i] * ndl,
        };
        a + d + specular[i]
    })
}

/// `max(dot(n, l), 0)`, summed in the order x, y, z like a shader's `dot`.
fn lambert(n: [f64; 3], l: [f64; 3]) -> f64 {
    (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Paper formula, straight from the text, for comparison where it is defined.
    fn paper_gd(c: f64, alpha: f64, mu: f64, sigma: f64) -> f64 {
        1.0 + alpha * (-(c + mu).powi(2) / sigma).exp()
    }
    fn paper_aa(c: f64, lambda: f64, gamma: f64) -> f64 {
        1.0 - (lambda * c).powf(2.0 * gamma)
    }

    #[test]
    fn safe_form_equals_paper_where_paper_is_defined() {
        for &c in &[-3.0, -0.7, 0.0, 0.3, 1.1, 4.0, 9.5] {
            for &(alpha, mu, sigma) in &[(0.5, -2.0, 4.0), (1.5, 0.3, 0.05), (-0.8, 1.0, 10.0)] {
                let (a, b) = (
                    diffuse_gain(c, alpha, mu, sigma),
                    paper_gd(c, alpha, mu, sigma),
                );
                assert!(
                    (a - b).abs() <= 1e-14 * b.abs().max(1.0),
                    "G_D({c}) {a} vs {b}"
                );
            }
            for &(lambda, gamma) in &[(0.1, 1.0), (0.25, 0.5), (0.2, 2.7)] {
                let x = lambda * c;
                if x > 0.0 && x < 1.0 {
                    let (a, b) = (
                        ambient_attenuation(c, lambda, gamma),
                        paper_aa(c, lambda, gamma),
                    );
                    assert!((a - b).abs() <= 1e-14, "A_A({c}) {a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn ambient_attenuation_edges() {
        // lambda*C <= 0 -> 1 (where the paper's pow of a negative base is undefined on GPUs).
        assert_eq!(ambient_attenuation(-5.0, 0.1, 1.5), 1.0);
        assert_eq!(ambient_attenuation(0.0, 0.1, 1.5), 1.0);
        assert_eq!(ambient_attenuation(5.0, 0.0, 1.5), 1.0);
        // lambda*C >= 1 -> 0 exactly.
        assert_eq!(ambient_attenuation(10.0, 0.1, 1.5), 0.0);
        assert_eq!(ambient_attenuation(1e30, 1e30, 0.7), 0.0);
        assert_eq!(ambient_attenuation(-1e30, -1e30, 0.7), 0.0);
        // gamma <= 0 is guarded to GAMMA_MIN, not a division by zero or a value > 1.
        let g0 = ambient_attenuation(5.0, 0.1, 0.0);
        assert_eq!(g0, ambient_attenuation(5.0, 0.1, GAMMA_MIN));
        assert_eq!(ambient_attenuation(5.0, 0.1, -3.0), g0);
        assert!((0.0..=1.0).contains(&g0));
        // Below X_MIN counts as zero.
        assert_eq!(ambient_attenuation(1e-38, 1.0, 1e-3), 1.0);
        assert!(ambient_attenuation(1e-36, 1.0, 1e-3) < 0.2);
    }

    #[test]
    fn diffuse_gain_edges() {
        // alpha 0 -> exactly 1, whatever C.
        for &c in &[-1e38, -1.0, 0.0, 2.0, 1e38] {
            assert_eq!(diffuse_gain(c, 0.0, -2.0, 4.0), 1.0);
        }
        // Peak at C = -mu, exactly 1 + alpha.
        assert_eq!(diffuse_gain(2.0, 0.75, -2.0, 4.0), 1.75);
        // sigma <= 0 is guarded to SIGMA_MIN: a very narrow bell, never NaN.
        assert_eq!(diffuse_gain(2.0, 0.75, -2.0, 0.0), 1.75);
        assert_eq!(
            diffuse_gain(2.1, 0.75, -2.0, -1.0),
            1.0 + 0.75 * (-100.0f64).exp()
        );
        // Huge C, mu of the same sign: no overflow in C + mu.
        let g = diffuse_gain(f32::MAX as f64 * 1e270, 2.0, f32::MAX as f64 * 1e270, 1e-6);
        assert!(g.is_finite() && (g - 1.0).abs() < 1e-40);
    }

    #[test]
    fn curv_from_baked_flips_sign_and_saturates() {
        assert_eq!(curv_from_baked(0.5, 2.0), -1.0);
        assert_eq!(curv_from_baked(-0.25, 4.0), 1.0);
        // Saturation: |C| <= C_MAX up to the rounding of C_MAX / |scale| * scale.
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-15 * y.abs();
        assert!(near(curv_from_baked(1e30, 1e30), -C_MAX));
        assert!(near(curv_from_baked(-1e30, 1e30), C_MAX));
        assert!((curv_from_baked(1e30, 1e-10) + 1e20).abs() < 1e6);
    }

    #[test]
    fn no_effects_is_the_standard_model_bit_for_bit() {
        let (n, l) = ([0.0, 0.6, 0.8], [0.48, 0.6, 0.64]);
        let (a, d, s) = ([0.1, 0.2, 0.3], [0.7, 0.5, 0.3], [0.05, 0.05, 0.06]);
        for &c in &[-2.0, 0.0, 1.7] {
            assert_eq!(
                shade(c, n, l, a, d, s, &Effects::default()),
                standard(n, l, a, d, s)
            );
        }
        // Neutral parameters (alpha 0, lambda 0) also give the standard model exactly.
        let neutral = Effects {
            diffuse_gain: Some(DiffuseGain {
                alpha: 0.0,
                mu: 1.0,
                sigma: 2.0,
            }),
            ambient_attenuation: Some(AmbientAttenuation {
                lambda: 0.0,
                gamma: 1.0,
            }),
        };
        assert_eq!(shade(1.3, n, l, a, d, s, &neutral), standard(n, l, a, d, s));
        // And a light behind the surface leaves only ambient * A_A + specular.
        let full = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
        let back = shade(3.0, n, [0.0, -0.6, -0.8], a, d, s, &full);
        let aa = ambient_attenuation(3.0, full.ambient_attenuation.unwrap().lambda, 1.0);
        assert_eq!(back[0], a[0] * aa + s[0]);
    }

    #[test]
    fn finite_for_extreme_finite_inputs() {
        let vals = [
            -f64::MAX,
            -1e300,
            -3.4e38,
            -1e19,
            -1.0,
            -1e-300,
            0.0,
            1e-300,
            1e-6,
            1.0,
            1e19,
            3.4e38,
            f64::MAX,
        ];
        for &c in &vals {
            for &p in &vals {
                for &q in &vals {
                    assert!(
                        diffuse_gain(c, 1.0, p, q).is_finite(),
                        "G_D({c}, 1, {p}, {q})"
                    );
                    let a = ambient_attenuation(c, p, q);
                    assert!((0.0..=1.0).contains(&a), "A_A({c}, {p}, {q}) = {a}");
                    assert!(curv_from_baked(c, p).is_finite());
                }
            }
        }
    }
}
