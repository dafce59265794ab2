//! The bake record: what a bake leaves in `primitive.extras.curvbake`, as one typed schema
//! ([`BakeRecord`]) that the bake writes, the re-bake reads back, and `inspect` shows; plus
//! the re-bake bookkeeping built on it (which slots are curvbake's to overwrite, which stale
//! entries to remove). README "Output format" shows an example.
//!
//! Schema (keys in this order; optional ones only where they apply; every number finite):
//!
//! | key | type | meaning |
//! | --- | --- | --- |
//! | `generator` | string | `curvbake <version>` |
//! | `quantity` | string | `mean_curvature` |
//! | `sign` | string | the sign convention in words |
//! | `attribute` | string | the attribute written: `_CURVATURE`, `TEXCOORD_n` or `COLOR_0` |
//! | `pack` | string | `custom`, `texcoord:N` or `color:r\|g\|b\|a` |
//! | `accessor` | integer | the accessor `attribute` pointed at when written |
//! | `range` | `{min, max}` | range of the baked values H (before any colour encoding) |
//! | `encoding` | `{channel, decode, scale, offset}` | colour packing: `H = stored * scale + offset` |
//! | `replaced` | `{COLOR_0: integer or null}` | colour packing: the user's COLOR_0 accessor before curvbake (null: curvbake created COLOR_0) |
//! | `normalization` | `{mode, factor, units}` | `none`/`bbox`/`length=L`; raw 1/mesh-unit values were multiplied by `factor` |
//! | `method` | string | `quadric` or `cotan` |
//! | `preset` | string | the preset the options started from |
//! | `options` | object | every estimator option ([`RecordedOptions`]) and the weld tolerance |
//! | `welded_vertices` | integer | vertices of the welded group the estimate ran on |
//! | `principal` | `{attribute, accessor, components}` | with `--principal`: the VEC2 (k1, k2) attribute |
//! | `morph_targets` | `[{target, accessor}]` | with `--morph-targets`: per target, the delta attribute's accessor |

use crate::curvature::{Neighborhood, Normalize, Options};
use crate::gltf::pack::{Encoding, Pack};
use crate::gltf::Document;
use crate::{bail, Result};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

/// The key under a primitive's `extras` where the bake records what it did.
pub const RECORD_KEY: &str = "curvbake";

/// The `extras.curvbake` record of one baked primitive (schema in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BakeRecord {
    pub generator: String,
    pub quantity: String,
    pub sign: String,
    pub attribute: String,
    pub pack: String,
    pub accessor: usize,
    pub range: Range,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoding: Option<ColorEncoding>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replaced: Option<Replaced>,
    pub normalization: Normalization,
    pub method: String,
    pub preset: String,
    pub options: RecordedOptions,
    pub welded_vertices: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub principal: Option<PrincipalRecord>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub morph_targets: Option<Vec<MorphRecord>>,
}

/// Range of the baked values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

/// Colour packing: how to decode the stored channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColorEncoding {
    /// `r`, `g`, `b` or `a`.
    pub channel: String,
    pub decode: String,
    pub scale: f64,
    pub offset: f64,
}

/// Colour packing: the COLOR_0 curvbake replaced (restored when a re-bake packs elsewhere).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Replaced {
    /// The user's COLOR_0 accessor, or `None` when curvbake created COLOR_0.
    #[serde(rename = "COLOR_0")]
    pub color_0: Option<usize>,
}

/// How the values were scaled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// [`Normalize`]'s spelling: `none`, `bbox` or `length=L`.
    pub mode: String,
    /// What raw 1/mesh-unit values were multiplied by.
    pub factor: f64,
    pub units: String,
}

/// The estimator options as recorded (`extras.curvbake.options`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordedOptions {
    pub method: RecordedMethod,
    pub degree: u8,
    pub neighborhood: RecordedNeighborhood,
    pub gaussian_weights: bool,
    pub refit: bool,
    pub smoothing: RecordedSmoothing,
    pub clamp_percentile: Option<f64>,
    pub offset: bool,
    pub weld_tolerance: f64,
}

/// `quadric` or `cotan`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedMethod {
    Quadric,
    Cotan,
}

/// `{"rings": k}`, `{"radius": r}` or `{"radius_edges": x}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedNeighborhood {
    Rings(u32),
    Radius(f64),
    RadiusEdges(f64),
}

/// Field smoothing as recorded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordedSmoothing {
    pub iterations: u32,
    pub step: f64,
    pub robust: bool,
}

/// The principal-curvature attribute (`--principal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrincipalRecord {
    pub attribute: String,
    pub accessor: usize,
    /// `["k1", "k2"]`.
    pub components: Vec<String>,
}

/// One morph target's curvature delta.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MorphRecord {
    pub target: usize,
    pub accessor: usize,
}

impl RecordedOptions {
    /// The record of `o` (and the weld tolerance, which is a bake option).
    pub fn new(o: &Options, weld_tolerance: f64) -> RecordedOptions {
        RecordedOptions {
            method: match o.method {
                crate::curvature::Method::Quadric => RecordedMethod::Quadric,
                crate::curvature::Method::Cotan => RecordedMethod::Cotan,
            },
            degree: o.degree,
            neighborhood: match o.neighborhood {
                Neighborhood::Rings(k) => RecordedNeighborhood::Rings(k),
                Neighborhood::Radius(r) => RecordedNeighborhood::Radius(r),
                Neighborhood::RadiusEdges(x) => RecordedNeighborhood::RadiusEdges(x),
            },
            gaussian_weights: o.gaussian_weights,
            refit: o.refit,
            smoothing: RecordedSmoothing {
                iterations: o.smoothing.iterations,
                step: o.smoothing.step,
                robust: o.smoothing.robust,
            },
            clamp_percentile: o.clamp_percentile,
            offset: o.offset,
            weld_tolerance,
        }
    }
}

