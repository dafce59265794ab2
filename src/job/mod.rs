//! Whole use cases, file in, file out: the library owns each one, and front ends (the
//! `curvbake` binary, a Python binding) only turn their arguments into these typed jobs, call
//! one function and print what it returns.
//!
//! - [`bake_file`]: one input -> one baked output (memory checks, load, effects and profile
//!   edits, the calibrated-curvature policy, the bake, the atomic write, the report);
//!   [`batch::run_batch`] runs it over many inputs.
//! - [`texture_file`]: the curvature rasterised into the mesh's UV layout, as an image in
//!   the glTF (and a PNG file).
//! - [`calibrate_file`], [`preview_file`], [`inspect_file`], [`shader_text`], [`view_file`]:
//!   the other commands.
//!
//! **Invariant:** a material whose lighting was calibrated is always baked with the curvature
//! it was calibrated on ([`crate::lighting::curvature_options`]); settings that would change
//! it are refused. This is enforced here, for every caller, and nowhere else.

pub mod batch;
mod texture;
mod tools;
mod view;

pub use texture::{
    texture_file, MapReport, TextureJob, TextureReport, TextureSettings, DEFAULT_CAGE,
};

pub use tools::{
    calibrate_file, inspect_file, preview_file, shader_text, CalibrateJob, PreviewJob, ShaderJob,
};
pub use view::{view_file, ViewJob};

use crate::bake::space::SpaceMode;
use crate::bake::{self, BakeOptions, Provenance, Report};
use crate::curvature::flags::{self, CurvatureFlags};
use crate::curvature::{Normalize, Preset};
use crate::files::OutputGuard;
use crate::gltf::pack::Pack;
use crate::gltf::write::{self, WriteOptions};
use crate::gltf::{materials, Document};
use crate::lighting::{self, calibrate, calibrate::CalibrateOptions};
use crate::memory::{self, Limit};
use crate::obj::ObjNormals;
use crate::shading::effects::{Effects, EXTRAS_KEY};
use crate::{bail, bail_usage, Context, Result};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Largest profile file read (a profile is a few kilobytes of JSON).
const MAX_PROFILE_BYTES: u64 = 64 << 20;

/// How effects are set on the selected materials (`--effects`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EffectsChoice {
    /// Both effects, calibrated now against ray-traced AO and inscattering (`auto`).
    Auto,
    /// These effects with default parameters (must not be empty).
    Set(Effects),
}

/// A profile of effects (`--profile`): a `curvature_lighting` object, or
/// `{"materials": {NAME_OR_INDEX: {...}}}` (what `curvbake calibrate` writes).
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// Read from this JSON file.
    File(PathBuf),
    /// Given as JSON already.
    Json(Value),
}

impl Profile {
    /// The profile's JSON (a file is read with a size cap; errors name it as `--profile`).
    pub fn json(&self) -> Result<Value> {
        match self {
            Profile::Json(v) => Ok(v.clone()),
            Profile::File(p) => read_profile(p),
        }
    }

    fn label(&self) -> String {
        match self {
            Profile::File(p) => format!("--profile {}", p.display()),
            Profile::Json(_) => "--profile".into(),
        }
    }
}

/// Reads a profile file (at most 64 MiB of JSON); errors are prefixed `--profile PATH`.
pub fn read_profile(path: &Path) -> Result<Value> {
    let label = || format!("--profile {}", path.display());
    let text = crate::files::read_regular(path, MAX_PROFILE_BYTES).with_context(label)?;
    serde_json::from_slice(&text).with_context(label)
}

