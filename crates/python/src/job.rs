//! The file-level calls the package makes (bake one file, bake many, inspect, calibrate,
//! shader), in one place. The options are the `curvbake bake` flags, parsed with the
//! library's own parsers (`FromStr` of `Method`, `Normalize`, `Pack`, `SpaceMode`, ...) so
//! errors read as the CLI's. Until the library's whole-job API (`curvbake::job`) is on main
//! these compose the library's stages as `curvbake bake` does (load, memory checks, effects,
//! bake, atomic write); then they become calls to it.

use crate::run::Cancel;
use curvbake::bake::{self, BakeOptions, Report};
use curvbake::curvature::{Method, Neighborhood, Normalize, Preset};
use curvbake::gltf::materials;
use curvbake::gltf::pack::Pack;
use curvbake::gltf::write::{self, WriteOptions};
use curvbake::lighting::calibrate::{self, CalibrateOptions};
use curvbake::obj::ObjNormals;
use curvbake::shading::{effects::Effects, snippet, Language};
use curvbake::{Context, Error};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What kind of failure an error is (the package's exception classes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// The input file is invalid or unsupported.
    Input,
    /// The bake would need more memory than allowed.
    Resource,
    /// An option or argument is wrong.
    Usage,
    /// Reading or writing a file failed.
    Io,
}

/// An error with its kind; the message is the CLI's one line.
pub type Failure = (Kind, Error);
pub type JobResult<T> = std::result::Result<T, Failure>;

fn kind(k: Kind) -> impl FnOnce(Error) -> Failure {
    move |e| (k, e)
}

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
    pub max_memory: Option<String>,
    pub report: Option<PathBuf>,
}

/// The curvature options of `preset` with `method`, `normalize` and `principal` applied, as
/// the CLI's flags apply them (the arrays entry's options).
pub fn curvature_options(
    preset: &str,
    method: Option<&str>,
    normalize: Option<&str>,
    principal: bool,
) -> JobResult<curvbake::curvature::Options> {
    let flags = Flags {
        preset: Some(preset.into()),
        method: method.map(Into::into),
        normalize: normalize.map(Into::into),
        principal,
        ..Flags::default()
    };
    Ok(bake_options(&flags)?.curvature)
}

/// The bake options the flags stand for (preset first, then each given flag).
pub fn bake_options(f: &Flags) -> JobResult<BakeOptions> {
    let usage = kind(Kind::Usage);
    let name = f.preset.as_deref().unwrap_or("auto");
    let preset = Preset::parse(name).ok_or_else(|| {
        usage(Error::new(format!(
            "--preset must be auto, fast, balanced or accurate, got '{name}'"
        )))
    })?;
    let mut o = preset.options();
    if let Some(m) = &f.method {
        o.method = m.parse::<Method>().map_err(kind(Kind::Usage))?;
    }
    let hood = match (f.rings, f.radius, f.radius_edges) {
        (Some(k), _, _) => Some(Neighborhood::Rings(k)),
        (_, Some(r), _) => Some(Neighborhood::Radius(r)),
        (_, _, Some(x)) => Some(Neighborhood::RadiusEdges(x)),
        _ => None,
    };
    if let Some(d) = f.degree.filter(|d| !(2..=4).contains(d)) {
        return Err(kind(Kind::Usage)(Error::new(format!(
            "--degree must be 2 (quadric), 3 (cubic jet) or 4 (quartic jet), got {d}"
        ))));
    }
    match o.auto.as_mut() {
        Some(auto) => {
            auto.neighborhood = hood.or(auto.neighborhood);
            auto.degree = f.degree.or(auto.degree);
            auto.smoothing = f.smooth.or(auto.smoothing);
        }
        None => {
            o.neighborhood = hood.unwrap_or(o.neighborhood);
            o.degree = f.degree.unwrap_or(o.degree);
            o.smoothing.iterations = f.smooth.unwrap_or(o.smoothing.iterations);
        }
    }
    if let Some(auto) = o.auto {
        o.neighborhood = auto.neighborhood.unwrap_or(o.neighborhood);
        o.degree = auto.degree.unwrap_or(o.degree);
        o.smoothing.iterations = auto.smoothing.unwrap_or(o.smoothing.iterations);
    }
    if let Some(n) = &f.normalize {
        o.normalize = n.parse::<Normalize>().map_err(kind(Kind::Usage))?;
    }
    o.principal = f.principal;
    let pack = f
        .pack
        .as_deref()
        .unwrap_or("custom")
        .parse::<Pack>()
        .map_err(kind(Kind::Usage))?;
    if pack.scale_free() && f.normalize.is_none() {
        o.normalize = Normalize::BBox;
    }
    o.validate().map_err(kind(Kind::Usage))?;
    let weld_tolerance = f.weld_tolerance.unwrap_or(0.0);
    if !(weld_tolerance.is_finite() && weld_tolerance >= 0.0) {
        return Err((
            Kind::Usage,
            Error::new("--weld-tolerance must be finite and >= 0"),
        ));
    }
    Ok(BakeOptions {
        curvature: o,
        preset_name: preset.name().to_string(),
        attribute: f.attribute.clone().unwrap_or_else(|| "_CURVATURE".into()),
        pack,
        morph_targets: f.morph_targets,
        weld_tolerance,
        space: f
            .space
            .as_deref()
            .unwrap_or("world")
            .parse()
            .map_err(kind(Kind::Usage))?,
        replace_colors: f.replace_vertex_colors,
    })
}

