//! Writing a group's estimates into the document: one accessor per distinct POSITION accessor
//! (and per COLOR_0 source for colour packing), so primitives sharing data share the result;
//! COLOR_0 history (the user's colour before curvbake, restored later); the principal and
//! morph-delta attributes; stale entries of an earlier bake removed; then the record and the
//! per-primitive report.

use super::group::{BakeState, GroupCtx, GroupGeometry, Prim};
use super::record::{self, AutoRecord, BakeRecord, Range, RecordEntry, RecordInputs, RecordStatus};
use super::report::{fallback_counts, PrimitiveReport, Stats, Timings};
use crate::curvature::auto::AutoChoice;
use crate::curvature::Quality;
use crate::gltf::fields::opt_index;
use crate::gltf::pack::{self, Encoding, PackLayout, ValueEncoding};
use crate::gltf::{accessor, append, Document};
use crate::mesh::weld::Welded;
use crate::{bail, Context, Result};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

/// A group's estimates, scattered to every split vertex of the group (`GroupGeometry` order).
pub(super) struct Scattered {
    pub mean: Vec<f64>,
    /// (k1, k2) when `--principal` and the estimator returned them.
    pub principal: Option<(Vec<f64>, Vec<f64>)>,
    /// Per morph target: the curvature delta, or None when that target cannot be baked.
    /// Targets with the same accessors share one delta (and one written accessor).
    pub morphs: Vec<Option<Arc<Vec<f64>>>>,
    pub factor: f64,
}

/// What the estimate left behind that the report needs.
pub(super) struct Estimated<'a> {
    pub gg: &'a GroupGeometry,
    pub welded: &'a Welded,
    pub quality: &'a [Quality],
    /// What the auto preset measured and chose (None for the other presets).
    pub auto: Option<&'a AutoChoice>,
    /// The scale method's length scale (None for the other methods).
    pub scale: Option<&'a super::record::ScaleRecord>,
    /// Warnings about the estimate (recorded and printed).
    pub warnings: &'a [String],
    /// `--from`: the source mesh's record and what the record says about the source.
    pub from: Option<(&'a BakeRecord, &'a record::FromRecord)>,
    /// The welded mesh was renumbered in a spatial order (`mesh::order::localize`).
    pub reordered: bool,
    pub values: Scattered,
}

/// One member's main attribute as written.
struct Written {
    member: usize,
    accessor: usize,
    /// Value statistics and fallback counts (per POSITION accessor, shared by its members).
    stats: Stats,
    fallbacks: Vec<(String, usize)>,
    /// Colour packing: the user's COLOR_0 before any curvbake bake.
    color_original: Option<usize>,
    /// The white COLOR_0 written beside COLOR_1 ([`neutral_color_0`]).
    neutral_color_0: Option<usize>,
}

/// Accessors written so far in this group, keyed so shared sources share one accessor.
#[derive(Default)]
struct Dedupe {
    /// (POSITION accessor, COLOR_0 source) -> accessor.
    main: Vec<((usize, Option<usize>), usize)>,
    /// POSITION accessor -> principal accessor.
    principal: Vec<(usize, usize)>,
    /// POSITION accessor -> `portable`'s COLOR_1 accessor.
    companion: Vec<(usize, usize)>,
    /// POSITION accessor -> white COLOR_0 accessor.
    neutral: Vec<(usize, usize)>,
    /// (POSITION accessor, delta identity) -> delta accessor.
    morph: Vec<((usize, usize), usize)>,
}

/// What an earlier bake left on one member: its verified record and the accessors of it that
/// curvbake may overwrite in place ([`record::reusable`]).
struct Previous {
    record: Option<(BakeRecord, Vec<RecordEntry>)>,
    owned: Vec<RecordEntry>,
    used: Vec<usize>,
}

