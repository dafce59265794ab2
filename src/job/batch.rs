//! Many bakes at once: expand files, folders and globs into inputs, bake each into an output
//! folder with [`super::bake_file`] (one file per task, in parallel), collect per-file
//! results without stopping at a failure, and summarise them. Each output is written
//! atomically, exactly as a single bake writes it. A [`Shard`] bakes one of N disjoint parts,
//! so independent processes (a job array) can split a library.

use super::{bake_file_in, BakeJob, BakeSettings};
use crate::bake::Report;
use crate::files::{FileId, OutputGuard};
use crate::{bail, Context, Error, Result};
use serde_json::{json, Value};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex};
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

/// The input files `args` stand for, in order, without duplicates (the same file under
/// another spelling or through a link counts once): a file as given; a folder's
/// .gltf/.glb/.obj files (not recursive, sorted); a glob (`*`/`?` in the last component)
/// its matching .gltf/.glb/.obj files, sorted. A folder or glob with no match is an error
/// (a typo should not give an empty, successful batch); so is a missing file.
pub fn expand_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>> {
    Ok(expand_inputs_noting(args)?.0)
}

/// [`expand_inputs`], and the entries of folders and globs with an input's name that are not
/// regular files (FIFOs, folders, dangling links), each with why it was skipped.
pub fn expand_inputs_noting(args: &[PathBuf]) -> Result<(Vec<PathBuf>, Vec<Skipped>)> {
    let mut out: Vec<PathBuf> = Vec::new();
    let mut ids: HashSet<crate::files::FileId> = HashSet::new();
    let mut skipped = Vec::new();
    for a in args {
        let name = a.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let found: Vec<PathBuf> = if name.contains(['*', '?']) {
            let dir = a
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            if dir.to_string_lossy().contains(['*', '?']) {
                crate::bail_usage!(
                    "{}: wildcards only in the file name, not in folders",
                    a.display()
                );
            }
            list_dir(dir, &mut skipped)?
                .into_iter()
                .filter(|p| {
                    p.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| wildcard_match(name, n))
                })
                .collect()
        } else if a.is_dir() {
            list_dir(a, &mut skipped)?
        } else if a.is_file() {
            vec![a.clone()]
        } else {
            crate::bail_io!("{}: no such file or folder", a.display());
        };
        if found.is_empty() {
            bail!("{}: matches no .gltf, .glb or .obj file", a.display());
        }
        for p in found {
            let id = FileId::of(&p)?;
            if ids.insert(id) {
                out.push(p);
            }
        }
    }
    Ok((out, skipped))
}

/// A folder entry named like an input that is not a regular file.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// The entry.
    pub path: PathBuf,
    /// Why: "a folder", "a FIFO, device or socket", "a dangling link".
    pub reason: String,
}

/// The .gltf/.glb/.obj files directly in `dir`, sorted; entries with those names that are
/// not regular files go to `skipped`.
fn list_dir(dir: &Path, skipped: &mut Vec<Skipped>) -> Result<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| Error::io(format!("{}: cannot list: {e}", dir.display())))?;
    let mut v = Vec::new();
    for p in rd.filter_map(|e| e.ok().map(|e| e.path())) {
        if !has_input_extension(&p) {
            continue;
        }
        let reason = match std::fs::metadata(&p) {
            Ok(m) if m.is_file() => {
                v.push(p);
                continue;
            }
            Ok(m) if m.is_dir() => "a folder",
            Ok(_) => "a FIFO, device or socket",
            Err(_) => "a dangling link",
        };
        skipped.push(Skipped {
            path: p,
            reason: reason.into(),
        });
    }
    v.sort();
    skipped.sort_by(|a, b| a.path.cmp(&b.path));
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