fn obj_normals(f: &Flags) -> JobResult<ObjNormals> {
    let crease = f
        .obj_crease_angle
        .unwrap_or(curvbake::obj::DEFAULT_CREASE_DEGREES);
    if !(crease.is_finite() && (0.0..=180.0).contains(&crease)) {
        return Err((
            Kind::Usage,
            Error::new(format!(
                "--obj-crease-angle must be in [0, 180] degrees, got {crease}"
            )),
        ));
    }
    match f.obj_normals.as_deref().unwrap_or("auto") {
        "none" => Ok(ObjNormals::None),
        "auto" => Ok(ObjNormals::Auto {
            crease_degrees: crease,
        }),
        o => Err((
            Kind::Usage,
            Error::new(format!("--obj-normals must be auto or none, got '{o}'")),
        )),
    }
}

/// Writes `--effects` (a list; `auto` is calibrated, see `calibrate`) on the selected materials.
fn apply_effects(doc: &mut curvbake::gltf::Document, f: &Flags) -> curvbake::Result<Vec<usize>> {
    let mut changed = Vec::new();
    match &f.effects {
        Some(list) if list.trim() == "auto" => {
            return Err(Error::new(
                "effects='auto' (calibrated effects) is not available from Python yet: run calibrate() and pass its profile to the CLI",
            ))
        }
        Some(list) => {
            let e = Effects::from_list(list).context("--effects")?;
            if e.is_empty() {
                return Err(Error::new(format!("--effects '{list}' names no effect")));
            }
            for i in materials::select(&doc.json, &f.materials)? {
                materials::set_effects(&mut doc.json, i, &e)?;
                changed.push(i);
            }
        }
        None if !f.materials.is_empty() => {
            return Err(Error::new("--material needs --effects or --profile"))
        }
        None => {}
    }
    Ok(changed)
}

/// Bakes `input` into `output` (atomic write; nothing written on error) as `curvbake bake
/// INPUT -o OUTPUT` with the flags does; returns the report JSON (the `--report` content).
pub fn bake_file(input: &Path, output: &Path, f: &Flags) -> JobResult<Value> {
    let start = Instant::now();
    let opts = bake_options(f)?;
    write::Format::from_path(output).map_err(kind(Kind::Usage))?;
    let input_file = input.display().to_string();
    let limit = curvbake::memory::limit(f.max_memory.as_deref()).map_err(kind(Kind::Usage))?;
    if let Ok(m) = std::fs::metadata(input) {
        let obj = input
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
        curvbake::memory::check(
            curvbake::memory::load_need(m.len(), obj),
            &limit,
            "loading it",
        )
        .with_context(|| input_file.clone())
        .map_err(kind(Kind::Resource))?;
    }
    let normals = obj_normals(f)?;
    let mut doc = curvbake::load::load_input_with(input, f.allow_external_uris, normals)
        .map_err(kind(load_kind(input)))?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let need = curvbake::memory::bake_need(&doc, opts.curvature.principal, opts.morph_targets)
        .saturating_add(held as u64);
    curvbake::memory::check(need, &limit, "the bake")
        .with_context(|| input_file.clone())
        .map_err(kind(Kind::Resource))?;
    let changed = apply_effects(&mut doc, f)
        .with_context(|| input_file.clone())
        .map_err(kind(Kind::Usage))?;
    let mut report: Report = bake::bake(&mut doc, &opts, &mut |_, _| {})
        .with_context(|| input_file.clone())
        .map_err(kind(Kind::Input))?;
    let mut protected = vec![input.to_path_buf()];
    protected.extend(write::referenced_files(&doc));
    let wo = WriteOptions {
        overwrite_input: f.overwrite_input,
        protected,
    };
    let mut plan = write::prepare(&doc, output, &wo).map_err(kind(Kind::Io))?;
    report.notes.extend(plan.notes.clone());
    let mut j = report.to_json();
    j["input"] = json!(input_file);
    j["output"] = json!(output.display().to_string());
    j["materials_set"] = json!(changed);
    j["seconds_total"] = json!(start.elapsed().as_secs_f64());
    if let Some(rp) = &f.report {
        let mut text = serde_json::to_vec_pretty(&j).map_err(|e| (Kind::Io, e.into()))?;
        text.push(b'\n');
        plan.add_file(rp, "--report", text)
            .with_context(|| format!("--report {}", rp.display()))
            .map_err(kind(Kind::Io))?;
    }
    plan.commit().map_err(kind(Kind::Io))?;
    j["baked"] = json!(report.baked());
    j["skipped"] = json!(report.primitives.len() - report.baked());
    Ok(j)
}

