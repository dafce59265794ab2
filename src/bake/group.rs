//! Which primitives are baked together, and their decoded geometry: a group is every selected
//! primitive of one mesh plus every primitive sharing one of their POSITION accessors
//! (union-find), so a POSITION accessor is baked once and seams between primitives weld.

use super::{BakeOptions, PrimitiveReport};
use crate::gltf::refs::AccessorRef;
use crate::gltf::{accessor, geometry, Document};
use crate::{bail, Context, Result};
use std::collections::HashMap;

/// One primitive selected for baking.
#[derive(Debug, Clone)]
pub(super) struct Prim {
    pub mesh: usize,
    pub prim: usize,
    pub mode: u64,
    pub position: usize,
    pub indices: Option<usize>,
    pub targets: Vec<Option<usize>>,
}

/// What a group's bake reads: the options, the selection, which of it is this group.
pub(super) struct GroupCtx<'a> {
    pub opts: &'a BakeOptions,
    pub selected: &'a [Prim],
    /// Indices into `selected`, in selection order.
    pub members: &'a [usize],
    /// The group's number (reports, notes).
    pub index: usize,
    /// Who references each accessor of the input ([`crate::gltf::refs::accessor_refs`]):
    /// an accessor is overwritten in place only when nothing but its own entries uses it.
    pub refs: &'a [Vec<AccessorRef>],
    /// The units the group is baked in.
    pub space: &'a super::Space,
}

impl GroupCtx<'_> {
    /// The attribute the pack mode writes (`_CURVATURE`, `TEXCOORD_n`, `COLOR_0`).
    pub fn semantic(&self) -> String {
        self.opts.pack.semantic(&self.opts.attribute)
    }

    /// `<attribute>_PRINCIPAL`.
    pub fn principal_name(&self) -> String {
        format!("{}_PRINCIPAL", self.opts.attribute)
    }
}

/// What the bake accumulates over its groups.
pub(super) struct BakeState {
    /// Per selected primitive, its report once its group is baked.
    pub reports: Vec<Option<PrimitiveReport>>,
    pub notes: Vec<String>,
    /// Decoded-byte allowance left for the rest of the bake (see [`super::bake`]).
    pub budget: usize,
    /// Accessors an earlier bake wrote that this one may drop once nothing uses them.
    pub replaced: Vec<usize>,
    /// Where in buffer 0 the bytes of those accessors started (the lowest offset), before
    /// this bake rewrote any: the start of what the compaction may move.
    pub replaced_from: Option<usize>,
}

/// Positions of every distinct POSITION accessor of a group, concatenated, with offsets.
pub(super) struct GroupGeometry {
    /// Distinct POSITION accessors in order of first use.
    pub accessors: Vec<usize>,
    /// Start of each accessor's vertices in `positions`.
    pub offsets: Vec<usize>,
    /// The decoded positions; handed to the weld (left empty) when nothing later needs them
    /// (no morph targets), so [`GroupGeometry::vertices`] holds the count.
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Number of decoded vertices (all accessors).
    pub vertices: usize,
    /// Mesh units -> bake units ([`super::Space::scale`]); applied to welded positions
    /// before any estimate (base and morph targets).
    pub scale: f64,
}

impl GroupGeometry {
    /// (slot, first vertex, end vertex) of POSITION accessor `position` in the group arrays.
    pub fn span(&self, position: usize) -> (usize, usize, usize) {
        let slot = self
            .accessors
            .iter()
            .position(|&a| a == position)
            .expect("every member's POSITION accessor is in its group");
        let end = self.offsets.get(slot + 1).copied().unwrap_or(self.vertices);
        (slot, self.offsets[slot], end)
    }
}

