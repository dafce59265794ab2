//! Batched quadric fits: [`LANES`] vertices at once, one vertex per SIMD lane.
//!
//! Each lane performs exactly the IEEE operations of the scalar path in [`super::quadric`]
//! (`fit_in_frame` + `householder_solve` for the first model of the chain), in the same order,
//! so an accepted lane's result is bit-identical to the scalar one; FMA contraction is not
//! enabled, and the AVX2 build differs from the portable one only in vector width. Lanes are
//! padded to the group's largest row count with the centre itself as the extra points: their
//! local coordinates are exact (signed) zeros, and a zero row changes no sum of the
//! reflections (a running sum started at +0.0 is never -0.0, so adding +-0.0 leaves it alone)
//! and stays zero under every reflection with finite coefficients.
//!
//! A lane is accepted only when the scalar path would return its first model's fit: normal
//! defined, enough points, positive extent, condition estimate within
//! [`super::quadric::MAX_CONDITION`], finite coefficients and finite curvatures. A non-finite
//! reflection coefficient (the only way the zero rows could change) always reaches a
//! coefficient of the solution (it enters row k of R, which back substitution reads), so the
//! finite-coefficient test catches it. Every other vertex is fitted again by the scalar
//! [`fit_vertex`] (fallback chain, PCA normal), which stays the reference.

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Lane loops (`for l in 0..LANES`) index several per-lane arrays in step, on purpose.
#![allow(clippy::needless_range_loop)]

use super::jet::{frame, shape_operator, Model};
use super::quadric::{
    fit_vertex, FitParams, FitScratch, VertexCurvature, GAUSS_SIGMA, MAX_CONDITION,
};
use super::{Fallback, Quality};
use crate::mesh::normalized;

/// Vertices per batch: one f64x4 AVX2 register per value.
pub const LANES: usize = 4;

/// One value per lane.
pub type Lane = [f64; LANES];

/// Lane-wise a * b (written out so that it compiles to one vector multiply).
#[inline(always)]
fn mul(a: Lane, b: Lane) -> Lane {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2], a[3] * b[3]]
}