/// A load failure is an input error, or an I/O one when the file is not there to read.
fn load_kind(input: &Path) -> Kind {
    if input.is_file() {
        Kind::Input
    } else {
        Kind::Io
    }
}

fn has_input_extension(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["gltf", "glb", "obj"].contains(&e.to_ascii_lowercase().as_str()))
}

/// Files and folders (their .gltf/.glb/.obj files, sorted) -> input files, each once.
pub fn expand_inputs(args: &[PathBuf]) -> JobResult<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = Vec::new();
    for a in args {
        let found: Vec<PathBuf> = if a.is_dir() {
            let rd = std::fs::read_dir(a).map_err(|e| {
                (
                    Kind::Io,
                    Error::new(format!("{}: cannot list: {e}", a.display())),
                )
            })?;
            let mut v: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && has_input_extension(p))
                .collect();
            v.sort();
            v
        } else if a.is_file() {
            vec![a.clone()]
        } else {
            return Err((
                Kind::Io,
                Error::new(format!("{}: no such file or folder", a.display())),
            ));
        };
        out.extend(
            found
                .into_iter()
                .filter(|p| !out.contains(p))
                .collect::<Vec<_>>(),
        );
    }
    Ok(out)
}

/// Output path of `input` in `out_dir`: `<stem>.gltf` for a .gltf input, `<stem>.glb` otherwise.
pub fn output_for(input: &Path, out_dir: &Path) -> PathBuf {
    let stem = input.file_stem().unwrap_or_default().to_string_lossy();
    let ext = match input.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("gltf") => "gltf",
        _ => "glb",
    };
    out_dir.join(format!("{stem}.{ext}"))
}

/// One file of a batch: the summary entry `curvbake bake --out-dir --summary` writes.
pub fn summary_entry(input: &Path, output: &Path, r: &JobResult<Value>, secs: f64) -> Value {
    let mut e = json!({
        "input": input.display().to_string(),
        "output": output.display().to_string(),
        "seconds": secs,
    });
    match r {
        Ok(rep) => {
            e["status"] = json!("ok");
            e["baked"] = rep["baked"].clone();
            e["skipped"] = rep["skipped"].clone();
            e["warnings"] = rep["warnings"].clone();
        }
        Err((k, err)) => {
            e["status"] = json!("failed");
            e["error"] = json!(err.to_string());
            e["kind"] = json!(format!("{k:?}").to_lowercase());
            e.as_object_mut().map(|o| o.shift_remove("output"));
        }
    }
    e
}

