//! `curvbake-bench --speed`: where the time of a whole `.glb` bake goes, against this machine's
//! limits and against libigl.
//!
//! For each analytic surface (geodesic sphere, torus) at each size it writes a plain indexed
//! GLB (f32 POSITION, u32 indices) into a work folder, then
//! 1. times each stage in-process with the same library calls the bake makes: `read` (file ->
//!    Document: read + JSON parse), `decode` (accessors -> f64 positions, triangles), `weld`,
//!    `topology`, `fit` (neighbourhoods + fit + smoothing: [`estimate`]) and `encode`
//!    (the bake's own pack/append/record step, as its report times it, plus serialising and
//!    writing the file);
//! 2. spawns the real binary (`curvbake bake in.glb -o out.glb`, the preset's flags) for the
//!    whole-process wall time (min / median / max) and its peak RSS (`peak_rss_bytes` from
//!    `--report`: VmHWM), and `curvbake --version` for the bare process start;
//! 3. runs libigl `principal_curvature` radius 2 in-process on the same mesh through the Python
//!    peer script (`tests/python/speed_peer.py`), when a Python with libigl is given or found.
//!
//! Limit model (measured on this machine at the start of the run): a memory-bound stage's limit
//! is the bytes it must read and write at the measured copy bandwidth of all threads; the fit's
//! is its Householder flops (`2 m p^2 - 2/3 p^3` per vertex, m rows, p unknowns) at the
//! measured AVX2 multiply-add rate of all threads (no FMA, like the fit). The table states
//! each stage's time over its limit.
//!
//! The one part of `bench` that touches glTF: it measures the whole pipeline.

use super::cases::{self, Surface};
use super::library::{self, BatchRecord, ObjImportRecord};
use super::timing::median;
use curvbake::bake::{self, BakeOptions};
use curvbake::curvature::{estimate, quadric, Inputs, Options, Preset};
use curvbake::gltf::accessor;
use curvbake::gltf::read::{self, ReadOptions};
use curvbake::gltf::write::{self, WriteOptions};
use curvbake::mesh::shapes::relative_error;
use curvbake::mesh::topology::Topology;
use curvbake::mesh::weld::weld_owned;
use curvbake::mesh::TriMesh;
use curvbake::{bail, Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// What to measure.
#[derive(Debug, Clone)]
pub struct SpeedConfig {
    pub sizes: Vec<usize>,
    pub surfaces: Vec<Surface>,
    /// Timed runs per stage and per process (min / median / max reported).
    pub repeats: u32,
    /// Where the GLBs and outputs go (created; files removed at the end).
    pub work: PathBuf,
    /// Python interpreter for the libigl peer (None: not run).
    pub python: Option<PathBuf>,
    /// The peer script (`tests/python/speed_peer.py` of the workspace by default).
    pub peer_script: PathBuf,
    /// The `curvbake` binary whose whole-process time is measured.
    pub curvbake: PathBuf,
    /// The command line of this run, for the report.
    pub command: Vec<String>,
    /// Files of the small-file batch rows (0: no batch rows).
    pub batch_files: usize,
    /// OBJ scans measured by the import rows, after the generated one.
    pub obj_files: Vec<PathBuf>,
    /// Leave each generated GLB in `work` instead of removing it after its measurements.
    pub keep_inputs: bool,
    /// Also measure each mesh with its vertex buffer shuffled (`<surface>-shuffled-<size>`):
    /// what a numbering without locality costs, and what `mesh::order` recovers.
    pub shuffled: bool,
}

/// The presets measured: label, CLI flags, options. `default` is whatever the CLI and
/// [`Options::default`] use, so the bench follows a change of default.
pub fn presets() -> Vec<(&'static str, Vec<&'static str>, Options)> {
    vec![
        ("fast", vec!["--preset", "fast"], Preset::Fast.options()),
        (
            "balanced",
            vec!["--preset", "balanced"],
            Preset::Balanced.options(),
        ),
        ("default", vec![], Options::default()),
    ]
}

/// Machine limits the stages are measured against.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Limits {
    /// Bytes per second a parallel copy moves (read + write counted).
    pub copy_bytes_per_s: f64,
    /// f64 multiply + add per second on all threads (AVX2, no FMA).
    pub flops_per_s: f64,
    pub threads: usize,
}