/// Lane-wise a + b.
#[inline(always)]
fn add(a: Lane, b: Lane) -> Lane {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// Lane-wise a - b.
#[inline(always)]
fn sub(a: Lane, b: Lane) -> Lane {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
}

/// A vertex waiting in a [`Batch`]: the caller's slot, its unit-or-not normal and its
/// neighbourhood (centre first).
#[derive(Debug, Default)]
struct Pending {
    slot: usize,
    normal: [f64; 3],
    points: Vec<u32>,
}

/// Per-lane inputs of a group: centre, frame (component-major: `t1[c][lane]`) and
/// neighbourhood.
struct Frames<'a> {
    o: [Lane; 3],
    t1: [Lane; 3],
    t2: [Lane; 3],
    n: [Lane; 3],
    points: [&'a [u32]; LANES],
}

/// The world vector of one lane of a component-major triple.
#[inline(always)]
fn lane_vec(a: &[Lane; 3], l: usize) -> [f64; 3] {
    [a[0][l], a[1][l], a[2][l]]
}

/// Reusable buffers of the batched fit; allocation happens only when a group is larger than
/// any seen before.
#[derive(Debug, Default)]
pub struct Batch {
    pending: Vec<Pending>,
    /// Spare neighbourhood buffers, swapped with the caller's.
    spare: Vec<Vec<u32>>,
    work: Work,
}

/// The row buffers of [`solve`].
#[derive(Debug, Default)]
struct Work {
    /// Per row: u, v, z, squared 3-D distance (local coordinates before scaling), and 1 for a
    /// real row, 0 for padding (the constant term's column).
    local: Vec<[Lane; 5]>,
    rows6: Vec<[Lane; 6]>,
    rows8: Vec<[Lane; 8]>,
    rows12: Vec<[Lane; 12]>,
    rows16: Vec<[Lane; 16]>,
    h: Vec<Lane>,
}

/// Whether [`Batch`] can fit vertices under these parameters (the re-fit in the fitted
/// normal's frame is left to the scalar path).
pub fn supports(params: &FitParams) -> bool {
    !params.refit
}

impl Batch {
    pub fn new() -> Self {
        Batch::default()
    }

    /// Queues a vertex: `points` (its neighbourhood, centre first) is taken and replaced by an
    /// empty buffer; `normal` as for [`fit_vertex`]. Returns true when the batch is full
    /// ([`Batch::flush`] it).
    pub fn push(&mut self, slot: usize, normal: [f64; 3], points: &mut Vec<u32>) -> bool {
        let mut buf = self.spare.pop().unwrap_or_default();
        std::mem::swap(&mut buf, points);
        points.clear();
        self.pending.push(Pending {
            slot,
            normal,
            points: buf,
        });
        self.pending.len() == LANES
    }

    /// Fits every queued vertex and hands each result to `out(slot, result)`; the results are
    /// those of [`fit_vertex`] to the bit. Requires `params` with [`supports`].
    ///
    /// Returns how many vertices the batch itself accepted (the rest were fitted by the
    /// scalar path). Cost: one batched solve of O(M p^2) lane-wide operations for M = the
    /// largest row count, plus a scalar [`fit_vertex`] per rejected vertex; no allocation once
    /// warm.
    pub fn flush(
        &mut self,
        positions: &[[f64; 3]],
        params: &FitParams,
        s: &mut FitScratch,
        out: &mut impl FnMut(usize, VertexCurvature),
    ) -> usize {
        if self.pending.is_empty() {
            return 0;
        }
        let model = Model::first(params.degree);
        let p = model.unknowns() + usize::from(params.offset);
        let first = usize::from(!params.offset);
        let mut accepted: [Option<VertexCurvature>; LANES] = [None; LANES];
        let mut frames = [None; LANES];
        for (j, q) in self.pending.iter().enumerate() {
            let m = q.points.len().saturating_sub(first);
            if m >= p && q.points.len() <= super::quadric::MAX_POINTS {
                frames[j] = normalized(q.normal).map(|n| {
                    let (t1, t2) = frame(n);
                    (t1, t2, n)
                });
            }
        }
        if let Some(src) = frames.iter().position(Option::is_some) {
            let mut f = Frames {
                o: [[0.0; LANES]; 3],
                t1: [[0.0; LANES]; 3],
                t2: [[0.0; LANES]; 3],
                n: [[0.0; LANES]; 3],
                points: [&[]; LANES],
            };
            for j in 0..LANES {
                let own = j < self.pending.len() && frames[j].is_some();
                let from = if own { j } else { src };
                let q = &self.pending[from];
                let (t1, t2, n) = frames[from].expect("a lane with a frame");
                f.points[j] = &q.points;
                let o = positions[q.points[0] as usize];
                for c in 0..3 {
                    (f.o[c][j], f.t1[c][j], f.t2[c][j], f.n[c][j]) = (o[c], t1[c], t2[c], n[c]);
                }
            }
            let rows = f.points.iter().map(|p| p.len() - first).max().unwrap_or(0);
            let mut x = [[0.0; LANES]; 16];
            let (cond, inv) = solve(
                &mut self.work,
                positions,
                &f,
                rows,
                model,
                params,
                p,
                &mut x,
            );
            for (j, q) in self.pending.iter().enumerate() {
                if frames[j].is_none() || !(cond[j] <= MAX_CONDITION) {
                    continue;
                }
                if !x[..p].iter().all(|c| c[j].is_finite()) {
                    continue;
                }
                let jet = model.jet(|k| x[k][j], inv[j], cond[j]);
                let (t1, t2, n) = (lane_vec(&f.t1, j), lane_vec(&f.t2, j), lane_vec(&f.n, j));
                let (h, k1, k2, dir1, dir2) = shape_operator(params.directions, &jet, t1, t2, n);
                if h.is_finite() && k1.is_finite() && k2.is_finite() {
                    accepted[j] = Some(VertexCurvature {
                        mean: h,
                        k1,
                        k2,
                        dir1,
                        dir2,
                        quality: Quality {
                            points: q.points.len() as u32,
                            condition: cond[j],
                            fallback: Fallback::None,
                        },
                    });
                }
            }
        }
        let taken = accepted.iter().filter(|a| a.is_some()).count();
        for (j, mut q) in self.pending.drain(..).enumerate() {
            let r = match accepted[j] {
                Some(r) => r,
                None => fit_vertex(positions, &q.points, q.normal, params, s),
            };
            out(q.slot, r);
            q.points.clear();
            self.spare.push(q.points);
        }
        taken
    }

    /// Number of vertices queued.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// True when nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

/// Local coordinates, scaled design rows and the batched QR of one group; returns each
/// lane's condition estimate (infinite when rejected) and inverse extent, the coefficients
/// in `x`. Dispatches to an AVX2 build of the same code when the CPU has it.
#[allow(clippy::too_many_arguments)]
fn solve(
    w: &mut Work,
    positions: &[[f64; 3]],
    f: &Frames,
    rows: usize,
    model: Model,
    params: &FitParams,
    p: usize,
    x: &mut [Lane; 16],
) -> (Lane, Lane) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { solve_avx2(w, positions, f, rows, model, params, p, x) };
        }
    }
    solve_impl(w, positions, f, rows, model, params, p, x)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn solve_avx2(
    w: &mut Work,
    positions: &[[f64; 3]],
    f: &Frames,
    rows: usize,
    model: Model,
    params: &FitParams,
    p: usize,
    x: &mut [Lane; 16],
) -> (Lane, Lane) {
    solve_impl(w, positions, f, rows, model, params, p, x)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve_impl(
    w: &mut Work,
    positions: &[[f64; 3]],
    f: &Frames,
    rows: usize,
    model: Model,
    params: &FitParams,
    p: usize,
    x: &mut [Lane; 16],
) -> (Lane, Lane) {
    let first = usize::from(!params.offset);
    let extent2 = local_coords(positions, f, first, rows, params, &mut w.local);
    let mut inv = [0.0; LANES];
    let mut ok = [true; LANES];
    for l in 0..LANES {
        ok[l] = extent2[l] > 0.0;
        inv[l] = 1.0 / extent2[l].sqrt();
    }
    let local = &w.local[..rows];
    let h = &mut w.h;
    let mut cond = match p + 1 {
        0..=6 => fill_and_solve_impl::<6>(local, inv, model, params, p, &mut w.rows6, h, x),
        7..=8 => fill_and_solve_impl::<8>(local, inv, model, params, p, &mut w.rows8, h, x),
        9..=12 => fill_and_solve_impl::<12>(local, inv, model, params, p, &mut w.rows12, h, x),
        _ => fill_and_solve_impl::<16>(local, inv, model, params, p, &mut w.rows16, h, x),
    };
    for l in 0..LANES {
        if !ok[l] {
            cond[l] = f64::INFINITY;
        }
    }
    (cond, inv)
}

/// Pass 1: local coordinates (u, v, z, |q|^2, 1) of every row of every lane, rows past a lane's
/// neighbourhood taken at its centre (exact zeros, and 0 for the constant). Returns each lane's squared extent (the
/// largest u^2 + v^2). The same operations as `fit_in_frame`'s loop, lane-wise. Cost: O(rows)
/// lane-wide operations, one gathered position per row and lane; `local` only grows.
#[inline(always)]
fn local_coords(
    positions: &[[f64; 3]],
    f: &Frames,
    first: usize,
    rows: usize,
    params: &FitParams,
    local: &mut Vec<[Lane; 5]>,
) -> Lane {
    // Grown, never cleared: every field read later is written below (|q|^2 with Gaussian
    // weights, the constant's column with an offset).
    if local.len() < rows {
        local.resize(rows, [[0.0; LANES]; 5]);
    }
    let mut extent2 = [0.0f64; LANES];
    for (i, out) in local[..rows].iter_mut().enumerate() {
        let mut pos = [[0.0f64; LANES]; 3];
        for l in 0..LANES {
            let pts = f.points[l];
            let idx = pts.get(first + i).copied().unwrap_or(pts[0]);
            let p = positions[idx as usize];
            (pos[0][l], pos[1][l], pos[2][l]) = (p[0], p[1], p[2]);
        }
        let q = [
            sub(pos[0], f.o[0]),
            sub(pos[1], f.o[1]),
            sub(pos[2], f.o[2]),
        ];
        let dot = |a: &[Lane; 3]| add(add(mul(q[0], a[0]), mul(q[1], a[1])), mul(q[2], a[2]));
        let (u, v, z) = (dot(&f.t1), dot(&f.t2), dot(&f.n));
        let r2 = add(mul(u, u), mul(v, v));
        for l in 0..LANES {
            // Plain compare, as the scalar loop.
            if r2[l] > extent2[l] {
                extent2[l] = r2[l];
            }
        }
        out[0] = u;
        out[1] = v;
        out[2] = z;
        if params.gaussian_weights {
            out[3] = dot(&q);
        }
        if params.offset {
            for l in 0..LANES {
                out[4][l] = if first + i < f.points[l].len() {
                    1.0
                } else {
                    0.0
                };
            }
        }
    }
    extent2
}

/// Pass 2 and the solve: scaled, weighted design rows of width W, then the batched QR.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn fill_and_solve_impl<const W: usize>(
    local: &[[Lane; 5]],
    inv: Lane,
    model: Model,
    params: &FitParams,
    p: usize,
    rows: &mut Vec<[Lane; W]>,
    h: &mut Vec<Lane>,
    x: &mut [Lane; 16],
) -> Lane {
    fill_rows::<W>(local, inv, model, params, rows);
    householder_solve_lanes::<W>(&mut rows[..local.len()], p, h, x)
}

