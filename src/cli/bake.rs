//! `curvbake bake INPUT -o OUTPUT [options]`: the flags -> a [`BakeJob`], one call to
//! [`job::bake_file`] (or, with `--out-dir`, [`super::batch`]), the printed summary and the
//! progress bar.

use super::out::eline;
use curvbake::bake::space::SpaceMode;
use curvbake::bake::Report;
use curvbake::curvature::flags::CurvatureFlags;
use curvbake::curvature::{Estimator, Neighborhood, Normalize, Preset, ScaleLength};
use curvbake::error::escape_controls;
use curvbake::gltf::pack::Pack;
use curvbake::job::batch::Shard;
use curvbake::job::{self, BakeJob, BakeSettings, EffectsChoice, Profile};
use curvbake::memory::{self, Limit};
use curvbake::obj::ObjNormals;
use curvbake::shading::effects::Effects;
use curvbake::{bail_usage, Context, Result};
use std::io::{IsTerminal, Write};
use std::num::NonZeroU32;
use std::path::Path;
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
    /// Input .gltf, .glb or .obj; with --out-dir any number of files, folders (their
    /// .gltf/.glb/.obj files) or globs (`*`, `?` in the file name).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Output .glb or .gltf (format by extension; .gltf writes <stem>.<hash8>.bin beside it).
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
    /// Batch: bake only part I of N (I counted from 0): the inputs sorted by path, every
    /// Nth from the Ith, so N runs (a job array) split a library without overlap.
    #[arg(long, value_name = "I/N", requires = "out_dir")]
    pub shard: Option<Shard>,
    /// Batch: write the JSON summary (per file: status, output, error, counts) here instead of
    /// printing it on stdout.
    #[arg(long, value_name = "FILE.json", requires = "out_dir")]
    pub summary: Option<PathBuf>,
    /// Starting option set: auto (default: measures the mesh), fast, balanced or accurate;
    /// flags below override it (with auto: the aspect they name, auto chooses the rest).
    #[arg(long, default_value = "auto")]
    pub preset: Preset,
    /// Estimator: quadric (height-function fit) or cotan (cotangent Laplacian).
    #[arg(long)]
    pub method: Option<Estimator>,
    /// Curvature of the surface at one length scale: LEN in the units of --space, or a
    /// fraction of the bounding-box diagonal with a `d` suffix (`0.01d`). The same scale gives
    /// the same values on every tessellation (LODs, re-exports, noisy scans); `auto` chooses
    /// it from the data per mesh (recorded). --degree 4 fits a quartic jet (less bias on clean
    /// meshes, more noise).
    #[arg(long, value_name = "LEN|Xd|auto", conflicts_with_all = ["method", "rings", "radius", "radius_edges", "smooth"])]
    pub scale: Option<ScaleLength>,
    /// Reuse the length scale recorded in FILE's bake (a baked LOD0, in the units of its
    /// --space), so this mesh is baked at the same scale.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scale", "method", "rings", "radius", "radius_edges", "smooth"])]
    pub scale_from: Option<PathBuf>,
    /// Batch: every input at one scale: that of the first input in path order (--scale Xd
    /// resolved on it, or the scale auto chooses for it); --scale LEN is used as it is.
    #[arg(long, requires = "out_dir")]
    pub same_scale: bool,
    /// The values are FILE's baked curvature at the closest point of its surface (FILE baked
    /// now, at these settings, when it has no bake record): LODs shade exactly like LOD0.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scale_from", "morph_targets"])]
    pub from: Option<PathBuf>,
    /// Neighbourhood of K edge rings for the fit (K >= 1).
    #[arg(long, value_parser = parse_rings, conflicts_with_all = ["radius", "radius_edges"])]
    pub rings: Option<NonZeroU32>,
    /// Neighbourhood ball of radius R in the units of --space (world by default).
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
    /// none (1/units of --space), bbox (times the bounding-box diagonal) or length=L.
    #[arg(long)]
    pub normalize: Option<Normalize>,
    /// Custom attribute name (must start with '_').
    #[arg(long, default_value = "_CURVATURE")]
    pub attribute: String,
    /// Where the values go: custom, texcoord:N, color:r|g|b|a, color1 (COLOR_1, fixed
    /// scale-free 16-bit code) or portable (color1 + float _CURVATURE_SF).
    #[arg(long, default_value = "custom")]
    pub pack: Pack,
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
    pub space: SpaceMode,
    /// OBJ input: NORMAL for faces without `vn`: auto (area-weighted, split at `s` smoothing
    /// groups or at --obj-crease-angle) or none.
    #[arg(long, default_value = "auto", value_name = "auto|none")]
    pub obj_normals: ObjNormals,
    /// OBJ input: faces meeting at more than this angle (degrees) keep a hard edge.
    #[arg(long, default_value_t = curvbake::obj::DEFAULT_CREASE_DEGREES, value_name = "DEG")]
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
    #[arg(long, value_name = "LIST", value_parser = parse_effects)]
    pub effects: Option<EffectsChoice>,
    /// With --effects auto: the light rig to calibrate under (sun-sky, overcast, studio).
    #[arg(long, default_value = "sun-sky", value_name = "RIG")]
    pub rig: curvbake::lighting::rig::Rig,
    /// With --effects auto: albedo of the one-bounce reference (Lambertian).
    #[arg(long, default_value_t = curvbake::lighting::DEFAULT_ALBEDO)]
    pub albedo: f64,
    /// Material (index or exact name) that --effects/--profile apply to; repeatable. Default: all.
    #[arg(long = "material", value_name = "NAME_OR_INDEX")]
    pub materials: Vec<String>,
    /// JSON profile of effects: a curvature_lighting object, or {"materials": {NAME: {...}}}.
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
    /// Memory the bake may use, e.g. 8G (default: the machine's available memory; also
    /// CURVBAKE_MAX_MEMORY). A bake estimated to need more is refused before it allocates.
    #[arg(long, value_name = "SIZE", value_parser = memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Print per-primitive details.
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

