//! The bake record: what a bake leaves in `primitive.extras.curvbake`, as one typed schema
//! ([`BakeRecord`]) that the bake writes, the re-bake reads back, and `inspect` shows; plus
//! the re-bake bookkeeping built on it (which slots are curvbake's to overwrite, which stale
//! entries to remove). `docs/output-format.md` shows an example. The schema types live here,
//! the verification against the data in `verify`, the re-bake bookkeeping in `rebake`.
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
//! | `neutral_color_0` | integer | `color1`/`portable` on a primitive without vertex colours: the white COLOR_0 accessor written so that COLOR_1 does not stand alone (glTF requires COLOR_0 before COLOR_1; white leaves the base colour as it is) |
//! | `normalization` | `{mode, factor, units}` | `none`/`bbox`/`length=L`; raw values (1/`space` units) were multiplied by `factor` |
//! | `space` | `{mode, scale, instances, reason?}` | `world`: positions were multiplied by `scale` (the instances' uniform world scale) before estimating; `mesh`: not (why, when world was asked for) |
//! | `method` | string | `quadric`, `cotan` or `scale` |
//! | `preset` | string | the preset the options started from |
//! | `options` | object | every estimator option ([`RecordedOptions`]) and the weld tolerance |
//! | `scale` | `{length, diagonal_fraction, units, auto?}` | the `scale` method (`--scale`): its length scale in the baked units and as a fraction of the welded group's bounding-box diagonal; `auto: true` where `--scale auto` chose it |
//! | `welded_vertices` | integer | vertices of the welded group the estimate ran on |
//! | `principal` | `{attribute, accessor, components}` | with `--principal`: the VEC2 (k1, k2) attribute |
//! | `morph_targets` | `[{target, accessor}]` | with `--morph-targets`: per target, the delta attribute's accessor |
//! | `auto` | object ([`AutoRecord`]) | with `--preset auto`: the noise it measured and what it chose |
//! | `warnings` | `[string]` | where the estimate is known to be unreliable (cotan on an irregular triangulation) |
//! | `from` | `{file, mesh, values, max_distance, max_distance_fraction}` | `--from`: the values are that file's mesh's, sampled at the closest surface point (`values`: `recorded`, read from its bake, or `baked`, baked now at this bake's settings); `method`, `preset`, `options`, `scale`, `normalization` and `auto` are the source's |
use crate::curvature::auto::AutoChoice;
use crate::curvature::{
    Degree, Estimator, Neighborhood, Normalize, Options, ScaleLength, ScaleUsed, Smoothing,
};
use crate::gltf::pack::{self, Encoding, Pack, ValueEncoding};
use crate::gltf::Document;
use crate::Result;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

mod rebake;
mod verify;

pub(in crate::bake) use rebake::{check_slot_free, remove_stale, reusable};
pub use verify::{DecodeCache, RecordEntry, RecordStatus};

/// The key under a primitive's `extras` where the bake records what it did.
pub const RECORD_KEY: &str = "curvbake";

