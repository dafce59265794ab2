//! Curvature of a mesh given as plain arrays (positions + triangles), exactly as the bake
//! computes it for one mesh: exact weld by position, the vertex-order pass
//! ([`crate::mesh::order`]), the estimate, normalisation, and the values rounded to `f32` as a
//! bake writes them. For front ends that hold arrays rather than files (the Python package):
//! writing the same mesh as one glTF primitive and running `curvbake bake` gives bit-identical
//! `_CURVATURE` values.
//!
//! Inputs are `Cow`s so a caller whose data already has the library's layout (`[f64; 3]`
//! rows, `[u32; 3]` triangles) lends it without a copy, and one that had to convert hands its
//! buffer over (the weld then moves it into the mesh instead of copying it).

use crate::bake::{self, BakeOptions, Timings};
use crate::curvature::{auto::AutoChoice, Options};
use crate::mesh::weld::{weld_by_position, weld_owned};
use crate::{bail, Context, Result};
use std::borrow::Cow;

/// Principal curvatures per input vertex: `k1 >= k2` (as `f32`, as a bake writes them, with
/// the same normalisation as the mean) and their unit tangent directions.
#[derive(Debug, Clone, PartialEq)]
pub struct Principal {
    /// The larger principal curvature per vertex.
    pub k1: Vec<f32>,
    /// The smaller principal curvature per vertex.
    pub k2: Vec<f32>,
    /// Direction of `k1` per vertex; `[0, 0, 0]` where the estimator gives none (cotan's
    /// non-fallback vertices).
    pub dir1: Vec<[f64; 3]>,
    /// Direction of `k2` per vertex (as `dir1`).
    pub dir2: Vec<[f64; 3]>,
}

/// What [`curvature`] returns, one entry per input vertex (split vertices of one position
/// share a value, as in a bake).
#[derive(Debug, Clone, PartialEq)]
pub struct ArrayCurvature {
    /// Mean curvature H per input vertex, normalised, rounded to `f32` as written.
    pub mean: Vec<f32>,
    /// `Some` when `opts.principal` is set.
    pub principal: Option<Principal>,
    /// The factor the 1/length values were multiplied by (1 for `Normalize::None`).
    pub normalization_factor: f64,
    /// What the auto preset measured and chose (`None` for other presets).
    pub auto: Option<AutoChoice>,
    /// Warnings a bake would print (e.g. a triangulation too irregular for cotan).
    pub warnings: Vec<String>,
    /// Vertices after the exact weld by position.
    pub welded_vertices: usize,
    /// Whether the vertex-order pass renumbered the welded mesh.
    pub reordered: bool,
    /// Seconds spent in the estimate itself (topology and estimator), for overhead measurements.
    pub estimate_seconds: f64,
}