/// `--rings K`: at least one ring.
fn parse_rings(s: &str) -> std::result::Result<NonZeroU32, String> {
    s.parse()
        .map_err(|_| format!("neighbourhood rings must be an integer >= 1, got '{s}'"))
}

/// `--effects`: `auto`, or a non-empty comma list of effects.
fn parse_effects(list: &str) -> Result<EffectsChoice> {
    if list.trim() == "auto" {
        return Ok(EffectsChoice::Auto);
    }
    let e = Effects::from_list(list).context("--effects")?;
    if e.is_empty() {
        bail_usage!("--effects '{list}' names no effect");
    }
    Ok(EffectsChoice::Set(e))
}

impl BakeArgs {
    /// The bake settings the flags stand for (the job's own checks run when it starts).
    pub fn settings(&self) -> BakeSettings {
        let neighborhood = match (self.rings, self.radius, self.radius_edges) {
            (Some(k), _, _) => Some(Neighborhood::Rings(k)),
            (_, Some(r), _) => Some(Neighborhood::Radius(r)),
            (_, _, Some(x)) => Some(Neighborhood::RadiusEdges(x)),
            _ => None,
        };
        let obj_normals = match self.obj_normals {
            ObjNormals::Auto { .. } => ObjNormals::Auto {
                crease_degrees: self.obj_crease_angle,
            },
            ObjNormals::None => ObjNormals::None,
        };
        BakeSettings {
            preset: self.preset,
            curvature: CurvatureFlags {
                method: self.method,
                scale: self.scale,
                neighborhood,
                degree: self.degree,
                smooth: self.smooth,
                normalize: self.normalize,
                principal: self.principal,
            },
            attribute: self.attribute.clone(),
            pack: self.pack,
            replace_vertex_colors: self.replace_vertex_colors,
            morph_targets: self.morph_targets,
            weld_tolerance: self.weld_tolerance,
            space: self.space,
            obj_normals,
            allow_external_uris: self.allow_external_uris,
            overwrite_input: self.overwrite_input,
            effects: self.effects,
            materials: self.materials.clone(),
            profile: self.profile.clone().map(Profile::File),
            rig: self.rig,
            albedo: self.albedo,
            max_memory: self.max_memory.map(|bytes| Limit {
                bytes,
                source: "--max-memory".into(),
            }),
            family: job::Family {
                from: self.from.clone(),
                scale_from: self.scale_from.clone(),
                same_scale: self.same_scale,
            },
        }
    }
}

/// A one-line progress bar on stderr, drawn only when stderr is a terminal (and not -q).
///
/// A background thread redraws it every 100 ms after the first half second (small bakes
/// never show it), so a single long mesh still shows elapsed time; the bake itself only
/// stores counters. Cleared when the bake ends.
pub struct Progress {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    pub fn new(quiet: bool, unit: &'static str) -> Progress {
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
    pub fn update(&self, done: usize, total: usize) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(done, Ordering::Relaxed);
    }
    pub fn finish(&mut self) {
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
        (_, Some(_)) => bail_usage!(
            "{} inputs given: several inputs need --out-dir DIR instead of -o",
            a.inputs.len()
        ),
        (_, None) => bail_usage!("give -o OUTPUT or --out-dir DIR"),
    };
    let job = BakeJob {
        input,
        output,
        report: a.report.clone(),
        settings: a.settings(),
    };
    let mut progress = Progress::new(a.quiet, "mesh groups");
    let res = job::bake_file(&job, &mut |d, t| progress.update(d, t));
    progress.finish();
    let report = res?;
    if !a.quiet {
        print_summary(&report, &a, &job.output, start.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Prints what a bake did (stderr): counts, notes, warnings, and with -v every primitive.
pub fn print_summary(r: &Report, a: &BakeArgs, output: &Path, secs: f64) {
    let skipped = r.primitives.len() - r.baked();
    eline!(
        "curvbake: baked {} primitive(s), skipped {skipped}, wrote {} in {secs:.2}s",
        r.baked(),
        escape_controls(&output.display().to_string())
    );
    for n in &r.non_uniform_instances {
        eline!(
            "curvbake: note: node {} scales mesh {} non-uniformly ({:.4}, {:.4}, {:.4}); its curvature is baked in mesh units",
            n.node, n.mesh, n.scale[0], n.scale[1], n.scale[2]
        );
    }
    for n in &r.notes {
        eline!("curvbake: note: {}", escape_controls(n));
    }
    for w in &r.warnings {
        eline!("curvbake: warning: {w}");
    }
    if a.verbose > 0 {
        for p in &r.primitives {
            match &p.skipped {
                Some(why) => eline!("  mesh {} primitive {}: skipped ({why})", p.mesh, p.primitive),
                None => eline!(
                    "  mesh {} primitive {}: {} vertices ({} welded in group), H in [{:.4}, {:.4}], median {:.4}, fallbacks {:?}",
                    p.mesh, p.primitive, p.vertices, p.welded_vertices, p.stats.min, p.stats.max, p.stats.p50, p.fallbacks
                ),
            }
        }
    }
}