/// Seconds of one stage: median of the runs, and its limit.
#[derive(Debug, Clone, Serialize)]
pub struct Stage {
    pub name: String,
    pub median_s: f64,
    pub min_s: f64,
    pub limit_s: f64,
    /// What the limit counts.
    pub limit_model: String,
}

/// One (surface, size, preset) measurement.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedRecord {
    pub surface: String,
    pub size: String,
    pub vertices: usize,
    pub triangles: usize,
    pub input_bytes: u64,
    pub preset: String,
    pub stages: Vec<Stage>,
    /// Whole process, `curvbake bake` spawned: min / median / max wall seconds.
    pub process_s: [f64; 3],
    /// `curvbake --version` spawned: median wall seconds (process start and exit).
    pub process_start_s: f64,
    pub peak_rss_bytes: u64,
    /// (peak RSS - input size) / vertices.
    pub rss_bytes_per_vertex: f64,
    /// The core's relative error of this preset on this mesh.
    pub error: f64,
    pub libigl_r2_s: Option<f64>,
    pub libigl_r2_error: Option<f64>,
    /// libigl r2 in-process time over the whole-process median (the ratio).
    pub speedup_vs_libigl: Option<f64>,
}

/// Everything one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedReport {
    pub machine: super::Machine,
    pub command: Vec<String>,
    pub limits: Limits,
    pub records: Vec<SpeedRecord>,
    /// Many small files in one batch process ([`super::library`]).
    pub batch: Vec<BatchRecord>,
    /// The import of OBJ scans ([`super::library`]).
    pub obj_import: Vec<ObjImportRecord>,
    pub notes: Vec<String>,
}

/// Measures the machine's copy bandwidth and multiply-add rate (best of a few runs).
pub fn measure_limits() -> Limits {
    use rayon::prelude::*;
    let threads = rayon::current_num_threads();
    let n = 32 << 20; // 256 MiB of f64, bigger than any cache here
    let src: Vec<f64> = (0..n).into_par_iter().map(|i| i as f64).collect();
    let mut dst = vec![0.0f64; n];
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        dst.par_chunks_mut(1 << 16)
            .zip(src.par_chunks(1 << 16))
            .for_each(|(d, s)| d.copy_from_slice(s));
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&dst);
    let copy_bytes_per_s = (2 * n * 8) as f64 / best;
    let iters = 20_000_000u64;
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        let s: f64 = (0..threads)
            .into_par_iter()
            .map(|k| madd_kernel(iters, k as f64))
            .sum();
        std::hint::black_box(s);
        best = best.min(t.elapsed().as_secs_f64());
    }
    // 32 lanes, one multiply and one add each per iteration.
    let flops_per_s = (threads as u64 * iters * 64) as f64 / best;
    Limits {
        copy_bytes_per_s,
        flops_per_s,
        threads,
    }
}

/// 32 independent multiply-add chains (AVX2 build when available, as the fit uses).
fn madd_kernel(iters: u64, seed: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { madd_kernel_avx2(iters, seed) };
        }
    }
    madd_kernel_impl(iters, seed)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn madd_kernel_avx2(iters: u64, seed: f64) -> f64 {
    madd_kernel_impl(iters, seed)
}

#[inline(always)]
fn madd_kernel_impl(iters: u64, seed: f64) -> f64 {
    let mut a = [0.0f64; 32];
    for (j, x) in a.iter_mut().enumerate() {
        *x = seed + j as f64;
    }
    let (m, c) = (
        std::hint::black_box(0.999_999_9),
        std::hint::black_box(1e-7),
    );
    for _ in 0..iters {
        for x in a.iter_mut() {
            *x = *x * m + c;
        }
    }
    a.iter().sum()
}

