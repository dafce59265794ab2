//! Vertex adjacency in compact arrays (CSR): neighbours, incident triangles, flags.
//!
//! Degenerate triangles (a repeated index, or zero area) are kept out of the topology and
//! counted. Neighbour lists are sorted by vertex index, which makes every consumer's
//! iteration order (and hence floating-point summation order) a function of the mesh alone.

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{cross, dot, sub, TriMesh, CHUNK};
use crate::{bail, Result};
use rayon::prelude::*;

/// Vertex flag: an incident edge is used by exactly one valid triangle.
pub const BOUNDARY: u8 = 1;
/// Vertex flag: an incident edge is used by three or more valid triangles.
pub const NON_MANIFOLD: u8 = 2;
/// Vertex flag: the vertex is in no valid triangle (unreferenced or only in degenerate ones).
pub const ISOLATED: u8 = 4;

/// A triangle is degenerate when twice its area is at most this times its longest squared
/// edge (i.e. its smallest height is below ~1e-12 of its longest edge) — zero area up to
/// rounding of the cross product, scale-free.
const DEGENERATE_RATIO: f64 = 1e-12;

/// Adjacency of a [`TriMesh`] in CSR form. Built by [`Topology::build`].
#[derive(Debug, Clone, Default)]
pub struct Topology {
    /// The valid (non-degenerate) triangles, in input order.
    pub triangles: Vec<[u32; 3]>,
    /// Number of input triangles left out as degenerate.
    pub degenerate_triangles: usize,
    /// `neighbors[neighbor_offsets[v]..neighbor_offsets[v + 1]]`: edge neighbours of v, sorted.
    pub neighbor_offsets: Vec<u32>,
    pub neighbors: Vec<u32>,
    /// `vertex_triangles[triangle_offsets[v]..triangle_offsets[v + 1]]`: indices into
    /// `triangles` of the valid triangles using v, ascending.
    pub triangle_offsets: Vec<u32>,
    pub vertex_triangles: Vec<u32>,
    /// Per-vertex bit set of [`BOUNDARY`], [`NON_MANIFOLD`], [`ISOLATED`].
    pub flags: Vec<u8>,
}