/// Groups `selected` (same mesh or same POSITION accessor). Each group lists member indices in
/// selection order; groups are ordered by their first member. O(n) with two maps.
pub(super) fn groups(selected: &[Prim]) -> Vec<Vec<usize>> {
    let n = selected.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    // Union each primitive with the first one of its mesh and the first one using its POSITION
    // accessor: roots stay the lowest index (deterministic order).
    let mut first_of_mesh: HashMap<usize, usize> = HashMap::new();
    let mut first_of_position: HashMap<usize, usize> = HashMap::new();
    for (i, p) in selected.iter().enumerate() {
        let m = *first_of_mesh.entry(p.mesh).or_insert(i);
        let q = *first_of_position.entry(p.position).or_insert(i);
        for j in [m, q] {
            let (a, b) = (find(&mut parent, i), find(&mut parent, j));
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of = vec![usize::MAX; n];
    for i in 0..n {
        let r = find(&mut parent, i);
        if group_of[r] == usize::MAX {
            group_of[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[group_of[r]].push(i);
    }
    groups
}

/// Decodes a group's positions and triangles; `budget` is the decoded-byte allowance left for
/// the whole bake (see [`super::bake`]), reduced by what this group uses.
pub(super) fn group_geometry(
    doc: &Document,
    selected: &[Prim],
    members: &[usize],
    budget: &mut usize,
) -> Result<GroupGeometry> {
    let mut gg = GroupGeometry {
        accessors: Vec::new(),
        offsets: Vec::new(),
        positions: Vec::new(),
        triangles: Vec::new(),
        vertices: 0,
        scale: 1.0,
    };
    let buffer_bytes: usize = doc.buffers.iter().map(Vec::len).sum();
    let total_budget = *budget;
    // Members drawing exactly the same triangles (same POSITION, indices and mode) add
    // nothing: decoded once, so N such primitives cost what one costs.
    let mut seen: std::collections::HashSet<(usize, Option<usize>, u64)> = Default::default();
    for &i in members {
        let p = &selected[i];
        if !seen.insert((p.position, p.indices, p.mode)) {
            continue;
        }
        let ctx = || format!("primitive {}", p.prim);
        // Decode first (each accessor alone is bounded by its own bytes and gets the precise
        // error), then check the group's total against the budget before keeping it.
        let known = gg.accessors.iter().position(|&a| a == p.position);
        let pos = match known {
            Some(_) => None,
            None => Some(accessor::decode_vec3(doc, p.position, "POSITION").with_context(ctx)?),
        };
        let count = accessor::layout(doc, p.position).with_context(ctx)?.count;
        let indices = match p.indices {
            Some(ix) => Some(accessor::decode_indices(doc, ix).with_context(ctx)?),
            None => None,
        };
        let icount = indices.as_ref().map_or(count, Vec::len);
        let new_vertices = pos.as_ref().map_or(0, Vec::len);
        let decoded =
            (gg.positions.len() + new_vertices) * 24 + (gg.triangles.len() * 3 + icount) * 4;
        if decoded > *budget {
            bail!(
                "primitive {}: decoding it would exceed the {total_budget}-byte budget for an asset with {buffer_bytes} bytes of buffers \
                 (accessors alias the same data implausibly often); refusing",
                p.prim
            );
        }
        if gg.positions.len() + new_vertices > u32::MAX as usize {
            bail!("primitive {}: more than 2^32 vertices in one mesh", p.prim);
        }
        let slot = match (known, pos) {
            (Some(s), _) => s,
            (None, Some(pos)) => {
                gg.accessors.push(p.position);
                gg.offsets.push(gg.positions.len());
                if gg.positions.is_empty() {
                    gg.positions = pos; // the first (often only) accessor: moved, not copied
                } else {
                    gg.positions.extend(pos);
                }
                gg.accessors.len() - 1
            }
            (None, None) => unreachable!("decoded above"),
        };
        let tris = geometry::triangles(p.mode, indices.as_deref(), count).with_context(|| {
            format!(
                "primitive {}: accessor {}",
                p.prim,
                p.indices.map_or("(none)".into(), |i| i.to_string())
            )
        })?;
        let off = gg.offsets[slot] as u32;
        if gg.triangles.is_empty() && off == 0 {
            gg.triangles = tris;
        } else {
            gg.triangles
                .extend(tris.into_iter().map(|t| t.map(|v| v + off)));
        }
    }
    gg.vertices = gg.positions.len();
    *budget -= (gg.positions.len() * 24 + gg.triangles.len() * 12).min(*budget);
    Ok(gg)
}

/// Refuses a non-finite estimate (the estimators guarantee finite output; this is the last
/// line before bytes are written).
pub(super) fn check_finite(v: &[f64], what: &str) -> Result<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("internal: estimator returned a non-finite {what} at welded vertex {i}");
    }
    Ok(())
}

/// Values are written as 32-bit floats: curvature of a valid but extremely small mesh (H ~
/// 1/size) can exceed f32's range. That is the input's scale, not a bug, so the error says
/// what to do instead of writing infinities.
pub(super) fn fits_f32(
    v: &[f64],
    what: &str,
    positions: &[[f64; 3]],
    opts: &super::BakeOptions,
) -> Result<()> {
    use crate::curvature::Normalize;
    let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if max <= f32::MAX as f64 {
        return Ok(());
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let diag = (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt();
    let hint = match opts.curvature.normalize {
        Normalize::BBox => "scale the mesh up before baking".to_string(),
        Normalize::Length(l) => {
            format!("use a smaller --normalize length= than {l}, or --normalize bbox")
        }
        Normalize::None => {
            "pass --normalize bbox to store scale-free values (or scale the mesh up)".to_string()
        }
    };
    bail!(
        "{what} reaches {max:.3e}, beyond the range of the 32-bit floats glTF stores \
         ({:.3e}): the mesh is {diag:.3e} units across; {hint}",
        f32::MAX
    );
}