/// A minimal valid GLB: one mesh, one indexed TRIANGLES primitive, f32 POSITION with min/max,
/// u32 indices, one node and scene.
pub fn mesh_glb(mesh: &TriMesh) -> Result<Vec<u8>> {
    let mut bin: Vec<u8> =
        Vec::with_capacity(mesh.positions.len() * 12 + mesh.triangles.len() * 12);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &mesh.positions {
        for k in 0..3 {
            let x = p[k] as f32;
            lo[k] = lo[k].min(x);
            hi[k] = hi[k].max(x);
            bin.extend_from_slice(&x.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    for t in &mesh.triangles {
        for &i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "curvbake-bench --speed"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": pos_len, "target": 34962},
            {"buffer": 0, "byteOffset": pos_len, "byteLength": bin.len() - pos_len, "target": 34963}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": mesh.positions.len(), "type": "VEC3",
             "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": mesh.triangles.len() * 3, "type": "SCALAR"}
        ]
    });
    curvbake::gltf::glb::write(&serde_json::to_vec(&json)?, Some(&bin))
}

/// Runs `f` `repeats` times; (median, min) seconds and the last result.
fn timed<T>(repeats: u32, mut f: impl FnMut() -> Result<T>) -> Result<(f64, f64, T)> {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        last = Some(f()?);
        times.push(t.elapsed().as_secs_f64());
    }
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((median(&times), min, last.expect("one run")))
}

/// Runs the whole measurement. `progress` gets one line per finished record.
pub fn run(config: &SpeedConfig, progress: &mut dyn FnMut(&str)) -> Result<SpeedReport> {
    std::fs::create_dir_all(&config.work)
        .with_context(|| format!("cannot create {}", config.work.display()))?;
    let mut machine = super::machine();
    let limits = measure_limits();
    let exe = config.curvbake.clone();
    let mut notes = Vec::new();
    let process_start_s = {
        let mut t = Vec::new();
        for _ in 0..config.repeats.max(3) {
            let s = Instant::now();
            let o = Command::new(&exe)
                .arg("--version")
                .output()
                .with_context(|| format!("cannot run {}", exe.display()))?;
            t.push(s.elapsed().as_secs_f64());
            if !o.status.success() {
                bail!("{} --version failed", exe.display());
            }
        }
        median(&t)
    };
    let mut records = Vec::new();
    for &size in &config.sizes {
        for (surface, shuffle) in config
            .surfaces
            .iter()
            .flat_map(|&s| [(s, false), (s, true)])
            .filter(|&(_, sh)| !sh || config.shuffled)
        {
            let mut case = cases::build(surface, size)?;
            let mesh_name = if shuffle {
                case = shuffled(case);
                format!("{}-shuffled", surface.name())
            } else {
                surface.name().to_string()
            };
            let label = format!("{mesh_name}-{}", super::size_label(size));
            let input = config.work.join(format!("{label}.glb"));
            std::fs::write(&input, mesh_glb(&case.mesh)?)
                .with_context(|| format!("cannot write {}", input.display()))?;
            let peer = run_peer(config, &case, &label, &mut notes)?;
            for (name, flags, opts) in presets() {
                let r = measure_one(config, &limits, &exe, &input, &case, name, &flags, &opts)?;
                let mut r = SpeedRecord {
                    surface: mesh_name.clone(),
                    size: super::size_label(size),
                    process_start_s,
                    libigl_r2_s: peer.map(|p| p.0),
                    libigl_r2_error: peer.map(|p| p.1),
                    ..r
                };
                r.speedup_vs_libigl = peer.map(|p| p.0 / r.process_s[1]);
                progress(&format!(
                    "speed: {label} {name}: process {:.3} s (median), peak {:.0} MB",
                    r.process_s[1],
                    r.peak_rss_bytes as f64 / 1e6
                ));
                records.push(r);
            }
            if !config.keep_inputs {
                let _ = std::fs::remove_file(&input);
            }
        }
    }
    let batch = if config.batch_files > 0 {
        library::batch_rows(config, progress, &mut notes)?
    } else {
        Vec::new()
    };
    let obj_import = library::obj_rows(config, progress, &mut notes)?;
    machine.load_average_end = super::load_average();
    Ok(SpeedReport {
        machine,
        command: config.command.clone(),
        limits,
        records,
        batch,
        obj_import,
        notes,
    })
}