/// The `extras.curvbake` record of one baked primitive (schema in the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BakeRecord {
    /// The tool that wrote the record: `curvbake <version>`.
    pub generator: String,
    /// The quantity baked: always `mean_curvature`.
    pub quantity: String,
    /// The sign convention in words ([`BakeRecord::SIGN`]).
    pub sign: String,
    /// The attribute written: `_CURVATURE` (or the `--attribute` name), `TEXCOORD_n`, `COLOR_0`,
    /// `COLOR_1` or `_CURVATURE_SF`.
    pub attribute: String,
    /// The pack mode as spelled by `--pack`: `custom`, `texcoord:N`, `color:r|g|b|a`, `color1` or
    /// `portable`.
    pub pack: String,
    /// The accessor `attribute` pointed at when written; informational, since readers find the data
    /// by `attribute`.
    pub accessor: usize,
    /// Exact min and max of the baked values H, before any colour encoding.
    pub range: Range,
    /// Colour packing only: how to decode the stored channel back into H.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub encoding: Option<ColorEncoding>,
    /// Colour packing only: the user's COLOR_0 before curvbake, restored when a re-bake packs
    /// elsewhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub replaced: Option<Replaced>,
    /// `color1` only: the fixed, scale-free COLOR_1 code (decoding never needs the record).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub code: Option<FixedCode>,
    /// `portable` only: the COLOR_1 written beside `_CURVATURE_SF`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub companion: Option<CompanionRecord>,
    /// `color1`/`portable` on a primitive without vertex colours: the white COLOR_0 accessor
    /// written so that COLOR_1 does not stand alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neutral_color_0: Option<usize>,
    /// How the raw values were scaled (`--normalize`).
    pub normalization: Normalization,
    /// Absent in records written before `--space` existed (then: mesh units).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub space: Option<SpaceRecord>,
    /// The estimator family that ran: `quadric`, `cotan` or `scale`.
    pub method: String,
    /// The preset the options started from (`auto`, `fast`, `balanced`, `accurate`, or
    /// `calibrated`).
    pub preset: String,
    /// Every estimator option in flat form, and the weld tolerance.
    pub options: RecordedOptions,
    /// With `--scale`: the length scale the values were estimated at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale: Option<ScaleRecord>,
    /// Vertex count of the welded group the estimate ran on.
    pub welded_vertices: usize,
    /// With `--principal`: the VEC2 (k1, k2) attribute.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub principal: Option<PrincipalRecord>,
    /// With `--morph-targets`: per target, the accessor of its curvature delta.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub morph_targets: Option<Vec<MorphRecord>>,
    /// With `--preset auto`: the noise it measured and what it chose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto: Option<AutoRecord>,
    /// Where the estimate is known to be unreliable (cotan on an irregular triangulation); empty
    /// otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// With `--from`: the file whose values these are.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<FromRecord>,
}

/// `--from`: the values are another file's baked curvature at the closest surface point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FromRecord {
    /// The source's file name (as given, without its folder).
    pub file: String,
    /// The source mesh whose surface was sampled.
    pub mesh: usize,
    /// `recorded` (read from the source's bake) or `baked` (the source had no bake record:
    /// baked now at this bake's settings, in memory).
    pub values: String,
    /// Largest distance from a vertex to the source surface, in the units of `space`.
    pub max_distance: f64,
    /// `max_distance` over the source mesh's bounding-box diagonal.
    pub max_distance_fraction: f64,
}

/// What `--preset auto` measured and chose for the welded group (`extras.curvbake.auto`,
/// and each primitive's `auto` in `--report`). See `curvature::auto`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutoRecord {
    /// Measured normal noise in local mean edge lengths (median over `noise_samples`).
    pub noise: f64,
    /// 90th percentile of the measured normal noise, in local mean edge lengths.
    pub noise_p90: f64,
    /// Vertices the noise was sampled at.
    pub noise_samples: usize,
    /// Predicted relative H noise of a quartic fit; `clean` when at most 0.002 or when
    /// `noise` is at most 0.001.
    pub quartic_noise: f64,
    /// Whether auto counted the mesh as clean (see `quartic_noise`).
    pub clean: bool,
    /// Share of the noise samples too coarse to measure noise at (mean edge x largest
    /// |principal curvature| above 0.35); above 0.75 the mesh is `coarse` and gets degree 2
    /// on the 2-ring without smoothing.
    #[serde(default)]
    pub coarse_share: f64,
    /// Whether the mesh counted as coarse (see `coarse_share`).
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
    pub degree: Degree,
    /// The neighbourhood used (see `degree`).
    pub neighborhood: Option<Neighborhood>,
    /// Chosen number of smoothing steps (step 0.5; 0 = none).
    pub smoothing: u32,
    /// Noisy anisotropic meshes: roughness of the quartic's field (`rms(h - S^2 h) / median
    /// |h|`); above `ANISOTROPIC_ROUGH` (0.55) auto fitted degree 2 instead. 0 where not measured.
    #[serde(default)]
    pub roughness: f64,
    /// Aspects fixed by flags (`neighborhood`, `degree`, `smoothing`) instead of chosen.
    pub overridden: Vec<String>,
}

