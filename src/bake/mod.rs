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
//! (selection, grouping, per-group bake), [`report`] (what happened, `--report` JSON),
//! [`record`] (the `extras.curvbake` record and re-bake bookkeeping), [`morph`] (morph
//! target curvature deltas).

mod morph;
mod record;
mod report;

use morph::morph_deltas;
use record::*;
pub use record::{options_json, RECORD_KEY};
use report::fallback_counts;
pub use report::{PrimitiveReport, Report, Stats, Timings};

use crate::curvature::{self, Options};
use crate::gltf::pack::{self, Pack};
use crate::gltf::{accessor, append, array, geometry, materials, scene, Document};
use crate::mesh::weld::weld_by_position;
use crate::{bail, Context, Result};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::time::Instant;

/// Decoded bytes every mesh may use regardless of the asset's size (see [`group_geometry`]).
pub const MIN_DECODE_BUDGET: usize = crate::gltf::safety::MIN_DECODE_BUDGET;

/// Everything the bake needs besides the document.
#[derive(Debug, Clone)]
pub struct BakeOptions {
    pub curvature: Options,
    /// Name of the preset the options started from (recorded; "custom" if none).
    pub preset_name: String,
    /// Custom attribute name (`_CURVATURE` by default); the principal attribute is
    /// `<attribute>_PRINCIPAL`.
    pub attribute: String,
    pub pack: Pack,
    /// Also bake a curvature delta per morph target.
    pub morph_targets: bool,
    /// Weld tolerance in mesh units (0 = positions must be bitwise equal).
    pub weld_tolerance: f64,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            curvature: curvature::Preset::default().options(),
            preset_name: "balanced".into(),
            attribute: "_CURVATURE".into(),
            pack: Pack::Custom,
            morph_targets: false,
            weld_tolerance: 0.0,
        }
    }
}

/// One primitive selected for baking.
#[derive(Debug, Clone)]
struct Prim {
    mesh: usize,
    prim: usize,
    mode: u64,
    position: usize,
    indices: Option<usize>,
    targets: Vec<Option<usize>>,
}

fn prim_json(doc: &Document, mesh: usize, prim: usize) -> &Value {
    &doc.json["meshes"][mesh]["primitives"][prim]
}

fn opt_index(v: &Value, key: &str) -> Result<Option<usize>> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => x
            .as_u64()
            .map(|n| Some(n as usize))
            .ok_or_else(|| crate::Error::new(format!("'{key}' must be an index, got {x}"))),
    }
}

