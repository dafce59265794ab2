//! Welding split vertices by position (exact, or within a tolerance).
//!
//! Loaders give one vertex per (position, normal, uv, ...) combination, so a seam splits the
//! surface; curvature needs the connected surface. Welding merges vertices by position and
//! returns the map back so callers can scatter per-vertex results to the split vertices.

use super::buffer::zeroed;
use super::{validate_parts, TriMesh};
use crate::{bail, Result};
use rayon::prelude::*;
use std::collections::HashMap;

/// A welded mesh plus the map from each input vertex to its welded vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Welded {
    /// Welded vertices (positions of each group's first input vertex) and the input triangles
    /// with remapped indices, in input order. Triangles that became degenerate are kept (so
    /// triangle i still corresponds to input triangle i); topology filters them.
    pub mesh: TriMesh,
    /// `remap[i]` = welded index of input vertex i; `remap.len() == positions.len()`.
    pub remap: Vec<u32>,
}

/// Merges vertices with equal positions (`tolerance == 0.0`, bitwise equal after treating
/// -0.0 as 0.0) or within Euclidean distance `tolerance` of a group's first vertex.
///
/// Requires finite positions, in-range indices and a finite `tolerance >= 0` (else an error).
/// Deterministic: vertices are visited in input order and each joins the lowest-numbered
/// existing group whose representative is within `tolerance`; welded vertices are numbered
/// in order of first appearance, so an already welded mesh maps to itself. Groups are not
/// chained transitively (a chain of points each `0.9 * tolerance` apart is not collapsed).
/// Cost: exact, O(V) by a parallel radix sort of position hashes; with a tolerance, O(V)
/// expected with a hash grid of cells about `tolerance` wide (at most 27 cells probed per
/// vertex, a bounded number of groups in each, whatever the coordinates).
/// [`weld_owned`] gives the same result without copying its input.
pub fn weld_by_position(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    tolerance: f64,
) -> Result<Welded> {
    let (first, merged) = leaders(positions, triangles, tolerance)?;
    if !merged {
        // Every vertex leads its own group: `first` is the identity, and so is the remap.
        return Ok(Welded {
            mesh: TriMesh::new(positions.to_vec(), triangles.to_vec()),
            remap: first,
        });
    }
    let welded = leader_positions(positions, &first);
    let remap = number_groups(first);
    let triangles = triangles
        .par_iter()
        .with_min_len(WELD_CHUNK)
        .map(|t| t.map(|v| remap[v as usize]))
        .collect();
    Ok(Welded {
        mesh: TriMesh::new(welded, triangles),
        remap,
    })
}

/// [`weld_by_position`] over owned arrays, with the same result: the positions are moved into
/// the welded mesh when nothing merges (a mesh without seams) and the triangles are renumbered
/// in place, so the weld allocates only its scratch and the remap (no second copy of the mesh:
/// less memory at the bake's peak, no page faults for it); when nothing merges, the triangles
/// are not even read again (the remap is the identity).
pub fn weld_owned(
    positions: Vec<[f64; 3]>,
    mut triangles: Vec<[u32; 3]>,
    tolerance: f64,
) -> Result<Welded> {
    let (first, merged) = leaders(&positions, &triangles, tolerance)?;
    if !merged {
        // Every vertex leads its own group: `first` is the identity, and so is the remap.
        return Ok(Welded {
            mesh: TriMesh::new(positions, triangles),
            remap: first,
        });
    }
    let welded = leader_positions(&positions, &first);
    let remap = number_groups(first);
    triangles
        .par_iter_mut()
        .with_min_len(WELD_CHUNK)
        .for_each(|t| *t = t.map(|v| remap[v as usize]));
    Ok(Welded {
        mesh: TriMesh::new(welded, triangles),
        remap,
    })
}

