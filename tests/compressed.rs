//! Compressed input: gltfpack-made EXT_meshopt_compression / KHR_meshopt_compression files
//! (fixtures/generated/README.md says how they were made) bake to the same values as the
//! uncompressed gltfpack output (bit for bit: the codec is lossless) and, in world units, as
//! the float original within quantisation; the output is plain glTF.

mod common;

use common::*;
use curvbake::gltf::{accessor, read};
use serde_json::Value;
use std::path::Path;

/// A fixed preset: these tests compare decoders, and `auto` (the default) reads 14-bit
/// quantisation as noise and may choose differently for a quantised twin than for the float one.
fn bake(input: &Path, out: &Path) -> (Value, Vec<u8>) {
    let o = curvbake(
        &[
            "bake",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--preset",
            "balanced",
            "-q",
        ],
        &[],
    );
    assert!(o.status.success(), "{}: {}", input.display(), stderr(&o));
    (read_json_any(out), glb_bin(out).unwrap())
}

/// (world position, value) per vertex of mesh 0 primitive 0 of a baked GLB.
fn world_values(out: &Path) -> Vec<([f64; 3], f32)> {
    let doc = read::load(out, Default::default()).unwrap();
    let p = &doc.json["meshes"][0]["primitives"][0]["attributes"];
    let pos = accessor::decode_vec3(&doc, p["POSITION"].as_u64().unwrap() as usize, "P").unwrap();
    let h = accessor::decode(&doc, p["_CURVATURE"].as_u64().unwrap() as usize).unwrap();
    let node = &doc.json["nodes"][0];
    let get = |k: &str, d: [f64; 3]| -> [f64; 3] {
        node.get(k)
            .and_then(Value::as_array)
            .map_or(d, |a| [0, 1, 2].map(|i| a[i].as_f64().unwrap()))
    };
    let (s, t) = (get("scale", [1.0; 3]), get("translation", [0.0; 3]));
    assert!(node.get("rotation").is_none() && node.get("matrix").is_none());
    pos.iter()
        .zip(&h.values)
        .map(|(p, &v)| ([0, 1, 2].map(|c| p[c] * s[c] + t[c]), v as f32))
        .collect()
}

#[test]
fn meshopt_inputs_bake_like_their_uncompressed_twins_and_are_written_plain() {
    let dir = temp_dir("meshopt");
    let fx = |n: &str| root(&format!("fixtures/generated/{n}"));
    let (pj, pb) = bake(&fx("ellipsoid.gltfpack.glb"), &dir.join("plain.glb"));
    let plain_vals = {
        let a = pj["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
            .as_u64()
            .unwrap() as usize;
        read_f32_accessor(&pj, &pb, a)
    };
    for name in ["ellipsoid.meshopt.glb", "ellipsoid.meshopt_khr.glb"] {
        let input = fx(name);
        let before = std::fs::read(&input).unwrap();
        let out = dir.join(format!("{name}.out.glb"));
        let (j, b) = bake(&input, &out);
        assert_eq!(std::fs::read(&input).unwrap(), before, "input unchanged");
        // Same quantised data, decoded losslessly: the same values bit for bit.
        let a = j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
            .as_u64()
            .unwrap() as usize;
        assert_eq!(read_f32_accessor(&j, &b, a), plain_vals, "{name}");
        // Plain output: no meshopt extension anywhere, no fallback buffer.
        let text = serde_json::to_string(&j).unwrap();
        assert!(!text.contains("meshopt_compression"), "{name}: {text}");
        assert_eq!(j["buffers"].as_array().unwrap().len(), 1);
        assert!(j["extensionsRequired"]
            .as_array()
            .unwrap()
            .iter()
            .all(|e| e != "EXT_meshopt_compression" && e != "KHR_meshopt_compression"));
    }

    // World units: the float original and the quantised, compressed copies agree within
    // quantisation (gltfpack's dequantising node scale is applied), matched by position.
    let (_, _) = bake(&fx("ellipsoid.glb"), &dir.join("float.glb"));
    let float = world_values(&dir.join("float.glb"));
    let (lo, hi) = float
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &(_, v)| (a.min(v), b.max(v)));
    for (name, tol) in [
        ("ellipsoid.meshopt.glb.out.glb", 0.01),
        // -cc -vpf: float positions through the EXPONENTIAL filter, normals OCTAHEDRAL.
        ("ellipsoid.meshopt_cc.glb", 1e-4),
    ] {
        let out = if name.ends_with(".out.glb") {
            dir.join(name)
        } else {
            let o = dir.join(format!("{name}.out.glb"));
            bake(&fx(name), &o);
            o
        };
        let mut worst = 0.0f32;
        for (p, v) in world_values(&out) {
            let (_, fv) = float
                .iter()
                .min_by(|a, b| dist(&a.0, &p).total_cmp(&dist(&b.0, &p)))
                .unwrap();
            worst = worst.max((v - fv).abs());
        }
        eprintln!("{name}: worst {worst} of range {}", hi - lo);
        assert!(
            worst <= tol * (hi - lo),
            "{name}: {worst} off, range {}",
            hi - lo
        );
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).powi(2)).sum()
}

#[test]
fn a_corrupt_meshopt_stream_is_a_clear_error_and_writes_nothing() {
    let dir = temp_dir("meshopt_bad");
    let mut bytes = std::fs::read(root("fixtures/generated/ellipsoid.meshopt.glb")).unwrap();
    // Truncate the first compressed view's data: zero its header byte (version 0xa0/0xa1).
    let jl = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let bin_start = 20 + jl + 8;
    bytes[bin_start] = 0xff;
    let input = dir.join("bad.glb");
    std::fs::write(&input, &bytes).unwrap();
    let out = dir.join("out.glb");
    let o = curvbake(
        &["bake", input.to_str().unwrap(), "-o", out.to_str().unwrap()],
        &[],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("bad.glb") && e.contains("bufferView 0") && e.contains("does not decode"),
        "{e}"
    );
    assert!(!out.exists());
}
