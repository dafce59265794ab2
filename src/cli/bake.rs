//! `curvbake bake INPUT -o OUTPUT [options]`: argument parsing, effects edits, one call to
//! [`crate::bake::bake`], the write, the report and the progress bar.

use crate::bake::{self, BakeOptions, Report};
use crate::curvature::{Method, Neighborhood, Normalize, Preset};
use crate::gltf::pack::Pack;
use crate::gltf::write::{self, WriteOptions};
use crate::gltf::{materials, Document};
use crate::lighting::{self, calibrate, calibrate::CalibrateOptions};
use crate::obj::ObjNormals;
use crate::shading::effects::{Effects, EXTRAS_KEY};
use crate::{bail, Context, Result};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake bake model.glb -o model.curv.glb\n  \
  curvbake bake scan.obj -o scan.glb --preset accurate --normalize bbox --report scan.json\n  \
  curvbake bake hero.gltf -o out/hero.gltf --pack texcoord:1 --principal\n  \
  curvbake bake scene.glb -o lit.glb --effects diffuse-gain --material Skin --material 3")]
pub struct BakeArgs {
    /// Input .gltf, .glb or .obj; with --out-dir any number of files, folders (their
    /// .gltf/.glb/.obj files) or globs (`*`, `?` in the file name).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Output .glb or .gltf (format by extension; .gltf writes <stem>.bin beside it).
    #[arg(
        short,
        long,
        required_unless_present = "out_dir",
        conflicts_with = "out_dir"
    )]
    pub output: Option<PathBuf>,
    /// Batch: bake every input into DIR (<stem>.glb; .gltf inputs give <stem>.gltf), in
    /// parallel; a failed file is reported and the others go on; exit 1 if any failed.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Batch: write the JSON summary (per file: status, output, error, counts) here instead of
    /// printing it on stdout.
    #[arg(long, value_name = "FILE.json", requires = "out_dir")]
    pub summary: Option<PathBuf>,
    /// Starting option set: auto (default: measures the mesh), fast, balanced or accurate;
    /// flags below override it (with auto: the aspect they name, auto chooses the rest).
    #[arg(long, default_value = "auto")]
    pub preset: String,
    /// Estimator: quadric (height-function fit) or cotan (cotangent Laplacian).
    #[arg(long)]
    pub method: Option<String>,
    /// Curvature of the surface at one length scale: LEN in the units of --space, or a
    /// fraction of the bounding-box diagonal with a `d` suffix (`0.01d`). The same scale gives
    /// the same values on every tessellation (LODs, re-exports, noisy scans). --degree 4 fits
    /// a quartic jet (less bias on clean meshes, more noise).
    #[arg(long, value_name = "LEN", conflicts_with_all = ["method", "rings", "radius", "radius_edges", "smooth"])]
    pub scale: Option<String>,
    /// Neighbourhood of K edge rings for the fit.
    #[arg(long, conflicts_with_all = ["radius", "radius_edges"])]
    pub rings: Option<u32>,
    /// Neighbourhood ball of radius R in mesh units.
    #[arg(long, conflicts_with = "radius_edges")]
    pub radius: Option<f64>,
    /// Neighbourhood ball of radius X times the mean edge length.
    #[arg(long)]
    pub radius_edges: Option<f64>,
    /// Fit degree: 2 (quadric), 3 (cubic jet) or 4 (quartic jet).
    #[arg(long)]
    pub degree: Option<u8>,
    /// Iterations of area-weighted Laplacian smoothing of the curvature field.
    #[arg(long)]
    pub smooth: Option<u32>,
    /// none (1/mesh units), bbox (times the bounding-box diagonal) or length=L.
    #[arg(long)]
    pub normalize: Option<String>,
    /// Custom attribute name (must start with '_').
    #[arg(long, default_value = "_CURVATURE")]
    pub attribute: String,
    /// Where the values go: custom, texcoord:N, color:r|g|b|a, color1 (COLOR_1, fixed
    /// scale-free 16-bit code) or portable (color1 + float _CURVATURE_SF).
    #[arg(long, default_value = "custom")]
    pub pack: String,
    /// Let --pack color:C overwrite that channel of the asset's own COLOR_0.
    #[arg(long)]
    pub replace_vertex_colors: bool,
    /// Also write principal curvatures k1, k2 as <attribute>_PRINCIPAL (float VEC2).
    #[arg(long)]
    pub principal: bool,
    /// Also bake a curvature delta for every morph target.
    #[arg(long)]
    pub morph_targets: bool,
    /// Weld split vertices whose positions are within this distance (mesh units; 0 = exact).
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Units to bake in: world (default: the world scale of the nodes that draw the mesh when
    /// they agree on one uniform scale, else mesh units with a warning) or mesh.
    #[arg(long, default_value = "world", value_name = "world|mesh")]
    pub space: String,
    /// OBJ input: NORMAL for faces without `vn`: auto (area-weighted, split at `s` smoothing
    /// groups or at --obj-crease-angle) or none.
    #[arg(long, default_value = "auto", value_name = "auto|none")]
    pub obj_normals: String,
    /// OBJ input: faces meeting at more than this angle (degrees) keep a hard edge.
    #[arg(long, default_value_t = crate::obj::DEFAULT_CREASE_DEGREES, value_name = "DEG")]
    pub obj_crease_angle: f64,
    /// Write a JSON report (per primitive: counts, fallbacks, value percentiles, timings).
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Allow the output to replace the input file (or files it references).
    #[arg(long)]
    pub overwrite_input: bool,
    /// Set effects on --material(s): diffuse-gain,ambient-attenuation (default parameters), or
    /// `auto`: both, calibrated against ray-traced AO and inscattering (see `calibrate`).
    #[arg(long, value_name = "LIST")]
    pub effects: Option<String>,
    /// Material (index or exact name) that --effects/--profile apply to; repeatable. Default: all.
    #[arg(long = "material", value_name = "NAME_OR_INDEX")]
    pub materials: Vec<String>,
    /// JSON profile of effects: a curvature_lighting object, or {"materials": {NAME: {...}}}.
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
    /// Memory the bake may use, e.g. 8G (default: the machine's available memory; also
    /// CURVBAKE_MAX_MEMORY). A bake estimated to need more is refused before it allocates.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
    /// Print nothing but errors.
    #[arg(short, long, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Print per-primitive details.
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

/// The bake options the flags stand for (preset first, then each given flag).
pub fn options_from_args(a: &BakeArgs) -> Result<BakeOptions> {
    let preset = Preset::parse(&a.preset).ok_or_else(|| {
        crate::Error::new(format!(
            "--preset must be auto, fast, balanced or accurate, got '{}'",
            a.preset
        ))
    })?;
    let mut o = preset.options();
    if let Some(m) = &a.method {
        o.method = m.parse::<Method>()?;
    }
    let hood = match (a.rings, a.radius, a.radius_edges) {
        (Some(k), _, _) => Some(Neighborhood::Rings(k)),
        (_, Some(r), _) => Some(Neighborhood::Radius(r)),
        (_, _, Some(x)) => Some(Neighborhood::RadiusEdges(x)),
        _ => None,
    };
    if let Some(d) = a.degree {
        if !(2..=4).contains(&d) {
            bail!("--degree must be 2 (quadric), 3 (cubic jet) or 4 (quartic jet), got {d}");
        }
    }
    // With auto, a flag fixes its aspect and auto chooses the rest; otherwise it replaces
    // the preset's value.
    match o.auto.as_mut() {
        Some(auto) => {
            auto.neighborhood = hood.or(auto.neighborhood);
            auto.degree = a.degree.or(auto.degree);
            auto.smoothing = a.smooth.or(auto.smoothing);
        }
        None => {
            o.neighborhood = hood.unwrap_or(o.neighborhood);
            o.degree = a.degree.unwrap_or(o.degree);
            o.smoothing.iterations = a.smooth.unwrap_or(o.smoothing.iterations);
        }
    }
    // Auto's overridden aspects are also the options' own fields, so the record shows them.
    if let Some(auto) = o.auto {
        o.neighborhood = auto.neighborhood.unwrap_or(o.neighborhood);
        o.degree = auto.degree.unwrap_or(o.degree);
        o.smoothing.iterations = auto.smoothing.unwrap_or(o.smoothing.iterations);
    }
    if let Some(len) = &a.scale {
        o.method = Method::Scale;
        o.neighborhood = parse_scale(len)?;
        o.auto = None;
        o.smoothing.iterations = 0;
    }
    if let Some(n) = &a.normalize {
        o.normalize = n.parse::<Normalize>()?;
    }
    o.principal = a.principal;
    let pack = a.pack.parse::<Pack>()?;
    if pack.scale_free() && a.normalize.is_none() {
        o.normalize = Normalize::BBox; // the scale-free modes' default
    }
    o.validate()?;
    if !(a.weld_tolerance.is_finite() && a.weld_tolerance >= 0.0) {
        bail!("--weld-tolerance must be finite and >= 0");
    }
    Ok(BakeOptions {
        curvature: o,
        preset_name: preset.name().to_string(),
        attribute: a.attribute.clone(),
        pack,
        morph_targets: a.morph_targets,
        weld_tolerance: a.weld_tolerance,
        space: a.space.parse()?,
        replace_colors: a.replace_vertex_colors,
    })
}

/// `--scale LEN`: world (or mesh, with `--space mesh`) units, or a diagonal fraction `Xd`.
fn parse_scale(text: &str) -> Result<Neighborhood> {
    let t = text.trim();
    let (num, diagonal) = match t.strip_suffix('d') {
        Some(n) => (n, true),
        None => (t, false),
    };
    match num.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(if diagonal {
            Neighborhood::RadiusDiagonal(x)
        } else {
            Neighborhood::Radius(x)
        }),
        _ => bail!("--scale must be a length > 0 (e.g. 0.02) or a fraction of the bounding-box diagonal (e.g. 0.01d), got '{text}'"),
    }
}

