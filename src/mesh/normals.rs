//! Per-vertex normals from incident triangles.

use super::topology::Topology;
use super::{add, cross, dot, normalized, scale, sub, CHUNK};
use rayon::prelude::*;

/// Twice the area vector of triangle `t` (right-handed winding), unnormalised.
#[inline]
pub fn triangle_area_vector(positions: &[[f64; 3]], t: [u32; 3]) -> [f64; 3] {
    let [a, b, c] = t.map(|i| positions[i as usize]);
    cross(sub(b, a), sub(c, a))
}

/// Unit vertex normals: area-weighted sum of incident triangle normals.
///
/// Where the winding around a vertex is inconsistent (an edge to a neighbour traversed the
/// same way by two triangles), the fan is first re-oriented locally by propagation across
/// its edges, keeping the orientation of the larger total area; so a vertex next to an
/// inconsistently wound triangle still gets the majority's normal instead of a vector
/// pulled towards zero.
///
/// Requires `topo` built from the same positions. Returns one normal per vertex; `[0,0,0]`
/// where none is defined (isolated vertex, or incident normals cancelling exactly) — callers
/// must handle that. Cost: O(T) (each triangle visited once per corner), parallel; allocates
/// only for inconsistently wound fans.
pub fn vertex_normals(positions: &[[f64; 3]], topo: &Topology) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; topo.vertex_count()];
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (k, o) in chunk.iter_mut().enumerate() {
                *o = vertex_normal(positions, topo, c * CHUNK + k);
            }
        });
    out
}

/// The (next, prev) neighbours of `v` in triangle `t` following its winding.
#[inline]
fn fan_edges(t: [u32; 3], v: u32) -> (u32, u32) {
    if t[0] == v {
        (t[1], t[2])
    } else if t[1] == v {
        (t[2], t[0])
    } else {
        (t[0], t[1])
    }
}

/// The normal of one vertex as in [`vertex_normals`].
pub fn vertex_normal(positions: &[[f64; 3]], topo: &Topology, v: usize) -> [f64; 3] {
    let tris = topo.triangles_of(v);
    let vv = v as u32;
    let consistent = consistently_wound(topo, vv, tris);
    let mut sum = [0.0; 3];
    if consistent {
        for &t in tris {
            sum = add(
                sum,
                triangle_area_vector(positions, topo.triangles[t as usize]),
            );
        }
    } else {
        let sign = orient_fan(positions, topo, vv, tris);
        for (&t, &s) in tris.iter().zip(&sign) {
            let a = triangle_area_vector(positions, topo.triangles[t as usize]);
            sum = add(sum, scale(a, s));
        }
    }
    normalized(sum).unwrap_or([0.0; 3])
}

/// Fans up to this many triangles are checked and oriented pairwise (no allocation); larger
/// ones (high-valence hubs) by sorting, so the cost stays O(m log m) in the valence m.
const PAIRWISE_MAX: usize = 32;

/// Consistent winding around `v`: no neighbour is "next" (or "prev") in two of its triangles.
/// Cost: O(m^2) pairwise up to [`PAIRWISE_MAX`] triangles, else O(m log m) (allocates).
fn consistently_wound(topo: &Topology, v: u32, tris: &[u32]) -> bool {
    if tris.len() <= PAIRWISE_MAX {
        // Each triangle's (next, prev) once, on the stack.
        let mut e = [(0u32, 0u32); PAIRWISE_MAX];
        for (slot, &t) in e.iter_mut().zip(tris) {
            *slot = fan_edges(topo.triangles[t as usize], v);
        }
        let e = &e[..tris.len()];
        for (i, &(ni, pi)) in e.iter().enumerate() {
            if e[i + 1..].iter().any(|&(nj, pj)| ni == nj || pi == pj) {
                return false;
            }
        }
        return true;
    }
    let (mut next, mut prev): (Vec<u32>, Vec<u32>) = tris
        .iter()
        .map(|&t| fan_edges(topo.triangles[t as usize], v))
        .unzip();
    next.sort_unstable();
    prev.sort_unstable();
    let distinct = |x: &[u32]| x.windows(2).all(|w| w[0] != w[1]);
    distinct(&next) && distinct(&prev)
}

