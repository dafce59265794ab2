//! The bake pipeline over an in-memory glTF [`Document`]:
//! select primitives -> group (mesh + shared POSITION) -> decode -> weld by position across
//! the group -> estimate -> scatter to split vertices -> (morph deltas) -> pack -> append.
//!
//! Invariants:
//! - the document is only extended: new accessors/bufferViews appended (or curvbake's own
//!   slots from a previous bake overwritten), attribute/target entries and `extras.curvbake`
//!   set; on a re-bake, entries the previous curvbake bake wrote and this one does not are
//!   removed (a COLOR_0 it replaced is restored); nothing else in the JSON or in existing
//!   buffer bytes changes;
//! - primitives that share a POSITION accessor are baked once, in one group, and all point at
//!   the same curvature accessor;
//! - every error names the mesh, primitive and accessor it came from; on error the caller
//!   writes nothing.
//!
//! No file I/O here (see [`crate::gltf::read`] / [`crate::gltf::write`]). Files: this one
//! (selection, then decode -> weld -> estimate -> scatter per group), `group` (grouping,
//! decoding a group's geometry), `morph` (morph target curvature deltas), `write`
//! (attributes, COLOR_0 history, principal and morph accessors), [`record`] (the typed
//! `extras.curvbake` record and re-bake bookkeeping), `report` (what happened, `--report`
//! JSON).

pub mod from;
mod group;
mod morph;
pub mod record;
mod report;
pub mod space;
mod write;

use group::{check_finite, fits_f32, BakeState, GroupCtx, Prim};
pub use record::{options_json, BakeRecord, RECORD_KEY};
pub use report::{PrimitiveReport, Report, Stats, Timings};
pub use space::{Space, SpaceMode};
use write::{Estimated, Scattered};

use crate::curvature::{self, Curvature, Options};
use crate::gltf::fields::opt_index;
use crate::gltf::pack::{self, Pack};
use crate::gltf::{accessor, array, geometry, nodes, Document};
use crate::mesh::topology::Topology;
use crate::mesh::weld::{weld_by_position, weld_owned, Welded};
use crate::mesh::TriMesh;
use crate::shading::effects::Effects;
use crate::shading::scene;
use crate::{bail, Context, Result};
use serde_json::Value;
use std::time::Instant;

/// Decoded bytes every mesh may use regardless of the asset's size (see `group::group_geometry`).
pub const MIN_DECODE_BUDGET: usize = crate::gltf::safety::MIN_DECODE_BUDGET;

/// Everything the bake needs besides the document.
#[derive(Debug, Clone)]
pub struct BakeOptions {
    /// The curvature estimator's options.
    pub curvature: Options,
    /// Where the curvature options came from (recorded as `preset`).
    pub provenance: Provenance,
    /// Custom attribute name (`_CURVATURE` by default); the principal attribute is
    /// `<attribute>_PRINCIPAL`.
    pub attribute: String,
    /// Where the values are written (`--pack`).
    pub pack: Pack,
    /// Also bake a curvature delta per morph target.
    pub morph_targets: bool,
    /// Weld tolerance in mesh units (0 = positions must be bitwise equal).
    pub weld_tolerance: f64,
    /// Units to bake in (see [`space`]).
    pub space: SpaceMode,
    /// Allow `--pack color:*` to overwrite a channel of the asset's own COLOR_0.
    pub replace_colors: bool,
    /// `--from`: sample this source's baked values instead of estimating ([`from`]).
    pub from: Option<std::sync::Arc<from::Source>>,
}

/// Where a bake's curvature options came from, recorded as the `preset` string.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Provenance {
    /// A preset, possibly with single aspects fixed by flags (recorded as its name).
    Preset(curvature::Preset),
    /// The curvature a material's lighting was calibrated on
    /// ([`crate::lighting::curvature_options`]; recorded as `calibrated`).
    Calibrated,
}

