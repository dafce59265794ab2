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
    // Consistent winding: no neighbour is "next" (or "prev") in two triangles.
    let mut consistent = true;
    'check: for (i, &ti) in tris.iter().enumerate() {
        let (ni, pi) = fan_edges(topo.triangles[ti as usize], vv);
        for &tj in &tris[i + 1..] {
            let (nj, pj) = fan_edges(topo.triangles[tj as usize], vv);
            if ni == nj || pi == pj {
                consistent = false;
                break 'check;
            }
        }
    }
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

/// Per-triangle signs (+1/-1) making the fan around `v` consistently wound: breadth-first
/// over triangles sharing an edge with `v`, then the whole set negated if the flipped
/// triangles outweigh (by area) the kept ones. Rare path; allocates.
fn orient_fan(positions: &[[f64; 3]], topo: &Topology, v: u32, tris: &[u32]) -> Vec<f64> {
    let m = tris.len();
    let edges: Vec<(u32, u32)> = tris
        .iter()
        .map(|&t| fan_edges(topo.triangles[t as usize], v))
        .collect();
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
                let (nj, pj) = edges[j];
                // Shared edge to w: consistent iff w is "next" in one and "prev" in the other.
                if nj == pi || pj == ni {
                    sign[j] = 1.0;
                    queue.push(j);
                } else if nj == ni || pj == pi {
                    sign[j] = -1.0;
                    queue.push(j);
                }
            }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriMesh;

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