/// The OBJ normal generation the flags stand for.
pub fn obj_normals_from_args(a: &BakeArgs) -> Result<ObjNormals> {
    if !(a.obj_crease_angle.is_finite() && (0.0..=180.0).contains(&a.obj_crease_angle)) {
        bail!(
            "--obj-crease-angle must be in [0, 180] degrees, got {}",
            a.obj_crease_angle
        );
    }
    match a.obj_normals.as_str() {
        "none" => Ok(ObjNormals::None),
        "auto" => Ok(ObjNormals::Auto {
            crease_degrees: a.obj_crease_angle,
        }),
        o => bail!("--obj-normals must be auto or none, got '{o}'"),
    }
}

/// Writes `extras.curvature_lighting` into the selected materials (from --effects/--profile).
pub fn apply_effect_flags(doc: &mut Document, a: &BakeArgs) -> Result<Vec<usize>> {
    let mut changed = Vec::new();
    if let Some(p) = &a.profile {
        let text = crate::files::read_regular(p, 64 << 20)
            .with_context(|| format!("--profile {}", p.display()))?;
        let v: serde_json::Value =
            serde_json::from_slice(&text).with_context(|| format!("--profile {}", p.display()))?;
        changed.extend(
            materials::apply_profile(&mut doc.json, &v, &a.materials)
                .with_context(|| format!("--profile {}", p.display()))?,
        );
    }
    if a.effects.as_deref().map(str::trim) == Some("auto") {
        // Fit both effects per selected material against ray-traced references.
        let both = Effects::from_list("diffuse-gain,ambient-attenuation")?;
        let req = calibrate::requests(&doc.json, &a.materials, both)?;
        let o = CalibrateOptions {
            weld_tolerance: a.weld_tolerance,
            ..CalibrateOptions::default()
        };
        for m in calibrate::calibrate(doc, &req, &o)?.materials {
            materials::set_lighting(&mut doc.json, m.material, m.to_json())?;
            changed.push(m.material);
        }
    } else if let Some(list) = &a.effects {
        let e = Effects::from_list(list).context("--effects")?;
        if e.is_empty() {
            bail!("--effects '{list}' names no effect");
        }
        for i in materials::select(&doc.json, &a.materials)? {
            materials::set_effects(&mut doc.json, i, &e)?;
            changed.push(i);
        }
    } else if a.profile.is_none() && !a.materials.is_empty() {
        bail!("--material needs --effects or --profile");
    }
    changed.sort_unstable();
    changed.dedup();
    Ok(changed)
}