/// Everything about a bake except which file goes where: shared by one bake ([`BakeJob`])
/// and a batch ([`batch::BatchJob`]). `Default` is the CLI's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct BakeSettings {
    /// Starting option set (`--preset`).
    pub preset: Preset,
    /// Curvature aspects fixed on top of the preset (`--method`, `--rings`, ...).
    pub curvature: CurvatureFlags,
    /// Custom attribute name (must start with `_`).
    pub attribute: String,
    /// Where the values go (`--pack`).
    pub pack: Pack,
    /// Let `Pack::Color` overwrite that channel of the asset's own COLOR_0.
    pub replace_vertex_colors: bool,
    /// Also bake a curvature delta for every morph target.
    pub morph_targets: bool,
    /// Weld split vertices within this distance (mesh units; 0 = exact).
    pub weld_tolerance: f64,
    /// Units to bake in (`--space`).
    pub space: SpaceMode,
    /// OBJ input: normals for faces without `vn`.
    pub obj_normals: ObjNormals,
    /// Read URIs outside the input's folder (never network URIs).
    pub allow_external_uris: bool,
    /// Allow the output to replace the input file (or files it references).
    pub overwrite_input: bool,
    /// Effects to set on the selected materials.
    pub effects: Option<EffectsChoice>,
    /// Materials (index or exact name) that `effects` / `profile` apply to; empty: all.
    pub materials: Vec<String>,
    /// A profile of effects to apply first.
    pub profile: Option<Profile>,
    /// The light rig `--effects auto` calibrates under.
    pub rig: lighting::rig::Rig,
    /// The albedo of the references `--effects auto` traces.
    pub albedo: f64,
    /// Memory the bake may use; `None`: `CURVBAKE_MAX_MEMORY`, else the machine's
    /// available memory (see [`memory::limit`]).
    pub max_memory: Option<Limit>,
    /// How this bake follows other files of its asset family (LODs); all off by default.
    pub family: Family,
}

/// How a bake follows other files of its asset family (LODs of one model): the values of a
/// baked source, or one length scale for all.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Family {
    /// `--from FILE`: the values are FILE's baked curvature at the closest surface point
    /// (FILE baked now, in memory, at these settings when it has no bake record).
    pub from: Option<PathBuf>,
    /// `--scale-from FILE`: `--scale` at the length FILE's bake recorded (world units).
    pub scale_from: Option<PathBuf>,
    /// `--same-scale` (batch): every input at the scale of the first input (in path order).
    pub same_scale: bool,
}

impl Default for BakeSettings {
    fn default() -> Self {
        BakeSettings {
            preset: Preset::default(),
            curvature: CurvatureFlags::default(),
            attribute: "_CURVATURE".into(),
            pack: Pack::Custom,
            replace_vertex_colors: false,
            morph_targets: false,
            weld_tolerance: 0.0,
            space: SpaceMode::World,
            obj_normals: ObjNormals::default(),
            allow_external_uris: false,
            overwrite_input: false,
            effects: None,
            materials: Vec::new(),
            profile: None,
            rig: lighting::rig::Rig::default(),
            albedo: lighting::DEFAULT_ALBEDO,
            max_memory: None,
            family: Family::default(),
        }
    }
}

impl BakeSettings {
    /// The bake options these settings stand for, before any file is read (the calibrated
    /// policy may still replace the curvature once the materials are known). Errors are
    /// [`crate::ErrorKind::Usage`] and name the setting as the CLI flag.
    pub fn options(&self) -> Result<BakeOptions> {
        let curvature = flags::resolve(self.preset, &self.curvature, &self.pack)?;
        if !(self.weld_tolerance.is_finite() && self.weld_tolerance >= 0.0) {
            bail_usage!("--weld-tolerance must be finite and >= 0");
        }
        if let ObjNormals::Auto { crease_degrees: d } = self.obj_normals {
            if !(d.is_finite() && (0.0..=180.0).contains(&d)) {
                bail_usage!("--obj-crease-angle must be in [0, 180] degrees, got {d}");
            }
        }
        if let Some(EffectsChoice::Set(e)) = &self.effects {
            if e.is_empty() {
                bail_usage!("--effects names no effect");
            }
        }
        if self.effects.is_none() && self.profile.is_none() && !self.materials.is_empty() {
            bail_usage!("--material needs --effects or --profile");
        }
        self.family_conflicts()?;
        Ok(BakeOptions {
            curvature,
            provenance: Provenance::Preset(self.preset),
            attribute: self.attribute.clone(),
            pack: self.pack,
            morph_targets: self.morph_targets,
            weld_tolerance: self.weld_tolerance,
            space: self.space,
            replace_colors: self.replace_vertex_colors,
            from: None,
        })
    }