/// Part `index` of `count` disjoint parts of a batch (`--shard I/N`, `index` from 0).
///
/// The rule: the expanded inputs are sorted by path (component by component, as [`Path`]
/// compares, so `a/./b` is `a/b`), and the input at position k of that order belongs to shard
/// `k mod count`. So the N shards of one command line are disjoint, their union is the whole
/// batch, and which shard a file lands in does not depend on the order the inputs were given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count`; needs `count >= 1` and `index < count`
    /// ([`crate::ErrorKind::Usage`] otherwise).
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if count == 0 || index >= count {
            crate::bail_usage!(
                "--shard I/N needs N >= 1 and I in 0..N (counted from 0), got {index}/{count}"
            );
        }
        Ok(Shard { index, count })
    }

    /// This shard's number, from 0.
    pub fn index(&self) -> usize {
        self.index
    }

    /// How many shards the batch is split into.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Which of `inputs` (indices into it, ascending) belong to this shard (see [`Shard`]).
    pub fn select(&self, inputs: &[PathBuf]) -> Vec<usize> {
        let mut order: Vec<usize> = (0..inputs.len()).collect();
        order.sort_by(|&a, &b| inputs[a].as_path().cmp(inputs[b].as_path()));
        let mut mine: Vec<usize> = order
            .into_iter()
            .enumerate()
            .filter(|(rank, _)| rank % self.count == self.index)
            .map(|(_, k)| k)
            .collect();
        mine.sort_unstable();
        mine
    }
}

/// `I/N`, e.g. `0/4` .. `3/4`.
impl FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Shard> {
        let parsed = s
            .split_once('/')
            .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((i, n)) => Shard::new(i, n),
            None => crate::bail_usage!("--shard must be I/N (e.g. 0/4, counted from 0), got '{s}'"),
        }
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A batch: every input (files, folders, globs; see [`expand_inputs`]) baked into
/// `out_dir` (see [`output_for`]) with the same settings.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchJob {
    /// Files, folders and globs, expanded in order without duplicates.
    pub inputs: Vec<PathBuf>,
    /// The folder the outputs go to (created if missing).
    pub out_dir: PathBuf,
    /// How to bake every file.
    pub settings: BakeSettings,
    /// Bake only this part of the inputs (`None`: all of them).
    pub shard: Option<Shard>,
    /// Where the caller will write the JSON summary ([`BatchSummary::write`]): checked with
    /// the outputs before any file is baked.
    pub summary: Option<PathBuf>,
}

/// One input's result.
#[derive(Debug, Clone)]
pub struct FileOutcome {
    /// The input file.
    pub input: PathBuf,
    /// Where its output was (or would have been) written.
    pub output: PathBuf,
    /// Wall time of this file's bake, seconds.
    pub seconds: f64,
    /// The bake's report, or why it failed.
    pub result: Result<Report>,
}

/// What a batch did: every input's outcome, in input order.
#[derive(Debug, Clone)]
pub struct BatchSummary {
    /// One per expanded input.
    pub files: Vec<FileOutcome>,
    /// Wall time of the whole batch, seconds.
    pub seconds_total: f64,
    /// The part of the batch this was, if any.
    pub shard: Option<Shard>,
    /// Folder entries named like inputs that were not baked (not regular files).
    pub skipped: Vec<Skipped>,
}

impl BatchSummary {
    /// How many inputs failed.
    pub fn failed(&self) -> usize {
        self.files.iter().filter(|f| f.result.is_err()).count()
    }

    /// The summary as JSON: `inputs`, `ok`, `failed`, `seconds_total`, `shard` (`"I/N"`, only
    /// for a shard), and per file `input`, `output` (if it succeeded), `seconds`, `status`
    /// (`ok`/`failed`), then `baked`, `skipped`, `warnings` or `error`; and `skipped`: folder
    /// entries not baked (`path`, `reason`).
    pub fn to_json(&self) -> Value {
        let files: Vec<Value> = self
            .files
            .iter()
            .map(|f| {
                let mut v = json!({ "input": f.input.display().to_string() });
                if f.result.is_ok() {
                    v["output"] = json!(f.output.display().to_string());
                }
                v["seconds"] = json!(f.seconds);
                match &f.result {
                    Ok(rep) => {
                        v["status"] = json!("ok");
                        v["baked"] = json!(rep.baked());
                        v["skipped"] = json!(rep.primitives.len() - rep.baked());
                        v["warnings"] = json!(rep.warnings);
                    }
                    Err(e) => {
                        v["status"] = json!("failed");
                        v["error"] = json!(e.to_string());
                    }
                }
                v
            })
            .collect();
        let failed = self.failed();
        let mut j = json!({
            "inputs": self.files.len(),
            "ok": self.files.len() - failed,
            "failed": failed,
            "seconds_total": self.seconds_total,
        });
        if let Some(shard) = self.shard {
            j["shard"] = json!(shard.to_string());
        }
        j["files"] = json!(files);
        j["skipped"] = json!(self
            .skipped
            .iter()
            .map(|k| json!({
                "path": k.path.display().to_string(),
                "reason": k.reason,
            }))
            .collect::<Vec<_>>());
        j
    }