/// What [`curvature`] refuses as input, for front ends that report bad arrays apart from
/// other failures: no vertices, no triangles, a non-finite position, an index out of range.
/// Cost: O(V + T), parallel.
pub fn check(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<()> {
    if positions.is_empty() {
        bail!("the mesh has no vertices");
    }
    if triangles.is_empty() {
        bail!("the mesh has no triangles");
    }
    crate::mesh::validate_parts(positions, triangles)
}

/// Per-vertex curvature of the mesh (`positions`, `triangles`) with `opts`, bit-identical to
/// the values `curvbake bake` writes for the same mesh as one primitive (mesh units: a node
/// without scale). Errors on input [`check`] refuses and on what the bake refuses (invalid
/// options, values beyond `f32`'s range). Cost: that of the bake's estimate for the mesh
/// ([`crate::curvature::estimate`]) plus O(V) to weld and scatter; runs on the current rayon
/// pool, with results identical for any thread count.
pub fn curvature(
    positions: Cow<'_, [[f64; 3]]>,
    triangles: Cow<'_, [[u32; 3]]>,
    opts: &Options,
) -> Result<ArrayCurvature> {
    check(&positions, &triangles)?;
    let bake_opts = BakeOptions {
        curvature: *opts,
        ..BakeOptions::default()
    };
    // Borrowed positions are copied once into the welded mesh; owned ones are moved there.
    let mut welded = match positions {
        Cow::Borrowed(p) => weld_by_position(p, &triangles, 0.0),
        Cow::Owned(p) => weld_owned(p, triangles.into_owned(), 0.0),
    }
    .context("welding")?;
    let reordered = bake::prepare_welded(&mut welded, 1.0);
    let mut t = Timings::default();
    let (est, warnings) = bake::estimate_welded(&welded.mesh, &bake_opts, 0, &mut t)?;
    let (curv, auto) = (est.curvature, est.auto);
    let remap = &welded.remap;
    let scatter32 =
        |v: &[f64]| -> Vec<f32> { remap.iter().map(|&w| v[w as usize] as f32).collect() };
    let dirs = |d: &[[f64; 3]]| -> Vec<[f64; 3]> {
        remap
            .iter()
            .map(|&w| d.get(w as usize).copied().unwrap_or([0.0; 3]))
            .collect()
    };
    let principal = if bake::checked_principal(&curv, &welded.mesh.positions, &bake_opts)? {
        Some(Principal {
            k1: scatter32(&curv.k1),
            k2: scatter32(&curv.k2),
            dir1: dirs(&curv.dir1),
            dir2: dirs(&curv.dir2),
        })
    } else if opts.principal {
        bail!(
            "the {} estimator returned no principal curvatures",
            opts.method.estimator()
        );
    } else {
        None
    };
    Ok(ArrayCurvature {
        mean: scatter32(&curv.mean),
        principal,
        normalization_factor: curv.normalization_factor,
        auto,
        warnings,
        welded_vertices: welded.mesh.positions.len(),
        reordered,
        estimate_seconds: t.estimate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curvature::Preset;
    use crate::mesh::shapes;

    #[test]
    fn borrowed_and_owned_inputs_agree_and_split_vertices_share_values() {
        let m = shapes::icosphere(3, 1.0).mesh;
        let opts = Preset::Fast.options();
        let a = curvature(
            Cow::Borrowed(&m.positions),
            Cow::Borrowed(&m.triangles),
            &opts,
        )
        .unwrap();
        let b = curvature(
            Cow::Owned(m.positions.clone()),
            Cow::Owned(m.triangles.clone()),
            &opts,
        )
        .unwrap();
        // Everything but the wall time agrees.
        let timeless = |c: &ArrayCurvature| ArrayCurvature {
            estimate_seconds: 0.0,
            ..c.clone()
        };
        assert_eq!(timeless(&a), timeless(&b));
        // A seam: vertex 0 duplicated and used by one triangle; both copies get one value.
        let mut pos = m.positions.clone();
        pos.push(pos[0]);
        let mut tris = m.triangles.clone();
        let t = tris.iter().position(|t| t.contains(&0)).unwrap();
        tris[t] = tris[t].map(|i| if i == 0 { pos.len() as u32 - 1 } else { i });
        let c = curvature(Cow::Owned(pos), Cow::Owned(tris), &opts).unwrap();
        assert_eq!(c.welded_vertices, m.positions.len());
        assert_eq!(c.mean[..m.positions.len()], a.mean[..]);
        assert_eq!(c.mean[m.positions.len()], a.mean[0]);
    }

    #[test]
    fn bad_arrays_are_refused() {
        let m = shapes::icosphere(1, 1.0).mesh;
        let opts = Preset::Fast.options();
        let run = |p: &[[f64; 3]], t: &[[u32; 3]]| {
            curvature(Cow::Borrowed(p), Cow::Borrowed(t), &opts)
                .unwrap_err()
                .to_string()
        };
        assert!(run(&[], &m.triangles).contains("no vertices"));
        assert!(run(&m.positions, &[]).contains("no triangles"));
        let mut nan = m.positions.clone();
        nan[5][1] = f64::NAN;
        assert!(run(&nan, &m.triangles).contains("vertex 5"));
        let mut far = m.triangles.clone();
        far[2][1] = m.positions.len() as u32;
        assert!(run(&m.positions, &far).contains("triangle 2"));
    }
}
