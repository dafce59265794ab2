//! Writes a benchmark [`Report`] as Markdown, CSV, JSON and SVG plots.

use super::plot::{render_svg, Plot, PlotPoint, Series};
use super::{Record, Report, SummaryRow};
use curvbake::{Context, Result};
use std::collections::BTreeSet;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// CSV columns, in order (one row per [`Record`]).
pub const CSV_HEADER: &str = "size,surface,noise,vertices,evaluated,setting,method,degree,neighborhood,gaussian,refit,smoothing,robust,error,error_p95,ns_per_vertex,seconds_median,repeats,threads,fallbacks,pareto";

/// Writes `bench.md`, `bench.csv`, `bench.json` and one `bench-<size>.svg` per size into
/// `dir` (created if missing). Returns the paths written. Each file is written to a
/// temporary name and renamed, so a failure leaves no half-written result.
pub fn write_all(report: &Report, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut files = vec![
        ("bench.md".to_string(), markdown(report)),
        ("bench.csv".to_string(), csv(&report.records)),
        (
            "bench.json".to_string(),
            serde_json::to_string_pretty(report)? + "\n",
        ),
    ];
    for size in sizes(report) {
        files.push((
            format!("bench-{size}.svg"),
            render_svg(&plot(report, &size)),
        ));
    }
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(&name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
        written.push(path);
    }
    Ok(written)
}

/// Size labels in the order they were run.
fn sizes(report: &Report) -> Vec<String> {
    let mut seen = BTreeSet::new();
    report
        .records
        .iter()
        .filter(|r| seen.insert(r.size.clone()))
        .map(|r| r.size.clone())
        .collect()
}

fn noise_levels(rows: &[&SummaryRow]) -> Vec<f64> {
    let mut levels: Vec<f64> = Vec::new();
    for r in rows {
        if !levels.contains(&r.noise) {
            levels.push(r.noise);
        }
    }
    levels.sort_by(f64::total_cmp);
    levels
}

/// `clean` or `σ=0.05` (sigma as a multiple of the mean edge length).
pub fn noise_label(noise: f64) -> String {
    if noise == 0.0 {
        "clean".into()
    } else {
        format!("noise σ={noise}·edge")
    }
}

/// One CSV row per record, header first; fields never contain commas (ids are `[a-z0-9.-]`).
pub fn csv(records: &[Record]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in records {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:e},{:e},{:.3},{:e},{},{},{},{}",
            r.size,
            r.surface,
            r.noise,
            r.vertices,
            r.evaluated,
            r.setting,
            r.method,
            r.degree,
            r.neighborhood,
            r.gaussian,
            r.refit,
            r.smoothing,
            r.robust,
            r.error,
            r.error_p95,
            r.ns_per_vertex,
            r.seconds_median,
            r.seconds.len(),
            r.threads,
            r.fallbacks,
            r.pareto
        );
    }
    s
}

