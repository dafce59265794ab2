//! Mixed-Voronoi cotangent Laplace-Beltrami mean curvature (Meyer, Desbrun, Schröder, Barr
//! 2003, "Discrete Differential-Geometry Operators for Triangulated 2-Manifolds").
//!
//! `K(v) = 1 / (2 A_mixed) * sum_j (cot alpha_j + cot beta_j) (x_v - x_j) = 2 H n`, and we
//! take `H = K . n / 2` with the vertex normal n (so the sign follows the orientation; a
//! sphere with outward normals gives +1/r).
//!
//! Boundary rule (explicit, documented): the formula needs the full one-ring — at a
//! boundary vertex the missing half of the fan leaves an in-plane residual that reads as
//! curvature ~1/edge (a 15x error on an open hemisphere). So boundary vertices, vertices on
//! non-manifold edges, vertices without a defined normal and vertices with zero mixed area
//! take the quadric fit instead, recorded as [`Fallback::Boundary`] (or the fit's own
//! fallback when that also failed).

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::quadric::{curvature_at, FitParams, FitScratch, VertexCurvature};
use super::{Curvature, Fallback, Quality};
use crate::mesh::buffer::filled;
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::{cross, dot, norm, normalized, sub, CHUNK};
use rayon::prelude::*;
use std::f64::consts::PI;

/// The other two corners of triangle `tri` around its corner `v`, in winding order (so
/// `(v, a, b)` has the triangle's orientation).
#[inline(always)]
fn others(tri: [u32; 3], v: usize) -> (u32, u32) {
    if tri[0] as usize == v {
        (tri[1], tri[2])
    } else if tri[1] as usize == v {
        (tri[2], tri[0])
    } else {
        (tri[0], tri[1])
    }
}

/// The cotangent Laplacian of the positions at interior vertex `v`, summed over its fan:
/// (`sum (cot a + cot b) (x_v - x_j)` halved, i.e. `2 A_mixed K(v)` with `K = 2 H n` on a
/// consistent mesh), the mixed Voronoi area and (when `gaussian`, else 0) the angle sum; `None` for vertices the rule
/// above sends to the fallback (flags set, a zero-area triangle). Cost O(valence).
fn laplacian_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    v: usize,
    gaussian: bool,
) -> Option<([f64; 3], f64, f64)> {
    if topo.flags[v] != 0 {
        return None; // boundary, non-manifold or isolated
    }
    let pv = positions[v];
    let mut lap = [0.0f64; 3];
    let mut area = 0.0f64;
    let mut angle = 0.0f64;
    for &t in topo.triangles_of(v) {
        let tri = topo.triangles[t as usize];
        let (a, b) = others(tri, v);
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        let (ea, eb, eab) = (sub(pa, pv), sub(pb, pv), sub(pb, pa));
        let a2 = norm(cross(ea, eb)); // twice the triangle area, > 0 for valid triangles
        if !(a2 > 0.0) {
            return None;
        }
        let cot_v = dot(ea, eb) / a2;
        let cot_a = -dot(ea, eab) / a2; // angle at a between (pv - pa) and (pb - pa)
        let cot_b = dot(eb, eab) / a2; // angle at b between (pv - pb) and (pa - pb)
        for k in 0..3 {
            lap[k] -= cot_b * ea[k] + cot_a * eb[k];
        }
        let tri_area = 0.5 * a2;
        area += if cot_v < 0.0 {
            0.5 * tri_area
        } else if cot_a < 0.0 || cot_b < 0.0 {
            0.25 * tri_area
        } else {
            (dot(ea, ea) * cot_b + dot(eb, eb) * cot_a) / 8.0
        };
        if gaussian {
            angle += a2.atan2(dot(ea, eb));
        }
    }
    (area > 0.0).then_some((lap, area, angle))
}

/// Vertices per block of the batched Laplacian ([`Corners`]): a block's corners (about six
/// per vertex, 14 columns of 8 B) stay in L1 cache between the gather, the arithmetic and the
/// sums, and its positions are still cached when the vertex normals read them (measured: 256
/// vertices, L2-sized, ran 8 % slower).
const BLOCK: usize = 32;