impl Provenance {
    /// The recorded spelling: the preset's name, or `calibrated`.
    pub fn name(self) -> &'static str {
        match self {
            Provenance::Preset(p) => p.name(),
            Provenance::Calibrated => "calibrated",
        }
    }
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            curvature: curvature::Preset::default().options(),
            provenance: Provenance::Preset(curvature::Preset::default()),
            attribute: "_CURVATURE".into(),
            pack: Pack::Custom,
            morph_targets: false,
            weld_tolerance: 0.0,
            space: SpaceMode::World,
            replace_colors: false,
            from: None,
        }
    }
}

fn prim_json(doc: &Document, mesh: usize, prim: usize) -> &Value {
    &doc.json["meshes"][mesh]["primitives"][prim]
}

/// Bakes curvature into `doc` in place. `progress(done, total)` is called per group.
///
/// Requires a document from [`crate::load::load_input`] (or [`crate::gltf::read::load`],
/// `crate::obj`). Returns the report; on error `doc` may be partly edited and must be
/// discarded (the CLI then writes nothing).
/// Cost: dominated by [`curvature::estimate`] per group (plus one per morph target).
pub fn bake(
    doc: &mut Document,
    opts: &BakeOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Report> {
    if opts.pack == Pack::Custom {
        pack::check_custom_name(&opts.attribute)?;
    }
    if opts.morph_targets && !opts.pack.layout().morph_deltas() {
        bail!("--morph-targets cannot be combined with --pack {} (encoded colour deltas would not blend to the right value); use custom or texcoord:N", opts.pack);
    }
    if opts.pack.scale_free() && matches!(opts.curvature.normalize, curvature::Normalize::None) {
        bail!("--pack {} stores scale-free values: use --normalize bbox (its default) or length=L, not none", opts.pack);
    }
    let mut report = Report {
        non_uniform_instances: nodes::non_uniform_instances(doc)?,
        ..Default::default()
    };
    let mat_effects: Vec<Effects> = scene::material_effects(&doc.json)?
        .into_iter()
        .map(|m| m.effects)
        .collect();
    report.effects_filter = mat_effects.iter().any(|e| !e.is_empty());

    // 1. Select primitives; 2. group them (same mesh or same POSITION accessor).
    let (entries, selected) = select(doc, &mat_effects, report.effects_filter)?;
    let groups = group::groups(&selected);

    // 3. Bake each group. Accessors may alias the same bytes, so "every count is backed by
    // data" alone does not bound memory or time: 10 000 primitives over one 1 M-vertex view
    // would decode 10^10 vertices. Decoded geometry over the whole bake is therefore capped
    // relative to the asset's real bytes (a valid asset decodes each accessor once, at most
    // ~12x its stored size: u8 strip indices -> [u32; 3]).
    let buffer_bytes: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut state = BakeState {
        reports: vec![None; selected.len()],
        notes: Vec::new(),
        budget: crate::gltf::safety::decode_budget(buffer_bytes),
        replaced: Vec::new(),
        replaced_from: None,
    };
    let refs = crate::gltf::refs::accessor_refs(&doc.json);
    let instances = nodes::mesh_instances(doc)?;
    let shared;
    let opts = match file_scale(doc, opts, &selected, &groups, &instances)? {
        Some(o) => {
            shared = o;
            &shared
        }
        None => opts,
    };
    let total = groups.len();
    for (g, members) in groups.iter().enumerate() {
        progress(g, total);
        let space = group_space(opts.space, &selected, members, &instances);
        if space.disagrees() {
            report.warnings.push(format!(
                "mesh {}: baked in mesh units: {}",
                selected[members[0]].mesh,
                space.reason.as_deref().unwrap_or("")
            ));
        }
        let ctx = GroupCtx {
            opts,
            selected: &selected,
            members,
            index: g,
            refs: &refs,
            space: &space,
        };
        let f = bake_group(doc, &ctx, &mut state)
            .map_err(|e| e.context(format!("mesh {}", selected[members[0]].mesh)))?;
        report.normalization_factor.push(f);
    }
    progress(total, total);
    drop_replaced(doc, &mut state)?;
    compact_own_bytes(doc, &state);

    // Reports in selection order: skipped ones as selected, baked ones from their group.
    report.notes = state.notes;
    report.primitives = entries
        .into_iter()
        .map(|e| match e {
            Entry::Skipped(r) => *r,
            Entry::Selected(i) => state.reports[i]
                .take()
                .expect("every selected primitive is reported"),
        })
        .collect();
    Ok(report)
}

/// `--scale Xd` on a file of several groups (meshes): the options with the length resolved
/// once against the bounding-box diagonal of all of them together, in bake units, so every
/// mesh of one asset is baked at one scale. `None` (the options as they are) otherwise, and for
/// calibrated lighting (whose radius is a fraction of each mesh's diagonal, as calibrated).
fn file_scale(
    doc: &Document,
    opts: &BakeOptions,
    selected: &[Prim],
    groups: &[Vec<usize>],
    instances: &[Vec<nodes::Instance>],
) -> Result<Option<BakeOptions>> {
    let curvature::Method::Scale(sc) = opts.curvature.method else {
        return Ok(None);
    };
    if opts.provenance == Provenance::Calibrated {
        return Ok(None); // calibrated per mesh, at its own diagonal (`lighting::calibrate`)
    }
    let curvature::ScaleLength::Diagonal(x) = sc.length else {
        return Ok(None);
    };
    if groups.len() < 2 {
        return Ok(None);
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut seen = std::collections::HashSet::new();
    for members in groups {
        let scale = group_space(opts.space, selected, members, instances).scale;
        for &i in members {
            let p = &selected[i];
            if !seen.insert(p.position) {
                continue;
            }
            let ctx = || format!("mesh {} primitive {}", p.mesh, p.prim);
            for q in accessor::decode_vec3(doc, p.position, "POSITION").with_context(ctx)? {
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k] * scale);
                    hi[k] = hi[k].max(q[k] * scale);
                }
            }
        }
    }
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    if !(diagonal.is_finite() && diagonal > 0.0) {
        return Ok(None);
    }
    let mut o = opts.clone();
    o.curvature.method = curvature::Method::Scale(curvature::ScaleOptions {
        length: curvature::ScaleLength::Units(x * diagonal),
        ..sc
    });
    Ok(Some(o))
}