/// `case` with its vertices renumbered by a fixed random permutation
/// ([`curvbake::mesh::shapes::shuffled`]): the same surface, analytic values moved with their
/// vertices.
fn shuffled(mut case: cases::Case) -> cases::Case {
    let (mesh, perm) = curvbake::mesh::shapes::shuffled(&case.mesh, 0x5eed);
    fn moved<T: Copy>(v: &[T], perm: &[u32]) -> Vec<T> {
        let mut out = v.to_vec();
        for (old, &new) in perm.iter().enumerate() {
            out[new as usize] = v[old];
        }
        out
    }
    let a = &mut case.analytic;
    if a.mesh.positions.len() == perm.len() {
        a.mean = moved(&a.mean, &perm);
        a.normals = moved(&a.normals, &perm);
        a.interior = moved(&a.interior, &perm);
        a.mesh.positions = moved(&a.mesh.positions, &perm);
        for t in &mut a.mesh.triangles {
            *t = t.map(|i| perm[i as usize]);
        }
    }
    case.mesh = mesh;
    case
}

/// libigl r2 (seconds, error) on the decoded mesh, through the Python peer script.
fn run_peer(
    config: &SpeedConfig,
    case: &cases::Case,
    label: &str,
    notes: &mut Vec<String>,
) -> Result<Option<(f64, f64)>> {
    let Some(python) = &config.python else {
        return Ok(None);
    };
    let dir = config.work.join(format!("{label}-npy"));
    std::fs::create_dir_all(&dir)?;
    // The mesh as the bake sees it: positions rounded to f32 like the GLB.
    let pos: Vec<f64> = case
        .mesh
        .positions
        .iter()
        .flat_map(|p| p.map(|x| f64::from(x as f32)))
        .collect();
    let tri: Vec<u32> = case.mesh.triangles.iter().flatten().copied().collect();
    let mask: Vec<u8> = case
        .analytic
        .interior
        .iter()
        .map(|&b| u8::from(b))
        .collect();
    super::npy::write(&dir.join("positions.npy"), &pos, &[pos.len() / 3, 3])?;
    super::npy::write(&dir.join("triangles.npy"), &tri, &[tri.len() / 3, 3])?;
    super::npy::write(
        &dir.join("analytic.npy"),
        &case.analytic.mean,
        &[pos.len() / 3],
    )?;
    super::npy::write(&dir.join("mask.npy"), &mask, &[mask.len()])?;
    let out = Command::new(python)
        .arg(&config.peer_script)
        .arg(&dir)
        .arg("--repeats")
        .arg(config.repeats.clamp(1, 3).to_string())
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        notes.push(format!(
            "{label}: libigl peer failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
        return Ok(None);
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).context("libigl peer output")?;
    match (v["seconds"].as_f64(), v["error"].as_f64()) {
        (Some(s), Some(e)) => Ok(Some((s, e))),
        _ => bail!("libigl peer printed no seconds/error: {v}"),
    }
}

/// Stage times in-process and the whole process for one preset.
#[allow(clippy::too_many_arguments)]
fn measure_one(
    config: &SpeedConfig,
    limits: &Limits,
    exe: &Path,
    input: &Path,
    case: &cases::Case,
    preset: &str,
    flags: &[&str],
    opts: &Options,
) -> Result<SpeedRecord> {
    let reps = config.repeats;
    let input_bytes = std::fs::metadata(input)?.len();
    let (read_s, read_min, doc) = timed(reps, || read::load(input, ReadOptions::default()))?;
    let (dec_s, dec_min, (positions, triangles)) = timed(reps, || {
        let p = accessor::decode_vec3(&doc, 0, "POSITION")?;
        let ix = accessor::decode_indices(&doc, 1)?;
        // Mode 4 (TRIANGLES), indices in range by construction.
        // As `gltf::geometry::triangles` makes them (in parallel).
        let t: Vec<[u32; 3]> = {
            use rayon::prelude::*;
            ix.par_chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
        };
        Ok((p, t))
    })?;
    let (weld_s, weld_min, welded) = time_weld(reps, &positions, &triangles)?;
    let mesh = &welded.mesh;
    let (topo_s, topo_min, topo) = timed(reps, || Topology::build(mesh))?;
    let inputs = Inputs {
        topology: Some(&topo),
        normals: &[],
    };
    let (fit_s, fit_min, curv) = timed(reps, || estimate(mesh, opts, inputs).map(|e| e.curvature))?;
    let output = input.with_extension("out.glb");
    let bake_opts = BakeOptions {
        curvature: *opts,
        ..BakeOptions::default()
    };
    // The bake (which re-runs the estimate) is not timed here, only its encode steps.
    let mut enc = Vec::new();
    for _ in 0..reps.max(1) {
        let mut d = doc.clone();
        let report = bake::bake(&mut d, &bake_opts, &mut |_, _| {})?;
        let pack = report.primitives.first().map_or(0.0, |p| p.timings.write);
        let t = Instant::now();
        write::write(
            &d,
            &output,
            &WriteOptions {
                overwrite_input: false,
                protected: vec![input.to_path_buf()],
            },
        )?;
        enc.push(pack + t.elapsed().as_secs_f64());
    }
    let (enc_s, enc_min) = (
        median(&enc),
        enc.iter().copied().fold(f64::INFINITY, f64::min),
    );
    let (v, t) = (mesh.positions.len() as f64, mesh.triangles.len() as f64);
    let bw = limits.copy_bytes_per_s;
    let points: f64 = curv
        .quality
        .iter()
        .map(|q| f64::from(q.points))
        .sum::<f64>()
        / v.max(1.0);
    let p = quadric::unknowns(opts.method.summary().fit.degree.get()) as f64;
    let m = (points - 1.0).max(p);
    let fit_flops = v * (2.0 * m * p * p - 2.0 / 3.0 * p * p * p);
    let out_bytes = std::fs::metadata(&output).map(|m| m.len()).unwrap_or(0) as f64;
    let stage = |name: &str, median_s: f64, min_s: f64, limit_s: f64, model: String| Stage {
        name: name.into(),
        median_s,
        min_s,
        limit_s,
        limit_model: model,
    };
    let stages = vec![
        stage(
            "read",
            read_s,
            read_min,
            2.0 * input_bytes as f64 / bw,
            "copy the file from the page cache".into(),
        ),
        stage(
            "decode",
            dec_s,
            dec_min,
            (input_bytes as f64 + 24.0 * v + 12.0 * t) / bw,
            "read the buffer, write f64 positions + u32 triangles".into(),
        ),
        stage(
            "weld",
            weld_s,
            weld_min,
            (24.0 * v + 4.0 * v + 24.0 * t) / bw,
            "read positions and triangles, write remap and triangles".into(),
        ),
        stage(
            "topology",
            topo_s,
            topo_min,
            (12.0 * t * 3.0 + 8.0 * v + 4.0 * 6.0 * v) / bw,
            "read triangles 3x, write offsets, incidences, neighbours".into(),
        ),
        stage(
            "fit",
            fit_s,
            fit_min,
            fit_flops / limits.flops_per_s,
            format!("Householder flops, {m:.1} rows x {p} unknowns per vertex"),
        ),
        stage(
            "encode",
            enc_s,
            enc_min,
            (input_bytes as f64 + out_bytes) / bw,
            "copy input and write output".into(),
        ),
    ];
    let _ = std::fs::remove_file(&output);
    let (process_s, peak) = time_process(exe, input, &output, flags, reps)?;
    let _ = std::fs::remove_file(&output);
    Ok(SpeedRecord {
        surface: String::new(),
        size: String::new(),
        vertices: mesh.positions.len(),
        triangles: mesh.triangles.len(),
        input_bytes,
        preset: preset.into(),
        stages,
        process_s,
        process_start_s: 0.0,
        peak_rss_bytes: peak,
        rss_bytes_per_vertex: (peak as f64 - input_bytes as f64) / v.max(1.0),
        // Through the remap: the welded numbering may differ from the input's (localize).
        error: relative_error(
            &welded
                .remap
                .iter()
                .map(|&w| curv.mean[w as usize])
                .collect::<Vec<_>>(),
            &case.analytic,
        ),
        libigl_r2_s: None,
        libigl_r2_error: None,
        speedup_vs_libigl: None,
    })
}

/// The weld as the bake runs it (`weld_owned` on the decoded arrays, then
/// `mesh::order::localize`), timed on fresh copies
/// made outside the clock: (median, min) seconds and the last result.
fn time_weld(
    repeats: u32,
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> Result<(f64, f64, curvbake::mesh::weld::Welded)> {
    let mut times = Vec::new();
    let mut welded = None;
    for _ in 0..repeats.max(1) {
        let (p, t) = (positions.to_vec(), triangles.to_vec());
        drop(welded.take());
        let clock = Instant::now();
        let mut w = weld_owned(p, t, 0.0)?;
        // As the bake does: a scattered numbering is renumbered spatially.
        curvbake::mesh::order::localize(&mut w);
        welded = Some(w);
        times.push(clock.elapsed().as_secs_f64());
    }
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    Ok((median(&times), min, welded.expect("one run")))
}

/// Spawns `curvbake bake` `repeats` times: (min, median, max) wall seconds and the largest
/// peak RSS its report gave.
fn time_process(
    exe: &Path,
    input: &Path,
    output: &Path,
    flags: &[&str],
    repeats: u32,
) -> Result<([f64; 3], u64)> {
    let report = output.with_extension("report.json");
    let mut times = Vec::new();
    let mut peak = 0u64;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let o = Command::new(exe)
            .arg("bake")
            .arg(input)
            .arg("-o")
            .arg(output)
            .args(flags)
            .arg("--report")
            .arg(&report)
            .arg("-q")
            .output()
            .context("cannot run curvbake bake")?;
        times.push(t.elapsed().as_secs_f64());
        if !o.status.success() {
            bail!("bake failed: {}", String::from_utf8_lossy(&o.stderr).trim());
        }
        let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report)?)?;
        peak = peak.max(r["peak_rss_bytes"].as_u64().unwrap_or(0));
    }
    let _ = std::fs::remove_file(&report);
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    let max = times.iter().copied().fold(0.0, f64::max);
    Ok(([min, median(&times), max], peak))
}

