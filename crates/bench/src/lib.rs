//! Accuracy against time: sweeps estimator settings over the core's analytic surfaces.
//!
//! [`run`] builds each analytic surface near each requested size (clean and with noise along
//! the true normal), runs every [`settings::Setting`] through [`curvbake::curvature::estimate`]
//! a few times, and records the core's error metric against the analytic mean curvature
//! with the median wall time per vertex. [`report`] writes the result as Markdown, CSV, JSON
//! and SVG plots; [`export`] writes the exact meshes (and selected estimates) as `.npy` so
//! Python peers are scored on the same input in the same run.
//!
//! Depends on `mesh` (shapes, noise, error metric) and `curvature` only; knows nothing about
//! file formats other than its own outputs. Never writes outside the directories it is given.

pub mod cases;
pub mod export;
pub mod invariance;
pub mod library;
pub mod npy;
pub mod pareto;
pub mod plot;
pub mod readme;
pub mod report;
pub mod settings;
pub mod speed;
pub mod timing;

use cases::{Case, Surface};
use curvbake::curvature::{estimate, Fallback, Inputs, Options};
use curvbake::Result;
use serde::Serialize;
use settings::{Scope, Setting};
use std::path::PathBuf;

/// The workspace root (this crate is `crates/bench`): where the results, fixtures, Python
/// peers and venv of the defaults are. A developer tool's path, never a shipped binary's.
pub fn workspace() -> PathBuf {
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .nth(2)
        .unwrap_or(manifest)
        .to_path_buf()
}

/// What to sweep.
#[derive(Debug, Clone)]
pub struct Config {
    /// Target vertex counts; each surface is built at the resolution nearest to each.
    pub sizes: Vec<usize>,
    pub surfaces: Vec<Surface>,
    /// Noise sigmas as multiples of the mean edge length (0 = clean).
    pub noise_levels: Vec<f64>,
    /// Settings grid for sizes up to `large_above`.
    pub scope: Scope,
    /// Sizes above this many vertices run [`Scope::Large`] (unless `scope` is Quick).
    pub large_above: usize,
    /// Most timed runs per setting (the median is reported).
    pub repeats: u32,
    /// Stop repeating a setting once its runs took this many seconds (at least one run).
    pub time_budget: f64,
    /// Seed of the normal noise (the same seed gives the same meshes).
    pub seed: u64,
    /// Write every mesh (and the estimates of `export_settings`) here as `.npy`.
    pub export_dir: Option<PathBuf>,
    pub export_settings: Vec<String>,
    /// Run only these setting ids (from the full grid, at every size); empty = the scopes.
    pub only: Vec<String>,
}

/// The machine and thread count the figures were measured with.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    pub cpu: String,
    pub logical_cores: usize,
    /// Rayon threads the estimator ran on.
    pub threads: usize,
    pub os: String,
    pub curvbake_version: String,
    /// When the run started, UTC (`YYYY-MM-DD HH:MM UTC`).
    pub date: String,
    /// /proc/loadavg (1, 5, 15 min) when the run started and when it ended: other processes
    /// competing for the cores inflate the times, and this says how much there were.
    pub load_average_start: String,
    pub load_average_end: String,
}

impl Machine {
    /// One line for a report: CPU, cores, threads, OS, curvbake version and load averages.
    pub fn describe(&self) -> String {
        format!(
            "{} ({} logical cores, {} threads, {}), curvbake {}; load average {} at the start, {} \
             at the end",
            self.cpu,
            self.logical_cores,
            self.threads,
            self.os,
            self.curvbake_version,
            self.load_average_start,
            self.load_average_end
        )
    }
}

/// The current time, UTC, as `YYYY-MM-DD HH:MM UTC` (civil date from days since the epoch,
/// Hinnant's algorithm; no time-zone database needed).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_date(secs)
}

/// [`utc_now`] for `secs` seconds after 1970-01-01 00:00 UTC.
pub fn utc_date(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let (hh, mm) = ((secs % 86_400) / 3600, (secs % 3600) / 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {hh:02}:{mm:02} UTC")
}

/// The first three fields of /proc/loadavg, or `unknown`.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".into())
}