/// Bakes curvature into `doc` in place. `progress(done, total)` is called per group.
///
/// Requires a document from [`crate::gltf::read::load`] or `crate::obj`. Returns the report;
/// on error `doc` may be partly edited and must be discarded (the CLI then writes nothing).
/// Cost: dominated by [`curvature::estimate`] per group (plus one per morph target).
pub fn bake(
    doc: &mut Document,
    opts: &BakeOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Report> {
    if opts.pack == Pack::Custom {
        pack::check_custom_name(&opts.attribute)?;
    }
    if opts.morph_targets && matches!(opts.pack, Pack::Color(_)) {
        bail!("--morph-targets cannot be combined with --pack color:* (colour deltas would not blend to the right value); use custom or texcoord:N");
    }
    let mut report = Report {
        non_uniform_instances: scene::non_uniform_instances(doc)?,
        ..Default::default()
    };
    let mat_effects = materials::material_effects(&doc.json)?;
    report.effects_filter = mat_effects.iter().any(|e| !e.is_empty());

    // 1. Select primitives.
    let mut selected: Vec<Prim> = Vec::new();
    for (m, mesh) in doc.array("meshes").iter().enumerate() {
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let name = mesh.get("name").and_then(Value::as_str).map(str::to_string);
            let skip = |reason: String| PrimitiveReport {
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
            };
            let ctx = || format!("mesh {m} primitive {p}");
            let mode = match pj.get("mode") {
                None => geometry::TRIANGLES,
                Some(v) => v.as_u64().ok_or_else(|| {
                    crate::Error::new(format!("{}: 'mode' must be an integer", ctx()))
                })?,
            };
            if !geometry::is_triangle_mode(mode) {
                report.primitives.push(skip(format!(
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
                report.primitives.push(skip("no POSITION attribute".into()));
                continue;
            };
            let count = accessor::layout(doc, position).with_context(ctx)?.count;
            if count == 0 {
                report
                    .primitives
                    .push(skip("POSITION has no vertices".into()));
                continue;
            }
            if report.effects_filter {
                let mat = opt_index(pj, "material").with_context(ctx)?;
                let calls = mat
                    .and_then(|i| mat_effects.get(i))
                    .is_some_and(|e| !e.is_empty());
                if !calls {
                    let which = mat.map_or("the default material".to_string(), |i| {
                        format!("material {i}")
                    });
                    report
                        .primitives
                        .push(skip(format!("{which} calls for no curvature effect")));
                    continue;
                }
            }
            let mut targets = Vec::new();
            for t in array(pj, "targets") {
                targets.push(opt_index(t, "POSITION").with_context(ctx)?);
            }
            selected.push(Prim {
                mesh: m,
                prim: p,
                mode,
                position,
                indices: opt_index(pj, "indices").with_context(ctx)?,
                targets,
            });
            report.primitives.push(skip(String::new())); // placeholder, filled below
        }
    }

    // 2. Group: same mesh or same POSITION accessor (union-find over selected primitives).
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
    // accessor: O(n) with two maps, and roots stay the lowest index (deterministic order).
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

    // 3. Bake each group. Accessors may alias the same bytes, so "every count is backed by
    // data" alone does not bound memory or time: 10 000 primitives over one 1 M-vertex view
    // would decode 10^10 vertices. Decoded geometry over the whole bake is therefore capped
    // relative to the asset's real bytes (a valid asset decodes each accessor once, at most
    // ~12x its stored size: u8 strip indices -> [u32; 3]).
    let buffer_bytes: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut budget = crate::gltf::safety::decode_budget(buffer_bytes);
    let total = groups.len();
    let mut prim_reports: Vec<Option<PrimitiveReport>> = vec![None; n];
    for (g, members) in groups.iter().enumerate() {
        progress(g, total);
        let first = &selected[members[0]];
        let res = bake_group(
            doc,
            opts,
            &selected,
            members,
            g,
            &mut prim_reports,
            &mut report.notes,
            &mut budget,
        );
        let f = res.map_err(|e| e.context(format!("mesh {}", first.mesh)))?;
        report.normalization_factor.push(f);
    }
    progress(total, total);

    // Fill the placeholders in selection order.
    let mut k = 0;
    for pr in report.primitives.iter_mut() {
        if pr.skipped.as_deref() == Some("") {
            *pr = prim_reports[k]
                .take()
                .expect("every selected primitive is reported");
            k += 1;
        }
    }
    Ok(report)
}

/// Positions of every distinct POSITION accessor of a group, concatenated, with offsets.
struct GroupGeometry {
    /// Distinct POSITION accessors in order of first use.
    accessors: Vec<usize>,
    /// Start of each accessor's vertices in `positions`.
    offsets: Vec<usize>,
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
}

impl GroupGeometry {
    /// (slot, first vertex, end vertex) of POSITION accessor `position` in the group arrays.
    fn span(&self, position: usize) -> (usize, usize, usize) {
        let slot = self
            .accessors
            .iter()
            .position(|&a| a == position)
            .expect("every member's POSITION accessor is in its group");
        let end = self
            .offsets
            .get(slot + 1)
            .copied()
            .unwrap_or(self.positions.len());
        (slot, self.offsets[slot], end)
    }
}

/// Decodes a group's positions and triangles; `budget` is the decoded-byte allowance left for
/// the whole bake (see [`bake`]), reduced by what this group uses.
fn group_geometry(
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
                gg.positions.extend(pos);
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
        gg.triangles
            .extend(tris.into_iter().map(|t| t.map(|v| v + off)));
    }
    *budget -= (gg.positions.len() * 24 + gg.triangles.len() * 12).min(*budget);
    Ok(gg)
}

/// Bakes one group; returns the normalisation factor used.
#[allow(clippy::too_many_arguments)]
fn bake_group(
    doc: &mut Document,
    opts: &BakeOptions,
    selected: &[Prim],
    members: &[usize],
    g: usize,
    out: &mut [Option<PrimitiveReport>],
    notes: &mut Vec<String>,
    budget: &mut usize,
) -> Result<f64> {
    let mut t = Timings::default();
    let clock = Instant::now();
    let mut gg = group_geometry(doc, selected, members, budget)?;
    t.decode = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    // The split triangles are only the weld's input: freed right after (peak memory).
    let triangles = std::mem::take(&mut gg.triangles);
    let welded =
        weld_by_position(&gg.positions, &triangles, opts.weld_tolerance).context("welding")?;
    drop(triangles);
    t.weld = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    let curv =
        curvature::estimate(&welded.mesh, &opts.curvature).context("estimating curvature")?;
    t.estimate = clock.elapsed().as_secs_f64();
    check_finite(&curv.mean, "mean curvature")?;
    fits_f32(&curv.mean, "mean curvature", &welded.mesh.positions, opts)?;
    let factor = curv.normalization_factor;
    let scatter = |v: &[f64]| -> Vec<f64> { welded.remap.iter().map(|&w| v[w as usize]).collect() };
    let mean = scatter(&curv.mean);
    let principal = if opts.curvature.principal
        && curv.k1.len() == curv.mean.len()
        && curv.k2.len() == curv.mean.len()
    {
        check_finite(&curv.k1, "k1")?;
        check_finite(&curv.k2, "k2")?;
        fits_f32(&curv.k1, "k1", &welded.mesh.positions, opts)?;
        fits_f32(&curv.k2, "k2", &welded.mesh.positions, opts)?;
        Some((scatter(&curv.k1), scatter(&curv.k2)))
    } else {
        if opts.curvature.principal {
            notes.push(format!(
                "group {g}: the {:?} estimator returned no principal curvatures",
                opts.curvature.method
            ));
        }
        None
    };

    // Morph targets: curvature of the fully applied target minus the base, in the base's units.
    let clock = Instant::now();
    let morphs = if opts.morph_targets {
        let m = morph_deltas(
            doc, opts, selected, members, &gg, &welded, &curv, g, notes, budget,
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

    // Write: one accessor per distinct POSITION accessor (and per COLOR_0 source for colour).
    let clock = Instant::now();
    let max_abs = mean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let enc = match opts.pack {
        Pack::Color(_) => Some(pack::color_encoding(max_abs)),
        _ => None,
    };
    let semantic = opts.pack.semantic(&opts.attribute);
    let principal_name = format!("{}_PRINCIPAL", opts.attribute);
    let mut written: Vec<((usize, Option<usize>), usize)> = Vec::new(); // (pos acc, color src) -> acc
    let mut written_principal: Vec<(usize, usize)> = Vec::new();
    let mut written_morph: Vec<((usize, usize), usize)> = Vec::new();
    // (member index, accessor, COLOR_0 before curvbake)
    let mut per_prim: Vec<(usize, usize, Option<usize>)> = Vec::new();
    for &i in members {
        let p = &selected[i];
        let (_, lo, hi) = gg.span(p.position);
        let values = &mean[lo..hi];
        let pj = prim_json(doc, p.mesh, p.prim).clone();
        let ctx = || format!("primitive {}", p.prim);
        let previous = previous_accessor(&pj, &semantic);
        let color_src = match opts.pack {
            Pack::Color(_) => opt_index(&pj["attributes"], "COLOR_0").with_context(ctx)?,
            _ => None,
        };
        check_slot_free(&pj, &semantic, previous, opts.pack).with_context(ctx)?;
        let old_rec = pj.get("extras").and_then(|e| e.get(RECORD_KEY)).cloned();
        // The user's own COLOR_0 before any curvbake colour bake (restored if a later bake
        // packs elsewhere): carried over from the previous record when COLOR_0 is ours.
        let color_original = match (opts.pack, previous) {
            (Pack::Color(_), Some(_)) => old_rec
                .as_ref()
                .and_then(|r| r.get("replaced"))
                .and_then(|r| r.get("COLOR_0"))
                .and_then(Value::as_u64)
                .map(|a| a as usize),
            (Pack::Color(_), None) => color_src,
            _ => None,
        };
        let key = (p.position, color_src);
        let acc = match written.iter().find(|(k, _)| *k == key) {
            Some(&(_, a)) => a,
            None => {
                let (data, comps) = match opts.pack {
                    Pack::Color(ch) => {
                        // Re-baking our own COLOR_0 keeps its other channels (they are copies).
                        let base = match color_src {
                            Some(c) => {
                                let d = accessor::decode(doc, c).with_context(ctx)?;
                                if !(d.layout.kind == "VEC3" || d.layout.kind == "VEC4")
                                    || d.layout.count != values.len()
                                {
                                    bail!("primitive {}: COLOR_0 accessor {c} is not VEC3/VEC4 with {} elements", p.prim, values.len());
                                }
                                Some(d)
                            }
                            None => None,
                        };
                        pack::color_values(
                            values,
                            base.as_ref()
                                .map(|d| (d.values.as_slice(), d.layout.components)),
                            ch,
                            enc.expect("colour encoding"),
                        )
                    }
                    other => pack::plain_values(other, values),
                };
                let kind = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][comps];
                let a = append::push_f32(doc, &data, comps, kind, previous).with_context(ctx)?;
                written.push((key, a));
                a
            }
        };
        set_attribute(doc, p.mesh, p.prim, None, &semantic, acc)?;
        if let Some((k1, k2)) = &principal {
            let pa = match written_principal.iter().find(|(k, _)| *k == p.position) {
                Some(&(_, a)) => a,
                None => {
                    let data: Vec<f32> = (lo..hi)
                        .flat_map(|v| [k1[v] as f32, k2[v] as f32])
                        .collect();
                    let prev = previous_accessor(&pj, &principal_name);
                    let a = append::push_f32(doc, &data, 2, "VEC2", prev).with_context(ctx)?;
                    written_principal.push((p.position, a));
                    a
                }
            };
            set_attribute(doc, p.mesh, p.prim, None, &principal_name, pa)?;
        }
        for (ti, delta) in morphs.iter().enumerate() {
            let Some(delta) = delta else { continue };
            // Targets with the same delta (same accessors) share one accessor.
            let key = (p.position, std::sync::Arc::as_ptr(delta) as usize);
            let ma = match written_morph.iter().find(|(k, _)| *k == key) {
                Some(&(_, a)) => a,
                None => {
                    let (data, comps) = pack::plain_values(opts.pack, &delta[lo..hi]);
                    let prev = pj
                        .get("targets")
                        .and_then(|t| t.get(ti))
                        .and_then(|t| t.get(&semantic))
                        .and_then(Value::as_u64)
                        .map(|a| a as usize)
                        .filter(|&a| recorded_accessors(&pj).contains(&a));
                    let a =
                        append::push_f32(doc, &data, comps, ["", "SCALAR", "VEC2"][comps], prev)
                            .with_context(ctx)?;
                    written_morph.push((key, a));
                    a
                }
            };
            set_attribute(doc, p.mesh, p.prim, Some(ti), &semantic, ma)?;
        }
        let mut now: Vec<(Option<usize>, String)> = vec![(None, semantic.clone())];
        if principal.is_some() {
            now.push((None, principal_name.clone()));
        }
        now.extend(
            morphs
                .iter()
                .enumerate()
                .filter(|(_, d)| d.is_some())
                .map(|(t, _)| (Some(t), semantic.clone())),
        );
        if let Some(old) = &old_rec {
            remove_stale(doc, p.mesh, p.prim, old, &now)?;
        }
        per_prim.push((i, acc, color_original));
    }

    // Records and reports. Statistics and fallback counts depend only on the POSITION
    // accessor: computed once per accessor, not once per primitive sharing it.
    let mut per_position: HashMap<usize, (Stats, Vec<(String, usize)>)> = HashMap::new();
    for (i, acc, color_original) in per_prim {
        let p = &selected[i];
        let (_, lo, hi) = gg.span(p.position);
        let (st, fb) = per_position
            .entry(p.position)
            .or_insert_with(|| {
                (
                    Stats::of(&mean[lo..hi]),
                    fallback_counts(&curv.quality, &welded.remap[lo..hi]),
                )
            })
            .clone();
        let targets: Vec<usize> = morphs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_some())
            .map(|(t, _)| t)
            .collect();
        let rec = build_record(
            &RecordInputs {
                opts,
                semantic: &semantic,
                accessor: acc,
                stats: st,
                encoding: enc,
                color_original,
                factor,
                welded_vertices: welded.mesh.positions.len(),
                principal: principal.as_ref().map(|_| principal_name.as_str()),
                morph_targets: &targets,
                has_morphs: !morphs.is_empty(),
            },
            prim_json(doc, p.mesh, p.prim),
        );
        if !set_record(doc, p.mesh, p.prim, rec)? {
            notes.push(format!(
                "mesh {} primitive {}: its extras is not a JSON object, so the bake record was not written there (a re-bake will add new accessors)",
                p.mesh, p.prim
            ));
        }

        out[i] = Some(PrimitiveReport {
            mesh: p.mesh,
            primitive: p.prim,
            mesh_name: doc.json["meshes"][p.mesh]
                .get("name")
                .and_then(Value::as_str)
                .map(str::to_string),
            skipped: None,
            group: Some(g),
            vertices: hi - lo,
            welded_vertices: welded.mesh.positions.len(),
            fallbacks: fb,
            stats: st,
            timings: t,
            accessor: Some(acc),
        });
    }
    t.write = clock.elapsed().as_secs_f64();
    for &i in members {
        if let Some(r) = out[i].as_mut() {
            r.timings.write = t.write;
        }
    }
    Ok(factor)
}

fn check_finite(v: &[f64], what: &str) -> Result<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        bail!("internal: estimator returned a non-finite {what} at welded vertex {i}");
    }
    Ok(())
}

