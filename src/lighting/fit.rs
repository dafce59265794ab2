//! Weighted least-squares fits of the lighting model to ray-traced references, over plain
//! slices `(C, reference, weight)`:
//! - `k * A_A(C; lambda, gamma)` to ambient occlusion ([`fit_ambient`]);
//! - `G_D(C; alpha, mu, sigma)` to the inscattering gain ([`fit_gain`]).
//!
//! Both models are linear in one parameter (`k`, `alpha`) once the other two are fixed, so
//! that one is solved in closed form (variable projection) and the two nonlinear ones are
//! searched: a coarse grid on an evenly strided subsample, then Nelder-Mead on all points.
//! The functions evaluated are `shading::model`'s safe forms, so the parameters apply to
//! the shaders exactly as written. The best constant is inside both families (`lambda = 0`;
//! `sigma` so wide the bell is flat), and the fit keeps whichever is better, so its RMS is
//! never above the constant's. Every returned value is finite.

use crate::shading::model::{ambient_attenuation, diffuse_gain};

/// Weighted RMS `sqrt(sum w (p - r)^2 / sum w)`; 0 when the weights sum to 0.
pub fn weighted_rms(pred: &[f64], reference: &[f64], w: &[f64]) -> f64 {
    let (mut s, mut sw) = (0.0, 0.0);
    for ((p, r), w) in pred.iter().zip(reference).zip(w) {
        s += w * (p - r) * (p - r);
        sw += w;
    }
    if sw > 0.0 {
        (s / sw).sqrt()
    } else {
        0.0
    }
}

/// The best constant `sum w r / sum w` and its weighted RMS.
pub fn best_constant(reference: &[f64], w: &[f64]) -> (f64, f64) {
    let sw: f64 = w.iter().sum();
    if sw <= 0.0 {
        return (1.0, 0.0);
    }
    let m = reference.iter().zip(w).map(|(r, w)| r * w).sum::<f64>() / sw;
    (m, weighted_rms(&vec![m; reference.len()], reference, w))
}

/// A fitted `k * A_A(C; lambda, gamma)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbientFit {
    /// Curvature scale `lambda` of `A_A`.
    pub lambda: f64,
    /// Exponent `gamma` of `A_A`.
    pub gamma: f64,
    /// Ambient scale `k` (folds into the ambient colour).
    pub k: f64,
    /// Weighted RMS of the fit against the reference AO.
    pub rms: f64,
    /// The best constant (the AO's weighted mean).
    pub constant: f64,
    /// Weighted RMS of that constant.
    pub constant_rms: f64,
}

/// A fitted `G_D(C; alpha, mu, sigma)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainFit {
    /// Amplitude `alpha` of `G_D`.
    pub alpha: f64,
    /// Centre offset `mu` of `G_D`.
    pub mu: f64,
    /// Width `sigma` of `G_D`.
    pub sigma: f64,
    /// Weighted RMS of the fit against the reference gain.
    pub rms: f64,
    /// The best constant gain.
    pub constant: f64,
    /// Weighted RMS of that constant.
    pub constant_rms: f64,
}

/// Points the grid stage uses at most (an evenly strided subsample).
const GRID_POINTS: usize = 4096;
/// Points the Nelder-Mead stage uses at most; the linear parameter and the RMS are then
/// computed on all points. The subsample's optimum is within the Monte-Carlo noise of the
/// references, at a fraction of the cost on 10^5-10^6 vertices.
const REFINE_POINTS: usize = 32768;

struct Data<'a> {
    c: &'a [f64],
    r: &'a [f64],
    w: &'a [f64],
}

/// An owned subsample of a [`Data`] ([`Data::strided`]); [`Sample::data`] views it.
struct Sample {
    c: Vec<f64>,
    r: Vec<f64>,
    w: Vec<f64>,
}

impl Sample {
    fn data(&self) -> Data<'_> {
        Data {
            c: &self.c,
            r: &self.r,
            w: &self.w,
        }
    }
}

