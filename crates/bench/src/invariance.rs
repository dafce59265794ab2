//! Invariance rows of `curvbake-bench invariance`: whether a bake measures the surface, not
//! the mesh. Each row compares a variant of a mesh (a decimation, another triangulation of the
//! same analytic surface, a noisy copy, an f32 copy far from the origin) with the finest mesh,
//! for three bakes: the default (`--preset auto`), `--scale auto` (each mesh chooses its own
//! scale; the row gives the ratio of the variant's choice to the finest mesh's) and one shared
//! `--scale` (the finest mesh's `--scale auto` length, raised to 3 of the variant's mean edges
//! where it is below). Columns: the Pearson correlation and the p95 |H| ratio of the values at
//! the finest mesh's vertices (the variant's values at the closest point of its surface,
//! interpolated barycentrically; noisy and f32 copies share the vertices and are compared
//! vertex by vertex).

use curvbake::curvature::scale::{estimate_all, ScaleParams};
use curvbake::curvature::scale_auto::{choose, FLOOR_EDGES};
use curvbake::curvature::{estimate, Options};
use curvbake::mesh::shapes::{self, noisy, p95_abs, pearson, Sampling};

/// The meshopt LODs of the rows (open borders free to move).
fn decimate(mesh: &TriMesh, factor: usize) -> TriMesh {
    shapes::decimate(mesh, factor, false)
}
use curvbake::mesh::topology::Topology;
use curvbake::mesh::TriMesh;
use curvbake::transfer::SurfaceSampler;
use curvbake::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Positions and triangles of an OBJ file (`v` and `f` lines, polygons as fans).
pub fn read_obj(path: &Path) -> Result<TriMesh> {
    let text = std::fs::read_to_string(path).with_context(|| path.display())?;
    let (mut p, mut t) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).filter_map(|x| x.parse().ok()).collect();
                if c.len() == 3 {
                    p.push([c[0], c[1], c[2]]);
                }
            }
            Some("f") => {
                let n = p.len() as i64;
                let idx: Vec<u32> = it
                    .filter_map(|f| f.split('/').next()?.parse::<i64>().ok())
                    .map(|i| (if i < 0 { n + i } else { i - 1 }) as u32)
                    .collect();
                for k in 1..idx.len().saturating_sub(1) {
                    t.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let mesh = TriMesh::new(p, t);
    mesh.validate().with_context(|| path.display())?;
    Ok(mesh)
}

/// `values` of `coarse` at each vertex of `fine`: at the exact closest point of `coarse`'s
/// surface, interpolated barycentrically (`transfer::SurfaceSampler`, the sampler of `bake
/// --from`).
pub fn sample_at(fine: &TriMesh, coarse: &TriMesh, values: &[f64]) -> Result<Vec<f64>> {
    let sampler = SurfaceSampler::new(&coarse.positions, &coarse.triangles, values.to_vec(), 1)?;
    Ok(sampler.sample_all(&fine.positions)?.values)
}

/// The values of `mesh` at one length scale (degree 2, the `--scale` bake).
pub fn at_scale(mesh: &TriMesh, scale: f64) -> Result<Vec<f64>> {
    let topo = Topology::build(mesh)?;
    let p = ScaleParams {
        scale,
        degree: 2,
        directions: false,
    };
    Ok(estimate_all(&mesh.positions, &topo, &p, false).mean)
}

/// `--scale auto` on `mesh`: the chosen length and the values at it.
pub fn auto_scale(mesh: &TriMesh) -> Result<(f64, Vec<f64>)> {
    let topo = Topology::build(mesh)?;
    let c = choose(&mesh.positions, &topo);
    Ok((c.length, at_scale(mesh, c.length)?))
}

/// The default bake's values (`--preset auto`).
pub fn default_values(mesh: &TriMesh) -> Result<Vec<f64>> {
    Ok(estimate(mesh, &Options::default(), Default::default())?
        .curvature
        .mean)
}

/// `mesh` as an OBJ file (positions and triangles).
fn write_obj(mesh: &TriMesh, path: &Path) -> Result<()> {
    let mut s = String::new();
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:e} {:e} {:e}", p[0], p[1], p[2]);
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(path, s).with_context(|| path.display())
}