/// The space of a group: every instance of every mesh it holds (see [`space::choose`]).
fn group_space(
    mode: SpaceMode,
    selected: &[Prim],
    members: &[usize],
    instances: &[Vec<nodes::Instance>],
) -> Space {
    let mut meshes: Vec<usize> = members.iter().map(|&i| selected[i].mesh).collect();
    meshes.sort_unstable();
    meshes.dedup();
    let all: Vec<&nodes::Instance> = meshes
        .iter()
        .flat_map(|&m| instances.get(m).into_iter().flatten())
        .collect();
    space::choose(mode, &all)
}

/// Removes the accessors (and their bufferViews) an earlier bake wrote that this one no
/// longer uses, e.g. `_CURVATURE_PRINCIPAL` after a re-bake without --principal, so a re-bake
/// leaves nothing unreferenced; then renumbers what the records and reports say. An asset with
/// an extension that might reference accessors keeps them (noted).
fn drop_replaced(doc: &mut Document, state: &mut BakeState) -> Result<()> {
    let refs = crate::gltf::refs::accessor_refs(&doc.json);
    let unused = state
        .replaced
        .iter()
        .filter(|&&a| refs.get(a).is_some_and(Vec::is_empty))
        .count();
    if unused == 0 {
        return Ok(());
    }
    if let Some(ext) = crate::gltf::prune::renumber_blocker(&doc.json) {
        state.notes.push(format!(
            "{unused} accessor(s) an earlier bake wrote are no longer used; left in place because the asset uses {ext}, which may reference accessors"
        ));
        return Ok(());
    }
    let Some(new) = crate::gltf::prune::remove_unreferenced_accessors(doc, &state.replaced) else {
        return Ok(());
    };
    let at = |a: usize| new[a].expect("a used accessor is kept");
    for r in state.reports.iter_mut().flatten() {
        r.accessor = r.accessor.map(at);
        let pj = prim_json(doc, r.mesh, r.primitive);
        if let Some(mut rec) = BakeRecord::read_valid(pj) {
            rec.accessor = at(rec.accessor);
            if let Some(p) = rec.principal.as_mut() {
                p.accessor = at(p.accessor);
            }
            if let Some(c) = rec.companion.as_mut() {
                c.accessor = at(c.accessor);
            }
            if let Some(c) = rec.neutral_color_0.as_mut() {
                *c = at(*c);
            }
            for m in rec.morph_targets.iter_mut().flatten() {
                m.accessor = at(m.accessor);
            }
            record::set_record(doc, r.mesh, r.primitive, &rec)?;
        }
    }
    Ok(())
}

