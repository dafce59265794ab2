//! `curvbake bake INPUT -o OUTPUT [options]`: argument parsing, effects edits, one call to
//! [`crate::bake::bake`], the write, the report and the progress bar.

use crate::bake::{self, BakeOptions, Report};
use crate::curvature::{Method, Neighborhood, Normalize, Preset};
use crate::gltf::pack::Pack;
use crate::gltf::write::{self, WriteOptions};
use crate::gltf::{materials, Document};
use crate::shading::effects::Effects;
use crate::{bail, Context, Result};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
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
    /// Input .gltf, .glb or .obj.
    pub input: PathBuf,
    /// Output .glb or .gltf (format by extension; .gltf writes <stem>.bin beside it).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Starting option set: fast, balanced (default) or accurate; flags below override it.
    #[arg(long, default_value = "balanced")]
    pub preset: String,
    /// Estimator: quadric (height-function fit) or cotan (cotangent Laplacian).
    #[arg(long)]
    pub method: Option<String>,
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
    /// Where the values go: custom, texcoord:N or color:r|g|b|a.
    #[arg(long, default_value = "custom")]
    pub pack: String,
    /// Also write principal curvatures k1, k2 as <attribute>_PRINCIPAL (float VEC2).
    #[arg(long)]
    pub principal: bool,
    /// Also bake a curvature delta for every morph target.
    #[arg(long)]
    pub morph_targets: bool,
    /// Weld split vertices whose positions are within this distance (mesh units; 0 = exact).
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Write a JSON report (per primitive: counts, fallbacks, value percentiles, timings).
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Allow the output to replace the input file (or files it references).
    #[arg(long)]
    pub overwrite_input: bool,
    /// Set effects (diffuse-gain,ambient-attenuation; default parameters) on --material(s).
    #[arg(long, value_name = "LIST")]
    pub effects: Option<String>,
    /// Material (index or exact name) that --effects/--profile apply to; repeatable. Default: all.
    #[arg(long = "material", value_name = "NAME_OR_INDEX")]
    pub materials: Vec<String>,
    /// JSON profile of effects: a curvature_lighting object, or {"materials": {NAME: {...}}}.
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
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
            "--preset must be fast, balanced or accurate, got '{}'",
            a.preset
        ))
    })?;
    let mut o = preset.options();
    if let Some(m) = &a.method {
        o.method = m.parse::<Method>()?;
    }
    if let Some(k) = a.rings {
        o.neighborhood = Neighborhood::Rings(k);
    }
    if let Some(r) = a.radius {
        o.neighborhood = Neighborhood::Radius(r);
    }
    if let Some(x) = a.radius_edges {
        o.neighborhood = Neighborhood::RadiusEdges(x);
    }
    if let Some(d) = a.degree {
        if !(2..=4).contains(&d) {
            bail!("--degree must be 2 (quadric), 3 (cubic jet) or 4 (quartic jet), got {d}");
        }
        o.degree = d;
    }
    if let Some(n) = a.smooth {
        o.smoothing.iterations = n;
    }
    if let Some(n) = &a.normalize {
        o.normalize = n.parse::<Normalize>()?;
    }
    o.principal = a.principal;
    o.validate()?;
    if !(a.weld_tolerance.is_finite() && a.weld_tolerance >= 0.0) {
        bail!("--weld-tolerance must be finite and >= 0");
    }
    Ok(BakeOptions {
        curvature: o,
        preset_name: preset.name().to_string(),
        attribute: a.attribute.clone(),
        pack: a.pack.parse::<Pack>()?,
        morph_targets: a.morph_targets,
        weld_tolerance: a.weld_tolerance,
    })
}