/// Per-triangle signs (+1/-1) making the fan around `v` consistently wound: breadth-first
/// over triangles sharing an edge with `v`, then the whole set negated if the flipped
/// triangles outweigh (by area) the kept ones. Rare path; allocates.
///
/// Cost: O(m^2) up to [`PAIRWISE_MAX`] triangles; above, the same traversal (same visiting
/// order, same signs) finds the triangles sharing an edge through a sorted index instead of a
/// scan, O(m log m).
fn orient_fan(positions: &[[f64; 3]], topo: &Topology, v: u32, tris: &[u32]) -> Vec<f64> {
    let edges: Vec<(u32, u32)> = tris
        .iter()
        .map(|&t| fan_edges(topo.triangles[t as usize], v))
        .collect();
    let mut sign = if tris.len() <= PAIRWISE_MAX {
        fan_signs_pairwise(&edges)
    } else {
        fan_signs_indexed(&edges)
    };
    let balance: f64 = tris
        .iter()
        .zip(&sign)
        .map(|(&t, &s)| {
            let a = triangle_area_vector(positions, topo.triangles[t as usize]);
            s * dot(a, a).sqrt()
        })
        .sum();
    if balance < 0.0 {
        sign.iter_mut().for_each(|s| *s = -*s);
    }
    sign
}

/// The shared-edge test of the fan traversal: +1 when triangle j (edges `(nj, pj)`) continues
/// the orientation of a triangle whose oriented edges are `(ni, pi)`, -1 when it is flipped
/// against it, None when they share no edge.
#[inline]
fn relative_sign((ni, pi): (u32, u32), (nj, pj): (u32, u32)) -> Option<f64> {
    // Shared edge to w: consistent iff w is "next" in one and "prev" in the other.
    if nj == pi || pj == ni {
        Some(1.0)
    } else if nj == ni || pj == pi {
        Some(-1.0)
    } else {
        None
    }
}

/// Breadth-first (stack order) sign propagation over the fan, scanning every triangle per step.
fn fan_signs_pairwise(edges: &[(u32, u32)]) -> Vec<f64> {
    let m = edges.len();
    let mut sign = vec![0.0f64; m];
    let mut queue = Vec::with_capacity(m);
    for seed in 0..m {
        if sign[seed] != 0.0 {
            continue;
        }
        sign[seed] = 1.0;
        queue.clear();
        queue.push(seed);
        while let Some(i) = queue.pop() {
            let (ni, pi) = if sign[i] > 0.0 {
                edges[i]
            } else {
                (edges[i].1, edges[i].0)
            };
            for j in 0..m {
                if sign[j] != 0.0 {
                    continue;
                }
                if let Some(s) = relative_sign((ni, pi), edges[j]) {
                    sign[j] = s;
                    queue.push(j);
                }
            }
        }
    }
    sign
}