/// Closes the gaps an earlier bake's superseded bytes leave in buffer 0 (a re-bake whose new
/// layout did not fit where the old bytes were appends it), so re-baking again and again with
/// changing settings keeps the file bounded. Only bytes from where the earlier bake's own
/// accessors began are moved, and only views this bake's records name
/// ([`crate::gltf::prune::compact_own_tail`]).
fn compact_own_bytes(doc: &mut Document, state: &BakeState) {
    let Some(from) = state.replaced_from else {
        return;
    };
    let mut own: Vec<usize> = Vec::new();
    for r in state.reports.iter().flatten() {
        if let Some(rec) = BakeRecord::read_valid(prim_json(doc, r.mesh, r.primitive)) {
            let views = rec.accessors().into_iter().filter_map(|a| {
                doc.array("accessors")
                    .get(a)?
                    .get("bufferView")?
                    .as_u64()
                    .map(|v| v as usize)
            });
            own.extend(views);
        }
    }
    own.sort_unstable();
    own.dedup();
    crate::gltf::prune::compact_own_tail(doc, from, &own);
}

/// A primitive in file order: skipped (with its report) or selected (index into the
/// selection, reported once its group is baked).
enum Entry {
    Skipped(Box<PrimitiveReport>),
    Selected(usize),
}

/// Walks every primitive: skips those without a surface, a POSITION or vertices, and (when
/// some material calls for effects) those whose material calls for none.
fn select(
    doc: &Document,
    mat_effects: &[Effects],
    effects_filter: bool,
) -> Result<(Vec<Entry>, Vec<Prim>)> {
    let mut entries = Vec::new();
    let mut selected: Vec<Prim> = Vec::new();
    for (m, mesh) in doc.array("meshes").iter().enumerate() {
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let name = mesh.get("name").and_then(Value::as_str).map(str::to_string);
            let skip = |reason: String| {
                Entry::Skipped(Box::new(PrimitiveReport {
                    mesh: m,
                    primitive: p,
                    mesh_name: name.clone(),
                    skipped: Some(reason),
                    group: None,
                    vertices: 0,
                    welded_vertices: 0,
                    fallbacks: Vec::new(),
                    stats: Stats::default(),
                    timings: Timings::default(),
                    accessor: None,
                    auto: None,
                    scale: None,
                    reordered: false,
                }))
            };
            let ctx = || format!("mesh {m} primitive {p}");
            let mode = match pj.get("mode") {
                None => geometry::TRIANGLES,
                Some(v) => v.as_u64().ok_or_else(|| {
                    crate::Error::new(format!("{}: 'mode' must be an integer", ctx()))
                })?,
            };
            if !geometry::is_triangle_mode(mode) {
                entries.push(skip(format!(
                    "mode {} has no surface",
                    geometry::mode_name(mode)
                )));
                continue;
            }
            let Some(attrs) = pj.get("attributes").and_then(Value::as_object) else {
                bail!("{}: 'attributes' is missing or not an object", ctx());
            };
            let Some(position) =
                opt_index(&Value::Object(attrs.clone()), "POSITION").with_context(ctx)?
            else {
                entries.push(skip("no POSITION attribute".into()));
                continue;
            };
            let count = accessor::layout(doc, position).with_context(ctx)?.count;
            if count == 0 {
                entries.push(skip("POSITION has no vertices".into()));
                continue;
            }
            if effects_filter {
                let mat = opt_index(pj, "material").with_context(ctx)?;
                let calls = mat
                    .and_then(|i| mat_effects.get(i))
                    .is_some_and(|e| !e.is_empty());
                if !calls {
                    let which = mat.map_or("the default material".to_string(), |i| {
                        format!("material {i}")
                    });
                    entries.push(skip(format!("{which} calls for no curvature effect")));
                    continue;
                }
            }
            let mut targets = Vec::new();
            for t in array(pj, "targets") {
                targets.push(opt_index(t, "POSITION").with_context(ctx)?);
            }
            entries.push(Entry::Selected(selected.len()));
            selected.push(Prim {
                mesh: m,
                prim: p,
                mode,
                position,
                indices: opt_index(pj, "indices").with_context(ctx)?,
                targets,
            });
        }
    }
    Ok((entries, selected))
}