    /// [`BatchSummary::to_json`] pretty-printed, with a final newline.
    pub fn to_json_bytes(&self) -> Result<Vec<u8>> {
        let mut text = serde_json::to_vec_pretty(&self.to_json())?;
        text.push(b'\n');
        Ok(text)
    }

    /// Writes the JSON summary to `path` atomically (errors name it as `--summary`).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::gltf::write::atomic_write(path, self.to_json_bytes()?)
            .with_context(|| format!("--summary {}", path.display()))
    }
}

/// The memory a batch's files share: each reserves its estimate and waits while the
/// reservations would exceed the limit. A file needing more than the whole limit is refused
/// before it reserves (see [`crate::memory::check`]), so a reservation is never larger than
/// the limit and every wait ends once the others finish.
pub(crate) struct Budget {
    limit: u64,
    used: Mutex<u64>,
    freed: Condvar,
}

/// Bytes reserved from a [`Budget`], given back when dropped.
pub(crate) struct Reservation<'a> {
    budget: &'a Budget,
    bytes: u64,
}

impl Budget {
    fn new(limit: u64) -> Budget {
        Budget {
            limit,
            used: Mutex::new(0),
            freed: Condvar::new(),
        }
    }

    /// Reserves `bytes` (at most the whole limit), waiting until they fit beside the others.
    pub(crate) fn reserve(&self, bytes: u64) -> Reservation<'_> {
        let bytes = bytes.min(self.limit);
        let mut used = self.used.lock().unwrap_or_else(|e| e.into_inner());
        while *used + bytes > self.limit {
            used = self.freed.wait(used).unwrap_or_else(|e| e.into_inner());
        }
        *used += bytes;
        Reservation {
            budget: self,
            bytes,
        }
    }
}

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        let mut used = self.budget.used.lock().unwrap_or_else(|e| e.into_inner());
        *used -= self.bytes;
        self.budget.freed.notify_all();
    }
}

/// Files smaller than this (bytes) are baked on their worker alone while enough others wait
/// ([`on_workers`]): at 5k-50k vertices a file's parallel loops are short, and handing each
/// to the shared pool from a thread outside it (a wake-up and a wait per loop, about fifty per
/// file) cost the batch more than they saved: 5,700 context switches for 108 files.
const ALONE_BELOW: u64 = 4 << 20;

/// `f(0..n)` on as many threads of their own as rayon has workers, results in index order.
/// Files wait on the memory [`Budget`] here, outside rayon's pool, so a worker waiting in
/// a bake's own parallel loop never picks up another file and blocks on its budget.
///
/// Item k for which `alone(k)` holds runs on its worker's own one-thread pool (its parallel
/// loops inline, no other thread involved) as long as at least as many items as there are
/// workers are still to be taken, so every core has a file; the others, and the last ones,
/// use the shared pool. Outputs do not depend on it (fixed chunks: the same bytes for any
/// thread count).
fn on_workers<T: Send>(
    n: usize,
    alone: impl Fn(usize) -> bool + Sync,
    f: impl Fn(usize) -> T + Sync,
) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let threads = rayon::current_num_threads().clamp(1, n.max(1));
    let mut parts: Vec<(usize, T)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    // Made on first need; one that cannot be made leaves the shared pool.
                    let mut own: Option<Option<rayon::ThreadPool>> = None;
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= n {
                            break mine;
                        }
                        let waiting = n - k - 1;
                        let pool = if threads > 1 && waiting >= threads && alone(k) {
                            own.get_or_insert_with(|| {
                                rayon::ThreadPoolBuilder::new().num_threads(1).build().ok()
                            })
                            .as_ref()
                        } else {
                            None
                        };
                        let result = match pool {
                            Some(pool) => pool.install(|| f(k)),
                            None => f(k),
                        };
                        mine.push((k, result));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
            .collect()
    });
    parts.sort_by_key(|(k, _)| *k);
    parts.into_iter().map(|(_, t)| t).collect()
}