impl Data<'_> {
    /// Every `step`-th point, at most about `limit` of them.
    fn strided(&self, limit: usize) -> Sample {
        let step = self.c.len().div_ceil(limit).max(1);
        let pick = |v: &[f64]| v.iter().step_by(step).copied().collect::<Vec<_>>();
        Sample {
            c: pick(self.c),
            r: pick(self.r),
            w: pick(self.w),
        }
    }
}

/// Residual sum of squares of `s * f + offset` against `r` with the optimal `s`
/// (`f` from `basis`), and that `s`. With `sum w f^2 = 0` the scale is 0.
fn project(d: &Data, offset: f64, basis: impl Fn(f64) -> f64) -> (f64, f64) {
    let (mut ff, mut fr, mut rr) = (0.0, 0.0, 0.0);
    for ((&c, &r), &w) in d.c.iter().zip(d.r).zip(d.w) {
        let f = basis(c);
        let y = r - offset;
        ff += w * f * f;
        fr += w * f * y;
        rr += w * y * y;
    }
    if ff > 0.0 {
        ((rr - fr * fr / ff).max(0.0), fr / ff)
    } else {
        (rr, 0.0)
    }
}

/// Weighted quantile `q` in [0, 1] of `c` (nearest rank on the sorted values).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Fits `k * A_A(C; lambda, gamma)` to `ao` by weighted least squares (`lambda >= 0`,
/// `gamma` in [0.05, 50]). Slices of equal length; weights >= 0.
/// Cost: ~500 grid evaluations on <= 4096 points plus ~150 on all points.
pub fn fit_ambient(c: &[f64], ao: &[f64], w: &[f64]) -> AmbientFit {
    let full = Data { c, r: ao, w };
    let (constant, constant_rms) = best_constant(ao, w);
    let flat = AmbientFit {
        lambda: 0.0,
        gamma: 1.0,
        k: constant,
        rms: constant_rms,
        constant,
        constant_rms,
    };
    let mut pos: Vec<f64> = c.iter().copied().filter(|&x| x > 0.0).collect();
    pos.sort_by(f64::total_cmp);
    let c_ref = quantile(&pos, 0.99);
    if !(c_ref > 0.0 && c_ref.is_finite()) {
        return flat;
    }
    // x = (ln(1 / (lambda c_ref)), ln gamma).
    let unpack = |x: [f64; 2]| (1.0 / (c_ref * x[0].exp()), x[1].exp().clamp(0.05, 50.0));
    let ss = |d: &Data, x: [f64; 2]| {
        let (l, g) = unpack(x);
        project(d, 0.0, |c| ambient_attenuation(c, l, g)).0
    };
    let (sub, refine) = (full.strided(GRID_POINTS), full.strided(REFINE_POINTS));
    let (sub, refine) = (sub.data(), refine.data());
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for s in -9..=30 {
        for gi in -6..=6 {
            let x = [s as f64 * std::f64::consts::LN_2 / 3.0, gi as f64 * 0.35];
            let v = ss(&sub, x);
            if v < best.1 {
                best = (x, v);
            }
        }
    }
    let x = nelder_mead(|x| ss(&refine, x), best.0, [0.25, 0.2], 150);
    let (lambda, gamma) = unpack(x);
    let (_, k) = project(&full, 0.0, |c| ambient_attenuation(c, lambda, gamma));
    let pred: Vec<f64> = c
        .iter()
        .map(|&c| k * ambient_attenuation(c, lambda, gamma))
        .collect();
    let rms = weighted_rms(&pred, ao, w);
    if rms.is_finite() && rms < constant_rms {
        AmbientFit {
            lambda,
            gamma,
            k,
            rms,
            constant,
            constant_rms,
        }
    } else {
        flat
    }
}

