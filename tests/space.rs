//! World units (`--space`): curvature belongs to the shape the user sees. A quantised mesh
//! with a dequantising node scale (what gltfpack and `gltf-transform quantize` write) bakes
//! to the values of its float original; instances that disagree fall back to mesh units with
//! a warning; GPU instancing and skins count as instances.

mod common;

use common::*;
use serde_json::{json, Value};
use std::f64::consts::FRAC_1_SQRT_2;
use std::path::Path;

/// Bakes `input` with the curvbake binary and returns (JSON, buffer 0, report).
fn bake(input: &Path, name: &str, extra: &[&str]) -> (Value, Vec<u8>, Value) {
    let dir = input.parent().unwrap();
    let out = dir.join(format!("{name}.out.glb"));
    let rep = dir.join(format!("{name}.report.json"));
    let (i, o, r) = (
        input.display().to_string(),
        out.display().to_string(),
        rep.display().to_string(),
    );
    let mut argv = vec![
        "bake",
        i.as_str(),
        "-o",
        o.as_str(),
        "-q",
        "--report",
        r.as_str(),
    ];
    argv.extend(extra);
    let res = curvbake(&argv, &[]);
    assert!(
        res.status.success(),
        "bake {}: {}",
        input.display(),
        stderr(&res)
    );
    let report: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    (read_json_any(&out), glb_bin(&out).unwrap(), report)
}

fn curv(j: &Value, bin: &[u8], mesh: usize) -> Vec<f32> {
    let a = j["meshes"][mesh]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap() as usize;
    read_f32_accessor(j, bin, a)
}

fn record(j: &Value, mesh: usize) -> &Value {
    &j["meshes"][mesh]["primitives"][0]["extras"]["curvbake"]
}

/// An ellipsoid (semi-axes 2, 1, 0.5): curvature varies over a wide range.
fn ellipsoid() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (p, t) = uv_sphere(1.0, 24, 48, false);
    (
        p.iter().map(|v| [2.0 * v[0], v[1], 0.5 * v[2]]).collect(),
        t,
    )
}

/// The ellipsoid quantised as gltfpack does by default: 14-bit UNSIGNED_SHORT positions (not
/// normalized, KHR_mesh_quantization), dequantised by the node: scale = extent / 16383,
/// translation = minimum corner.
fn quantised_ellipsoid() -> Builder {
    let (p, t) = ellipsoid();
    let (lo, hi) = bounds(&p);
    let extent = (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max);
    let s = extent / 16383.0;
    let q: Vec<[u16; 3]> = p
        .iter()
        .map(|v| [0, 1, 2].map(|c| ((v[c] - lo[c]) / s).round() as u16))
        .collect();
    let mut bytes = Vec::new();
    for v in &q {
        for c in v {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0]);
    }
    let mut b = Builder::new();
    let view = b.view(&bytes, Some(8), Some(34962));
    let qmin: Vec<f64> = (0..3)
        .map(|c| q.iter().map(|v| v[c] as f64).fold(f64::MAX, f64::min))
        .collect();
    let qmax: Vec<f64> = (0..3)
        .map(|c| q.iter().map(|v| v[c] as f64).fold(f64::MIN, f64::max))
        .collect();
    let pos = b.accessor(json!({"bufferView": view, "componentType": UNSIGNED_SHORT,
        "count": q.len(), "type": "VEC3", "min": qmin, "max": qmax}));
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    let ind = b.indices(&flat);
    b.mesh(
        "q",
        vec![json!({"attributes": {"POSITION": pos}, "indices": ind})],
    );
    b.json["nodes"][0]["scale"] = json!([s, s, s]);
    b.json["nodes"][0]["translation"] = json!(lo);
    b.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    b.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    b
}

