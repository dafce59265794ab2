//! The bake record: what a bake leaves in `primitive.extras.curvbake`, as one typed schema
//! ([`BakeRecord`]) that the bake writes, the re-bake reads back, and `inspect` shows; plus
//! the re-bake bookkeeping built on it (which slots are curvbake's to overwrite, which stale
//! entries to remove). README "Output format" shows an example.
//!
//! **Reading a record.** Tools that rewrite a glTF (glTF-Transform, gltfpack, exporters)
//! renumber, reorder, deduplicate and prune accessors but keep extras, so a recorded accessor
//! index proves nothing. [`BakeRecord::check`] finds the bake by its attribute *name*
//! (`attributes[attribute]`, `attributes[principal.attribute]`, `targets[t][attribute]`) and
//! verifies it against the data: a float, non-normalized, non-sparse accessor of the pack's
//! type with POSITION's count whose decoded values span exactly the recorded `range` (in the
//! packed channel, through `encoding` for colour). A record that fails is *stale*: `inspect`
//! lists it apart, the bake notes it, ignores it and writes a fresh record.
//!
//! **Overwriting.** A re-bake overwrites an accessor in place only when the record verifies
//! and `reusable` proves the slot is curvbake's alone: a tight float block in buffer 0, and
//! no reference anywhere (other attributes, indices, morph targets, skins, animation
//! samplers, extensions such as `EXT_mesh_gpu_instancing`) except this same entry of the
//! primitives baked with it. Otherwise it appends a fresh accessor. Accessors of an earlier
//! bake that nothing uses afterwards are removed (`gltf::prune`), so re-bakes leave nothing
//! unreferenced; a COLOR_0 curvbake replaced is restored only if the recorded original is
//! still an unreferenced colour accessor of the right count.
//!
//! Schema (keys in this order; optional ones only where they apply; every number finite):
//!
//! | key | type | meaning |
//! | --- | --- | --- |
//! | `generator` | string | `curvbake <version>` |
//! | `quantity` | string | `mean_curvature` |
//! | `sign` | string | the sign convention in words |
//! | `attribute` | string | the attribute written: `_CURVATURE`, `TEXCOORD_n`, `COLOR_0`, `COLOR_1` or `_CURVATURE_SF` |
//! | `pack` | string | `custom`, `texcoord:N`, `color:r\|g\|b\|a`, `color1` or `portable` |
//! | `accessor` | integer | the accessor `attribute` pointed at when written (informational: readers find the data by `attribute`) |
//! | `range` | `{min, max}` | range of the baked values H (before any colour encoding) |
//! | `encoding` | `{channel, decode, scale, offset}` | colour packing: `H = stored * scale + offset` |
//! | `replaced` | `{COLOR_0: integer or null}` | colour packing: the user's COLOR_0 accessor before curvbake (null: curvbake created COLOR_0) |
//! | `code` | `{code, decode, value}` | `color1`: the fixed COLOR_1 code (decoding never needs it) |
//! | `companion` | `{attribute, accessor, code}` | `portable`: the COLOR_1 written beside `_CURVATURE_SF` |
//! | `normalization` | `{mode, factor, units}` | `none`/`bbox`/`length=L`; raw values (1/`space` units) were multiplied by `factor` |
//! | `space` | `{mode, scale, instances, reason?}` | `world`: positions were multiplied by `scale` (the instances' uniform world scale) before estimating; `mesh`: not (why, when world was asked for) |
//! | `method` | string | `quadric`, `cotan` or `scale` |
//! | `preset` | string | the preset the options started from |
//! | `options` | object | every estimator option ([`RecordedOptions`]) and the weld tolerance |
//! | `scale` | `{length, diagonal_fraction, units}` | the `scale` method (`--scale`): its length scale in the baked units and as a fraction of the welded group's bounding-box diagonal |
//! | `welded_vertices` | integer | vertices of the welded group the estimate ran on |
//! | `principal` | `{attribute, accessor, components}` | with `--principal`: the VEC2 (k1, k2) attribute |
//! | `morph_targets` | `[{target, accessor}]` | with `--morph-targets`: per target, the delta attribute's accessor |
//! | `auto` | object ([`AutoRecord`]) | with `--preset auto`: the noise it measured and what it chose |
//! | `warnings` | `[string]` | where the estimate is known to be unreliable (cotan on an irregular triangulation) |