/// One (size, surface, noise, setting) measurement.
#[derive(Debug, Clone, Serialize)]
pub struct Record {
    /// Requested size label, e.g. `10k`.
    pub size: String,
    pub surface: String,
    /// Noise sigma in mean edge lengths.
    pub noise: f64,
    pub vertices: usize,
    /// Vertices the error is measured on (interior of open patches).
    pub evaluated: usize,
    pub setting: String,
    pub method: String,
    pub degree: u8,
    pub neighborhood: String,
    pub gaussian: bool,
    pub refit: bool,
    pub smoothing: u32,
    pub robust: bool,
    pub error: f64,
    pub error_p95: f64,
    /// Median wall time per vertex, nanoseconds.
    pub ns_per_vertex: f64,
    pub seconds_median: f64,
    /// Every timed run, seconds.
    pub seconds: Vec<f64>,
    pub threads: usize,
    /// Vertices whose quality record says they fell back (any reason but `None`).
    pub fallbacks: usize,
    /// On the Pareto front of its (size, surface, noise) group.
    pub pareto: bool,
}

/// A setting over the surfaces of one (size, noise) group.
///
/// Errors are geometric means: relative errors differ by orders of magnitude between
/// surfaces (the saddle's small mean |H| inflates its relative error), and an arithmetic
/// mean would rank settings by the saddle alone.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    pub size: String,
    pub noise: f64,
    pub setting: String,
    pub surfaces: usize,
    pub geomean_error: f64,
    pub geomean_error_p95: f64,
    pub max_error: f64,
    /// Mean over the surfaces of the median time per vertex.
    pub ns_per_vertex: f64,
    /// On the Pareto front of its (size, noise) group.
    pub pareto: bool,
}

/// A setting as listed in the JSON output.
#[derive(Debug, Clone, Serialize)]
pub struct SettingInfo {
    pub id: String,
    /// The options in Rust debug notation (complete and unambiguous).
    pub options: String,
}

/// Everything one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub machine: Machine,
    /// The command line that produced it.
    pub command: Vec<String>,
    pub repeats_note: String,
    pub surfaces: Vec<String>,
    pub settings: Vec<SettingInfo>,
    pub records: Vec<Record>,
    pub summary: Vec<SummaryRow>,
}

/// `10k`, `1M`, `2500` for a vertex count.
pub fn size_label(n: usize) -> String {
    if n >= 1_000_000 && n % 1_000_000 == 0 {
        format!("{}M", n / 1_000_000)
    } else if n >= 1000 && n % 1000 == 0 {
        format!("{}k", n / 1000)
    } else {
        n.to_string()
    }
}

/// Parses `10k`, `100K`, `1m`, `2500` into a vertex count.
pub fn parse_size(text: &str) -> Result<usize> {
    let t = text.trim().to_ascii_lowercase();
    let (digits, factor) = if let Some(d) = t.strip_suffix('k') {
        (d, 1_000)
    } else if let Some(d) = t.strip_suffix('m') {
        (d, 1_000_000)
    } else {
        (t.as_str(), 1)
    };
    match digits.parse::<usize>() {
        Ok(n) if n > 0 => Ok(n * factor),
        _ => curvbake::bail!(
            "invalid size {text:?}: expected a vertex count like 10k, 100k, 1M or 2500"
        ),
    }
}

/// Machine description for the report (CPU model from /proc/cpuinfo where available).
pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    Machine {
        cpu,
        logical_cores: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        threads: rayon::current_num_threads(),
        os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
        curvbake_version: env!("CARGO_PKG_VERSION").into(),
        date: utc_now(),
        load_average_start: load_average(),
        load_average_end: String::new(),
    }
}