/// Checks the input and finds each vertex's group leader (`first[i] <= i`, the lowest-numbered
/// vertex of its group); the flag says whether any vertex merged.
fn leaders(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    tolerance: f64,
) -> Result<(Vec<u32>, bool)> {
    validate_parts(positions, triangles)?;
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        bail!("weld tolerance must be finite and >= 0, got {tolerance}");
    }
    if tolerance == 0.0 {
        return Ok(exact_groups(positions));
    }
    let first = tolerance_groups(positions, tolerance);
    let merged = first.par_chunks(WELD_CHUNK).enumerate().any(|(c, f)| {
        f.iter()
            .enumerate()
            .any(|(k, &l)| l as usize != c * WELD_CHUNK + k)
    });
    Ok((first, merged))
}

/// The leaders' positions in input order: the welded vertices, numbered as
/// [`number_groups`] numbers them.
fn leader_positions(positions: &[[f64; 3]], first: &[u32]) -> Vec<[f64; 3]> {
    positions
        .par_iter()
        .zip(first.par_iter())
        .enumerate()
        .with_min_len(WELD_CHUNK)
        .filter(|&(i, (_, &l))| l as usize == i)
        .map(|(_, (p, _))| *p)
        .collect()
}

fn exact_key(p: &[f64; 3]) -> [u64; 3] {
    // +0.0 turns -0.0 into 0.0 so both weld together.
    [
        (p[0] + 0.0).to_bits(),
        (p[1] + 0.0).to_bits(),
        (p[2] + 0.0).to_bits(),
    ]
}

/// A 64-bit mix of the exact key (multiply-xorshift per word, then a final avalanche), so
/// equal positions are adjacent after sorting by it. Collisions of different positions are
/// harmless: runs of equal hash are split by the full key below.
#[inline]
fn key_hash(k: &[u64; 3]) -> u64 {
    const M: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut h = k[0].wrapping_mul(M);
    h = (h ^ (h >> 29) ^ k[1]).wrapping_mul(M);
    h = (h ^ (h >> 31) ^ k[2]).wrapping_mul(M);
    h ^ (h >> 32)
}

/// Vertices per work item of the weld's parallel passes (fixed, so the work split, though it
/// cannot change any result here, does not depend on the thread count either).
const WELD_CHUNK: usize = 1 << 15;

/// Exact groups by sorting instead of a hash map: each vertex becomes one u64, its 32-bit
/// position hash above its index, so sorting the u64s puts equal positions next to each other
/// with their members ascending (no pointer chasing, no table). [`sort_by_hash`] partitions
/// the keys by the hash's top byte and sorts each part in cache, stably; every key is distinct,
/// so this is exactly the order of a full sort. Each part's runs of equal hash then give each
/// vertex's group leader (a collision of different positions is split by the full key): its
/// lowest-numbered member. [`number_groups`] numbers the groups in order of first appearance,
/// exactly as a first-come hash map numbers them.
/// Also returns whether any vertex merged.
/// Cost: O(V): one scatter through memory, three in-cache radix passes, parallel over parts;
/// 24 B per vertex of scratch.
fn exact_groups(positions: &[[f64; 3]]) -> (Vec<u32>, bool) {
    let n = positions.len();
    let mut keys = zeroed::<u64>(n);
    keys.par_chunks_mut(WELD_CHUNK)
        .zip(positions.par_chunks(WELD_CHUNK))
        .enumerate()
        .for_each(|(c, (ks, ps))| {
            for (k, (key, p)) in ks.iter_mut().zip(ps).enumerate() {
                *key = (key_hash(&exact_key(p)) & !0xFFFF_FFFF) | (c * WELD_CHUNK + k) as u64;
            }
        });
    let index = |k: u64| (k & 0xFFFF_FFFF) as u32;
    let (keys, parts) = sort_by_hash(keys);
    // lead[j]: the leader of the vertex at sorted position j, found part by part in parallel
    // (equal positions have equal hashes, so a group never spans two parts).
    let mut lead = zeroed::<u32>(n);
    let mut rest: &mut [u32] = &mut lead;
    let mut jobs = Vec::with_capacity(parts.len());
    let mut at = 0;
    for &len in &parts {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
        jobs.push((&keys[at..at + len], head));
        rest = tail;
        at += len;
    }
    // Each part also says whether any of its vertices joined another's group (checked while
    // the part is still in cache).
    let merged = jobs
        .into_par_iter()
        .map(|(k, l)| {
            part_leaders(positions, k, l);
            k.iter().zip(l.iter()).any(|(&k, &l)| l != index(k))
        })
        .reduce(|| false, |a, b| a || b);
    // Back to vertex order. Most vertices lead their own group (all of them in a mesh without
    // seams, where nothing else is written): start from the identity, in parallel, and write
    // only the others.
    let mut first = zeroed::<u32>(n);
    first
        .par_chunks_mut(WELD_CHUNK)
        .enumerate()
        .for_each(|(c, f)| {
            for (k, x) in f.iter_mut().enumerate() {
                *x = (c * WELD_CHUNK + k) as u32;
            }
        });
    if merged {
        for (&k, &l) in keys.iter().zip(&lead) {
            if l != index(k) {
                first[index(k) as usize] = l;
            }
        }
    }
    (first, merged)
}