/// The Markdown report: how it was measured, then per size a settings x noise table
/// (geometric-mean error over the surfaces, `*` = on that noise level's Pareto front) and a per-surface table
/// of the presets and the 2-ring fit.
pub fn markdown(report: &Report) -> String {
    let m = &report.machine;
    let mut s = String::new();
    let _ = writeln!(s, "# Accuracy against time\n");
    let _ = writeln!(
        s,
        "{}",
        super::readme::provenance(&m.describe(), &m.date, &report.command.join(" "))
    );
    let _ = writeln!(
        s,
        "Error: the core's metric sqrt(mean((|h| - |H|)^2)) / mean(|H|) against the analytic mean curvature \
         (interior vertices of open patches); p95: 95th percentile of ||h| - |H|| / mean(|H|). \
         Time: median wall time of {} of the whole `estimate` call (topology, neighbourhoods, fit, smoothing), \
         divided by the vertex count. Noise: Gaussian displacement along the true normal, σ in mean edge lengths.\n",
        report.repeats_note
    );
    for size in sizes(report) {
        let rows: Vec<&SummaryRow> = report.summary.iter().filter(|r| r.size == size).collect();
        let levels = noise_levels(&rows);
        let counts: Vec<String> = {
            let mut seen = BTreeSet::new();
            report
                .records
                .iter()
                .filter(|r| r.size == size && seen.insert(r.surface.clone()))
                .map(|r| format!("{} {}", r.surface, r.vertices))
                .collect()
        };
        let _ = writeln!(s, "## {size} vertices ({})\n", counts.join(", "));
        let _ = write!(s, "| setting | ns/vertex |");
        for &n in &levels {
            let _ = write!(s, " error {} | p95 |", noise_label(n));
        }
        let _ = writeln!(s);
        let _ = write!(s, "|---|---:|");
        for _ in &levels {
            let _ = write!(s, "---:|---:|");
        }
        let _ = writeln!(s);
        let mut settings: Vec<&str> = Vec::new();
        for r in &rows {
            if !settings.contains(&r.setting.as_str()) {
                settings.push(&r.setting);
            }
        }
        for setting in settings {
            let of = |n: f64| rows.iter().find(|r| r.setting == setting && r.noise == n);
            let ns = levels
                .iter()
                .filter_map(|&n| of(n))
                .map(|r| r.ns_per_vertex)
                .sum::<f64>()
                / levels.iter().filter(|&&n| of(n).is_some()).count().max(1) as f64;
            let _ = write!(s, "| `{setting}` | {ns:.0} |");
            for &n in &levels {
                match of(n) {
                    Some(r) => {
                        let star = if r.pareto { "*" } else { "" };
                        let _ = write!(
                            s,
                            " {}{star} | {} |",
                            sig(r.geomean_error),
                            sig(r.geomean_error_p95)
                        );
                    }
                    None => {
                        let _ = write!(s, " – | – |");
                    }
                }
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "\n`*` on the Pareto front of its noise level (no other setting is both faster and more accurate). \
             Errors are geometric means over the surfaces; ns/vertex is the mean over surfaces and noise levels.\n"
        );
        // Per-surface detail for the settings users actually pick.
        let detail: Vec<&Record> = report
            .records
            .iter()
            .filter(|r| {
                r.size == size
                    && (r.setting.starts_with("preset-") || r.setting == "quadric-d2-rings2")
            })
            .collect();
        if !detail.is_empty() {
            let _ = writeln!(s, "Per surface (presets and quadric 2-ring):\n");
            let _ = write!(s, "| setting | surface | ns/vertex |");
            for &n in &levels {
                let _ = write!(s, " {} |", noise_label(n));
            }
            let _ = writeln!(s);
            let _ = writeln!(s, "|---|---|---:|{}", "---:|".repeat(levels.len()));
            let mut keys: Vec<(String, String)> = Vec::new();
            for r in &detail {
                let k = (r.setting.clone(), r.surface.clone());
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
            for (setting, surface) in keys {
                let of = |n: f64| {
                    detail
                        .iter()
                        .find(|r| r.setting == setting && r.surface == surface && r.noise == n)
                };
                let ns = of(levels[0]).map(|r| r.ns_per_vertex).unwrap_or(f64::NAN);
                let _ = write!(s, "| `{setting}` | {surface} | {ns:.0} |");
                for &n in &levels {
                    let _ = write!(
                        s,
                        " {} |",
                        of(n).map(|r| sig(r.error)).unwrap_or("–".into())
                    );
                }
                let _ = writeln!(s);
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s, "![error against time, {size}](bench-{size}.svg)\n");
        oracle_table(&mut s, report, &size);
    }
    s
}

/// Target of the auto preset against the oracle: at most this ratio...
pub const ORACLE_RATIO: f64 = 1.5;
/// ...or at most this absolute error.
pub const ORACLE_ABSOLUTE: f64 = 0.002;

/// Per (surface, noise): the oracle (the best non-preset setting of the grid that ran) against
/// the default `auto`.
pub fn oracle_rows(report: &Report, size: &str) -> Vec<OracleRow> {
    let mut out: Vec<OracleRow> = Vec::new();
    for r in report.records.iter().filter(|r| r.size == size) {
        if out
            .iter()
            .any(|o| o.surface == r.surface && o.noise == r.noise)
        {
            continue;
        }
        let group: Vec<&Record> = report
            .records
            .iter()
            .filter(|q| q.size == size && q.surface == r.surface && q.noise == r.noise)
            .collect();
        let auto = group.iter().find(|q| q.setting == "preset-auto");
        let best = group
            .iter()
            .filter(|q| !q.setting.starts_with("preset-"))
            .min_by(|a, b| a.error.total_cmp(&b.error));
        if let (Some(a), Some(b)) = (auto, best) {
            out.push(OracleRow {
                surface: r.surface.clone(),
                noise: r.noise,
                auto: a.error,
                auto_ns: a.ns_per_vertex,
                oracle: b.error,
                oracle_setting: b.setting.clone(),
                met: a.error <= ORACLE_RATIO * b.error || a.error <= ORACLE_ABSOLUTE,
            });
        }
    }
    out
}

/// One row of [`oracle_rows`].
#[derive(Debug, Clone)]
pub struct OracleRow {
    pub surface: String,
    pub noise: f64,
    pub auto: f64,
    pub auto_ns: f64,
    pub oracle: f64,
    pub oracle_setting: String,
    /// auto <= 1.5 x oracle, or <= 0.2 % absolute.
    pub met: bool,
}

fn oracle_table(s: &mut String, report: &Report, size: &str) {
    let rows = oracle_rows(report, size);
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "Default (`auto`) against the oracle (the best setting of the grid above for that mesh); \
         target: auto <= {ORACLE_RATIO} x oracle or <= {ORACLE_ABSOLUTE} absolute.\n"
    );
    let _ = writeln!(
        s,
        "| surface | noise | auto | oracle | oracle setting | auto / oracle | auto ns/vertex | target |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---|---:|---:|---|");
    for r in &rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | `{}` | {:.2} | {:.0} | {} |",
            r.surface,
            r.noise,
            sig(r.auto),
            sig(r.oracle),
            r.oracle_setting,
            r.auto / r.oracle.max(f64::MIN_POSITIVE),
            r.auto_ns,
            if r.met { "met" } else { "**missed**" }
        );
    }
    let met = rows.iter().filter(|r| r.met).count();
    let _ = writeln!(s, "\n{met} of {} cases meet the target.\n", rows.len());
}

