//! `curvbake-bench --speed`'s rows for baking a library: many small files in one batch process,
//! and the OBJ import of one large scan, each beside libigl reading the same files in one
//! Python process (`speed_peer.py --files`), in the same run.
//!
//! Batch: `files` analytic meshes of 5k-20k vertices (sizes log-spaced, surfaces in turn),
//! written once as OBJ and once as plain GLB; one `curvbake bake DIR --out-dir OUT` process
//! per format. The same meshes merged into one file (each moved apart, so nothing welds)
//! give the cost of those vertices without the per-file work: per-file overhead =
//! (batch - merged) / files.
//!
//! OBJ import: `load::load_input` in-process (read + parse + the glTF document), as MB/s of the
//! file, and the whole `curvbake bake` process; libigl's `read_triangle_mesh` and its read +
//! `principal_curvature` on the same file.
//!
//! Beside each wall time, the CPU seconds (user + system, all threads) of the same work: on a
//! shared machine other processes stretch wall times by their load, CPU seconds much less, so
//! the CPU ratio against libigl is the steadier one (on an idle machine curvbake's wall time is
//! lower than its CPU time by up to the core count, libigl's loop runs on one core).

use super::cases::{self, Surface};
use super::speed::{mesh_glb, SpeedConfig};
use super::timing::median;
use curvbake::mesh::TriMesh;
use curvbake::{bail, Context, Result};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Smallest and largest vertex count of the batch's files.
const BATCH_SIZES: (f64, f64) = (5_000.0, 20_000.0);

/// Vertices of the generated OBJ scan (about 20 MB with normals).
const SCAN_VERTICES: usize = 150_000;

/// The presets the library rows bake with: label and flags.
const PRESETS: [(&str, &[&str]); 2] = [("fast", &["--preset", "fast"]), ("default", &[])];

/// One batch of small files baked by one process.
#[derive(Debug, Clone, Serialize)]
pub struct BatchRecord {
    /// `obj` or `glb`.
    pub format: String,
    pub preset: String,
    pub files: usize,
    pub vertices: usize,
    pub bytes: u64,
    /// `curvbake bake DIR --out-dir OUT`: min / median / max wall seconds.
    pub process_s: [f64; 3],
    pub files_per_s: f64,
    /// Median process seconds per vertex, microseconds.
    pub us_per_vertex: f64,
    /// CPU seconds of the batch process (user + system, all threads): median over the runs.
    pub cpu_s: f64,
    /// The same meshes merged into one file, one process: median seconds.
    pub merged_s: f64,
    /// (batch median - merged median) / files, milliseconds.
    pub per_file_overhead_ms: f64,
    /// libigl's read + `principal_curvature(r=2)` loop over the same files (one run).
    pub libigl_s: Option<f64>,
    pub libigl_read_s: Option<f64>,
    /// libigl loop over the batch median.
    pub speedup_vs_libigl: Option<f64>,
    /// CPU seconds of libigl's loop (the Python process's, over the loop).
    pub libigl_cpu_s: Option<f64>,
    /// libigl's loop CPU over the batch's CPU.
    pub cpu_speedup_vs_libigl: Option<f64>,
}

/// The import of one OBJ scan.
#[derive(Debug, Clone, Serialize)]
pub struct ObjImportRecord {
    pub file: String,
    pub bytes: u64,
    /// Vertices of the imported document's POSITION accessors.
    pub vertices: usize,
    /// `load::load_input` in-process: median and min seconds.
    pub import_s: f64,
    pub import_min_s: f64,
    pub import_mb_per_s: f64,
    /// CPU seconds per import (user + system, all threads; mean over the runs).
    pub import_cpu_s: f64,
    /// Whole `curvbake bake FILE -o OUT --preset fast` process: median seconds.
    pub process_s: f64,
    /// The same process's CPU seconds: median.
    pub process_cpu_s: f64,
    pub libigl_read_s: Option<f64>,
    pub libigl_read_mb_per_s: Option<f64>,
    /// libigl read + `principal_curvature(r=2)`: median seconds.
    pub libigl_total_s: Option<f64>,
    /// libigl read + estimate over the whole curvbake process.
    pub speedup_vs_libigl: Option<f64>,
    /// libigl read + estimate CPU seconds, and their ratio to the curvbake process's.
    pub libigl_cpu_s: Option<f64>,
    pub cpu_speedup_vs_libigl: Option<f64>,
}

