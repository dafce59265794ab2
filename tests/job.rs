//! The library's whole-job entry points, called as a library user (a Python binding) would:
//! the calibrated-lighting invariant holds without the CLI, errors come with the right kind,
//! and a batch returns every file's own result.

mod common;

use common::*;
use curvbake::curvature::flags::CurvatureFlags;
use curvbake::curvature::{Neighborhood, Preset};
use curvbake::job::batch::{run_batch, BatchJob};
use curvbake::job::{bake_file, BakeJob, BakeSettings, Profile};
use curvbake::memory::Limit;
use curvbake::ErrorKind;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

const RADIUS: f64 = 0.02;

/// A calibrated profile as `curvbake calibrate` writes it for a material: effects plus the
/// radius they were fitted at.
fn calibrated_profile() -> Profile {
    Profile::Json(json!({
        "diffuse_gain": {"alpha": 0.3, "mu": 0.1, "sigma": 0.5},
        "calibration": {"curvature_radius": RADIUS}
    }))
}

fn job(input: &Path, output: PathBuf, settings: BakeSettings) -> BakeJob {
    BakeJob {
        input: input.to_path_buf(),
        output,
        report: None,
        settings,
    }
}

/// The baked `_CURVATURE` values and the bake record of the first primitive.
fn baked(path: &Path) -> (Vec<f32>, Value) {
    let doc = curvbake::load::load_input(path, false).unwrap();
    let p = &doc.json["meshes"][0]["primitives"][0];
    let acc = p["attributes"]["_CURVATURE"].as_u64().unwrap() as usize;
    let values = curvbake::gltf::accessor::decode(&doc, acc).unwrap().values;
    let record = p["extras"]["curvbake"].clone();
    (values.iter().map(|&v| v as f32).collect(), record)
}

#[test]
fn a_library_bake_with_a_calibrated_profile_bakes_the_calibrated_curvature() {
    let dir = temp_dir("job-calibrated");
    let spot = root("fixtures/real-meshes/spot.obj");
    // A preset a caller might pass: the calibration still decides the curvature.
    let settings = BakeSettings {
        preset: Preset::Accurate,
        profile: Some(calibrated_profile()),
        ..BakeSettings::default()
    };
    let out = dir.join("spot.glb");
    bake_file(&job(&spot, out.clone(), settings.clone()), &mut |_, _| {}).unwrap();
    let (values, record) = baked(&out);
    assert_eq!(record["preset"], json!("calibrated"), "{record}");

    let src = curvbake::lighting::source::mesh_sources(
        &curvbake::load::load_input(&spot, false).unwrap(),
        0.0,
    )
    .unwrap();
    let opts = curvbake::lighting::curvature_options(RADIUS);
    let inputs = curvbake::curvature::Inputs::default();
    let expect = curvbake::curvature::estimate(&src[0].welded.mesh, &opts, inputs)
        .unwrap()
        .curvature
        .mean;
    assert_eq!(values.len(), src[0].welded.remap.len());
    for (i, &w) in src[0].welded.remap.iter().enumerate() {
        let e = expect[w as usize];
        assert!(
            (f64::from(values[i]) - e).abs() <= 1e-6 * e.abs().max(1.0),
            "vertex {i}: baked {} expected {e}",
            values[i]
        );
    }

    // A flag that would change that curvature is refused, as a usage error, nothing written.
    let rings = BakeSettings {
        curvature: CurvatureFlags {
            neighborhood: Neighborhood::rings(3),
            ..CurvatureFlags::default()
        },
        ..settings.clone()
    };
    let refused = dir.join("refused.glb");
    let e = bake_file(&job(&spot, refused.clone(), rings), &mut |_, _| {}).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Usage, "{e}");
    assert!(
        e.to_string()
            .contains("--rings conflicts with calibrated lighting"),
        "{e}"
    );
    assert!(!refused.exists());
    // The calibration's radius is a `--scale` fraction: `--scale {r}d` is that same curvature
    // (the same bytes); any other length is refused.
    let same = BakeSettings {
        curvature: CurvatureFlags {
            scale: Some(curvbake::curvature::ScaleLength::Diagonal(RADIUS)),
            ..CurvatureFlags::default()
        },
        ..settings.clone()
    };
    let again = dir.join("again.glb");
    bake_file(&job(&spot, again.clone(), same), &mut |_, _| {}).unwrap();
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&out).unwrap());
    assert_eq!(record["method"], json!("scale"), "{record}");
    assert_eq!(
        record["scale"]["diagonal_fraction"],
        json!(RADIUS),
        "{record}"
    );
    for length in [
        curvbake::curvature::ScaleLength::Diagonal(2.0 * RADIUS),
        curvbake::curvature::ScaleLength::Units(0.05),
    ] {
        let other = BakeSettings {
            curvature: CurvatureFlags {
                scale: Some(length),
                ..CurvatureFlags::default()
            },
            ..settings.clone()
        };
        let e = bake_file(&job(&spot, refused.clone(), other), &mut |_, _| {}).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Usage, "{e}");
        assert!(
            e.to_string()
                .contains("a length scale (--scale, --scale-from, --same-scale) conflicts with calibrated lighting"),
            "{e}"
        );
    }
    assert!(!refused.exists());
}