use crate::curvature::auto::AutoChoice;
use crate::curvature::{Neighborhood, Normalize, Options};
use crate::gltf::accessor::{self, FLOAT};
use crate::gltf::pack::{Encoding, Pack};
use crate::gltf::refs::AccessorRef;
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub code: Option<FixedCode>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub companion: Option<CompanionRecord>,
    pub normalization: Normalization,
    /// Absent in records written before `--space` existed (then: mesh units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space: Option<SpaceRecord>,
    pub method: String,
    pub preset: String,
    pub options: RecordedOptions,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ScaleRecord>,
    pub welded_vertices: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub principal: Option<PrincipalRecord>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub morph_targets: Option<Vec<MorphRecord>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto: Option<AutoRecord>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// What `--preset auto` measured and chose for the welded group (`extras.curvbake.auto`,
/// and each primitive's `auto` in `--report`). See `curvature::auto`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutoRecord {
    /// Measured normal noise in local mean edge lengths (median over `noise_samples`).
    pub noise: f64,
    pub noise_p90: f64,
    pub noise_samples: usize,
    /// Predicted relative H noise of a quartic fit; `clean` when at most 0.002 or when
    /// `noise` is at most 0.001.
    pub quartic_noise: f64,
    pub clean: bool,
    /// Share of the noise samples too coarse to measure noise at (mean edge x largest
    /// |principal curvature| above 0.35); above 0.75 the mesh is `coarse` and gets degree 2
    /// on the 2-ring without smoothing.
    #[serde(default)]
    pub coarse_share: f64,
    #[serde(default)]
    pub coarse: bool,
    /// Relative bias of a quadratic fit on the samples; a clean mesh gets degree 4 only where
    /// `quartic_noise` is at most this (a 1M-vertex f32 mesh gets degree 2).
    #[serde(default)]
    pub quadratic_bias: f64,
    /// Median longest / shortest incident edge (anisotropic above 6).
    pub anisotropy: f64,
    /// Chosen fit degree, neighbourhood (`rings` or tangent-plane `radius_edges` in local
    /// mean edges) and smoothing steps (step 0.5).
    pub degree: u8,
    pub neighborhood: Option<RecordedNeighborhood>,
    pub smoothing: u32,
    /// Noisy anisotropic meshes: roughness of the quartic's field (`rms(h - S^2 h) / median
    /// |h|`); above 0.7 auto fitted degree 2 instead. 0 where not measured.
    #[serde(default)]
    pub roughness: f64,
    /// Aspects fixed by flags (`neighborhood`, `degree`, `smoothing`) instead of chosen.
    pub overridden: Vec<String>,
}

impl AutoRecord {
    pub fn new(c: &AutoChoice) -> AutoRecord {
        AutoRecord {
            noise: c.noise,
            noise_p90: c.noise_p90,
            noise_samples: c.noise_samples,
            quartic_noise: c.quartic_noise,
            clean: c.clean,
            coarse_share: c.coarse_share,
            coarse: c.coarse,
            quadratic_bias: c.quadratic_bias,
            anisotropy: c.anisotropy,
            degree: c.degree,
            neighborhood: c.neighborhood.map(RecordedNeighborhood::new),
            smoothing: c.smoothing,
            roughness: c.roughness,
            overridden: c.overridden.iter().map(|s| s.to_string()).collect(),
        }
    }
}

impl RecordedNeighborhood {
    pub fn new(n: Neighborhood) -> RecordedNeighborhood {
        match n {
            Neighborhood::Rings(k) => RecordedNeighborhood::Rings(k),
            Neighborhood::Radius(r) => RecordedNeighborhood::Radius(r),
            Neighborhood::RadiusEdges(x) => RecordedNeighborhood::RadiusEdges(x),
            Neighborhood::RadiusDiagonal(x) => RecordedNeighborhood::RadiusDiagonal(x),
        }
    }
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

/// The fixed, scale-free COLOR_1 code of `color1`/`portable` (see [`crate::gltf::pack`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixedCode {
    pub code: String,
    pub decode: String,
    pub value: String,
}

impl FixedCode {
    /// The code as documented in README "Output format".
    pub fn color1() -> FixedCode {
        FixedCode {
            code: "q = round(65535 * (0.5 + 0.5 * asinh(k) / asinh(1e4))), r = (q >> 8) / 255, g = (q & 255) / 255, b = 0".into(),
            decode: "k = sinh((2 * (round(255 r) * 256 + round(255 g)) / 65535 - 1) * asinh(1e4))".into(),
            value: "k = H * normalization.factor (scale-free)".into(),
        }
    }
}

