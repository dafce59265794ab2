//! Analytic test surfaces with exact normals and mean curvature, noise, and the error metric.
//!
//! Used by the accuracy/stability tests, the accuracy-vs-time bench and the Python
//! cross-checks, so every consumer scores against the same surfaces the same way.
//! Sign convention as everywhere: H > 0 where convex w.r.t. the outward normal.

use super::topology::Topology;
use super::{dot, normalized, scale, TriMesh};
use std::collections::HashMap;
use std::f64::consts::PI;

/// A triangulated analytic surface with per-vertex ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyticSurface {
    /// The triangulated surface.
    pub mesh: TriMesh,
    /// True unit outward normals.
    pub normals: Vec<[f64; 3]>,
    /// Analytic mean curvature H (our sign).
    pub mean: Vec<f64>,
    /// False where a vertex is not scored (boundary of an open patch).
    pub interior: Vec<bool>,
}

pub use super::rng::Rng;

fn closed(mesh: TriMesh, normals: Vec<[f64; 3]>, mean: Vec<f64>) -> AnalyticSurface {
    let n = mesh.positions.len();
    AnalyticSurface {
        mesh,
        normals,
        mean,
        interior: vec![true; n],
    }
}

/// Unit icosphere triangles: icosahedron with each triangle split into 4, `subdivisions`
/// times, new vertices projected to the sphere. 10 * 4^s + 2 vertices (s = 5: 10242).
fn unit_icosphere(subdivisions: u32) -> TriMesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut p: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&v| normalized(v).unwrap())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut nf = Vec::with_capacity(f.len() * 4);
        let mut midpoint = |a: u32, b: u32, p: &mut Vec<[f64; 3]>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                let (pa, pb) = (p[a as usize], p[b as usize]);
                let m = [pa[0] + pb[0], pa[1] + pb[1], pa[2] + pb[2]];
                p.push(normalized(m).unwrap());
                (p.len() - 1) as u32
            })
        };
        for &[a, b, c] in &f {
            let ab = midpoint(a, b, &mut p);
            let bc = midpoint(b, c, &mut p);
            let ca = midpoint(c, a, &mut p);
            nf.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = nf;
    }
    TriMesh::new(p, f)
}