/// `mesh` decimated to ~1/f of its faces for each f of `factors` by MeshLab's quadric
/// edge collapse (`crates/bench/scripts/quadric_decimate.py`, run by `python` with
/// pymeshlab); the files go through a temporary folder that is removed afterwards.
pub fn quadric_decimate(mesh: &TriMesh, factors: &[usize], python: &Path) -> Result<Vec<TriMesh>> {
    let dir = std::env::temp_dir().join(format!("curvbake-invariance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| dir.display())?;
    let run = || -> Result<Vec<TriMesh>> {
        let input = dir.join("in.obj");
        write_obj(mesh, &input)?;
        let script = crate::workspace().join("crates/bench/scripts/quadric_decimate.py");
        let status = std::process::Command::new(python)
            .arg(&script)
            .arg(&input)
            .arg(dir.join("out"))
            .args(factors.iter().map(|f| f.to_string()))
            .status()
            .with_context(|| python.display())?;
        if !status.success() {
            curvbake::bail!(
                "{}: {} failed ({status})",
                python.display(),
                script.display()
            );
        }
        factors
            .iter()
            .map(|f| read_obj(&dir.join(format!("out-{f}.obj"))))
            .collect()
    };
    let out = run();
    let _ = std::fs::remove_dir_all(&dir);
    out
}

/// A regular anisotropic triangulation of the ellipsoid with semi-axes `axes`: the UV
/// sphere of 400 x 25 quads mapped by the axes (triangles about 8:1 at the equator, fans
/// at the poles); 9602 vertices, with the exact normals and H.
pub fn anisotropic_ellipsoid(axes: [f64; 3]) -> shapes::AnalyticSurface {
    shapes::uv_ellipsoid(400, 25, axes)
}

/// Pearson and p95 |H| ratio of one bake of a variant against the finest mesh's.
#[derive(Debug, Clone, Copy)]
pub struct Agreement {
    /// Pearson correlation of the values.
    pub pearson: f64,
    /// p95 |H| of the variant's values over the finest mesh's.
    pub p95_ratio: f64,
}

/// One invariance row.
#[derive(Debug, Clone)]
pub struct Row {
    /// The finest mesh.
    pub mesh: String,
    /// What the variant is.
    pub case: String,
    /// The default bakes.
    pub default: Agreement,
    /// `--scale auto`: the variant's chosen scale over the finest mesh's.
    pub scale_ratio: f64,
    /// Whether the variant resolves the finest mesh's chosen scale: it is at least
    /// [`FLOOR_EDGES`] of the variant's mean edges, or the variant has the same vertices.
    pub resolved: bool,
    /// The `--scale auto` bakes.
    pub auto: Agreement,
    /// The shared scale in the variant's mean edges.
    pub shared_edges: f64,
    /// The shared scale over the finest mesh's bounding-box diagonal.
    pub shared_diagonal: f64,
    /// Both meshes baked at the shared scale.
    pub shared: Agreement,
}

/// The finest mesh of a family with its bakes, and the comparisons against it.
struct Finest<'a> {
    name: String,
    mesh: &'a TriMesh,
    default: Vec<f64>,
    scale: f64,
    auto: Vec<f64>,
    /// Bakes of `mesh` at other shared scales (by length).
    shared: Vec<(f64, Vec<f64>)>,
}

impl<'a> Finest<'a> {
    fn new(name: &str, mesh: &'a TriMesh) -> Result<Finest<'a>> {
        let (scale, auto) = auto_scale(mesh)?;
        Ok(Finest {
            name: name.to_string(),
            mesh,
            default: default_values(mesh)?,
            scale,
            auto,
            shared: Vec::new(),
        })
    }

    fn values_at(&mut self, s: f64) -> Result<Vec<f64>> {
        if s == self.scale {
            return Ok(self.auto.clone());
        }
        if let Some((_, v)) = self.shared.iter().find(|(l, _)| *l == s) {
            return Ok(v.clone());
        }
        let v = at_scale(self.mesh, s)?;
        self.shared.push((s, v.clone()));
        Ok(v)
    }

    /// The row of `variant` (`same_vertices`: compared vertex by vertex).
    fn row(&mut self, case: &str, variant: &TriMesh, same_vertices: bool) -> Result<Row> {
        let e = shapes::mean_edge_length(variant);
        let shared = self.scale.max(3.0 * e);
        let base_shared = self.values_at(shared)?;
        let mesh: &TriMesh = self.mesh;
        let agree = |base: &[f64], values: Vec<f64>| -> Result<Agreement> {
            let sampled = if same_vertices {
                values
            } else {
                sample_at(mesh, variant, &values)?
            };
            Ok(Agreement {
                pearson: pearson(base, &sampled),
                p95_ratio: p95_abs(&sampled) / p95_abs(base),
            })
        };
        let (sv, hv) = auto_scale(variant)?;
        Ok(Row {
            mesh: self.name.clone(),
            case: case.to_string(),
            default: agree(&self.default, default_values(variant)?)?,
            scale_ratio: sv / self.scale,
            resolved: same_vertices || self.scale >= FLOOR_EDGES * e,
            auto: agree(&self.auto, hv)?,
            shared_edges: shared / e,
            shared_diagonal: shared / self.mesh.bbox_diagonal(),
            shared: agree(&base_shared, at_scale(variant, shared)?)?,
        })
    }

    /// The header row of the family: the finest mesh against itself, naming its chosen scale.
    fn own_row(&self) -> Row {
        let same = Agreement {
            pearson: 1.0,
            p95_ratio: 1.0,
        };
        let e = shapes::mean_edge_length(self.mesh);
        Row {
            mesh: self.name.clone(),
            case: format!(
                "finest: {} vertices, `--scale auto` {:.4e} ({:.2} mean edges)",
                self.mesh.positions.len(),
                self.scale,
                self.scale / e
            ),
            default: same,
            scale_ratio: 1.0,
            resolved: true,
            auto: same,
            shared_edges: self.scale / e,
            shared_diagonal: self.scale / self.mesh.bbox_diagonal(),
            shared: same,
        }
    }
}

/// The decimation rows of `f`: meshoptimizer's simplifier to 1/4 and 1/16 of the triangles,
/// and the quadric edge collapse (pymeshlab) to the same counts when `python` is given.
fn decimation_rows(f: &mut Finest, python: Option<&Path>) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for factor in [4, 16] {
        let m = decimate(f.mesh, factor);
        rows.push(f.row(&format!("meshopt {factor}x"), &m, false)?);
    }
    if let Some(py) = python {
        let ms = quadric_decimate(f.mesh, &[4, 16], py)?;
        for (factor, m) in [4, 16].into_iter().zip(&ms) {
            rows.push(f.row(&format!("quadric {factor}x"), m, false)?);
        }
    }
    Ok(rows)
}

/// The rows of one real (finest) mesh: its decimations and noise of 0.05, 0.1 and 0.2 mean
/// edges along the vertex normals (seed 11).
pub fn mesh_rows(name: &str, mesh: &TriMesh, python: Option<&Path>) -> Result<Vec<Row>> {
    let mut f = Finest::new(name, mesh)?;
    let mut rows = vec![f.own_row()];
    rows.extend(decimation_rows(&mut f, python)?);
    for sigma in [0.05, 0.1, 0.2] {
        let m = noisy(mesh, sigma, 11)?;
        rows.push(f.row(&format!("noise {sigma} mean edge"), &m, true)?);
    }
    Ok(rows)
}

/// The analytic rows: the ellipsoid with semi-axes 1, 0.7, 0.4, regular (subdivided
/// icosahedron) at 40962 vertices as the finest mesh; three other triangulations of it at
/// ~10k vertices (regular, uniform random points, [`anisotropic_ellipsoid`]); its
/// decimations; noise along the true normals (seed 17); the f32 copy 1e4 from the origin.
pub fn analytic_rows(python: Option<&Path>) -> Result<Vec<Row>> {
    let axes = [1.0, 0.7, 0.4];
    let fine = shapes::ellipsoid(6, axes);
    let mut f = Finest::new("ellipsoid", &fine.mesh)?;
    let mut rows = vec![f.own_row()];
    let others = [
        ("regular 10k", shapes::ellipsoid(5, axes).mesh),
        (
            "uniform random 10k",
            shapes::random_ellipsoid(10_242, axes, Sampling::Uniform, 5)?.mesh,
        ),
        ("anisotropic 9.6k (8:1)", anisotropic_ellipsoid(axes).mesh),
    ];
    for (name, m) in &others {
        rows.push(f.row(name, m, false)?);
    }
    rows.extend(decimation_rows(&mut f, python)?);
    for sigma in [0.05, 0.1, 0.2] {
        let mut n = fine.clone();
        shapes::add_normal_noise(&mut n, sigma, 17);
        rows.push(f.row(&format!("noise {sigma} mean edge"), &n.mesh, true)?);
    }
    let far = shapes::offset_to_f32(&fine, [1e4, -1e4, 1e4]);
    rows.push(f.row("f32, 1e4 from the origin", &far.mesh, true)?);
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut out = String::from(
        "| mesh | variant | default: Pearson | p95 ratio | `--scale auto`: scale ratio | resolved | Pearson | p95 ratio | shared `--scale` (variant edges / diagonal) | Pearson | p95 ratio |\n\
         | --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {:.3} | {:.3} | {:.3} | {} | {:.3} | {:.3} | {:.2} / {:.4} | {:.3} | {:.3} |",
            r.mesh,
            r.case,
            r.default.pearson,
            r.default.p95_ratio,
            r.scale_ratio,
            if r.resolved { "yes" } else { "no" },
            r.auto.pearson,
            r.auto.p95_ratio,
            r.shared_edges,
            r.shared_diagonal,
            r.shared.pearson,
            r.shared.p95_ratio
        );
    }
    out
}