/// `portable`: the second attribute it writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompanionRecord {
    pub attribute: String,
    pub accessor: usize,
    pub code: FixedCode,
}

/// The units the values were baked in (see [`super::space`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpaceRecord {
    /// `world` or `mesh`.
    pub mode: String,
    /// Mesh units -> bake units (1 in mesh space).
    pub scale: f64,
    /// Instances (nodes, GPU instances, skin joints) considered.
    pub instances: usize,
    /// Why mesh units were used when world was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The length scale of the `scale` method (`--scale`), so an LOD can be baked at the same one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleRecord {
    /// In `units` (the units of `space`).
    pub length: f64,
    /// `length` over the welded group's bounding-box diagonal.
    pub diagonal_fraction: f64,
    pub units: String,
}

impl ScaleRecord {
    /// The record of `o`'s scale on the welded `mesh` (None unless `o` is the scale method).
    pub fn new(o: &Options, mesh: &crate::mesh::TriMesh, space: &str) -> Option<ScaleRecord> {
        let diagonal = mesh.bbox_diagonal();
        let edge = match o.neighborhood {
            Neighborhood::RadiusEdges(_) => crate::mesh::shapes::mean_edge_length(mesh),
            _ => 0.0,
        };
        let length = o.scale_length(edge, diagonal)?;
        let diagonal_fraction = match o.neighborhood {
            Neighborhood::RadiusDiagonal(x) => x, // as asked, not rounded through the length
            _ if diagonal > 0.0 => length / diagonal,
            _ => 0.0,
        };
        Some(ScaleRecord {
            length,
            diagonal_fraction,
            units: space.trim_start_matches("1/").to_string(),
        })
    }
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

/// `quadric`, `cotan` or `scale`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedMethod {
    Quadric,
    Cotan,
    Scale,
}

/// `{"rings": k}`, `{"radius": r}`, `{"radius_edges": x}` or `{"radius_diagonal": x}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordedNeighborhood {
    Rings(u32),
    Radius(f64),
    RadiusEdges(f64),
    RadiusDiagonal(f64),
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
                crate::curvature::Method::Scale => RecordedMethod::Scale,
            },
            degree: o.degree,
            neighborhood: RecordedNeighborhood::new(o.neighborhood),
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
}

/// One attribute entry a record names, found through its name (never through the recorded
/// index alone) and verified against the data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordEntry {
    /// `None`: `attributes`; `Some(t)`: `targets[t]`.
    pub target: Option<usize>,
    pub name: String,
    pub accessor: usize,
    /// Float components per element (1 SCALAR, 2 VEC2, 3/4 colour).
    pub components: usize,
}

/// A primitive's record checked against its data.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordStatus {
    /// No record.
    Absent,
    /// A record that no longer describes the data (why): ignored, and reported.
    Stale(String),
    /// The record and the entries of it that the data confirms (the main attribute first).
    Verified(Box<BakeRecord>, Vec<RecordEntry>),
}

impl BakeRecord {
    /// Checks primitive `pj`'s record against the document's data. The bake is identified by
    /// its attribute name: `attributes[record.attribute]` must be a float accessor of the pack
    /// mode's type with POSITION's count, whose values (decoded, in the packed channel) span
    /// exactly the recorded range; the principal and morph-delta entries are found by name too
    /// and kept when their type and count match. The recorded accessor indices are never used:
    /// tools that rewrite a glTF renumber accessors. Cost: one decode per entry.
    pub fn check(doc: &Document, pj: &Value) -> RecordStatus {
        BakeRecord::check_cached(doc, pj, &mut DecodeCache::new())
    }

    /// [`BakeRecord::check`] reusing the decodes of earlier checks (`cache`).
    pub fn check_cached(doc: &Document, pj: &Value, cache: &mut DecodeCache) -> RecordStatus {
        let rec = match BakeRecord::read(pj) {
            RecordState::Absent => return RecordStatus::Absent,
            RecordState::Invalid(why) => {
                return RecordStatus::Stale(format!("not a curvbake record ({why})"))
            }
            RecordState::Present(r) => *r,
        };
        match rec.verify(doc, pj, cache) {
            Ok(entries) => RecordStatus::Verified(Box::new(rec), entries),
            Err(why) => RecordStatus::Stale(why),
        }
    }

