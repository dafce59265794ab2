//! Weighted least squares by Householder QR on fixed-width rows: the design rows of a
//! height model built in place and solved, in a portable and an AVX2 build of the same code
//! (bit-identical: same operations in the same order, no FMA).

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::jet::{basis, Model};
use super::quadric::{FitParams, GAUSS_SIGMA, MAX_CONDITION};

/// Householder QR least squares on `rows` (m rows of width W; columns `0..p` the design
/// matrix, column `p` the right-hand side, the rest zero). Writes the solution into `x[..p]`
/// and returns the condition estimate max|R_ii| / min|R_ii| (infinite when rank-deficient or
/// above [`MAX_CONDITION`]). `h` is a reusable work vector (grown to m).
///
/// Reflections are applied to whole fixed-width rows, so the inner loops are branch-free
/// W-wide multiply-adds the compiler vectorises; entries below the diagonal are left as
/// garbage that is never read again.
#[inline(always)]
pub(super) fn householder_solve<const W: usize>(
    rows: &mut [[f64; W]],
    p: usize,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    let m = rows.len();
    let mut rmax: f64 = 0.0;
    let mut rmin = f64::INFINITY;
    if h.len() < m {
        h.resize(m, 0.0);
    }
    // Squared norm of column k below the diagonal; the update loop of step k computes the
    // one for column k + 1 on the way, saving a pass over the rows.
    let mut norm2: f64 = rows.iter().map(|r| r[0] * r[0]).sum();
    // Iterators over `k..m` (not indices): the same operations in the same order, without a
    // bounds check per element.
    let h = &mut h[..m];
    for k in 0..p.min(W) {
        for (hi, r) in h[k..].iter_mut().zip(&rows[k..]) {
            *hi = r[k];
        }
        let norm = norm2.sqrt();
        if !(norm > 0.0) {
            return f64::INFINITY;
        }
        let x0 = h[k];
        let alpha = if x0 > 0.0 { -norm } else { norm };
        // v = x - alpha e1, |v|^2 = 2 norm (norm + |x0|).
        h[k] -= alpha;
        let inv_vnorm2 = 1.0 / (2.0 * norm * (norm + x0.abs()));
        let mut acc = [0.0f64; W];
        for (&hi, r) in h[k..].iter().zip(&rows[k..]) {
            for j in 0..W {
                acc[j] += hi * r[j];
            }
        }
        for a in acc.iter_mut() {
            *a *= 2.0 * inv_vnorm2;
        }
        let next = (k + 1).min(W - 1);
        let mut next2 = 0.0;
        let (pivot, below) = rows[k..].split_at_mut(1);
        {
            let (hi, r) = (h[k], &mut pivot[0]);
            for j in 0..W {
                r[j] -= hi * acc[j];
            }
        }
        for (&hi, r) in h[k + 1..].iter().zip(below.iter_mut()) {
            for j in 0..W {
                r[j] -= hi * acc[j];
            }
            next2 += r[next] * r[next];
        }
        norm2 = next2;
        rows[k][k] = alpha;
        rmax = rmax.max(norm);
        rmin = rmin.min(norm);
    }
    let cond = rmax / rmin;
    if !(cond <= MAX_CONDITION) {
        return f64::INFINITY;
    }
    for k in (0..p).rev() {
        let mut s = rows[k][p];
        for j in k + 1..p {
            s -= rows[k][j] * x[j];
        }
        x[k] = s / rows[k][k];
    }
    cond
}

/// Builds the scaled, weighted design rows (width W) from local coordinates and solves.
///
/// Dispatches to an AVX2 build of the same code when the CPU has it (twice the SIMD width
/// for the row updates). Results are bit-identical either way: the operations and their
/// order are the same, only the vector width differs, and FMA contraction is not enabled.
#[allow(clippy::too_many_arguments)]
pub(super) fn fill_and_solve<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { fill_and_solve_avx2::<W>(local, inv, model, params, p, rows, h, x) };
        }
    }
    fill_and_solve_impl::<W>(local, inv, model, params, p, rows, h, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn fill_and_solve_avx2<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    fill_and_solve_impl::<W>(local, inv, model, params, p, rows, h, x)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fill_and_solve_impl<const W: usize>(
    local: &[[f64; 4]],
    inv: f64,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[f64; W]>,
    h: &mut Vec<f64>,
    x: &mut [f64; 16],
) -> f64 {
    let inv_2sigma2 = 1.0 / (2.0 * GAUSS_SIGMA * GAUSS_SIGMA);
    // Rows are written in place (assembling on the stack and copying stalls on
    // store-to-load forwarding); resize once instead of pushing per row.
    rows.clear();
    rows.resize(local.len(), [0.0f64; W]);
    for (r, l) in rows.iter_mut().zip(local) {
        let (u, v, z) = (l[0] * inv, l[1] * inv, l[2] * inv);
        let mut q = basis(model, u, v, &mut r[..]);
        if params.offset {
            r[q] = 1.0;
            q += 1;
        }
        r[q] = z;
        if params.gaussian_weights {
            // sqrt of exp(-d^2 / (2 sigma^2)), d the 3-D distance relative to the extent.
            let w = (-(l[3] * inv * inv) * (0.5 * inv_2sigma2)).exp();
            for e in r[..=q].iter_mut() {
                *e *= w;
            }
        }
    }
    householder_solve::<W>(rows, p, h, x)
}