/// Values are written as 32-bit floats: curvature of a valid but extremely small mesh (H ~
/// 1/size) can exceed f32's range. That is the input's scale, not a bug, so the error says
/// what to do instead of writing infinities.
fn fits_f32(v: &[f64], what: &str, positions: &[[f64; 3]], opts: &BakeOptions) -> Result<()> {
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
        curvature::Normalize::BBox => "scale the mesh up before baking".to_string(),
        curvature::Normalize::Length(l) => {
            format!("use a smaller --normalize length= than {l}, or --normalize bbox")
        }
        curvature::Normalize::None => {
            "pass --normalize bbox to store scale-free values (or scale the mesh up)".to_string()
        }
    };
    bail!(
        "{what} reaches {max:.3e}, beyond the range of the 32-bit floats glTF stores \
         ({:.3e}): the mesh is {diag:.3e} units across; {hint}",
        f32::MAX
    );
}

fn set_attribute(
    doc: &mut Document,
    mesh: usize,
    prim: usize,
    target: Option<usize>,
    semantic: &str,
    acc: usize,
) -> Result<()> {
    let pj = &mut doc.json["meshes"][mesh]["primitives"][prim];
    let obj = match target {
        None => pj.get_mut("attributes"),
        Some(t) => pj.get_mut("targets").and_then(|ts| ts.get_mut(t)),
    };
    let Some(obj) = obj.and_then(Value::as_object_mut) else {
        bail!("mesh {mesh} primitive {prim}: attributes/targets is not an object");
    };
    obj.insert(semantic.to_string(), json!(acc));
    Ok(())
}