    fn verify(
        &self,
        doc: &Document,
        pj: &Value,
        cache: &mut DecodeCache,
    ) -> Result<Vec<RecordEntry>, String> {
        let pack: Pack = self
            .pack
            .parse()
            .map_err(|_| format!("unknown pack '{}'", self.pack))?;
        if pack.semantic(&self.attribute) != self.attribute
            || (pack == Pack::Custom
                && crate::gltf::pack::check_custom_name(&self.attribute).is_err())
        {
            return Err(format!(
                "pack {} cannot write {}",
                self.pack, self.attribute
            ));
        }
        let n = attribute_index(pj, None, "POSITION")
            .and_then(|a| accessor::layout(doc, a).ok())
            .map(|l| l.count)
            .ok_or("POSITION is missing or unreadable")?;
        let main = attribute_index(pj, None, &self.attribute)
            .ok_or_else(|| format!("{} is missing", self.attribute))?;
        // What the packed channel must span, as stored (f32).
        let f = |x: f64| f64::from(x as f32);
        let (comps, channel, expect) = match pack {
            Pack::Custom | Pack::Portable => (&[1][..], 0, (f(self.range.min), f(self.range.max))),
            Pack::TexCoord(_) => (&[2][..], 0, (f(self.range.min), f(self.range.max))),
            Pack::Color(c) => {
                let e = self
                    .encoding
                    .as_ref()
                    .ok_or("a colour record without its encoding")?;
                let enc = |h: f64| f(((h - e.offset) / e.scale).clamp(0.0, 1.0));
                (&[3, 4][..], c, (enc(self.range.min), enc(self.range.max)))
            }
            // The code is monotonic in the value, so its high byte (red) spans the codes of
            // the range's ends.
            Pack::Color1 => {
                let high =
                    |k: f64| f64::from((crate::gltf::pack::sf_encode(k) >> 8) as f32 / 255.0);
                (&[3][..], 0, (high(self.range.min), high(self.range.max)))
            }
        };
        let (components, lo, hi) = float_data(doc, cache, (main, n), comps, channel)
            .map_err(|why| format!("{} (accessor {main}) {why}", self.attribute))?;
        if (lo, hi) != expect {
            return Err(format!(
                "{} (accessor {main}) holds [{lo}, {hi}] where the record says [{}, {}]",
                self.attribute, expect.0, expect.1
            ));
        }
        let mut out = vec![RecordEntry {
            target: None,
            name: self.attribute.clone(),
            accessor: main,
            components,
        }];
        let mut extra = |target: Option<usize>, name: &str, comps: &[usize]| {
            if let Some(a) = attribute_index(pj, target, name) {
                if let Ok((components, _, _)) = float_data(doc, cache, (a, n), comps, 0) {
                    out.push(RecordEntry {
                        target,
                        name: name.to_string(),
                        accessor: a,
                        components,
                    });
                }
            }
        };
        // The principal attribute is always `<custom name>_PRINCIPAL`: never a standard one.
        if let Some(p) = self.principal.as_ref().filter(|p| {
            p.attribute.ends_with("_PRINCIPAL")
                && crate::gltf::pack::check_custom_name(&p.attribute).is_ok()
        }) {
            extra(None, &p.attribute, &[2]);
        }
        // `portable`'s COLOR_1 beside the float values.
        if let Some(c) = self
            .companion
            .as_ref()
            .filter(|c| Some(c.attribute.as_str()) == pack.companion())
        {
            extra(None, &c.attribute, &[3]);
        }
        for m in self.morph_targets.iter().flatten() {
            extra(Some(m.target), &self.attribute, &comps[..1]);
        }
        Ok(out)
    }
}

/// `attributes[name]` (or `targets[t][name]`) of primitive `pj` as an index.
fn attribute_index(pj: &Value, target: Option<usize>, name: &str) -> Option<usize> {
    let obj = match target {
        None => pj.get("attributes"),
        Some(t) => pj.get("targets").and_then(|ts| ts.get(t)),
    };
    obj?.get(name)?.as_u64().map(|a| a as usize)
}

/// Per accessor: (components, (min, max) of each component) once decoded, or why it is not
/// a float accessor curvbake could have written. Primitives sharing an accessor decode it once.
pub type DecodeCache = std::collections::HashMap<usize, Result<(usize, Vec<(f64, f64)>), String>>;