/// The design rows of `fill_and_solve_impl` in householder, lane-wise: basis values of the scaled
/// (u, v), the constant if any, the scaled z, zeros to W, all times the Gaussian weight.
/// Cost: O(rows W) lane-wide operations (plus one `exp` per row and lane with weights);
/// `rows` only grows.
#[inline(always)]
fn fill_rows<const W: usize>(
    local: &[[Lane; 5]],
    inv: Lane,
    model: Model,
    params: &FitParams,
    rows: &mut Vec<[Lane; W]>,
) {
    let inv_2sigma2 = 1.0 / (2.0 * GAUSS_SIGMA * GAUSS_SIGMA);
    let degree = match model {
        Model::Poly(d) => d,
        Model::Isotropic => unreachable!("batches fit the first model, a polynomial"),
    };
    // Grown, never cleared: every column of every row used is written below.
    if rows.len() < local.len() {
        rows.resize(local.len(), [[0.0; LANES]; W]);
    }
    let rows = &mut rows[..local.len()];
    for (r, l) in rows.iter_mut().zip(local) {
        let (u, v, z) = (mul(l[0], inv), mul(l[1], inv), mul(l[2], inv));
        let (uu, uv, vv) = (mul(u, u), mul(u, v), mul(v, v));
        r[..5].copy_from_slice(&[u, v, uu, uv, vv]);
        if degree >= 3 {
            r[5..9].copy_from_slice(&[mul(uu, u), mul(uu, v), mul(u, vv), mul(vv, v)]);
        }
        if degree >= 4 {
            r[9..14].copy_from_slice(&[
                mul(uu, uu),
                mul(uu, uv),
                mul(uu, vv),
                mul(uv, vv),
                mul(vv, vv),
            ]);
        }
        let mut q = model.unknowns();
        if params.offset {
            r[q] = l[4]; // 1, or 0 in a padding row, which must stay zero
            q += 1;
        }
        r[q] = z;
        r[q + 1..].fill([0.0; LANES]);
        if params.gaussian_weights {
            let mut w = [0.0f64; LANES];
            for k in 0..LANES {
                // sqrt of exp(-d^2 / (2 sigma^2)), d the 3-D distance relative to the extent.
                w[k] = (-(l[3][k] * inv[k] * inv[k]) * (0.5 * inv_2sigma2)).exp();
            }
            for c in r[..=q].iter_mut() {
                *c = mul(*c, w);
            }
        }
    }
}

