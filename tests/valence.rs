//! Cost and correctness at high valence: a vertex shared by 100k-1M
//! triangles (a CAD fan, a TRIANGLE_FAN primitive, the pole of a UV sphere, an OBJ n-gon that
//! falls back to a fan) must not make the estimate quadratic, and the values must stay right.
//!
//! The time bounds are generous ceilings that catch the quadratic blow-up (which took 6.9 s for
//! a 100k-triangle fan, 15.7 s with cotan, and over 120 s for 1M triangles), not benchmarks:
//! after the fix these cases take a small fraction of them in release builds.
//! Run: `cargo test --release --test valence`.

mod common;

use common::{curvbake, read_f32_accessor, read_json_any, stderr, temp_dir, Builder};
use curvbake::curvature::{Curvature, Fallback, Inputs, Options, Preset};
use curvbake::mesh::shapes::uv_sphere;
use curvbake::mesh::TriMesh;
use serde_json::json;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The curvature of the one entry point, without precomputed inputs.
fn curvature_of(mesh: &TriMesh, opts: &Options) -> curvbake::Result<Curvature> {
    Ok(curvbake::curvature::estimate(mesh, opts, Inputs::default())?.curvature)
}

/// A flat, closed disc drawn as one fan: centre 0 at the origin, `n` rim vertices on the unit
/// circle in the z = 0 plane, triangles (0, i, i + 1) wound counter-clockwise (normal +z).
fn flat_fan(n: u32) -> TriMesh {
    let mut p = vec![[0.0, 0.0, 0.0]];
    for i in 0..n {
        let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
        p.push([a.cos(), a.sin(), 0.0]);
    }
    let t = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    TriMesh::new(p, t)
}

/// CPU time (user + system, every thread) of this process and of its reaped children.
fn cpu_time() -> Duration {
    let of = |who: libc::c_int| {
        // SAFETY: a plain out-parameter.
        let mut u = unsafe { std::mem::zeroed::<libc::rusage>() };
        assert_eq!(unsafe { libc::getrusage(who, &mut u) }, 0, "getrusage");
        let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
        tv(u.ru_utime) + tv(u.ru_stime)
    };
    of(libc::RUSAGE_SELF) + of(libc::RUSAGE_CHILDREN)
}

/// Runs `f`, asserting it finishes within `limit` (a ceiling against quadratic cost). The time
/// taken is the smaller of the wall time and the CPU time spent meanwhile (this process and the
/// children it ran) over the cores, the wall time the work would take alone on the machine, so
/// other processes on a loaded machine do not inflate it; a quadratic path inflates both. Timed
/// sections run one at a time (the test harness runs tests in parallel).
fn within<T>(what: &str, limit: Duration, f: impl FnOnce() -> T) -> T {
    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (start, cpu) = (Instant::now(), cpu_time());
    let r = f();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    let took = start.elapsed().min((cpu_time() - cpu) / cores);
    assert!(
        took < limit,
        "{what}: {took:?} exceeds {limit:?} (quadratic in the valence?)"
    );
    r
}

fn cotan() -> Options {
    Options::cotan()
}

#[test]
fn flat_100k_fan_is_fast_and_exactly_flat_for_every_method() {
    let m = flat_fan(100_000);
    // `accurate` (degree-4 jet on the 3-ring) costs ~3.5x `fast` per vertex on any mesh.
    for (name, opts, limit) in [
        ("fast", Preset::Fast.options(), 3),
        ("default", Options::default(), 3),
        ("accurate", Preset::Accurate.options(), 10),
        ("cotan", cotan(), 3),
    ] {
        let c = within(name, Duration::from_secs(limit), || {
            curvature_of(&m, &opts).unwrap()
        });
        assert_eq!(c.mean.len(), m.positions.len());
        // A plane has H = 0: the fit's right-hand side is exactly zero, so is every value.
        assert!(
            c.mean.iter().all(|&h| h == 0.0),
            "{name}: max |H| {}",
            c.mean.iter().fold(0.0f64, |a, h| a.max(h.abs()))
        );
        // The hub's neighbourhood is sampled, not truncated at 1024 points; its degree-2 fit
        // is well-posed (a degree-4 jet is not: the hub's points all lie on one circle, a
        // quartic relation, so `accurate` records its fallback to degree 2).
        // (Cotan's record counts the hub's one-ring, which it uses whole: O(valence).)
        if name != "cotan" {
            assert!(c.quality[0].points < 400, "{name}: {:?}", c.quality[0]);
        }
        // (The default reads the fan as clean and anisotropic, so it fits degree 4 too, on
        // the hub's sampled 2-ring.)
        if name != "accurate" && name != "default" {
            assert_eq!(c.quality[0].fallback, Fallback::None, "{name}");
        }
    }
}