/// Fits `G_D(C; alpha, mu, sigma)` to the gain `g` by weighted least squares.
/// Slices of equal length; weights >= 0. Cost as [`fit_ambient`].
pub fn fit_gain(c: &[f64], g: &[f64], w: &[f64]) -> GainFit {
    let full = Data { c, r: g, w };
    let (constant, constant_rms) = best_constant(g, w);
    let mut sorted: Vec<f64> = c.to_vec();
    sorted.sort_by(f64::total_cmp);
    let spread = (quantile(&sorted, 0.95) - quantile(&sorted, 0.05)).max(1e-9);
    // A bell so wide it is flat to 1e-12 over the data: the best constant, inside the family.
    let extent = quantile(&sorted, 1.0) - quantile(&sorted, 0.0);
    let flat_sigma = 1e12 * (extent * extent).max(1.0);
    let eval =
        |d: &Data, mu: f64, sigma: f64| project(d, 1.0, |c| diffuse_gain(c, 1.0, mu, sigma) - 1.0);
    let make = |mu: f64, sigma: f64| {
        let (_, alpha) = eval(&full, mu, sigma);
        let pred: Vec<f64> = c
            .iter()
            .map(|&c| diffuse_gain(c, alpha, mu, sigma))
            .collect();
        GainFit {
            alpha,
            mu,
            sigma,
            rms: weighted_rms(&pred, g, w),
            constant,
            constant_rms,
        }
    };
    let flat = make(0.0, flat_sigma);
    if c.is_empty() {
        return flat;
    }
    // x = (mu / spread, ln(sigma / spread^2)), kept inside the grid's range: the peak within
    // the data's curvatures and the width between 1/64 and 64 spreads, so the fit cannot run off
    // to a far-away bell whose tail (with a huge alpha) mimics an exponential.
    let (mu_lo, mu_hi) = (
        -quantile(&sorted, 1.0) / spread,
        -quantile(&sorted, 0.0) / spread,
    );
    let ln2 = std::f64::consts::LN_2;
    let unpack = |x: [f64; 2]| {
        (
            x[0].clamp(mu_lo, mu_hi) * spread,
            x[1].clamp(-12.0 * ln2, 12.0 * ln2).exp() * spread * spread,
        )
    };
    let (sub, refine) = (full.strided(GRID_POINTS), full.strided(REFINE_POINTS));
    let (sub, refine) = (sub.data(), refine.data());
    let mut best = ([0.0, 0.0], f64::INFINITY);
    for q in 0..=32 {
        let mu = -quantile(&sorted, q as f64 / 32.0);
        for s in -12..=12 {
            let x = [mu / spread, s as f64 * ln2];
            let (m, sg) = unpack(x);
            let v = eval(&sub, m, sg).0;
            if v < best.1 {
                best = (x, v);
            }
        }
    }
    let x = nelder_mead(
        |x| {
            let (m, sg) = unpack(x);
            eval(&refine, m, sg).0
        },
        best.0,
        [0.1, 0.3],
        150,
    );
    let (mu, sigma) = unpack(x);
    let fit = make(mu, sigma);
    if fit.rms.is_finite() && fit.rms < flat.rms {
        fit
    } else {
        flat
    }
}

