//! `curvbake view`: the page's payload (the vendored three.js byte for byte as npm ships it,
//! the emitted GLSL snippets verbatim, the mesh and its baked curvature), the in-memory bake
//! of an unbaked input, the AO overlay, and the output guard. The page in a browser is
//! tests/node/view.test.mjs.

mod common;

use common::*;
use curvbake::job::{view_file, ViewJob};
use curvbake::shading::effects::Effects;
use curvbake::view::{AoChoice, ViewOptions};
use curvbake::ErrorKind;
use serde_json::Value;
use std::path::{Path, PathBuf};

const SPOT: &str = "fixtures/real-meshes/spot.obj";

fn view(input: &Path, output: PathBuf, options: ViewOptions) -> curvbake::Result<Value> {
    view_file(&ViewJob {
        input: input.to_path_buf(),
        output: output.clone(),
        options,
        allow_external_uris: false,
        max_memory: None,
    })?;
    Ok(payload(&std::fs::read_to_string(output).unwrap()))
}

/// The JSON the page carries (`window.CURVBAKE = ...;`).
fn payload(html: &str) -> Value {
    let start = html.find("window.CURVBAKE = ").expect("payload") + "window.CURVBAKE = ".len();
    let end = start + html[start..].find(";</script>").expect("payload end");
    serde_json::from_str(&html[start..end]).expect("payload is JSON")
}

