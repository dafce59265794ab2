//! `curvbake-bench`: the developer benchmarks of curvbake (accuracy against time, `--speed`) and
//! the `bench/README.md` generator (`readme`). Not shipped: its defaults name paths of this
//! workspace.

use clap::{Parser, Subcommand};
use curvbake::{Context, Result};
use curvbake_bench::{self as bench, cases::Surface, settings::Scope, Config};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "curvbake-bench",
    version,
    about = "Sweep curvbake's estimator settings over analytic surfaces (accuracy against time), \
             or time whole bakes (--speed); `readme` writes bench/README.md from bench/results",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    bench: BenchArgs,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Write bench/README.md from the sections in bench/results (or check it is up to date).
    Readme(ReadmeArgs),
    /// Invariance rows: decimations and noisy copies of real meshes; triangulations,
    /// decimations, noise and an f32 offset of an analytic surface; Pearson and p95 |H| ratio
    /// against the finest mesh for the default bake, `--scale auto` (with its scale ratio) and
    /// one shared `--scale` (Markdown on stdout).
    Invariance(InvarianceArgs),
}

#[derive(clap::Args, Debug)]
struct InvarianceArgs {
    /// OBJ meshes (default: the workspace's fixtures/real-meshes/*.obj).
    meshes: Vec<PathBuf>,
    /// Python with pymeshlab for the quadric decimations (default: the workspace's
    /// .venv/bin/python when it exists; `none` skips those rows).
    #[arg(long)]
    python: Option<PathBuf>,
    /// Leave out the analytic rows.
    #[arg(long)]
    no_analytic: bool,
}

#[derive(clap::Args, Debug)]
struct ReadmeArgs {
    /// The results folder whose `*.md` sections are included (default: the workspace's).
    #[arg(long)]
    results: Option<PathBuf>,
    /// The README written (default: the workspace's bench/README.md).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write nothing; fail when the README differs from what would be written.
    #[arg(long)]
    check: bool,
}

/// Sweep estimator settings over analytic surfaces; write Markdown, CSV, JSON and SVG plots.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Output directory for bench.md, bench.csv, bench.json and bench-<size>.svg (default: the
    /// workspace's bench/results).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Target vertex counts, comma separated (10k, 100k, 1M, 2500).
    /// Default 10k,100k,1M; with --quick 2k.
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<String>>,
    /// Surfaces, comma separated: sphere, ellipsoid, torus, cylinder, saddle (default all).
    #[arg(long, value_delimiter = ',')]
    pub surfaces: Option<Vec<String>>,
    /// Noise sigmas along the true normal in mean edge lengths, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "0,0.05,0.2")]
    pub noise: Vec<f64>,
    /// Small grid, small meshes, one run each: for tests and CI.
    #[arg(long)]
    pub quick: bool,
    /// Sizes above this many vertices run only the presets, quadric 2-ring and cotan (plain
    /// and with 20 smoothing steps).
    #[arg(long, default_value = "300k")]
    pub full_grid_up_to: String,
    /// Most timed runs per setting (the median is reported). Default 5; 1 with --quick.
    #[arg(long)]
    pub repeats: Option<u32>,
    /// Seconds after which a setting is not run again (it always runs at least once).
    #[arg(long, default_value_t = 2.0)]
    pub time_budget: f64,
    /// Worker threads for the estimator (default: all logical cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Seed of the normal noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also write every mesh, its analytic H and selected estimates as .npy files here.
    #[arg(long)]
    pub export_meshes: Option<PathBuf>,
    /// Setting ids whose estimates --export-meshes writes (default: presets, 2-ring, cotan).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "preset-fast,preset-balanced,preset-accurate,quadric-d2-rings2,cotan"
    )]
    pub export_settings: Vec<String>,
    /// Run only these setting ids (comma separated, e.g. quadric-d2-rings2,preset-fast) at every size.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// No progress lines on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    /// Speed instead of accuracy: per-stage times of whole `.glb` bakes against this machine's
    /// limits, whole-process time and peak memory of the real binary, libigl r=2 in the same
    /// run; writes speed.md and speed.json to --out. Default sizes 10k,100k,1M; surfaces
    /// sphere,torus.
    #[arg(long)]
    pub speed: bool,
    /// Python with libigl for --speed's peer (default: the workspace's .venv/bin/python when it
    /// exists; `none` skips the peer).
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// --speed's peer script (default: the workspace's tests/python/speed_peer.py).
    #[arg(long)]
    pub peer_script: Option<PathBuf>,
    /// The `curvbake` binary --speed times (default: `curvbake` beside this binary).
    #[arg(long)]
    pub curvbake: Option<PathBuf>,
    /// Work folder for --speed's generated GLBs (default: a folder in the system temp dir).
    #[arg(long)]
    pub work: Option<PathBuf>,
    /// Keep --speed's generated GLBs (`<surface>-<size>.glb`) in --work, e.g. to time or
    /// profile one bake by hand; requires --work.
    #[arg(long, requires = "work")]
    pub keep_inputs: bool,
    /// --speed: files of the small-file batch rows (5k-20k vertices each, as OBJ and as GLB,
    /// one `curvbake bake DIR --out-dir` process); 0 skips them.
    #[arg(long, default_value_t = 108)]
    pub batch_files: usize,
    /// --speed: an OBJ scan for the import rows (repeatable), after the generated one.
    #[arg(long = "obj", value_name = "FILE.obj")]
    pub obj_files: Vec<PathBuf>,
    /// --speed: also measure each mesh with its vertex buffer shuffled (`<surface>-shuffled`),
    /// the cost of a numbering without locality and what the bake's renumbering recovers.
    #[arg(long, requires = "speed")]
    pub shuffled: bool,
}