#[test]
fn quantised_mesh_with_dequantising_node_bakes_like_its_float_original() {
    let dir = temp_dir("space_quant");
    let (p, t) = ellipsoid();
    let mut f = Builder::new();
    let prim = f.tri_primitive(&p, &t);
    f.mesh("float", vec![prim]);
    let fp = dir.join("float.glb");
    std::fs::write(&fp, f.glb()).unwrap();
    let qp = dir.join("quant.glb");
    std::fs::write(&qp, quantised_ellipsoid().glb()).unwrap();

    let (fj, fb, _) = bake(&fp, "float", &[]);
    let (qj, qb, _) = bake(&qp, "quant", &[]);
    let (hf, hq) = (curv(&fj, &fb, 0), curv(&qj, &qb, 0));
    let (lo, hi) = hf
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(
        hi - lo > 1.5,
        "the ellipsoid has a wide range: [{lo}, {hi}]"
    );
    // 14-bit positions: the quantisation step is 4/16383 = 2.4e-4 of a 0.13-long edge.
    let worst = hf
        .iter()
        .zip(&hq)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f32::max);
    assert!(
        worst < 0.01 * (hi - lo),
        "world-space bake of the quantised copy is {worst} off (range {})",
        hi - lo
    );
    let r = record(&qj, 0);
    assert_eq!(r["space"]["mode"], json!("world"));
    let s = qj["nodes"][0]["scale"][0].as_f64().unwrap();
    assert_eq!(r["space"]["scale"].as_f64().unwrap(), s);
    assert_eq!(r["normalization"]["units"], json!("1/world units"));
    // In mesh units the values are 1/s (~4.1e3) times smaller: what today's tools got.
    let (mj, mb, _) = bake(&qp, "quant_mesh", &["--space", "mesh"]);
    let hm = curv(&mj, &mb, 0);
    assert_eq!(record(&mj, 0)["space"]["mode"], json!("mesh"));
    for (a, b) in hm.iter().zip(&hq) {
        assert!((*a as f64 / s - *b as f64).abs() <= 1e-3 * (hi - lo) as f64);
    }
    // The normalised bake is scale-free: the same in both spaces.
    let (nj, nb, _) = bake(&qp, "quant_bbox", &["--normalize", "bbox"]);
    let (nmj, nmb, _) = bake(
        &qp,
        "quant_bbox_mesh",
        &["--normalize", "bbox", "--space", "mesh"],
    );
    for (a, b) in curv(&nj, &nb, 0).iter().zip(&curv(&nmj, &nmb, 0)) {
        assert!((a - b).abs() <= 1e-4 * a.abs().max(1.0));
    }
}

/// A unit sphere mesh drawn by the given node JSON objects (each gets `"mesh": 0`).
fn sphere_drawn_by(nodes: Vec<Value>) -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("sphere", vec![prim]);
    let mut list = Vec::new();
    for mut n in nodes {
        n["mesh"] = json!(0);
        list.push(n);
    }
    let k = list.len();
    b.json["nodes"] = Value::Array(list);
    b.json["scenes"][0]["nodes"] = json!((0..k).collect::<Vec<_>>());
    b
}

fn mean(v: &[f32]) -> f64 {
    v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64
}

#[test]
fn instances_that_disagree_bake_in_mesh_units_with_a_warning() {
    let dir = temp_dir("space_inst");
    let cases: Vec<(&str, Builder, Option<f64>, &str)> = vec![
        // (name, asset, world scale expected or None = mesh units, reason substring)
        (
            "same",
            sphere_drawn_by(vec![
                json!({"scale": [2.0, 2.0, 2.0]}),
                json!({"scale": [2.0, 2.0, 2.0], "rotation": [0.0, FRAC_1_SQRT_2, 0.0, FRAC_1_SQRT_2]}),
            ]),
            Some(2.0),
            "",
        ),
        (
            "different",
            sphere_drawn_by(vec![
                json!({"scale": [2.0, 2.0, 2.0]}),
                json!({"scale": [3.0, 3.0, 3.0]}),
            ]),
            None,
            "disagree",
        ),
        (
            "non_uniform",
            sphere_drawn_by(vec![json!({"scale": [1.0, 2.0, 1.0]})]),
            None,
            "non-uniformly",
        ),
        (
            "sheared",
            sphere_drawn_by(vec![json!({"matrix":
                [1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]})]),
            None,
            "non-uniformly",
        ),
    ];
    let p0 = dir.join("plain.glb");
    std::fs::write(&p0, sphere_drawn_by(vec![json!({})]).glb()).unwrap();
    let (j0, b0, _) = bake(&p0, "plain", &[]);
    let h1 = mean(&curv(&j0, &b0, 0)); // the coarse sphere's mean H in its own units (~1.06)
    for (name, b, expect, reason) in cases {
        let p = dir.join(format!("{name}.glb"));
        std::fs::write(&p, b.glb()).unwrap();
        let (j, bin, rep) = bake(&p, name, &[]);
        let h = mean(&curv(&j, &bin, 0));
        let sp = &record(&j, 0)["space"];
        match expect {
            Some(s) => {
                assert_eq!(sp["mode"], json!("world"), "{name}");
                assert!((sp["scale"].as_f64().unwrap() - s).abs() < 1e-6, "{name}");
                assert!((h - h1 / s).abs() < 1e-4 * h1, "{name}: mean H {h}");
                assert_eq!(rep["warnings"], json!([]), "{name}");
            }
            None => {
                assert_eq!(sp["mode"], json!("mesh"), "{name}");
                assert!(
                    sp["reason"].as_str().unwrap().contains(reason),
                    "{name}: {sp}"
                );
                assert_eq!(h, h1, "{name}: mean H {h}");
                let w = rep["warnings"][0].as_str().unwrap();
                assert!(
                    w.contains("mesh units") && w.contains(reason),
                    "{name}: {w}"
                );
            }
        }
    }
}