impl Previous {
    /// The accessor this member's verified record has under (target, name), if any.
    fn ours(&self, target: Option<usize>, name: &str) -> Option<usize> {
        let (_, entries) = self.record.as_ref()?;
        entries
            .iter()
            .find(|e| e.target == target && e.name == name)
            .map(|e| e.accessor)
    }

    /// The slot to overwrite for (target, name): curvbake's own accessor for that entry, else
    /// one of its accessors this bake no longer writes (`now`), so a re-bake that changes the
    /// pack mode or drops --principal leaves no accessor unreferenced. None: append.
    fn slot(
        &mut self,
        target: Option<usize>,
        name: &str,
        now: &[(Option<usize>, String)],
    ) -> Option<usize> {
        let exact = self
            .owned
            .iter()
            .find(|e| e.target == target && e.name == name && !self.used.contains(&e.accessor));
        let spare = || {
            self.owned.iter().find(|e| {
                !now.iter().any(|(t, n)| *t == e.target && *n == e.name)
                    && !self.used.contains(&e.accessor)
            })
        };
        let a = exact.or_else(spare)?.accessor;
        self.used.push(a);
        Some(a)
    }
}

/// Checks every member's record against the data before anything is written (members can
/// share accessors), notes stale ones, and finds the accessors curvbake may overwrite.
fn previous_bakes(doc: &Document, ctx: &GroupCtx, state: &mut BakeState) -> Vec<Previous> {
    let mut cache = record::DecodeCache::new();
    ctx.members
        .iter()
        .map(|&i| {
            let p = &ctx.selected[i];
            let pj = super::prim_json(doc, p.mesh, p.prim);
            let record = match BakeRecord::check_cached(doc, pj, &mut cache) {
                RecordStatus::Absent => None,
                RecordStatus::Stale(why) => {
                    state.notes.push(format!(
                        "mesh {} primitive {}: its extras.curvbake record does not match the data ({why}); ignored and replaced",
                        p.mesh, p.prim
                    ));
                    None
                }
                RecordStatus::Verified(r, entries) => Some((*r, entries)),
            };
            // Primitives baked together with this one that share its POSITION share its
            // accessors; nobody else may reference an accessor curvbake overwrites.
            let owners: Vec<(usize, usize)> = ctx
                .members
                .iter()
                .map(|&j| &ctx.selected[j])
                .filter(|q| q.position == p.position)
                .map(|q| (q.mesh, q.prim))
                .collect();
            let owned = record.as_ref().map_or_else(Vec::new, |(_, entries)| {
                entries
                    .iter()
                    .filter(|e| record::reusable(doc, ctx.refs, e, &owners))
                    .cloned()
                    .collect()
            });
            state.replaced.extend(owned.iter().map(|e| e.accessor));
            let starts = owned.iter().filter_map(|e| {
                crate::gltf::prune::accessor_bytes_in_buffer0(doc, e.accessor).map(|r| r.0)
            });
            state.replaced_from = starts.chain(state.replaced_from).min();
            Previous {
                record,
                owned,
                used: Vec::new(),
            }
        })
        .collect()
}

fn find<K: PartialEq + Copy>(list: &[(K, usize)], key: K) -> Option<usize> {
    list.iter().find(|(k, _)| *k == key).map(|&(_, a)| a)
}