/// The `curvbake` binary beside this one (`target/<profile>/curvbake`).
fn sibling_curvbake() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot find the curvbake-bench binary")?;
    let path = exe.with_file_name(format!("curvbake{}", std::env::consts::EXE_SUFFIX));
    if !path.is_file() {
        curvbake::bail!(
            "{} not found: build it (cargo build --release --bin curvbake) or pass --curvbake",
            path.display()
        );
    }
    Ok(path)
}

/// `curvbake-bench --speed`.
fn run_speed(args: &BenchArgs) -> Result<()> {
    let sizes = args
        .sizes
        .clone()
        .unwrap_or_else(|| vec!["10k".into(), "100k".into(), "1M".into()])
        .iter()
        .map(|s| bench::parse_size(s))
        .collect::<Result<Vec<_>>>()?;
    let surfaces = match &args.surfaces {
        Some(list) => list
            .iter()
            .map(|s| Surface::parse(s))
            .collect::<Result<Vec<_>>>()?,
        None => vec![Surface::Sphere, Surface::Torus],
    };
    let script = args
        .peer_script
        .clone()
        .unwrap_or_else(|| bench::workspace().join("tests/python/speed_peer.py"));
    let python = match &args.python {
        Some(p) if p.as_os_str() == "none" => None,
        Some(p) => Some(p.clone()),
        None => Some(bench::workspace().join(".venv/bin/python")).filter(|p| p.exists()),
    };
    let python = python.filter(|_| script.exists());
    let work = args.work.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("curvbake-speed-{}", std::process::id()))
    });
    let config = bench::speed::SpeedConfig {
        sizes,
        surfaces,
        repeats: args.repeats.unwrap_or(5).max(1),
        work: work.clone(),
        python,
        peer_script: script,
        curvbake: match &args.curvbake {
            Some(p) => p.clone(),
            None => sibling_curvbake()?,
        },
        keep_inputs: args.keep_inputs,
        shuffled: args.shuffled,
        command: command_line(),
        batch_files: args.batch_files,
        obj_files: args.obj_files.clone(),
    };
    let report = with_threads(args.threads, args.quiet, |progress| {
        bench::speed::run(&config, progress)
    })?;
    if args.work.is_none() {
        let _ = std::fs::remove_dir_all(&work);
    }
    for path in bench::speed::write_all(&report?, &out_dir(args))? {
        println!("{}", path.display());
    }
    Ok(())
}

/// Runs `f` with a progress printer (silent with `quiet`) on `threads` worker threads (`None`:
/// rayon's global pool); `Some(0)` and a pool that cannot start are errors.
fn with_threads<T: Send>(
    threads: Option<usize>,
    quiet: bool,
    f: impl FnOnce(&mut dyn FnMut(&str)) -> T + Send,
) -> Result<T> {
    let mut progress = |line: &str| {
        if !quiet {
            eprintln!("{line}");
        }
    };
    match threads {
        Some(0) => curvbake::bail!("--threads must be at least 1"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| curvbake::Error::new(format!("cannot start {n} threads: {e}")))?
            .install(|| f(&mut progress))),
        None => Ok(f(&mut progress)),
    }
}

/// This process's arguments, the program named `curvbake-bench`.
fn command_line() -> Vec<String> {
    std::env::args()
        .enumerate()
        .map(|(i, a)| if i == 0 { "curvbake-bench".into() } else { a })
        .collect()
}