#[test]
fn gpu_instances_skins_and_undrawn_meshes_choose_their_space() {
    let dir = temp_dir("space_more");
    // EXT_mesh_gpu_instancing: uniform per-instance SCALE 1.5 under a node scale of 2 -> 3.
    let mut b = sphere_drawn_by(vec![json!({"scale": [2.0, 2.0, 2.0]})]);
    let sc = b.vec3(&[[1.5, 1.5, 1.5], [1.5, 1.5, 1.5]]);
    b.json["nodes"][0]["extensions"] =
        json!({"EXT_mesh_gpu_instancing": {"attributes": {"SCALE": sc}}});
    b.json["extensionsUsed"] = json!(["EXT_mesh_gpu_instancing"]);
    let p = dir.join("gpu.glb");
    std::fs::write(&p, b.glb()).unwrap();
    let (j, _, _) = bake(&p, "gpu", &[]);
    assert!((record(&j, 0)["space"]["scale"].as_f64().unwrap() - 3.0).abs() < 1e-9);
    assert_eq!(record(&j, 0)["space"]["instances"], json!(2));
    // ... and instances at different scales disagree.
    let mut b2 = b.clone();
    let sc2 = b2.vec3(&[[1.0, 1.0, 1.0], [1.5, 1.5, 1.5]]);
    b2.json["nodes"][0]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["SCALE"] =
        json!(sc2);
    let p = dir.join("gpu2.glb");
    std::fs::write(&p, b2.glb()).unwrap();
    let (j, _, rep) = bake(&p, "gpu2", &[]);
    assert_eq!(record(&j, 0)["space"]["mode"], json!("mesh"));
    assert!(rep["warnings"][0].as_str().unwrap().contains("instance 1"));

    // A skinned node: its own scale (10) is ignored; joint world (scale 4) x inverse bind
    // matrix (scale 1/2) = 2.
    let mut b = sphere_drawn_by(vec![json!({"scale": [10.0, 10.0, 10.0], "skin": 0})]);
    b.json["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "joint", "scale": [4.0, 4.0, 4.0]}));
    let ibm: Vec<u8> = [
        0.5f32, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0,
    ]
    .iter()
    .flat_map(|x| x.to_le_bytes())
    .collect();
    let view = b.view(&ibm, None, None);
    let acc =
        b.accessor(json!({"bufferView": view, "componentType": FLOAT, "count": 1, "type": "MAT4"}));
    b.json["skins"] = json!([{"joints": [1], "inverseBindMatrices": acc}]);
    let p = dir.join("skin.glb");
    std::fs::write(&p, b.glb()).unwrap();
    let (j, bin, _) = bake(&p, "skin", &[]);
    assert!((record(&j, 0)["space"]["scale"].as_f64().unwrap() - 2.0).abs() < 1e-6);
    let (j0, b0, _) = bake(&p, "skin_mesh", &["--space", "mesh"]);
    let h1 = mean(&curv(&j0, &b0, 0));
    assert!((mean(&curv(&j, &bin, 0)) - h1 / 2.0).abs() < 1e-4 * h1);

    // A mesh no node draws: mesh units, recorded, no warning.
    let mut b = sphere_drawn_by(vec![]);
    b.json["scenes"][0]["nodes"] = json!([]);
    let p = dir.join("undrawn.glb");
    std::fs::write(&p, b.glb()).unwrap();
    let (j, _, rep) = bake(&p, "undrawn", &[]);
    let sp = &record(&j, 0)["space"];
    assert_eq!(sp["mode"], json!("mesh"));
    assert!(sp["reason"].as_str().unwrap().contains("no node"));
    assert_eq!(rep["warnings"], json!([]));
}