    /// The family settings' usage errors (before any file is read).
    fn family_conflicts(&self) -> Result<()> {
        let f = &self.family;
        if f.scale_from.is_some() {
            if self.curvature.scale.is_some() {
                bail_usage!("--scale-from conflicts with --scale: give one length scale");
            }
            if f.from.is_some() {
                bail_usage!("--scale-from conflicts with --from: the values of --from are the source's, at its scale");
            }
        }
        if f.from.is_some() {
            if f.same_scale {
                bail_usage!("--same-scale conflicts with --from: the values of --from are the source's, at its scale");
            }
            if self.morph_targets {
                bail_usage!("--from cannot be combined with --morph-targets (the source's values have no morph deltas)");
            }
            if self.effects == Some(EffectsChoice::Auto) {
                bail_usage!("--from conflicts with --effects auto: the calibration fixes the curvature; calibrate the source and give its profile (--profile)");
            }
        }
        Ok(())
    }

    /// The settings every input of a batch is baked with: [`BakeSettings::with_scale_from`],
    /// and with `--same-scale`, `--scale` at the length the first of `inputs` in path order
    /// (the order `--shard` deals them in, so every shard agrees) records when baked with these
    /// settings (its given `--scale Xd` resolved on it, or the scale auto chooses for it; the
    /// largest over its meshes), in the units of `--space`. A `--scale LEN` in units is every
    /// file's as it is. Errors name that input.
    pub fn for_batch(&self, inputs: &[PathBuf]) -> Result<BakeSettings> {
        let mut s = self.with_scale_from()?;
        let units = matches!(
            s.curvature.scale,
            Some(crate::curvature::ScaleLength::Units(_))
        );
        let first = inputs.iter().min_by(|a, b| a.as_path().cmp(b.as_path()));
        let Some(first) = first.filter(|_| s.family.same_scale && !units) else {
            return Ok(s);
        };
        let label = || format!("--same-scale: {}", first.display());
        let opts = s.options()?;
        let mut doc = crate::load::load_input_with(first, s.allow_external_uris, s.obj_normals)
            .with_context(label)?;
        let report = bake::bake(&mut doc, &opts, &mut |_, _| {}).with_context(label)?;
        let length = report
            .primitives
            .iter()
            .filter_map(|p| p.scale.as_ref().map(|sc| sc.length))
            .fold(None, |m: Option<f64>, l| Some(m.map_or(l, |m| m.max(l))));
        let Some(length) = length else {
            bail_usage!(
                "{}: its bake records no length scale; give --scale LEN|Xd",
                label()
            );
        };
        s.curvature.scale = Some(crate::curvature::ScaleLength::Units(length));
        s.family.same_scale = false;
        Ok(s)
    }

    /// These settings with `--scale-from FILE` replaced by `--scale` at FILE's recorded
    /// length (unchanged without it).
    pub fn with_scale_from(&self) -> Result<BakeSettings> {
        let mut s = self.clone();
        if let Some(file) = s.family.scale_from.take() {
            let length = recorded_scale(&file, self.allow_external_uris)?;
            s.curvature.scale = Some(crate::curvature::ScaleLength::Units(length));
        }
        Ok(s)
    }

    /// The memory limit in force (see [`memory::limit`]).
    pub(crate) fn limit(&self) -> Result<Option<Limit>> {
        limit_or_default(&self.max_memory)
    }
}

/// One bake: `input` -> `output` (format by extension: .glb, or .gltf with a content-named
/// .bin beside it), with the JSON report written to `report` when given.
#[derive(Debug, Clone, PartialEq)]
pub struct BakeJob {
    /// A .gltf, .glb or .obj file.
    pub input: PathBuf,
    /// The .glb or .gltf to write.
    pub output: PathBuf,
    /// Where to write the JSON report (per primitive: counts, fallbacks, percentiles,
    /// timings), together with the output.
    pub report: Option<PathBuf>,
    /// How to bake.
    pub settings: BakeSettings,
}

/// Bakes `job.input` into `job.output` and returns the report; `progress(done, total)` is
/// called per mesh group.
///
/// In order: the settings are resolved (usage errors before any file is touched), the load
/// and then the bake are each checked against the memory limit before they allocate
/// ([`crate::ErrorKind::ResourceLimit`]), effects and profiles are written into the
/// materials, the calibrated-curvature policy applied, the document baked, and the output
/// (with the report) written all-or-nothing. Nothing is written on error; never onto the
/// input or a file it references unless `overwrite_input`.
pub fn bake_file(job: &BakeJob, progress: &mut dyn FnMut(usize, usize)) -> Result<Report> {
    bake_file_in(job, progress, None)
}