/// [`fan_signs_pairwise`] with the scan replaced by an index: the triangles having neighbour w
/// as "next" or "prev" (those sharing edge (v, w)), each list consumed once. Every triangle in
/// such a list shares an edge with the popped one, so the scan would sign all of it; visiting
/// the union of the (at most four) lists in ascending order reproduces the scan exactly.
fn fan_signs_indexed(edges: &[(u32, u32)]) -> Vec<f64> {
    let m = edges.len();
    // (neighbour, triangle) sorted: the triangles touching each neighbour, ascending.
    let mut by_w: Vec<(u32, u32)> = Vec::with_capacity(2 * m);
    for (j, &(n, p)) in edges.iter().enumerate() {
        by_w.push((n, j as u32));
        if p != n {
            by_w.push((p, j as u32));
        }
    }
    by_w.sort_unstable();
    let mut consumed = vec![false; by_w.len()];
    let mut sign = vec![0.0f64; m];
    let mut queue = Vec::with_capacity(m);
    let mut candidates: Vec<u32> = Vec::new();
    for seed in 0..m {
        if sign[seed] != 0.0 {
            continue;
        }
        sign[seed] = 1.0;
        queue.clear();
        queue.push(seed);
        while let Some(i) = queue.pop() {
            let (ni, pi) = if sign[i] > 0.0 {
                edges[i]
            } else {
                (edges[i].1, edges[i].0)
            };
            candidates.clear();
            for w in [ni, pi] {
                let start = by_w.partition_point(|&(x, _)| x < w);
                if start < by_w.len() && by_w[start].0 == w && !consumed[start] {
                    consumed[start] = true;
                    let end = start + by_w[start..].partition_point(|&(x, _)| x == w);
                    candidates.extend(by_w[start..end].iter().map(|&(_, j)| j));
                }
            }
            candidates.sort_unstable();
            candidates.dedup();
            for &j in &candidates {
                let j = j as usize;
                if sign[j] != 0.0 {
                    continue;
                }
                if let Some(s) = relative_sign((ni, pi), edges[j]) {
                    sign[j] = s;
                    queue.push(j);
                }
            }
        }
    }
    sign
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriMesh;

    /// xorshift64: deterministic randomness without a dependency.
    fn rng(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    #[test]
    fn indexed_fan_orientation_equals_the_pairwise_scan() {
        // Random fans around vertex 0 with neighbour ids from a small pool, so edges repeat,
        // windings conflict and the traversal has several components.
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..3000 {
            let m = 1 + (rng(&mut s) % 120) as usize;
            let pool = 2 + rng(&mut s) % (m as u64 + 2);
            let edges: Vec<(u32, u32)> = (0..m)
                .map(|_| {
                    let n = 1 + (rng(&mut s) % pool) as u32;
                    let mut p = 1 + (rng(&mut s) % pool) as u32;
                    if p == n {
                        p = n + 1;
                    }
                    (n, p)
                })
                .collect();
            assert_eq!(
                fan_signs_pairwise(&edges),
                fan_signs_indexed(&edges),
                "case {case}"
            );
        }
    }

    #[test]
    fn sorted_winding_check_equals_the_pairwise_one() {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        for case in 0..500 {
            // A closed fan of m triangles around vertex 0, some of them flipped.
            let m = 3 + (rng(&mut s) % 100) as u32;
            let flips = rng(&mut s) % 3; // 0: consistent
            let mut tris: Vec<[u32; 3]> = (0..m).map(|i| [0, 1 + i, 1 + (i + 1) % m]).collect();
            for _ in 0..flips {
                let k = (rng(&mut s) % m as u64) as usize;
                tris[k].swap(1, 2);
            }
            let p: Vec<[f64; 3]> = (0..=m)
                .map(|i| {
                    let a = i as f64 / m as f64 * std::f64::consts::TAU;
                    if i == 0 {
                        [0.0, 0.0, 0.3]
                    } else {
                        [a.cos(), a.sin(), 0.0]
                    }
                })
                .collect();
            let mesh = TriMesh::new(p, tris);
            let t = Topology::build(&mesh).unwrap();
            let all: Vec<u32> = t.triangles_of(0).to_vec();
            let pairwise = all.iter().enumerate().all(|(i, &ti)| {
                let (ni, pi) = fan_edges(t.triangles[ti as usize], 0);
                all[i + 1..].iter().all(|&tj| {
                    let (nj, pj) = fan_edges(t.triangles[tj as usize], 0);
                    ni != nj && pi != pj
                })
            });
            assert_eq!(consistently_wound(&t, 0, &all), pairwise, "case {case}");
            // Whatever the flips, the apex normal points up (majority orientation).
            let n = vertex_normal(&mesh.positions, &t, 0);
            if flips == 0 || m > 8 {
                assert!(n[2] > 0.0, "case {case}: {n:?}");
            }
        }
    }

    #[test]
    fn majority_orientation_wins_over_one_flipped_triangle() {
        // A square pyramid apex fan with one triangle wound the other way.
        let p = vec![
            [0., 0., 1.],
            [1., 0., 0.],
            [0., 1., 0.],
            [-1., 0., 0.],
            [0., -1., 0.],
        ];
        let m = TriMesh::new(p, vec![[0, 1, 2], [0, 2, 3], [0, 4, 3], [0, 4, 1]]);
        let t = Topology::build(&m).unwrap();
        let n = vertex_normal(&m.positions, &t, 0);
        assert!((n[2] - 1.0).abs() < 1e-12, "{n:?}");
    }
}
