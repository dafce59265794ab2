//! The optimiser-surviving pack modes: `color1` (COLOR_1, fixed scale-free 16-bit code) and
//! `portable` (color1 + float `_CURVATURE_SF`). Their output decodes without the primitive
//! record; an asset's own COLOR_0 is never touched (a white one is added where glTF needs it); a re-bake to another mode leaves nothing behind.
//! (How they fare through glTF-Transform and gltfpack is measured by the Node tests.)

mod common;

use common::*;
use curvbake::gltf::pack::{color1_decode, sf_decode, sf_encode};
use serde_json::{json, Value};
use std::path::Path;

/// Bakes with the curvbake binary; a failure is its one-line error message.
fn bake(input: &Path, out: &Path, extra: &[&str]) -> curvbake::Result<()> {
    let (i, o) = (input.display().to_string(), out.display().to_string());
    let mut argv = vec!["bake", i.as_str(), "-o", o.as_str(), "-q"];
    argv.extend(extra);
    let res = curvbake(&argv, &[]);
    if res.status.success() {
        return Ok(());
    }
    let e = stderr(&res);
    Err(curvbake::Error::new(
        e.trim_end().strip_prefix("curvbake: error: ").unwrap_or(&e),
    ))
}

fn attr(j: &Value, bin: &[u8], sem: &str) -> Option<Vec<f32>> {
    let a = j["meshes"][0]["primitives"][0]["attributes"].get(sem)?;
    Some(read_f32_accessor(j, bin, a.as_u64().unwrap() as usize))
}

/// Decodes COLOR_1 (VEC3) with nothing but the documented formula.
fn decode_color1(c: &[f32]) -> Vec<f64> {
    c.chunks(3)
        .map(|e| color1_decode(e[0] as f64, e[1] as f64))
        .collect()
}

#[test]
fn color1_and_portable_decode_without_the_record_to_the_bbox_normalised_bake() {
    let dir = temp_dir("packs");
    let input = dir.join("s.glb");
    std::fs::write(&input, seam_split_sphere(true).glb()).unwrap();
    let reference = dir.join("ref.glb");
    bake(&input, &reference, &["--normalize", "bbox"]).unwrap();
    let rj = read_json_any(&reference);
    let k = attr(&rj, &glb_bin(&reference).unwrap(), "_CURVATURE").unwrap();

    for mode in ["color1", "portable"] {
        let out = dir.join(format!("{mode}.glb"));
        bake(&input, &out, &["--pack", mode]).unwrap();
        let mut j = read_json_any(&out);
        let bin = glb_bin(&out).unwrap();
        // glTF needs COLOR_0 before COLOR_1: the input has none, so a white one is written and
        // recorded as curvbake's own.
        let neutral =
            j["meshes"][0]["primitives"][0]["extras"]["curvbake"]["neutral_color_0"].clone();
        // Decoding must not need the record: drop it first.
        j["meshes"][0]["primitives"][0]["extras"] = json!({});
        let c = attr(&j, &bin, "COLOR_1").expect("COLOR_1");
        assert_eq!(c.len(), 3 * k.len());
        let sem = &j["meshes"][0]["primitives"][0]["attributes"];
        assert_eq!(
            sem["COLOR_0"], neutral,
            "{mode}: the recorded neutral COLOR_0"
        );
        let white = attr(&j, &bin, "COLOR_0").expect("COLOR_0");
        assert_eq!(white.len(), 3 * k.len());
        assert!(white.iter().all(|&x| x == 1.0), "{mode}: COLOR_0 is white");
        assert!(sem.get("_CURVATURE").is_none());
        for (d, &r) in decode_color1(&c).iter().zip(&k) {
            let r = r as f64;
            assert!(
                (d - r).abs() <= 1.001 * 1e4f64.asinh() / 65535.0 * (1.0 + r * r).sqrt(),
                "{mode}: {d} vs {r}"
            );
        }
        let sf = attr(&j, &bin, "_CURVATURE_SF");
        match mode {
            "portable" => assert_eq!(sf.unwrap(), k, "the float twin holds the values exactly"),
            _ => assert!(sf.is_none()),
        }
        let rec = &read_json_any(&out)["meshes"][0]["primitives"][0]["extras"]["curvbake"];
        assert_eq!(rec["pack"], json!(mode));
        assert_eq!(rec["normalization"]["mode"], json!("bbox"));
    }
    // --normalize none is not scale-free: refused, nothing written.
    let bad = dir.join("bad.glb");
    let e = bake(&input, &bad, &["--pack", "portable", "--normalize", "none"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("scale-free") && !bad.exists(), "{e}");
    assert!(sf_decode(sf_encode(0.0)).abs() < 2e-4);
}

#[test]
fn color1_keeps_the_assets_vertex_colours_and_rebakes_leave_nothing_behind() {
    let dir = temp_dir("packs_box");
    let boxin = root("fixtures/gltf-samples/BoxVertexColors.gltf");
    let input_json = read_json_any(&boxin);
    let orig = &input_json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"];
    let p = dir.join("p.glb");
    bake(&boxin, &p, &["--pack", "portable"]).unwrap();
    let pj = read_json_any(&p);
    let attrs = &pj["meshes"][0]["primitives"][0]["attributes"];
    assert_eq!(&attrs["COLOR_0"], orig, "COLOR_0 is the asset's, untouched");
    assert!(attrs.get("COLOR_1").is_some() && attrs.get("_CURVATURE_SF").is_some());
    let n_acc = pj["accessors"].as_array().unwrap().len();
    // Re-bake in place of its own slots: no new accessors.
    let p2 = dir.join("p2.glb");
    bake(&p, &p2, &["--pack", "portable"]).unwrap();
    assert_eq!(
        read_json_any(&p2)["accessors"].as_array().unwrap().len(),
        n_acc
    );
    // Switch to custom: COLOR_1 and _CURVATURE_SF are removed, COLOR_0 still the asset's.
    let c = dir.join("c.glb");
    bake(&p2, &c, &[]).unwrap();
    let cj = read_json_any(&c);
    let attrs = &cj["meshes"][0]["primitives"][0]["attributes"];
    assert!(attrs.get("COLOR_1").is_none() && attrs.get("_CURVATURE_SF").is_none());
    assert!(attrs.get("_CURVATURE").is_some());
    assert_eq!(&attrs["COLOR_0"], orig);
    // A COLOR_1 that is the asset's own is refused, not overwritten.
    let mut j = input_json.clone();
    j["meshes"][0]["primitives"][0]["attributes"]["COLOR_1"] = orig.clone();
    let own = dir.join("own_color1.gltf");
    // Keep the relative buffer URI resolvable: write beside a copy of the buffer.
    for b in j["buffers"].as_array().unwrap() {
        if let Some(u) = b["uri"].as_str().filter(|u| !u.starts_with("data:")) {
            std::fs::copy(boxin.parent().unwrap().join(u), dir.join(u)).unwrap();
        }
    }
    std::fs::write(&own, serde_json::to_vec(&j).unwrap()).unwrap();
    let e = bake(&own, &dir.join("x.glb"), &["--pack", "color1"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("COLOR_1 already holds data"), "{e}");
}