/// Nelder-Mead minimisation in 2D from `x0` with initial steps `step`, at most `iters`
/// iterations (standard coefficients 1, 2, 0.5, 0.5). Deterministic; non-finite values
/// count as +inf.
fn nelder_mead(
    f: impl Fn([f64; 2]) -> f64,
    x0: [f64; 2],
    step: [f64; 2],
    iters: usize,
) -> [f64; 2] {
    let fv = |x: [f64; 2]| {
        let v = f(x);
        if v.is_finite() {
            v
        } else {
            f64::INFINITY
        }
    };
    let mut s = [
        (x0, fv(x0)),
        ([x0[0] + step[0], x0[1]], 0.0),
        ([x0[0], x0[1] + step[1]], 0.0),
    ];
    s[1].1 = fv(s[1].0);
    s[2].1 = fv(s[2].0);
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for _ in 0..iters {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        if (s[2].1 - s[0].1).abs() <= 1e-14 * s[0].1.abs().max(1e-300) {
            break;
        }
        let m = lerp(s[0].0, s[1].0, 0.5);
        let r = lerp(m, s[2].0, -1.0);
        let fr = fv(r);
        if fr < s[0].1 {
            let e = lerp(m, s[2].0, -2.0);
            let fe = fv(e);
            s[2] = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < s[1].1 {
            s[2] = (r, fr);
        } else {
            let ct = lerp(m, s[2].0, 0.5);
            let fc = fv(ct);
            if fc < s[2].1 {
                s[2] = (ct, fc);
            } else {
                for i in 1..3 {
                    let x = lerp(s[0].0, s[i].0, 0.5);
                    s[i] = (x, fv(x));
                }
            }
        }
    }
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
    s[0].0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::Rng;

    #[test]
    fn recovers_parameters_of_data_generated_by_the_model() {
        let mut rng = Rng::new(3);
        let c: Vec<f64> = (0..5000).map(|_| rng.uniform() * 14.0 - 4.0).collect();
        let w: Vec<f64> = (0..5000).map(|_| 0.5 + rng.uniform()).collect();
        let (lambda, gamma, k) = (0.08, 1.7, 0.9);
        let ao: Vec<f64> = c
            .iter()
            .map(|&c| k * ambient_attenuation(c, lambda, gamma))
            .collect();
        let f = fit_ambient(&c, &ao, &w);
        assert!((f.lambda - lambda).abs() < 1e-4 * lambda, "{f:?}");
        assert!((f.gamma - gamma).abs() < 1e-3 * gamma, "{f:?}");
        assert!((f.k - k).abs() < 1e-4, "{f:?}");
        assert!(f.rms < 1e-5 && f.constant_rms > 0.05, "{f:?}");

        let (alpha, mu, sigma) = (0.35, -2.5, 3.0);
        let g: Vec<f64> = c
            .iter()
            .map(|&c| diffuse_gain(c, alpha, mu, sigma))
            .collect();
        let f = fit_gain(&c, &g, &w);
        assert!((f.alpha - alpha).abs() < 1e-4, "{f:?}");
        assert!((f.mu - mu).abs() < 1e-3, "{f:?}");
        assert!((f.sigma - sigma).abs() < 1e-3 * sigma, "{f:?}");
        assert!(f.rms < 1e-6, "{f:?}");
    }

    #[test]
    fn never_worse_than_the_best_constant_and_finite_on_degenerate_data() {
        let mut rng = Rng::new(9);
        let c: Vec<f64> = (0..3000).map(|_| rng.normal()).collect();
        let noise: Vec<f64> = (0..3000).map(|_| 0.7 + 0.2 * rng.uniform()).collect();
        let w = vec![1.0; 3000];
        let a = fit_ambient(&c, &noise, &w);
        assert!(
            a.rms <= a.constant_rms && a.k.is_finite() && a.lambda >= 0.0,
            "{a:?}"
        );
        let g = fit_gain(&c, &noise, &w);
        assert!(g.rms <= g.constant_rms * (1.0 + 1e-9), "{g:?}");
        // All-convex data (no C > 0): A_A is 1 everywhere, the fit is the constant.
        let neg: Vec<f64> = c.iter().map(|x| -x.abs()).collect();
        let a = fit_ambient(&neg, &noise, &w);
        assert_eq!((a.lambda, a.rms), (0.0, a.constant_rms));
        // Empty and zero-weight input.
        let e = fit_ambient(&[], &[], &[]);
        assert!(e.k.is_finite() && e.rms == 0.0);
        let z = fit_gain(&c, &noise, &vec![0.0; 3000]);
        assert!(
            [z.alpha, z.mu, z.sigma, z.rms]
                .iter()
                .all(|x| x.is_finite()),
            "{z:?}"
        );
    }
}