/// The corners of a block of vertices as columns (structure of arrays), so the per-corner
/// arithmetic of [`laplacian_at`] (cross product, square root, three divisions) runs as one
/// loop the compiler vectorises. Reused from block to block: allocates only while growing.
#[derive(Default)]
struct Corners {
    /// Per vertex of the block: the end of its corners in the columns (0 corners for a vertex
    /// [`laplacian_at`] sends to the fallback before looking at its fan).
    ends: Vec<usize>,
    /// `x_v`, `x_a`, `x_b` of each corner (a, b the next vertices in the winding), by coordinate.
    p: [Vec<f64>; 9],
    /// Per corner: the Laplacian term `cot_b e_a + cot_a e_b` (3), the mixed-area term, and
    /// 1.0 when the triangle's area is positive (else 0.0).
    out: [Vec<f64>; 5],
    /// Corners of the current block (the columns may be longer: they only grow).
    m: usize,
}

impl Corners {
    /// Gathers the corners of `vs` (in each vertex's triangle order).
    fn gather(&mut self, positions: &[[f64; 3]], topo: &Topology, vs: std::ops::Range<usize>) {
        self.ends.clear();
        let mut m = 0;
        for v in vs.clone() {
            if topo.flags[v] == 0 {
                m += topo.triangles_of(v).len();
            }
            self.ends.push(m);
        }
        self.m = m;
        for c in self.p.iter_mut().chain(self.out.iter_mut()) {
            if c.len() < m {
                c.resize(m, 0.0);
            }
        }
        let [x0, x1, x2, x3, x4, x5, x6, x7, x8] = &mut self.p;
        let mut i = 0;
        for v in vs {
            if topo.flags[v] != 0 {
                continue;
            }
            let pv = positions[v];
            let tris = topo.triangles_of(v);
            // This vertex's corners: the next `tris.len()` rows of every column.
            let r = i..i + tris.len();
            i = r.end;
            let (x0, x1, x2) = (&mut x0[r.clone()], &mut x1[r.clone()], &mut x2[r.clone()]);
            let (x3, x4, x5) = (&mut x3[r.clone()], &mut x4[r.clone()], &mut x5[r.clone()]);
            let (x6, x7, x8) = (&mut x6[r.clone()], &mut x7[r.clone()], &mut x8[r]);
            for (j, &t) in tris.iter().enumerate() {
                let tri = topo.triangles[t as usize];
                let (a, b) = others(tri, v);
                let (pa, pb) = (positions[a as usize], positions[b as usize]);
                (x0[j], x1[j], x2[j]) = (pv[0], pv[1], pv[2]);
                (x3[j], x4[j], x5[j]) = (pa[0], pa[1], pa[2]);
                (x6[j], x7[j], x8[j]) = (pb[0], pb[1], pb[2]);
            }
        }
    }

    /// The per-corner terms, on AVX2 when the CPU has it (same operations in the same order,
    /// no FMA: bit-identical to the scalar build and to [`laplacian_at`]).
    fn compute(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { corner_terms_avx2(&self.p, &mut self.out, self.m) };
            return;
        }
        corner_terms(&self.p, &mut self.out, self.m);
    }

    /// [`laplacian_at`]'s result for vertex `k` of the block (gaussian off), from the terms
    /// summed in the same order.
    fn laplacian(&self, k: usize) -> Option<([f64; 3], f64, f64)> {
        let start = if k == 0 { 0 } else { self.ends[k - 1] };
        let range = start..self.ends[k];
        if range.is_empty() {
            return None; // flags set, or no triangle (also flagged)
        }
        let mut lap = [0.0f64; 3];
        let mut area = 0.0f64;
        for i in range {
            if self.out[4][i] == 0.0 {
                return None;
            }
            for (k, l) in lap.iter_mut().enumerate() {
                *l -= self.out[k][i];
            }
            area += self.out[3][i];
        }
        (area > 0.0).then_some((lap, area, 0.0))
    }
}

/// The per-corner arithmetic of [`laplacian_at`] over columns `p` into `out` (see [`Corners`]),
/// written branch-free so it vectorises. Cost: O(corners).
#[inline(always)]
fn corner_terms(p: &[Vec<f64>; 9], out: &mut [Vec<f64>; 5], m: usize) {
    let [o0, o1, o2, o3, o4] = out;
    let (o0, o1, o2, o3, o4) = (
        &mut o0[..m],
        &mut o1[..m],
        &mut o2[..m],
        &mut o3[..m],
        &mut o4[..m],
    );
    let p: [&[f64]; 9] = std::array::from_fn(|k| &p[k][..m]);
    for i in 0..m {
        let pv = [p[0][i], p[1][i], p[2][i]];
        let pa = [p[3][i], p[4][i], p[5][i]];
        let pb = [p[6][i], p[7][i], p[8][i]];
        let (ea, eb, eab) = (sub(pa, pv), sub(pb, pv), sub(pb, pa));
        let a2 = norm(cross(ea, eb));
        let cot_v = dot(ea, eb) / a2;
        let cot_a = -dot(ea, eab) / a2;
        let cot_b = dot(eb, eab) / a2;
        o0[i] = cot_b * ea[0] + cot_a * eb[0];
        o1[i] = cot_b * ea[1] + cot_a * eb[1];
        o2[i] = cot_b * ea[2] + cot_a * eb[2];
        let tri_area = 0.5 * a2;
        let voronoi = (dot(ea, ea) * cot_b + dot(eb, eb) * cot_a) / 8.0;
        let obtuse = if cot_a < 0.0 || cot_b < 0.0 {
            0.25 * tri_area
        } else {
            voronoi
        };
        o3[i] = if cot_v < 0.0 { 0.5 * tri_area } else { obtuse };
        o4[i] = if a2 > 0.0 { 1.0 } else { 0.0 };
    }
}

