//! `bench/README.md` from `bench/results`: a fixed introduction, then every `*.md` file of the
//! results folder as one section, verbatim apart from its headings moved one level down and its
//! relative links pointed into `results/`.
//!
//! A section states where, when and how it was measured: exactly one line starting with
//! `Machine:` (or `- Machine:`), a date (`YYYY-MM-DD`) and the command (in a code span or block);
//! a file without them is an error naming it. The bench's own writers emit the list
//! [`provenance`] writes; a measurement made elsewhere becomes a hand-written
//! `bench/results/<name>.md` that states the same.

use curvbake::{bail, Context, Result};
use std::path::Path;

/// What the README says before the sections: what the folder holds, how each part is made.
const INTRO: &str = include_str!("readme_intro.md");

/// Sections shown first, in this order; every other `*.md` follows by file name.
const FIRST: [&str; 3] = ["bench.md", "peers.md", "speed.md"];

/// The provenance list every section carries: machine, UTC date, the command (in backticks).
pub fn provenance(machine: &str, date: &str, command: &str) -> String {
    format!("- Machine: {machine}\n- Date: {date}\n- Command: `{command}`\n")
}

/// The README text for the results folder `results`: the introduction, then each section.
///
/// Fails when the folder cannot be listed, a section cannot be read or lacks (or repeats) a
/// provenance line. Deterministic: the same folder gives the same bytes.
pub fn generate(results: &Path) -> Result<String> {
    let mut names = Vec::new();
    let entries =
        std::fs::read_dir(results).with_context(|| format!("cannot list {}", results.display()))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", results.display()))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") && !name.starts_with('.') {
            names.push(name);
        }
    }
    names.sort_by_key(|n| {
        (
            FIRST.iter().position(|f| f == n).unwrap_or(FIRST.len()),
            n.clone(),
        )
    });
    let mut out = String::from(INTRO);
    for name in &names {
        let path = results.join(name);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        check_provenance(&text).with_context(|| path.display())?;
        out.push('\n');
        out += &format!("<!-- from results/{name} -->\n");
        out += &as_section(text.trim_end());
        out.push('\n');
    }
    Ok(out)
}

/// Writes `text` to `path` through a temporary file in the same folder, renamed into place.
pub fn write(path: &Path, text: &str) -> Result<()> {
    let name = path
        .file_name()
        .map_or("README.md".into(), |n| n.to_string_lossy());
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
}

/// `text` names its machine on exactly one line, and has a date and a command.
fn check_provenance(text: &str) -> Result<()> {
    let rule = "a section states its machine once, its date (YYYY-MM-DD) and its command";
    let machines = text
        .lines()
        .filter(|l| l.starts_with("Machine:") || l.starts_with("- Machine:"))
        .count();
    if machines != 1 {
        bail!("{machines} `Machine:` lines: {rule}");
    }
    if !has_date(text) {
        bail!("no date: {rule}");
    }
    if !text.contains('`') {
        bail!("no command in backticks: {rule}");
    }
    Ok(())
}

/// True when `text` holds `YYYY-MM-DD` (digits and dashes in that pattern).
fn has_date(text: &str) -> bool {
    let b = text.as_bytes();
    let pattern = b"dddd-dd-dd";
    b.windows(pattern.len()).any(|w| {
        w.iter().zip(pattern).all(|(&c, &p)| {
            if p == b'd' {
                c.is_ascii_digit()
            } else {
                c == p
            }
        })
    })
}

/// `text` as a section of the README one folder up: outside code fences, every ATX heading one
/// level deeper (`#` -> `##`) and every relative link target (`](x.md)`, `](x.svg)`) prefixed
/// with `results/`.
fn as_section(text: &str) -> String {
    let mut fenced = false;
    let mut out = String::with_capacity(text.len() + 64);
    for line in text.lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        }
        if fenced {
            out += line;
        } else {
            if line.starts_with('#') {
                out.push('#');
            }
            out += &relink(line);
        }
        out.push('\n');
    }
    out
}

/// `line` with each relative Markdown link target moved into `results/`.
fn relink(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut rest = line;
    while let Some(at) = rest.find("](") {
        out += &rest[..at + 2];
        rest = &rest[at + 2..];
        let target = &rest[..rest.find(')').unwrap_or(rest.len())];
        let absolute = target.starts_with('#') || target.starts_with('/') || target.contains("://");
        if !target.is_empty() && !absolute {
            out += "results/";
        }
    }
    out += rest;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn machine_date_and_command_must_be_stated() {
        let ok = format!(
            "# t\n\n{}\n| a |\n",
            provenance("cpu", "2026-01-01", "x --y")
        );
        assert!(check_provenance(&ok).is_ok());
        let err = |t: &str| check_provenance(t).unwrap_err().to_string();
        assert!(err(&ok.replace("- Date: 2026-01-01\n", "")).contains("no date"));
        let twice = format!("{ok}{}", provenance("cpu", "2026-01-02", "z"));
        assert!(err(&twice).contains("2 `Machine:` lines"));
        assert!(err("# t\n\nMachine: cpu. Measured 2026-01-01 by hand.\n").contains("no command"));
        assert!(check_provenance("# t\n\nMachine: cpu. Measured 2026-01-01 with `x`.\n").is_ok());
    }

    #[test]
    fn headings_move_down_and_links_into_results_outside_code_fences_only() {
        let t = as_section("# A\ntext # not\n```sh\n# comment ![x](y.svg)\n```\n## B");
        assert_eq!(
            t,
            "## A\ntext # not\n```sh\n# comment ![x](y.svg)\n```\n### B\n"
        );
        let t = as_section("see [a](a.md), ![p](p.svg), [w](https://x.org/a), [h](#top)");
        assert_eq!(
            t,
            "see [a](results/a.md), ![p](results/p.svg), [w](https://x.org/a), [h](#top)\n"
        );
    }

    #[test]
    fn sections_follow_the_intro_in_order_and_unstated_ones_are_refused() {
        let dir = std::env::temp_dir().join(format!("curvbake-readme-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = provenance("cpu", "2026-01-01", "c");
        std::fs::write(dir.join("a-notes.md"), format!("# Notes\n\n{p}")).unwrap();
        std::fs::write(dir.join("speed.md"), format!("# Speed\n\n{p}")).unwrap();
        std::fs::write(
            dir.join("bench.md"),
            format!("# Sweep\n\n{p}![plot](bench-10k.svg)\n"),
        )
        .unwrap();
        std::fs::write(dir.join("bench.csv"), "x").unwrap();
        let text = generate(&dir).unwrap();
        assert!(text.starts_with(INTRO));
        let at = |s: &str| text.find(s).unwrap_or_else(|| panic!("{s} missing"));
        assert!(at("## Sweep") < at("](results/bench-10k.svg)"));
        assert!(at("](results/bench-10k.svg)") < at("## Speed"));
        assert!(at("## Speed") < at("## Notes"));
        std::fs::write(dir.join("b.md"), "# No provenance\n").unwrap();
        let err = generate(&dir).unwrap_err().to_string();
        assert!(
            err.contains("b.md") && err.contains("0 `Machine:`"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
