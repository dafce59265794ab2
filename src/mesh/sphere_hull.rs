//! Triangulation of points on the unit sphere: their convex hull, i.e. the spherical
//! Delaunay triangulation, built from two planar Delaunay triangulations (spade).
//!
//! Stereographic projection from a pole N maps circles on the sphere to circles in the
//! plane, so a hull face (a triangle whose circumscribed spherical cap holds no other point)
//! is a planar Delaunay triangle exactly when N is not in that cap (Brown 1979, "Voronoi
//! diagrams from convex hulls"). A face whose outward normal points away from N never has N
//! in its cap, so each face is taken from the projection whose pole its normal points away
//! from: from the projection from N when `n . N < 0`, from the one from -N otherwise. Every
//! face is taken exactly once; the result is checked to be a closed 2-manifold with Euler
//! characteristic 2, else an error (near-cocircular quadruples could make the two planar
//! triangulations disagree after rounding; seeded random points do not hit this).

// `!(x < 0.0)` is deliberate: it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::{cross, dot, sub};
use crate::{bail, Result};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};
use std::collections::HashMap;

struct Projected {
    p: Point2<f64>,
    index: u32,
}

impl HasPosition for Projected {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.p
    }
}

/// `t` rotated (orientation kept) so its smallest index comes first: both passes then compute
/// a face's normal with the same floating-point operations.
fn canonical(t: [u32; 3]) -> [u32; 3] {
    if t[0] < t[1] && t[0] < t[2] {
        t
    } else if t[1] < t[2] {
        [t[1], t[2], t[0]]
    } else {
        [t[2], t[0], t[1]]
    }
}

fn face_normal(points: &[[f64; 3]], t: [u32; 3]) -> [f64; 3] {
    let (pa, pb, pc) = (
        points[t[0] as usize],
        points[t[1] as usize],
        points[t[2] as usize],
    );
    cross(sub(pb, pa), sub(pc, pa))
}

/// Faces of the planar Delaunay triangulation of `points` projected from `pole`, canonical
/// and wound counter-clockwise seen from outside, that `keep` accepts given their normal.
fn projected_faces(
    points: &[[f64; 3]],
    pole: [f64; 3],
    keep: impl Fn([f64; 3]) -> bool,
) -> Result<Vec<[u32; 3]>> {
    let axis = if pole[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = super::normalized(cross(pole, axis)).unwrap_or([1.0, 0.0, 0.0]);
    let e2 = cross(pole, e1);
    let mut verts = Vec::with_capacity(points.len());
    for (i, &q) in points.iter().enumerate() {
        let d = 1.0 - dot(q, pole);
        // Points at (or numerically at) the pole map to infinity; they are in no kept face.
        if !(d > 1e-9) {
            continue;
        }
        verts.push(Projected {
            p: Point2::new(dot(q, e1) / d, dot(q, e2) / d),
            index: i as u32,
        });
    }
    let dt: DelaunayTriangulation<Projected> = DelaunayTriangulation::bulk_load(verts)
        .map_err(|e| crate::Error::new(format!("planar Delaunay failed: {e:?}")))?;
    let mut out = Vec::new();
    for f in dt.inner_faces() {
        let [a, b, c] = f.vertices().map(|v| v.data().index);
        let (pa, pb, pc) = (points[a as usize], points[b as usize], points[c as usize]);
        let n = cross(sub(pb, pa), sub(pc, pa));
        let centre = [
            pa[0] + pb[0] + pc[0],
            pa[1] + pb[1] + pc[1],
            pa[2] + pb[2] + pc[2],
        ];
        let mut t = [a, b, c];
        if dot(n, centre) < 0.0 {
            t.swap(1, 2);
        }
        let t = canonical(t);
        if keep(face_normal(points, t)) {
            out.push(t);
        }
    }
    Ok(out)
}

/// The convex hull of `points` (each of unit length, in general position) as outward-wound
/// triangles over the same indices. Errors when the hull is not a closed manifold (see the
/// module comment) or there are fewer than 4 points.
/// Cost: two planar Delaunay triangulations, O(n log n); memory O(n).
pub fn sphere_hull(points: &[[f64; 3]]) -> Result<Vec<[u32; 3]>> {
    if points.len() < 4 {
        bail!("a hull needs at least 4 points, got {}", points.len());
    }
    // Pole: a direction no point is near (the z axis rotated off any lattice).
    let pole = super::normalized([0.123_456_7, 0.234_567_8, 0.964_285_1]).unwrap();
    let mut tris = projected_faces(points, pole, |n| dot(n, pole) < 0.0)?;
    // The complement of the first rule on the same canonical normal, so no face is taken
    // twice or never (faces with n . N = 0 exactly go to this pass).
    let south = pole.map(|x| -x);
    tris.extend(projected_faces(points, south, |n| !(dot(n, pole) < 0.0))?);
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3);
    for t in &tris {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    let manifold = edges
        .iter()
        .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1));
    let used = {
        let mut u = vec![false; points.len()];
        tris.iter().flatten().for_each(|&i| u[i as usize] = true);
        u.iter().filter(|&&x| x).count()
    };
    if !manifold || used + tris.len() != edges.len() / 2 + 2 || used != points.len() {
        bail!(
            "sphere hull of {} points is not a closed manifold ({} faces over {used} vertices)",
            points.len(),
            tris.len()
        );
    }
    Ok(tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::shapes::Rng;

    #[test]
    fn random_points_give_a_closed_outward_hull() {
        let mut rng = Rng::new(5);
        let pts: Vec<[f64; 3]> = (0..3000)
            .map(|_| loop {
                let v = [
                    2.0 * rng.uniform() - 1.0,
                    2.0 * rng.uniform() - 1.0,
                    2.0 * rng.uniform() - 1.0,
                ];
                if let Some(n) = crate::mesh::normalized(v) {
                    if dot(v, v) <= 1.0 {
                        break n;
                    }
                }
            })
            .collect();
        let t = sphere_hull(&pts).unwrap();
        assert_eq!(t.len(), 2 * pts.len() - 4);
        // Convex: every other point is behind every face's plane.
        for f in t.iter().step_by(97) {
            let (a, b, c) = (pts[f[0] as usize], pts[f[1] as usize], pts[f[2] as usize]);
            let n = cross(sub(b, a), sub(c, a));
            assert!(dot(n, a) > 0.0);
            assert!(pts.iter().all(|&p| dot(n, sub(p, a)) <= 1e-12));
        }
        assert!(sphere_hull(&pts[..3]).is_err());
    }
}