/// Geodesic sphere of `frequency` f >= 1: each icosahedron face split into f^2 triangles
/// (class I), vertices projected to the sphere; 10 f^2 + 2 vertices, so sizes can be chosen
/// freely (f = 32: 10242, f = 100: 100002, f = 316: 998562). Normals p / r, H = 1 / r.
pub fn geodesic_sphere(frequency: u32, radius: f64) -> AnalyticSurface {
    let f = frequency.max(1);
    let base = unit_icosphere(0);
    let corners = base.positions.clone();
    let mut p: Vec<[f64; 3]> = corners.clone();
    // Edge points are keyed by (low, high, step from low) so both faces share them.
    let mut edge_pts: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut tris = Vec::with_capacity(base.triangles.len() * (f * f) as usize);
    let lerp = |a: [f64; 3], b: [f64; 3], c: [f64; 3], i: u32, j: u32| {
        let (wi, wj) = (i as f64 / f as f64, j as f64 / f as f64);
        let wa = 1.0 - wi - wj;
        [
            wa * a[0] + wi * b[0] + wj * c[0],
            wa * a[1] + wi * b[1] + wj * c[1],
            wa * a[2] + wi * b[2] + wj * c[2],
        ]
    };
    for &[a, b, c] in &base.triangles {
        // Grid index (i, j): i steps towards b, j towards c, i + j <= f.
        let mut id = vec![0u32; ((f + 1) * (f + 2) / 2) as usize];
        let slot = |i: u32, j: u32| (j * (f + 1) - j * (j.saturating_sub(1)) / 2 + i) as usize;
        for j in 0..=f {
            for i in 0..=f - j {
                let k = f - i - j;
                // Which corners is this point between? (on an edge when one weight is 0)
                let edge = if j == 0 {
                    Some((a, b, i))
                } else if i == 0 {
                    Some((a, c, j))
                } else if k == 0 {
                    Some((b, c, j))
                } else {
                    None
                };
                let v = match edge {
                    Some((u, _, 0)) => u,
                    Some((_, w, t)) if t == f => w,
                    Some((u, w, t)) => {
                        let (lo, hi, s) = if u < w { (u, w, t) } else { (w, u, f - t) };
                        *edge_pts.entry((lo, hi, s)).or_insert_with(|| {
                            let q = lerp(
                                corners[lo as usize],
                                corners[hi as usize],
                                corners[hi as usize],
                                s,
                                0,
                            );
                            p.push(normalized(q).unwrap());
                            (p.len() - 1) as u32
                        })
                    }
                    None => {
                        let q = lerp(
                            corners[a as usize],
                            corners[b as usize],
                            corners[c as usize],
                            i,
                            j,
                        );
                        p.push(normalized(q).unwrap());
                        (p.len() - 1) as u32
                    }
                };
                id[slot(i, j)] = v;
            }
        }
        for j in 0..f {
            for i in 0..f - j {
                tris.push([id[slot(i, j)], id[slot(i + 1, j)], id[slot(i, j + 1)]]);
                if i + j + 1 < f {
                    tris.push([
                        id[slot(i + 1, j)],
                        id[slot(i + 1, j + 1)],
                        id[slot(i, j + 1)],
                    ]);
                }
            }
        }
    }
    let normals = p.clone();
    p.iter_mut().for_each(|q| *q = scale(*q, radius));
    let n = p.len();
    closed(TriMesh::new(p, tris), normals, vec![1.0 / radius; n])
}

/// Icosphere of the given radius: normals p / r, H = 1 / r.
pub fn icosphere(subdivisions: u32, radius: f64) -> AnalyticSurface {
    let mut m = unit_icosphere(subdivisions);
    let normals = m.positions.clone();
    m.positions.iter_mut().for_each(|p| *p = scale(*p, radius));
    let n = m.positions.len();
    closed(m, normals, vec![1.0 / radius; n])
}

/// Mean curvature and outward normal of the implicit surface F = 0 at a point, from the
/// gradient g and Hessian M of F (F increasing outwards):
/// `H = (|g|^2 tr M - g^T M g) / (2 |g|^3)`, i.e. half the divergence of the unit normal.
fn implicit_curvature(g: [f64; 3], hess: [[f64; 3]; 3]) -> ([f64; 3], f64) {
    let gg = dot(g, g);
    let tr = hess[0][0] + hess[1][1] + hess[2][2];
    let mg = [dot(hess[0], g), dot(hess[1], g), dot(hess[2], g)];
    let h = (gg * tr - dot(g, mg)) / (2.0 * gg.powf(1.5));
    (normalized(g).unwrap_or([0.0, 0.0, 1.0]), h)
}

/// Icosphere scaled by the semi-axes `[a, b, c]`, with the exact ellipsoid normals and H.
pub fn ellipsoid(subdivisions: u32, axes: [f64; 3]) -> AnalyticSurface {
    let mut m = unit_icosphere(subdivisions);
    let (normals, mean) = ellipsoid_truth(&mut m.positions, axes);
    closed(m, normals, mean)
}

/// Density grading of [`random_sphere`] / [`random_ellipsoid`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// Uniform on the unit sphere (a Poisson process: irregular, with obtuse triangles).
    Uniform,
    /// Point density falling log-linearly from 10 at `z = +1` to 1 at `z = -1` of the unit
    /// sphere (10:1 in density, ~3.2:1 in edge length).
    Graded,
}