/// Three significant digits, e.g. `0.00126`, `0.314`, `12.3`.
pub fn sig(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// The error-vs-time plot of one size: one series per noise level, summary rows as points.
pub fn plot(report: &Report, size: &str) -> Plot {
    let rows: Vec<&SummaryRow> = report.summary.iter().filter(|r| r.size == size).collect();
    let series = noise_levels(&rows)
        .into_iter()
        .map(|n| Series {
            label: noise_label(n),
            points: rows
                .iter()
                .filter(|r| r.noise == n)
                .map(|r| PlotPoint {
                    x: r.ns_per_vertex,
                    y: r.geomean_error,
                    name: format!(
                        "{} ({}): error {}, {:.0} ns/vertex",
                        r.setting,
                        noise_label(n),
                        sig(r.geomean_error),
                        r.ns_per_vertex
                    ),
                    front: r.pareto,
                    tag: r
                        .setting
                        .strip_prefix("preset-")
                        .map(str::to_string)
                        .or_else(|| (r.setting == "cotan").then(|| "cotan".to_string())),
                })
                .collect(),
        })
        .collect();
    Plot {
        title: format!(
            "curvbake: error against time, {size} vertices (geometric mean over {} surfaces)",
            report.surfaces.len()
        ),
        x_label: format!(
            "time per vertex (ns, {} threads, log scale)",
            report.machine.threads
        ),
        y_label: "relative error of |H| (log scale)".into(),
        series,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_keeps_three_significant_digits() {
        assert_eq!(sig(0.0012634), "0.00126");
        assert_eq!(sig(0.31415), "0.314");
        assert_eq!(sig(12.345), "12.3");
        assert_eq!(sig(1234.5), "1234");
        assert_eq!(sig(0.0), "0");
    }

    #[test]
    fn csv_header_matches_row_width() {
        let cols = CSV_HEADER.split(',').count();
        assert_eq!(cols, 21);
    }
}
