//! Vertex adjacency in compact arrays (CSR): neighbours, incident triangles, flags.
//!
//! Degenerate triangles (a repeated index, or zero area) are kept out of the topology and
//! counted. Neighbour lists are sorted by vertex index, which makes every consumer's
//! iteration order (and hence floating-point summation order) a function of the mesh alone.

// `!(x > 0.0)` is deliberate throughout: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::buffer::zeroed;
use super::{cross, dot, sub, validate_parts, TriMesh, CHUNK};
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
    /// The neighbour lists, concatenated (see `neighbor_offsets`).
    pub neighbors: Vec<u32>,
    /// `vertex_triangles[triangle_offsets[v]..triangle_offsets[v + 1]]`: indices into
    /// `triangles` of the valid triangles using v, ascending.
    pub triangle_offsets: Vec<u32>,
    /// The incident-triangle lists, concatenated (see `triangle_offsets`).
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

/// What the first triangle pass learns about one triangle range.
struct RangeCount {
    /// Corners of the range's valid triangles per vertex; turned into each vertex's first
    /// output slot for this range by [`slot_starts`].
    counts: Vec<u32>,
    /// Bit k set: triangle k of the range is degenerate.
    degenerate: Vec<u64>,
    /// Valid triangles in the range.
    valid: usize,
}

/// The first triangle pass over one range: the degeneracy test and the corner count per
/// vertex of the valid triangles; `None` when an index is out of range (`n` vertices).
/// Cost: O(range + n): one test per triangle, 4 B per vertex.
fn count_range(positions: &[[f64; 3]], tris: &[[u32; 3]], n: usize) -> Option<RangeCount> {
    let mut counts = zeroed::<u32>(n);
    let mut degenerate = vec![0u64; tris.len().div_ceil(64)];
    let mut valid = 0;
    for (k, &t) in tris.iter().enumerate() {
        if t.iter().any(|&i| i as usize >= n) {
            return None;
        }
        if is_degenerate(positions, t) {
            degenerate[k / 64] |= 1 << (k % 64);
        } else {
            valid += 1;
            for i in t {
                counts[i as usize] += 1;
            }
        }
    }
    Some(RangeCount {
        counts,
        degenerate,
        valid,
    })
}

/// The vertex -> triangle CSR offsets from the ranges' corner counts, turning each range's
/// count into that (vertex, range) pair's first slot: slots are vertex-major, ranges in order
/// inside a vertex, so each vertex's list comes out in triangle order. Two parallel passes over
/// fixed vertex blocks (block sums, then the fill from the blocks' prefix). Cost: O(V *
/// ranges).
fn slot_starts(ranges: &mut [RangeCount], n: usize) -> Vec<u32> {
    let block_sums: Vec<u32> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|b| {
            let vs = b * CHUNK..((b + 1) * CHUNK).min(n);
            ranges
                .iter()
                .map(|r| r.counts[vs.clone()].iter().sum::<u32>())
                .sum()
        })
        .collect();
    let mut offsets = zeroed::<u32>(n + 1);
    let mut next = 0u32;
    let starts: Vec<u32> = block_sums
        .iter()
        .map(|&s| {
            let start = next;
            next += s;
            start
        })
        .collect();
    offsets[n] = next;
    // blocks[b][r]: range r's counts over block b.
    let mut blocks: Vec<Vec<&mut [u32]>> = (0..starts.len()).map(|_| Vec::new()).collect();
    for r in ranges.iter_mut() {
        for (b, c) in r.counts.chunks_mut(CHUNK).enumerate() {
            blocks[b].push(c);
        }
    }
    offsets[..n]
        .par_chunks_mut(CHUNK)
        .zip(blocks.into_par_iter())
        .zip(starts.into_par_iter())
        .for_each(|((offs, mut counts), mut next)| {
            for (k, o) in offs.iter_mut().enumerate() {
                *o = next;
                for c in counts.iter_mut() {
                    next += std::mem::replace(&mut c[k], next);
                }
            }
        });
    offsets
}