/// Writes the group's attributes, records and reports (`state.reports[i]` for member `i`).
/// `t` holds the earlier stages' timings; `clock` started when writing did.
pub(super) fn write_group(
    doc: &mut Document,
    ctx: &GroupCtx,
    est: &Estimated,
    mut t: Timings,
    clock: Instant,
    state: &mut BakeState,
) -> Result<()> {
    let opts = ctx.opts;
    let max_abs = est.values.mean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let layout = opts.pack.layout();
    let enc =
        (layout.encoding == ValueEncoding::ColorChannel).then(|| pack::color_encoding(max_abs));
    let mut dedupe = Dedupe::default();
    let mut written = Vec::with_capacity(ctx.members.len());
    let previous = previous_bakes(doc, ctx, state);
    for (&i, prev) in ctx.members.iter().zip(previous) {
        written.push(write_member(doc, ctx, est, enc, (i, prev), &mut dedupe)?);
    }
    // Statistics depend only on the POSITION accessor: computed once per accessor, not once
    // per primitive sharing it (N primitives over one accessor cost what one costs).
    let mut per_position: HashMap<usize, (Stats, Vec<(String, usize)>)> = HashMap::new();
    for w in &mut written {
        let position = ctx.selected[w.member].position;
        let (_, lo, hi) = est.gg.span(position);
        let (st, fb) = per_position.entry(position).or_insert_with(|| {
            (
                Stats::of(&est.values.mean[lo..hi]),
                fallback_counts(est.quality, &est.welded.remap[lo..hi]),
            )
        });
        (w.stats, w.fallbacks) = (*st, fb.clone());
    }
    for w in &written {
        write_record(doc, ctx, est, enc, w, t, state)?;
    }
    t.write = clock.elapsed().as_secs_f64();
    for &i in ctx.members {
        if let Some(r) = state.reports[i].as_mut() {
            r.timings.write = t.write;
        }
    }
    Ok(())
}