/// Checks accessor `a` is what curvbake writes (float, not normalized, not sparse, `n`
/// elements of one of `comps` components) and returns (components, min, max of `channel`).
/// The layout is checked before anything is decoded, so the decode is bounded by `n`.
fn float_data(
    doc: &Document,
    cache: &mut DecodeCache,
    (a, n): (usize, usize),
    comps: &[usize],
    channel: usize,
) -> Result<(usize, f64, f64), String> {
    let j = doc.array("accessors").get(a).ok_or("does not exist")?;
    if j.get("sparse").is_some() {
        return Err("is sparse".into());
    }
    let l = accessor::layout(doc, a).map_err(|e| format!("cannot be read: {e}"))?;
    if l.component_type != FLOAT || l.normalized {
        return Err(format!(
            "is {}{}, not float",
            accessor::component_name(l.component_type),
            if l.normalized { " normalized" } else { "" }
        ));
    }
    if !comps.contains(&l.components) || l.count != n {
        let kinds: Vec<&str> = comps
            .iter()
            .map(|&c| ["", "SCALAR", "VEC2", "VEC3", "VEC4"][c.min(4)])
            .collect();
        return Err(format!(
            "is {} x {}, not {} x {n} (POSITION's count)",
            l.kind,
            l.count,
            kinds.join(" or ")
        ));
    }
    let ranges = cache
        .entry(a)
        .or_insert_with(|| {
            let d = accessor::decode(doc, a).map_err(|e| format!("cannot be decoded: {e}"))?;
            let c = d.layout.components;
            let mut r = vec![(f64::INFINITY, f64::NEG_INFINITY); c];
            for e in d.values.chunks_exact(c) {
                for (k, &v) in e.iter().enumerate() {
                    r[k] = (r[k].0.min(v), r[k].1.max(v));
                }
            }
            Ok((c, r))
        })
        .clone()?;
    let (lo, hi) = ranges
        .1
        .get(channel)
        .copied()
        .ok_or("has no such channel")?;
    Ok((ranges.0, lo, hi))
}

/// True when curvbake may overwrite `entry`'s accessor in place: its bufferView is the tight,
/// unstrided float block in buffer 0 that curvbake writes, and every reference to it in the
/// document (`refs`, from [`crate::gltf::refs::accessor_refs`] before the bake) is this same
/// entry in one of `owners` (the primitives baked together with this one, sharing its
/// POSITION). Anything else (another attribute, indices, a morph target, a skin, an
/// animation, an extension) means the accessor is not curvbake's alone: a fresh one is written.
pub(super) fn reusable(
    doc: &Document,
    refs: &[Vec<AccessorRef>],
    entry: &RecordEntry,
    owners: &[(usize, usize)],
) -> bool {
    let Some(acc) = doc.array("accessors").get(entry.accessor) else {
        return false;
    };
    let count = acc.get("count").and_then(Value::as_u64).unwrap_or(0);
    let view = acc
        .get("bufferView")
        .and_then(Value::as_u64)
        .and_then(|v| doc.array("bufferViews").get(v as usize));
    let tight = view.is_some_and(|v| {
        let elem = entry.components as u64 * 4;
        v.get("buffer").and_then(Value::as_u64) == Some(0)
            && v.get("byteStride").is_none_or(|s| s.as_u64() == Some(elem))
            && v.get("byteLength").and_then(Value::as_u64) == Some(count * elem)
            && acc.get("byteOffset").is_none_or(|o| o.as_u64() == Some(0))
    });
    let mine = |r: &AccessorRef| match r {
        AccessorRef::Attribute {
            mesh,
            prim,
            target,
            name,
        } => *target == entry.target && *name == entry.name && owners.contains(&(*mesh, *prim)),
        AccessorRef::Other(_) => false,
    };
    tight && refs.get(entry.accessor).is_some_and(|r| r.iter().all(mine))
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
    /// The units the group was baked in.
    pub space: &'a super::Space,
    pub welded_vertices: usize,
    /// The principal attribute's name when written.
    pub principal: Option<&'a str>,
    /// Targets that received a delta, and whether morph deltas were asked for at all.
    pub morph_targets: &'a [usize],
    pub has_morphs: bool,
    pub auto: Option<&'a AutoChoice>,
    pub scale: Option<&'a ScaleRecord>,
    pub warnings: &'a [String],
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
        code: (r.pack == Pack::Color1).then(FixedCode::color1),
        companion: r.pack.companion().map(|c| CompanionRecord {
            attribute: c.into(),
            accessor: index(&pj["attributes"][c]),
            code: FixedCode::color1(),
        }),
        normalization: Normalization {
            mode: n.to_string(),
            factor: r.factor,
            units: if matches!(n, Normalize::None) {
                r.space.units().to_string()
            } else {
                format!("scale-free ({} times factor)", r.space.units())
            },
        },
        space: Some(r.space.to_record()),
        method: r.options.method.to_string(),
        preset: r.preset.into(),
        options: RecordedOptions::new(r.options, r.weld_tolerance),
        scale: r.scale.cloned(),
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
        auto: r.auto.map(AutoRecord::new),
        warnings: r.warnings.to_vec(),
    }
}