/// The group leader of every key of one sorted part (`keys` sorted by hash, index ascending
/// within equal hashes), written to `lead` (aligned with `keys`).
fn part_leaders(positions: &[[f64; 3]], keys: &[u64], lead: &mut [u32]) {
    let index = |k: u64| (k & 0xFFFF_FFFF) as u32;
    let mut reps: Vec<u32> = Vec::new();
    let mut big: Vec<([u64; 3], u32, usize)> = Vec::new();
    let mut j = 0;
    while j < keys.len() {
        let h = keys[j] >> 32;
        let mut e = j + 1;
        while e < keys.len() && keys[e] >> 32 == h {
            e += 1;
        }
        let (run, out) = (&keys[j..e], &mut lead[j..e]);
        j = e;
        if let [only] = run {
            out[0] = index(*only);
            continue;
        }
        if run.len() > 64 {
            // Many vertices on one hash (a huge split fan, or colliding positions): sort the
            // run by full key so the cost stays O(k log k).
            big.clear();
            big.extend(run.iter().enumerate().map(|(r, &k)| {
                let i = index(k);
                (exact_key(&positions[i as usize]), i, r)
            }));
            big.sort_unstable();
            for group in big.chunk_by(|a, b| a.0 == b.0) {
                for &(_, _, r) in group {
                    out[r] = group[0].1;
                }
            }
            continue;
        }
        // Several vertices share a hash: usually all one position (split vertices). Each
        // joins the first earlier member with its exact key, else starts a group; `reps`
        // holds the run's distinct keys (one per group, in ascending first member).
        reps.clear();
        for (&k, o) in run.iter().zip(out.iter_mut()) {
            let i = index(k);
            let key = exact_key(&positions[i as usize]);
            match reps
                .iter()
                .find(|&&r| exact_key(&positions[r as usize]) == key)
            {
                Some(&r) => *o = r,
                None => {
                    *o = i;
                    reps.push(i);
                }
            }
        }
    }
}

