//! `bake --scale`: the scale reaches the estimator, the record, the report and `inspect`, in
//! world units or as a diagonal fraction, and bad values are refused with one line.

mod common;

use common::*;

/// Bakes spot with `--scale arg`; returns the record and the baked values.
fn bake(dir: &std::path::Path, name: &str, scale: &str) -> (serde_json::Value, Vec<f32>) {
    let out = dir.join(format!("{name}.glb"));
    let report = dir.join(format!("{name}.json"));
    let o = curvbake(
        &[
            "bake",
            root("fixtures/real-meshes/spot.obj").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--scale",
            scale,
            "--report",
            report.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json = read_json_any(&out);
    let prim = &json["meshes"][0]["primitives"][0];
    let rec = prim["extras"]["curvbake"].clone();
    let acc = prim["attributes"]["_CURVATURE"].as_u64().unwrap() as usize;
    let values = read_f32_accessor(&json, &glb_bin(&out).unwrap(), acc);
    let rep: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let text = rep.to_string();
    assert!(text.contains("\"diagonal_fraction\""), "report: {text}");
    (rec, values)
}

#[test]
fn scale_in_diagonal_fractions_and_world_units_is_the_same_scale() {
    let dir = temp_dir("surface-cli");
    let (rec, h_frac) = bake(&dir, "frac", "0.05d");
    assert_eq!(rec["method"], "scale");
    let s = &rec["scale"];
    assert_eq!(s["diagonal_fraction"].as_f64().unwrap(), 0.05);
    let length = s["length"].as_f64().unwrap();
    assert!(length > 0.0 && s["units"].as_str().unwrap().ends_with("units"));
    // The same length in world units bakes the same values (to f32 rounding of the length's
    // last digit).
    let (rec2, h_world) = bake(&dir, "world", &format!("{length}"));
    assert_eq!(rec2["scale"]["length"].as_f64().unwrap(), length);
    assert_eq!(h_frac, h_world);
    // A different scale gives different values (the flag reaches the estimator).
    let (_, h_big) = bake(&dir, "big", "0.15d");
    assert_ne!(h_frac, h_big);
    assert!(h_frac.iter().all(|h| h.is_finite()));
    // inspect shows the scale with the method.
    let o = curvbake(&["inspect", dir.join("frac.glb").to_str().unwrap()], &[]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("scale ") && text.contains("(0.05d)"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_scales_are_refused_with_one_line() {
    let dir = temp_dir("surface-cli-bad");
    let out = dir.join("x.glb");
    for bad in ["0", "-1", "nan", "inf", "0.01dd", "d", "abc"] {
        let o = curvbake(
            &[
                "bake",
                root("fixtures/real-meshes/spot.obj").to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                &format!("--scale={bad}"),
            ],
            &[],
        );
        assert!(!o.status.success(), "--scale {bad} was accepted");
        let e = stderr(&o);
        assert!(
            e.contains("--scale") && e.trim().lines().count() == 1,
            "{bad}: {e}"
        );
        assert!(!out.exists(), "no output after a refused flag");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
