//! OBJ import speed of one build, in-process: `curvbake::load::load_input` (read, parse,
//! normals, the glTF document) on each file, `--repeats` times; prints min and median wall
//! seconds and MB/s per file, the mean CPU seconds per import (user + system, all threads:
//! what a shared machine's load does not inflate), and a digest of the document so two builds can be checked for equal
//! output.
//!
//!     cargo run --release -p curvbake-bench --example objload -- [--repeats N] FILE.obj...
//!     cargo run --release -p curvbake-bench --example objload -- --scan OUT.obj [VERTICES]
//!
//!     cargo run --release -p curvbake-bench --example objload -- --case SURFACE VERTICES OUT
//!     cargo run --release -p curvbake-bench --example objload -- --batch FILES DIR
//!
//! `--scan` writes the generated scan of `curvbake-bench --speed` (a noisy geodesic sphere
//! with `vn` normals, 150k vertices by default) instead; `--case` writes one of the bench's
//! surfaces (`sphere`, `torus`, ...) as `.glb` or `.obj` (by OUT's extension); `--batch` writes the
//! small-file batch of `curvbake-bench --speed` into `DIR/obj` and `DIR/glb`.

use curvbake::Result;
use curvbake_bench::cases::{self, Surface};
use curvbake_bench::library::{cpu_seconds, mesh_obj};
use curvbake_bench::speed::mesh_glb;
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--scan") {
        let out = args
            .get(1)
            .cloned()
            .unwrap_or_else(|| "scan-sphere.obj".into());
        let n = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(150_000);
        let case = cases::build(Surface::Sphere, n)?.with_noise(0.05, 7)?;
        let text = mesh_obj(&case.mesh, Some(&case.analytic.normals));
        std::fs::write(&out, text)?;
        println!("{out}: {} vertices", case.mesh.positions.len());
        return Ok(());
    }
    if args.first().map(String::as_str) == Some("--case") && args.len() >= 4 {
        let surface = Surface::parse(&args[1])?;
        let n = args[2]
            .parse()
            .map_err(|_| curvbake::Error::new("VERTICES must be a number"))?;
        let case = cases::build(surface, n)?;
        let out = &args[3];
        let bytes = if out.ends_with(".obj") {
            mesh_obj(&case.mesh, None).into_bytes()
        } else {
            mesh_glb(&case.mesh)?
        };
        std::fs::write(out, bytes)?;
        println!("{out}: {} vertices", case.mesh.positions.len());
        return Ok(());
    }
    if args.first().map(String::as_str) == Some("--batch") && args.len() >= 3 {
        let n = args[1]
            .parse()
            .map_err(|_| curvbake::Error::new("FILES must be a number"))?;
        let dir = PathBuf::from(&args[2]);
        for format in ["obj", "glb"] {
            std::fs::create_dir_all(dir.join(format))?;
        }
        for (name, mesh) in curvbake_bench::library::batch_meshes(n)? {
            std::fs::write(dir.join(format!("obj/{name}.obj")), mesh_obj(&mesh, None))?;
            std::fs::write(dir.join(format!("glb/{name}.glb")), mesh_glb(&mesh)?)?;
        }
        return Ok(());
    }
    let mut repeats = 5u32;
    if let Some(i) = args.iter().position(|a| a == "--repeats") {
        repeats = args
            .get(i + 1)
            .and_then(|s| s.parse().ok())
            .unwrap_or(repeats);
        args.drain(i..(i + 2).min(args.len()));
    }
    for file in args.iter().map(PathBuf::from) {
        let bytes = std::fs::metadata(&file)?.len() as f64;
        let mut times = Vec::new();
        let mut digest = 0u64;
        let mut cpu = 0.0;
        for _ in 0..repeats.max(1) {
            let (t, c) = (Instant::now(), cpu_seconds(false));
            let doc = curvbake::load::load_input(&file, false)?;
            times.push(t.elapsed().as_secs_f64());
            cpu += cpu_seconds(false) - c;
            digest = fnv(&doc.buffers[0]) ^ fnv(doc.json.to_string().as_bytes());
        }
        let cpu = cpu / times.len() as f64;
        times.sort_by(f64::total_cmp);
        let (min, med) = (times[0], times[times.len() / 2]);
        let mb = bytes / 1e6;
        println!(
            "{}: {mb:.1} MB, wall min {min:.4} s ({:.0} MB/s), median {med:.4} s ({:.0} MB/s), \
             CPU {cpu:.4} s per import ({:.0} MB per CPU second), digest {digest:016x}",
            file.display(),
            mb / min,
            mb / med,
            mb / cpu,
        );
    }
    Ok(())
}

/// FNV-1a of `bytes`.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}