/// Every file the inputs use, by identity: each input, and for a .gltf input the buffers
/// and images its JSON names (read up front; a JSON that does not parse is the bake's error
/// to report). Values: (input index, (path, what it is)).
type Used = HashMap<FileId, Vec<(usize, (PathBuf, String))>>;

fn files_used(inputs: &[PathBuf]) -> Used {
    let mut used = Used::new();
    let mut add = |k: usize, p: PathBuf, what: String| {
        if let Ok(id) = FileId::of(&p) {
            used.entry(id).or_default().push((k, (p, what)));
        }
    };
    for (k, input) in inputs.iter().enumerate() {
        add(k, input.clone(), "the input".into());
        let gltf = input
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
        if let Some(json) = gltf.then(|| crate::gltf::read_json(input).ok()).flatten() {
            let base = crate::files::parent_dir(input);
            for p in crate::gltf::write::referenced_paths(&json, base) {
                add(k, p, format!("a file {} references", input.display()));
            }
        }
    }
    used
}

/// Runs a batch: settings checked once and the inputs expanded before any file is baked (an
/// error there is the batch's `Err`), then every input baked in parallel; a file's failure
/// is its [`FileOutcome::result`], never stopping the others. Two inputs with one output
/// (`a.obj`, `a.glb`) both fail, also when they fall in different shards. With a shard, only
/// its inputs are baked and summarised. `progress(done, total)` is called per finished file.
pub fn run_batch(job: &BatchJob, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<BatchSummary> {
    run_batch_until(job, progress, &|| false)
}

/// [`run_batch`], stopping early: a file not yet started once `cancelled()` returns true is
/// not baked (its outcome says so); files already started finish. For front ends that honour
/// an interrupt between files (the Python package).
pub fn run_batch_until(
    job: &BatchJob,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Result<BatchSummary> {
    let start = Instant::now();
    job.settings.options()?; // setting errors once, before any file
    let (inputs, skipped) = expand_inputs_noting(&job.inputs)?;
    // One scale for every file (`--scale-from`, `--same-scale`), found before any is baked.
    let settings = job.settings.for_batch(&inputs)?;
    let out_dir = &job.out_dir;
    let outputs: Vec<PathBuf> = inputs.iter().map(|i| output_for(i, out_dir)).collect();
    // Per output, the first two inputs mapping to it: a clash is the other one of them.
    let mut owners: HashMap<&Path, (usize, Option<usize>)> = HashMap::new();
    for (k, o) in outputs.iter().enumerate() {
        owners
            .entry(o.as_path())
            .and_modify(|e| {
                e.1.get_or_insert(k);
            })
            .or_insert((k, None));
    }
    let clash = |k: usize| {
        let (first, second) = owners[outputs[k].as_path()];
        Some(if first == k { second? } else { first })
    };
    let used = files_used(&inputs);
    let created = !out_dir.exists();
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Error::io(format!("--out-dir {}: {e}", out_dir.display())))?;
    // The summary may go into the output folder, so it is checked once that exists; a
    // refused summary leaves no folder behind.
    if let Some(p) = &job.summary {
        let mut guard = OutputGuard::default();
        for (_, (path, what)) in used.values().flatten() {
            guard.protect(path, what);
        }
        for o in &outputs {
            guard.protect(o, "an output of this batch");
        }
        if let Err(e) = guard.claim(p, "--summary") {
            if created {
                let _ = std::fs::remove_dir(out_dir);
            }
            return Err(e);
        }
    }
    // An output onto a file another input uses (its own input is `bake_file`'s to judge).
    let taken = |k: usize| {
        let id = FileId::of(&outputs[k]).ok()?;
        used.get(&id)?.iter().find(|(j, _)| *j != k).map(|(_, u)| u)
    };
    // One memory limit for the whole process: files bake in parallel only as far as their
    // estimates fit in it together.
    let budget = job.settings.limit()?.map(|l| Budget::new(l.bytes));
    let selected: Vec<usize> = match job.shard {
        Some(shard) => shard.select(&inputs),
        None => (0..inputs.len()).collect(),
    };
    let done = AtomicUsize::new(0);
    let selected_len = selected.len();
    progress(0, selected_len);
    let files = largest_first(&inputs, &selected, &|k| {
        let t = Instant::now();
        let result = match (clash(k), taken(k)) {
            _ if cancelled() => Err(Error::usage(format!(
                "{}: not baked: the batch was cancelled",
                inputs[k].display()
            ))),
            (Some(j), _) => Err(Error::usage(format!(
                "{}: its output {} is also the output of {}; bake them into different folders",
                inputs[k].display(),
                outputs[k].display(),
                inputs[j].display()
            ))),
            (None, Some((path, what))) => Err(Error::usage(format!(
                "{}: its output {} is {what} '{}'; refusing to overwrite it",
                inputs[k].display(),
                outputs[k].display(),
                path.display()
            ))),
            (None, None) => {
                let single = BakeJob {
                    input: inputs[k].clone(),
                    output: outputs[k].clone(),
                    report: None,
                    settings: settings.clone(),
                };
                bake_file_in(&single, &mut |_, _| {}, budget.as_ref())
            }
        };
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, selected_len);
        FileOutcome {
            input: inputs[k].clone(),
            output: outputs[k].clone(),
            seconds: t.elapsed().as_secs_f64(),
            result,
        }
    });
    Ok(BatchSummary {
        files,
        seconds_total: start.elapsed().as_secs_f64(),
        shard: job.shard,
        skipped,
    })
}