/// `--out`, or the workspace's bench/results.
fn out_dir(args: &BenchArgs) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| bench::workspace().join("bench/results"))
}

/// `curvbake-bench readme`.
fn run_readme(a: &ReadmeArgs) -> Result<()> {
    let results = a
        .results
        .clone()
        .unwrap_or_else(|| bench::workspace().join("bench/results"));
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| bench::workspace().join("bench/README.md"));
    let text = bench::readme::generate(&results)?;
    if a.check {
        let now = std::fs::read_to_string(&out).with_context(|| out.display())?;
        if now != text {
            curvbake::bail!(
                "{} is not what `curvbake-bench readme` writes from {}: regenerate it",
                out.display(),
                results.display()
            );
        }
        return Ok(());
    }
    bench::readme::write(&out, &text)?;
    println!("{}", out.display());
    Ok(())
}

/// `curvbake-bench invariance`.
fn run_invariance(a: &InvarianceArgs) -> Result<()> {
    let mut meshes = a.meshes.clone();
    if meshes.is_empty() {
        let dir = bench::workspace().join("fixtures/real-meshes");
        for e in std::fs::read_dir(&dir).with_context(|| dir.display())? {
            let p = e.with_context(|| dir.display())?.path();
            if p.extension().is_some_and(|x| x == "obj") {
                meshes.push(p);
            }
        }
        meshes.sort();
    }
    let python = match &a.python {
        Some(p) if p.as_os_str() == "none" => None,
        Some(p) => Some(p.clone()),
        None => bench::invariance::default_python(),
    };
    let py = python.as_deref();
    let mut rows = Vec::new();
    for path in &meshes {
        let mesh = bench::invariance::read_obj(path)?;
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        eprintln!("invariance: {name}");
        rows.extend(bench::invariance::mesh_rows(&name, &mesh, py)?);
    }
    if !a.no_analytic {
        eprintln!("invariance: the analytic ellipsoid");
        rows.extend(bench::invariance::analytic_rows(py)?);
    }
    print!("{}", bench::invariance::markdown(&rows));
    if !a.no_analytic {
        let acc = bench::invariance::accuracy_rows()?;
        print!("\n{}", bench::invariance::accuracy_markdown(&acc));
    }
    Ok(())
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Readme(a)) => run_readme(a),
        Some(Command::Invariance(a)) => run_invariance(a),
        None => run(cli.bench),
    };
    if let Err(e) = result {
        eprintln!("curvbake-bench: error: {e}");
        std::process::exit(1);
    }
}

fn run(args: BenchArgs) -> Result<()> {
    if args.speed {
        return run_speed(&args);
    }
    let sizes = match &args.sizes {
        Some(list) => list.clone(),
        None if args.quick => vec!["2k".into()],
        None => vec!["10k".into(), "100k".into(), "1M".into()],
    };
    let sizes = sizes
        .iter()
        .map(|s| bench::parse_size(s))
        .collect::<Result<Vec<_>>>()?;
    let surfaces = match &args.surfaces {
        Some(list) => list
            .iter()
            .map(|s| Surface::parse(s))
            .collect::<Result<Vec<_>>>()?,
        None => Surface::ALL.to_vec(),
    };
    if let Some(bad) = args.noise.iter().find(|n| !n.is_finite() || **n < 0.0) {
        curvbake::bail!("invalid --noise {bad}: sigmas must be finite and >= 0");
    }
    if !(args.time_budget.is_finite() && args.time_budget >= 0.0) {
        curvbake::bail!(
            "invalid --time-budget {}: seconds must be finite and >= 0",
            args.time_budget
        );
    }
    let config = Config {
        sizes,
        surfaces,
        noise_levels: args.noise.clone(),
        scope: if args.quick {
            Scope::Quick
        } else {
            Scope::Full
        },
        large_above: bench::parse_size(&args.full_grid_up_to).context("--full-grid-up-to")?,
        repeats: args
            .repeats
            .unwrap_or(if args.quick { 1 } else { 5 })
            .max(1),
        time_budget: args.time_budget,
        seed: args.seed,
        export_dir: args.export_meshes.clone(),
        export_settings: args.export_settings.clone(),
        only: args.only.clone(),
    };
    let command = command_line();
    let report = with_threads(args.threads, args.quiet, |progress| {
        bench::run(&config, command, progress)
    })??;
    for path in bench::report::write_all(&report, &out_dir(&args))? {
        println!("{}", path.display());
    }
    Ok(())
}