/// [`bake_file`] drawing its memory from `budget`, shared with the other bakes of a batch:
/// the load's and then the bake's estimate are reserved (waiting for other files to finish)
/// and held until the output is written.
fn bake_file_in(
    job: &BakeJob,
    progress: &mut dyn FnMut(usize, usize),
    budget: Option<&batch::Budget>,
) -> Result<Report> {
    let start = Instant::now();
    let settings = job.settings.with_scale_from()?;
    let s = &settings;
    let mut opts = s.options()?;
    write::Format::from_path(&job.output)?;
    let (input, output) = (job.input.as_path(), job.output.as_path());
    let input_file = input.display().to_string();
    // Memory: the load, then the bake, each checked before it allocates.
    let limit = s.limit()?;
    let load = check_load(input, &limit)?;
    let reserved = budget.map(|b| b.reserve(load));
    let mut doc = crate::load::load_input_with(input, s.allow_external_uris, s.obj_normals)?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut need = memory::bake_need(&doc, opts.curvature.principal, opts.morph_targets)
        .saturating_add(held as u64);
    if s.effects == Some(EffectsChoice::Auto) {
        let radii = CalibrateOptions::default().radii.len();
        need = need.saturating_add(memory::calibrate_need(&doc, radii));
    }
    memory::check(need, &limit, "the bake").with_context(|| input_file.clone())?;
    // Released before the larger reservation is made, so two files never wait on each other.
    drop(reserved);
    let _reserved = budget.map(|b| b.reserve(need));
    // Every output path checked before the work (a calibration can take a while); the
    // in-place case is the write plan's to allow or refuse.
    let mut guard = guard_inputs(&doc, input);
    if !guard.is_protected(output) {
        guard.claim(output, "-o")?;
    }
    if let Some(src) = &s.family.from {
        guard.protect(src, "the --from source");
    }
    if let Some(rp) = &job.report {
        guard.claim(rp, "--report")?;
    }
    if let Some(src) = &s.family.from {
        let source = load_source(src, s, &opts, &limit)?;
        if let Ok(n) = source.first_record().normalization.mode.parse() {
            opts.curvature.normalize = n; // the values' normalisation, for the pack's checks
        }
        opts.from = Some(std::sync::Arc::new(source));
    }
    let changed = apply_effects(&mut doc, s).with_context(|| input_file.clone())?;
    apply_calibrated_curvature(&doc, &s.curvature, &mut opts)
        .with_context(|| input_file.clone())?;
    let mut report = bake::bake(&mut doc, &opts, progress).with_context(|| input_file.clone())?;
    let mut protected = vec![input.to_path_buf()];
    protected.extend(s.family.from.clone());
    protected.extend(write::referenced_files(&doc));
    let mut plan = write::prepare(
        &doc,
        output,
        &WriteOptions {
            overwrite_input: s.overwrite_input,
            protected,
        },
    )?;
    report.notes.extend(plan.notes.clone());
    if let Some(rp) = &job.report {
        let mut j = report.to_json();
        j["input"] = serde_json::json!(input_file);
        j["output"] = serde_json::json!(output.display().to_string());
        j["materials_set"] = serde_json::json!(changed);
        if let Some(src) = &opts.from {
            let values = if src.baked_now { "baked" } else { "recorded" };
            j["from"] = serde_json::json!({"file": src.file, "values": values});
        }
        j["seconds_total"] = serde_json::json!(start.elapsed().as_secs_f64());
        if let Some(peak) = peak_rss_bytes() {
            j["peak_rss_bytes"] = serde_json::json!(peak);
        }
        let mut text = serde_json::to_vec_pretty(&j)?;
        text.push(b'\n');
        // Written with the output, all-or-nothing; never onto the input, a file it uses or
        // the output.
        plan.add_file(rp, "--report", text)
            .with_context(|| format!("--report {}", rp.display()))?;
    }
    plan.commit()?;
    Ok(report)
}