/// Turns `first` (each vertex's group leader, `first[i] <= i`, leaders map to themselves)
/// into group numbers in order of first appearance, in place: fixed chunks count their
/// leaders, a prefix sum gives each chunk's first number, then every vertex takes its
/// leader's number. Cost: O(V), parallel, 4 B per vertex of scratch.
fn number_groups(mut first: Vec<u32>) -> Vec<u32> {
    let leaders: Vec<u32> = first
        .par_chunks(WELD_CHUNK)
        .enumerate()
        .map(|(c, f)| {
            let base = c * WELD_CHUNK;
            f.iter()
                .enumerate()
                .filter(|&(k, &l)| l as usize == base + k)
                .count() as u32
        })
        .collect();
    let mut next = 0u32;
    let starts: Vec<u32> = leaders
        .iter()
        .map(|&c| {
            let s = next;
            next += c;
            s
        })
        .collect();
    // rank[i]: the number of leader i (only read for leaders).
    let mut rank = zeroed::<u32>(first.len());
    rank.par_chunks_mut(WELD_CHUNK)
        .zip(first.par_chunks(WELD_CHUNK))
        .enumerate()
        .for_each(|(c, (r, f))| {
            let (base, mut next) = (c * WELD_CHUNK, starts[c]);
            for (k, (r, &l)) in r.iter_mut().zip(f).enumerate() {
                if l as usize == base + k {
                    *r = next;
                    next += 1;
                }
            }
        });
    first
        .par_iter_mut()
        .with_min_len(WELD_CHUNK)
        .for_each(|f| *f = rank[*f as usize]);
    first
}

/// Sorts `keys` (in ascending order of their low 32 bits) by their high 32 bits, stably;
/// since the low bits make every key distinct this is `keys.sort()`. Returns the sorted keys
/// and the lengths of its parts (one per value of the top byte, in order).
///
/// First a counting-sort pass by the top byte (fixed chunks count in parallel; every
/// (byte, chunk) pair gets its own output range, byte-major and chunk order inside a byte,
/// which keeps it stable; the chunks scatter in parallel), then each part, a few thousand keys
/// at 1M, is finished in cache by a least-significant-digit radix sort over the remaining
/// three bytes, parts in parallel. Cost: O(n) time, 8 B per key of scratch.
fn sort_by_hash(mut keys: Vec<u64>) -> (Vec<u64>, Vec<usize>) {
    const CHUNK: usize = 1 << 17;
    if keys.len() < 1 << 12 {
        keys.sort_unstable();
        let n = keys.len();
        return (keys, vec![n]);
    }
    let digit = |k: u64, shift: u32| ((k >> shift) & 0xFF) as usize;
    let counts: Vec<[usize; 256]> = keys
        .par_chunks(CHUNK)
        .map(|c| {
            let mut h = [0usize; 256];
            for &k in c {
                h[digit(k, 56)] += 1;
            }
            h
        })
        .collect();
    let mut sorted = zeroed::<u64>(keys.len());
    let mut outs: Vec<Vec<&mut [u64]>> =
        (0..counts.len()).map(|_| Vec::with_capacity(256)).collect();
    let mut parts = vec![0usize; 256];
    let mut rest: &mut [u64] = &mut sorted;
    for (d, part) in parts.iter_mut().enumerate() {
        for (c, h) in counts.iter().enumerate() {
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(h[d]);
            outs[c].push(head);
            rest = tail;
            *part += h[d];
        }
    }
    keys.par_chunks(CHUNK)
        .zip(outs.into_par_iter())
        .for_each(|(c, mut out)| {
            let mut fill = [0usize; 256];
            for &k in c {
                let d = digit(k, 56);
                out[d][fill[d]] = k;
                fill[d] += 1;
            }
        });
    drop(keys);
    let mut slices = Vec::with_capacity(256);
    let mut rest: &mut [u64] = &mut sorted;
    for &len in &parts {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
        slices.push(head);
        rest = tail;
    }
    slices
        .into_par_iter()
        .for_each_init(Vec::new, |scratch: &mut Vec<u64>, part| {
            scratch.resize(part.len(), 0);
            let mut src: &mut [u64] = part;
            let mut dst: &mut [u64] = scratch;
            for shift in [32u32, 40, 48] {
                let mut h = [0usize; 256];
                for &k in src.iter() {
                    h[digit(k, shift)] += 1;
                }
                let mut sum = 0;
                for c in h.iter_mut() {
                    (*c, sum) = (sum, sum + *c);
                }
                for &k in src.iter() {
                    let d = digit(k, shift);
                    dst[h[d]] = k;
                    h[d] += 1;
                }
                std::mem::swap(&mut src, &mut dst);
            }
            // Three passes: the result is in `scratch`'s buffer; copy it back.
            dst.copy_from_slice(src);
        });
    (sorted, parts)
}