/// When materials carry a calibration (`--effects auto`, or a `calibrate` profile), bake the
/// curvature they were calibrated on: [`lighting::curvature_options`] at their radius, so the
/// baked values and the parameters agree as written. Flags that would change it are refused,
/// and so are materials calibrated at different radii or mixed with uncalibrated ones.
pub fn apply_calibrated_curvature(
    doc: &Document,
    a: &BakeArgs,
    opts: &mut BakeOptions,
) -> Result<()> {
    let mut radii = Vec::new();
    let mut plain = Vec::new();
    for (i, m) in doc.array("materials").iter().enumerate() {
        let Some(l) = m.get("extras").and_then(|x| x.get(EXTRAS_KEY)) else {
            continue;
        };
        if Effects::from_json(l).is_ok_and(|e| !e.is_empty()) {
            match calibrate::calibrated_radius(l) {
                Some(r) => radii.push((i, r)),
                None => plain.push(i),
            }
        }
    }
    let Some(&(first, r)) = radii.first() else {
        return Ok(());
    };
    if let Some(&(i, r2)) = radii.iter().find(|(_, x)| *x != r) {
        bail!("materials {first} and {i} were calibrated at different curvature radii ({r} and {r2} x diagonal), but one curvature attribute is baked; calibrate them together");
    }
    if let Some(i) = plain.first() {
        bail!("material {first} is calibrated (curvature radius {r} x diagonal) but material {i} calls for effects without a calibration; one curvature attribute serves both: calibrate all or none (--effects auto)");
    }
    let set = [
        ("--method", a.method.is_some()),
        ("--scale", a.scale.is_some()),
        ("--rings", a.rings.is_some()),
        ("--radius", a.radius.is_some()),
        ("--radius-edges", a.radius_edges.is_some()),
        ("--degree", a.degree.is_some()),
        ("--smooth", a.smooth.is_some()),
        (
            "--normalize",
            a.normalize.as_deref().is_some_and(|n| n != "bbox"),
        ),
    ];
    if let Some((flag, _)) = set.iter().find(|(_, on)| *on) {
        bail!("{flag} conflicts with calibrated lighting: the calibration fixes the curvature (quadric, metric ball of {r} x diagonal, --normalize bbox)");
    }
    opts.curvature = lighting::curvature_options(r);
    opts.curvature.principal = a.principal;
    opts.preset_name = "calibrated".into();
    Ok(())
}