/// With `--method cotan`: a warning when the triangulation is too irregular for the cotangent
/// formula ([`curvature::cotan::tangential_ratio`] above its measured threshold) and one when
/// the positions are too noisy for it ([`curvature::cotan::noise`]), else none.
fn cotan_warning(
    mesh: &crate::mesh::TriMesh,
    topo: &Topology,
    opts: &BakeOptions,
    group: usize,
) -> Vec<String> {
    use crate::curvature::cotan::{noise, tangential_ratio, NOISE_WARN, TANGENTIAL_WARN};
    if !matches!(opts.curvature.method, curvature::Method::Cotan(_)) {
        return Vec::new();
    }
    let mut out = Vec::new();
    let r = tangential_ratio(&mesh.positions, topo);
    if r > TANGENTIAL_WARN {
        out.push(format!(
            "group {group}: the triangulation is too irregular for cotan (tangential ratio {r:.4} > {TANGENTIAL_WARN}; \
             measured cotan errors 30-45 % on such meshes): use --preset auto or --method quadric"
        ));
    }
    let (nu, rel) = noise(&mesh.positions, topo);
    if rel > NOISE_WARN {
        out.push(format!(
            "group {group}: the vertex positions are noisy for cotan (measured noise {:.1} % of the mean edge length, \
             predicted cotan error {:.0} % of the median |H|): use --preset auto or --scale",
            100.0 * nu,
            100.0 * rel
        ));
    }
    out
}

/// With calibrated lighting: a note when the mesh does not resolve the calibrated radius (fewer
/// than [`RESOLVED_EDGES`](crate::lighting::calibrate::RESOLVED_EDGES) of its mean edges per
/// radius, as a coarse LOD baked with LOD0's profile): its curvature is then set by its own
/// sampling, not by the radius, and is smoother than a finer mesh's at that radius.
fn calibrated_scale_note(
    mesh: &TriMesh,
    topo: &Topology,
    opts: &BakeOptions,
    group: usize,
) -> Option<String> {
    use crate::lighting::calibrate::RESOLVED_EDGES;
    if opts.provenance != Provenance::Calibrated {
        return None;
    }
    let curvature::Method::Scale(sc) = opts.curvature.method else {
        return None;
    };
    let curvature::ScaleLength::Diagonal(r) = sc.length else {
        return None;
    };
    let edges = r * mesh.bbox_diagonal() / topo.mean_edge_length(&mesh.positions);
    (edges.is_finite() && edges < RESOLVED_EDGES).then(|| {
        format!(
            "group {group}: the calibrated curvature radius ({r} x diagonal) is {edges:.2} mean edges of this mesh, \
             fewer than the {RESOLVED_EDGES} that resolve it: its curvature follows the mesh's sampling and is smoother \
             than a finer mesh's at that radius (for a coarse LOD: bake it --from a finer LOD baked with the profile)"
        )
    })
}