/// The workspace's `.venv/bin/python` when it exists (it has pymeshlab).
pub fn default_python() -> Option<PathBuf> {
    let p = crate::workspace().join(".venv/bin/python");
    p.exists().then_some(p)
}

/// One row of the analytic accuracy table: the relative error (`shapes::relative_error`) of
/// the default bake and of `--scale auto` against the exact H.
#[derive(Debug, Clone)]
pub struct AccuracyRow {
    /// Surface and triangulation.
    pub surface: String,
    /// Noise along the true normals, in mean edges.
    pub noise: f64,
    /// The default bake's error.
    pub default: f64,
    /// `--scale auto`'s error.
    pub auto: f64,
    /// The length `--scale auto` chose, in mean edges.
    pub auto_edges: f64,
}

/// The analytic accuracy rows: the ellipsoid (semi-axes 1, 0.7, 0.4) regular, uniform random
/// and anisotropic at ~10k vertices and its f32 copy 1e4 from the origin, each clean and with
/// noise of 0.05 and 0.2 mean edges along the true normals (seed 17).
pub fn accuracy_rows() -> Result<Vec<AccuracyRow>> {
    let axes = [1.0, 0.7, 0.4];
    let regular = shapes::ellipsoid(5, axes);
    let surfaces = [
        ("ellipsoid regular 10k", regular.clone()),
        (
            "ellipsoid uniform random 10k",
            shapes::random_ellipsoid(10_242, axes, Sampling::Uniform, 5)?,
        ),
        ("ellipsoid anisotropic 9.6k", anisotropic_ellipsoid(axes)),
        (
            "ellipsoid regular 10k, f32 1e4 from the origin",
            shapes::offset_to_f32(&regular, [1e4, -1e4, 1e4]),
        ),
    ];
    let mut rows = Vec::new();
    for (name, clean) in surfaces {
        for noise in [0.0, 0.05, 0.2] {
            let mut s = clean.clone();
            if noise > 0.0 {
                shapes::add_normal_noise(&mut s, noise, 17);
            }
            let (length, h) = auto_scale(&s.mesh)?;
            rows.push(AccuracyRow {
                surface: name.to_string(),
                noise,
                default: shapes::relative_error(&default_values(&s.mesh)?, &s),
                auto: shapes::relative_error(&h, &s),
                auto_edges: length / shapes::mean_edge_length(&s.mesh),
            });
        }
    }
    Ok(rows)
}