fn f32s(b64: &Value) -> Vec<f32> {
    let bytes = curvbake::gltf::datauri::base64_decode(b64.as_str().unwrap().as_bytes()).unwrap();
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

#[test]
fn vendored_three_is_the_npm_package_byte_for_byte_and_the_page_carries_it() {
    let npm = root("tests/node/node_modules/three");
    let pkg: Value = serde_json::from_slice(
        &std::fs::read(npm.join("package.json")).expect("npm install three (scripts/setup.sh)"),
    )
    .unwrap();
    assert_eq!(pkg["version"], "0.187.0", "the pinned three.js");
    let dir = temp_dir("view-three");
    let p = view(&root(SPOT), dir.join("spot.html"), ViewOptions::default()).unwrap();
    for (vendored, published, key) in [
        ("three.core.js", "build/three.core.js", "core"),
        ("three.module.js", "build/three.module.js", "module"),
        ("LICENSE", "LICENSE", "license"),
    ] {
        let ours = std::fs::read(root("assets/three").join(vendored)).unwrap();
        assert!(
            ours == std::fs::read(npm.join(published)).unwrap(),
            "assets/three/{vendored} differs from three@0.187.0's {published}"
        );
        assert!(
            p["three"][key].as_str().unwrap().as_bytes() == ours,
            "the page's {key} differs from assets/three/{vendored}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The page shades with the shipped snippet file, byte for byte, and holds no other definition
/// of its functions (no copy in the viewer's own script).
#[test]
fn the_page_carries_the_shipped_glsl_snippet_and_no_copy_of_it() {
    let dir = temp_dir("view-snippet");
    let out = dir.join("spot.html");
    let options = ViewOptions {
        effects: Some(Effects::from_list("ambient-attenuation").unwrap()),
        ..Default::default()
    };
    let p = view(&root(SPOT), out.clone(), options).unwrap();
    let shipped = std::fs::read_to_string(root("shader_snippets/curvature_lighting.glsl")).unwrap();
    assert!(
        p["snippet"].as_str() == Some(shipped.as_str()),
        "the page's snippet is not the shipped file"
    );
    let html = std::fs::read_to_string(&out).unwrap();
    for def in [
        "float curv_from_baked(",
        "float curv_diffuse_gain(",
        "float curv_ambient_attenuation(",
        "struct CurvLightingParams",
        "vec3 curv_shade(",
    ] {
        assert_eq!(
            html.matches(def).count(),
            1,
            "{def} defined once, in the snippet"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_unbaked_input_is_baked_in_memory_with_the_defaults_and_says_so() {
    let dir = temp_dir("view-unbaked");
    let p = view(&root(SPOT), dir.join("spot.html"), ViewOptions::default()).unwrap();
    let notes: Vec<&str> = p["data"]["notes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert!(
        notes.iter().any(|n| n.contains("baked in memory")),
        "{notes:?}"
    );
    assert!(
        notes
            .iter()
            .any(|n| n.contains("both effects, default parameters")),
        "{notes:?}"
    );
    // Both effects with the defaults.
    let both = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
    assert_eq!(Effects::from_json(&p["data"]["effects"]).unwrap(), both);
    // The values are a default bake's: every welded vertex's H is one of the baked file's, and
    // the extremes agree; the raw bake's scale is the bounding-box diagonal.
    let out = dir.join("spot.glb");
    let o = curvbake(
        &[
            "bake",
            root(SPOT).to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json = read_json_any(&out);
    let prim = &json["meshes"][0]["primitives"][0];
    let baked = read_f32_accessor(
        &json,
        &glb_bin(&out).unwrap(),
        prim["attributes"]["_CURVATURE"].as_u64().unwrap() as usize,
    );
    let page = f32s(&p["geometry"]["h"]);
    assert_eq!(page.len(), p["data"]["vertices"].as_u64().unwrap() as usize);
    let mut set: Vec<u32> = baked.iter().map(|x| x.to_bits()).collect();
    set.sort_unstable();
    for h in &page {
        assert!(
            set.binary_search(&h.to_bits()).is_ok(),
            "H {h} is not a baked value"
        );
    }
    let max = |v: &[f32]| v.iter().copied().fold(f32::MIN, f32::max);
    assert_eq!(max(&page), max(&baked));
    let pos = f32s(&p["geometry"]["positions"]);
    let (lo, hi) = (0..3).fold(([f64::MAX; 3], [f64::MIN; 3]), |(mut lo, mut hi), k| {
        for q in pos.chunks_exact(3) {
            lo[k] = lo[k].min(q[k] as f64);
            hi[k] = hi[k].max(q[k] as f64);
        }
        (lo, hi)
    });
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let scale = p["data"]["scale"].as_f64().unwrap();
    assert!(
        (scale - diag).abs() <= 1e-6 * diag,
        "scale {scale} vs diagonal {diag}"
    );
    assert!(
        p["geometry"]["ao"].is_null(),
        "no calibration, no --ao: no overlay"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_baked_asset_keeps_its_values_effects_and_scale_and_ao_is_traced_when_asked() {
    let dir = temp_dir("view-baked");
    let lit = dir.join("lit.glb");
    let o = curvbake(
        &[
            "bake",
            root(SPOT).to_str().unwrap(),
            "-o",
            lit.to_str().unwrap(),
            "--normalize",
            "bbox",
            "--effects",
            "ambient-attenuation",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let options = ViewOptions {
        ao: AoChoice::On,
        rays: curvbake::lighting::RayOptions {
            rays: 16,
            ..Default::default()
        },
        ..Default::default()
    };
    let p = view(&lit, dir.join("lit.html"), options).unwrap();
    assert!(
        p["data"]["notes"].as_array().unwrap().is_empty(),
        "{}",
        p["data"]["notes"]
    );
    let atten = Effects::from_list("ambient-attenuation").unwrap();
    assert_eq!(Effects::from_json(&p["data"]["effects"]).unwrap(), atten);
    assert_eq!(p["data"]["scale"], 1.0, "scale-free values");
    assert_eq!(p["data"]["materials"], serde_json::json!([0]));
    let ao = f32s(&p["geometry"]["ao"]);
    assert_eq!(ao.len(), p["data"]["vertices"].as_u64().unwrap() as usize);
    assert!(
        ao.iter()
            .all(|a| (0.0..=1.0).contains(a) && (a * 16.0).fract() == 0.0),
        "AO in multiples of 1/16"
    );
    assert!(
        ao.iter().any(|&a| a < 0.75) && ao.contains(&1.0),
        "the cow has open and occluded vertices"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_page_never_overwrites_the_input_and_errors_write_nothing() {
    let dir = temp_dir("view-guard");
    let input = dir.join("spot.obj");
    std::fs::copy(root(SPOT), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let o = curvbake(
        &[
            "view",
            input.to_str().unwrap(),
            "-o",
            input.to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("refusing to overwrite") && err.lines().count() == 1,
        "{err}"
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let e = view(
        &input,
        dir.join("spot.html"),
        ViewOptions {
            mesh: 3,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.kind(), ErrorKind::Usage);
    assert!(e.to_string().contains("--mesh 3"), "{e}");
    let e = view(
        &input,
        dir.join("spot.html"),
        ViewOptions {
            effects: Some(Effects::default()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("no effect"), "{e}");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names, ["spot.obj"], "nothing written beside the input");
    std::fs::remove_dir_all(dir).unwrap();
}

/// A calibrated material (its profile baked in): the page traces the AO overlay by default,
/// with the calibration record's rays, distance and seed, carries the record into the profile it
/// exports, and says that the fitted ambient scale is the engine's to apply.
#[test]
fn a_calibrated_material_gets_the_ao_overlay_traced_as_its_record_says() {
    let dir = temp_dir("view-calibrated");
    let profile = dir.join("p.json");
    let lit = dir.join("cal.glb");
    for args in [
        vec![
            "calibrate",
            root(SPOT).to_str().unwrap(),
            "-o",
            profile.to_str().unwrap(),
            "--rays",
            "8",
            "--radius",
            "0.01",
            "--effects",
            "ambient-attenuation",
            "-q",
        ],
        vec![
            "bake",
            root(SPOT).to_str().unwrap(),
            "-o",
            lit.to_str().unwrap(),
            "--profile",
            profile.to_str().unwrap(),
            "-q",
        ],
    ] {
        let o = curvbake(&args, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let record =
        read_json_any(&lit)["materials"][0]["extras"]["curvature_lighting"]["calibration"].clone();
    assert_eq!(record["rays_per_vertex"], 8);
    let p = view(&lit, dir.join("cal.html"), ViewOptions::default()).unwrap();
    assert_eq!(p["data"]["calibration"], record);
    let ao = f32s(&p["geometry"]["ao"]);
    assert_eq!(ao.len(), p["data"]["vertices"].as_u64().unwrap() as usize);
    assert!(
        ao.iter().all(|a| (a * 8.0).fract() == 0.0) && ao.iter().any(|a| (a * 8.0) % 2.0 == 1.0),
        "AO in multiples of 1/8 (the record's 8 rays), not of the default's"
    );
    let notes = p["data"]["notes"].to_string();
    assert!(notes.contains("ambient_scale"), "{notes}");
    // --ao off wins over the record.
    let off = ViewOptions {
        ao: AoChoice::Off,
        ..Default::default()
    };
    let p = view(&lit, dir.join("off.html"), off).unwrap();
    assert!(p["geometry"]["ao"].is_null());
    std::fs::remove_dir_all(dir).unwrap();
}

/// Two materials with different curvature lighting on one mesh (and two primitives sharing one
/// POSITION accessor): the page starts from the effects any of them calls for, lists both
/// materials for the profile and says that the profile gives both the page's values. Baked
/// with effects on one material only, the other's primitives carry no curvature: the page
/// draws the rest and says what it left out.
#[test]
fn materials_that_differ_are_named_and_unbaked_primitives_are_left_out() {
    let dir = temp_dir("view-materials");
    let input = root("fixtures/generated/multi_primitive.glb");
    let profile = dir.join("p.json");
    std::fs::write(
        &profile,
        r#"{"materials": {"0": {"diffuse_gain": {"alpha": 0.5, "mu": -2, "sigma": 4}},
                          "1": {"ambient_attenuation": {"lambda": 0.2, "gamma": 1.5}}}}"#,
    )
    .unwrap();
    let bake = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ];
        args.extend_from_slice(extra);
        let o = curvbake(&args, &[]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let both = dir.join("both.glb");
    bake(&both, &["--profile", profile.to_str().unwrap()]);
    let notes = |p: &Value| p["data"]["notes"].to_string();
    let p = view(&both, dir.join("both0.html"), ViewOptions::default()).unwrap();
    assert_eq!(p["data"]["materials"], serde_json::json!([0, 1]));
    assert!(notes(&p).contains("differ"), "{}", notes(&p));
    assert!(!notes(&p).contains("not shown"), "{}", notes(&p));
    let e = Effects::from_json(&p["data"]["effects"]).unwrap();
    assert_eq!(e.diffuse_gain.unwrap().alpha, 0.5);
    assert_eq!(e.ambient_attenuation.unwrap().lambda, 0.2);
    let full = p["data"]["triangles"].as_u64().unwrap();
    for mesh in [0, 1] {
        let options = ViewOptions {
            mesh,
            ..Default::default()
        };
        let p = view(&both, dir.join(format!("both-{mesh}.html")), options).unwrap();
        let n = p["data"]["vertices"].as_u64().unwrap() as usize;
        let h = f32s(&p["geometry"]["h"]);
        assert_eq!(h.len(), n);
        assert!(h.iter().all(|x| x.is_finite()));
        assert_eq!(f32s(&p["geometry"]["positions"]).len(), 3 * n);
        assert_eq!(f32s(&p["geometry"]["normals"]).len(), 3 * n);
    }
    let one = dir.join("one.glb");
    bake(&one, &["--effects", "diffuse-gain", "--material", "0"]);
    let p = view(&one, dir.join("one.html"), ViewOptions::default()).unwrap();
    assert_eq!(p["data"]["materials"], serde_json::json!([0]));
    assert!(notes(&p).contains("not shown"), "{}", notes(&p));
    assert!(!notes(&p).contains("differ"), "{}", notes(&p));
    let part = p["data"]["triangles"].as_u64().unwrap();
    assert!(part > 0 && part < full, "{part} of {full} triangles drawn");
    let tri = curvbake::gltf::datauri::base64_decode(
        p["geometry"]["indices"].as_str().unwrap().as_bytes(),
    )
    .unwrap();
    let n = p["data"]["vertices"].as_u64().unwrap() as u32;
    assert_eq!(tri.len() as u64, 12 * part);
    assert!(tri
        .chunks_exact(4)
        .all(|c| u32::from_le_bytes(c.try_into().unwrap()) < n));
    std::fs::remove_dir_all(dir).unwrap();
}

/// A baked value that is not finite (a file edited after the bake) is refused with the
/// primitive, the accessor and the vertex, and no page is written.
#[test]
fn a_non_finite_baked_value_is_refused_naming_where_it_is() {
    let dir = temp_dir("view-non-finite");
    let lit = dir.join("lit.glb");
    let o = curvbake(
        &[
            "bake",
            root(SPOT).to_str().unwrap(),
            "-o",
            lit.to_str().unwrap(),
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json = read_json_any(&lit);
    let acc = json["meshes"][0]["primitives"][0]["extras"]["curvbake"]["accessor"]
        .as_u64()
        .unwrap() as usize;
    let a = &json["accessors"][acc];
    let bv = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let components = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let at = bv["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0);
    // GLB: 12-byte header, JSON chunk (8-byte header + its length), BIN chunk header.
    let mut bytes = std::fs::read(&lit).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let start = 20 + json_len + 8 + at as usize;
    for c in 0..components {
        bytes[start + 4 * c..start + 4 * c + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    }
    std::fs::write(&lit, &bytes).unwrap();
    let page = dir.join("lit.html");
    let e = view(&lit, page.clone(), ViewOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mesh 0 primitive 0")
            && e.contains(&format!("accessor {acc}"))
            && e.contains("vertex 0")
            && e.contains("not finite"),
        "{e}"
    );
    assert!(!page.exists(), "no page written");
    assert_eq!(
        std::fs::read(&lit).unwrap(),
        bytes,
        "the input is unchanged"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