/// `n` seeded random points on the unit sphere with the given density (rejection sampling
/// of uniform directions; deterministic for a seed).
fn random_unit_points(n: usize, sampling: Sampling, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let z = 2.0 * rng.uniform() - 1.0;
        let phi = 2.0 * PI * rng.uniform();
        let accept = match sampling {
            Sampling::Uniform => true,
            Sampling::Graded => rng.uniform() < 10f64.powf(0.5 * (z - 1.0)),
        };
        if accept {
            let s = (1.0 - z * z).max(0.0).sqrt();
            out.push([s * phi.cos(), s * phi.sin(), z]);
        }
    }
    out
}

/// `n` seeded random points on the sphere of `radius`, triangulated as their convex hull
/// ([`super::sphere_hull`]): an irregular triangulation (valences 3-10, obtuse triangles)
/// of an exactly known surface. Normals p / r, H = 1 / r.
pub fn random_sphere(
    n: usize,
    radius: f64,
    sampling: Sampling,
    seed: u64,
) -> crate::Result<AnalyticSurface> {
    random_ellipsoid(n, [radius; 3], sampling, seed)
}

/// [`random_sphere`] of unit radius mapped by the semi-axes `[a, b, c]`: an affine map keeps
/// the convex hull a hull, so the triangulation is valid; it is no longer Delaunay on the
/// ellipsoid (triangles stretched up to a / c). Exact ellipsoid normals and H.
pub fn random_ellipsoid(
    n: usize,
    axes: [f64; 3],
    sampling: Sampling,
    seed: u64,
) -> crate::Result<AnalyticSurface> {
    let unit = random_unit_points(n, sampling, seed);
    let tris = super::sphere_hull::sphere_hull(&unit)?;
    let mut m = TriMesh::new(unit, tris);
    let (normals, mean) = ellipsoid_truth(&mut m.positions, axes);
    Ok(closed(m, normals, mean))
}

/// Scales unit-sphere points by `axes` in place; returns the ellipsoid's normals and H there.
fn ellipsoid_truth(points: &mut [[f64; 3]], [a, b, c]: [f64; 3]) -> (Vec<[f64; 3]>, Vec<f64>) {
    let (mut normals, mut mean) = (Vec::new(), Vec::new());
    for p in points.iter_mut() {
        *p = [p[0] * a, p[1] * b, p[2] * c];
        // F = x^2/a^2 + y^2/b^2 + z^2/c^2 - 1
        let g = [
            2.0 * p[0] / (a * a),
            2.0 * p[1] / (b * b),
            2.0 * p[2] / (c * c),
        ];
        let hess = [
            [2.0 / (a * a), 0.0, 0.0],
            [0.0, 2.0 / (b * b), 0.0],
            [0.0, 0.0, 2.0 / (c * c)],
        ];
        let (n, h) = implicit_curvature(g, hess);
        normals.push(n);
        mean.push(h);
    }
    (normals, mean)
}

/// `s` moved by `offset` and its positions rounded to f32, as a file far from the origin
/// stores them (spacing 2^-10 at 1e4). Ground truth is the exact surface's.
pub fn offset_to_f32(s: &AnalyticSurface, offset: [f64; 3]) -> AnalyticSurface {
    let mut out = s.clone();
    for p in out.mesh.positions.iter_mut() {
        *p = [0, 1, 2].map(|k| (p[k] + offset[k]) as f32 as f64);
    }
    out
}

/// Regular grid of `nu x nv` quads over a parametric surface, periodic in u and/or v,
/// each quad split along its (i, j)-(i+1, j+1) diagonal, counter-clockwise seen from +n
/// when `(dp/du x dp/dv)` points along the normal.
fn grid_triangles(nu: u32, nv: u32, wrap_u: bool, wrap_v: bool) -> Vec<[u32; 3]> {
    let cols = if wrap_u { nu } else { nu + 1 };
    let id = |i: u32, j: u32| (j % if wrap_v { nv } else { nv + 1 }) * cols + (i % cols);
    let mut t = Vec::with_capacity((2 * nu * nv) as usize);
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    t
}