/// Each vertex's group leader within `tol` (groups numbered by creation, each led by the
/// vertex that created it: the lowest-numbered member).
fn tolerance_groups(positions: &[[f64; 3]], tol: f64) -> Vec<u32> {
    tolerance_grid(positions, tol).0
}

/// One axis of a grid key: the index of the cell holding the coordinate, or, far from the
/// origin, the coordinate itself (its bits), where neighbouring floats are more than `tol`
/// apart, so a point within `tol` has exactly the same coordinate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Axis {
    Cell(i64),
    Exact(u64),
}

/// The weld grid: cells of side `cell`, the least power of two >= `tol` (so the division
/// that finds a cell is exact), capped at 2^1023 (then `reach` = 2 cells cover `tol`).
struct Grid {
    cell: f64,
    reach: i64,
    /// Coordinates at least this far from 0 are keyed exactly (2^54 cells: below it floats
    /// are spaced 2 cells apart, so no two distinct ones lie within `tol`).
    exact_from: f64,
}

impl Grid {
    fn new(tol: f64) -> Grid {
        // log2 only guesses the exponent; the loops make it exact.
        let mut cell = pow2(tol.log2().ceil().clamp(-1074.0, 1023.0) as i32);
        while cell < tol && cell < pow2(1023) {
            cell *= 2.0;
        }
        while cell / 2.0 >= tol && cell / 2.0 > 0.0 {
            cell /= 2.0;
        }
        Grid {
            cell,
            reach: if cell >= tol { 1 } else { 2 },
            exact_from: cell * pow2(54),
        }
    }

    fn axis(&self, x: f64) -> Axis {
        if x.abs() >= self.exact_from {
            Axis::Exact(x.to_bits())
        } else if x.abs() < self.cell {
            // Decided by sign: the quotient could be subnormal (inexact); -0.0 is cell 0.
            Axis::Cell(if x < 0.0 { -1 } else { 0 })
        } else {
            Axis::Cell((x / self.cell).floor() as i64)
        }
    }

    /// The keys of the axis values a point within `tol` of one keyed `a` can have.
    fn around(&self, a: Axis) -> impl Iterator<Item = Axis> {
        let (lo, hi, exact) = match a {
            Axis::Cell(c) => (c - self.reach, c + self.reach, None),
            Axis::Exact(b) => (0, 0, Some(b)),
        };
        (lo..=hi).map(move |c| exact.map_or(Axis::Cell(c), Axis::Exact))
    }
}