/// True when the triangle has a repeated index or (near-)zero area.
pub fn is_degenerate(positions: &[[f64; 3]], t: [u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [a, b, c] = t.map(|i| positions[i as usize]);
    let (e0, e1, e2) = (sub(b, a), sub(c, a), sub(c, b));
    let n = cross(e0, e1);
    let longest = dot(e0, e0).max(dot(e1, e1)).max(dot(e2, e2));
    // Compare squares to avoid a sqrt; `!(>)` also catches NaN from overflow.
    !(dot(n, n) > (DEGENERATE_RATIO * longest) * (DEGENERATE_RATIO * longest))
}

/// Triangles per work item of the triangle passes (fixed: the split never depends on the
/// thread count).
const TRI_CHUNK: usize = 1 << 14;

/// The non-degenerate triangles in input order. Each fixed chunk marks its degenerate
/// triangles in a bit set and counts the valid ones (in parallel); the valid triangles are then
/// copied, chunk by chunk in parallel, into their place in one output array. Cost: O(T), one
/// degeneracy test per triangle, the output plus 1 bit per triangle.
fn valid_triangles(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let marks: Vec<(usize, Vec<u64>)> = triangles
        .par_chunks(TRI_CHUNK)
        .map(|c| {
            let mut bits = vec![0u64; c.len().div_ceil(64)];
            let mut valid = 0;
            for (k, &t) in c.iter().enumerate() {
                if is_degenerate(positions, t) {
                    bits[k / 64] |= 1 << (k % 64);
                } else {
                    valid += 1;
                }
            }
            (valid, bits)
        })
        .collect();
    let total = marks.iter().map(|m| m.0).sum();
    let mut out = vec![[0u32; 3]; total];
    let mut rest: &mut [[u32; 3]] = &mut out;
    let mut jobs = Vec::with_capacity(marks.len());
    for (c, (valid, bits)) in triangles.chunks(TRI_CHUNK).zip(&marks) {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(*valid);
        jobs.push((c, bits, head));
        rest = tail;
    }
    jobs.into_par_iter().for_each(|(c, bits, dst)| {
        if dst.len() == c.len() {
            dst.copy_from_slice(c);
            return;
        }
        let kept = c
            .iter()
            .enumerate()
            .filter(|&(k, _)| bits[k / 64] & (1 << (k % 64)) == 0);
        for (d, (_, &t)) in dst.iter_mut().zip(kept) {
            *d = t;
        }
    });
    out
}

/// vertex -> incident triangles (CSR offsets and triangle indices, ascending per vertex) by a
/// counting sort split by triangle range: each range (one per thread) counts the corners of its
/// triangles per vertex in its own count array, every (vertex, range) pair then gets its own
/// output slots (vertex-major, ranges in order), and the ranges place their corners in
/// parallel. So each vertex's list is in triangle order whatever the number of ranges, with no
/// atomics and no sorting. Cost: O(T + V * ranges) time; 4 B per corner plus 4 B per vertex
/// and range of scratch.
fn incidences(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let ranges = rayon::current_num_threads()
        .clamp(1, 16)
        .min(triangles.len().div_ceil(TRI_CHUNK).max(1));
    let per = triangles.len().div_ceil(ranges).max(1);
    let mut counts: Vec<Vec<u32>> = triangles
        .par_chunks(per)
        .map(|c| {
            let mut h = vec![0u32; n];
            for t in c {
                for &i in t {
                    h[i as usize] += 1;
                }
            }
            h
        })
        .collect();
    // offsets[v] = first slot of v; each range's count array becomes its first slot per vertex.
    let mut offsets = vec![0u32; n + 1];
    let mut next = 0u32;
    for v in 0..n {
        offsets[v] = next;
        for h in counts.iter_mut() {
            let c = h[v];
            h[v] = next;
            next += c;
        }
    }
    offsets[n] = next;
    let mut incident = vec![0u32; triangles.len() * 3];
    let out = SharedSlots(incident.as_mut_ptr());
    triangles
        .par_chunks(per)
        .zip(counts.par_iter_mut())
        .enumerate()
        .for_each(|(r, (c, fill))| {
            let base = (r * per) as u32;
            for (k, t) in c.iter().enumerate() {
                for &i in t {
                    let slot = &mut fill[i as usize];
                    // SAFETY: every (vertex, range) pair owns the slots from its start in
                    // `fill` to the next pair's start, inside `incident` (they sum to its
                    // length), and only this range writes them, each once.
                    unsafe { out.write(*slot as usize, base + k as u32) };
                    *slot += 1;
                }
            }
        });
    (offsets, incident)
}

/// A pointer into a slot array that ranges of a parallel loop fill at disjoint slots.
#[derive(Clone, Copy)]
struct SharedSlots(*mut u32);
// SAFETY: used only where each slot is written by one task (see `incidences`).
unsafe impl Send for SharedSlots {}
unsafe impl Sync for SharedSlots {}
impl SharedSlots {
    /// # Safety
    /// `i` is in bounds and no other task reads or writes slot `i` during the loop.
    #[inline]
    unsafe fn write(self, i: usize, v: u32) {
        unsafe { *self.0.add(i) = v };
    }
}

/// The concatenation of `parts` (`total` elements), copied in parallel.
fn concat(parts: &[Vec<u32>], total: usize) -> Vec<u32> {
    let mut out = vec![0u32; total];
    let mut rest: &mut [u32] = &mut out;
    let mut jobs = Vec::with_capacity(parts.len());
    for p in parts {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(p.len());
        jobs.push((p, head));
        rest = tail;
    }
    jobs.into_par_iter().for_each(|(p, d)| d.copy_from_slice(p));
    out
}

impl Topology {
    /// Builds the CSR adjacency of `mesh`.
    ///
    /// Requires nothing beyond a valid mesh; out-of-range indices or non-finite positions are
    /// an error. Returns neighbours (sorted), incident valid triangles and per-vertex flags.
    /// Cost: O(V + T) time (a counting sort plus a small per-vertex sort), parallel over
    /// triangle ranges and vertices; memory 4 B per CSR entry (about 48 B per vertex on a
    /// closed mesh).
    pub fn build(mesh: &TriMesh) -> Result<Topology> {
        mesh.validate()?;
        let n = mesh.positions.len();
        let triangles = valid_triangles(&mesh.positions, &mesh.triangles);
        let degenerate_triangles = mesh.triangles.len() - triangles.len();
        if triangles.len() * 3 > u32::MAX as usize {
            bail!(
                "mesh has {} triangles; at most {} are supported",
                triangles.len(),
                u32::MAX / 3
            );
        }
        let (triangle_offsets, vertex_triangles) = incidences(n, &triangles);

        // Pass 1: neighbour counts and flags per vertex. Pass 2: fill the neighbour lists.
        let ring = |v: usize, buf: &mut Vec<u32>| -> u8 {
            buf.clear();
            let (s, e) = (
                triangle_offsets[v] as usize,
                triangle_offsets[v + 1] as usize,
            );
            for &ti in &vertex_triangles[s..e] {
                for &w in &triangles[ti as usize] {
                    if w as usize != v {
                        buf.push(w);
                    }
                }
            }
            buf.sort_unstable();
            // Each occurrence of w is one triangle on edge (v, w).
            let mut flags = if s == e { ISOLATED } else { 0 };
            let mut out = 0;
            let mut i = 0;
            while i < buf.len() {
                let mut j = i + 1;
                while j < buf.len() && buf[j] == buf[i] {
                    j += 1;
                }
                match j - i {
                    1 => flags |= BOUNDARY,
                    2 => {}
                    _ => flags |= NON_MANIFOLD,
                }
                buf[out] = buf[i];
                out += 1;
                i = j;
            }
            buf.truncate(out);
            flags
        };
        // One pass: each fixed chunk of vertices writes its flags and counts in place and
        // returns its neighbour lists, concatenated in chunk order below (deterministic).
        let mut counts = vec![0u32; n];
        let mut flags = vec![0u8; n];
        let parts: Vec<Vec<u32>> = counts
            .par_chunks_mut(CHUNK)
            .zip(flags.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (cs, fs))| {
                let mut buf = Vec::new();
                let mut out = Vec::with_capacity(cs.len() * 7);
                for k in 0..cs.len() {
                    fs[k] = ring(c * CHUNK + k, &mut buf);
                    cs[k] = buf.len() as u32;
                    out.extend_from_slice(&buf);
                }
                out
            })
            .collect();
        let mut neighbor_offsets = vec![0u32; n + 1];
        for v in 0..n {
            neighbor_offsets[v + 1] = neighbor_offsets[v] + counts[v];
        }
        drop(counts);
        let neighbors = concat(&parts, neighbor_offsets[n] as usize);

        Ok(Topology {
            triangles,
            degenerate_triangles,
            neighbor_offsets,
            neighbors,
            triangle_offsets,
            vertex_triangles,
            flags,
        })
    }

    /// Number of vertices (including isolated ones).
    pub fn vertex_count(&self) -> usize {
        self.flags.len()
    }
    /// Sorted edge neighbours of `v`.
    #[inline]
    pub fn neighbors(&self, v: usize) -> &[u32] {
        let (s, e) = (self.neighbor_offsets[v], self.neighbor_offsets[v + 1]);
        &self.neighbors[s as usize..e as usize]
    }
    /// Indices into [`Topology::triangles`] of the valid triangles around `v`.
    #[inline]
    pub fn triangles_of(&self, v: usize) -> &[u32] {
        let (s, e) = (self.triangle_offsets[v], self.triangle_offsets[v + 1]);
        &self.vertex_triangles[s as usize..e as usize]
    }
    pub fn is_boundary(&self, v: usize) -> bool {
        self.flags[v] & BOUNDARY != 0
    }
    pub fn is_non_manifold(&self, v: usize) -> bool {
        self.flags[v] & NON_MANIFOLD != 0
    }
    pub fn is_isolated(&self, v: usize) -> bool {
        self.flags[v] & ISOLATED != 0
    }

    /// Mean length of the unique edges of valid triangles (0 if there are none).
    /// Deterministic: per-chunk sums in fixed chunks, added in chunk order. Cost: O(E).
    pub fn mean_edge_length(&self, positions: &[[f64; 3]]) -> f64 {
        let n = self.vertex_count();
        let (sum, count) = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut s, mut k) = (0.0f64, 0usize);
                for v in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    for &w in self.neighbors(v) {
                        if (w as usize) > v {
                            let d = sub(positions[w as usize], positions[v]);
                            s += dot(d, d).sqrt();
                            k += 1;
                        }
                    }
                }
                (s, k)
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold((0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_square_has_boundary_everywhere() {
        let m = TriMesh::new(
            vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [1., 1., 0.],
                [0., 1., 0.],
                [5., 5., 5.],
            ],
            vec![[0, 1, 2], [0, 2, 3], [0, 0, 1], [0, 1, 1]],
        );
        let t = Topology::build(&m).unwrap();
        assert_eq!(t.degenerate_triangles, 2);
        assert_eq!(t.neighbors(0), &[1, 2, 3]);
        assert_eq!(t.neighbors(1), &[0, 2]);
        assert_eq!(t.triangles_of(0), &[0, 1]);
        assert!(t.is_boundary(0) && !t.is_non_manifold(0));
        assert!(t.is_isolated(4) && t.neighbors(4).is_empty());
        let mel = t.mean_edge_length(&m.positions);
        assert!((mel - (4.0 + 2f64.sqrt()) / 5.0).abs() < 1e-15);
    }

    #[test]
    fn three_faces_on_an_edge_are_non_manifold_and_zero_area_is_degenerate() {
        let m = TriMesh::new(
            vec![
                [0., 0., 0.],
                [1., 0., 0.],
                [0., 1., 0.],
                [0., -1., 0.],
                [0., 0., 1.],
                [2., 0., 0.],
            ],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [0, 1, 5]],
        );
        let t = Topology::build(&m).unwrap();
        assert_eq!(t.degenerate_triangles, 1); // 0,1,5 are collinear
        assert!(t.is_non_manifold(0) && t.is_non_manifold(1));
        assert!(!t.is_non_manifold(2) && t.is_boundary(2));
        assert!(t.is_isolated(5));
    }

    #[test]
    fn out_of_range_index_is_an_error() {
        let m = TriMesh::new(vec![[0.; 3]; 2], vec![[0, 1, 7]]);
        assert!(Topology::build(&m).is_err());
    }
}