/// Runs the sweep. `progress` receives one line per finished mesh (for stderr).
///
/// Requires at least one size, surface and noise level. Errors from mesh generation or the
/// estimator are returned with the case named. Cost: the sum of all timed estimates.
pub fn run(
    config: &Config,
    command: Vec<String>,
    progress: &mut dyn FnMut(&str),
) -> Result<Report> {
    if config.sizes.is_empty() || config.surfaces.is_empty() || config.noise_levels.is_empty() {
        curvbake::bail!("bench needs at least one size, surface and noise level");
    }
    let mut machine = machine();
    let mut records = Vec::new();
    let mut all_settings: Vec<Setting> = Vec::new();
    let mut export_cases = Vec::new();
    for &size in &config.sizes {
        let scope = if !config.only.is_empty() {
            Scope::Full
        } else if config.scope != Scope::Quick && size > config.large_above {
            Scope::Large
        } else {
            config.scope
        };
        let list: Vec<Setting> = settings::settings(scope)
            .into_iter()
            .filter(|s| config.only.is_empty() || config.only.contains(&s.id))
            .collect();
        if let Some(missing) = config
            .only
            .iter()
            .find(|id| !list.iter().any(|s| &s.id == *id))
        {
            curvbake::bail!(
                "unknown setting id {missing:?} in --only (see `settings` in bench.json)"
            );
        }
        for s in &list {
            if !all_settings.iter().any(|a| a.id == s.id) {
                all_settings.push(s.clone());
            }
        }
        let repeats = config.repeats;
        for &surface in &config.surfaces {
            let clean = cases::build(surface, size)?;
            for &noise in &config.noise_levels {
                let case = clean.with_noise(noise, config.seed)?;
                let started = std::time::Instant::now();
                let mut exported = Vec::new();
                for setting in &list {
                    let (record, values) = measure(&case, setting, size, config, machine.threads)?;
                    if config.export_dir.is_some() && config.export_settings.contains(&setting.id) {
                        exported.push((setting.id.clone(), values));
                    }
                    records.push(record);
                }
                if let Some(dir) = &config.export_dir {
                    export_cases.push(export::write_case(
                        dir,
                        &size_label(size),
                        &case,
                        &exported,
                    )?);
                }
                progress(&format!(
                    "bench: {} {} ({} vertices) {}: {} settings x <= {repeats} runs in {:.1} s",
                    size_label(size),
                    surface.name(),
                    case.mesh.vertex_count(),
                    report::noise_label(noise),
                    list.len(),
                    started.elapsed().as_secs_f64()
                ));
            }
        }
    }
    machine.load_average_end = load_average();
    mark_record_fronts(&mut records);
    let summary = summarize(&records);
    if let Some(dir) = &config.export_dir {
        export::write_manifest(dir, &export_cases)?;
    }
    Ok(Report {
        machine,
        command,
        repeats_note: format!(
            "up to {} runs (fewer once a setting's runs took {} s; at least 1)",
            config.repeats, config.time_budget
        ),
        surfaces: config
            .surfaces
            .iter()
            .map(|s| s.name().to_string())
            .collect(),
        settings: all_settings
            .iter()
            .map(|s| SettingInfo {
                id: s.id.clone(),
                options: format!("{:?}", s.options),
            })
            .collect(),
        records,
        summary,
    })
}

/// Times one setting on one case and scores it. Returns the record and the estimated values.
fn measure(
    case: &Case,
    setting: &Setting,
    size: usize,
    config: &Config,
    threads: usize,
) -> Result<(Record, Vec<f64>)> {
    let o: &Options = &setting.options;
    let (curv, seconds) = timing::time_runs(config.repeats, config.time_budget, || {
        estimate(&case.mesh, o, Inputs::default()).map(|e| e.curvature)
    })
    .map_err(|e| {
        e.context(format!(
            "bench {} {} noise {}: setting {}",
            size_label(size),
            case.surface.name(),
            case.noise,
            setting.id
        ))
    })?;
    let median = timing::median(&seconds);
    let n = case.mesh.vertex_count();
    let (error, error_p95) = case.errors(&curv.mean);
    let m = o.method.summary();
    let record = Record {
        size: size_label(size),
        surface: case.surface.name().into(),
        noise: case.noise,
        vertices: n,
        evaluated: case.evaluated(),
        setting: setting.id.clone(),
        method: m.estimator.to_string(),
        degree: m.fit.degree.get(),
        neighborhood: m.fit.neighborhood.to_string(),
        gaussian: m.fit.gaussian_weights,
        refit: m.fit.refit,
        smoothing: m.smoothing.iterations,
        robust: m.smoothing.robust,
        error,
        error_p95,
        ns_per_vertex: median / n.max(1) as f64 * 1e9,
        seconds_median: median,
        seconds,
        threads,
        fallbacks: curv
            .quality
            .iter()
            .filter(|q| q.fallback != Fallback::None)
            .count(),
        pareto: false,
    };
    Ok((record, curv.mean))
}

