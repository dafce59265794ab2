//! `curvbake bake` / `curvbake inspect` through the real binary: exit codes, one-line errors,
//! quiet/verbose, report file, option records, OBJ input, inspect tables, and byte-identical
//! output across runs and thread counts.

mod common;

use common::*;
use serde_json::{json, Value};

fn ok(args: &[&str]) -> std::process::Output {
    let o = curvbake(args, &[]);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

#[test]
fn success_is_exit_0_quiet_prints_nothing_and_no_progress_bar_without_a_terminal() {
    let dir = temp_dir("cli-basic");
    let input = dir.join("s.glb");
    std::fs::write(&input, seam_split_sphere(true).glb()).unwrap();
    let out = dir.join("o.glb");
    let o = ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(
        o.stdout.is_empty() && o.stderr.is_empty(),
        "-q prints nothing"
    );
    let o = ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-v",
    ]);
    let err = stderr(&o);
    assert!(o.stdout.is_empty(), "bake writes nothing to stdout");
    assert!(err.contains("baked 1 primitive(s)"), "{err}");
    assert!(
        err.contains("mesh 0 primitive 0:"),
        "-v lists primitives: {err}"
    );
    // stderr is a pipe here, so no progress bar (it would contain carriage returns).
    assert!(!err.contains('\r') && !err.contains("baking ["), "{err:?}");
}

#[test]
fn failures_are_exit_1_with_one_line() {
    let dir = temp_dir("cli-fail");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "bake".into(),
                dir.join("missing.glb").display().to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
            ],
            "cannot read file",
        ),
        (
            vec![
                "bake".into(),
                dir.join("x.stl").display().to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
            ],
            "must be .gltf, .glb or .obj",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--normalize".into(),
                "length=-1".into(),
            ],
            "--normalize",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--pack".into(),
                "color:x".into(),
            ],
            "--pack color",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--attribute".into(),
                "CURV".into(),
            ],
            "must start with '_'",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--preset".into(),
                "slow".into(),
            ],
            "--preset",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--degree".into(),
                "5".into(),
            ],
            "--degree",
        ),
        (
            vec![
                "bake".into(),
                root("fixtures/generated/welded_sphere.glb")
                    .display()
                    .to_string(),
                "-o".into(),
                dir.join("o.glb").display().to_string(),
                "--effects".into(),
                "glow".into(),
            ],
            "unknown effect",
        ),
        (
            vec![
                "inspect".into(),
                dir.join("missing.gltf").display().to_string(),
            ],
            "cannot read file",
        ),
    ];
    for (args, needle) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = curvbake(&a, &[]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{a:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{a:?}: {err}");
        assert!(
            err.starts_with("curvbake: error: ") && err.contains(needle),
            "{a:?}: {err}"
        );
        assert!(!dir.join("o.glb").exists());
    }
    // Usage errors (clap) are non-zero too.
    let o = curvbake(&["bake", "only-input.glb"], &[]);
    assert!(!o.status.success());
}

#[test]
fn help_lists_the_contracted_options() {
    let o = ok(&["bake", "--help"]);
    let h = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--output",
        "--method",
        "--rings",
        "--radius",
        "--radius-edges",
        "--degree",
        "--smooth",
        "--preset",
        "--normalize",
        "--attribute",
        "--pack",
        "--principal",
        "--report",
        "--quiet",
        "--verbose",
        "--morph-targets",
        "--allow-external-uris",
        "--overwrite-input",
        "--effects",
        "--material",
        "--profile",
        "--weld-tolerance",
    ] {
        assert!(h.contains(flag), "bake --help lacks {flag}");
    }
}