/// The welded mesh in estimate units (`scale`, from [`space::estimate_scale`]), renumbered
/// spatially when its numbering has no locality (much faster estimates on large meshes;
/// surface-ordered meshes are left as they are, mesh/order.rs says what renumbering can
/// change). Returns whether it renumbered.
/// Shared with [`crate::arrays`], so arrays get exactly the bake's values.
pub(crate) fn prepare_welded(welded: &mut Welded, scale: f64) -> bool {
    space::apply(&mut welded.mesh.positions, scale);
    crate::mesh::order::localize(welded)
}

/// The estimate of a prepared welded mesh as the bake writes it: options checked, one
/// topology for the estimate and the cotan check, mean values finite and within f32's range.
/// Returns the estimate (curvature, auto's choice, the scale it ran at) and the notes (the
/// cotan warnings, a calibrated radius the mesh does not resolve); sets `t.estimate`.
pub(crate) fn estimate_welded(
    mesh: &TriMesh,
    opts: &BakeOptions,
    group: usize,
    t: &mut Timings,
) -> Result<(curvature::Estimate, Vec<String>)> {
    let clock = Instant::now();
    opts.curvature.validate().context("estimating curvature")?;
    let topo = Topology::build(mesh).context("estimating curvature")?;
    let inputs = curvature::Inputs {
        topology: Some(&topo),
        normals: &[],
    };
    let est = curvature::estimate(mesh, &opts.curvature, inputs).context("estimating curvature")?;
    t.estimate = clock.elapsed().as_secs_f64();
    let mut warnings = cotan_warning(mesh, &topo, opts, group);
    warnings.extend(calibrated_scale_note(mesh, &topo, opts, group));
    check_finite(&est.curvature.mean, "mean curvature")?;
    fits_f32(&est.curvature.mean, "mean curvature", &mesh.positions, opts)?;
    Ok((est, warnings))
}

/// Whether `curv` carries principal curvatures to write (asked for and returned by the
/// estimator), checked finite and within f32's range.
pub(crate) fn checked_principal(
    curv: &Curvature,
    positions: &[[f64; 3]],
    opts: &BakeOptions,
) -> Result<bool> {
    if !(opts.curvature.principal
        && curv.k1.len() == curv.mean.len()
        && curv.k2.len() == curv.mean.len())
    {
        return Ok(false);
    }
    check_finite(&curv.k1, "k1")?;
    check_finite(&curv.k2, "k2")?;
    fits_f32(&curv.k1, "k1", positions, opts)?;
    fits_f32(&curv.k2, "k2", positions, opts)?;
    Ok(true)
}