/// A one-line progress bar on stderr, drawn only when stderr is a terminal (and not -q).
///
/// A background thread redraws it every 100 ms after the first half second (small bakes
/// never show it), so a single long mesh still shows elapsed time; the bake itself only
/// stores counters. Cleared when the bake ends.
pub(super) struct Progress {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    pub(super) fn new(quiet: bool, unit: &'static str) -> Progress {
        let mut p = Progress {
            done: Arc::new(AtomicUsize::new(0)),
            total: Arc::new(AtomicUsize::new(0)),
            stop: Arc::new(AtomicBool::new(false)),
            thread: None,
        };
        if quiet || !std::io::stderr().is_terminal() {
            return p;
        }
        let (done, total, stop) = (p.done.clone(), p.total.clone(), p.stop.clone());
        p.thread = Some(std::thread::spawn(move || {
            let start = Instant::now();
            let mut drawn = false;
            while !stop.load(Ordering::Relaxed) {
                // Parked, not slept: `finish` unparks it, so the bake never waits for a tick.
                std::thread::park_timeout(std::time::Duration::from_millis(100));
                let t = start.elapsed().as_secs_f64();
                let n = total.load(Ordering::Relaxed);
                if t < 0.5 || n == 0 || stop.load(Ordering::Relaxed) {
                    continue;
                }
                let d = done.load(Ordering::Relaxed).min(n);
                let width = 30;
                let filled = d * width / n;
                let bar = "#".repeat(filled) + &"-".repeat(width - filled);
                let _ = write!(std::io::stderr(), "\rbaking [{bar}] {d}/{n} {unit} {t:.1}s");
                let _ = std::io::stderr().flush();
                drawn = true;
            }
            if drawn {
                let _ = write!(std::io::stderr(), "\r{}\r", " ".repeat(72));
                let _ = std::io::stderr().flush();
            }
        }));
        p
    }
    pub(super) fn update(&self, done: usize, total: usize) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }
    pub(super) fn finish(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            t.thread().unpark();
            let _ = t.join();
        }
    }
}

