//! The record a bake leaves in `primitive.extras.curvbake` (method, options, normalisation,
//! packing, accessors) and the re-bake bookkeeping built on it: which slots are curvbake's to
//! overwrite, and which stale entries to remove.

use super::{BakeOptions, Stats};
use crate::curvature::{Method, Neighborhood, Normalize, Options};
use crate::gltf::pack::{Encoding, Pack};
use crate::gltf::{array, Document};
use crate::{bail, Result};
use serde_json::{json, Map, Value};

/// The key under a primitive's `extras` where the bake records what it did.
pub const RECORD_KEY: &str = "curvbake";

/// What one primitive's record says (see [`build_record`]).
pub(super) struct RecordInputs<'a> {
    pub opts: &'a BakeOptions,
    pub semantic: &'a str,
    pub accessor: usize,
    pub stats: Stats,
    /// Colour packing only.
    pub encoding: Option<Encoding>,
    /// Colour packing only: the user's COLOR_0 accessor before curvbake (None: created).
    pub color_original: Option<usize>,
    pub factor: f64,
    pub welded_vertices: usize,
    /// The principal attribute's name when written.
    pub principal: Option<&'a str>,
    /// Targets that received a delta, and whether morph deltas were asked for at all.
    pub morph_targets: &'a [usize],
    pub has_morphs: bool,
}

/// The `extras.curvbake` record (schema in README "Output format"); accessor indices of the
/// principal and morph attributes are read from the primitive `pj` as written.
pub(super) fn build_record(r: &RecordInputs, pj: &Value) -> Value {
    let o = r.opts;
    let mut rec = Map::new();
    rec.insert(
        "generator".into(),
        json!(concat!("curvbake ", env!("CARGO_PKG_VERSION"))),
    );
    rec.insert("quantity".into(), json!("mean_curvature"));
    rec.insert(
        "sign".into(),
        json!("H = (k1 + k2) / 2, positive where convex w.r.t. the outward normal"),
    );
    rec.insert("attribute".into(), json!(r.semantic));
    rec.insert("pack".into(), json!(o.pack.to_string()));
    rec.insert("accessor".into(), json!(r.accessor));
    rec.insert(
        "range".into(),
        json!({"min": r.stats.min, "max": r.stats.max}),
    );
    if let Some(e) = r.encoding {
        rec.insert("encoding".into(), encoding_json(e, o.pack));
        rec.insert("replaced".into(), json!({ "COLOR_0": r.color_original }));
    }
    rec.insert(
        "normalization".into(),
        normalization_json(o.curvature.normalize, r.factor),
    );
    rec.insert("method".into(), json!(method_name(o.curvature.method)));
    rec.insert("preset".into(), json!(o.preset_name));
    rec.insert(
        "options".into(),
        options_json(&o.curvature, o.weld_tolerance),
    );
    rec.insert("welded_vertices".into(), json!(r.welded_vertices));
    if let Some(name) = r.principal {
        rec.insert(
            "principal".into(),
            json!({"attribute": name, "accessor": pj["attributes"][name].clone(), "components": ["k1", "k2"]}),
        );
    }
    if r.has_morphs {
        let list: Vec<Value> = r
            .morph_targets
            .iter()
            .map(|&t| json!({"target": t, "accessor": pj["targets"][t][r.semantic].clone()}))
            .collect();
        rec.insert("morph_targets".into(), Value::Array(list));
    }
    Value::Object(rec)
}

/// Accessors a previous curvbake bake recorded for this primitive.
pub(super) fn recorded_accessors(pj: &Value) -> Vec<usize> {
    let Some(rec) = pj.get("extras").and_then(|e| e.get(RECORD_KEY)) else {
        return Vec::new();
    };
    let mut out: Vec<usize> = Vec::new();
    let mut push = |v: Option<&Value>| {
        if let Some(a) = v.and_then(Value::as_u64) {
            out.push(a as usize);
        }
    };
    push(rec.get("accessor"));
    push(rec.get("principal").and_then(|p| p.get("accessor")));
    for m in array(rec, "morph_targets") {
        push(m.get("accessor"));
    }
    out
}

/// The accessor slot to overwrite for `semantic`: only one curvbake itself wrote (recorded in
/// the primitive's extras), so a user's own data is never overwritten.
pub(super) fn previous_accessor(pj: &Value, semantic: &str) -> Option<usize> {
    let cur = pj.get("attributes")?.get(semantic)?.as_u64()? as usize;
    recorded_accessors(pj).contains(&cur).then_some(cur)
}

/// Refuses to replace an attribute that holds the user's data (TEXCOORD_N, or a custom name
/// that was not written by curvbake). COLOR_0 is different: its other channels are kept.
pub(super) fn check_slot_free(
    pj: &Value,
    semantic: &str,
    previous: Option<usize>,
    pack: Pack,
) -> Result<()> {
    if let Pack::TexCoord(n) = pack {
        // glTF requires TEXCOORD_0..TEXCOORD_N-1 to exist before TEXCOORD_N.
        if let Some(k) = (0..n).find(|k| {
            pj.get("attributes")
                .and_then(|a| a.get(format!("TEXCOORD_{k}")))
                .is_none()
        }) {
            bail!("has no TEXCOORD_{k}, so {semantic} would break the continuity glTF requires of TEXCOORD sets; use --pack texcoord:{k}");
        }
    }
    let exists = pj.get("attributes").and_then(|a| a.get(semantic)).is_some();
    if !exists || previous.is_some() || matches!(pack, Pack::Color(_)) {
        return Ok(());
    }
    if let Pack::TexCoord(_) = pack {
        bail!("{semantic} already holds data that curvbake did not write; choose another --pack texcoord:N");
    }
    // A custom attribute of the same name from another tool: replace it, it is what was asked.
    Ok(())
}