/// Bakes one group: decode -> weld -> estimate -> scatter to split vertices -> morph deltas
/// -> write ([`write::write_group`]). Returns the normalisation factor used.
fn bake_group(doc: &mut Document, ctx: &GroupCtx, state: &mut BakeState) -> Result<f64> {
    let opts = ctx.opts;
    let mut t = Timings::default();
    let clock = Instant::now();
    let mut gg = group::group_geometry(doc, ctx.selected, ctx.members, &mut state.budget)?;
    gg.scale = ctx.space.scale;
    t.decode = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    // The split triangles are only the weld's input, and the decoded positions are needed
    // later only by morph targets: otherwise both are handed to the weld, which renumbers the
    // triangles in place and keeps the positions when nothing merges (no copy of the mesh at
    // the bake's peak).
    let triangles = std::mem::take(&mut gg.triangles);
    let mut welded = if opts.morph_targets {
        weld_by_position(&gg.positions, &triangles, opts.weld_tolerance)
    } else {
        weld_owned(
            std::mem::take(&mut gg.positions),
            triangles,
            opts.weld_tolerance,
        )
    }
    .context("welding")?;
    gg.scale = space::estimate_scale(&welded.mesh.positions, ctx.space, &opts.curvature)?;
    let reordered = prepare_welded(&mut welded, gg.scale);
    t.weld = clock.elapsed().as_secs_f64();

    let (curv, auto, scale, warnings, from) = match &opts.from {
        None => {
            let (est, w) = estimate_welded(&welded.mesh, opts, ctx.index, &mut t)?;
            (est.curvature, est.auto, est.scale, w, None)
        }
        Some(src) => {
            let (c, f) = transferred(src, doc, ctx, &welded.mesh.positions, &mut t)?;
            (c, None, None, Vec::new(), Some(f))
        }
    };
    state.notes.extend(warnings.iter().cloned());
    // Estimated in mesh units (an extreme world scale): the scale-free values hold as they are,
    // and the normalisation length is the world one.
    let mut factor = curv.normalization_factor;
    if gg.scale != ctx.space.scale && from.is_none() {
        factor *= ctx.space.scale;
        if !(factor.is_finite() && factor > 0.0) {
            bail!("the mesh's bounding-box diagonal in world units ({factor:e}) is beyond the range of 64-bit floats");
        }
    }
    let scatter = |v: &[f64]| -> Vec<f64> { welded.remap.iter().map(|&w| v[w as usize]).collect() };
    let mean = scatter(&curv.mean);
    let principal = if checked_principal(&curv, &welded.mesh.positions, opts)? {
        Some((scatter(&curv.k1), scatter(&curv.k2)))
    } else {
        if opts.curvature.principal {
            state.notes.push(format!(
                "group {}: the {:?} estimator returned no principal curvatures",
                ctx.index, opts.curvature.method
            ));
        }
        None
    };

    // Morph targets: curvature of the fully applied target minus the base, in the base's units.
    let clock = Instant::now();
    let morphs = if opts.morph_targets {
        let m = morph::morph_deltas(
            doc,
            ctx,
            &gg,
            &welded,
            (&curv, auto.as_ref(), scale.as_ref()),
            &mut state.notes,
            &mut state.budget,
        )?;
        for d in m.iter().flatten() {
            fits_f32(
                d,
                "morph target curvature delta",
                &welded.mesh.positions,
                opts,
            )?;
        }
        m
    } else {
        Vec::new()
    };
    t.morph = clock.elapsed().as_secs_f64();

    let scale = match &from {
        None => scale.map(|s| {
            record::ScaleRecord::new(&s, &opts.curvature, &welded.mesh, ctx.space.units())
        }),
        Some(f) => f.record.scale.clone(),
    };
    let est = Estimated {
        gg: &gg,
        welded: &welded,
        quality: &curv.quality,
        auto: auto.as_ref(),
        scale: scale.as_ref(),
        warnings: &warnings,
        from: from.as_ref().map(|f| (&f.record, &f.from)),
        reordered,
        values: Scattered {
            mean,
            principal,
            morphs,
            factor,
        },
    };
    write::write_group(doc, ctx, &est, t, Instant::now(), state)?;
    Ok(factor)
}

/// `--from`: the source's values at the closest source point of every welded vertex, as a
/// [`Curvature`] (no fits: every vertex's quality unset; the source's normalisation factor),
/// and what the record says about the source. Sets `t.estimate` (the sampling's time).
fn transferred(
    src: &from::Source,
    doc: &Document,
    ctx: &GroupCtx,
    positions: &[[f64; 3]],
    t: &mut Timings,
) -> Result<(Curvature, from::Sampled)> {
    let clock = Instant::now();
    let mesh = ctx.selected[ctx.members[0]].mesh;
    let meshes = doc.array("meshes").len();
    let mut s = src.sample(mesh, meshes, positions, ctx.opts.curvature.principal)?;
    let (k1, k2) = s.principal.take().unwrap_or_default();
    t.estimate = clock.elapsed().as_secs_f64();
    let curv = Curvature {
        mean: std::mem::take(&mut s.mean),
        k1,
        k2,
        dir1: Vec::new(),
        dir2: Vec::new(),
        quality: vec![curvature::Quality::UNSET; positions.len()],
        normalization_factor: s.record.normalization.factor,
    };
    Ok((curv, s))
}