/// Torus with major radius `big_r` and tube radius `r` on an `nu x nv` grid (around the
/// axis x around the tube). H = (R + 2 r cos v) / (2 r (R + r cos v)): negative on the inner
/// ring when R < 2 r.
pub fn torus(big_r: f64, r: f64, nu: u32, nv: u32) -> AnalyticSurface {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let (mut p, mut normals, mut mean) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..nv {
        let v = 2.0 * PI * j as f64 / nv as f64;
        for i in 0..nu {
            let u = 2.0 * PI * i as f64 / nu as f64;
            let (cu, su, cv, sv) = (u.cos(), u.sin(), v.cos(), v.sin());
            p.push([(big_r + r * cv) * cu, (big_r + r * cv) * su, r * sv]);
            normals.push([cv * cu, cv * su, sv]);
            mean.push((big_r + 2.0 * r * cv) / (2.0 * r * (big_r + r * cv)));
        }
    }
    closed(
        TriMesh::new(p, grid_triangles(nu, nv, true, true)),
        normals,
        mean,
    )
}

/// Open cylinder (tube) of `radius` and `height` along z, `n_around x n_along` quads.
/// H = 1 / (2 radius); the two end rings are boundary and not scored.
pub fn cylinder(radius: f64, height: f64, n_around: u32, n_along: u32) -> AnalyticSurface {
    let (na, nl) = (n_around.max(3), n_along.max(1));
    let (mut p, mut normals, mut interior) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..=nl {
        let z = height * (j as f64 / nl as f64 - 0.5);
        for i in 0..na {
            let a = 2.0 * PI * i as f64 / na as f64;
            p.push([radius * a.cos(), radius * a.sin(), z]);
            normals.push([a.cos(), a.sin(), 0.0]);
            interior.push(j != 0 && j != nl);
        }
    }
    let n = p.len();
    AnalyticSurface {
        mesh: TriMesh::new(p, grid_triangles(na, nl, true, false)),
        normals,
        mean: vec![0.5 / radius; n],
        interior,
    }
}

/// Saddle patch z = (x^2 - y^2) / 2 over [-half, half]^2 on an `n x n` grid, normal +z side.
/// H = (x^2 - y^2) / (2 (1 + x^2 + y^2)^(3/2)); the patch boundary is not scored.
pub fn saddle(half: f64, n: u32) -> AnalyticSurface {
    let n = n.max(2);
    let (mut p, mut normals, mut mean, mut interior) = (vec![], vec![], vec![], vec![]);
    for j in 0..=n {
        let y = half * (2.0 * j as f64 / n as f64 - 1.0);
        for i in 0..=n {
            let x = half * (2.0 * i as f64 / n as f64 - 1.0);
            p.push([x, y, 0.5 * (x * x - y * y)]);
            let w2 = 1.0 + x * x + y * y;
            normals.push(normalized([-x, y, 1.0]).unwrap());
            mean.push((x * x - y * y) / (2.0 * w2.powf(1.5)));
            interior.push(i != 0 && j != 0 && i != n && j != n);
        }
    }
    AnalyticSurface {
        mesh: TriMesh::new(p, grid_triangles(n, n, false, false)),
        normals,
        mean,
        interior,
    }
}