/// Runs `bake(k)` for every index of `selected` and returns the outcomes in `selected`'s
/// order. Scheduling only (outputs do not depend on it): each worker ([`on_workers`]) takes the
/// largest input not yet started (by file size) whenever it finishes one, so the long files
/// start first and the small ones fill in beside them, and no worker idles at the end while
/// another still has a large file ahead of it. A file's own parallel loops run on the shared
/// pool, or inline for a small file while enough others wait ([`ALONE_BELOW`]).
fn largest_first(
    inputs: &[PathBuf],
    selected: &[usize],
    bake: &(dyn Fn(usize) -> FileOutcome + Sync),
) -> Vec<FileOutcome> {
    let size = |k: usize| std::fs::metadata(&inputs[k]).map_or(0, |m| m.len());
    let mut order: Vec<(u64, usize)> = selected.iter().map(|&k| (size(k), k)).collect();
    order.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    // A .gltf's size is its JSON's; its buffers may be large.
    let gltf = |k: usize| {
        let ext = inputs[k].extension();
        ext.is_some_and(|e| e.eq_ignore_ascii_case("gltf"))
    };
    let alone = |i: usize| order[i].0 < ALONE_BELOW && !gltf(order[i].1);
    let outcomes = on_workers(order.len(), alone, |i| bake(order[i].1));
    let mut all: Vec<(usize, FileOutcome)> = order.iter().map(|&(_, k)| k).zip(outcomes).collect();
    all.sort_by_key(|(k, _)| *k);
    all.into_iter().map(|(_, f)| f).collect()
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

    #[test]
    fn shards_split_the_sorted_inputs_round_robin_whatever_their_order() {
        let inputs: Vec<PathBuf> = ["d/c.glb", "a.obj", "d/./a.glb", "b.glb", "d/b.obj"]
            .iter()
            .map(PathBuf::from)
            .collect();
        // Sorted: a.obj, b.glb, d/a.glb, d/b.obj, d/c.glb -> shards 0, 1, 0, 1, 0.
        let zero = Shard::new(0, 2).unwrap().select(&inputs);
        let one = Shard::new(1, 2).unwrap().select(&inputs);
        assert_eq!((zero, one), (vec![0, 1, 2], vec![3, 4]));
        let mut reversed = inputs.clone();
        reversed.reverse();
        let names = |s: &Shard, v: &[PathBuf]| {
            let mut n: Vec<PathBuf> = s.select(v).into_iter().map(|k| v[k].clone()).collect();
            n.sort();
            n
        };
        let s = Shard::new(1, 3).unwrap();
        assert_eq!(names(&s, &inputs), names(&s, &reversed));
        assert_eq!("2/3".parse::<Shard>().unwrap(), Shard::new(2, 3).unwrap());
        for bad in ["3/3", "0/0", "1", "a/2", "-1/2"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert_eq!(e.kind(), crate::ErrorKind::Usage, "{bad}");
        }
    }
}