/// After a re-bake, removes attribute entries the previous bake (`old` record) wrote and this
/// one did not rewrite (`now`: (target, name) pairs), so no stale curvature is left behind:
/// e.g. `_CURVATURE_PRINCIPAL` after a re-bake without --principal, or `_CURVATURE` after a
/// switch to texcoord packing. A COLOR_0 that curvbake replaced gets the user's original back
/// (or is removed when curvbake created it). Entries that no longer point at the recorded
/// accessor were changed by someone else and are left alone.
pub(super) fn remove_stale(
    doc: &mut Document,
    mesh: usize,
    prim: usize,
    old: &Value,
    now: &[(Option<usize>, String)],
) -> Result<()> {
    let mut stale: Vec<(Option<usize>, String, u64)> = Vec::new();
    let name = old.get("attribute").and_then(Value::as_str).unwrap_or("");
    if let Some(a) = old.get("accessor").and_then(Value::as_u64) {
        stale.push((None, name.to_string(), a));
    }
    if let Some(pr) = old.get("principal") {
        if let (Some(n), Some(a)) = (
            pr.get("attribute").and_then(Value::as_str),
            pr.get("accessor").and_then(Value::as_u64),
        ) {
            stale.push((None, n.to_string(), a));
        }
    }
    for m in array(old, "morph_targets") {
        if let (Some(t), Some(a)) = (
            m.get("target").and_then(Value::as_u64),
            m.get("accessor").and_then(Value::as_u64),
        ) {
            stale.push((Some(t as usize), name.to_string(), a));
        }
    }
    let restore = old
        .get("replaced")
        .and_then(|r| r.get("COLOR_0"))
        .and_then(Value::as_u64);
    let pj = &mut doc.json["meshes"][mesh]["primitives"][prim];
    for (target, n, a) in stale {
        if n.is_empty() || now.iter().any(|(t, m)| *t == target && *m == n) {
            continue;
        }
        let obj = match target {
            None => pj.get_mut("attributes"),
            Some(t) => pj.get_mut("targets").and_then(|ts| ts.get_mut(t)),
        };
        let Some(obj) = obj.and_then(Value::as_object_mut) else {
            continue;
        };
        if obj.get(&n).and_then(Value::as_u64) != Some(a) {
            continue;
        }
        match (target, n.as_str(), restore) {
            (None, "COLOR_0", Some(orig)) => {
                obj.insert(n, json!(orig));
            }
            _ => {
                obj.shift_remove(&n);
            }
        }
    }
    Ok(())
}

/// Puts the record in the primitive's extras (created if absent). glTF allows `extras` of any
/// JSON type; when the primitive's is not an object it is left as it is and `false` returned
/// (the caller notes that the bake is unrecorded there).
pub(super) fn set_record(doc: &mut Document, mesh: usize, prim: usize, rec: Value) -> Result<bool> {
    let pj = doc.json["meshes"][mesh]["primitives"][prim]
        .as_object_mut()
        .ok_or_else(|| {
            crate::Error::new(format!("mesh {mesh} primitive {prim} is not an object"))
        })?;
    let extras = pj
        .entry("extras")
        .or_insert_with(|| Value::Object(Map::new()));
    match extras.as_object_mut() {
        Some(e) => {
            e.insert(RECORD_KEY.into(), rec);
            Ok(true)
        }
        None => Ok(false),
    }
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Quadric => "quadric",
        Method::Cotan => "cotan",
    }
}

fn encoding_json(e: Encoding, pack: Pack) -> Value {
    json!({"channel": pack.to_string().trim_start_matches("color:"), "decode": "H = stored * scale + offset", "scale": e.scale, "offset": e.offset})
}

fn normalization_json(n: Normalize, factor: f64) -> Value {
    let mode = match n {
        Normalize::None => json!("none"),
        Normalize::BBox => json!("bbox"),
        Normalize::Length(l) => json!(format!("length={l}")),
    };
    json!({"mode": mode, "factor": factor, "units": if matches!(n, Normalize::None) { "1/mesh units" } else { "scale-free (1/mesh units times factor)" }})
}

/// The estimator options as recorded in `extras.curvbake.options`.
pub fn options_json(o: &Options, weld_tolerance: f64) -> Value {
    let nb = match o.neighborhood {
        Neighborhood::Rings(k) => json!({"rings": k}),
        Neighborhood::Radius(r) => json!({"radius": r}),
        Neighborhood::RadiusEdges(x) => json!({"radius_edges": x}),
        Neighborhood::RadiusDiagonal(x) => json!({"radius_diagonal": x}),
    };
    json!({
        "method": method_name(o.method),
        "degree": o.degree,
        "neighborhood": nb,
        "gaussian_weights": o.gaussian_weights,
        "refit": o.refit,
        "smoothing": {"iterations": o.smoothing.iterations, "step": o.smoothing.step, "robust": o.smoothing.robust},
        "clamp_percentile": o.clamp_percentile,
        "offset": o.offset,
        "weld_tolerance": weld_tolerance,
    })
}