#[test]
fn options_are_recorded_in_the_primitive_extras() {
    let dir = temp_dir("cli-options");
    let input = root("fixtures/generated/welded_sphere.glb");
    let cases: Vec<(Vec<&str>, Value)> = vec![
        (vec!["--method", "cotan"], json!({"method": "cotan"})),
        (
            vec!["--rings", "3", "--degree", "3"],
            json!({"degree": 3, "neighborhood": {"rings": 3}}),
        ),
        (
            vec!["--radius", "0.4"],
            json!({"neighborhood": {"radius": 0.4}}),
        ),
        (
            vec!["--radius-edges", "2.5"],
            json!({"neighborhood": {"radius_edges": 2.5}}),
        ),
        (
            vec!["--smooth", "2"],
            json!({"smoothing": {"iterations": 2}}),
        ),
        (
            vec!["--preset", "accurate"],
            curvbake::bake::options_json(&curvbake::curvature::Preset::Accurate.options(), 0.0),
        ),
    ];
    for (extra, want) in cases {
        let out = dir.join("o.glb");
        let mut a = vec![
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ];
        a.extend(&extra);
        ok(&a);
        let rec = &read_json_any(&out)["meshes"][0]["primitives"][0]["extras"]["curvbake"];
        for (k, v) in want.as_object().unwrap() {
            match v {
                Value::Object(m) => {
                    for (k2, v2) in m {
                        assert_eq!(&rec["options"][k][k2], v2, "{extra:?}: options.{k}.{k2}");
                    }
                }
                _ => assert_eq!(&rec["options"][k], v, "{extra:?}: options.{k}"),
            }
        }
    }
    let out = dir.join("n.glb");
    ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
        "--normalize",
        "length=2",
    ]);
    let rec = &read_json_any(&out)["meshes"][0]["primitives"][0]["extras"]["curvbake"];
    assert_eq!(rec["normalization"]["mode"], json!("length=2"));
    assert_eq!(rec["normalization"]["factor"], json!(2.0));
    assert_eq!(rec["attribute"], json!("_CURVATURE"));
    // A custom name is honoured.
    ok(&[
        "bake",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
        "--attribute",
        "_MEANCURV",
    ]);
    assert!(
        read_json_any(&out)["meshes"][0]["primitives"][0]["attributes"]
            .get("_MEANCURV")
            .is_some()
    );
}

#[test]
fn output_is_byte_identical_across_runs_and_thread_counts() {
    let dir = temp_dir("cli-determinism");
    let input = root("fixtures/real-meshes/spot.obj");
    let mut outs = Vec::new();
    for (k, threads) in ["1", "2", "2"].iter().enumerate() {
        // Same file names in separate folders: the .gltf names its .bin.
        let sub = dir.join(k.to_string());
        std::fs::create_dir_all(&sub).unwrap();
        for ext in ["glb", "gltf"] {
            let out = sub.join(format!("o.{ext}"));
            let o = curvbake(
                &[
                    "bake",
                    input.to_str().unwrap(),
                    "-o",
                    out.to_str().unwrap(),
                    "-q",
                    "--principal",
                ],
                &[("RAYON_NUM_THREADS", threads)],
            );
            assert!(o.status.success(), "{}", stderr(&o));
            let bin = if ext == "gltf" {
                // The .bin is named by its content: `o.<hash8>.bin`, the name the .gltf gives.
                let uri = read_json_any(&out)["buffers"][0]["uri"]
                    .as_str()
                    .unwrap()
                    .to_string();
                assert!(
                    uri.starts_with("o.") && uri.ends_with(".bin") && uri.len() == 14,
                    "{uri}"
                );
                std::fs::read(sub.join(uri)).ok()
            } else {
                None
            };
            outs.push((ext, std::fs::read(&out).unwrap(), bin));
        }
    }
    assert!(outs[1].2.is_some(), ".gltf output has its .bin");
    for (ext, bytes, bin) in &outs[2..] {
        let (_, b0, bin0) = outs.iter().find(|o| o.0 == *ext).unwrap();
        assert!(
            bytes == b0,
            "{ext} output differs between runs / thread counts"
        );
        assert!(
            bin == bin0,
            "{ext} .bin differs between runs / thread counts"
        );
    }
}