/// Latitude-longitude sphere: `n_lon` segments, `n_lat` bands, one vertex per pole (pole
/// valence `n_lon`). H = 1 / r.
pub fn uv_sphere(n_lon: u32, n_lat: u32, radius: f64) -> AnalyticSurface {
    let (nlo, nla) = (n_lon.max(3), n_lat.max(2));
    let mut p = vec![[0.0, 0.0, radius]];
    for j in 1..nla {
        let th = PI * j as f64 / nla as f64;
        for i in 0..nlo {
            let ph = 2.0 * PI * i as f64 / nlo as f64;
            p.push([
                radius * th.sin() * ph.cos(),
                radius * th.sin() * ph.sin(),
                radius * th.cos(),
            ]);
        }
    }
    p.push([0.0, 0.0, -radius]);
    let south = (p.len() - 1) as u32;
    let ring = |j: u32, i: u32| 1 + (j - 1) * nlo + (i % nlo);
    let mut t = Vec::new();
    for i in 0..nlo {
        t.push([0, ring(1, i), ring(1, i + 1)]);
        t.push([south, ring(nla - 1, i + 1), ring(nla - 1, i)]);
    }
    for j in 1..nla - 1 {
        for i in 0..nlo {
            let (a, b, c, d) = (
                ring(j, i),
                ring(j + 1, i),
                ring(j + 1, i + 1),
                ring(j, i + 1),
            );
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    let normals = p.iter().map(|&q| scale(q, 1.0 / radius)).collect();
    let n = p.len();
    closed(TriMesh::new(p, t), normals, vec![1.0 / radius; n])
}

/// [`uv_sphere`] of unit radius mapped by the semi-axes `[a, b, c]`: a latitude-longitude
/// ellipsoid (anisotropic triangles where the axes differ, fans at the poles), with the exact
/// ellipsoid normals and H.
pub fn uv_ellipsoid(n_lon: u32, n_lat: u32, axes: [f64; 3]) -> AnalyticSurface {
    let mut m = uv_sphere(n_lon, n_lat, 1.0).mesh;
    let (normals, mean) = ellipsoid_truth(&mut m.positions, axes);
    closed(m, normals, mean)
}

/// Mean length of the mesh's unique edges (degenerate triangles ignored); 0 if invalid/empty.
pub fn mean_edge_length(mesh: &TriMesh) -> f64 {
    Topology::build(mesh)
        .map(|t| t.mean_edge_length(&mesh.positions))
        .unwrap_or(0.0)
}

/// `mesh` with its vertices renumbered by a seeded random permutation (Fisher-Yates with
/// [`Rng`]): the same surface without locality in its numbering, for testing and measuring
/// what a scattered vertex buffer costs. Returns the mesh and `perm`, `perm[old] = new`.
pub fn shuffled(mesh: &TriMesh, seed: u64) -> (TriMesh, Vec<u32>) {
    let n = mesh.positions.len();
    let mut perm: Vec<u32> = (0..n as u32).collect();
    let mut rng = Rng::new(seed);
    for i in (1..n).rev() {
        perm.swap(i, rng.below(i + 1));
    }
    let mut positions = vec![[0.0; 3]; n];
    for (old, &new) in perm.iter().enumerate() {
        positions[new as usize] = mesh.positions[old];
    }
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| perm[i as usize]))
        .collect();
    (TriMesh::new(positions, triangles), perm)
}

/// Moves every vertex along its true normal by Gaussian noise of standard deviation
/// `sigma_edges` mean edge lengths (seeded, deterministic). Ground truth is left as is: the
/// estimators are scored against the clean surface.
pub fn add_normal_noise(s: &mut AnalyticSurface, sigma_edges: f64, seed: u64) {
    let sigma = sigma_edges * mean_edge_length(&s.mesh);
    let mut rng = Rng::new(seed);
    for (p, n) in s.mesh.positions.iter_mut().zip(&s.normals) {
        let d = sigma * rng.normal();
        *p = [p[0] + d * n[0], p[1] + d * n[1], p[2] + d * n[2]];
    }
}

/// `mesh` decimated to about 1/`factor` of its triangles by meshoptimizer's simplifier (no
/// error bound; `lock_border` keeps open borders, as a hand-made LOD does), unreferenced
/// vertices dropped: the LODs the invariance tests and bench compare against.
pub fn decimate(mesh: &TriMesh, factor: usize, lock_border: bool) -> TriMesh {
    let bytes: Vec<u8> = mesh
        .positions
        .iter()
        .flat_map(|p| p.map(|c| c as f32))
        .flat_map(f32::to_le_bytes)
        .collect();
    let adapter = meshopt::VertexDataAdapter::new(&bytes, 12, 0).expect("tight f32 positions");
    let idx: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
    let target = (idx.len() / factor) / 3 * 3;
    let opts = if lock_border {
        meshopt::SimplifyOptions::LockBorder
    } else {
        meshopt::SimplifyOptions::None
    };
    let out = meshopt::simplify(&idx, &adapter, target, 1.0, opts, None);
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    for &i in &out {
        if remap[i as usize] == u32::MAX {
            remap[i as usize] = positions.len() as u32;
            positions.push(mesh.positions[i as usize]);
        }
    }
    let triangles = out
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]].map(|i| remap[i as usize]))
        .collect();
    TriMesh::new(positions, triangles)
}