/// 2^e for e in -1074..=1023, exactly (subnormal below -1022).
fn pow2(e: i32) -> f64 {
    if e >= -1022 {
        f64::from_bits(((e + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (e + 1074))
    }
}

/// [`tolerance_groups`], and the number of distance tests it made. Every group's first
/// vertex lies more than `tol` from every other's, so a cell holds a bounded number of groups
/// whatever the coordinates: O(V) expected, at most 27 cells probed per vertex (cells are keyed
/// without overflow; far from the origin, where floats are coarser than `tol`, by the exact
/// coordinate). Distances are compared in units of the cell (exact: a power of two), so
/// neither `tol^2` nor a squared distance under- or overflows.
fn tolerance_grid(positions: &[[f64; 3]], tol: f64) -> (Vec<u32>, u64) {
    let grid = Grid::new(tol);
    let key = |p: &[f64; 3]| p.map(|x| grid.axis(x));
    let t = tol / grid.cell;
    let t2 = t * t;
    // key -> first group in that cell; `chain[g]` -> next group in the same cell.
    let mut head: HashMap<[Axis; 3], u32> = HashMap::new();
    let mut chain: Vec<u32> = Vec::new();
    let mut rep: Vec<[f64; 3]> = Vec::new();
    // The vertex that started each group, and each vertex's group leader.
    let mut rep_vertex: Vec<u32> = Vec::new();
    let mut first = Vec::with_capacity(positions.len());
    let mut tests = 0u64;
    for (i, p) in positions.iter().enumerate() {
        let c = key(p);
        let mut best = u32::MAX;
        for kx in grid.around(c[0]) {
            for ky in grid.around(c[1]) {
                for kz in grid.around(c[2]) {
                    let mut g = head.get(&[kx, ky, kz]).copied().unwrap_or(u32::MAX);
                    while g != u32::MAX {
                        let q = rep[g as usize];
                        let d = [0, 1, 2].map(|k| (p[k] - q[k]) / grid.cell);
                        tests += 1;
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= t2 && g < best {
                            best = g;
                        }
                        g = chain[g as usize];
                    }
                }
            }
        }
        if best == u32::MAX {
            best = rep.len() as u32;
            rep.push(*p);
            rep_vertex.push(i as u32);
            let prev = head.insert(c, best).unwrap_or(u32::MAX);
            chain.push(prev);
        }
        first.push(rep_vertex[best as usize]);
    }
    (first, tests)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_weld_merges_equal_positions_and_maps_back() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let t = [[0, 1, 2], [3, 5, 2], [4, 3, 2]];
        let w = weld_by_position(&p, &t, 0.0).unwrap();
        assert_eq!(w.remap, vec![0, 1, 2, 1, 0, 3]);
        assert_eq!(w.mesh.positions.len(), 4);
        assert_eq!(w.mesh.triangles, vec![[0, 1, 2], [1, 3, 2], [0, 1, 2]]);
        // Welding again is the identity.
        let w2 = weld_by_position(&w.mesh.positions, &w.mesh.triangles, 0.0).unwrap();
        assert_eq!(w2.remap, vec![0, 1, 2, 3]);
    }

    /// The first-come hash map the exact weld replaced: the reference for its numbering.
    fn hash_map_groups(positions: &[[f64; 3]]) -> Vec<u32> {
        let mut map: HashMap<[u64; 3], u32> = HashMap::new();
        positions
            .iter()
            .map(|p| {
                let next = map.len() as u32;
                *map.entry(exact_key(p)).or_insert(next)
            })
            .collect()
    }

    #[test]
    fn sorted_exact_weld_numbers_groups_like_a_first_come_map() {
        let mut s = 0x1234_5678_9abc_def0u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        for case in 0..200 {
            let n = 1 + (rnd() % 3000) as usize;
            let pool = 1 + rnd() % (n as u64);
            let mut p: Vec<[f64; 3]> = Vec::with_capacity(n);
            for _ in 0..n {
                let k = rnd() % pool;
                // -0.0 and 0.0 in the same slot must weld.
                let z = if rnd() % 2 == 0 { 0.0 } else { -0.0 };
                p.push([
                    k as f64 * 0.25,
                    (k % 7) as f64,
                    if k % 5 == 0 { z } else { 1.0 },
                ]);
            }
            // A run of more than 64 equal positions takes the sorting branch.
            if case % 10 == 0 {
                p.extend(std::iter::repeat_n([9.0, 9.0, 9.0], 100));
            }
            let w = weld_by_position(&p, &[], 0.0).unwrap();
            assert_eq!(w.remap, hash_map_groups(&p), "case {case}");
            for (i, &r) in w.remap.iter().enumerate() {
                assert_eq!(exact_key(&w.mesh.positions[r as usize]), exact_key(&p[i]));
            }
        }
    }

    #[test]
    fn hash_sort_is_a_full_sort_in_parts_of_one_top_byte() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for (n, spread) in [
            (5000usize, 1u64 << 32),
            (300_000, 1000),
            (200_000, 3),
            (100, 7),
        ] {
            let keys: Vec<u64> = (0..n as u64)
                .map(|i| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    // Few distinct hashes, spread over the top byte too.
                    let h = (s % spread).wrapping_mul(0x9E37_79B9) as u32;
                    (u64::from(h) << 32) | i
                })
                .collect();
            let mut want = keys.clone();
            want.sort_unstable();
            let (got, parts) = sort_by_hash(keys);
            assert_eq!(got, want, "n {n}, spread {spread}");
            assert_eq!(parts.iter().sum::<usize>(), n);
            let mut at = 0;
            for &len in &parts {
                let part = &got[at..at + len];
                assert!(part.iter().all(|k| k >> 56 == part[0] >> 56) || parts.len() == 1);
                at += len;
            }
        }
    }

    #[test]
    fn large_exact_weld_takes_the_radix_path_and_numbers_like_a_map() {
        // Far over the sort's small-input threshold, split 1-6 ways, shuffled.
        let mut s = 0x0123_4567_89ab_cdefu64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut p: Vec<[f64; 3]> = Vec::new();
        for k in 0..60_000u64 {
            for _ in 0..1 + rnd() % 6 {
                p.push([k as f64 * 0.5, (k % 97) as f64, -((k % 13) as f64)]);
            }
        }
        for i in (1..p.len()).rev() {
            p.swap(i, (rnd() % (i as u64 + 1)) as usize);
        }
        p.extend(std::iter::repeat_n([1e9, 1e9, 1e9], 300));
        assert!(p.len() > 1 << 17);
        let w = weld_by_position(&p, &[], 0.0).unwrap();
        assert_eq!(w.remap, hash_map_groups(&p));
        assert_eq!(w.mesh.positions.len(), 60_001);
    }

    #[test]
    fn owned_and_borrowed_welds_agree_with_and_without_merges() {
        // Distinct positions (nothing merges: the identity shortcut) and the same with every
        // 7th vertex duplicated at the end (merges), both far over the radix threshold.
        let n = 50_000u32;
        let distinct: Vec<[f64; 3]> = (0..n)
            .map(|i| [f64::from(i), f64::from(i % 13), -f64::from(i % 101)])
            .collect();
        let tris: Vec<[u32; 3]> = (0..n - 2).map(|i| [i, i + 1, (i * 7 + 2) % n]).collect();
        let mut split = distinct.clone();
        split.extend((0..n).step_by(7).map(|i| distinct[i as usize]));
        let mut split_tris = tris.clone();
        for (k, t) in split_tris.iter_mut().enumerate().step_by(5) {
            t[0] = n + (k as u32 % (n / 7));
        }
        for (p, t, merges) in [(&distinct, &tris, false), (&split, &split_tris, true)] {
            let a = weld_by_position(p, t, 0.0).unwrap();
            let b = weld_owned(p.clone(), t.clone(), 0.0).unwrap();
            assert_eq!(a, b);
            assert_eq!(a.remap, hash_map_groups(p));
            assert_eq!(a.mesh.positions.len() < p.len(), merges);
            if !merges {
                assert!(a.remap.iter().enumerate().all(|(i, &r)| r as usize == i));
                assert_eq!(&a.mesh.triangles, t);
            }
        }
    }

    #[test]
    fn tolerance_weld_uses_distance_not_cells() {
        let p = [
            [0.0, 0.0, 0.0],
            [0.0999, 0.0, 0.0], // within 0.1 of vertex 0 although in another cell
            [0.25, 0.0, 0.0],
            [0.0, 0.0, 0.1001], // just outside
        ];
        let w = weld_by_position(&p, &[], 0.1).unwrap();
        assert_eq!(w.remap, vec![0, 0, 1, 2]);
    }

    /// The definition the grid implements: each vertex joins the lowest-numbered group whose
    /// first vertex is within `tol` (compared as the grid compares, in units of its cell).
    fn brute_groups(positions: &[[f64; 3]], tol: f64) -> Vec<u32> {
        let c = Grid::new(tol).cell;
        let t2 = (tol / c) * (tol / c);
        let mut reps: Vec<usize> = Vec::new();
        let mut first = Vec::new();
        for (i, p) in positions.iter().enumerate() {
            let within = |q: &[f64; 3]| {
                let d = [0, 1, 2].map(|k| (p[k] - q[k]) / c);
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= t2
            };
            match reps.iter().find(|&&r| within(&positions[r])) {
                Some(&r) => first.push(r as u32),
                None => {
                    reps.push(i);
                    first.push(i as u32);
                }
            }
        }
        first
    }

    #[test]
    fn tolerance_grid_matches_its_definition_at_every_magnitude() {
        let mut rng = crate::mesh::shapes::Rng::new(11);
        for (centre, tol) in [
            (0.0f64, 0.1f64),
            (1e18, 1e-6),
            (1e10, 1e-12),
            (1e300, 1e290),
            (-3e15, 0.25),
            (1.0, 1e-320),
            (0.0, 1.7e308),
            (1e-300, 1e-310),
        ] {
            let mut p: Vec<[f64; 3]> = Vec::new();
            for _ in 0..400 {
                // Clusters a few tolerances wide, some points a few ulps apart.
                let base: [f64; 3] =
                    std::array::from_fn(|_| centre * (1.0 + rng.uniform() * 1e-12));
                for _ in 0..3 {
                    let q: [f64; 3] = std::array::from_fn(|k| {
                        let x = base[k] + (rng.uniform() - 0.5) * 3.0 * tol.min(1e307);
                        if rng.uniform() < 0.3 {
                            f64::from_bits(base[k].to_bits() + (rng.uniform() * 3.0) as u64)
                        } else if x.is_finite() {
                            x
                        } else {
                            base[k]
                        }
                    });
                    p.push(q);
                }
            }
            assert_eq!(
                tolerance_groups(&p, tol),
                brute_groups(&p, tol),
                "{centre:e} {tol:e}"
            );
        }
    }

    #[test]
    fn tolerance_grid_is_linear_whatever_the_coordinates() {
        // Distinct points along a line far from the origin, or spaced far wider than a tiny
        // tolerance: the grid once saturated its cell index there and put every point in one
        // cell (n^2 / 2 distance tests).
        let n = 20_000;
        let cases: [(f64, f64, f64); 4] = [
            (1e18, 256.0, 1e-6),
            (1e10, 4e-6, 1e-12),
            (-1e300, 1e285, 1.0),
            (0.0, 1e-3, 1e-300),
        ];
        for (start, step, tol) in cases {
            let p: Vec<[f64; 3]> = (0..n)
                .map(|i| [start + i as f64 * step, start, 0.5 * step * (i % 3) as f64])
                .collect();
            let (first, tests) = tolerance_grid(&p, tol);
            assert!(
                first.iter().enumerate().all(|(i, &f)| f as usize == i),
                "{start:e} {tol:e}"
            );
            assert!(
                tests <= 4 * n as u64,
                "{start:e} {tol:e}: {tests} distance tests for {n} points"
            );
        }
        // Many points within one tolerance merge into a bounded number of groups, so the tests
        // stay linear too.
        let mut rng = crate::mesh::shapes::Rng::new(3);
        let p: Vec<[f64; 3]> = (0..n)
            .map(|_| std::array::from_fn(|_| 1e18 + rng.uniform() * 4096.0))
            .collect();
        let (_, tests) = tolerance_grid(&p, 1000.0);
        assert!(
            tests <= 200 * n as u64,
            "{tests} distance tests for {n} points"
        );
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let e = weld_by_position(&p, &[[0, 1, 2]], 0.0).unwrap_err();
        assert!(e.to_string().contains("triangle 0"), "{e}");
        let e = weld_by_position(&[[f64::NAN, 0.0, 0.0]], &[], 0.0).unwrap_err();
        assert!(e.to_string().contains("vertex 0"), "{e}");
        assert!(weld_by_position(&p, &[], -1.0).is_err());
        assert!(weld_by_position(&p, &[], f64::NAN).is_err());
    }
}