/// [`corner_terms`] compiled for AVX2 (4 corners per instruction; still no FMA).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn corner_terms_avx2(p: &[Vec<f64>; 9], out: &mut [Vec<f64>; 5], m: usize) {
    corner_terms(p, out, m);
}

/// Cotangent mean curvature H and (when `gaussian`; else 0) the angle-deficit Gaussian
/// curvature K at interior vertex `v`, or `None` when the rule above sends the vertex to the
/// fallback.
/// Cost: O(valence); no allocation.
pub fn cotan_at(
    positions: &[[f64; 3]],
    topo: &Topology,
    normal: [f64; 3],
    v: usize,
    gaussian: bool,
) -> Option<(f64, f64)> {
    let n = normalized(normal)?;
    curvature_from(n, laplacian_at(positions, topo, v, gaussian)?, gaussian)
}

/// H and K (0 unless `gaussian`) from the unit normal and [`laplacian_at`]'s result; `None`
/// when either is not finite.
#[inline]
fn curvature_from(
    n: [f64; 3],
    (lap, area, angle): ([f64; 3], f64, f64),
    gaussian: bool,
) -> Option<(f64, f64)> {
    let h = dot(lap, n) / (4.0 * area);
    let k = if gaussian {
        (2.0 * PI - angle) / area
    } else {
        0.0
    };
    (h.is_finite() && k.is_finite()).then_some((h, k))
}

/// How far the cotangent formula is from consistent on this triangulation: the RMS of the
/// mean-curvature normal's tangential part over the RMS of its normal part, over interior
/// vertices. On a smooth surface `K = 2 H n` exactly; the cotangent Laplacian converges to it
/// pointwise only on regular (e.g. valence-6, symmetric) triangulations, and its tangential
/// part measures the error it has elsewhere (Xu 2004, Hildebrandt, Polthier & Wardetzky 2006:
/// no pointwise convergence on irregular meshes, Delaunay or not: the random hull
/// triangulations below are Delaunay on the sphere, so an intrinsic Delaunay Laplacian would
/// not change them). Measured ratio -> cotan error at 10k vertices: geodesic sphere, icosphere
/// ellipsoid, torus, cylinder and saddle grids 0.0000-0.0007 -> < 0.3 %; 13:1 torus grid
/// 0.0043 -> 0.8 %; random hull spheres (uniform, graded) 0.0072-0.0073 -> 30-34 %; graded
/// random ellipsoid 0.013 -> 45 %. Noise is not measured here (cotan amplifies it: f32
/// rounding 1e4 from the origin gives 22 % at ratio 0.0004; see the auto preset's noise
/// measure). 0 when no vertex qualifies. Cost O(T), parallel.
pub fn tangential_ratio(positions: &[[f64; 3]], topo: &Topology) -> f64 {
    let n = topo.vertex_count();
    let sums: Vec<[f64; 2]> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut acc = [0.0f64; 2];
            let mut corners = Corners::default();
            let end = ((c + 1) * CHUNK).min(n);
            for b in (c * CHUNK..end).step_by(BLOCK) {
                corners.gather(positions, topo, b..(b + BLOCK).min(end));
                corners.compute();
                for v in b..(b + BLOCK).min(end) {
                    let Some(normal) = normalized(vertex_normal(positions, topo, v)) else {
                        continue;
                    };
                    if let Some((lap, area, _)) = corners.laplacian(v - b) {
                        let k = lap.map(|x| x / area);
                        let kn = dot(k, normal);
                        let t = sub(k, normal.map(|x| x * kn));
                        acc[0] += dot(t, t);
                        acc[1] += kn * kn;
                    }
                }
            }
            acc
        })
        .collect();
    let (t, nn) = sums
        .iter()
        .fold((0.0, 0.0), |(a, b), s| (a + s[0], b + s[1]));
    let r = (t / nn).sqrt();
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// Above this [`tangential_ratio`] the bake warns that cotan is unreliable on the mesh
/// (measured: errors below 1 % up to 0.0043, 30-45 % from 0.0072).
pub const TANGENTIAL_WARN: f64 = 0.005;

