//! `curvbake bake IN... --out-dir DIR`: expand files, folders and globs, bake every input in
//! parallel (rayon, one file per task) with [`super::bake::bake_file`], one progress bar over
//! files, per-file errors reported without stopping the others, a JSON summary, exit 1 when
//! any input failed. Each output is written atomically, as a single bake writes it.

use super::bake::{bake_file, BakeArgs, Progress};
use crate::{bail, Result};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Input extensions a folder or glob contributes (case-insensitive).
const EXTENSIONS: [&str; 3] = ["gltf", "glb", "obj"];

fn has_input_extension(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// `*` (any run, also empty) and `?` (one character) match of a file name. Cost: O(n m).
pub fn wildcard_match(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // dp[j]: pattern[..i] matches name[..j].
    let mut dp = vec![false; n.len() + 1];
    dp[0] = true;
    for &pc in &p {
        let mut next = vec![false; n.len() + 1];
        if pc == '*' {
            let mut any = false;
            for j in 0..=n.len() {
                any |= dp[j];
                next[j] = any;
            }
        } else {
            for j in 1..=n.len() {
                next[j] = dp[j - 1] && (pc == '?' || pc == n[j - 1]);
            }
        }
        dp = next;
    }
    dp[n.len()]
}

/// The input files `args` stand for, in order, without duplicates: a file as given; a folder's
/// .gltf/.glb/.obj files (not recursive, sorted); a glob (`*`/`?` in the last component)
/// its matching .gltf/.glb/.obj files, sorted. A folder or glob with no match is an error
/// (a typo should not give an empty, successful batch); so is a missing file.
pub fn expand_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = Vec::new();
    for a in args {
        let name = a.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let mut found: Vec<PathBuf> = if name.contains(['*', '?']) {
            let dir = a
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            if dir.to_string_lossy().contains(['*', '?']) {
                bail!(
                    "{}: wildcards only in the file name, not in folders",
                    a.display()
                );
            }
            list_dir(dir)?
                .into_iter()
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| wildcard_match(name, n))
                })
                .collect()
        } else if a.is_dir() {
            list_dir(a)?
        } else if a.is_file() {
            vec![a.clone()]
        } else {
            bail!("{}: no such file or folder", a.display());
        };
        if found.is_empty() {
            bail!("{}: matches no .gltf, .glb or .obj file", a.display());
        }
        found.retain(|p| !out.contains(p));
        out.extend(found);
    }
    Ok(out)
}

/// The .gltf/.glb/.obj files directly in `dir`, sorted.
fn list_dir(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| crate::Error::new(format!("{}: cannot list: {e}", dir.display())))?;
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && has_input_extension(p))
        .collect();
    v.sort();
    Ok(v)
}

/// Output path of `input` in `out_dir`: `<stem>.gltf` for a .gltf input, `<stem>.glb`
/// otherwise.
pub fn output_for(input: &Path, out_dir: &Path) -> PathBuf {
    let stem = input.file_stem().unwrap_or_default().to_string_lossy();
    let ext = match input.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("gltf") => "gltf",
        _ => "glb",
    };
    out_dir.join(format!("{stem}.{ext}"))
}

/// Runs the batch (see the module docs).
pub fn run(a: &BakeArgs) -> Result<()> {
    let start = Instant::now();
    let out_dir = a.out_dir.clone().expect("batch needs --out-dir");
    if a.report.is_some() {
        bail!("--report is per file; with --out-dir the --summary JSON has every file's result");
    }
    super::bake::options_from_args(a)?; // flag errors once, before any file
    let inputs = expand_inputs(&a.inputs)?;
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| crate::Error::new(format!("--out-dir {}: {e}", out_dir.display())))?;
    let outputs: Vec<PathBuf> = inputs.iter().map(|i| output_for(i, &out_dir)).collect();
    // Two inputs with one stem (a.obj, a.glb) would overwrite each other: both fail.
    let clash = |k: usize| (0..outputs.len()).find(|&j| j != k && outputs[j] == outputs[k]);

    let mut progress = Progress::new(a.quiet, "files");
    let done = AtomicUsize::new(0);
    progress.update(0, inputs.len());
    let results: Vec<(Result<crate::bake::Report>, f64)> = (0..inputs.len())
        .into_par_iter()
        .map(|k| {
            let t = Instant::now();
            let r = match clash(k) {
                Some(j) => Err(crate::Error::new(format!(
                    "{}: its output {} is also the output of {}; bake them into different folders",
                    inputs[k].display(),
                    outputs[k].display(),
                    inputs[j].display()
                ))),
                None => bake_file(a, &inputs[k], &outputs[k], None, &mut |_, _| {}),
            };
            progress.update(done.fetch_add(1, Ordering::Relaxed) + 1, inputs.len());
            (r, t.elapsed().as_secs_f64())
        })
        .collect();
    progress.finish();

    let mut files = Vec::with_capacity(inputs.len());
    let mut failed = 0;
    for (k, (r, secs)) in results.iter().enumerate() {
        let mut f = json!({
            "input": inputs[k].display().to_string(),
            "output": outputs[k].display().to_string(),
            "seconds": secs,
        });
        match r {
            Ok(rep) => {
                f["status"] = json!("ok");
                f["baked"] = json!(rep.baked());
                f["skipped"] = json!(rep.primitives.len() - rep.baked());
                f["warnings"] = json!(rep.warnings);
                if !a.quiet {
                    super::bake::print_summary(rep, a, &outputs[k], *secs);
                }
            }
            Err(e) => {
                failed += 1;
                f["status"] = json!("failed");
                f["error"] = json!(e.to_string());
                f.as_object_mut().map(|o| o.shift_remove("output"));
                eprintln!("curvbake: error: {e}");
            }
        }
        files.push(f);
    }
    let summary: Value = json!({
        "inputs": inputs.len(),
        "ok": inputs.len() - failed,
        "failed": failed,
        "seconds_total": start.elapsed().as_secs_f64(),
        "files": files,
    });
    let mut text = serde_json::to_vec_pretty(&summary)?;
    text.push(b'\n');
    match &a.summary {
        Some(p) => crate::gltf::write::atomic_write(p, text)
            .map_err(|e| e.context(format!("--summary {}", p.display())))?,
        None => {
            use std::io::Write;
            std::io::stdout().write_all(&text)?;
        }
    }
    if failed > 0 {
        bail!(
            "{failed} of {} inputs failed (see the errors above)",
            inputs.len()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_and_output_names() {
        assert!(wildcard_match("*.glb", "a.glb"));
        assert!(wildcard_match("a?c*", "abc.obj"));
        assert!(!wildcard_match("*.glb", "a.gltf"));
        assert!(wildcard_match("*", ""));
        assert!(!wildcard_match("?", ""));
        assert_eq!(
            output_for(Path::new("x/Spot.OBJ"), Path::new("out")),
            PathBuf::from("out/Spot.glb")
        );
        assert_eq!(
            output_for(Path::new("a.gltf"), Path::new("o")),
            PathBuf::from("o/a.gltf")
        );
    }
}