/// Refuses to replace an attribute that holds the user's data (TEXCOORD_N, COLOR_1, or a
/// COLOR_0 channel unless `replace_colors`: `--replace-vertex-colors`); a custom attribute of
/// the same name from another tool is replaced (it is what was asked for).
pub(super) fn check_slot_free(
    pj: &Value,
    semantic: &str,
    previous: Option<usize>,
    pack: Pack,
    replace_colors: bool,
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
    if !exists || previous.is_some() {
        return Ok(());
    }
    if let Pack::Color(_) = pack {
        if replace_colors {
            return Ok(());
        }
        bail!("has its own vertex colours (COLOR_0); --pack {pack} would overwrite a channel of them and tint the asset: \
               use --pack color1 (COLOR_1, which viewers do not multiply into the base colour) or pass --replace-vertex-colors");
    }
    if semantic == "COLOR_1" {
        bail!("COLOR_1 already holds data that curvbake did not write; --pack {pack} needs COLOR_1 (use custom or texcoord:N)");
    }
    if let Pack::TexCoord(_) = pack {
        bail!("{semantic} already holds data that curvbake did not write; choose another --pack texcoord:N");
    }
    // A custom attribute of the same name from another tool: replace it, it is what was asked.
    Ok(())
}

/// After a re-bake, removes attribute entries the previous bake wrote (`old`: its verified
/// entries) and this one did not rewrite (`now`: (target, name) pairs), so no stale curvature
/// is left behind: e.g. `_CURVATURE_PRINCIPAL` after a re-bake without --principal, or
/// `_CURVATURE` after a switch to texcoord packing. A COLOR_0 that curvbake replaced gets the
/// user's original back when that is still a colour accessor of the primitive's vertex count
/// that nothing references (else it is removed, as when curvbake created it). Entries that no longer point at the
/// verified accessor were changed by someone else and are left alone.
pub(super) fn remove_stale(
    doc: &mut Document,
    refs: &[Vec<AccessorRef>],
    (mesh, prim): (usize, usize),
    old: (&BakeRecord, &[RecordEntry]),
    now: &[(Option<usize>, String)],
) -> Result<()> {
    let (rec, entries) = old;
    let pj = &doc.json["meshes"][mesh]["primitives"][prim];
    let vertices = attribute_index(pj, None, "POSITION")
        .and_then(|a| accessor::layout(doc, a).ok())
        .map(|l| l.count);
    let restore = rec.replaced.and_then(|r| r.color_0).filter(|&c| {
        let colour = accessor::layout(doc, c)
            .is_ok_and(|l| (l.kind == "VEC3" || l.kind == "VEC4") && Some(l.count) == vertices);
        // the user's colour is referenced by nothing since curvbake replaced it
        colour && refs.get(c).is_some_and(Vec::is_empty)
    });
    let pj = &mut doc.json["meshes"][mesh]["primitives"][prim];
    for e in entries {
        if now.iter().any(|(t, m)| *t == e.target && *m == e.name) {
            continue;
        }
        let obj = match e.target {
            None => pj.get_mut("attributes"),
            Some(t) => pj.get_mut("targets").and_then(|ts| ts.get_mut(t)),
        };
        let Some(obj) = obj.and_then(Value::as_object_mut) else {
            continue;
        };
        if obj.get(&e.name).and_then(Value::as_u64) != Some(e.accessor as u64) {
            continue;
        }
        match (e.target, e.name.as_str(), restore) {
            (None, "COLOR_0", Some(orig)) => {
                obj.insert(e.name.clone(), json!(orig));
            }
            _ => {
                obj.shift_remove(&e.name);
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