#[test]
fn flat_1m_fan_is_fast() {
    let m = flat_fan(1_000_000);
    let c = within("1M fan, fast", Duration::from_secs(20), || {
        curvature_of(&m, &Preset::Fast.options()).unwrap()
    });
    assert!(c.mean.iter().all(|&h| h == 0.0));
    let c = within("1M fan, cotan", Duration::from_secs(20), || {
        curvature_of(&m, &cotan()).unwrap()
    });
    assert!(c.mean.iter().all(|&h| h == 0.0));
}

#[test]
fn inconsistently_wound_100k_fan_is_fast_and_keeps_the_majority_normal() {
    // Every third triangle flipped: the hub's normal needs the fan re-oriented, which was a
    // pairwise scan over the fan's triangles (quadratic). Lift the hub so the disc is a
    // shallow cone and orientation matters for the sign of H.
    let mut m = flat_fan(100_000);
    m.positions[0][2] = 0.01;
    for (k, t) in m.triangles.iter_mut().enumerate() {
        if k % 3 == 0 {
            t.swap(1, 2);
        }
    }
    let c = within("flipped fan", Duration::from_secs(3), || {
        curvature_of(&m, &Preset::Fast.options()).unwrap()
    });
    assert!(c.mean.iter().all(|h| h.is_finite()));
    // The majority (+z) orientation wins: a cone bulging up is convex about +z, H > 0 at the hub.
    assert!(c.mean[0] > 0.0, "hub H {}", c.mean[0]);
}

#[test]
fn uv_sphere_poles_of_valence_512_keep_the_right_curvature() {
    // 512 segments, 256 bands: each pole has valence 512, so the pole's own ring and the 2-ring
    // of every vertex of the first band (which reaches through the pole) are sampled. H = 1 / r
    // = 0.5 everywhere.
    let (nlon, nlat) = (512usize, 256usize);
    let s = uv_sphere(nlon as u32, nlat as u32, 2.0);
    let c = within("uv sphere", Duration::from_secs(5), || {
        curvature_of(&s.mesh, &Preset::Fast.options()).unwrap()
    });
    let rel = |v: usize| (c.mean[v] - 0.5).abs() / 0.5;
    let south = s.mesh.positions.len() - 1;
    for pole in [0, south] {
        assert!(rel(pole) < 1e-3, "pole {pole}: H {}", c.mean[pole]);
        assert_eq!(c.quality[pole].fallback, Fallback::None);
        assert!(c.quality[pole].points < 400, "{:?}", c.quality[pole]);
    }
    // The bands next to the poles (sampled 2-rings): as close as the rest of the sphere.
    let first_band = (1..1 + nlon).chain(south - nlon..south);
    let worst_first = first_band.map(rel).fold(0.0f64, f64::max);
    assert!(worst_first < 1e-3, "first band: {worst_first}");
    let worst = (0..=south).map(rel).fold(0.0f64, f64::max);
    assert!(worst < 1e-2, "whole sphere: {worst}");
}