/// The batch's meshes: `n` files, sizes log-spaced over 5k-20k vertices, the regular
/// surfaces in turn.
pub fn batch_meshes(n: usize) -> Result<Vec<(String, TriMesh)>> {
    let surfaces = [
        Surface::Sphere,
        Surface::Torus,
        Surface::Cylinder,
        Surface::Saddle,
    ];
    let (lo, hi) = BATCH_SIZES;
    (0..n)
        .map(|i| {
            let t = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            let size = (lo * (hi / lo).powf(t)).round() as usize;
            let surface = surfaces[i % surfaces.len()];
            let case = cases::build(surface, size)?;
            Ok((format!("{i:04}-{}", surface.name()), case.mesh))
        })
        .collect()
}

/// A plain OBJ: `v` lines (f32, as the GLB stores them), optional `vn` lines, 1-based faces.
pub fn mesh_obj(mesh: &TriMesh, normals: Option<&[[f64; 3]]>) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 80);
    for p in &mesh.positions {
        let _ = writeln!(s, "v {} {} {}", p[0] as f32, p[1] as f32, p[2] as f32);
    }
    if let Some(n) = normals {
        for v in n {
            let _ = writeln!(s, "vn {} {} {}", v[0] as f32, v[1] as f32, v[2] as f32);
        }
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        if normals.is_some() {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
        } else {
            let _ = writeln!(s, "f {a} {b} {c}");
        }
    }
    s
}