impl AutoRecord {
    /// The record of auto's choice `c`.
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
            neighborhood: c.neighborhood,
            smoothing: c.smoothing,
            roughness: c.roughness,
            overridden: c.overridden.iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// Range of the baked values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Smallest baked value.
    pub min: f64,
    /// Largest baked value.
    pub max: f64,
}

/// Colour packing: how to decode the stored channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColorEncoding {
    /// `r`, `g`, `b` or `a`.
    pub channel: String,
    /// The decode rule in words: `H = stored * scale + offset`.
    pub decode: String,
    /// Decode scale: `2m`, with `m` the largest |H| of the welded group.
    pub scale: f64,
    /// Decode offset: `-m`, so H = 0 is stored as 0.5.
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
    /// The encode rule in words (normalised value k to the r, g, b channels).
    pub code: String,
    /// The decode rule in words (r, g back to k), usable without the record.
    pub decode: String,
    /// What the coded value k is: H times `normalization.factor` (scale-free).
    pub value: String,
}

impl FixedCode {
    /// The code's rules as [`crate::gltf::pack`] states them.
    pub fn color1() -> FixedCode {
        FixedCode {
            code: pack::FIXED_CODE_ENCODE.into(),
            decode: pack::FIXED_CODE_DECODE.into(),
            value: pack::FIXED_CODE_VALUE.into(),
        }
    }
}

/// `portable`: the second attribute it writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompanionRecord {
    /// The companion attribute's name (`COLOR_1`).
    pub attribute: String,
    /// The companion's accessor when written (informational, like [`BakeRecord::accessor`]).
    pub accessor: usize,
    /// The fixed code the companion holds.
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
    /// The units of `length`: those of `space` (`world` or `mesh`).
    pub units: String,
    /// `--scale auto`: the length was chosen from the data (absent for a given length).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub auto: bool,
}

impl ScaleRecord {
    /// The record of the scale `used` on the welded `mesh` (a diagonal fraction as `o` asked
    /// for it, not rounded through the length).
    pub fn new(
        used: &ScaleUsed,
        o: &Options,
        mesh: &crate::mesh::TriMesh,
        space: &str,
    ) -> ScaleRecord {
        let diagonal = mesh.bbox_diagonal();
        let length = used.length;
        let diagonal_fraction = match o.method {
            crate::curvature::Method::Scale(s) => match s.length {
                ScaleLength::Diagonal(x) => Some(x),
                _ => None,
            },
            _ => None,
        }
        .unwrap_or(if diagonal > 0.0 {
            length / diagonal
        } else {
            0.0
        });
        ScaleRecord {
            length,
            diagonal_fraction,
            units: space.trim_start_matches("1/").to_string(),
            auto: used.chosen.is_some(),
        }
    }
}

/// How the values were scaled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    /// [`Normalize`]'s spelling: `none`, `bbox` or `length=L`.
    pub mode: String,
    /// What raw 1/mesh-unit values were multiplied by.
    pub factor: f64,
    /// The units of the stored values in words: `1/world units`, `1/mesh units`, or scale-free.
    pub units: String,
}

/// The estimator options as recorded (`extras.curvbake.options`): the flat form of the
/// method ([`crate::curvature::MethodSummary`]: auto's overrides over the `fast` fit, cotan's
/// fallback fit), each value in its curvature type's serde form, and the weld tolerance.
/// Normalisation and principal output are recorded under `normalization` and `principal`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordedOptions {
    /// The estimator family (`quadric` or `cotan`).
    pub method: Estimator,
    /// Fit degree (2, 3 or 4); cotan's is its fallback fit's.
    pub degree: Degree,
    /// Fit neighbourhood (`rings`, `radius`, `radius_edges` or `radius_diagonal`).
    pub neighborhood: Neighborhood,
    /// Whether the fit used Gaussian distance weights.
    pub gaussian_weights: bool,
    /// Whether the fit was redone in the frame of the first fit's normal.
    pub refit: bool,
    /// Field smoothing after estimation (`iterations`, `step`, `robust`).
    pub smoothing: Smoothing,
    /// Clamp percentile p (values clamped to [p, 100 - p] percentiles); `None` = no clamping.
    pub clamp_percentile: Option<f64>,
    /// Whether the fit had a constant term (approximating rather than interpolating the vertex).
    pub offset: bool,
    /// Weld tolerance in mesh units (0 = positions must be bitwise equal).
    pub weld_tolerance: f64,
}

