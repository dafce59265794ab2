//! Lighting speed: calibration (both effects, 128 rays per vertex, the default) of a
//! ~100k-vertex bumpy sphere and the 48k-vertex horse scan (`fixtures/scans`), and the preview at 1024 x 1024 pixels per panel on bundled meshes
//! with effects from a profile (so the preview time excludes the calibration, reported on
//! its own), and the preview of the 100k-vertex sphere with its profile at the default size
//! under each rig. Median of `--repeats` runs (default 3); the rayon thread count is printed.
//! Run: `cargo bench -p curvbake-bench --bench lighting_speed [-- --repeats N]`.

use curvbake::lighting::calibrate::{self, CalibrateOptions};
use curvbake::lighting::rig::Rig;
use curvbake::lighting::source::MeshSource;
use curvbake::mesh::shapes::geodesic_sphere;
use curvbake::mesh::weld::Welded;
use curvbake::preview::{self, EffectsSource, PreviewOptions};
use curvbake::shading::effects::Effects;
use std::time::Instant;

/// Process CPU time (user + system, all threads), seconds, from /proc/self/stat (Linux,
/// 100 ticks/s); 0 where unavailable.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    // After the command name: state is not numeric, so utime/stime are fields 11 and 12 here.
    f.get(10)
        .zip(f.get(11))
        .map_or(0.0, |(u, s)| (u + s) / 100.0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A geodesic sphere with radial bumps `1 + 0.08 sin(8x) sin(8y) sin(8z)`: concave pits
/// everywhere, so AO and bounce rays hit.
fn bumpy(frequency: u32) -> MeshSource {
    let mut s = geodesic_sphere(frequency, 1.0);
    for p in &mut s.mesh.positions {
        let f = 1.0 + 0.08 * (8.0 * p[0]).sin() * (8.0 * p[1]).sin() * (8.0 * p[2]).sin();
        *p = p.map(|x| x * f);
    }
    let n = s.mesh.positions.len();
    MeshSource {
        mesh: 0,
        name: None,
        welded: Welded {
            mesh: s.mesh.clone(),
            remap: (0..n as u32).collect(),
        },
        triangle_material: vec![Some(0); s.mesh.triangles.len()],
    }
}

fn main() {
    let repeats = std::env::args()
        .skip_while(|a| a != "--repeats")
        .nth(1)
        .and_then(|x| x.parse().ok())
        .unwrap_or(3usize);
    println!(
        "threads {}, load average {}",
        rayon::current_num_threads(),
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    let both = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
    let req = [calibrate::Request {
        material: 0,
        effects: both,
    }];
    let o = CalibrateOptions::default();
    let src = bumpy(100);
    let nv = src.welded.mesh.positions.len();
    let mut times = Vec::new();
    let mut last = None;
    let cpu0 = cpu_seconds();
    for _ in 0..repeats {
        let t = Instant::now();
        last = Some(calibrate::calibrate_sources(std::slice::from_ref(&src), &req, &o).unwrap());
        times.push(t.elapsed().as_secs_f64());
    }
    let cpu = (cpu_seconds() - cpu0) / repeats as f64;
    let out = last.unwrap();
    println!(
        "calibrate bumpy sphere {nv} vertices, 128 rays: median {:.2} s wall, {cpu:.2} s CPU (trace {:.2}, curvature {:.2}, fit {:.2}; {} + {} rays)",
        median(times),
        out.timings.trace,
        out.timings.curvature,
        out.timings.fit,
        out.hemisphere_rays,
        out.shadow_rays
    );
    preview_100k(
        &src,
        &calibrate::profile_json(&out, &serde_json::json!({})),
        repeats,
    );
    let fixtures = curvbake_bench::workspace().join("fixtures/real-meshes");
    {
        let horse = curvbake_bench::workspace().join("fixtures/scans/horse.obj");
        let doc = curvbake::load::load_input(&horse, false).unwrap();
        let rq = calibrate::requests(&doc.json, &[], both).unwrap();
        let t = Instant::now();
        let cpu0 = cpu_seconds();
        let out = calibrate::calibrate(&doc, &rq, &o).unwrap();
        println!(
            "calibrate horse {} vertices, 128 rays: {:.2} s wall, {:.2} s CPU (trace {:.2}, curvature {:.2}, fit {:.2})",
            out.materials[0].vertices,
            t.elapsed().as_secs_f64(),
            cpu_seconds() - cpu0,
            out.timings.trace,
            out.timings.curvature,
            out.timings.fit
        );
    }
    for mesh in ["spot", "cow", "fandisk"] {
        let path = fixtures.join(format!("{mesh}.obj"));
        let doc = curvbake::load::load_input(&path, false).unwrap();
        let rq = calibrate::requests(&doc.json, &[], both).unwrap();
        let t = Instant::now();
        let out = calibrate::calibrate(&doc, &rq, &o).unwrap();
        let cal = t.elapsed().as_secs_f64();
        let profile = calibrate::profile_json(&out, &doc.json);
        let mut times = Vec::new();
        let mut stages = None;
        let cpu0 = cpu_seconds();
        for _ in 0..repeats {
            let mut d = doc.clone();
            let po = PreviewOptions {
                mesh: 0,
                size: 1024,
                azimuth: 30.0,
                elevation: 20.0,
                light: None,
                effects: EffectsSource::Profile(profile.clone()),
                rays: o.rays,
                weld_tolerance: 0.0,
                rig: o.rig,
                views: 1,
            };
            let t = Instant::now();
            let (fig, tm) = preview::preview(&mut d, &po).unwrap();
            let png = fig.image.png().unwrap();
            times.push(t.elapsed().as_secs_f64());
            stages = Some((tm, png.len()));
        }
        let (tm, bytes) = stages.unwrap();
        let cpu = (cpu_seconds() - cpu0) / repeats as f64;
        println!(
            "{mesh}: calibrate {cal:.2} s; preview 1024 px/panel (4096 x 2048 image) median {:.2} s wall, {cpu:.2} s CPU (curvature {:.2}, trace {:.2}, render {:.2}, PNG {bytes} bytes)",
            median(times),
            tm.curvature,
            tm.trace,
            tm.render
        );
    }
}

/// The preview of the ~100k-vertex bumpy sphere (written as an OBJ) with its calibrated
/// profile, at the default size and at 1024 pixels per panel, under each rig: whole
/// `preview` call plus PNG encoding, median of `repeats`.
fn preview_100k(src: &MeshSource, profile: &serde_json::Value, repeats: usize) {
    let dir = std::env::temp_dir().join(format!("curvbake-bench-preview-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bumpy.obj");
    let m = &src.welded.mesh;
    let mut obj = String::with_capacity(m.positions.len() * 40);
    for p in &m.positions {
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in &m.triangles {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    std::fs::write(&path, obj).unwrap();
    let doc = curvbake::load::load_input(&path, false).unwrap();
    for (size, rig) in [
        (preview::DEFAULT_SIZE, Rig::SunSky),
        (preview::DEFAULT_SIZE, Rig::Overcast),
        (preview::DEFAULT_SIZE, Rig::Studio),
        (1024, Rig::SunSky),
    ] {
        let mut times = Vec::new();
        let mut stages = None;
        let cpu0 = cpu_seconds();
        for _ in 0..repeats {
            let mut d = doc.clone();
            let po = PreviewOptions {
                mesh: 0,
                size,
                azimuth: 30.0,
                elevation: 20.0,
                light: None,
                effects: EffectsSource::Profile(profile.clone()),
                rays: curvbake::lighting::RayOptions::default(),
                weld_tolerance: 0.0,
                rig,
                views: 1,
            };
            let t = Instant::now();
            let (fig, tm) = preview::preview(&mut d, &po).unwrap();
            let png = fig.image.png().unwrap();
            times.push(t.elapsed().as_secs_f64());
            stages = Some((tm, png.len(), fig.image.width, fig.image.height));
        }
        let (tm, bytes, w, h) = stages.unwrap();
        let cpu = (cpu_seconds() - cpu0) / repeats as f64;
        println!(
            "preview bumpy sphere {} vertices with a profile, rig {rig}, {size} px/panel ({w} x {h} image): median {:.2} s wall, {cpu:.2} s CPU (curvature {:.2}, trace {:.2}, render {:.2}, PNG {bytes} bytes)",
            m.positions.len(),
            median(times),
            tm.curvature,
            tm.trace,
            tm.render
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
