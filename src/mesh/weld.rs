//! Welding split vertices by position (exact, or within a tolerance).
//!
//! Loaders give one vertex per (position, normal, uv, ...) combination, so a seam splits the
//! surface; curvature needs the connected surface. Welding merges vertices by position and
//! returns the map back so callers can scatter per-vertex results to the split vertices.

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
/// Cost: exact, O(V log V) by a parallel sort of position hashes; with a tolerance, O(V)
/// expected with a hash grid of cell size `tolerance` (27 cells probed per vertex).
pub fn weld_by_position(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    tolerance: f64,
) -> Result<Welded> {
    validate_parts(positions, triangles)?;
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        bail!("weld tolerance must be finite and >= 0, got {tolerance}");
    }
    let remap = if tolerance == 0.0 {
        exact_groups(positions)
    } else {
        tolerance_groups(positions, tolerance)
    };
    let welded_count = remap.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut welded_positions = Vec::with_capacity(welded_count);
    if welded_count == positions.len() {
        // Nothing merged: groups are numbered in input order, so remap is the identity.
        welded_positions.extend_from_slice(positions);
    } else {
        for (i, &r) in remap.iter().enumerate() {
            if r as usize == welded_positions.len() {
                welded_positions.push(positions[i]);
            }
        }
    }
    let triangles = triangles
        .par_iter()
        .map(|t| {
            [
                remap[t[0] as usize],
                remap[t[1] as usize],
                remap[t[2] as usize],
            ]
        })
        .collect();
    Ok(Welded {
        mesh: TriMesh::new(welded_positions, triangles),
        remap,
    })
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

/// Exact groups by sorting (hash, index) pairs instead of a hash map: a parallel sort of 16-byte
/// records (no pointer chasing, no table), then one pass over the runs. Equal positions get
/// the same hash, so each group is inside one run of equal hash, its members ascending; the
/// group's first member is the lowest-numbered vertex. Groups are then numbered in order of
/// first appearance, exactly as a first-come hash map numbers them.
/// Cost: O(V log V) (about 30 ms per 1M vertices on 2 cores), 16 B per vertex of scratch.
fn exact_groups(positions: &[[f64; 3]]) -> Vec<u32> {
    let n = positions.len();
    let mut order: Vec<(u64, u32)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| (key_hash(&exact_key(p)), i as u32))
        .collect();
    order.par_sort_unstable();
    // first[i]: the lowest-numbered vertex with vertex i's position (<= i).
    let mut first = vec![0u32; n];
    let mut reps: Vec<u32> = Vec::new();
    for run in order.chunk_by(|a, b| a.0 == b.0) {
        if let [(_, only)] = run {
            first[*only as usize] = *only;
            continue;
        }
        if run.len() > 64 {
            // Many vertices on one hash (a huge split fan, or colliding positions): sort the
            // run by full key so the cost stays O(k log k).
            let mut m: Vec<([u64; 3], u32)> = run
                .iter()
                .map(|&(_, i)| (exact_key(&positions[i as usize]), i))
                .collect();
            m.sort_unstable();
            for group in m.chunk_by(|a, b| a.0 == b.0) {
                for &(_, i) in group {
                    first[i as usize] = group[0].1;
                }
            }
            continue;
        }
        // Several vertices share a hash: usually all one position (split vertices). Each
        // joins the first earlier member with its exact key, else starts a group; `reps`
        // holds the run's distinct keys (one per group, in ascending first member).
        reps.clear();
        for &(_, i) in run {
            let k = exact_key(&positions[i as usize]);
            match reps
                .iter()
                .find(|&&r| exact_key(&positions[r as usize]) == k)
            {
                Some(&r) => first[i as usize] = r,
                None => {
                    first[i as usize] = i;
                    reps.push(i);
                }
            }
        }
    }
    drop(order);
    let mut remap = vec![0u32; n];
    let mut next = 0u32;
    for i in 0..n {
        let f = first[i] as usize;
        if f == i {
            remap[i] = next;
            next += 1;
        } else {
            remap[i] = remap[f];
        }
    }
    remap
}

fn tolerance_groups(positions: &[[f64; 3]], tol: f64) -> Vec<u32> {
    // Grid of cell size `tol`: any point within `tol` lies in one of the 27 surrounding cells.
    // `as i64` saturates, so absurd coordinate / tolerance ratios merge cells (still correct
    // distances are checked below) instead of overflowing.
    let cell = |p: &[f64; 3]| -> [i64; 3] {
        [
            (p[0] / tol).floor() as i64,
            (p[1] / tol).floor() as i64,
            (p[2] / tol).floor() as i64,
        ]
    };
    let tol2 = tol * tol;
    // cell -> first group in that cell; `chain[g]` -> next group in the same cell.
    let mut head: HashMap<[i64; 3], u32> = HashMap::new();
    let mut chain: Vec<u32> = Vec::new();
    let mut rep: Vec<[f64; 3]> = Vec::new();
    let mut remap = Vec::with_capacity(positions.len());
    for p in positions {
        let c = cell(p);
        let mut best = u32::MAX;
        for dx in -1i64..=1 {
            for dy in -1i64..=1 {
                for dz in -1i64..=1 {
                    let key = [
                        c[0].saturating_add(dx),
                        c[1].saturating_add(dy),
                        c[2].saturating_add(dz),
                    ];
                    let mut g = head.get(&key).copied().unwrap_or(u32::MAX);
                    while g != u32::MAX {
                        let q = rep[g as usize];
                        let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= tol2 && g < best {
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
            let prev = head.insert(c, best).unwrap_or(u32::MAX);
            chain.push(prev);
        }
        remap.push(best);
    }
    remap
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