/// Writes member `i`'s attributes (main, principal, morph deltas), reusing the group's
/// accessors for shared sources, and removes what an earlier bake wrote and this one does not.
fn write_member(
    doc: &mut Document,
    ctx: &GroupCtx,
    est: &Estimated,
    enc: Option<Encoding>,
    (i, mut prev): (usize, Previous),
    dedupe: &mut Dedupe,
) -> Result<Written> {
    let opts = ctx.opts;
    let p = &ctx.selected[i];
    let (_, lo, hi) = est.gg.span(p.position);
    let values = &est.values.mean[lo..hi];
    let semantic = ctx.semantic();
    let principal_name = ctx.principal_name();
    let pj = super::prim_json(doc, p.mesh, p.prim).clone();
    let c = || format!("primitive {}", p.prim);
    let layout = opts.pack.layout();
    let colour = layout.encoding == ValueEncoding::ColorChannel;
    let companion = layout.companion;
    // (target, name) of every entry this bake writes.
    let mut now: Vec<(Option<usize>, String)> = vec![(None, semantic.clone())];
    now.extend(companion.map(|cn| (None, cn.to_string())));
    if est.values.principal.is_some() {
        now.push((None, principal_name.clone()));
    }
    // COLOR_1 needs a COLOR_0 beside it: white when the primitive has none (or ours).
    let needs_neutral = opts.pack.scale_free()
        && (pj["attributes"].get("COLOR_0").is_none() || prev.ours(None, "COLOR_0").is_some());
    if needs_neutral {
        now.push((None, "COLOR_0".to_string()));
    }
    now.extend(
        baked_targets(&est.values.morphs)
            .into_iter()
            .map(|t| (Some(t), semantic.clone())),
    );
    let ours = prev.ours(None, &semantic);
    let color_src = if colour {
        opt_index(&pj["attributes"], "COLOR_0").with_context(c)?
    } else {
        None
    };
    record::check_slot_free(&pj, &semantic, ours, opts.pack, opts.replace_colors)
        .with_context(c)?;
    if let Some(cn) = companion {
        let ours = prev.ours(None, cn);
        record::check_slot_free(&pj, cn, ours, opts.pack, false).with_context(c)?;
    }
    // The user's own COLOR_0 before any curvbake colour bake (restored if a later bake packs
    // elsewhere): carried over from the previous record when COLOR_0 is ours.
    let color_original = match (colour, ours) {
        (true, Some(_)) => prev
            .record
            .as_ref()
            .and_then(|(r, _)| r.replaced)
            .and_then(|r| r.color_0),
        (true, None) => color_src,
        (false, _) => None,
    };
    let key = (p.position, color_src);
    let acc = match find(&dedupe.main, key) {
        Some(a) => a,
        None => {
            let (data, comps) = main_values(doc, &layout, values, color_src, enc, p.prim)?;
            let kind = ["", "SCALAR", "VEC2", "VEC3", "VEC4"][comps];
            let slot = prev.slot(None, &semantic, &now);
            let a = append::push_f32(doc, &data, comps, kind, slot).with_context(c)?;
            dedupe.main.push((key, a));
            a
        }
    };
    set_attribute(doc, p.mesh, p.prim, None, &semantic, acc)?;
    if let Some(cn) = companion {
        // `portable`: COLOR_1 beside the float values, one per POSITION accessor.
        let ca = match find(&dedupe.companion, p.position) {
            Some(a) => a,
            None => {
                let slot = prev.slot(None, cn, &now);
                let data = pack::color1_values(values);
                let a = append::push_f32(doc, &data, 3, "VEC3", slot).with_context(c)?;
                dedupe.companion.push((p.position, a));
                a
            }
        };
        set_attribute(doc, p.mesh, p.prim, None, cn, ca)?;
    }
    let neutral = if needs_neutral {
        Some(neutral_color_0(doc, p, hi - lo, (&mut prev, &now), dedupe).with_context(c)?)
    } else {
        None
    };
    if let Some((k1, k2)) = &est.values.principal {
        let pa = match find(&dedupe.principal, p.position) {
            Some(a) => a,
            None => {
                let data: Vec<f32> = (lo..hi)
                    .flat_map(|v| [k1[v] as f32, k2[v] as f32])
                    .collect();
                let slot = prev.slot(None, &principal_name, &now);
                let a = append::push_f32(doc, &data, 2, "VEC2", slot).with_context(c)?;
                dedupe.principal.push((p.position, a));
                a
            }
        };
        set_attribute(doc, p.mesh, p.prim, None, &principal_name, pa)?;
    }
    for (ti, delta) in est.values.morphs.iter().enumerate() {
        let Some(delta) = delta else { continue };
        let key = (p.position, Arc::as_ptr(delta) as usize);
        let ma = match find(&dedupe.morph, key) {
            Some(a) => a,
            None => {
                let comps = layout.components[0];
                let data = pack::plain_values(comps, &delta[lo..hi]);
                let slot = prev.slot(Some(ti), &semantic, &now);
                let kind = ["", "SCALAR", "VEC2"][comps];
                let a = append::push_f32(doc, &data, comps, kind, slot).with_context(c)?;
                dedupe.morph.push((key, a));
                a
            }
        };
        set_attribute(doc, p.mesh, p.prim, Some(ti), &semantic, ma)?;
    }
    if let Some((old, entries)) = &prev.record {
        record::remove_stale(doc, ctx.refs, (p.mesh, p.prim), (old, entries), &now)?;
    }
    Ok(Written {
        member: i,
        accessor: acc,
        stats: Stats::default(),
        fallbacks: Vec::new(),
        color_original,
        neutral_color_0: neutral,
    })
}

/// Writes (or reuses) the white COLOR_0 of a `color1`/`portable` primitive that has no vertex
/// colours: glTF requires COLOR_0 before COLOR_1, and a white one leaves the base colour as it
/// is (viewers multiply only COLOR_0 into it). One per POSITION accessor.
fn neutral_color_0(
    doc: &mut Document,
    p: &Prim,
    vertices: usize,
    (prev, now): (&mut Previous, &[(Option<usize>, String)]),
    dedupe: &mut Dedupe,
) -> Result<usize> {
    let a = match find(&dedupe.neutral, p.position) {
        Some(a) => a,
        None => {
            let slot = prev.slot(None, "COLOR_0", now);
            let a = append::push_f32(doc, &vec![1.0; 3 * vertices], 3, "VEC3", slot)?;
            dedupe.neutral.push((p.position, a));
            a
        }
    };
    set_attribute(doc, p.mesh, p.prim, None, "COLOR_0", a)?;
    Ok(a)
}