/// The `--from` source: its recorded values, or (no bake record in it) its values baked now,
/// in memory, at these settings (float values under the bake's attribute name, so nothing is
/// lost to a colour encoding). Curvature flags are refused for a baked source: its values are
/// used as they are. Errors name the source as `--from FILE`.
fn load_source(
    path: &Path,
    s: &BakeSettings,
    opts: &BakeOptions,
    limit: &Option<Limit>,
) -> Result<bake::from::Source> {
    let label = || format!("--from {}", path.display());
    let name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    check_load(path, limit).with_context(label)?;
    let mut doc = crate::load::load_input_with(path, s.allow_external_uris, s.obj_normals)
        .with_context(label)?;
    if let Some(src) = bake::from::Source::read(&doc, &name, false).with_context(label)? {
        let c = &s.curvature;
        let flags = [
            ("--method", c.method.is_some()),
            ("--scale", c.scale.is_some()),
            (
                c.neighborhood_flag().unwrap_or(""),
                c.neighborhood.is_some(),
            ),
            ("--degree", c.degree.is_some()),
            ("--smooth", c.smooth.is_some()),
            ("--normalize", c.normalize.is_some()),
        ];
        if let Some((flag, _)) = flags.iter().find(|(_, on)| *on) {
            bail_usage!("{flag} conflicts with --from {}: it is baked already and its values are used as they are (curvature flags apply to an unbaked source)", path.display());
        }
        return Ok(src);
    }
    let mut o = opts.clone();
    if o.pack != Pack::Custom {
        o.pack = Pack::Custom;
        o.attribute = BakeSettings::default().attribute;
    }
    bake::bake(&mut doc, &o, &mut |_, _| {}).with_context(label)?;
    match bake::from::Source::read(&doc, &name, true).with_context(label)? {
        Some(src) => Ok(src),
        None => bail!(
            "--from {}: none of its primitives can be baked",
            path.display()
        ),
    }
}

/// The largest length scale recorded in `file`'s verified bake records (`--scale-from`), in
/// the units of their `space` (world by default). Errors name the file.
pub fn recorded_scale(file: &Path, allow_external_uris: bool) -> Result<f64> {
    let label = || format!("--scale-from {}", file.display());
    let doc = crate::load::load_input(file, allow_external_uris).with_context(label)?;
    let mut baked = 0;
    let mut length: Option<f64> = None;
    for mesh in doc.array("meshes") {
        for pj in crate::gltf::array(mesh, "primitives") {
            if let bake::record::RecordStatus::Verified(r, _) = bake::BakeRecord::check(&doc, pj) {
                baked += 1;
                if let Some(sc) = r.scale.as_ref().filter(|sc| sc.length > 0.0) {
                    length = Some(length.map_or(sc.length, |l: f64| l.max(sc.length)));
                }
            }
        }
    }
    match length {
        Some(l) => Ok(l),
        None if baked == 0 => bail!(
            "{}: no bake record in it (bake it with --scale LEN|Xd first)",
            label()
        ),
        None => bail!(
            "{}: its {baked} bake record(s) hold no scale (bake it with --scale LEN|Xd first)",
            label()
        ),
    }
}

/// Refuses to load `input` when its file alone would exceed `limit` (see
/// [`memory::load_need`]); errors name the file.
/// Returns the load's estimate.
fn check_load(input: &Path, limit: &Option<Limit>) -> Result<u64> {
    let Ok(m) = std::fs::metadata(input) else {
        return Ok(0);
    };
    let obj = input
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    let need = memory::load_need(m.len(), obj);
    memory::check(need, limit, "loading it").with_context(|| input.display().to_string())?;
    Ok(need)
}

/// The limit in force: `given`, else [`memory::limit`]'s.
fn limit_or_default(given: &Option<Limit>) -> Result<Option<Limit>> {
    match given {
        Some(l) => Ok(Some(l.clone())),
        None => memory::limit(None),
    }
}

/// An [`OutputGuard`] protecting `input` and every file its document references.
fn guard_inputs(doc: &Document, input: &Path) -> OutputGuard {
    let mut guard = OutputGuard::new([(input, "the input")]);
    for p in write::referenced_files(doc) {
        guard.protect(&p, "a file the input references");
    }
    guard
}

