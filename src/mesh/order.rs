//! Vertex order: tells a numbering without locality from one that follows the surface, and
//! renumbers a welded mesh in a spatial order when it has none.
//!
//! Why: every estimator stage reads each vertex's neighbours (its CSR ring, their positions,
//! their incident triangles). When the numbering follows the surface, as exporters, scanners
//! and meshopt's vertex-fetch optimisation leave it, neighbours are near in memory. When it
//! is scattered (a shuffled or hashed vertex buffer), nearly every such read misses the
//! cache, which makes large shuffled meshes several times slower (small ones fit in cache).
//! Renumbering costs a few passes over the vertices and triangles.
//!
//! What it changes: a renumbered mesh is the same surface with other vertex numbers, so
//! every welded vertex's neighbourhood holds the same points in another order. For a given
//! estimator setting its values can differ in the last bits (rounding, never more). `auto`
//! measures an evenly strided sample of vertices by number, so on a renumbered mesh it
//! measures other vertices. On a mesh near one of its thresholds it can then choose another
//! setting, just as it could for the same mesh numbered another way by its exporter.
//! `tests/order.rs` bakes a shuffled sphere equal to the ordered one after f32 rounding, under
//! `fast` and `auto`. A mesh in surface order is never renumbered, so its output stays
//! bit-identical.

use super::weld::Welded;
use rayon::prelude::*;

/// Meshes with fewer welded vertices are never renumbered: their arrays fit in cache.
pub const MIN_VERTICES: usize = 32_768;
/// A triangle whose largest and smallest vertex numbers differ by more than this is
/// "scattered" (its three positions are more than 96 KiB apart in memory).
pub const SPAN: u32 = 4096;
/// Triangles looked at by [`is_scattered`], evenly spaced.
const SAMPLE: usize = 4096;
/// Bits per axis of the grid [`spatial_rank`] sorts by (2^18 cells, a 1 MiB histogram).
const BITS: u32 = 6;

/// Whether the numbering of `vertex_count` vertices has no locality: the mesh is at least
/// [`MIN_VERTICES`] and over a quarter of an even sample of its triangles span more than
/// [`SPAN`] numbers (surface-ordered meshes have few such triangles, shuffled ones nearly all).
/// Cost: O(min(T, 4096)).
pub fn is_scattered(vertex_count: usize, triangles: &[[u32; 3]]) -> bool {
    if vertex_count < MIN_VERTICES || triangles.is_empty() {
        return false;
    }
    let step = triangles.len().div_ceil(SAMPLE);
    let (mut seen, mut wide) = (0usize, 0usize);
    for t in triangles.iter().step_by(step) {
        let lo = t[0].min(t[1]).min(t[2]);
        let hi = t[0].max(t[1]).max(t[2]);
        seen += 1;
        wide += usize::from(hi - lo > SPAN);
    }
    4 * wide > seen
}

/// A spatial numbering of `positions`: `rank[old] = new`, vertices sorted by the Morton code
/// of their cell in a 2^6-per-axis grid over the bounding box, ties by number (stable).
/// Cells of a surface hold a few dozen vertices each at 1M, so consecutive numbers are
/// neighbours on the surface (on a shuffled 1M sphere the median span of a triangle's
/// numbers drops from 499,497 to 47). Requires finite positions. Cost: O(V) time (keys in
/// parallel, then a counting sort over a 1 MiB histogram), 8 B per vertex transient.
pub fn spatial_rank(positions: &[[f64; 3]]) -> Vec<u32> {
    let (lo, hi) = positions
        .par_iter()
        .fold(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), p| {
                (
                    std::array::from_fn(|a| lo[a].min(p[a])),
                    std::array::from_fn(|a| hi[a].max(p[a])),
                )
            },
        )
        .reduce(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |a, b| {
                (
                    std::array::from_fn(|k| a.0[k].min(b.0[k])),
                    std::array::from_fn(|k| a.1[k].max(b.1[k])),
                )
            },
        );
    let cells = (1u32 << BITS) as f64;
    let scale: [f64; 3] = std::array::from_fn(|a| {
        let ext = hi[a] - lo[a];
        if ext > 0.0 {
            cells / ext
        } else {
            0.0
        }
    });
    let mut rank: Vec<u32> = positions
        .par_iter()
        .map(|p| {
            let c: [u32; 3] =
                std::array::from_fn(|a| (((p[a] - lo[a]) * scale[a]) as u32).min((1 << BITS) - 1));
            morton3(c)
        })
        .collect();
    let mut start = vec![0u32; 1 << (3 * BITS)];
    for &k in &rank {
        start[k as usize] += 1;
    }
    let mut sum = 0u32;
    for s in start.iter_mut() {
        let c = *s;
        *s = sum;
        sum += c;
    }
    // The key array becomes the rank in place: one sequential pass.
    for r in rank.iter_mut() {
        let slot = &mut start[*r as usize];
        *r = *slot;
        *slot += 1;
    }
    rank
}

