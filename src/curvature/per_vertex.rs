//! The per-vertex loop of the fitted estimators: fixed chunks of output slots filled in
//! parallel ([`per_vertex`]), and [`estimate_all`], the quadric fit at every vertex (batched
//! four at a time by [`super::batch`] where it applies).

use super::batch::{self, Batch};
use super::quadric::{curvature_at, gather, FitParams, FitScratch, VertexCurvature};
use super::{Fallback, Quality};
use crate::mesh::normals::vertex_normal;
use crate::mesh::topology::Topology;
use crate::mesh::CHUNK;
use rayon::prelude::*;

/// The curvature of the `len` vertices from `start`, each handed to
/// `out(offset from start, result)`; the results are [`curvature_at`]'s to the bit, in any
/// order. Vertices are fitted [`batch::LANES`] at a time by [`Batch`] when [`batch::supports`] the
/// parameters, else one by one. Cost: O(len m p^2); one scratch set per call.
fn estimate_chunk(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    params: &FitParams,
    start: usize,
    len: usize,
    out: &mut impl FnMut(usize, VertexCurvature),
) {
    let mut s = FitScratch::new();
    if !batch::supports(params) {
        for k in 0..len {
            out(
                k,
                curvature_at(positions, topo, normals, start + k, params, &mut s),
            );
        }
        return;
    }
    let mut b = Batch::new();
    for k in 0..len {
        let v = start + k;
        if topo.is_isolated(v) {
            out(k, VertexCurvature::zero(1, Fallback::Isolated));
            continue;
        }
        gather(positions, topo, v, params, &mut s);
        let normal = match normals.get(v) {
            Some(&n) => n,
            None => vertex_normal(positions, topo, v),
        };
        if b.push(k, normal, &mut s.points) {
            b.flush(positions, params, &mut s, out);
        }
    }
    b.flush(positions, params, &mut s, out);
}

/// (k1, k2), dir1, dir2 of one vertex.
type Principal = ([f64; 2], [f64; 3], [f64; 3]);

/// Vertices per work chunk of [`estimate_all`]: [`CHUNK`], or fewer on small meshes so that
/// there are at least 32 chunks to share between the threads (10k vertices made 5 chunks of
/// 2048: one thread fitted 3 of them). Each vertex's result does not depend on its chunk, so
/// this changes no value. A multiple of [`batch::LANES`], at least 256.
fn fit_chunk(n: usize) -> usize {
    (n / 32).clamp(256, CHUNK) / batch::LANES * batch::LANES
}

/// Per-vertex mean curvature and quality for all vertices; principal curvatures and
/// directions too when `principal`.
///
/// Requires `topo` built from `positions`, and `normals` from them too or empty (computed on
/// the fly). Deterministic and independent of the thread count (each vertex is a pure function of the mesh). Cost: O(V m p^2), parallel;
/// memory: the outputs plus one [`FitScratch`] per work chunk.
pub fn estimate_all(
    positions: &[[f64; 3]],
    topo: &Topology,
    normals: &[[f64; 3]],
    params: &FitParams,
    principal: bool,
) -> super::Curvature {
    let n = topo.vertex_count();
    per_vertex(n, fit_chunk(n), principal, |start, slots| {
        let len = slots.len();
        estimate_chunk(positions, topo, normals, params, start, len, &mut |k, r| {
            slots.set(k, r)
        });
    })
}

/// One work chunk's output slots of [`per_vertex`]: mean, quality and (when principal
/// curvatures are wanted) k1, k2 and directions of vertices `start..start + len`.
pub(super) struct Slots<'a> {
    mean: &'a mut [f64],
    quality: &'a mut [Quality],
    principal: &'a mut [Principal],
}

impl Slots<'_> {
    /// Vertices in this chunk.
    pub(super) fn len(&self) -> usize {
        self.mean.len()
    }

    /// Stores the result of the chunk's `k`-th vertex.
    #[inline(always)]
    pub(super) fn set(&mut self, k: usize, r: VertexCurvature) {
        self.mean[k] = r.mean;
        self.quality[k] = r.quality;
        if !self.principal.is_empty() {
            self.principal[k] = ([r.k1, r.k2], r.dir1, r.dir2);
        }
    }
}