/// The report as Markdown: one table per record group, stages against limits.
pub fn markdown(r: &SpeedReport) -> String {
    let mut s = format!(
        "# Speed: whole bakes against the machine's limits and libigl\n\n{}\nLimits measured \
         at the start: copy {:.1} GB/s, multiply-add {:.1} GFLOP/s (AVX2, no FMA, all threads).\n\n",
        super::readme::provenance(
            &r.machine.describe(),
            &r.machine.date,
            &r.command.join(" ")
        ),
        r.limits.copy_bytes_per_s / 1e9,
        r.limits.flops_per_s / 1e9
    );
    s += "| mesh | vertices | preset | read | decode | weld | topology | fit | encode | process min / median / max | start | peak RSS (B/vertex over input) | error | libigl r2 (error) | speed-up |\n";
    s += "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
    for x in &r.records {
        let st: Vec<String> = x
            .stages
            .iter()
            .map(|g| {
                format!(
                    "{:.4} ({:.1}x)",
                    g.median_s,
                    g.median_s / g.limit_s.max(1e-12)
                )
            })
            .collect();
        s += &format!(
            "| {}-{} | {} | {} | {} | {:.3} / {:.3} / {:.3} s | {:.3} s | {:.0} MB ({:.0}) | {:.3e} | {} | {} |\n",
            x.surface,
            x.size,
            x.vertices,
            x.preset,
            st.join(" | "),
            x.process_s[0],
            x.process_s[1],
            x.process_s[2],
            x.process_start_s,
            x.peak_rss_bytes as f64 / 1e6,
            x.rss_bytes_per_vertex,
            x.error,
            match (x.libigl_r2_s, x.libigl_r2_error) {
                (Some(t), Some(e)) => format!("{t:.3} s ({e:.3e})"),
                _ => "not run".into(),
            },
            x.speedup_vs_libigl
                .map_or("–".into(), |v| format!("{v:.1}x")),
        );
    }
    s += "\nStage cells: median seconds over the runs (time ÷ the stage's limit). Limits: ";
    if let Some(x) = r.records.first() {
        let models: Vec<String> = x
            .stages
            .iter()
            .map(|g| format!("{}: {}", g.name, g.limit_model))
            .collect();
        s += &models.join("; ");
    }
    s += ".\n";
    s += &library::markdown(&r.batch, &r.obj_import);
    for n in &r.notes {
        s += &format!("\nNote: {n}\n");
    }
    s
}

/// Writes speed.md and speed.json into `dir` (each atomically); returns their paths.
pub fn write_all(r: &SpeedReport, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut out = Vec::new();
    for (name, text) in [
        ("speed.md", markdown(r)),
        ("speed.json", serde_json::to_string_pretty(r)? + "\n"),
    ] {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))?;
        out.push(path);
    }
    Ok(out)
}