/// `householder_solve` of householder with one vertex per lane: the same reflections, the same
/// sums in the same order, per lane. A lane whose column norm vanishes is marked and carried
/// along (its values are garbage, never used); its condition is infinite, as is that of a lane
/// above [`MAX_CONDITION`]. Writes the solution of every lane into `x[..p]` (garbage for
/// rejected lanes).
///
/// Cost: about 2 M p W lane-wide multiply-adds for M rows; the inner loops are branch-free
/// W x LANES blocks the compiler vectorises.
#[inline(always)]
fn householder_solve_lanes<const W: usize>(
    rows: &mut [[Lane; W]],
    p: usize,
    h: &mut Vec<Lane>,
    x: &mut [Lane; 16],
) -> Lane {
    let m = rows.len();
    let mut rmax = [0.0f64; LANES];
    let mut rmin = [f64::INFINITY; LANES];
    let mut dead = [false; LANES];
    if h.len() < m {
        h.resize(m, [0.0; LANES]);
    }
    let mut norm2 = [0.0f64; LANES];
    for r in rows.iter() {
        norm2 = add(norm2, mul(r[0], r[0]));
    }
    let h = &mut h[..m];
    for k in 0..p.min(W) {
        for (hi, r) in h[k..].iter_mut().zip(&rows[k..]) {
            *hi = r[k];
        }
        let (mut norm, mut alpha, mut two_inv) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            norm[l] = norm2[l].sqrt();
            dead[l] |= !(norm[l] > 0.0);
            let x0 = h[k][l];
            alpha[l] = if x0 > 0.0 { -norm[l] } else { norm[l] };
            h[k][l] -= alpha[l];
            let inv_vnorm2 = 1.0 / (2.0 * norm[l] * (norm[l] + x0.abs()));
            two_inv[l] = 2.0 * inv_vnorm2;
        }
        norm2 = reflect_step::<W>(k, rows, h, two_inv);
        rows[k][k] = alpha;
        for l in 0..LANES {
            rmax[l] = rmax[l].max(norm[l]);
            rmin[l] = rmin[l].min(norm[l]);
        }
    }
    let mut cond = [0.0; LANES];
    for l in 0..LANES {
        cond[l] = rmax[l] / rmin[l];
        if dead[l] || !(cond[l] <= MAX_CONDITION) {
            cond[l] = f64::INFINITY;
        }
    }
    for k in (0..p).rev() {
        let mut s = rows[k][p];
        for j in k + 1..p {
            s = sub(s, mul(rows[k][j], x[j]));
        }
        for l in 0..LANES {
            x[k][l] = s[l] / rows[k][k][l];
        }
    }
    cond
}