/// Relative H noise of the cotan formula above which the bake warns (its error is then
/// 10 % of the median |H| or more).
pub const NOISE_WARN: f64 = 0.1;

/// H noise of the cotan formula per unit of normal noise in mean edges, times the mean
/// edge: `sd(H) ~ COTAN_NOISE_GAIN sigma / e^2` for vertex noise sigma on edges e (the
/// Laplacian's weights sum to ~ 4 / e^2 over the one-ring area; measured on the f32 sphere).
pub const COTAN_NOISE_GAIN: f64 = 3.0;

/// The noise cotan sees: the measured normal noise in mean edges (a quartic fit's residual in
/// small balls, as the auto preset measures it, at the samples whose ball the surface does not
/// turn through: elsewhere the residual is the shape a coarse sampling leaves, which is not
/// noise) and the relative H noise it predicts for the cotan formula,
/// `COTAN_NOISE_GAIN nu / (e median |H|)`. The tangential ratio does not see noise (f32
/// rounding 1e4 from the origin leaves it at 0.0004 with cotan 75 % wrong); cotan, a second
/// difference over one ring, amplifies it by 1 / e. Cost O(samples).
pub fn noise(positions: &[[f64; 3]], topo: &Topology) -> (f64, f64) {
    let edges = super::auto::local_edges(positions, topo);
    let m = super::auto::measure_noise(positions, topo, &edges);
    let e = topo.mean_edge_length(positions);
    let rel = COTAN_NOISE_GAIN * m.nu_resolved / (e * m.h);
    (m.nu_resolved, if rel.is_finite() { rel } else { 0.0 })
}

/// The record of an interior vertex from its cotangent H and angle-deficit K
/// (`k = H +- sqrt(max(H^2 - K, 0))`).
fn interior(topo: &Topology, v: usize, h: f64, kg: f64) -> VertexCurvature {
    let d = (h * h - kg).max(0.0).sqrt();
    VertexCurvature {
        mean: h,
        k1: h + d,
        k2: h - d,
        dir1: [0.0; 3],
        dir2: [0.0; 3],
        quality: Quality {
            points: topo.neighbors(v).len() as u32 + 1,
            condition: 0.0,
            fallback: Fallback::None,
        },
    }
}

