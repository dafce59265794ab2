//! Which units a group is baked in: the world units of the nodes that draw it when they agree
//! on one uniform scale, mesh units otherwise (`--space world`, the default), or always mesh
//! units (`--space mesh`).
//!
//! Curvature scales as 1/length, so a mesh drawn at scale `s` shows `H_mesh / s`. Quantisers
//! (gltfpack, `gltf-transform quantize`) store positions as integers and move the
//! dequantisation into the node's scale and translation: baking such a mesh in mesh units
//! gives values off by `1/s` (10^4 for a 14-bit gltfpack mesh). The bake therefore multiplies
//! the welded positions by `s` before estimating (translation does not change curvature).

use crate::gltf::nodes::Instance;
use crate::{bail, Result};
use std::fmt;
use std::str::FromStr;

/// `--space`: which units the bake uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpaceMode {
    /// World units when every instance of the group agrees on one uniform scale (the
    /// default); mesh units, with a note, when they disagree; mesh units when no node draws it.
    #[default]
    World,
    /// Always mesh units (the accessor's own numbers).
    Mesh,
}

impl FromStr for SpaceMode {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<SpaceMode> {
        match s {
            "world" => Ok(SpaceMode::World),
            "mesh" => Ok(SpaceMode::Mesh),
            _ => bail!("--space must be world or mesh, got '{s}'"),
        }
    }
}

impl fmt::Display for SpaceMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SpaceMode::World => "world",
            SpaceMode::Mesh => "mesh",
        })
    }
}

/// The units one group was baked in.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// True when baked in world units.
    pub world: bool,
    /// Mesh units -> bake units (1 in mesh space).
    pub scale: f64,
    /// Instances considered.
    pub instances: usize,
    /// Why mesh units were used although world was asked for (None otherwise).
    pub reason: Option<String>,
}

impl Space {
    /// Mesh units, for `reason`.
    fn mesh(instances: usize, reason: Option<String>) -> Space {
        Space {
            world: false,
            scale: 1.0,
            instances,
            reason,
        }
    }

    /// The unit the baked values are "1 per", for the record.
    pub fn units(&self) -> &'static str {
        if self.world {
            "1/world units"
        } else {
            "1/mesh units"
        }
    }

    /// True when world units were asked for but the instances disagree (a warning, not just
    /// a note: what is shown differs from what is baked for some instance).
    pub fn disagrees(&self) -> bool {
        !self.world && self.instances > 0 && self.reason.is_some()
    }

    /// The `extras.curvbake.space` record.
    pub fn to_record(&self) -> super::record::SpaceRecord {
        super::record::SpaceRecord {
            mode: if self.world { "world" } else { "mesh" }.into(),
            scale: self.scale,
            instances: self.instances,
            reason: self.reason.clone(),
        }
    }
}

/// Multiplies positions by `scale` (mesh units -> bake units); nothing to do for 1.
/// Cost: O(n).
pub fn apply(positions: &mut [[f64; 3]], scale: f64) {
    if scale != 1.0 {
        for p in positions.iter_mut() {
            *p = p.map(|x| x * scale);
        }
    }
}

/// Bounding-box diagonals, in bake units, at which the estimate runs in bake units: the range
/// of 32-bit positions (what a glTF mesh holds in its own units, where the estimators are
/// tested); beyond it their squares and higher powers under- or overflow.
const ESTIMATE_EXTENT: (f64, f64) = (f32::MIN_POSITIVE as f64, f32::MAX as f64);