/// All `meshes` as one, mesh k moved by 4k along x (no two share a position).
fn merged(meshes: &[(String, TriMesh)]) -> TriMesh {
    let mut out = TriMesh::default();
    for (k, (_, m)) in meshes.iter().enumerate() {
        let base = out.positions.len() as u32;
        let dx = 4.0 * k as f64;
        out.positions
            .extend(m.positions.iter().map(|p| [p[0] + dx, p[1], p[2]]));
        out.triangles
            .extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    out
}

/// Writes `bytes` to `path`, naming it in the error.
fn put(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// CPU seconds (user + system) of this process (`children`: false) or of its waited-for
/// children (true), from Linux `/proc/self/stat` (0 elsewhere).
pub fn cpu_seconds(children: bool) -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // The fields after the command name (which may hold spaces) start at field 3: utime,
    // stime, cutime, cstime are fields 14-17, in clock ticks of 1/100 s.
    let rest = stat.rsplit_once(')').map_or("", |r| r.1);
    let ticks: f64 = rest
        .split_whitespace()
        .skip(if children { 13 } else { 11 })
        .take(2)
        .filter_map(|t| t.parse::<f64>().ok())
        .sum();
    ticks / 100.0
}

/// Spawns `curvbake bake ARGS -q` `repeats` times: (min, median, max) wall seconds and the
/// median CPU seconds of the process.
fn time_bake(exe: &Path, args: &[&std::ffi::OsStr], repeats: u32) -> Result<([f64; 3], f64)> {
    let (mut times, mut cpus) = (Vec::new(), Vec::new());
    for _ in 0..repeats.max(1) {
        let (t, c) = (Instant::now(), cpu_seconds(true));
        let o = Command::new(exe)
            .arg("bake")
            .args(args)
            .arg("-q")
            .output()
            .with_context(|| format!("cannot run {}", exe.display()))?;
        times.push(t.elapsed().as_secs_f64());
        cpus.push(cpu_seconds(true) - c);
        if !o.status.success() {
            bail!("bake failed: {}", String::from_utf8_lossy(&o.stderr).trim());
        }
    }
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    let max = times.iter().copied().fold(0.0, f64::max);
    Ok(([min, median(&times), max], median(&cpus)))
}

/// What the libigl peer measured over a list of files (medians over its runs).
#[derive(Debug, Clone, Copy)]
struct Peer {
    seconds: f64,
    read_seconds: f64,
    /// None when the peer script does not report it.
    cpu_seconds: Option<f64>,
}

/// libigl's loop over `files` (`speed_peer.py --files`), or `None` with a note when there is
/// no Python or it failed.
fn libigl_files(
    config: &SpeedConfig,
    files: &[PathBuf],
    repeats: u32,
    label: &str,
    notes: &mut Vec<String>,
) -> Result<Option<Peer>> {
    let Some(python) = &config.python else {
        return Ok(None);
    };
    let list = config.work.join(format!("{label}-files.txt"));
    let text: String = files.iter().map(|f| format!("{}\n", f.display())).collect();
    put(&list, text.as_bytes())?;
    let out = Command::new(python)
        .arg(&config.peer_script)
        .arg("--files")
        .arg(&list)
        .arg("--repeats")
        .arg(repeats.to_string())
        .output()
        .with_context(|| format!("cannot run {}", python.display()))?;
    let _ = std::fs::remove_file(&list);
    if !out.status.success() {
        notes.push(format!(
            "{label}: libigl peer failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
        return Ok(None);
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).context("libigl peer output")?;
    match (v["seconds"].as_f64(), v["read_seconds"].as_f64()) {
        (Some(seconds), Some(read_seconds)) => Ok(Some(Peer {
            seconds,
            read_seconds,
            cpu_seconds: v["cpu_seconds"].as_f64(),
        })),
        _ => bail!("libigl peer printed no seconds/read_seconds: {v}"),
    }
}

/// The batch rows: each format x preset, `config.batch_files` files.
pub fn batch_rows(
    config: &SpeedConfig,
    progress: &mut dyn FnMut(&str),
    notes: &mut Vec<String>,
) -> Result<Vec<BatchRecord>> {
    let meshes = batch_meshes(config.batch_files)?;
    let vertices: usize = meshes.iter().map(|(_, m)| m.positions.len()).sum();
    let one = merged(&meshes);
    let reps = config.repeats.clamp(1, 3);
    let mut rows = Vec::new();
    for format in ["obj", "glb"] {
        let dir = config.work.join(format!("batch-{format}"));
        let out_dir = config.work.join(format!("batch-{format}-out"));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let encode = |m: &TriMesh| -> Result<Vec<u8>> {
            match format {
                "obj" => Ok(mesh_obj(m, None).into_bytes()),
                _ => mesh_glb(m),
            }
        };
        let mut files = Vec::new();
        for (name, m) in &meshes {
            let path = dir.join(format!("{name}.{format}"));
            put(&path, &encode(m)?)?;
            files.push(path);
        }
        let bytes = files
            .iter()
            .map(|f| f.metadata().map_or(0, |m| m.len()))
            .sum();
        let merged_in = config.work.join(format!("batch-merged.{format}"));
        put(&merged_in, &encode(&one)?)?;
        let merged_out = config.work.join("batch-merged-out.glb");
        let peer = libigl_files(config, &files, 1, &format!("batch-{format}"), notes)?;
        for (preset, flags) in PRESETS {
            let mut args: Vec<&std::ffi::OsStr> =
                vec![dir.as_os_str(), "--out-dir".as_ref(), out_dir.as_os_str()];
            args.extend(flags.iter().map(std::ffi::OsStr::new));
            let (process_s, cpu_s) = time_bake(&config.curvbake, &args, reps)?;
            let mut args: Vec<&std::ffi::OsStr> =
                vec![merged_in.as_os_str(), "-o".as_ref(), merged_out.as_os_str()];
            args.extend(flags.iter().map(std::ffi::OsStr::new));
            let merged_s = time_bake(&config.curvbake, &args, reps)?.0[1];
            let n = meshes.len() as f64;
            let r = BatchRecord {
                format: format.into(),
                preset: preset.into(),
                files: meshes.len(),
                vertices,
                bytes,
                process_s,
                files_per_s: n / process_s[1],
                us_per_vertex: process_s[1] / vertices as f64 * 1e6,
                cpu_s,
                merged_s,
                per_file_overhead_ms: (process_s[1] - merged_s) / n * 1e3,
                libigl_s: peer.map(|p| p.seconds),
                libigl_read_s: peer.map(|p| p.read_seconds),
                speedup_vs_libigl: peer.map(|p| p.seconds / process_s[1]),
                libigl_cpu_s: peer.and_then(|p| p.cpu_seconds),
                cpu_speedup_vs_libigl: peer.and_then(|p| p.cpu_seconds).map(|c| c / cpu_s),
            };
            progress(&format!(
                "speed: batch {} x {format} {preset}: {:.3} s ({:.0} files/s)",
                r.files, r.process_s[1], r.files_per_s
            ));
            rows.push(r);
        }
        let _ = std::fs::remove_dir_all(&dir);
        let _ = std::fs::remove_dir_all(&out_dir);
        let _ = std::fs::remove_file(&merged_in);
        let _ = std::fs::remove_file(&merged_out);
    }
    Ok(rows)
}

/// The generated scan: a noisy geodesic sphere of about [`SCAN_VERTICES`] vertices with
/// normals, written into `work`.
fn generated_scan(work: &Path) -> Result<PathBuf> {
    let case = cases::build(Surface::Sphere, SCAN_VERTICES)?.with_noise(0.05, 7)?;
    let path = work.join("scan-sphere.obj");
    put(
        &path,
        mesh_obj(&case.mesh, Some(&case.analytic.normals)).as_bytes(),
    )?;
    Ok(path)
}

/// The OBJ import rows: the generated scan, then each of `config.obj_files`.
pub fn obj_rows(
    config: &SpeedConfig,
    progress: &mut dyn FnMut(&str),
    notes: &mut Vec<String>,
) -> Result<Vec<ObjImportRecord>> {
    let scan = generated_scan(&config.work)?;
    let mut rows = Vec::new();
    for path in std::iter::once(&scan).chain(&config.obj_files) {
        let bytes = path
            .metadata()
            .with_context(|| format!("cannot read {}", path.display()))?
            .len();
        let mut times = Vec::new();
        let (mut vertices, mut cpu) = (0, 0.0);
        for _ in 0..config.repeats.max(1) {
            let (t, c) = (Instant::now(), cpu_seconds(false));
            let doc = curvbake::load::load_input(path, false)?;
            times.push(t.elapsed().as_secs_f64());
            cpu += cpu_seconds(false) - c;
            vertices = position_count(&doc);
        }
        let import_cpu_s = cpu / times.len() as f64;
        let import_s = median(&times);
        let out = config.work.join("scan-out.glb");
        let args: Vec<&std::ffi::OsStr> = vec![
            path.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
            "--preset".as_ref(),
            "fast".as_ref(),
        ];
        let (walls, process_cpu_s) =
            time_bake(&config.curvbake, &args, config.repeats.clamp(1, 3))?;
        let process_s = walls[1];
        let _ = std::fs::remove_file(&out);
        let name = path
            .file_name()
            .map_or("scan".into(), |n| n.to_string_lossy());
        let peer = libigl_files(
            config,
            std::slice::from_ref(path),
            config.repeats.clamp(1, 3),
            &format!("obj-{name}"),
            notes,
        )?;
        let mb = bytes as f64 / 1e6;
        let r = ObjImportRecord {
            file: name.into_owned(),
            bytes,
            vertices,
            import_s,
            import_min_s: times.iter().copied().fold(f64::INFINITY, f64::min),
            import_mb_per_s: mb / import_s,
            import_cpu_s,
            process_s,
            process_cpu_s,
            libigl_read_s: peer.map(|p| p.read_seconds),
            libigl_read_mb_per_s: peer.map(|p| mb / p.read_seconds),
            libigl_total_s: peer.map(|p| p.seconds),
            speedup_vs_libigl: peer.map(|p| p.seconds / process_s),
            libigl_cpu_s: peer.and_then(|p| p.cpu_seconds),
            cpu_speedup_vs_libigl: peer.and_then(|p| p.cpu_seconds).map(|c| c / process_cpu_s),
        };
        progress(&format!(
            "speed: OBJ import {} ({:.1} MB): {:.3} s ({:.0} MB/s)",
            r.file, mb, r.import_s, r.import_mb_per_s
        ));
        rows.push(r);
    }
    let _ = std::fs::remove_file(&scan);
    Ok(rows)
}

/// Vertices of every POSITION accessor of the document's primitives (shared ones once).
fn position_count(doc: &curvbake::gltf::Document) -> usize {
    let mut seen = std::collections::BTreeSet::new();
    let meshes = doc.json["meshes"].as_array().cloned().unwrap_or_default();
    let mut n = 0;
    for m in &meshes {
        for p in m["primitives"].as_array().into_iter().flatten() {
            if let Some(a) = p["attributes"]["POSITION"].as_u64() {
                if seen.insert(a) {
                    n += doc.json["accessors"][a as usize]["count"]
                        .as_u64()
                        .unwrap_or(0) as usize;
                }
            }
        }
    }
    n
}

/// The two Markdown tables of these rows (empty when there are none).
pub fn markdown(batch: &[BatchRecord], obj: &[ObjImportRecord]) -> String {
    let mut s = String::new();
    if !batch.is_empty() {
        s += "\n## Many small files: one `curvbake bake DIR --out-dir OUT` process\n\n";
        s += "| format | preset | files | vertices | process min / median / max | files/s | µs/vertex | same meshes merged in one file | per-file overhead | libigl read + r2 loop (of which read) | speed-up | CPU s: curvbake / libigl | CPU speed-up |\n";
        s += "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
        for r in batch {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.3} / {:.3} / {:.3} s | {:.0} | {:.2} | {:.3} s | {:.2} ms | {} | {} | {:.2} / {} | {} |",
                r.format,
                r.preset,
                r.files,
                r.vertices,
                r.process_s[0],
                r.process_s[1],
                r.process_s[2],
                r.files_per_s,
                r.us_per_vertex,
                r.merged_s,
                r.per_file_overhead_ms,
                match (r.libigl_s, r.libigl_read_s) {
                    (Some(t), Some(rd)) => format!("{t:.2} s ({rd:.2} s)"),
                    _ => "not run".into(),
                },
                r.speedup_vs_libigl.map_or("–".into(), |v| format!("{v:.1}x")),
                r.cpu_s,
                r.libigl_cpu_s.map_or("–".into(), |v| format!("{v:.2}")),
                r.cpu_speedup_vs_libigl
                    .map_or("–".into(), |v| format!("{v:.1}x")),
            );
        }
        s += "\nFiles: the regular analytic surfaces in turn, 5k-20k vertices (log-spaced sizes). \
              Per-file overhead: (batch - merged) / files. libigl: one Python process reads each \
              file (OBJ: `read_triangle_mesh`; GLB: numpy) and runs `principal_curvature(r=2)`, \
              timed from the first read to the last estimate (interpreter start not counted), \
              one run; speed-up: libigl loop over the batch's median process time. CPU: user + system \
              seconds of the batch process (median) and of libigl's loop; CPU speed-up: their ratio.\n";
    }
    if !obj.is_empty() {
        s += "\n## OBJ import\n\n";
        s += "| file | MB | vertices | import median (min) | MB/s | import CPU (MB per CPU s) | whole `bake --preset fast` (CPU) | libigl read (MB/s) | libigl read + r2 (CPU) | speed-up | CPU speed-up |\n";
        s += "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
        for r in obj {
            let _ = writeln!(
                s,
                "| {} | {:.1} | {} | {:.3} s ({:.3} s) | {:.0} | {:.3} s ({:.0}) | {:.3} s ({:.2} s) | {} | {} | {} | {} |",
                r.file,
                r.bytes as f64 / 1e6,
                r.vertices,
                r.import_s,
                r.import_min_s,
                r.import_mb_per_s,
                r.import_cpu_s,
                r.bytes as f64 / 1e6 / r.import_cpu_s,
                r.process_s,
                r.process_cpu_s,
                match (r.libigl_read_s, r.libigl_read_mb_per_s) {
                    (Some(t), Some(m)) => format!("{t:.3} s ({m:.0})"),
                    _ => "not run".into(),
                },
                match (r.libigl_total_s, r.libigl_cpu_s) {
                    (Some(t), Some(c)) => format!("{t:.3} s ({c:.2} s)"),
                    (Some(t), None) => format!("{t:.3} s"),
                    _ => "not run".into(),
                },
                r.speedup_vs_libigl
                    .map_or("–".into(), |v| format!("{v:.1}x")),
                r.cpu_speedup_vs_libigl
                    .map_or("–".into(), |v| format!("{v:.1}x")),
            );
        }
        s += "\nImport: `curvbake::load::load_input` in-process (read, parse, normals, the glTF \
              document), median of the runs; MB/s of the file. `scan-sphere.obj`: a generated \
              noisy geodesic sphere with `vn` normals (noise 0.05 mean edge lengths). Speed-up: \
              libigl read + estimate over the whole curvbake process; CPU speed-up: the same in \
              CPU seconds (user + system). Import CPU: mean per import, all threads.\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_files_span_the_sizes_and_merge_without_shared_positions() {
        let meshes = batch_meshes(6).unwrap();
        assert_eq!(meshes.len(), 6);
        let counts: Vec<usize> = meshes.iter().map(|(_, m)| m.positions.len()).collect();
        // Each surface family rounds to its own grid: within 10 % of the requested ends.
        assert!((4_500..=5_500).contains(&counts[0]), "{counts:?}");
        assert!((18_000..=22_000).contains(&counts[5]), "{counts:?}");
        let one = merged(&meshes);
        assert_eq!(one.positions.len(), counts.iter().sum::<usize>());
        let mut keys: Vec<[u64; 3]> = one.positions.iter().map(|p| p.map(f64::to_bits)).collect();
        keys.sort_unstable();
        keys.dedup();
        let per_mesh_unique: usize = meshes
            .iter()
            .map(|(_, m)| {
                let mut k: Vec<[u64; 3]> =
                    m.positions.iter().map(|p| p.map(f64::to_bits)).collect();
                k.sort_unstable();
                k.dedup();
                k.len()
            })
            .sum();
        assert_eq!(keys.len(), per_mesh_unique, "meshes overlap after merging");
        one.validate().unwrap();
    }

    #[test]
    fn obj_text_has_one_line_per_vertex_normal_and_face() {
        let (_, m) = batch_meshes(1).unwrap().remove(0);
        let n = vec![[0.0, 0.0, 1.0]; m.positions.len()];
        let text = mesh_obj(&m, Some(&n));
        let count = |p: &str| text.lines().filter(|l| l.starts_with(p)).count();
        assert_eq!(count("v "), m.positions.len());
        assert_eq!(count("vn "), m.positions.len());
        assert_eq!(count("f "), m.triangles.len());
        let first_face = text.lines().find(|l| l.starts_with("f ")).unwrap();
        let [a, b, c] = m.triangles[0].map(|i| i + 1);
        assert_eq!(first_face, format!("f {a}//{a} {b}//{b} {c}//{c}"));
    }
}