/// `mesh` with Gaussian noise of `sigma_edges` mean edges along its vertex normals (seeded).
pub fn noisy(mesh: &TriMesh, sigma_edges: f64, seed: u64) -> crate::Result<TriMesh> {
    let topo = Topology::build(mesh)?;
    let normals = super::normals::vertex_normals(&mesh.positions, &topo);
    let sigma = sigma_edges * topo.mean_edge_length(&mesh.positions);
    let mut rng = Rng::new(seed);
    let positions = mesh
        .positions
        .iter()
        .zip(&normals)
        .map(|(p, n)| {
            let d = sigma * rng.normal();
            [p[0] + d * n[0], p[1] + d * n[1], p[2] + d * n[2]]
        })
        .collect();
    Ok(TriMesh::new(positions, mesh.triangles.clone()))
}

/// Pearson's correlation of two equally long series (NaN when either is constant): how well
/// one curvature field follows another (LODs, noisy copies, transferred values).
pub fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The 95th percentile of `|a|` (0 for an empty series): a robust magnitude of a field, whose
/// ratio between two meshes says whether one is flatter.
pub fn p95_abs(a: &[f64]) -> f64 {
    let mut v: Vec<f64> = a.iter().map(|x| x.abs()).collect();
    v.sort_by(f64::total_cmp);
    v.get((v.len().max(1) - 1) * 95 / 100)
        .copied()
        .unwrap_or(0.0)
}

/// The accuracy metric: `sqrt(mean((|h| - |H|)^2)) / mean(|H|)` over interior vertices
/// (magnitudes, so it scores the value independently of orientation). Returns infinity if
/// lengths differ or nothing is scored.
pub fn relative_error(estimated: &[f64], s: &AnalyticSurface) -> f64 {
    let (mut se, mut sh, mut k) = (0.0, 0.0, 0usize);
    if estimated.len() != s.mean.len() {
        return f64::INFINITY;
    }
    for ((&h, &t), &i) in estimated.iter().zip(&s.mean).zip(&s.interior) {
        if i {
            se += (h.abs() - t.abs()).powi(2);
            sh += t.abs();
            k += 1;
        }
    }
    if k == 0 || sh == 0.0 {
        return f64::INFINITY;
    }
    (se / k as f64).sqrt() / (sh / k as f64)
}