/// The main attribute's data and component count in `layout` (re-baking our own COLOR_0
/// keeps its other channels: they are copies).
fn main_values(
    doc: &Document,
    layout: &PackLayout,
    values: &[f64],
    color_src: Option<usize>,
    enc: Option<Encoding>,
    prim: usize,
) -> Result<(Vec<f32>, usize)> {
    let base = match color_src.filter(|_| layout.encoding == ValueEncoding::ColorChannel) {
        Some(c) => {
            let d = accessor::decode(doc, c).with_context(|| format!("primitive {prim}"))?;
            if !(d.layout.kind == "VEC3" || d.layout.kind == "VEC4")
                || d.layout.count != values.len()
            {
                bail!(
                    "primitive {prim}: COLOR_0 accessor {c} is not VEC3/VEC4 with {} elements",
                    values.len()
                );
            }
            Some(d)
        }
        None => None,
    };
    let base = base
        .as_ref()
        .map(|d| (d.values.as_slice(), d.layout.components));
    Ok(pack::encode(layout, values, base, enc))
}

/// Targets that received a delta.
fn baked_targets(morphs: &[Option<Arc<Vec<f64>>>]) -> Vec<usize> {
    morphs
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_some())
        .map(|(t, _)| t)
        .collect()
}

/// Writes member `w`'s record and fills its report.
fn write_record(
    doc: &mut Document,
    ctx: &GroupCtx,
    est: &Estimated,
    enc: Option<Encoding>,
    w: &Written,
    t: Timings,
    state: &mut BakeState,
) -> Result<()> {
    let opts = ctx.opts;
    let p = &ctx.selected[w.member];
    let st = w.stats;
    let semantic = ctx.semantic();
    let principal_name = ctx.principal_name();
    let targets = baked_targets(&est.values.morphs);
    let rec = record::build_record(
        &RecordInputs {
            pack: opts.pack,
            options: &opts.curvature,
            preset: opts.provenance.name(),
            weld_tolerance: opts.weld_tolerance,
            semantic: &semantic,
            accessor: w.accessor,
            range: Range {
                min: st.min,
                max: st.max,
            },
            encoding: enc,
            color_original: w.color_original,
            neutral_color_0: w.neutral_color_0,
            factor: est.values.factor,
            space: ctx.space,
            welded_vertices: est.welded.mesh.positions.len(),
            principal: est
                .values
                .principal
                .as_ref()
                .map(|_| principal_name.as_str()),
            morph_targets: &targets,
            has_morphs: !est.values.morphs.is_empty(),
            auto: est.auto,
            scale: est.scale,
            warnings: est.warnings,
            from: est.from,
        },
        super::prim_json(doc, p.mesh, p.prim),
    );
    if !record::set_record(doc, p.mesh, p.prim, &rec)? {
        state.notes.push(format!(
            "mesh {} primitive {}: its extras is not a JSON object, so the bake record was not written there (a re-bake will add new accessors)",
            p.mesh, p.prim
        ));
    }
    let (_, lo, hi) = est.gg.span(p.position);
    state.reports[w.member] = Some(PrimitiveReport {
        mesh: p.mesh,
        primitive: p.prim,
        mesh_name: doc.json["meshes"][p.mesh]
            .get("name")
            .and_then(Value::as_str)
            .map(str::to_string),
        skipped: None,
        group: Some(ctx.index),
        vertices: hi - lo,
        welded_vertices: est.welded.mesh.positions.len(),
        fallbacks: w.fallbacks.clone(),
        stats: st,
        timings: t,
        accessor: Some(w.accessor),
        auto: est.auto.map(AutoRecord::new),
        scale: est.scale.cloned(),
        reordered: est.reordered,
    });
    Ok(())
}

/// Points `attributes[semantic]` (or `targets[target][semantic]`) of a primitive at `acc`.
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