/// The scale the estimate's positions get (mesh units -> estimate units): the bake's own
/// (`space.scale`) when the mesh is then between 1.2e-38 and 3.4e38 across (the range of
/// 32-bit positions); beyond, mesh units (1) when the values are scale-free (`--normalize
/// bbox` with a relative neighbourhood: the same in any units), else an error naming the
/// extent, so an extreme node scale never gives silent fallback zeros. Cost: O(n).
pub fn estimate_scale(
    positions: &[[f64; 3]],
    space: &Space,
    opts: &crate::curvature::Options,
) -> Result<f64> {
    use crate::curvature::{Neighborhood, Normalize};
    let s = space.scale;
    if s == 1.0 || positions.is_empty() {
        return Ok(s);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::hypot);
    let extent = diag * s;
    if diag == 0.0 || (ESTIMATE_EXTENT.0..=ESTIMATE_EXTENT.1).contains(&extent) {
        return Ok(s);
    }
    let scale_free = opts.normalize == Normalize::BBox
        && !matches!(
            opts.method.summary().fit.neighborhood,
            Neighborhood::Radius(_)
        );
    if scale_free && extent.is_finite() && extent > 0.0 {
        return Ok(1.0);
    }
    bail!(
        "drawn at a world scale of {s:e}, the mesh is {extent:e} world units across, outside the \
         {:e} to {:e} curvbake estimates at: pass --normalize bbox (scale-free values, without an \
         absolute --radius) or --space mesh",
        ESTIMATE_EXTENT.0,
        ESTIMATE_EXTENT.1
    );
}

/// Relative difference under which two uniform scales count as one (as for non-uniform axes).
const AGREE: f64 = 1e-4;

/// The space for a group drawn by `instances` (every instance of every mesh in the group).
///
/// Cost: O(instances).
pub fn choose(mode: SpaceMode, instances: &[&Instance]) -> Space {
    let n = instances.len();
    if mode == SpaceMode::Mesh {
        return Space::mesh(n, None);
    }
    let Some(first) = instances.first() else {
        return Space::mesh(0, Some("no node draws this mesh".into()));
    };
    if let Some(bad) = instances.iter().find(|i| i.uniform.is_none()) {
        let [x, y, z] = bad.axes;
        return Space::mesh(
            n,
            Some(format!(
                "node {} ({}) scales it non-uniformly ({x:.6}, {y:.6}, {z:.6})",
                bad.node, bad.via
            )),
        );
    }
    let s0 = first.uniform.unwrap_or(1.0);
    if let Some(other) = instances
        .iter()
        .find(|i| (i.uniform.unwrap_or(1.0) - s0).abs() > AGREE * s0.max(i.uniform.unwrap_or(1.0)))
    {
        return Space::mesh(
            n,
            Some(format!(
                "instances disagree on its scale: {s0} (node {}, {}) and {} (node {}, {})",
                first.node,
                first.via,
                other.uniform.unwrap_or(1.0),
                other.node,
                other.via
            )),
        );
    }
    Space {
        world: true,
        scale: s0,
        instances: n,
        reason: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inst(node: usize, s: Option<f64>) -> Instance {
        Instance {
            node,
            via: "node".into(),
            axes: [s.unwrap_or(1.0), s.unwrap_or(2.0), s.unwrap_or(1.0)],
            uniform: s,
        }
    }

    #[test]
    fn world_only_when_all_instances_agree_on_one_uniform_scale() {
        let (a, b, c, d) = (
            inst(0, Some(2.0)),
            inst(1, Some(2.0 * (1.0 + 1e-6))),
            inst(2, Some(3.0)),
            inst(3, None),
        );
        let s = choose(SpaceMode::World, &[&a, &b]);
        assert!(s.world && s.scale == 2.0 && s.reason.is_none() && !s.disagrees());
        let s = choose(SpaceMode::World, &[&a, &c]);
        assert!(!s.world && s.scale == 1.0 && s.disagrees());
        assert!(s.reason.unwrap().contains("disagree"));
        let s = choose(SpaceMode::World, &[&a, &d]);
        assert!(!s.world && s.reason.unwrap().contains("non-uniformly"));
        let s = choose(SpaceMode::World, &[]);
        assert!(!s.world && !s.disagrees() && s.units() == "1/mesh units");
        let s = choose(SpaceMode::Mesh, &[&a]);
        assert!(!s.world && s.reason.is_none() && s.instances == 1);
        assert_eq!(s.to_record().mode, "mesh");
        assert!("other".parse::<SpaceMode>().is_err());
        assert_eq!("mesh".parse::<SpaceMode>().unwrap(), SpaceMode::Mesh);
    }
}