/// The valid triangles (in input order) and the vertex -> triangle CSR (offsets, indices into
/// the valid triangles, ascending per vertex), by a counting sort split by triangle range:
/// each range (one per thread) tests and counts its triangles in its own count array
/// ([`count_range`]), every (vertex, range) pair gets its own output slots ([`slot_starts`]),
/// and the ranges copy their valid triangles and place their corners in parallel. So each
/// vertex's list is in triangle order whatever the number of ranges, with no atomics and no
/// sorting. Errors: an index out of range (the first such triangle named), more valid
/// triangles than u32 slots. Cost: two passes over the triangles, O(T + V * ranges) time; 4 B
/// per corner plus 4 B per vertex and range of scratch.
#[allow(clippy::type_complexity)]
fn incidences(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    ranges: usize,
) -> Result<(Vec<[u32; 3]>, Vec<u32>, Vec<u32>)> {
    let n = positions.len();
    let per = triangles.len().div_ceil(ranges.max(1)).max(1);
    let Some(mut counted) = triangles
        .par_chunks(per)
        .map(|c| count_range(positions, c, n))
        .collect::<Option<Vec<RangeCount>>>()
    else {
        validate_parts(positions, triangles)?; // names the first offending triangle
        bail!("a triangle has a vertex index out of range");
    };
    let total: usize = counted.iter().map(|r| r.valid).sum();
    if total * 3 > u32::MAX as usize {
        bail!(
            "mesh has {total} triangles; at most {} are supported",
            u32::MAX / 3
        );
    }
    let offsets = slot_starts(&mut counted, n);
    let mut valid = zeroed::<[u32; 3]>(total);
    let mut rest: &mut [[u32; 3]] = &mut valid;
    let mut jobs = Vec::with_capacity(counted.len());
    let mut base = 0u32;
    for (c, r) in triangles.chunks(per).zip(counted.iter_mut()) {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(r.valid);
        let len = head.len() as u32;
        jobs.push((c, r, head, base));
        rest = tail;
        base += len;
    }
    let mut incident = zeroed::<u32>(total * 3);
    let out = SharedSlots(incident.as_mut_ptr());
    jobs.into_par_iter().for_each(|(c, r, dst, base)| {
        let fill = &mut r.counts;
        let kept = c
            .iter()
            .enumerate()
            .filter(|&(k, _)| r.degenerate[k / 64] & (1 << (k % 64)) == 0);
        for (j, (d, (_, &t))) in dst.iter_mut().zip(kept).enumerate() {
            *d = t;
            for i in t {
                let slot = &mut fill[i as usize];
                // SAFETY: every (vertex, range) pair owns the slots from its start in
                // `fill` to the next pair's start, inside `incident` (they sum to its
                // length), and only this range writes them, each once.
                unsafe { out.write(*slot as usize, base + j as u32) };
                *slot += 1;
            }
        }
    });
    Ok((valid, offsets, incident))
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
fn concat(parts: &[&[u32]], total: usize) -> Vec<u32> {
    let mut out = zeroed::<u32>(total);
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

/// Appends the sorted neighbours of `v` to `out` and returns its flags, from its incident
/// triangles (`buf`: scratch). Each occurrence of w among the triangles' other corners is one
/// triangle on edge (v, w): once is a boundary edge, three times or more non-manifold.
/// Cost: O(m log m) for m incident triangles. (Measured: a scan of a stack array of distinct
/// neighbours instead of the sort runs 20 % more instructions.)
#[inline]
fn ring(
    v: usize,
    triangles: &[[u32; 3]],
    incident: &[u32],
    out: &mut Vec<u32>,
    buf: &mut Vec<u32>,
) -> u8 {
    buf.clear();
    for &ti in incident {
        for &w in &triangles[ti as usize] {
            if w as usize != v {
                buf.push(w);
            }
        }
    }
    buf.sort_unstable();
    let mut flags = if incident.is_empty() { ISOLATED } else { 0 };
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
        out.push(buf[i]);
        i = j;
    }
    flags
}

/// Neighbour CSR (offsets, sorted lists) and flags of every vertex from the vertex ->
/// triangle CSR. One parallel pass over fixed vertex chunks: each writes its flags and its
/// vertices' list ends relative to the chunk in place and builds its lists in a scratch
/// buffer (in cache). A chunk whose lists are exactly as long as its incidences (every
/// vertex of a closed manifold: as many neighbours as triangles) copies them straight to
/// their guessed place, the incidences' slots in an output laid out like `vertex_triangles`;
/// the other chunks keep theirs. If every chunk fitted, that output is the result (no further
/// copy); otherwise the chunks are concatenated into a new one. The chunks' starts are then
/// added to the ends. Deterministic. Cost: O(T log valence); the lists written once (closed
/// meshes) or twice.
fn rings(
    triangles: &[[u32; 3]],
    triangle_offsets: &[u32],
    vertex_triangles: &[u32],
) -> (Vec<u32>, Vec<u32>, Vec<u8>) {
    let n = triangle_offsets.len() - 1;
    let mut offsets = zeroed::<u32>(n + 1);
    let mut flags = zeroed::<u8>(n);
    let mut guess = zeroed::<u32>(vertex_triangles.len());
    // Each chunk's slice of the guessed layout.
    let mut regions: Vec<&mut [u32]> = Vec::with_capacity(n.div_ceil(CHUNK));
    let mut rest: &mut [u32] = &mut guess;
    for c in 0..n.div_ceil(CHUNK) {
        let len = triangle_offsets[((c + 1) * CHUNK).min(n)] - triangle_offsets[c * CHUNK];
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len as usize);
        regions.push(head);
        rest = tail;
    }
    // Per chunk: its list length, and its lists unless they went to their guessed place.
    let parts: Vec<(u32, Option<Vec<u32>>)> = offsets[1..]
        .par_chunks_mut(CHUNK)
        .zip(flags.par_chunks_mut(CHUNK))
        .zip(regions.into_par_iter())
        .enumerate()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(buf, out), (c, ((ends, fs), region))| {
                out.clear();
                for (k, (end, f)) in ends.iter_mut().zip(fs).enumerate() {
                    let v = c * CHUNK + k;
                    let (s, e) = (triangle_offsets[v], triangle_offsets[v + 1]);
                    let incident = &vertex_triangles[s as usize..e as usize];
                    *f = ring(v, triangles, incident, out, buf);
                    *end = out.len() as u32;
                }
                if out.len() == region.len() {
                    region.copy_from_slice(out);
                    (out.len() as u32, None)
                } else {
                    (out.len() as u32, Some(out.clone()))
                }
            },
        )
        .collect();
    let mut next = 0u32;
    let starts: Vec<u32> = parts
        .iter()
        .map(|p| {
            let start = next;
            next += p.0;
            start
        })
        .collect();
    offsets[1..]
        .par_chunks_mut(CHUNK)
        .zip(starts.par_iter())
        .for_each(|(ends, &s)| ends.iter_mut().for_each(|e| *e += s));
    if parts.iter().all(|p| p.1.is_none()) {
        return (offsets, guess, flags);
    }
    // Sources in chunk order: the guessed place (chunks that fitted) or the kept lists.
    let sources: Vec<&[u32]> = parts
        .iter()
        .enumerate()
        .map(|(c, p)| match &p.1 {
            Some(own) => own.as_slice(),
            None => {
                let s = triangle_offsets[c * CHUNK] as usize;
                &guess[s..s + p.0 as usize]
            }
        })
        .collect();
    let neighbors = concat(&sources, next as usize);
    (offsets, neighbors, flags)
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
        Topology::build_split(mesh, rayon::current_num_threads())
    }

    /// [`Topology::build`] with the triangle passes split into `ranges` ranges (clamped to
    /// 1..=16 and to one per [`TRI_CHUNK`] triangles): the result is the same for any value
    /// (tests compare them).
    fn build_split(mesh: &TriMesh, ranges: usize) -> Result<Topology> {
        // Finite positions here; the indices are checked by the first triangle pass.
        validate_parts(&mesh.positions, &[])?;
        let ranges = ranges
            .clamp(1, 16)
            .min(mesh.triangles.len().div_ceil(TRI_CHUNK).max(1));
        let (triangles, triangle_offsets, vertex_triangles) =
            incidences(&mesh.positions, &mesh.triangles, ranges)?;
        let degenerate_triangles = mesh.triangles.len() - triangles.len();

        let (neighbor_offsets, neighbors, flags) =
            rings(&triangles, &triangle_offsets, &vertex_triangles);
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
    /// `v` lies on an edge used by one valid triangle only.
    pub fn is_boundary(&self, v: usize) -> bool {
        self.flags[v] & BOUNDARY != 0
    }
    /// `v` lies on an edge used by three or more valid triangles.
    pub fn is_non_manifold(&self, v: usize) -> bool {
        self.flags[v] & NON_MANIFOLD != 0
    }
    /// `v` is in no valid triangle.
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

    /// The plain sequential build the parallel passes must reproduce: filter, per-vertex
    /// triangle lists in order, sorted rings with edge multiplicities.
    fn reference(m: &TriMesh) -> Topology {
        let n = m.positions.len();
        let triangles: Vec<[u32; 3]> = m
            .triangles
            .iter()
            .copied()
            .filter(|&t| !is_degenerate(&m.positions, t))
            .collect();
        let mut lists = vec![Vec::new(); n];
        for (i, t) in triangles.iter().enumerate() {
            for &v in t {
                lists[v as usize].push(i as u32);
            }
        }
        let mut t = Topology {
            degenerate_triangles: m.triangles.len() - triangles.len(),
            neighbor_offsets: vec![0],
            triangle_offsets: vec![0],
            ..Default::default()
        };
        for (v, list) in lists.iter().enumerate() {
            let mut around: Vec<u32> = list
                .iter()
                .flat_map(|&i| triangles[i as usize])
                .filter(|&w| w as usize != v)
                .collect();
            around.sort();
            let mut f = if list.is_empty() { ISOLATED } else { 0 };
            for run in around.chunk_by(|a, b| a == b) {
                f |= match run.len() {
                    1 => BOUNDARY,
                    2 => 0,
                    _ => NON_MANIFOLD,
                };
                t.neighbors.push(run[0]);
            }
            t.flags.push(f);
            t.neighbor_offsets.push(t.neighbors.len() as u32);
            t.vertex_triangles.extend_from_slice(list);
            t.triangle_offsets.push(t.vertex_triangles.len() as u32);
        }
        t.triangles = triangles;
        t
    }

    fn assert_same(a: &Topology, b: &Topology, what: &str) {
        assert_eq!(a.triangles, b.triangles, "{what}: triangles");
        assert_eq!(a.degenerate_triangles, b.degenerate_triangles, "{what}");
        assert_eq!(
            a.neighbor_offsets, b.neighbor_offsets,
            "{what}: neighbour offsets"
        );
        assert_eq!(a.neighbors, b.neighbors, "{what}: neighbours");
        assert_eq!(
            a.triangle_offsets, b.triangle_offsets,
            "{what}: triangle offsets"
        );
        assert_eq!(
            a.vertex_triangles, b.vertex_triangles,
            "{what}: vertex triangles"
        );
        assert_eq!(a.flags, b.flags, "{what}: flags");
    }

    /// An open grid (boundary) with, mixed in at random places: fins on existing edges
    /// (non-manifold), repeated-index and collinear triangles (degenerate), a dense fan, and
    /// isolated vertices (unreferenced, or only in degenerate triangles).
    fn hard_mesh(side: usize, seed: u64) -> TriMesh {
        let mut s = seed;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut p = Vec::new();
        for y in 0..side {
            for x in 0..side {
                p.push([x as f64, y as f64, ((x * y) % 7) as f64 * 0.1]);
            }
        }
        let id = |x: usize, y: usize| (y * side + x) as u32;
        let mut t = Vec::new();
        for y in 0..side - 1 {
            for x in 0..side - 1 {
                t.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
                t.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
            }
        }
        let grid = p.len() as u32;
        for _ in 0..t.len() / 50 {
            let k = (rnd() % t.len() as u64) as usize;
            let [a, b, _] = t[k];
            let extra = match rnd() % 4 {
                0 => {
                    p.push([0.5, 0.5, 3.0 + (rnd() % 100) as f64]);
                    [a, b, p.len() as u32 - 1] // a third face on edge (a, b)
                }
                1 => [a, a, b],
                2 => {
                    // Collinear with a and b: zero area.
                    let (pa, pb) = (p[a as usize], p[b as usize]);
                    p.push([
                        2.0 * pb[0] - pa[0],
                        2.0 * pb[1] - pa[1],
                        2.0 * pb[2] - pa[2],
                    ]);
                    [a, b, p.len() as u32 - 1]
                }
                _ => [a, b, (rnd() % u64::from(grid)) as u32], // far, maybe overlapping
            };
            t.insert(k, extra);
        }
        // A fan of 100 triangles around one vertex.
        let hub = id(side / 2, side / 2);
        for k in 0..100 {
            let a = (k as f64) * 0.0628;
            p.push([a.cos(), a.sin(), 5.0]);
            if k > 0 {
                t.push([hub, p.len() as u32 - 2, p.len() as u32 - 1]);
            }
        }
        p.extend(std::iter::repeat_n([9.0, 9.0, 9.0], 5)); // unreferenced
        TriMesh::new(p, t)
    }

    #[test]
    fn parallel_split_matches_the_sequential_reference_on_hard_meshes() {
        for (side, seed) in [(3usize, 1u64), (40, 2), (190, 3)] {
            let m = hard_mesh(side, seed);
            let want = reference(&m);
            assert!(want.degenerate_triangles > 0 || side < 10);
            if side > 100 {
                // Several triangle ranges, vertex blocks and ring chunks are exercised.
                assert!(m.triangles.len() > 4 * TRI_CHUNK && m.positions.len() > 8 * CHUNK);
                assert!(want.flags.iter().any(|&f| f & NON_MANIFOLD != 0));
                assert!(want.flags.iter().any(|&f| f & BOUNDARY != 0));
                assert!(want.flags.iter().any(|&f| f & ISOLATED != 0));
            }
            for ranges in [1, 2, 3, 16] {
                let got = Topology::build_split(&m, ranges).unwrap();
                assert_same(&got, &want, &format!("side {side}, ranges {ranges}"));
            }
            assert_same(&Topology::build(&m).unwrap(), &want, "build");
        }
        // Closed manifolds (every ring chunk goes straight to its guessed place), and the
        // same with one hole (the chunks around it do not).
        let sphere = crate::mesh::shapes::geodesic_sphere(40, 1.0).mesh;
        let mut holed = sphere.clone();
        holed.triangles.remove(holed.triangles.len() / 2);
        for m in [sphere, holed] {
            let want = reference(&m);
            for ranges in [1, 2] {
                let got = Topology::build_split(&m, ranges).unwrap();
                assert_same(&got, &want, &format!("sphere, ranges {ranges}"));
            }
        }
        let empty = TriMesh::new(vec![[0.0; 3]; 3], Vec::new());
        assert_same(
            &Topology::build(&empty).unwrap(),
            &reference(&empty),
            "empty",
        );
    }

    #[test]
    fn errors_name_the_first_bad_vertex_or_triangle() {
        let mut m = hard_mesh(190, 7);
        let last = m.triangles.len() - 1;
        m.triangles[last] = [0, 1, u32::MAX];
        m.triangles[40_000] = [0, m.positions.len() as u32, 2];
        for ranges in [1, 2, 5] {
            let e = Topology::build_split(&m, ranges).unwrap_err().to_string();
            assert!(
                e.contains("triangle 40000 has vertex index out of range"),
                "{e}"
            );
        }
        m.positions[77][1] = f64::INFINITY;
        let e = Topology::build(&m).unwrap_err().to_string();
        assert!(e.contains("vertex 77 has a non-finite position"), "{e}");
    }

    #[test]
    fn out_of_range_index_is_an_error() {
        let m = TriMesh::new(vec![[0.; 3]; 2], vec![[0, 1, 7]]);
        assert!(Topology::build(&m).is_err());
    }
}