/// `curvbake bake`: one input to `-o`, or (`--out-dir`) a batch ([`super::batch`]).
pub fn run(a: BakeArgs) -> Result<()> {
    if a.out_dir.is_some() {
        return super::batch::run(&a);
    }
    let start = Instant::now();
    let (input, output) = match (a.inputs.as_slice(), &a.output) {
        ([input], Some(output)) => (input.clone(), output.clone()),
        (_, Some(_)) => bail!(
            "{} inputs given: several inputs need --out-dir DIR instead of -o",
            a.inputs.len()
        ),
        (_, None) => bail!("give -o OUTPUT or --out-dir DIR"),
    };
    let mut progress = Progress::new(a.quiet, "mesh groups");
    let res = bake_file(&a, &input, &output, a.report.as_deref(), &mut |d, t| {
        progress.update(d, t)
    });
    progress.finish();
    let report = res?;
    if !a.quiet {
        print_summary(&report, &a, &output, start.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Bakes `input` into `output` (atomic write) with the flags of `a`, writing `report_path`
/// when given. `progress(done, total)` is called per mesh group. Nothing is written on error.
pub fn bake_file(
    a: &BakeArgs,
    input: &Path,
    output: &Path,
    report_path: Option<&Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Report> {
    let start = Instant::now();
    let mut opts = options_from_args(a)?;
    write::Format::from_path(output)?;
    let input_file = input.display().to_string();
    // Memory: the load, then the bake, each checked before it allocates.
    let limit = crate::memory::limit(a.max_memory.as_deref())?;
    if let Ok(m) = std::fs::metadata(input) {
        let obj = input
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
        crate::memory::check(crate::memory::load_need(m.len(), obj), &limit, "loading it")
            .with_context(|| input_file.clone())?;
    }
    let mut doc =
        crate::load::load_input_with(input, a.allow_external_uris, obj_normals_from_args(a)?)?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let need = crate::memory::bake_need(&doc, opts.curvature.principal, opts.morph_targets)
        .saturating_add(held as u64);
    crate::memory::check(need, &limit, "the bake").with_context(|| input_file.clone())?;
    let changed = apply_effect_flags(&mut doc, a).with_context(|| input_file.clone())?;
    apply_calibrated_curvature(&doc, a, &mut opts).with_context(|| input_file.clone())?;
    let report = bake::bake(&mut doc, &opts, progress);
    let mut report = report.with_context(|| input_file.clone())?;
    let mut protected = vec![input.to_path_buf()];
    protected.extend(write::referenced_files(&doc));
    let mut plan = write::prepare(
        &doc,
        output,
        &WriteOptions {
            overwrite_input: a.overwrite_input,
            protected,
        },
    )?;
    report.notes.extend(plan.notes.clone());
    if let Some(rp) = report_path {
        let mut j = report.to_json();
        j["input"] = serde_json::json!(input_file);
        j["output"] = serde_json::json!(output.display().to_string());
        j["materials_set"] = serde_json::json!(changed);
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

/// The process's peak resident memory so far (VmHWM in /proc/self/status; Linux only).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Prints what a bake did (stderr): counts, notes, warnings, and with -v every primitive.
pub(super) fn print_summary(r: &Report, a: &BakeArgs, output: &Path, secs: f64) {
    let skipped = r.primitives.len() - r.baked();
    eprintln!(
        "curvbake: baked {} primitive(s), skipped {skipped}, wrote {} in {secs:.2}s",
        r.baked(),
        crate::error::escape_controls(&output.display().to_string())
    );
    for n in &r.non_uniform_instances {
        eprintln!(
            "curvbake: note: node {} scales mesh {} non-uniformly ({:.4}, {:.4}, {:.4}); its curvature is baked in mesh units",
            n.node, n.mesh, n.scale[0], n.scale[1], n.scale[2]
        );
    }
    for n in &r.notes {
        eprintln!("curvbake: note: {}", crate::error::escape_controls(n));
    }
    for w in &r.warnings {
        eprintln!("curvbake: warning: {w}");
    }
    if a.verbose > 0 {
        for p in &r.primitives {
            match &p.skipped {
                Some(why) => eprintln!("  mesh {} primitive {}: skipped ({why})", p.mesh, p.primitive),
                None => eprintln!(
                    "  mesh {} primitive {}: {} vertices ({} welded in group), H in [{:.4}, {:.4}], median {:.4}, fallbacks {:?}",
                    p.mesh, p.primitive, p.vertices, p.welded_vertices, p.stats.min, p.stats.max, p.stats.p50, p.fallbacks
                ),
            }
        }
    }
}