/// Writes `extras.curvature_lighting` into the selected materials (from --effects/--profile).
pub fn apply_effect_flags(doc: &mut Document, a: &BakeArgs) -> Result<Vec<usize>> {
    let mut changed = Vec::new();
    if let Some(p) = &a.profile {
        let text = std::fs::read(p).with_context(|| format!("--profile {}", p.display()))?;
        let v: serde_json::Value =
            serde_json::from_slice(&text).with_context(|| format!("--profile {}", p.display()))?;
        changed.extend(
            materials::apply_profile(&mut doc.json, &v, &a.materials)
                .with_context(|| format!("--profile {}", p.display()))?,
        );
    }
    if let Some(list) = &a.effects {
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

/// A one-line progress bar on stderr, drawn only when stderr is a terminal (and not -q).
///
/// A background thread redraws it every 100 ms after the first half second (small bakes
/// never show it), so a single long mesh still shows elapsed time; the bake itself only
/// stores counters. Cleared when the bake ends.
struct Progress {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    fn new(quiet: bool) -> Progress {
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
                std::thread::sleep(std::time::Duration::from_millis(100));
                let t = start.elapsed().as_secs_f64();
                let n = total.load(Ordering::Relaxed);
                if t < 0.5 || n == 0 || stop.load(Ordering::Relaxed) {
                    continue;
                }
                let d = done.load(Ordering::Relaxed).min(n);
                let width = 30;
                let filled = d * width / n;
                let bar = "#".repeat(filled) + &"-".repeat(width - filled);
                let _ = write!(
                    std::io::stderr(),
                    "\rbaking [{bar}] {d}/{n} mesh groups {t:.1}s"
                );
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
    fn update(&self, done: usize, total: usize) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }
    fn finish(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

pub fn run(a: BakeArgs) -> Result<()> {
    let start = Instant::now();
    let opts = options_from_args(&a)?;
    write::Format::from_path(&a.output)?;
    let mut doc = crate::load::load_input(&a.input, a.allow_external_uris)?;
    let input_file = a.input.display().to_string();
    let changed = apply_effect_flags(&mut doc, &a).with_context(|| input_file.clone())?;
    let mut progress = Progress::new(a.quiet);
    let report = bake::bake(&mut doc, &opts, &mut |d, t| progress.update(d, t));
    progress.finish();
    let mut report = report.with_context(|| input_file.clone())?;
    let mut protected = vec![a.input.clone()];
    protected.extend(write::referenced_files(&doc));
    let notes = write::write(
        &doc,
        &a.output,
        &WriteOptions {
            overwrite_input: a.overwrite_input,
            protected,
        },
    )?;
    report.notes.extend(notes);
    if let Some(rp) = &a.report {
        let mut j = report.to_json();
        j["input"] = serde_json::json!(input_file);
        j["output"] = serde_json::json!(a.output.display().to_string());
        j["materials_set"] = serde_json::json!(changed);
        j["seconds_total"] = serde_json::json!(start.elapsed().as_secs_f64());
        if let Some(peak) = peak_rss_bytes() {
            j["peak_rss_bytes"] = serde_json::json!(peak);
        }
        let mut text = serde_json::to_vec_pretty(&j)?;
        text.push(b'\n');
        write::atomic_write(rp, text).with_context(|| format!("--report {}", rp.display()))?;
    }
    if !a.quiet {
        print_summary(&report, &a, start.elapsed().as_secs_f64());
    }
    Ok(())
}

/// The process's peak resident memory so far (VmHWM in /proc/self/status; Linux only).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn print_summary(r: &Report, a: &BakeArgs, secs: f64) {
    let skipped = r.primitives.len() - r.baked();
    eprintln!(
        "curvbake: baked {} primitive(s), skipped {skipped}, wrote {} in {secs:.2}s",
        r.baked(),
        a.output.display()
    );
    for n in &r.non_uniform_instances {
        eprintln!(
            "curvbake: note: node {} scales mesh {} non-uniformly ({:.4}, {:.4}, {:.4}); curvature is baked in mesh space",
            n.node, n.mesh, n.scale[0], n.scale[1], n.scale[2]
        );
    }
    for n in &r.notes {
        eprintln!("curvbake: note: {n}");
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