/// Sets `pareto` on each record: front of its (size, surface, noise) group.
fn mark_record_fronts(records: &mut [Record]) {
    let mut groups: Vec<(String, String, f64)> = Vec::new();
    for r in records.iter() {
        let k = (r.size.clone(), r.surface.clone(), r.noise);
        if !groups.contains(&k) {
            groups.push(k);
        }
    }
    for (size, surface, noise) in groups {
        let idx: Vec<usize> = (0..records.len())
            .filter(|&i| {
                records[i].size == size
                    && records[i].surface == surface
                    && records[i].noise == noise
            })
            .collect();
        let pts: Vec<(f64, f64)> = idx
            .iter()
            .map(|&i| (records[i].ns_per_vertex, records[i].error))
            .collect();
        for (k, on) in pareto::pareto_front(&pts).into_iter().enumerate() {
            records[idx[k]].pareto = on;
        }
    }
}

/// `exp(mean(ln x))`; 0 if any value is 0, NaN when empty.
pub fn geometric_mean(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v.ln();
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).exp()
    }
}

/// Geometric-mean errors over surfaces per (size, noise, setting), with the (size, noise) Pareto front.
pub fn summarize(records: &[Record]) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = Vec::new();
    for r in records {
        if rows
            .iter()
            .any(|s| s.size == r.size && s.noise == r.noise && s.setting == r.setting)
        {
            continue;
        }
        let group: Vec<&Record> = records
            .iter()
            .filter(|q| q.size == r.size && q.noise == r.noise && q.setting == r.setting)
            .collect();
        let k = group.len() as f64;
        rows.push(SummaryRow {
            size: r.size.clone(),
            noise: r.noise,
            setting: r.setting.clone(),
            surfaces: group.len(),
            geomean_error: geometric_mean(group.iter().map(|q| q.error)),
            geomean_error_p95: geometric_mean(group.iter().map(|q| q.error_p95)),
            max_error: group
                .iter()
                .map(|q| q.error)
                .fold(f64::NEG_INFINITY, f64::max),
            ns_per_vertex: group.iter().map(|q| q.ns_per_vertex).sum::<f64>() / k,
            pareto: false,
        });
    }
    let mut groups: Vec<(String, f64)> = Vec::new();
    for r in &rows {
        if !groups.contains(&(r.size.clone(), r.noise)) {
            groups.push((r.size.clone(), r.noise));
        }
    }
    for (size, noise) in groups {
        let idx: Vec<usize> = (0..rows.len())
            .filter(|&i| rows[i].size == size && rows[i].noise == noise)
            .collect();
        let pts: Vec<(f64, f64)> = idx
            .iter()
            .map(|&i| (rows[i].ns_per_vertex, rows[i].geomean_error))
            .collect();
        for (k, on) in pareto::pareto_front(&pts).into_iter().enumerate() {
            rows[idx[k]].pareto = on;
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_print() {
        assert_eq!(parse_size("10k").unwrap(), 10_000);
        assert_eq!(parse_size("1M").unwrap(), 1_000_000);
        assert_eq!(parse_size("2500").unwrap(), 2500);
        assert!(parse_size("0").is_err() && parse_size("ten").is_err() && parse_size("k").is_err());
        assert_eq!(size_label(100_000), "100k");
        assert_eq!(size_label(1_000_000), "1M");
        assert_eq!(size_label(2500), "2500");
    }

    #[test]
    fn geometric_mean_of_errors() {
        assert!((geometric_mean([0.01, 1.0].into_iter()) - 0.1).abs() < 1e-15);
        assert_eq!(geometric_mean([0.0, 5.0].into_iter()), 0.0);
        assert!(geometric_mean(std::iter::empty()).is_nan());
    }

    #[test]
    fn utc_dates_are_civil_dates() {
        assert_eq!(utc_date(0), "1970-01-01 00:00 UTC");
        assert_eq!(utc_date(951_782_400 + 3600 + 120), "2000-02-29 01:02 UTC");
        assert_eq!(utc_date(1_798_761_540), "2026-12-31 23:59 UTC");
    }
}