#[test]
fn obj_input_bakes_end_to_end() {
    let dir = temp_dir("cli-obj");
    let out = dir.join("spot.glb");
    let rep = dir.join("r.json");
    ok(&[
        "bake",
        root("fixtures/real-meshes/spot.obj").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
        "--report",
        rep.to_str().unwrap(),
    ]);
    let j = read_json_any(&out);
    let r: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    assert!(r["baked"].as_u64().unwrap() >= 1);
    let p = &j["meshes"][0]["primitives"][0];
    let acc = p["attributes"]["_CURVATURE"].as_u64().unwrap() as usize;
    assert_eq!(
        j["accessors"][acc]["count"],
        j["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize]["count"]
    );
    let h = read_f32_accessor(&j, &glb_bin(&out).unwrap(), acc);
    assert!(h.iter().all(|x| x.is_finite()));
    assert!(
        h.iter().any(|&x| x > 0.0) && h.iter().any(|&x| x < 0.0),
        "a cow has convex and concave parts"
    );
    // Split vertices (UV seams of the OBJ) were welded: fewer welded vertices than vertices.
    let pr = &r["primitives"][0];
    assert!(
        pr["welded_vertices"].as_u64().unwrap() < pr["vertices"].as_u64().unwrap(),
        "{pr}"
    );
}

#[test]
fn inspect_prints_tables_with_curvature_ranges_read_from_the_data() {
    let dir = temp_dir("cli-inspect");
    let out = dir.join("m.glb");
    ok(&[
        "bake",
        root("fixtures/generated/multi_primitive.glb")
            .to_str()
            .unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
        "--normalize",
        "bbox",
    ]);
    let o = ok(&["inspect", out.to_str().unwrap()]);
    let t = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(t.contains("meshes 2"), "{t}");
    assert!(t.contains("TRIANGLES"));
    // The _CURVATURE row of mesh 0 primitive 0 shows the true min and max of the data.
    let j = read_json_any(&out);
    let acc = j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap() as usize;
    let h = read_f32_accessor(&j, &glb_bin(&out).unwrap(), acc);
    let lo = h.iter().copied().fold(f32::INFINITY, f32::min) as f64;
    let row = t
        .lines()
        .find(|l| {
            l.starts_with("0     0     _CURVATURE")
                || (l.contains("_CURVATURE") && l.split_whitespace().next() == Some("0"))
        })
        .unwrap_or_else(|| panic!("{t}"));
    let cols: Vec<&str> = row.split_whitespace().collect();
    let shown: f64 = cols[7].parse().unwrap();
    assert!(
        (shown - lo).abs() <= 1e-6 * lo.abs().max(1.0),
        "{row} vs {lo}"
    );
    assert!(t.contains("curvature bakes"), "{t}");
    assert!(t.contains("bbox"));
    // Plain input: no bake section, still a table.
    let o = ok(&[
        "inspect",
        root("fixtures/gltf-samples/BoxVertexColors.gltf")
            .to_str()
            .unwrap(),
    ]);
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.contains("COLOR_0") && !t.contains("curvature bakes"),
        "{t}"
    );
}

#[test]
fn a_materials_that_is_not_an_array_is_one_clear_error_for_bake_and_shader_scene() {
    // glTF requires `materials` to be an array. The bake used to read any other value as "no
    // materials" (and baked every primitive) while `shader --scene` refused it; both refuse it
    // now, naming the file, and the bake writes nothing.
    let dir = temp_dir("cli-materials-object");
    let mut b = seam_split_sphere(true);
    b.json["materials"] = json!({"snow": {"name": "snow"}});
    let input = dir.join("m.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let out = dir.join("o.glb");
    let i = input.to_str().unwrap();
    for args in [
        vec!["bake", i, "-o", out.to_str().unwrap()],
        vec!["shader", "--lang", "glsl", "--scene", i],
    ] {
        let o = curvbake(&args, &[]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(o.stdout.is_empty(), "{args:?}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains("m.glb") && e.contains("'materials' must be an array"),
            "{args:?}: {e}"
        );
    }
    assert!(!out.exists());
}

#[test]
fn inspect_shows_what_auto_measured_and_chose() {
    // A coarse game-style sphere (6 x 12) and a fine one (24 x 48): auto's class, degree and
    // smoothing appear in inspect's auto table, read from the record.
    let dir = temp_dir("cli-inspect-auto");
    for (lat, lon, class, degree) in [(6, 12, "coarse (1)", "2"), (24, 48, "clean (0)", "4")] {
        let (p, t) = uv_sphere(1.0, lat, lon, false);
        let mut b = Builder::new();
        let prim = b.tri_primitive(&p, &t);
        b.mesh("s", vec![prim]);
        let input = dir.join(format!("s{lat}.glb"));
        std::fs::write(&input, b.glb()).unwrap();
        let out = dir.join(format!("o{lat}.glb"));
        ok(&[
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        let o = ok(&["inspect", out.to_str().unwrap()]);
        let t = String::from_utf8_lossy(&o.stdout).into_owned();
        let table = t
            .split("auto preset: measured and chosen")
            .nth(1)
            .unwrap_or_else(|| panic!("{t}"));
        let row = table.lines().nth(2).unwrap_or_else(|| panic!("{t}"));
        assert!(row.contains(class), "{row}");
        let cols: Vec<&str> = row
            .split("  ")
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect();
        assert_eq!(cols[6], degree, "{row}");
        assert_eq!(cols[7], "2 rings", "{row}");
        assert_eq!(cols[8], "0 steps", "{row}");
        // The record says the same.
        let j = read_json_any(&out);
        let a = &j["meshes"][0]["primitives"][0]["extras"]["curvbake"]["auto"];
        assert_eq!(a["coarse"], json!(lat == 6), "{a}");
    }
}