/// Step k of the QR: applies the reflection (Householder vector `h[k..]`, scale `two_inv`) to
/// rows `k..` and returns the squared norm of column k + 1 below the diagonal. Only the columns
/// right of k are updated: the scalar path updates all W (whole fixed-width rows), but columns
/// `..=k` below the diagonal are garbage it never reads again, so leaving them out changes no
/// value that is read. Dispatches on k to a copy with k constant, so every column loop is
/// unrolled at compile time.
#[inline(always)]
fn reflect_step<const W: usize>(
    k: usize,
    rows: &mut [[Lane; W]],
    h: &[Lane],
    two_inv: Lane,
) -> Lane {
    macro_rules! dispatch {
        ($($k:literal)*) => {
            match k {
                $($k => reflect_columns::<W, $k>(rows, h, two_inv),)*
                _ => unreachable!("at most 16 columns"),
            }
        };
    }
    dispatch!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15)
}

/// [`reflect_step`] for a constant K.
#[inline(always)]
fn reflect_columns<const W: usize, const K: usize>(
    rows: &mut [[Lane; W]],
    h: &[Lane],
    two_inv: Lane,
) -> Lane {
    let mut next2 = [0.0f64; LANES];
    if K + 1 >= W {
        return next2;
    }
    let mut acc = [[0.0f64; LANES]; W];
    for (&hi, r) in h[K..].iter().zip(&rows[K..]) {
        for j in K + 1..W {
            acc[j] = add(acc[j], mul(hi, r[j]));
        }
    }
    for a in acc[K + 1..].iter_mut() {
        *a = mul(*a, two_inv);
    }
    let (pivot, below) = rows[K..].split_at_mut(1);
    for j in K + 1..W {
        pivot[0][j] = sub(pivot[0][j], mul(h[K], acc[j]));
    }
    for (&hi, r) in h[K + 1..].iter().zip(below.iter_mut()) {
        for j in K + 1..W {
            r[j] = sub(r[j], mul(hi, acc[j]));
        }
        next2 = add(next2, mul(r[K + 1], r[K + 1]));
    }
    next2
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::quadric::Hood;
    use crate::mesh::shapes::Rng;

    /// Every field of two results, bit for bit.
    fn same(a: &VertexCurvature, b: &VertexCurvature) -> bool {
        let bits = |v: &VertexCurvature| {
            let mut x = vec![v.mean.to_bits(), v.k1.to_bits(), v.k2.to_bits()];
            x.extend(v.dir1.iter().chain(&v.dir2).map(|c| c.to_bits()));
            x.push(v.quality.condition.to_bits());
            x
        };
        bits(a) == bits(b)
            && a.quality.points == b.quality.points
            && a.quality.fallback == b.quality.fallback
    }

    /// Every parameter combination the batch takes.
    fn all_params() -> Vec<FitParams> {
        let mut out = Vec::new();
        for degree in [2u8, 3, 4] {
            for bits in 0..8 {
                out.push(FitParams {
                    degree,
                    hood: Hood::Rings(2),
                    gaussian_weights: bits & 1 != 0,
                    refit: false,
                    offset: bits & 2 != 0,
                    directions: bits & 4 != 0,
                });
            }
        }
        out
    }

    /// One hard neighbourhood: points around a centre at `positions[c]`, of a kind chosen by
    /// `kind`. Appends the points to `positions` and returns the neighbourhood (centre first)
    /// and a normal.
    fn hood(rng: &mut Rng, positions: &mut Vec<[f64; 3]>, kind: usize) -> (Vec<u32>, [f64; 3]) {
        let scale = [1.0, 1e-150, 1e150, 3e-8][rng.below(4)];
        let origin = [[0.0; 3], [1e8, -3e7, 2e8], [0.5, 0.25, -0.75]][rng.below(3)];
        let count = match kind % 4 {
            0 => rng.below(8),      // too few points for some models
            1 => 5 + rng.below(12), // mixed row counts
            _ => 12 + rng.below(40),
        };
        let (a, b, c) = (rng.normal(), rng.normal(), rng.normal());
        let mut pts = vec![positions.len() as u32];
        positions.push(origin);
        for i in 0..count {
            let (u, v) = (rng.normal(), rng.normal());
            let p = match kind % 7 {
                0 => [u, 0.0, 0.0],                             // collinear: rank-deficient
                1 => [u, v, a * u * u + b * u * v + c * v * v], // a clean quadric
                2 => [u * 1e-9, v, a * v * v],                  // sliver
                3 => [0.0, 0.0, 0.0],                           // all at the centre
                4 => [u, v, 1e6 * rng.normal()],                // heights far beyond the extent
                5 => [u, v, 0.0],                               // flat
                _ => [(i % 3) as f64, (i % 2) as f64, a * (i % 3) as f64], // duplicates
            };
            pts.push(positions.len() as u32);
            positions.push([0, 1, 2].map(|k| origin[k] + scale * p[k]));
        }
        let normal = match rng.below(6) {
            0 => [0.0; 3],
            1 => [f64::NAN, 0.0, 1.0],
            2 => [1.0, 0.0, 0.0], // in the tangent plane
            _ => [rng.normal() * 0.1, rng.normal() * 0.1, 1.0],
        };
        (pts, normal)
    }

    #[test]
    fn batched_fits_equal_the_scalar_path_to_the_bit_on_hard_neighbourhoods() {
        let mut rng = Rng::new(7);
        let mut positions = Vec::new();
        let hoods: Vec<_> = (0..600)
            .map(|k| hood(&mut rng, &mut positions, k))
            .collect();
        let mut s = FitScratch::new();
        for params in all_params() {
            let (mut b, mut taken, mut pushed) = (Batch::new(), 0, 0);
            let mut got: Vec<Option<VertexCurvature>> = vec![None; hoods.len()];
            // Groups of every fill (1..=LANES vertices) and mixed kinds within a group.
            let mut k = 0;
            while k < hoods.len() {
                let n = 1 + (k / 7) % LANES;
                for (slot, (pts, normal)) in hoods.iter().enumerate().skip(k).take(n) {
                    let mut buf = pts.clone();
                    b.push(slot, *normal, &mut buf);
                    pushed += 1;
                }
                taken += b.flush(&positions, &params, &mut s, &mut |slot, r| {
                    got[slot] = Some(r)
                });
                k += n;
            }
            assert_eq!(pushed, hoods.len());
            for (slot, (pts, normal)) in hoods.iter().enumerate() {
                let want = fit_vertex(&positions, pts, *normal, &params, &mut s);
                let g = got[slot].expect("every queued vertex gets a result");
                assert!(same(&g, &want), "{params:?} hood {slot}: {g:?} vs {want:?}");
            }
            // Both paths ran: most fits are the batch's, the hard ones the scalar path's.
            assert!(taken > 20 && taken < hoods.len(), "{params:?}: {taken}");
        }
    }

    #[test]
    fn the_dispatched_and_the_portable_build_agree_to_the_bit() {
        // `solve` takes the AVX2 build where the CPU has it; `solve_impl` is the portable one.
        // Every lane's condition, inverse extent and coefficients match (NaN for NaN: a NaN's
        // payload is not a result).
        let mut rng = Rng::new(5);
        let mut positions = Vec::new();
        let hoods: Vec<_> = (0..240)
            .map(|k| hood(&mut rng, &mut positions, k))
            .collect();
        let same_bits = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for params in all_params() {
            let model = Model::first(params.degree);
            let p = model.unknowns() + usize::from(params.offset);
            let first = usize::from(!params.offset);
            for group in hoods.chunks_exact(LANES) {
                if group.iter().any(|(pts, _)| pts.len() <= first) {
                    continue;
                }
                let mut f = Frames {
                    o: [[0.0; LANES]; 3],
                    t1: [[0.0; LANES]; 3],
                    t2: [[0.0; LANES]; 3],
                    n: [[0.0; LANES]; 3],
                    points: [&[]; LANES],
                };
                for (j, (pts, normal)) in group.iter().enumerate() {
                    let n = normalized(*normal).unwrap_or([0.0, 0.0, 1.0]);
                    let (t1, t2) = frame(n);
                    let o = positions[pts[0] as usize];
                    f.points[j] = pts;
                    for c in 0..3 {
                        (f.o[c][j], f.t1[c][j], f.t2[c][j], f.n[c][j]) = (o[c], t1[c], t2[c], n[c]);
                    }
                }
                let rows = group
                    .iter()
                    .map(|(pts, _)| pts.len() - first)
                    .max()
                    .unwrap();
                let (mut w1, mut w2) = (Work::default(), Work::default());
                let (mut x1, mut x2) = ([[0.0; LANES]; 16], [[0.0; LANES]; 16]);
                let a = solve(&mut w1, &positions, &f, rows, model, &params, p, &mut x1);
                let b = solve_impl(&mut w2, &positions, &f, rows, model, &params, p, &mut x2);
                for l in 0..LANES {
                    assert!(same_bits(a.0[l], b.0[l]) && same_bits(a.1[l], b.1[l]));
                    for k in 0..p {
                        assert!(same_bits(x1[k][l], x2[k][l]), "{params:?} lane {l} x{k}");
                    }
                }
            }
        }
    }

    #[test]
    fn padding_rows_stay_exact_zeros_and_a_lane_is_independent_of_its_neighbours() {
        // The same vertex fitted beside neighbourhoods of very different sizes gives the same
        // bits as alone.
        let mut rng = Rng::new(11);
        let mut positions = Vec::new();
        let (small, n0) = hood(&mut rng, &mut positions, 1);
        let others: Vec<_> = (0..3).map(|_| hood(&mut rng, &mut positions, 2)).collect();
        let params = all_params()[0];
        let mut s = FitScratch::new();
        let want = fit_vertex(&positions, &small, n0, &params, &mut s);
        let mut b = Batch::new();
        let mut got = None;
        let mut buf = small.clone();
        b.push(0, n0, &mut buf);
        for (k, (p, n)) in others.iter().enumerate() {
            let mut buf = p.clone();
            b.push(k + 1, *n, &mut buf);
        }
        b.flush(&positions, &params, &mut s, &mut |slot, r| {
            if slot == 0 {
                got = Some(r)
            }
        });
        assert!(same(&got.unwrap(), &want));
    }
}
