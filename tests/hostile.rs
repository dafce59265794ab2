//! Hostile and broken inputs through the real binary: each case must fail with a one-line
//! error naming the file and the object at fault, leave no output (and no temporary file), and
//! leave the input unchanged.

mod common;

use common::*;
use serde_json::{json, Value};
use std::path::PathBuf;

/// A small valid asset: one welded sphere, buffer 0 = GLB BIN chunk.
fn sphere() -> Builder {
    seam_split_sphere(false)
}

/// Writes `files` into a fresh folder, runs `bake INPUT -o out.glb EXTRA`, and checks every
/// promise of a refusal. Returns the error line.
fn refused(case: &str, files: &[(&str, Vec<u8>)], extra: &[&str], must_name: &[&str]) -> String {
    let dir = temp_dir(&format!("hostile-{case}"));
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let input = dir.join(files[0].0);
    let out = dir.join("out.glb");
    let before: Vec<(PathBuf, Vec<u8>)> = files
        .iter()
        .map(|(n, b)| (dir.join(n), b.clone()))
        .collect();
    let mut args = vec!["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = curvbake(&args, &[]);
    let err = stderr(&o);
    assert!(
        !o.status.success(),
        "{case}: expected failure, got success; stderr: {err}"
    );
    assert_eq!(o.status.code(), Some(1), "{case}");
    assert_eq!(
        err.lines().count(),
        1,
        "{case}: one-line error expected, got:\n{err}"
    );
    assert!(err.starts_with("curvbake: error: "), "{case}: {err}");
    assert!(
        err.contains(input.to_str().unwrap()),
        "{case}: error must name the file: {err}"
    );
    for n in must_name {
        assert!(err.contains(n), "{case}: error must contain '{n}': {err}");
    }
    assert!(!out.exists(), "{case}: output must not exist");
    for (p, b) in &before {
        assert_eq!(
            &std::fs::read(p).unwrap(),
            b,
            "{case}: input {} changed",
            p.display()
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("curvbake") && n.ends_with(".tmp"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "{case}: temporary files left: {leftovers:?}"
    );
    err
}

fn with_json(b: &Builder, edit: impl FnOnce(&mut Value)) -> Builder {
    let mut b = b.clone();
    edit(&mut b.json);
    b
}

fn gltf_with_uri(b: &Builder, uri: &str) -> Vec<u8> {
    b.gltf_external(uri)
}

#[test]
fn uris_outside_the_folder_are_refused_unless_allowed() {
    let b = sphere();
    refused(
        "parent",
        &[("m.gltf", gltf_with_uri(&b, "../m.bin"))],
        &[],
        &["buffer 0", "../m.bin", "--allow-external-uris"],
    );
    refused(
        "absolute",
        &[("m.gltf", gltf_with_uri(&b, "/etc/passwd"))],
        &[],
        &["buffer 0", "/etc/passwd"],
    );
    refused(
        "encoded",
        &[("m.gltf", gltf_with_uri(&b, "%2E%2E/m.bin"))],
        &[],
        &["buffer 0", "outside"],
    );
    let e = refused(
        "network",
        &[("m.gltf", gltf_with_uri(&b, "https://example.com/m.bin"))],
        &["--allow-external-uris"],
        &["buffer 0"],
    );
    assert!(e.contains("nothing is fetched"), "{e}");
    let img = with_json(&b, |j| {
        j["images"] = json!([{"uri": "../../textures/albedo.png"}])
    });
    refused(
        "image",
        &[("m.glb", img.glb())],
        &[],
        &["image 0", "--allow-external-uris"],
    );

    // With --allow-external-uris a `..` buffer is read, and the bake succeeds; buffer 0 is
    // embedded in the GLB, and the `..` image (not copied) is reported.
    let dir = temp_dir("hostile-allowed");
    let sub = dir.join("sub");
    let other = dir.join("other");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(dir.join("m.bin"), &b.bin).unwrap();
    let with_img = with_json(&b, |j| j["images"] = json!([{"uri": "../tex.png"}]));
    std::fs::write(sub.join("m.gltf"), gltf_with_uri(&with_img, "../m.bin")).unwrap();
    let out = other.join("o.glb");
    let rep = other.join("r.json");
    let o = curvbake(
        &[
            "bake",
            sub.join("m.gltf").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--allow-external-uris",
            "--report",
            rep.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
    assert!(read_json_any(&out)["buffers"][0].get("uri").is_none());
    let r: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    let notes = r["notes"].to_string();
    assert!(
        notes.contains("image 0") && notes.contains("not copied"),
        "{notes}"
    );
    assert!(stderr(&o).contains("image 0"), "{}", stderr(&o));
}

#[test]
fn claimed_sizes_beyond_the_data_are_errors_not_allocations() {
    let b = sphere();
    // 4e9 vertices claimed on a few-kB view: an allocation of that size would abort the process.
    let huge = with_json(&b, |j| j["accessors"][0]["count"] = json!(4_000_000_000u64));
    refused(
        "count",
        &[("m.glb", huge.glb())],
        &[],
        &["mesh 0", "primitive 0", "accessor 0", "count 4000000000"],
    );
    let view = with_json(&b, |j| {
        j["bufferViews"][0]["byteLength"] = json!(1u64 << 40)
    });
    refused(
        "view",
        &[("m.glb", view.glb())],
        &[],
        &["bufferView 0", "exceeds"],
    );
    let buf = with_json(&b, |j| j["buffers"][0]["byteLength"] = json!(1u64 << 33));
    refused(
        "buffer",
        &[("m.glb", buf.glb())],
        &[],
        &["buffer 0", "BIN chunk"],
    );
    let mut short_uri = sphere();
    short_uri.bin.truncate(100);
    let mut text: Value = serde_json::from_slice(&short_uri.gltf_embedded()).unwrap();
    text["buffers"][0]["byteLength"] = json!(b.bin.len());
    refused(
        "datauri",
        &[("m.gltf", serde_json::to_vec(&text).unwrap())],
        &[],
        &["buffer 0", "data URI"],
    );
    // External .bin shorter than byteLength.
    refused(
        "shortbin",
        &[
            ("m.gltf", gltf_with_uri(&b, "m.bin")),
            ("m.bin", b.bin[..64].to_vec()),
        ],
        &[],
        &["buffer 0", "m.bin"],
    );
    // No bufferView: zeros, capped.
    let unbacked = with_json(&b, |j| {
        j["accessors"][0]
            .as_object_mut()
            .unwrap()
            .remove("bufferView");
        j["accessors"][0]["count"] = json!(1u64 << 40);
    });
    refused(
        "unbacked",
        &[("m.glb", unbacked.glb())],
        &[],
        &["accessor 0", "limit"],
    );
    // Stride smaller than the element.
    let stride = with_json(&b, |j| j["bufferViews"][0]["byteStride"] = json!(8));
    refused(
        "stride",
        &[("m.glb", stride.glb())],
        &[],
        &["accessor 0", "byteStride 8"],
    );
    // Sparse with an index beyond the accessor.
    let mut sp = sphere();
    let idx = sp.view(&[0xff, 0xff, 0, 0], None, None);
    let val = sp.view(&[0u8; 12], None, None);
    sp.json["accessors"][0]["sparse"] = json!({"count": 1, "indices": {"bufferView": idx, "componentType": 5125}, "values": {"bufferView": val}});
    refused(
        "sparse",
        &[("m.glb", sp.glb())],
        &[],
        &["accessor 0", "sparse", "65535"],
    );
    let ct = with_json(&b, |j| j["accessors"][0]["componentType"] = json!(5130));
    refused(
        "ctype",
        &[("m.glb", ct.glb())],
        &[],
        &["accessor 0", "componentType 5130"],
    );
}

#[test]
fn aliased_accessors_cannot_amplify_memory() {
    // 4000 primitives in one mesh, each with its own POSITION accessor over the same 3 kB of
    // positions: every count is backed by data, but decoding all of them would need ~25 MB
    // from a 12 kB file. Refused before the budget is exceeded.
    let mut b = sphere();
    let pos = b.json["accessors"][0].clone();
    let ind = b.json["meshes"][0]["primitives"][0]["indices"].clone();
    let mut prims = Vec::new();
    for _ in 0..4000 {
        let a = b.accessor(pos.clone());
        prims.push(json!({"attributes": {"POSITION": a}, "indices": ind}));
    }
    b.json["meshes"][0]["primitives"] = Value::Array(prims);
    let e = refused(
        "alias",
        &[("m.glb", b.glb())],
        &[],
        &["mesh 0", "primitive", "alias"],
    );
    assert!(e.contains("refusing"), "{e}");
}

#[test]
fn non_finite_positions_and_bad_indices_name_mesh_primitive_and_accessor() {
    for (case, bits) in [
        ("nan", f32::NAN.to_le_bytes()),
        ("inf", f32::INFINITY.to_le_bytes()),
    ] {
        let mut b = sphere();
        b.mesh("second", vec![]); // the bad one is mesh 1 below
        let (p, t) = uv_sphere(1.0, 4, 8, false);
        let (p0, p1) = (b.tri_primitive(&p, &t), b.tri_primitive(&p, &t));
        b.json["meshes"][1]["primitives"] = json!([p0, p1]);
        let acc = b.json["meshes"][1]["primitives"][1]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let view = b.json["accessors"][acc]["bufferView"].as_u64().unwrap() as usize;
        let off = b.json["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize + 5 * 12 + 4;
        b.bin[off..off + 4].copy_from_slice(&bits);
        let e = refused(
            case,
            &[("m.glb", b.glb())],
            &[],
            &[
                "mesh 1",
                "primitive 1",
                &format!("accessor {acc}"),
                "element 5",
            ],
        );
        assert!(e.contains("not finite"), "{e}");
    }
    let mut b = sphere();
    let ind = b.json["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .unwrap() as usize;
    let view = b.json["accessors"][ind]["bufferView"].as_u64().unwrap() as usize;
    let off = b.json["bufferViews"][view]["byteOffset"].as_u64().unwrap() as usize + 2 * 7;
    b.bin[off..off + 2].copy_from_slice(&9999u16.to_le_bytes());
    refused(
        "index",
        &[("m.glb", b.glb())],
        &[],
        &[
            "mesh 0",
            "primitive 0",
            &format!("accessor {ind}"),
            "index 9999 at position 7",
        ],
    );
}

#[test]
fn compressed_geometry_is_refused_with_a_hint() {
    let b = sphere();
    // Draco: refused, naming the exact command that decompresses (meshopt is decoded:
    // tests/compressed.rs).
    let ext = "KHR_draco_mesh_compression";
    let d = with_json(&b, |j| {
        j["extensionsUsed"] = json!([ext]);
        j["extensionsRequired"] = json!([ext]);
    });
    let e = refused(
        ext,
        &[("m.glb", d.glb())],
        &[],
        &[ext, "decompress first", "npx @gltf-transform/cli copy"],
    );
    assert!(!e.contains("panicked"));
    // Declared nowhere, used on a primitive: still refused.
    let hidden = with_json(
        &b,
        |j| {
            j["meshes"][0]["primitives"][0]["extensions"] = json!({"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}})
        },
    );
    refused(
        "hidden-draco",
        &[("m.glb", hidden.glb())],
        &[],
        &["KHR_draco_mesh_compression"],
    );
}

#[test]
fn broken_containers_and_json_are_errors() {
    let b = sphere();
    let glb = b.glb();
    refused(
        "truncated",
        &[("m.glb", glb[..glb.len() / 2].to_vec())],
        &[],
        &["GLB", "claims"],
    );
    let mut bad_magic = glb.clone();
    bad_magic[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    refused("chunk", &[("m.glb", bad_magic)], &[], &["GLB chunk 0"]);
    refused(
        "json",
        &[(
            "m.gltf",
            b"{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [".to_vec(),
        )],
        &[],
        &["JSON"],
    );
    refused(
        "version",
        &[("m.gltf", br#"{"asset": {"version": "1.0"}}"#.to_vec())],
        &[],
        &["2.0"],
    );
    let cycle = with_json(&b, |j| {
        j["nodes"] = json!([{"children": [1], "mesh": 0}, {"children": [0]}]);
    });
    refused("cycle", &[("m.glb", cycle.glb())], &[], &["node"]);
    let mode = with_json(&b, |j| {
        j["meshes"][0]["primitives"][0]["mode"] = json!("triangles")
    });
    refused(
        "mode",
        &[("m.glb", mode.glb())],
        &[],
        &["mesh 0 primitive 0", "mode"],
    );
}

#[test]
fn the_input_is_never_overwritten_without_the_flag() {
    let dir = temp_dir("hostile-overwrite");
    let b = sphere();
    let input = dir.join("m.glb");
    std::fs::write(&input, b.glb()).unwrap();
    let s = input.to_str().unwrap();
    let o = curvbake(&["bake", s, "-o", s], &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--overwrite-input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&input).unwrap(), b.glb());
    // A .gltf output's .bin is named by its content (`b.<hash>.bin`), so it never replaces
    // the input's own `b.bin`.
    std::fs::write(dir.join("a.gltf"), b.gltf_external("b.bin")).unwrap();
    std::fs::write(dir.join("b.bin"), &b.bin).unwrap();
    let o = curvbake(
        &[
            "bake",
            dir.join("a.gltf").to_str().unwrap(),
            "-o",
            dir.join("b.gltf").to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("b.bin")).unwrap(), b.bin);
    let uri = read_json_any(&dir.join("b.gltf"))["buffers"][0]["uri"].clone();
    assert!(
        uri.as_str().unwrap().starts_with("b.") && uri != "b.bin",
        "{uri}"
    );
    // With the flag, the input is replaced by its bake.
    let o = curvbake(&["bake", s, "-o", s, "--overwrite-input"], &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j = read_json_any(&input);
    assert!(j["meshes"][0]["primitives"][0]["attributes"]
        .get("_CURVATURE")
        .is_some());
}

#[test]
fn failing_writes_leave_nothing_behind() {
    let dir = temp_dir("hostile-write");
    let input = dir.join("m.glb");
    std::fs::write(&input, sphere().glb()).unwrap();
    let missing = dir.join("no/such/folder/o.glb");
    let o = curvbake(
        &[
            "bake",
            input.to_str().unwrap(),
            "-o",
            missing.to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(!dir.join("no").exists());
    let o = curvbake(
        &[
            "bake",
            input.to_str().unwrap(),
            "-o",
            dir.join("o.fbx").to_str().unwrap(),
        ],
        &[],
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains(".glb or .gltf"));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["m.glb".to_string()]);
}