/// Interleaves the low [`BITS`] bits of each coordinate (x lowest).
fn morton3(c: [u32; 3]) -> u32 {
    let mut key = 0;
    for b in 0..BITS {
        for (a, &ca) in c.iter().enumerate() {
            key |= ((ca >> b) & 1) << (3 * b + a as u32);
        }
    }
    key
}

/// Renumbers `w` by [`spatial_rank`] when [`is_scattered`] says its numbering has no
/// locality; returns whether it did. Afterwards `w.mesh` is the same surface (positions
/// permuted, triangles renumbered, in the same triangle order) and `w.remap` still maps every
/// input vertex to its welded vertex, so values scattered back through it land where they
/// did. Cost: O(V + T), parallel; transient 8 B per vertex.
pub fn localize(w: &mut Welded) -> bool {
    let n = w.mesh.positions.len();
    if !is_scattered(n, &w.mesh.triangles) {
        return false;
    }
    let rank = spatial_rank(&w.mesh.positions);
    let mut positions = vec![[0.0; 3]; n];
    for (p, &r) in w.mesh.positions.iter().zip(&rank) {
        positions[r as usize] = *p;
    }
    w.mesh.positions = positions;
    w.mesh
        .triangles
        .par_iter_mut()
        .for_each(|t| *t = t.map(|i| rank[i as usize]));
    w.remap.par_iter_mut().for_each(|r| *r = rank[*r as usize]);
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes;
    use crate::mesh::weld::weld_by_position;

    #[test]
    fn surface_order_is_kept_and_a_shuffle_is_detected() {
        let m = shapes::geodesic_sphere(64, 1.0).mesh; // 40,962 vertices
        assert!(m.positions.len() >= MIN_VERTICES);
        assert!(!is_scattered(m.positions.len(), &m.triangles));
        let (sh, _) = shapes::shuffled(&m, 1);
        assert!(is_scattered(sh.positions.len(), &sh.triangles));
        // Small meshes are left alone whatever their order.
        let s = shapes::geodesic_sphere(20, 1.0).mesh;
        let (sh, _) = shapes::shuffled(&s, 1);
        assert!(!is_scattered(sh.positions.len(), &sh.triangles));
    }

    #[test]
    fn localize_renumbers_consistently_and_restores_locality() {
        let m = shapes::geodesic_sphere(64, 1.0).mesh;
        let (sh, _) = shapes::shuffled(&m, 1);
        let (p, t) = (&sh.positions, &sh.triangles);
        let mut w = weld_by_position(p, t, 0.0).unwrap();
        let before = w.clone();
        assert!(localize(&mut w));
        // A permutation: same multiset of positions, remap onto it, same triangle order.
        let n = p.len();
        let mut hit = vec![false; n];
        for (i, &r) in w.remap.iter().enumerate() {
            assert_eq!(w.mesh.positions[r as usize], p[i], "input vertex {i}");
            hit[r as usize] = true;
        }
        assert!(hit.iter().all(|&h| h));
        for (a, b) in w.mesh.triangles.iter().zip(&before.mesh.triangles) {
            for k in 0..3 {
                assert_eq!(
                    w.mesh.positions[a[k] as usize],
                    before.mesh.positions[b[k] as usize]
                );
            }
        }
        assert!(
            !is_scattered(n, &w.mesh.triangles),
            "spatial order has locality"
        );
        // And an ordered mesh is not touched.
        let mut w2 = weld_by_position(&m.positions, &m.triangles, 0.0).unwrap();
        let keep = w2.clone();
        assert!(!localize(&mut w2));
        assert_eq!(w2.mesh.positions, keep.mesh.positions);
        assert_eq!(w2.remap, keep.remap);
    }

    #[test]
    fn spatial_rank_is_a_stable_permutation_on_flat_and_point_inputs() {
        // Zero extent on some axes (a plane, a single point) must not divide by zero.
        let plane: Vec<[f64; 3]> = (0..1000)
            .map(|i| [(i % 40) as f64, (i / 40) as f64, 0.0])
            .collect();
        let mut s = spatial_rank(&plane);
        s.sort_unstable();
        assert_eq!(s, (0..1000).collect::<Vec<u32>>());
        let point = vec![[1.0, 2.0, 3.0]; 50];
        assert_eq!(spatial_rank(&point), (0..50).collect::<Vec<u32>>());
        // Stable: a row along x in order keeps its order.
        let row: Vec<[f64; 3]> = (0..64).map(|i| [i as f64, 0.0, 0.0]).collect();
        assert_eq!(spatial_rank(&row), (0..64).collect::<Vec<u32>>());
    }
}
