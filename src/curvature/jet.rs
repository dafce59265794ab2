//! Height-function models in a local frame: the deterministic tangent frame of a normal, the
//! monomial basis of each degree and its fallback chain, the jet (first and second
//! derivatives) of a solved fit, and the shape operator that turns a jet into mean and
//! principal curvatures. Shared by the scalar fit ([`super::quadric`]) and the batched one
//! ([`super::batch`]).

use super::quadric::unknowns;
use crate::mesh::{add, cross, dot, normalized, scale, sub};

/// Local orthonormal frame (t1, t2, n) around unit `n`; deterministic.
pub(super) fn frame(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let axis = if n[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t1 = normalized(sub(axis, scale(n, dot(axis, n)))).unwrap_or([0.0, 0.0, 1.0]);
    (t1, cross(n, t1))
}

/// Least-squares plane normal of the points (smallest-eigenvalue eigenvector of their
/// covariance); used only when the vertex normal is undefined. Orientation is arbitrary.
pub(super) fn pca_normal(positions: &[[f64; 3]], points: &[u32]) -> Option<[f64; 3]> {
    if points.len() < 3 {
        return None;
    }
    let o = positions[points[0] as usize];
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    let mut mean = nalgebra::Vector3::<f64>::zeros();
    for &i in points {
        let d = sub(positions[i as usize], o);
        mean += nalgebra::Vector3::from(d);
    }
    mean /= points.len() as f64;
    for &i in points {
        let d = nalgebra::Vector3::from(sub(positions[i as usize], o)) - mean;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov);
    let k = eig.eigenvalues.imin();
    let v = eig.eigenvectors.column(k);
    normalized([v[0], v[1], v[2]])
}

/// Height-function model: which monomials are fitted.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Model {
    /// Complete polynomial of this degree without constant term.
    Poly(u8),
    /// z = a (u^2 + v^2).
    Isotropic,
}

impl Model {
    /// The fallback chain of [`super::quadric::fit_vertex`] for a requested degree, first model first.
    pub(super) fn chain(degree: u8) -> &'static [Model] {
        match degree {
            0..=2 => &[Model::Poly(2), Model::Isotropic],
            3 => &[Model::Poly(3), Model::Poly(2), Model::Isotropic],
            _ => &[Model::Poly(4), Model::Poly(2), Model::Isotropic],
        }
    }

    /// The first model of [`Model::chain`].
    pub(super) fn first(degree: u8) -> Model {
        Model::chain(degree)[0]
    }

    /// Number of basis values (no constant term), as [`basis`] returns.
    pub(super) fn unknowns(self) -> usize {
        match self {
            Model::Isotropic => 1,
            Model::Poly(d) => unknowns(d),
        }
    }

    /// The jet of a solved fit: `x(k)` the k-th coefficient of the scaled fit, `inv` the
    /// inverse extent. Undoes the scaling: a coefficient of total order k scales by
    /// extent^(1 - k).
    #[inline]
    pub(super) fn jet(self, x: impl Fn(usize) -> f64, inv: f64, condition: f64) -> Jet {
        match self {
            Model::Isotropic => {
                let a = x(0) * inv;
                Jet {
                    fu: 0.0,
                    fv: 0.0,
                    fuu: 2.0 * a,
                    fuv: 0.0,
                    fvv: 2.0 * a,
                    condition,
                }
            }
            Model::Poly(_) => Jet {
                fu: x(0),
                fv: x(1),
                fuu: 2.0 * x(2) * inv,
                fuv: x(3) * inv,
                fvv: 2.0 * x(4) * inv,
                condition,
            },
        }
    }
}

/// Fills `row` with the basis values at (u, v); returns the count. Order: u, v, u^2, uv,
/// v^2, cubic, quartic. The constant (if any) is appended by the caller.
#[inline(always)]
pub(super) fn basis(model: Model, u: f64, v: f64, row: &mut [f64]) -> usize {
    match model {
        Model::Isotropic => {
            row[0] = u * u + v * v;
            1
        }
        Model::Poly(d) => {
            let (uu, uv, vv) = (u * u, u * v, v * v);
            row[..5].copy_from_slice(&[u, v, uu, uv, vv]);
            if d < 3 {
                return 5;
            }
            row[5..9].copy_from_slice(&[uu * u, uu * v, u * vv, vv * v]);
            if d < 4 {
                return 9;
            }
            row[9..14].copy_from_slice(&[uu * uu, uu * uv, uu * vv, uv * vv, vv * vv]);
            14
        }
    }
}

/// Result of one least-squares fit in a given frame (coefficients in mesh units).
pub(super) struct Jet {
    /// First derivatives f_u, f_v and second derivatives f_uu, f_uv, f_vv at the vertex.
    pub(super) fu: f64,
    pub(super) fv: f64,
    pub(super) fuu: f64,
    pub(super) fuv: f64,
    pub(super) fvv: f64,
    pub(super) condition: f64,
}

/// Mean and principal curvatures of the graph z = f(u, v) at the origin, world directions.
pub(super) fn shape_operator(
    directions: bool,
    j: &Jet,
    t1: [f64; 3],
    t2: [f64; 3],
    n: [f64; 3],
) -> (f64, f64, f64, [f64; 3], [f64; 3]) {
    let (d, e) = (j.fu, j.fv);
    let (ee, ff, gg) = (1.0 + d * d, d * e, 1.0 + e * e);
    let w2 = 1.0 + d * d + e * e;
    // One division for all of them (this runs once per vertex on the hot path).
    let inv_w = 1.0 / w2.sqrt();
    let (l, m, nn) = (j.fuu * inv_w, j.fuv * inv_w, j.fvv * inv_w);
    // S = -I^{-1} II (our sign: positive where the surface bends away from +n).
    let k = -(inv_w * inv_w);
    let s00 = k * (gg * l - ff * m);
    let s01 = k * (gg * m - ff * nn);
    let s10 = k * (ee * m - ff * l);
    let s11 = k * (ee * nn - ff * m);
    let h = 0.5 * (s00 + s11);
    let det = s00 * s11 - s01 * s10;
    let disc = (h * h - det).max(0.0).sqrt();
    let (k1, k2) = (h + disc, h - disc);
    if !directions {
        return (h, k1, k2, [0.0; 3], [0.0; 3]);
    }
    let x_a = [s01, k1 - s00];
    let x_b = [k1 - s11, s10];
    let na = x_a[0] * x_a[0] + x_a[1] * x_a[1];
    let nb = x_b[0] * x_b[0] + x_b[1] * x_b[1];
    let x = if na.max(nb) <= 1e-24 * (k1 * k1 + k2 * k2) || na.max(nb) == 0.0 {
        [1.0, 0.0] // umbilic: any tangent direction
    } else if na >= nb {
        x_a
    } else {
        x_b
    };
    // Tangent x_u = (1, 0, d), x_v = (0, 1, e) in the local frame.
    let tl = [x[0], x[1], x[0] * d + x[1] * e];
    let to_world = |v: [f64; 3]| add(add(scale(t1, v[0]), scale(t2, v[1])), scale(n, v[2]));
    let dir1 = normalized(to_world(tl)).unwrap_or(t1);
    let nf = normalized(to_world([-d, -e, 1.0])).unwrap_or(n);
    let dir2 = normalized(cross(nf, dir1)).unwrap_or(t2);
    (h, k1, k2, dir1, dir2)
}