/// Cotangent curvature for every vertex, with the boundary rule of this module; `fallback`
/// configures the quadric fit used there. k1, k2 (from H and the angle-deficit K,
/// `k = H +- sqrt(max(H^2 - K, 0))`) when `principal`; this estimator gives no directions, so
/// `dir1`/`dir2` stay empty (use the quadric method for directions).
///
/// Requires `topo` from `positions`; `normals` from them too, or empty to compute each on
/// the fly. Deterministic, thread-count independent.
/// Cost: O(T) parallel plus the fits at fallback vertices; memory: the outputs only.
pub fn estimate_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    fallback: &FitParams,
    principal: bool,
) -> Curvature {
    let n = topo.vertex_count();
    let mut mean = filled(n, 0.0);
    let mut quality = filled(n, Quality::UNSET);
    let mut k12 = if principal {
        vec![[0.0; 2]; n]
    } else {
        Vec::new()
    };
    let mut kchunks: Vec<&mut [[f64; 2]]> = k12.chunks_mut(CHUNK).collect();
    kchunks.resize_with(n.div_ceil(CHUNK), Default::default);
    mean.par_chunks_mut(CHUNK)
        .zip(quality.par_chunks_mut(CHUNK))
        .zip(kchunks.into_par_iter())
        .enumerate()
        .for_each(|(c, ((ms, qs), ks))| {
            let mut s: Option<FitScratch> = None;
            let mut corners = Corners::default();
            for k in 0..ms.len() {
                let v = c * CHUNK + k;
                if k % BLOCK == 0 && !principal {
                    corners.gather(positions, topo, v..(v + BLOCK).min(c * CHUNK + ms.len()));
                    corners.compute();
                }
                let normal = match normals.get(v) {
                    Some(&n) => n,
                    None => vertex_normal(positions, topo, v),
                };
                let cotan = normalized(normal).and_then(|n| {
                    let lap = if principal {
                        laplacian_at(positions, topo, v, true)
                    } else {
                        corners.laplacian(k % BLOCK)
                    };
                    curvature_from(n, lap?, principal)
                });
                let r = match cotan {
                    Some((h, kg)) => interior(topo, v, h, kg),
                    None => {
                        let s = s.get_or_insert_with(FitScratch::new);
                        let mut r = curvature_at(positions, topo, normals, v, fallback, s);
                        if r.quality.fallback == Fallback::None {
                            r.quality.fallback = Fallback::Boundary;
                        }
                        r
                    }
                };
                ms[k] = r.mean;
                qs[k] = r.quality;
                if !ks.is_empty() {
                    ks[k] = [r.k1, r.k2];
                }
            }
        });
    let (k1, k2) = if principal {
        (
            k12.iter().map(|k| k[0]).collect(),
            k12.iter().map(|k| k[1]).collect(),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    Curvature {
        mean,
        k1,
        k2,
        dir1: Vec::new(),
        dir2: Vec::new(),
        quality,
        normalization_factor: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::{saddle, torus};
    use crate::mesh::TriMesh;

    /// A torus with jittered vertices (obtuse and skinny triangles), a fin on one edge
    /// (non-manifold), one flipped triangle, an isolated vertex, and an open saddle beside it.
    fn awkward_mesh() -> TriMesh {
        let mut m = torus(1.0, 0.3, 60, 24).mesh;
        let mut s = 0x2545_f491_4f6c_dd1du64;
        for p in m.positions.iter_mut() {
            for x in p.iter_mut() {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                *x += ((s % 2001) as f64 / 1000.0 - 1.0) * 0.02;
            }
        }
        let [a, b, _] = m.triangles[100];
        m.positions.push([3.0, 3.0, 3.0]);
        m.triangles.push([a, b, m.positions.len() as u32 - 1]);
        m.triangles[500].swap(0, 1);
        m.positions.push([7.0, 7.0, 7.0]);
        let off = m.positions.len() as u32;
        let sd = saddle(1.0, 12).mesh;
        m.positions
            .extend(sd.positions.iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
        m.triangles
            .extend(sd.triangles.iter().map(|t| t.map(|i| i + off)));
        m
    }

    #[test]
    fn batched_laplacian_is_bit_identical_to_the_per_vertex_one() {
        let m = awkward_mesh();
        let topo = Topology::build(&m).unwrap();
        let n = m.positions.len();
        let mut corners = Corners::default();
        let (mut some, mut none) = (0, 0);
        for b in (0..n).step_by(BLOCK) {
            let vs = b..(b + BLOCK).min(n);
            corners.gather(&m.positions, &topo, vs.clone());
            // The AVX2 and the portable build of the arithmetic agree bit for bit.
            let mut portable = corners.out.clone();
            corner_terms(&corners.p, &mut portable, corners.m);
            corners.compute();
            let cut = |o: &[Vec<f64>; 5]| {
                o.iter()
                    .flat_map(|c| c[..corners.m].to_vec())
                    .collect::<Vec<_>>()
            };
            for (x, y) in cut(&corners.out).iter().zip(&cut(&portable)) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
            for v in vs {
                let want = laplacian_at(&m.positions, &topo, v, false);
                let got = corners.laplacian(v - b);
                let bits = |r: Option<([f64; 3], f64, f64)>| {
                    r.map(|(l, a, g)| (l.map(f64::to_bits), a.to_bits(), g.to_bits()))
                };
                assert_eq!(bits(got), bits(want), "vertex {v}");
                if want.is_some() {
                    some += 1;
                } else {
                    none += 1;
                }
            }
        }
        assert!(some > 1000 && none > 40, "{some} interior, {none} fallback");
    }

    #[test]
    fn estimates_and_ratio_are_identical_for_any_thread_count() {
        let m = awkward_mesh();
        let topo = Topology::build(&m).unwrap();
        let params = crate::curvature::QuadricFit::FAST.params(0.0, 0.0, false);
        let run = |threads: usize, principal: bool| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let c = estimate_all(&m.positions, &topo, &[], &params, principal);
                let r = tangential_ratio(&m.positions, &topo);
                (
                    c.mean.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    c.k1,
                    r.to_bits(),
                )
            })
        };
        for principal in [false, true] {
            assert_eq!(run(1, principal), run(2, principal));
        }
        // With and without the principal curvatures (the per-vertex path), H is the same.
        assert_eq!(run(2, false).0, run(2, true).0);
    }
}
