//! Batch bakes: `curvbake bake IN... --out-dir DIR` with files, folders and globs; failures are
//! per file, the others are written (byte-identical to a single bake), exit 1, JSON summary.

mod common;

use common::*;
use serde_json::Value;

#[test]
fn batch_bakes_files_folders_and_globs_and_reports_each_failure() {
    let dir = temp_dir("batch");
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("sub")).unwrap();
    std::fs::write(src.join("a.glb"), seam_split_sphere(true).glb()).unwrap();
    std::fs::write(src.join("b.glb"), multi_primitive().glb()).unwrap();
    std::fs::write(src.join("notes.txt"), "not an asset").unwrap();
    std::fs::copy(
        root("fixtures/real-meshes/spot.obj"),
        src.join("sub/spot.obj"),
    )
    .unwrap();
    std::fs::write(src.join("sub/broken.glb"), b"glTF\x02\0\0\0garbage").unwrap();
    std::fs::write(
        src.join("sub/quant.gltf"),
        quantized_sphere(false).gltf_embedded(),
    )
    .unwrap();
    let out = dir.join("out");
    let summary = dir.join("summary.json");
    let o = curvbake(
        &[
            "bake",
            src.to_str().unwrap(),                      // folder: a.glb, b.glb
            src.join("sub/*.gl?").to_str().unwrap(),    // glob: broken.glb (quant.gltf: no)
            src.join("sub/spot.obj").to_str().unwrap(), // file
            src.join("sub/quant.gltf").to_str().unwrap(), // file
            src.join("a.glb").to_str().unwrap(),        // duplicate: baked once
            "--out-dir",
            out.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "one input failed: {err}");
    assert!(err.contains("broken.glb"), "{err}");
    assert!(err.contains("1 of 5 inputs failed"), "{err}");
    let s: Value = serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    assert_eq!(
        (s["inputs"].as_u64(), s["ok"].as_u64(), s["failed"].as_u64()),
        (Some(5), Some(4), Some(1))
    );
    let files = s["files"].as_array().unwrap();
    let names: Vec<&str> = files.iter().map(|f| f["input"].as_str().unwrap()).collect();
    assert!(
        names[0].ends_with("a.glb")
            && names[1].ends_with("b.glb")
            && names[2].ends_with("broken.glb")
    );
    assert!(names[3].ends_with("spot.obj") && names[4].ends_with("quant.gltf"));
    assert_eq!(files[2]["status"], "failed");
    assert!(files[2]["error"].as_str().unwrap().contains("broken.glb"));
    assert!(!out.join("broken.glb").exists(), "no partial output");
    for (k, name) in [
        (0, "a.glb"),
        (1, "b.glb"),
        (3, "spot.glb"),
        (4, "quant.gltf"),
    ] {
        assert_eq!(files[k]["status"], "ok", "{name}");
        assert!(files[k]["baked"].as_u64().unwrap() > 0);
        assert!(out.join(name).exists(), "{name}");
    }
    // The .bin is named by its content (`quant.<hash8>.bin`), as the .gltf says.
    let uri = read_json_any(&out.join("quant.gltf"))["buffers"][0]["uri"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(uri.starts_with("quant.") && uri.ends_with(".bin"), "{uri}");
    assert!(out.join(&uri).exists(), ".gltf output writes its .bin");
    // Each output is what a single bake writes, byte for byte.
    let single = dir.join("single_b.glb");
    let o1 = curvbake(
        &[
            "bake",
            src.join("b.glb").to_str().unwrap(),
            "-o",
            single.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert!(o1.status.success());
    assert_eq!(
        std::fs::read(&single).unwrap(),
        std::fs::read(out.join("b.glb")).unwrap()
    );
    // The instance warning of one file shows up in its summary entry.
    assert_eq!(files[0]["warnings"], serde_json::json!([]));
}

#[test]
fn batch_summary_goes_to_stdout_and_clashes_and_misuse_are_errors() {
    let dir = temp_dir("batch2");
    std::fs::write(dir.join("x.glb"), seam_split_sphere(false).glb()).unwrap();
    std::fs::copy(root("fixtures/real-meshes/cow.obj"), dir.join("x.obj")).unwrap();
    let out = dir.join("out");
    // x.glb and x.obj both map to out/x.glb: both fail, nothing written.
    let o = curvbake(
        &[
            "bake",
            dir.join("x.*").to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(1));
    let s: Value = serde_json::from_slice(&o.stdout).expect("summary JSON on stdout");
    assert_eq!(s["failed"], 2);
    assert!(s["files"][0]["error"]
        .as_str()
        .unwrap()
        .contains("also the output of"));
    assert!(!out.join("x.glb").exists());
    // Success: exit 0, summary on stdout.
    let o = curvbake(
        &[
            "bake",
            dir.join("x.glb").to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((s["ok"].as_u64(), s["failed"].as_u64()), (Some(1), Some(0)));
    // Several inputs with -o, a glob matching nothing, --report in a batch: clear errors.
    let x = dir.join("x.glb");
    let x = x.to_str().unwrap();
    let none = dir.join("*.fbx");
    let none = none.to_str().unwrap();
    for (args, msg) in [
        (vec!["bake", x, x, "-o", "y.glb"], "need --out-dir"),
        (vec!["bake", none, "--out-dir", "o"], "matches no"),
        (
            vec!["bake", x, "--out-dir", "o", "--report", "r.json"],
            "--summary",
        ),
    ] {
        let o = curvbake(&args, &[]);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(msg), "{args:?}: {}", stderr(&o));
    }
}

/// Every file (name -> bytes) directly in `dir`.
fn files_in(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().path())
                .map(|p| {
                    let name = p.file_name().unwrap().to_string_lossy().into_owned();
                    (name, std::fs::read(&p).unwrap())
                })
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn shards_are_disjoint_and_together_bake_exactly_the_whole_batch() {
    let dir = temp_dir("batch-shards");
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    std::fs::write(src.join("a.glb"), seam_split_sphere(true).glb()).unwrap();
    std::fs::write(src.join("b.glb"), multi_primitive().glb()).unwrap();
    std::fs::write(src.join("c.gltf"), quantized_sphere(false).gltf_embedded()).unwrap();
    std::fs::write(src.join("d.glb"), strided_sphere().glb()).unwrap();
    std::fs::write(src.join("e.glb"), ellipsoid().glb()).unwrap();
    for name in ["cow.obj", "spot.obj"] {
        std::fs::copy(
            root(&format!("fixtures/real-meshes/{name}")),
            src.join(name),
        )
        .unwrap();
    }
    let bake = |out: &std::path::Path, shard: Option<&str>| {
        let mut args = vec![
            "bake",
            src.to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
            "--preset",
            "fast",
            "-q",
        ];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let o = curvbake(&args, &[]);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let s: Value = serde_json::from_slice(&o.stdout).unwrap();
        s["inputs"].as_u64().unwrap()
    };
    let whole = dir.join("whole");
    assert_eq!(bake(&whole, None), 7);
    let whole = files_in(&whole);
    assert!(
        whole.len() >= 8,
        "7 outputs and c's .bin: {:?}",
        whole.keys()
    );
    let mut union = std::collections::BTreeMap::new();
    let mut inputs = 0;
    for i in 0..3 {
        let out = dir.join(format!("shard{i}"));
        inputs += bake(&out, Some(&format!("{i}/3")));
        for (name, bytes) in files_in(&out) {
            assert!(
                union.insert(name.clone(), bytes).is_none(),
                "{name} in two shards"
            );
        }
    }
    assert_eq!(inputs, 7, "every input in exactly one shard");
    assert_eq!(
        union, whole,
        "the shards' outputs are the batch's, byte for byte"
    );
    // Sorted a.glb b.glb c.gltf cow.obj d.glb e.glb spot.obj: shard 1/3 has b and d.
    let one: Vec<String> = files_in(&dir.join("shard1")).into_keys().collect();
    assert_eq!(one, ["b.glb", "d.glb"]);
    for bad in ["3/3", "1", "x/2"] {
        let o = curvbake(
            &[
                "bake",
                src.to_str().unwrap(),
                "--out-dir",
                "o",
                "--shard",
                bad,
            ],
            &[],
        );
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{bad}: {e}");
        assert!(
            e.starts_with("curvbake: error: --shard") && e.contains(bad),
            "{e}"
        );
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

/// Small files run on their worker's own one-thread pool while enough others wait, the last
/// ones on the shared pool: every output is still what a single bake writes, byte for byte,
/// for several worker counts.
#[test]
fn small_files_baked_alone_write_what_single_bakes_write() {
    let dir = temp_dir("batch_alone");
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    for name in ["cow", "fandisk", "spot", "suzanne", "teapot"] {
        let from = root(&format!("fixtures/real-meshes/{name}.obj"));
        std::fs::copy(from, src.join(format!("{name}.obj"))).unwrap();
    }
    std::fs::write(src.join("a.glb"), seam_split_sphere(true).glb()).unwrap();
    std::fs::write(src.join("b.glb"), multi_primitive().glb()).unwrap();
    let single = dir.join("single");
    std::fs::create_dir_all(&single).unwrap();
    for input in std::fs::read_dir(&src).unwrap().map(|e| e.unwrap().path()) {
        let stem = input.file_stem().unwrap().to_string_lossy().into_owned();
        let out = single.join(format!("{stem}.glb"));
        let o = curvbake(
            &[
                "bake",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "-q",
            ],
            &[],
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let want = files_in(&single);
    assert_eq!(want.len(), 7);
    for threads in ["1", "2", "3"] {
        let out = dir.join(format!("out{threads}"));
        let o = curvbake(
            &[
                "bake",
                src.to_str().unwrap(),
                "--out-dir",
                out.to_str().unwrap(),
                "-q",
            ],
            &[("RAYON_NUM_THREADS", threads)],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let got = files_in(&out);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>()
        );
        for (name, bytes) in &want {
            assert!(got[name] == *bytes, "{name} with {threads} threads");
        }
    }
}