/// 95th percentile of `||h| - |H|| / mean(|H|)` over interior vertices (infinity if none).
pub fn relative_error_p95(estimated: &[f64], s: &AnalyticSurface) -> f64 {
    if estimated.len() != s.mean.len() {
        return f64::INFINITY;
    }
    let mut errs = Vec::new();
    let mut sh = 0.0;
    for ((&h, &t), &i) in estimated.iter().zip(&s.mean).zip(&s.interior) {
        if i {
            errs.push((h.abs() - t.abs()).abs());
            sh += t.abs();
        }
    }
    if errs.is_empty() || sh == 0.0 {
        return f64::INFINITY;
    }
    let mean_h = sh / errs.len() as f64;
    errs.sort_by(|a, b| a.total_cmp(b));
    let rank = ((0.95 * (errs.len() - 1) as f64).round() as usize).min(errs.len() - 1);
    errs[rank] / mean_h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::normals::vertex_normals;

    #[test]
    fn surfaces_are_closed_or_bounded_as_documented_and_outward() {
        for s in [
            icosphere(2, 2.0),
            ellipsoid(2, [1.0, 0.7, 0.4]),
            torus(1.0, 0.4, 32, 16),
            uv_sphere(16, 8, 1.0),
        ] {
            let t = Topology::build(&s.mesh).unwrap();
            assert_eq!(t.degenerate_triangles, 0);
            assert!(t.flags.iter().all(|&f| f == 0), "closed manifold");
            let n = vertex_normals(&s.mesh.positions, &t);
            for (a, b) in n.iter().zip(&s.normals) {
                assert!(dot(*a, *b) > 0.9, "winding gives outward normals");
            }
        }
        assert_eq!(icosphere(5, 1.0).mesh.positions.len(), 10242);
        for f in [1, 2, 7] {
            let g = geodesic_sphere(f, 1.0);
            assert_eq!(g.mesh.positions.len() as u32, 10 * f * f + 2);
            assert_eq!(g.mesh.triangles.len() as u32, 20 * f * f);
            let t = Topology::build(&g.mesh).unwrap();
            assert!(t.flags.iter().all(|&x| x == 0) && t.degenerate_triangles == 0);
            let n = vertex_normals(&g.mesh.positions, &t);
            assert!(n.iter().zip(&g.normals).all(|(a, b)| dot(*a, *b) > 0.9));
        }
        for s in [cylinder(1.0, 2.0, 16, 8), saddle(1.0, 8)] {
            let t = Topology::build(&s.mesh).unwrap();
            let n = vertex_normals(&s.mesh.positions, &t);
            for (v, nv) in n.iter().enumerate() {
                assert_eq!(t.is_boundary(v), !s.interior[v]);
                assert!(dot(*nv, s.normals[v]) > 0.9);
            }
        }
    }

    #[test]
    fn ellipsoid_curvature_matches_closed_form_at_the_poles() {
        let s = ellipsoid(1, [1.0, 0.7, 0.4]);
        // At (0, 0, c): k = c / a^2 and c / b^2.
        let i = s
            .mesh
            .positions
            .iter()
            .position(|p| p[2] > 0.3999)
            .unwrap_or(usize::MAX);
        if i != usize::MAX {
            let want = 0.5 * (0.4 / 1.0 + 0.4 / 0.49);
            assert!((s.mean[i] - want).abs() < 1e-12);
        }
        // At (a, 0, 0) (an icosahedron vertex is not there, so evaluate the formula directly).
        let (_, h) = implicit_curvature(
            [2.0, 0.0, 0.0],
            [[2.0, 0., 0.], [0., 2.0 / 0.49, 0.], [0., 0., 2.0 / 0.16]],
        );
        assert!((h - 0.5 * (1.0 / 0.49 + 1.0 / 0.16)).abs() < 1e-12);
    }

    #[test]
    fn metric_and_noise_behave() {
        let mut s = icosphere(3, 1.0);
        assert_eq!(relative_error(&s.mean.clone(), &s), 0.0);
        let wrong: Vec<f64> = s.mean.iter().map(|h| -1.1 * h).collect();
        assert!(
            (relative_error(&wrong, &s) - 0.1).abs() < 1e-12,
            "sign is ignored"
        );
        assert!((relative_error_p95(&wrong, &s) - 0.1).abs() < 1e-12);
        let before = s.mesh.positions.clone();
        let mel = mean_edge_length(&s.mesh);
        add_normal_noise(&mut s, 0.1, 7);
        let rms = (before
            .iter()
            .zip(&s.mesh.positions)
            .map(|(a, b)| (dot(*a, *a).sqrt() - dot(*b, *b).sqrt()).powi(2))
            .sum::<f64>()
            / before.len() as f64)
            .sqrt();
        assert!(
            (rms / (0.1 * mel) - 1.0).abs() < 0.1,
            "noise sigma {rms} vs {}",
            0.1 * mel
        );
    }
}