/// The estimator options as recorded in `extras.curvbake.options`, as JSON.
pub fn options_json(o: &Options, weld_tolerance: f64) -> Value {
    serde_json::to_value(RecordedOptions::new(o, weld_tolerance)).expect("finite options")
}

/// What a primitive's `extras.curvbake` holds.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordState {
    /// No record.
    Absent,
    /// A record that does not follow the schema (why); treated as absent.
    Invalid(String),
    Present(Box<BakeRecord>),
}

impl BakeRecord {
    /// The sign convention, as recorded.
    pub const SIGN: &'static str =
        "H = (k1 + k2) / 2, positive where convex w.r.t. the outward normal";

    /// Reads the record of primitive JSON `pj`.
    pub fn read(pj: &Value) -> RecordState {
        match pj.get("extras").and_then(|e| e.get(RECORD_KEY)) {
            None => RecordState::Absent,
            Some(v) => match BakeRecord::deserialize(v) {
                Ok(r) => RecordState::Present(Box::new(r)),
                Err(e) => RecordState::Invalid(e.to_string()),
            },
        }
    }

    /// The record of `pj` when present and valid.
    pub fn read_valid(pj: &Value) -> Option<BakeRecord> {
        match BakeRecord::read(pj) {
            RecordState::Present(r) => Some(*r),
            _ => None,
        }
    }

    /// The record as JSON (keys in schema order).
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).expect("a record holds only finite numbers")
    }

    /// Every accessor this record names (main, principal, morph deltas).
    pub fn accessors(&self) -> Vec<usize> {
        let mut out = vec![self.accessor];
        out.extend(self.principal.as_ref().map(|p| p.accessor));
        out.extend(self.morph_targets.iter().flatten().map(|m| m.accessor));
        out
    }

    /// `(morph target or None, attribute name, accessor)` of every attribute entry the
    /// record says curvbake wrote.
    fn entries(&self) -> Vec<(Option<usize>, String, usize)> {
        let mut out = vec![(None, self.attribute.clone(), self.accessor)];
        if let Some(p) = &self.principal {
            out.push((None, p.attribute.clone(), p.accessor));
        }
        for m in self.morph_targets.iter().flatten() {
            out.push((Some(m.target), self.attribute.clone(), m.accessor));
        }
        out
    }
}

/// What one primitive's record says (see [`build_record`]).
pub(super) struct RecordInputs<'a> {
    pub pack: Pack,
    pub options: &'a Options,
    pub preset: &'a str,
    pub weld_tolerance: f64,
    pub semantic: &'a str,
    pub accessor: usize,
    pub range: Range,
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

/// The record of one primitive; accessor indices of the principal and morph attributes are
/// read from the primitive `pj` as written.
pub(super) fn build_record(r: &RecordInputs, pj: &Value) -> BakeRecord {
    let index = |v: &Value| v.as_u64().expect("curvbake wrote this index") as usize;
    let n = r.options.normalize;
    BakeRecord {
        generator: concat!("curvbake ", env!("CARGO_PKG_VERSION")).into(),
        quantity: "mean_curvature".into(),
        sign: BakeRecord::SIGN.into(),
        attribute: r.semantic.into(),
        pack: r.pack.to_string(),
        accessor: r.accessor,
        range: r.range,
        encoding: r.encoding.map(|e| ColorEncoding {
            channel: r.pack.to_string().trim_start_matches("color:").into(),
            decode: "H = stored * scale + offset".into(),
            scale: e.scale,
            offset: e.offset,
        }),
        replaced: r.encoding.map(|_| Replaced {
            color_0: r.color_original,
        }),
        normalization: Normalization {
            mode: n.to_string(),
            factor: r.factor,
            units: if matches!(n, Normalize::None) {
                "1/mesh units"
            } else {
                "scale-free (1/mesh units times factor)"
            }
            .into(),
        },
        method: r.options.method.to_string(),
        preset: r.preset.into(),
        options: RecordedOptions::new(r.options, r.weld_tolerance),
        welded_vertices: r.welded_vertices,
        principal: r.principal.map(|name| PrincipalRecord {
            attribute: name.into(),
            accessor: index(&pj["attributes"][name]),
            components: vec!["k1".into(), "k2".into()],
        }),
        morph_targets: r.has_morphs.then(|| {
            r.morph_targets
                .iter()
                .map(|&t| MorphRecord {
                    target: t,
                    accessor: index(&pj["targets"][t][r.semantic]),
                })
                .collect()
        }),
    }
}

/// Accessors a previous curvbake bake recorded for this primitive.
pub(super) fn recorded_accessors(pj: &Value) -> Vec<usize> {
    BakeRecord::read_valid(pj).map_or_else(Vec::new, |r| r.accessors())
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
    old: &BakeRecord,
    now: &[(Option<usize>, String)],
) -> Result<()> {
    let restore = old.replaced.and_then(|r| r.color_0);
    let pj = &mut doc.json["meshes"][mesh]["primitives"][prim];
    for (target, n, a) in old.entries() {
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
        if obj.get(&n).and_then(Value::as_u64) != Some(a as u64) {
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
pub(super) fn set_record(
    doc: &mut Document,
    mesh: usize,
    prim: usize,
    rec: &BakeRecord,
) -> Result<bool> {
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
            e.insert(RECORD_KEY.into(), rec.to_json());
            Ok(true)
        }
        None => Ok(false),
    }
}
