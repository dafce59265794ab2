//! `curvbake bake IN... --out-dir DIR`: the flags -> a [`BatchJob`], one call to
//! [`batch::run_batch`] with one progress bar over files, then each file's summary or error,
//! the JSON summary, and exit 1 when any input failed.

use super::bake::{print_summary, BakeArgs, Progress};
use super::out::eline;
use curvbake::job::batch::{self, BatchJob};
use curvbake::{bail, bail_usage, Result};

/// Runs the batch (see the module docs).
pub fn run(a: &BakeArgs) -> Result<()> {
    let Some(out_dir) = a.out_dir.clone() else {
        bail_usage!("a batch needs --out-dir DIR");
    };
    if a.report.is_some() {
        bail_usage!(
            "--report is per file; with --out-dir the --summary JSON has every file's result"
        );
    }
    let job = BatchJob {
        inputs: a.inputs.clone(),
        out_dir,
        settings: a.settings(),
        shard: a.shard,
        summary: a.summary.clone(),
    };
    let mut progress = Progress::new(a.quiet, "files");
    let res = batch::run_batch(&job, &|d, t| progress.update(d, t));
    progress.finish();
    let summary = res?;
    for k in summary.skipped.iter().filter(|_| !a.quiet) {
        eline!(
            "curvbake: note: skipped {}: {}",
            curvbake::error::escape_controls(&k.path.display().to_string()),
            k.reason
        );
    }
    for f in &summary.files {
        match &f.result {
            Ok(rep) if !a.quiet => print_summary(rep, a, &f.output, f.seconds),
            Ok(_) => {}
            Err(e) => eline!("curvbake: error: {e}"),
        }
    }
    match &a.summary {
        Some(p) => summary.write(p)?,
        None => super::out::stdout(&summary.to_json_bytes()?),
    }
    let failed = summary.failed();
    if failed > 0 {
        bail!(
            "{failed} of {} inputs failed (see the errors above)",
            summary.files.len()
        );
    }
    Ok(())
}
