//! A large mesh whose vertex buffer has no locality is renumbered spatially for the estimate
//! (mesh/order.rs), and the bake's values stay those of the same mesh in surface order: the
//! renumbering changes the order of each neighbourhood's points, so values may differ by
//! rounding in f64, which f32 output shows as at most one ulp.

mod common;

use common::*;
use curvbake::mesh::shapes::{geodesic_sphere, shuffled};
use serde_json::Value;

fn bake(
    dir: &std::path::Path,
    name: &str,
    p: &[[f64; 3]],
    t: &[[u32; 3]],
    preset: &str,
) -> (Vec<f32>, Value) {
    let mut b = Builder::new();
    let prim = b.tri_primitive(p, t);
    b.mesh("sphere", vec![prim]);
    let input = dir.join(format!("{name}.glb"));
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join(format!("{name}-{preset}.out.glb"));
    let report = dir.join(format!("{name}-{preset}.json"));
    let o = curvbake(
        &[
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--preset",
            preset,
            "--report",
            report.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json = read_json_any(&out);
    let acc = json["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap() as usize;
    let values = read_f32_accessor(&json, &glb_bin(&out).unwrap(), acc);
    (values, read_json_any(&report))
}

#[test]
fn a_shuffled_vertex_buffer_is_renumbered_and_bakes_the_same_values() {
    let dir = temp_dir("order");
    let m = geodesic_sphere(64, 2.0).mesh; // 40,962 vertices, above mesh::order::MIN_VERTICES
    let (mixed_mesh, perm) = shuffled(&m, 7);
    for preset in ["fast", "auto"] {
        let (ordered, r1) = bake(&dir, "ordered", &m.positions, &m.triangles, preset);
        let (mixed, r2) = bake(
            &dir,
            "shuffled",
            &mixed_mesh.positions,
            &mixed_mesh.triangles,
            preset,
        );
        assert_eq!(r1["primitives"][0]["vertex_order"], "input", "{preset}");
        assert_eq!(r2["primitives"][0]["vertex_order"], "spatial", "{preset}");
        let mut worst = 0.0f64;
        for (old, &new) in perm.iter().enumerate() {
            let (a, b) = (ordered[old] as f64, mixed[new as usize] as f64);
            worst = worst.max((a - b).abs() / a.abs().max(1e-3));
        }
        // H = 0.5 everywhere; a few f32 ulps (6e-8 each) of rounding, nothing more.
        assert!(
            worst <= 5e-7,
            "{preset}: worst relative difference {worst:e}"
        );
        assert!(
            ordered.iter().all(|&h| (h - 0.5).abs() < 0.01),
            "{preset}: H of a radius-2 sphere"
        );
    }
}