#[test]
fn triangle_fan_glb_of_100k_triangles_bakes_fast_with_zero_curvature() {
    // The case from the issue, through the CLI: one TRIANGLE_FAN primitive (mode 6).
    let m = flat_fan(100_000);
    let mut b = Builder::new();
    let pos = b.vec3(&m.positions);
    let mut fan: Vec<u32> = (0..=100_000).collect();
    fan.push(1); // close the disc
    let ind = b.indices(&fan);
    b.mesh(
        "fan",
        vec![json!({"attributes": {"POSITION": pos}, "indices": ind, "mode": 6})],
    );
    let dir = temp_dir("valence-fan");
    let (input, output) = (dir.join("fan.glb"), dir.join("out.glb"));
    std::fs::write(&input, b.glb()).unwrap();
    for preset in ["fast", "balanced"] {
        let o = within(preset, Duration::from_secs(3), || {
            curvbake(
                &[
                    "bake",
                    input.to_str().unwrap(),
                    "-o",
                    output.to_str().unwrap(),
                    "--preset",
                    preset,
                    "-q",
                ],
                &[],
            )
        });
        assert!(o.status.success(), "{}", stderr(&o));
        let j = read_json_any(&output);
        let acc = j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
            .as_u64()
            .unwrap() as usize;
        let bin = common::glb_bin(&output).unwrap();
        let h = read_f32_accessor(&j, &bin, acc);
        assert_eq!(h.len(), m.positions.len());
        assert!(
            h.iter().all(|&x| x == 0.0),
            "{preset}: nonzero H on a plane"
        );
    }
}

/// An OBJ with one n-gon over `n` corners of the unit circle in z = 0, visited in a scattered
/// (seeded) order: self-intersecting, so it falls back to a fan from its first corner.
fn scattered_ngon_obj(n: usize) -> String {
    let mut order: Vec<usize> = (0..n).collect();
    let mut s = 0x2545_f491_4f6c_dd1du64;
    for i in (1..n).rev() {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        order.swap(i, (s % (i as u64 + 1)) as usize);
    }
    let mut text = String::new();
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        text += &format!("v {:.9} {:.9} 0\n", a.cos(), a.sin());
    }
    text += "f";
    for k in order {
        text += &format!(" {}", k + 1);
    }
    text + "\n"
}

#[test]
fn scattered_300k_corner_obj_ngon_imports_fast() {
    // 22-26 s in `inspect` before (locating each corner walked across the triangulation).
    let dir = temp_dir("valence-ngon");
    let input = dir.join("ngon.obj");
    std::fs::write(&input, scattered_ngon_obj(300_000)).unwrap();
    let o = within("inspect 300k-gon", Duration::from_secs(10), || {
        curvbake(&["inspect", input.to_str().unwrap()], &[])
    });
    assert!(o.status.success(), "{}", stderr(&o));
    // n - 2 triangles (a flat n-gon); vertices are split where the generated normals face
    // opposite ways (the fallback fan folds over itself), so count indices, not vertices.
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&(3 * (300_000 - 2)).to_string()),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn self_intersecting_obj_ngon_falls_back_to_a_fan_and_bakes_fast() {
    let dir = temp_dir("valence-ngon-bake");
    let (input, output) = (dir.join("ngon.obj"), dir.join("out.glb"));
    std::fs::write(&input, scattered_ngon_obj(100_000)).unwrap();
    let o = within("bake 100k-gon", Duration::from_secs(5), || {
        curvbake(
            &[
                "bake",
                input.to_str().unwrap(),
                "-o",
                output.to_str().unwrap(),
                "-q",
            ],
            &[],
        )
    });
    assert!(o.status.success(), "{}", stderr(&o));
    let j = read_json_any(&output);
    let import = &j["asset"]["extras"]["curvbake_obj_import"];
    assert_eq!(import["polygons_fan_fallback"], json!(1), "{import}");
    let acc = j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap() as usize;
    let h = read_f32_accessor(&j, &common::glb_bin(&output).unwrap(), acc);
    // Every position at least once; the generated normals split the folded fan's corners.
    assert!(h.len() >= 100_000, "{}", h.len());
    assert!(h.iter().all(|&x| x == 0.0), "a flat fan has H = 0");
}
