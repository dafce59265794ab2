//! The file-level calls the package makes, one library call each ([`curvbake::job`]): the
//! keyword options (the `curvbake bake` flags, `_` for `-`) become the library's typed
//! [`BakeSettings`], parsed by the library's own `FromStr`s so errors read as the CLI's.

use crate::run::Cancel;
use curvbake::curvature::flags::{self, CurvatureFlags};
use curvbake::curvature::{Neighborhood, Options, Preset};
use curvbake::gltf::pack::Pack;
use curvbake::job::batch::{self, BatchJob};
use curvbake::job::{self, BakeJob, BakeSettings, CalibrateJob, EffectsChoice, Profile, ShaderJob};
use curvbake::lighting::calibrate::CalibrateOptions;
use curvbake::memory::Limit;
use curvbake::obj::ObjNormals;
use curvbake::shading::effects::Effects;
use curvbake::{Context, Error, ErrorKind, Result};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The `bake` flags a call gave, as the CLI spells them (`None`/empty: the CLI's default).
#[derive(Debug, Clone, Default)]
pub struct Flags {
    pub preset: Option<String>,
    pub method: Option<String>,
    pub rings: Option<u32>,
    pub radius: Option<f64>,
    pub radius_edges: Option<f64>,
    pub degree: Option<u8>,
    pub smooth: Option<u32>,
    pub normalize: Option<String>,
    pub attribute: Option<String>,
    pub pack: Option<String>,
    pub replace_vertex_colors: bool,
    pub principal: bool,
    pub morph_targets: bool,
    pub weld_tolerance: Option<f64>,
    pub space: Option<String>,
    pub obj_normals: Option<String>,
    pub obj_crease_angle: Option<f64>,
    pub allow_external_uris: bool,
    pub overwrite_input: bool,
    pub effects: Option<String>,
    pub materials: Vec<String>,
    /// A profile file (`--profile`) or its JSON.
    pub profile: Option<Profile>,
    pub max_memory: Option<String>,
    /// `--scale LEN|Xd`.
    pub scale: Option<String>,
    /// `--scale-from FILE`.
    pub scale_from: Option<PathBuf>,
    /// `--same-scale` (`bake_many`).
    pub same_scale: bool,
    /// `--from FILE`.
    pub from: Option<PathBuf>,
}

/// `s` parsed by `T`'s `FromStr` for `flag`; a failure is a usage error whose line is the
/// CLI's for the same flag value (the flag named unless the library's message starts with it).
fn parse<T: FromStr<Err = Error>>(flag: &str, s: Option<&str>) -> Result<Option<T>> {
    let Some(s) = s else {
        return Ok(None);
    };
    s.parse::<T>().map(Some).map_err(|e| {
        let msg = e.to_string();
        Error::usage(if msg.starts_with(flag) {
            msg
        } else if msg.contains(&format!("'{s}'")) {
            format!("{flag}: {msg}")
        } else {
            format!("{flag} '{s}': {msg}")
        })
    })
}

/// The curvature aspects and preset the flags fix.
fn curvature_flags(f: &Flags) -> Result<(Preset, CurvatureFlags)> {
    let preset = parse::<Preset>("--preset", f.preset.as_deref())?.unwrap_or_default();
    let rings = f
        .rings
        .map(|k| {
            std::num::NonZeroU32::new(k).ok_or_else(|| {
                Error::usage(format!(
                    "--rings: neighbourhood rings must be an integer >= 1, got '{k}'"
                ))
            })
        })
        .transpose()?;
    let neighborhood = match (rings, f.radius, f.radius_edges) {
        (Some(k), _, _) => Some(Neighborhood::Rings(k)),
        (_, Some(r), _) => Some(Neighborhood::Radius(r)),
        (_, _, Some(x)) => Some(Neighborhood::RadiusEdges(x)),
        _ => None,
    };
    let c = CurvatureFlags {
        method: parse("--method", f.method.as_deref())?,
        neighborhood,
        degree: f.degree,
        smooth: f.smooth,
        normalize: parse("--normalize", f.normalize.as_deref())?,
        principal: f.principal,
        scale: parse("--scale", f.scale.as_deref())?,
    };
    Ok((preset, c))
}

/// The curvature options of `curvbake.curvature(...)`: preset, method, normalisation and
/// principal resolved as the bake resolves its flags (a custom-attribute bake).
pub fn curvature_options(f: &Flags) -> Result<Options> {
    let (preset, c) = curvature_flags(f)?;
    flags::resolve(preset, &c, &Pack::Custom)
}

/// `--effects`: `auto`, or a non-empty comma list.
fn effects_choice(list: &str) -> Result<EffectsChoice> {
    if list.trim() == "auto" {
        return Ok(EffectsChoice::Auto);
    }
    let e = Effects::from_list(list)
        .context("--effects")
        .map_err(|e| e.into_kind(ErrorKind::Usage))?;
    if e.is_empty() {
        return Err(Error::usage(format!("--effects '{list}' names no effect")));
    }
    Ok(EffectsChoice::Set(e))
}

/// The library's bake settings the flags stand for (the job checks them when it starts).
pub fn settings(f: &Flags) -> Result<BakeSettings> {
    let (preset, curvature) = curvature_flags(f)?;
    let d = BakeSettings::default();
    let obj_normals =
        match parse::<ObjNormals>("--obj-normals", f.obj_normals.as_deref())?.unwrap_or_default() {
            ObjNormals::Auto { crease_degrees } => ObjNormals::Auto {
                crease_degrees: f.obj_crease_angle.unwrap_or(crease_degrees),
            },
            ObjNormals::None => ObjNormals::None,
        };
    let max_memory = match &f.max_memory {
        Some(s) => Some(Limit {
            bytes: curvbake::memory::parse_size(s).map_err(|e| e.context("--max-memory"))?,
            source: "--max-memory".into(),
        }),
        None => None,
    };
    Ok(BakeSettings {
        preset,
        curvature,
        attribute: f.attribute.clone().unwrap_or(d.attribute),
        pack: parse("--pack", f.pack.as_deref())?.unwrap_or(d.pack),
        replace_vertex_colors: f.replace_vertex_colors,
        morph_targets: f.morph_targets,
        weld_tolerance: f.weld_tolerance.unwrap_or(d.weld_tolerance),
        space: parse("--space", f.space.as_deref())?.unwrap_or(d.space),
        obj_normals,
        allow_external_uris: f.allow_external_uris,
        overwrite_input: f.overwrite_input,
        effects: f.effects.as_deref().map(effects_choice).transpose()?,
        materials: f.materials.clone(),
        profile: f.profile.clone(),
        rig: d.rig,
        albedo: d.albedo,
        max_memory,
        family: job::Family {
            from: f.from.clone(),
            scale_from: f.scale_from.clone(),
            same_scale: f.same_scale,
        },
    })
}

/// A bake's report as the package returns it: the `--report` JSON's per-primitive content,
/// with `input`, `output` and the `baked`/`skipped` counts.
fn report_json(r: &curvbake::bake::Report, input: &Path, output: &Path) -> Value {
    let mut j = r.to_json();
    j["input"] = json!(input.display().to_string());
    j["output"] = json!(output.display().to_string());
    j["baked"] = json!(r.baked());
    j["skipped"] = json!(r.primitives.len() - r.baked());
    j
}

/// `curvbake bake INPUT -o OUTPUT [--report R]` ([`job::bake_file`]).
pub fn bake_file(input: &Path, output: &Path, report: Option<PathBuf>, f: &Flags) -> Result<Value> {
    if f.same_scale {
        return Err(Error::usage(
            "--same-scale is for several files: use bake_many (or scale_from= a baked file)",
        ));
    }
    let job = BakeJob {
        input: input.to_path_buf(),
        output: output.to_path_buf(),
        report,
        settings: settings(f)?,
    };
    let r = job::bake_file(&job, &mut |_, _| {})?;
    Ok(report_json(&r, input, output))
}

/// `curvbake bake INPUT... --out-dir DIR`: the summary's entries (with each failure's `kind`).
///
/// [`batch::run_batch_until`] bakes them: settings checked and inputs expanded first, the
/// outputs guarded, one memory limit for the batch, files in parallel; a file not yet started
/// when `cancel` is set is not baked.
pub fn bake_many(
    inputs: &[PathBuf],
    out_dir: &Path,
    f: &Flags,
    cancel: &Cancel,
) -> Result<Vec<Value>> {
    let job = BatchJob {
        inputs: inputs.to_vec(),
        out_dir: out_dir.to_path_buf(),
        settings: settings(f)?,
        shard: None,
        summary: None,
    };
    let summary = batch::run_batch_until(&job, &|_, _| {}, &|| cancel.requested())?;
    let json = summary.to_json();
    let mut entries = json["files"].as_array().cloned().unwrap_or_default();
    for (e, f) in entries.iter_mut().zip(&summary.files) {
        if let Err(err) = &f.result {
            e["kind"] = json!(err.kind().name());
        }
    }
    Ok(entries)
}

/// `curvbake inspect FILE`'s text.
pub fn inspect(path: &Path, allow_external_uris: bool) -> Result<String> {
    job::inspect_file(path, allow_external_uris)
}

/// `curvbake shader --lang LANG --effects LIST`'s snippet.
pub fn shader(lang: &str, effects: &str) -> Result<String> {
    let lang =
        curvbake::shading::Language::parse(lang).map_err(|e| e.into_kind(ErrorKind::Usage))?;
    let effects = Effects::from_list(effects)
        .context("--effects")
        .map_err(|e| e.into_kind(ErrorKind::Usage))?;
    job::shader_text(&ShaderJob::Snippet { lang, effects })
}

/// What `calibrate` takes besides the files (the CLI's flags).
#[derive(Debug, Clone, Default)]
pub struct CalibrateFlags {
    pub effects: Option<String>,
    pub materials: Vec<String>,
    pub radii: Vec<f64>,
    pub rays: Option<usize>,
    pub ao_distance: Option<f64>,
    pub albedo: Option<f64>,
    pub seed: Option<u64>,
    pub weld_tolerance: Option<f64>,
    pub allow_external_uris: bool,
}

/// `curvbake calibrate INPUT -o OUTPUT` ([`job::calibrate_file`]); returns the profile written.
pub fn calibrate(input: &Path, output: &Path, c: &CalibrateFlags) -> Result<Value> {
    let list = c
        .effects
        .as_deref()
        .unwrap_or("diffuse-gain,ambient-attenuation");
    let effects = Effects::from_list(list)
        .context("--effects")
        .map_err(|e| e.into_kind(ErrorKind::Usage))?;
    let d = CalibrateOptions::default();
    let rays = curvbake::lighting::RayOptions {
        rays: c.rays.unwrap_or(d.rays.rays),
        ao_distance: c.ao_distance.unwrap_or(d.rays.ao_distance),
        albedo: c.albedo.unwrap_or(d.rays.albedo),
        seed: c.seed.unwrap_or(d.rays.seed),
    };
    rays.validate().map_err(|e| e.into_kind(ErrorKind::Usage))?;
    let job = CalibrateJob {
        input: input.to_path_buf(),
        output: output.to_path_buf(),
        effects,
        materials: c.materials.clone(),
        options: CalibrateOptions {
            rays,
            radii: if c.radii.is_empty() {
                d.radii
            } else {
                c.radii.clone()
            },
            weld_tolerance: c.weld_tolerance.unwrap_or(d.weld_tolerance),
            rig: d.rig,
        },
        allow_external_uris: c.allow_external_uris,
        max_memory: None,
    };
    job::calibrate_file(&job)?;
    let text = curvbake::files::read_regular(output, 64 << 20)?;
    Ok(serde_json::from_slice(&text)?)
}