/// Bakes every input into `out_dir` in parallel (the current rayon pool), each file alone (a
/// failure is its entry, the others go on); files not started when `cancel` is set are left.
pub fn bake_many(
    inputs: &[PathBuf],
    out_dir: &Path,
    f: &Flags,
    cancel: &Cancel,
) -> JobResult<Vec<Value>> {
    use rayon::prelude::*;
    if f.report.is_some() {
        return Err((
            Kind::Usage,
            Error::new(
                "--report is per file; with --out-dir the --summary JSON has every file's result",
            ),
        ));
    }
    bake_options(f)?;
    let inputs = expand_inputs(inputs)?;
    std::fs::create_dir_all(out_dir).map_err(|e| {
        (
            Kind::Io,
            Error::new(format!("--out-dir {}: {e}", out_dir.display())),
        )
    })?;
    let outputs: Vec<PathBuf> = inputs.iter().map(|i| output_for(i, out_dir)).collect();
    let clash = |k: usize| (0..outputs.len()).find(|&j| j != k && outputs[j] == outputs[k]);
    let entries: Vec<Option<Value>> = (0..inputs.len())
        .into_par_iter()
        .map(|k| {
            if cancel.requested() {
                return None;
            }
            let t = Instant::now();
            let r = match clash(k) {
                Some(j) => Err((
                    Kind::Usage,
                    Error::new(format!(
                    "{}: its output {} is also the output of {}; bake them into different folders",
                    inputs[k].display(),
                    outputs[k].display(),
                    inputs[j].display()
                )),
                )),
                None => bake_file(&inputs[k], &outputs[k], f),
            };
            Some(summary_entry(
                &inputs[k],
                &outputs[k],
                &r,
                t.elapsed().as_secs_f64(),
            ))
        })
        .collect();
    Ok(entries.into_iter().flatten().collect())
}

/// `curvbake inspect FILE`'s text.
pub fn inspect(path: &Path, allow_external_uris: bool) -> JobResult<String> {
    let doc =
        curvbake::load::load_input(path, allow_external_uris).map_err(kind(load_kind(path)))?;
    curvbake::inspect::render(&doc)
        .with_context(|| path.display())
        .map_err(kind(Kind::Input))
}

/// `curvbake shader --lang LANG --effects LIST`'s snippet.
pub fn shader(lang: &str, effects: &str) -> JobResult<String> {
    let lang = Language::parse(lang).map_err(kind(Kind::Usage))?;
    let e = Effects::from_list(effects)
        .context("--effects")
        .map_err(kind(Kind::Usage))?;
    Ok(snippet::emit(lang, &e))
}

/// What `calibrate` takes besides the input (the CLI's flags).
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

/// `curvbake calibrate INPUT -o OUTPUT`: the profile JSON, written to `output` when given.
pub fn calibrate(input: &Path, output: Option<&Path>, c: &CalibrateFlags) -> JobResult<Value> {
    let list = c
        .effects
        .as_deref()
        .unwrap_or("diffuse-gain,ambient-attenuation");
    let effects = Effects::from_list(list)
        .context("--effects")
        .map_err(kind(Kind::Usage))?;
    if effects.is_empty() {
        return Err((
            Kind::Usage,
            Error::new(format!("--effects '{list}' names no effect")),
        ));
    }
    let d = curvbake::lighting::RayOptions::default();
    let rays = curvbake::lighting::RayOptions {
        rays: c.rays.unwrap_or(d.rays),
        ao_distance: c.ao_distance.unwrap_or(d.ao_distance),
        albedo: c.albedo.unwrap_or(d.albedo),
        seed: c.seed.unwrap_or(d.seed),
    };
    rays.validate().map_err(kind(Kind::Usage))?;
    let mut o = CalibrateOptions {
        rays,
        weld_tolerance: c.weld_tolerance.unwrap_or(0.0),
        ..CalibrateOptions::default()
    };
    if !c.radii.is_empty() {
        o.radii = c.radii.clone();
    }
    let name = input.display().to_string();
    let doc =
        curvbake::load::load_input(input, c.allow_external_uris).map_err(kind(load_kind(input)))?;
    let req = calibrate::requests(&doc.json, &c.materials, effects)
        .with_context(|| name.clone())
        .map_err(kind(Kind::Usage))?;
    let out = calibrate::calibrate(&doc, &req, &o)
        .with_context(|| name.clone())
        .map_err(kind(Kind::Input))?;
    let profile = calibrate::profile_json(&out, &doc.json);
    if let Some(p) = output {
        let mut text = serde_json::to_vec_pretty(&profile).map_err(|e| (Kind::Io, e.into()))?;
        text.push(b'\n');
        write::atomic_write(p, text)
            .with_context(|| format!("-o {}", p.display()))
            .map_err(kind(Kind::Io))?;
    }
    Ok(profile)
}