#[test]
fn errors_come_with_their_kind() {
    let dir = temp_dir("job-kinds");
    let sphere = dir.join("sphere.glb");
    std::fs::write(&sphere, seam_split_sphere(true).glb()).unwrap();
    let out = dir.join("o.glb");
    let kind = |input: &Path, settings: BakeSettings| {
        let e = bake_file(&job(input, out.clone(), settings), &mut |_, _| {}).unwrap_err();
        assert!(!out.exists(), "{e}");
        (e.kind(), e.to_string())
    };

    let (k, m) = kind(&dir.join("missing.glb"), BakeSettings::default());
    assert_eq!(k, ErrorKind::Io, "{m}");
    assert!(m.contains("missing.glb"), "{m}");

    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"glTF\x02\0\0\0garbage").unwrap();
    let (k, m) = kind(&broken, BakeSettings::default());
    assert_eq!(k, ErrorKind::Input, "{m}");

    let degree = BakeSettings {
        curvature: CurvatureFlags {
            degree: Some(5),
            ..CurvatureFlags::default()
        },
        ..BakeSettings::default()
    };
    let (k, m) = kind(&sphere, degree);
    assert_eq!(k, ErrorKind::Usage, "{m}");
    assert!(m.contains("--degree") && m.contains('5'), "{m}");

    let tiny = BakeSettings {
        max_memory: Some(Limit {
            bytes: 1024,
            source: "the test".into(),
        }),
        ..BakeSettings::default()
    };
    let (k, m) = kind(&sphere, tiny);
    assert_eq!(k, ErrorKind::ResourceLimit, "{m}");
    assert!(m.contains("the test") && m.contains("sphere.glb"), "{m}");

    // The same settings bake when nothing is wrong.
    bake_file(
        &job(&sphere, out.clone(), BakeSettings::default()),
        &mut |_, _| {},
    )
    .unwrap();
    assert!(out.exists());
}

#[test]
fn a_batch_returns_each_files_result_and_outputs_equal_single_bakes() {
    let dir = temp_dir("job-batch");
    let src = dir.join("src");
    std::fs::create_dir_all(&src).unwrap();
    std::fs::write(src.join("a.glb"), seam_split_sphere(true).glb()).unwrap();
    std::fs::write(src.join("b.glb"), multi_primitive().glb()).unwrap();
    std::fs::write(src.join("c.glb"), b"glTF\x02\0\0\0garbage").unwrap();
    let out = dir.join("out");
    let settings = BakeSettings {
        preset: Preset::Fast,
        ..BakeSettings::default()
    };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let summary = run_batch(
        &BatchJob {
            inputs: vec![src.clone()],
            out_dir: out.clone(),
            settings: settings.clone(),
            shard: None,
            summary: None,
        },
        &|done, total| {
            assert!(done <= total && total == 3);
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        },
    )
    .unwrap();
    assert_eq!(calls.into_inner(), 4, "once at the start, once per file");
    let names: Vec<_> = summary
        .files
        .iter()
        .map(|f| f.input.file_name().unwrap().to_str().unwrap())
        .collect();
    assert_eq!(names, ["a.glb", "b.glb", "c.glb"]);
    assert_eq!(summary.failed(), 1);
    let e = summary.files[2].result.as_ref().unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Input);
    assert!(e.to_string().contains("c.glb"), "{e}");
    assert!(!out.join("c.glb").exists());
    for f in &summary.files[..2] {
        let rep = f.result.as_ref().unwrap();
        assert!(rep.baked() > 0);
        let single = dir.join(f.input.file_name().unwrap());
        bake_file(
            &job(&f.input, single.clone(), settings.clone()),
            &mut |_, _| {},
        )
        .unwrap();
        assert_eq!(
            std::fs::read(&single).unwrap(),
            std::fs::read(&f.output).unwrap()
        );
    }
    let j = summary.to_json();
    assert_eq!(
        (j["inputs"].as_u64(), j["ok"].as_u64(), j["failed"].as_u64()),
        (Some(3), Some(2), Some(1))
    );
    assert_eq!(j["files"][2]["status"], json!("failed"));
    assert!(j["files"][2].get("output").is_none());
    assert_eq!(j["files"][0]["baked"], json!(1));

    // Settings are checked before any file: a usage error, no output folder made.
    let bad = BatchJob {
        inputs: vec![src],
        out_dir: dir.join("never"),
        settings: BakeSettings {
            weld_tolerance: -1.0,
            ..settings
        },
        shard: None,
        summary: None,
    };
    let e = run_batch(&bad, &|_, _| {}).unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Usage, "{e}");
    assert!(!dir.join("never").exists());
}
