//! `curvbake shader` end to end: the printed snippet for --effects and --scene (.gltf and .glb),
//! --eval-grid, and clear errors for bad input.

use curvbake::shading::effects::Effects;
use curvbake::shading::{model, scene, snippet, Language};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn curvbake(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_curvbake"))
        .args(args)
        .output()
        .expect("run curvbake")
}

fn ok(args: &[&str]) -> String {
    let out = curvbake(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn fails(args: &[&str]) -> String {
    let out = curvbake(args);
    assert_eq!(out.status.code(), Some(1), "{args:?} should fail");
    assert!(out.stdout.is_empty(), "no partial output on error");
    String::from_utf8(out.stderr).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvbake-cli-shader-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn scene_json() -> Value {
    json!({
        "asset": {"version": "2.0"},
        "materials": [
            {"name": "rock", "extras": {"curvature_lighting": {
                "diffuse_gain": {"alpha": 0.8, "mu": -1.5, "sigma": 2.0}}, "keep": 1}},
            {"name": "metal"}
        ]
    })
}

/// A GLB holding only a JSON chunk (padded with spaces to 4 bytes, as the spec requires).
fn write_glb(path: &Path, json: &Value) {
    let mut text = serde_json::to_vec(json).unwrap();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut b = Vec::new();
    b.extend_from_slice(b"glTF");
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&(12 + 8 + text.len() as u32).to_le_bytes());
    b.extend_from_slice(&(text.len() as u32).to_le_bytes());
    b.extend_from_slice(b"JSON");
    b.extend_from_slice(&text);
    std::fs::write(path, b).unwrap();
}

#[test]
fn prints_the_shipped_snippets_and_subsets() {
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("shader_snippets/curvature_lighting.wgsl"),
    )
    .unwrap();
    assert_eq!(ok(&["shader", "--lang", "wgsl"]), shipped);
    let both = ok(&[
        "shader",
        "--lang",
        "glsl",
        "--effects",
        "diffuse-gain,ambient-attenuation",
    ]);
    assert_eq!(both, ok(&["shader", "--lang", "glsl"]));
    let gain = ok(&["shader", "--lang", "glsl", "--effects", "diffuse-gain"]);
    assert_eq!(
        gain,
        snippet::emit(Language::Glsl, &Effects::from_list("diffuse-gain").unwrap())
    );
    assert!(gain.contains("curv_diffuse_gain(") && !gain.contains("curv_ambient_attenuation("));
    let none = ok(&["shader", "--lang", "wgsl", "--effects", "none"]);
    assert!(!none.contains("CurvLightingParams") && none.contains("fn curv_shade("));
}

#[test]
fn scene_materials_choose_the_effects_gltf_and_glb() {
    let gltf = scratch("scene.gltf");
    std::fs::write(&gltf, serde_json::to_vec(&scene_json()).unwrap()).unwrap();
    let glb = scratch("scene.glb");
    write_glb(&glb, &scene_json());
    for path in [&gltf, &glb] {
        let p = path.to_str().unwrap();
        let before = std::fs::read(path).unwrap();
        let out = ok(&["shader", "--lang", "wgsl", "--scene", p]);
        let materials = scene::material_effects(&scene_json()).unwrap();
        let effects = scene::union(&materials);
        let want = snippet::emit_with_notes(
            Language::Wgsl,
            &effects,
            &scene::notes(p, &materials, &effects),
        );
        assert_eq!(out, want);
        assert!(out.contains("fn curv_diffuse_gain(") && !out.contains("curv_ambient_attenuation"));
        assert!(out.contains("material 0 'rock': diffuse gain; alpha = 0.8, mu = -1.5, sigma = 2"));
        assert!(out.contains("material 1 'metal': no curvature effect; standard model (alpha = 0"));
        assert_eq!(std::fs::read(path).unwrap(), before, "input file changed");
    }
}

#[test]
fn a_scene_calling_for_nothing_gets_the_standard_model() {
    let path = scratch("plain.gltf");
    std::fs::write(
        &path,
        br#"{"asset": {"version": "2.0"}, "materials": [{"name": "m"}]}"#,
    )
    .unwrap();
    let out = ok(&[
        "shader",
        "--lang",
        "glsl",
        "--scene",
        path.to_str().unwrap(),
    ]);
    assert!(out.contains("vec3 curv_shade(vec3 n,") && !out.contains("curv_from_baked"));
}

#[test]
fn bad_input_is_named() {
    let e = fails(&["shader", "--lang", "wgsl", "--effects", "glow"]);
    assert!(e.contains("--effects: unknown effect 'glow'"), "{e}");
    let e = fails(&["shader", "--lang", "hlsl"]);
    assert!(e.contains("unknown shader language 'hlsl'"), "{e}");
    let bad = scratch("bad.gltf");
    std::fs::write(
        &bad,
        serde_json::to_vec(&json!({"asset": {"version": "2.0"}, "materials": [{}, {"name": "ice",
            "extras": {"curvature_lighting": {"diffuse_gain": {"alpha": 1, "mu": 0, "sigma": 0}}}}]}))
        .unwrap(),
    )
    .unwrap();
    let e = fails(&["shader", "--lang", "wgsl", "--scene", bad.to_str().unwrap()]);
    assert!(
        e.contains("bad.gltf") && e.contains("material 1 ('ice')") && e.contains("sigma"),
        "{e}"
    );
    let missing = scratch("missing.glb");
    let e = fails(&[
        "shader",
        "--lang",
        "wgsl",
        "--scene",
        missing.to_str().unwrap(),
    ]);
    assert!(e.contains("missing.glb"), "{e}");
    let junk = scratch("junk.glb");
    std::fs::write(&junk, b"glTF\x02\0\0\0\xff\xff\0\0").unwrap();
    let e = fails(&[
        "shader",
        "--lang",
        "wgsl",
        "--scene",
        junk.to_str().unwrap(),
    ]);
    assert!(e.contains("junk.glb"), "{e}");
    // clap refuses --effects with --scene (exit code 2, usage error).
    let out = curvbake(&[
        "shader",
        "--lang",
        "wgsl",
        "--effects",
        "none",
        "--scene",
        "x.glb",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn eval_grid_prints_the_model_values() {
    let path = scratch("grid.json");
    std::fs::write(
        &path,
        br#"{"diffuse_gain": [[1.0, 0.5, -2.0, 4.0]], "ambient_attenuation": [[-3.0, 0.1, 0.5], [2.5, 0.2, 0.75]]}"#,
    )
    .unwrap();
    let out: Value =
        serde_json::from_str(&ok(&["shader", "--eval-grid", path.to_str().unwrap()])).unwrap();
    assert_eq!(
        out["diffuse_gain"][0].as_f64().unwrap(),
        model::diffuse_gain(1.0, 0.5, -2.0, 4.0)
    );
    assert_eq!(out["ambient_attenuation"][0].as_f64().unwrap(), 1.0);
    assert_eq!(
        out["ambient_attenuation"][1].as_f64().unwrap(),
        model::ambient_attenuation(2.5, 0.2, 0.75)
    );
    std::fs::write(&path, br#"{"from_baked": [[1.0]]}"#).unwrap();
    let e = fails(&["shader", "--eval-grid", path.to_str().unwrap()]);
    assert!(
        e.contains("grid.json: 'from_baked' row 0: has 1 numbers, expected 2"),
        "{e}"
    );
}