/// The principal-curvature attribute (`--principal`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrincipalRecord {
    /// The attribute's name (`<attribute>_PRINCIPAL`).
    pub attribute: String,
    /// Its accessor when written (informational: readers find it by name).
    pub accessor: usize,
    /// `["k1", "k2"]`.
    pub components: Vec<String>,
}

/// One morph target's curvature delta.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MorphRecord {
    /// The morph target's index in the primitive's `targets`.
    pub target: usize,
    /// The accessor of that target's curvature delta when written.
    pub accessor: usize,
}

impl RecordedOptions {
    /// The record of `o` (and the weld tolerance, which is a bake option).
    pub fn new(o: &Options, weld_tolerance: f64) -> RecordedOptions {
        let m = o.method.summary();
        RecordedOptions {
            method: m.estimator,
            degree: m.fit.degree,
            neighborhood: m.fit.neighborhood,
            gaussian_weights: m.fit.gaussian_weights,
            refit: m.fit.refit,
            smoothing: m.smoothing,
            clamp_percentile: o.clamp_percentile,
            offset: m.fit.offset,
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
    /// A record that follows the schema.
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

    /// Every accessor this record says curvbake wrote (the values, principal, companion,
    /// neutral COLOR_0 and morph deltas; not the user's replaced COLOR_0).
    pub fn accessors(&self) -> Vec<usize> {
        let mut out = vec![self.accessor];
        out.extend(self.principal.as_ref().map(|p| p.accessor));
        out.extend(self.companion.as_ref().map(|c| c.accessor));
        out.extend(self.neutral_color_0);
        out.extend(self.morph_targets.iter().flatten().map(|m| m.accessor));
        out
    }

    /// The record as JSON (keys in schema order).
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).expect("a record holds only finite numbers")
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
    /// `color1`/`portable`: the white COLOR_0 written beside COLOR_1, if any.
    pub neutral_color_0: Option<usize>,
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
    /// `--from`: the source mesh's record (whose settings the values have) and the source.
    pub from: Option<(&'a BakeRecord, &'a FromRecord)>,
}

/// The record of one primitive; accessor indices of the principal and morph attributes are
/// read from the primitive `pj` as written.
pub(super) fn build_record(r: &RecordInputs, pj: &Value) -> BakeRecord {
    let index = |v: &Value| v.as_u64().expect("curvbake wrote this index") as usize;
    let n = r.options.normalize;
    let layout = r.pack.layout();
    let mut rec = BakeRecord {
        generator: concat!("curvbake ", env!("CARGO_PKG_VERSION")).into(),
        quantity: "mean_curvature".into(),
        sign: BakeRecord::SIGN.into(),
        attribute: r.semantic.into(),
        pack: r.pack.to_string(),
        accessor: r.accessor,
        range: r.range,
        encoding: r.encoding.map(|e| ColorEncoding {
            channel: ["r", "g", "b", "a"][layout.channel].into(),
            decode: pack::COLOR_DECODE.into(),
            scale: e.scale,
            offset: e.offset,
        }),
        replaced: r.encoding.map(|_| Replaced {
            color_0: r.color_original,
        }),
        code: (layout.encoding == ValueEncoding::FixedCode).then(FixedCode::color1),
        companion: layout.companion.map(|c| CompanionRecord {
            attribute: c.into(),
            accessor: index(&pj["attributes"][c]),
            code: FixedCode::color1(),
        }),
        neutral_color_0: r.neutral_color_0,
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
        method: r.options.method.estimator().to_string(),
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
        from: None,
    };
    if let Some((source, from)) = r.from {
        // The values are the source's: so are the settings they were baked at.
        rec.method = source.method.clone();
        rec.preset = source.preset.clone();
        rec.options = source.options;
        rec.scale = source.scale.clone();
        rec.normalization = source.normalization.clone();
        rec.auto = source.auto.clone();
        rec.from = Some(from.clone());
    }
    rec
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