/// Writes `extras.curvature_lighting` into the selected materials (the profile first, then
/// the effects); returns the materials changed, sorted.
fn apply_effects(doc: &mut Document, s: &BakeSettings) -> Result<Vec<usize>> {
    let mut changed = Vec::new();
    // Every material asked for: primitives without one get an added material to carry them.
    if s.materials.is_empty() && (s.profile.is_some() || s.effects.is_some()) {
        materials::add_default(&mut doc.json)?;
    }
    if let Some(p) = &s.profile {
        let v = p.json()?;
        changed.extend(
            materials::apply_profile(&mut doc.json, &v, &s.materials).with_context(|| p.label())?,
        );
    }
    match &s.effects {
        Some(EffectsChoice::Auto) => {
            // Fit the rig's effects per selected material against ray-traced references.
            let req = calibrate::requests(&doc.json, &s.materials, calibrate::auto_effects(s.rig))?;
            let d = CalibrateOptions::default();
            let o = CalibrateOptions {
                weld_tolerance: s.weld_tolerance,
                rig: s.rig,
                rays: lighting::RayOptions {
                    albedo: s.albedo,
                    ..d.rays
                },
                ..d
            };
            o.rays.validate()?;
            for m in calibrate::calibrate(doc, &req, &o)?.materials {
                materials::set_lighting(&mut doc.json, m.material, m.to_json())?;
                changed.push(m.material);
            }
        }
        Some(EffectsChoice::Set(e)) => {
            for i in materials::select(&doc.json, &s.materials)? {
                materials::set_effects(&mut doc.json, i, e)?;
                changed.push(i);
            }
        }
        None => {}
    }
    changed.sort_unstable();
    changed.dedup();
    Ok(changed)
}

/// When materials carry a calibration (`--effects auto`, or a `calibrate` profile), bake the
/// curvature they were calibrated on: [`lighting::curvature_options`] at their radius, so the
/// baked values and the parameters agree as written. Flags that would change it are refused
/// ([`crate::ErrorKind::Usage`]), and so are materials calibrated at different radii or mixed
/// with uncalibrated ones ([`crate::ErrorKind::Input`]).
fn apply_calibrated_curvature(
    doc: &Document,
    flags: &CurvatureFlags,
    opts: &mut BakeOptions,
) -> Result<()> {
    let mut radii = Vec::new();
    let mut plain = Vec::new();
    for (i, m) in doc.array("materials").iter().enumerate() {
        let Some(l) = m.get("extras").and_then(|x| x.get(EXTRAS_KEY)) else {
            continue;
        };
        if Effects::from_json(l).is_ok_and(|e| !e.is_empty()) {
            match calibrate::calibrated_radius(l).with_context(|| format!("material {i}"))? {
                Some(r) => radii.push((i, r)),
                None => plain.push(i),
            }
        }
    }
    let Some(&(first, r)) = radii.first() else {
        return Ok(());
    };
    if let Some(src) = &opts.from {
        // The values are the source's: they must be the calibrated curvature already.
        if src.first_record().preset != Provenance::Calibrated.name() {
            bail_usage!("material {first} is calibrated (curvature radius {r} x diagonal) but --from {} was not baked with calibrated lighting; bake the source with --effects auto or --profile first", src.file);
        }
        return Ok(());
    }
    if let Some(&(i, r2)) = radii.iter().find(|(_, x)| *x != r) {
        bail!("materials {first} and {i} were calibrated at different curvature radii ({r} and {r2} x diagonal), but one curvature attribute is baked; calibrate them together");
    }
    if let Some(i) = plain.first() {
        bail!("material {first} is calibrated (curvature radius {r} x diagonal) but material {i} calls for effects without a calibration; one curvature attribute serves both: calibrate all or none (--effects auto)");
    }
    let set = [
        ("--method", flags.method.is_some()),
        ("--scale", flags.scale.is_some()),
        (
            flags.neighborhood_flag().unwrap_or(""),
            flags.neighborhood.is_some(),
        ),
        ("--degree", flags.degree.is_some()),
        ("--smooth", flags.smooth.is_some()),
        (
            "--normalize",
            flags.normalize.is_some_and(|n| n != Normalize::BBox),
        ),
    ];
    if let Some((flag, _)) = set.iter().find(|(_, on)| *on) {
        bail_usage!("{flag} conflicts with calibrated lighting: the calibration fixes the curvature (quadric, metric ball of {r} x diagonal, --normalize bbox)");
    }
    opts.curvature = lighting::curvature_options(r);
    opts.curvature.principal = flags.principal;
    opts.provenance = Provenance::Calibrated;
    Ok(())
}

/// The process's peak resident memory so far (VmHWM in /proc/self/status; Linux only).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
