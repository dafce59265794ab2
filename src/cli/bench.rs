//! `curvbake bench`: argument parsing for the accuracy-vs-time sweep ([`crate::bench`]).

use crate::bench::{self, cases::Surface, settings::Scope, Config};
use crate::{Context, Result};
use std::path::PathBuf;

/// Sweep estimator settings over analytic surfaces; write Markdown, CSV, JSON and SVG plots.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Output directory for bench.md, bench.csv, bench.json and bench-<size>.svg.
    #[arg(long, default_value = "bench/results")]
    pub out: PathBuf,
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
    /// Python with libigl for --speed's peer (default: .venv/bin/python when it exists; `none`
    /// skips the peer).
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// Work folder for --speed's generated GLBs (default: a folder in the system temp dir).
    #[arg(long)]
    pub work: Option<PathBuf>,
    /// Keep --speed's generated GLBs (`<surface>-<size>.glb`) in --work, e.g. to time or
    /// profile one bake by hand; requires --work.
    #[arg(long, requires = "work")]
    pub keep_inputs: bool,
    /// --speed: also measure each mesh with its vertex buffer shuffled (`<surface>-shuffled`),
    /// the cost of a numbering without locality and what the bake's renumbering recovers.
    #[arg(long, requires = "speed")]
    pub shuffled: bool,
}

/// `curvbake bench --speed`.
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
    let script = PathBuf::from("tests/python/speed_peer.py");
    let python = match &args.python {
        Some(p) if p.as_os_str() == "none" => None,
        Some(p) => Some(p.clone()),
        None => Some(PathBuf::from(".venv/bin/python")).filter(|p| p.exists()),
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
        keep_inputs: args.keep_inputs,
        shuffled: args.shuffled,
    };
    let report = with_threads(args.threads, args.quiet, |progress| {
        bench::speed::run(&config, progress)
    })?;
    if args.work.is_none() {
        let _ = std::fs::remove_dir_all(&work);
    }
    for path in bench::speed::write_all(&report?, &args.out)? {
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
        Some(0) => crate::bail!("--threads must be at least 1"),
        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| crate::Error::new(format!("cannot start {n} threads: {e}")))?
            .install(|| f(&mut progress))),
        None => Ok(f(&mut progress)),
    }
}

pub fn run(args: BenchArgs) -> Result<()> {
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
        crate::bail!("invalid --noise {bad}: sigmas must be finite and >= 0");
    }
    if !(args.time_budget.is_finite() && args.time_budget >= 0.0) {
        crate::bail!(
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
    let command: Vec<String> = std::env::args()
        .enumerate()
        .map(|(i, a)| if i == 0 { "curvbake".into() } else { a })
        .collect();
    let report = with_threads(args.threads, args.quiet, |progress| {
        bench::run(&config, command, progress)
    })??;
    for path in bench::report::write_all(&report, &args.out)? {
        println!("{}", path.display());
    }
    Ok(())
}