/// The accuracy rows as a Markdown table.
pub fn accuracy_markdown(rows: &[AccuracyRow]) -> String {
    let mut out = String::from(
        "| surface | noise (mean edges) | default | `--scale auto` | its scale (mean edges) |\n\
         | --- | ---: | ---: | ---: | ---: |\n",
    );
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {:.4} | {:.4} | {:.2} |",
            r.surface, r.noise, r.default, r.auto, r.auto_edges
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The anisotropic ellipsoid carries the exact H: 1 on the unit sphere, and at the pole
    /// (0, 0, c) of semi-axes (a, b, c) the mean of c / a^2 and c / b^2.
    #[test]
    fn anisotropic_ellipsoid_has_the_exact_mean_curvature() {
        let s = anisotropic_ellipsoid([1.0; 3]);
        assert!(s.mean.iter().all(|h| (h - 1.0).abs() < 1e-12));
        let (a, b, c) = (1.0, 0.7, 0.4);
        let s = anisotropic_ellipsoid([a, b, c]);
        let pole = (0..s.mesh.positions.len())
            .max_by(|&i, &j| s.mesh.positions[i][2].total_cmp(&s.mesh.positions[j][2]))
            .unwrap();
        let want = (c / (a * a) + c / (b * b)) / 2.0;
        assert!((s.mean[pole] - want).abs() < 1e-12, "{}", s.mean[pole]);
        assert!((s.normals[pole][2] - 1.0).abs() < 1e-12);
    }

    /// A mesh sampled on itself gives its own values, and a linear field sampled on a
    /// decimated copy stays within the field's change over one coarse edge.
    #[test]
    fn sampling_at_closest_points_interpolates() {
        let fine = shapes::ellipsoid(4, [1.0, 0.7, 0.4]).mesh;
        let field = |p: [f64; 3]| p[0] + 2.0 * p[1] - p[2];
        let values: Vec<f64> = fine.positions.iter().map(|&p| field(p)).collect();
        assert_eq!(sample_at(&fine, &fine, &values).unwrap(), values);
        let coarse = decimate(&fine, 4);
        let cv: Vec<f64> = coarse.positions.iter().map(|&p| field(p)).collect();
        let e = shapes::mean_edge_length(&coarse);
        let at = sample_at(&fine, &coarse, &cv).unwrap();
        for (got, want) in at.iter().zip(&values) {
            assert!((got - want).abs() < 6f64.sqrt() * e, "{got} vs {want}");
        }
        assert!(pearson(&values, &at) > 0.999);
    }

    /// The ellipsoid at 10k against a coarser regular triangulation, its meshopt 4x copy and a
    /// noisy copy: the shared scale's values agree and `--scale auto` chooses within 1.25x.
    #[test]
    fn the_ellipsoid_rows_agree() {
        let axes = [1.0, 0.7, 0.4];
        let fine = shapes::ellipsoid(5, axes);
        let mut noisy = fine.clone();
        shapes::add_normal_noise(&mut noisy, 0.1, 17);
        let mut f = Finest::new("ellipsoid", &fine.mesh).unwrap();
        let rows = [
            f.row("regular", &shapes::ellipsoid(4, axes).mesh, false),
            f.row("meshopt 4x", &decimate(&fine.mesh, 4), false),
            f.row("noise", &noisy.mesh, true),
        ];
        for r in rows.map(Result::unwrap) {
            assert!(
                r.shared.pearson > 0.99
                    && (0.95..=1.05).contains(&r.shared.p95_ratio)
                    && (0.8..=1.25).contains(&r.scale_ratio),
                "{}: {r:?}",
                r.case
            );
        }
    }
}