/// The per-vertex loop shared by the fitted estimators ([`estimate_all`], `auto`'s per-vertex
/// balls): `fit(start, slots)` fills the slots of vertices `start..start + slots.len()`, over
/// fixed chunks of `chunk` vertices in parallel, and the results become a [`super::Curvature`]
/// (k1, k2 and directions only when `principal`). Deterministic whatever the thread count as
/// long as each vertex's result depends on the mesh alone. Cost: the outputs, plus 56 B per
/// vertex transient with `principal`.
pub(super) fn per_vertex(
    n: usize,
    chunk: usize,
    principal: bool,
    fit: impl Fn(usize, &mut Slots) + Sync,
) -> super::Curvature {
    let mut mean = vec![0.0; n];
    let mut quality = vec![Quality::UNSET; n];
    let mut prin: Vec<Principal> = if principal {
        vec![([0.0; 2], [0.0; 3], [0.0; 3]); n]
    } else {
        Vec::new()
    };
    let pchunk = if principal { chunk } else { 1 };
    let mut prin_chunks: Vec<&mut [Principal]> = prin.chunks_mut(pchunk).collect();
    prin_chunks.resize_with(n.div_ceil(chunk), Default::default);
    mean.par_chunks_mut(chunk)
        .zip(quality.par_chunks_mut(chunk))
        .zip(prin_chunks.into_par_iter())
        .enumerate()
        .for_each(|(c, ((mean, quality), principal))| {
            let mut slots = Slots {
                mean,
                quality,
                principal,
            };
            fit(c * chunk, &mut slots);
        });
    let (mut k1, mut k2, mut dir1, mut dir2) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    if principal {
        k1 = prin.iter().map(|p| p.0[0]).collect();
        k2 = prin.iter().map(|p| p.0[1]).collect();
        dir1 = prin.iter().map(|p| p.1).collect();
        dir2 = prin.iter().map(|p| p.2).collect();
    }
    super::Curvature {
        mean,
        k1,
        k2,
        dir1,
        dir2,
        quality,
        normalization_factor: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::quadric::Hood;
    use crate::mesh::shapes::{self, Sampling};
    use crate::mesh::TriMesh;

    /// Meshes with every hard case of a fit: boundaries, high-valence poles, irregular and
    /// graded triangulations, far-offset f32 positions, slivers, an isolated vertex, a flipped
    /// triangle, a lone triangle (too few points).
    fn meshes() -> Vec<TriMesh> {
        let mut out = vec![
            shapes::geodesic_sphere(6, 1.0).mesh,
            shapes::random_sphere(800, 2.0, Sampling::Graded, 3)
                .unwrap()
                .mesh,
            shapes::saddle(1.0, 12).mesh,
            shapes::cylinder(0.5, 3.0, 24, 4).mesh,
            shapes::uv_sphere(96, 12, 1.0).mesh,
            shapes::offset_to_f32(&shapes::torus(1.0, 0.3, 40, 16), [1e4, -2e4, 3e3]).mesh,
        ];
        let mut noisy = shapes::geodesic_sphere(5, 1.0);
        shapes::add_normal_noise(&mut noisy, 0.3, 5);
        out.push(noisy.mesh);
        // A sliver strip, a flipped triangle, a lone triangle and an isolated vertex.
        let mut p = Vec::new();
        let mut t = Vec::new();
        for i in 0..30u32 {
            p.push([i as f64, 0.0, 0.0]);
            p.push([i as f64 + 0.5, 1e-7 * (i as f64).sin(), 1e-9 * i as f64]);
        }
        for i in 0..29u32 {
            let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3);
            t.push([a, c, b]);
            t.push(if i == 10 { [b, d, c] } else { [b, c, d] });
        }
        let n = p.len() as u32;
        p.extend([
            [5.0, 5.0, 5.0],
            [6.0, 5.0, 5.0],
            [5.0, 6.0, 5.2],
            [9.0, 9.0, 9.0],
        ]);
        t.push([n, n + 1, n + 2]);
        out.push(TriMesh::new(p, t));
        out
    }

    #[test]
    fn estimate_all_equals_the_scalar_curvature_at_to_the_bit() {
        let params = |degree, hood, gaussian_weights, offset, directions| FitParams {
            degree,
            hood,
            gaussian_weights,
            refit: false,
            offset,
            directions,
        };
        let sets = [
            params(2, Hood::Rings(2), false, false, false),
            params(2, Hood::Rings(1), false, true, true),
            params(3, Hood::Rings(3), true, false, false),
            params(4, Hood::Rings(3), true, true, true),
            params(2, Hood::Ball(0.3), false, false, true),
        ];
        for (k, mesh) in meshes().iter().enumerate() {
            let topo = Topology::build(mesh).unwrap();
            for p in &sets {
                let c = estimate_all(&mesh.positions, &topo, &[], p, p.directions);
                let mut s = FitScratch::new();
                for v in 0..mesh.positions.len() {
                    let want = curvature_at(&mesh.positions, &topo, &[], v, p, &mut s);
                    let (got, exp) = (
                        (c.mean[v].to_bits(), c.quality[v]),
                        (want.mean.to_bits(), want.quality),
                    );
                    assert_eq!(got.0, exp.0, "mesh {k} {p:?} vertex {v}");
                    assert_eq!(
                        got.1.condition.to_bits(),
                        exp.1.condition.to_bits(),
                        "mesh {k} {p:?} vertex {v}"
                    );
                    assert_eq!(got.1.points, exp.1.points);
                    assert_eq!(got.1.fallback, exp.1.fallback);
                    if p.directions {
                        let b = |x: &[f64]| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
                        assert_eq!(b(&[c.k1[v], c.k2[v]]), b(&[want.k1, want.k2]));
                        assert_eq!(b(&c.dir1[v]), b(&want.dir1));
                        assert_eq!(b(&c.dir2[v]), b(&want.dir2));
                    }
                }
            }
        }
    }
}
