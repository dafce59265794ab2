//! glTF bake round trips: seams, losslessness, byte-identical buffers, GLB structure, min/max,
//! re-bake, packing modes, decoding paths (quantized, strided, sparse, strip/fan, shared
//! accessors, morph), effects-driven selection, and the generated fixtures.

mod common;

use common::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Bakes `input` to `output` with the curvbake binary; a failure is its one-line error message.
fn bake(input: &Path, output: &Path, extra: &[&str]) -> curvbake::Result<()> {
    let (i, o) = (input.display().to_string(), output.display().to_string());
    let mut argv = vec!["bake", i.as_str(), "-o", o.as_str(), "-q"];
    argv.extend(extra);
    let out = curvbake(&argv, &[]);
    if out.status.success() {
        return Ok(());
    }
    let e = stderr(&out);
    let msg = e.trim_end().strip_prefix("curvbake: error: ").unwrap_or(&e);
    Err(curvbake::Error::new(msg))
}

/// Bakes and returns (output JSON, output buffer 0 bytes, report).
fn bake_glb(input: &Path, dir: &Path, name: &str, extra: &[&str]) -> (Value, Vec<u8>, Value) {
    let out = dir.join(format!("{name}.out.glb"));
    let rep = dir.join(format!("{name}.report.json"));
    let mut e: Vec<&str> = extra.to_vec();
    let rs = rep.display().to_string();
    e.extend(["--report", &rs]);
    bake(input, &out, &e).unwrap_or_else(|err| panic!("bake {}: {err}", input.display()));
    let report: Value = serde_json::from_slice(&std::fs::read(&rep).unwrap()).unwrap();
    (
        read_json_any(&out),
        glb_bin(&out).unwrap_or_default(),
        report,
    )
}

fn write_fixture(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn curvature_of(json: &Value, bin: &[u8], mesh: usize, prim: usize, sem: &str) -> Vec<f32> {
    let acc = json["meshes"][mesh]["primitives"][prim]["attributes"][sem]
        .as_u64()
        .unwrap_or_else(|| panic!("no {sem}")) as usize;
    read_f32_accessor(json, bin, acc)
}

#[test]
fn generated_fixtures_match_their_generator() {
    let dir = root("fixtures/generated");
    let regen = std::env::var_os("CURVBAKE_REGENERATE_FIXTURES").is_some();
    for (name, bytes) in generated_fixtures() {
        let p = dir.join(name);
        if regen {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&p, &bytes).unwrap();
        }
        let on_disk = std::fs::read(&p)
            .unwrap_or_else(|_| panic!("{name} missing: run with CURVBAKE_REGENERATE_FIXTURES=1"));
        assert!(
            on_disk == bytes,
            "{name} differs from tests/common: regenerate with CURVBAKE_REGENERATE_FIXTURES=1"
        );
    }
}

#[test]
fn seam_split_sphere_equals_welded_twin_and_shows_no_seam() {
    let dir = temp_dir("seam");
    let split = write_fixture(&dir, "split.glb", &seam_split_sphere(true).glb());
    let welded = write_fixture(&dir, "welded.glb", &seam_split_sphere(false).glb());
    // The default preset (2-ring quadric + smoothing): seams must vanish with what users get;
    // this test is about seams, with a sanity check of the values.
    let (js, bs, rs) = bake_glb(&split, &dir, "split_out", &[]);
    let (jw, bw, _) = bake_glb(&welded, &dir, "welded_out", &[]);
    let hs = curvature_of(&js, &bs, 0, 0, "_CURVATURE");
    let hw = curvature_of(&jw, &bw, 0, 0, "_CURVATURE");
    let (ps, _) = uv_sphere(1.0, 12, 24, true);
    let (pw, _) = uv_sphere(1.0, 12, 24, false);
    assert!(ps.len() > pw.len(), "the split sphere really is split");
    assert_eq!(rs["primitives"][0]["welded_vertices"], json!(pw.len()));
    // Every split vertex carries exactly the value of the welded vertex at its position.
    for (i, p) in ps.iter().enumerate() {
        let j = pw.iter().position(|q| q == p).unwrap();
        assert_eq!(hs[i], hw[j], "split vertex {i} vs welded vertex {j}");
    }
    // And the values are right: unit sphere, outward normals -> H = +1 within the fit error
    // of this coarse 12 x 24 UV sphere (anisotropic triangles near the poles).
    let mean = hw.iter().map(|&h| h as f64).sum::<f64>() / hw.len() as f64;
    assert!((mean - 1.0).abs() < 0.08, "mean H = {mean}");
    for h in &hw {
        assert!((h - 1.0).abs() < 0.15, "H = {h}");
    }
}

/// Removes what a bake adds, so the rest can be compared with the input.
fn strip_additions(out: &Value, input: &Value) -> Value {
    let mut o = out.clone();
    let n_acc = input["accessors"].as_array().map_or(0, Vec::len);
    let n_view = input["bufferViews"].as_array().map_or(0, Vec::len);
    o["accessors"].as_array_mut().unwrap().truncate(n_acc);
    o["bufferViews"].as_array_mut().unwrap().truncate(n_view);
    if input.get("accessors").is_none() && o["accessors"].as_array().unwrap().is_empty() {
        o.as_object_mut().unwrap().remove("accessors");
    }
    o["buffers"][0] = input["buffers"][0].clone();
    for (m, mesh) in input["meshes"].as_array().unwrap().iter().enumerate() {
        for (p, pin) in mesh["primitives"].as_array().unwrap().iter().enumerate() {
            let po = &mut o["meshes"][m]["primitives"][p];
            let keys: Vec<String> = po["attributes"]
                .as_object()
                .unwrap()
                .keys()
                .cloned()
                .collect();
            for k in keys {
                if pin["attributes"].get(&k).is_none() {
                    po["attributes"].as_object_mut().unwrap().remove(&k);
                } else if k == "COLOR_0" || k.starts_with("TEXCOORD") {
                    // Packing may re-point these; checked by the packing tests.
                    po["attributes"][&k] = pin["attributes"][&k].clone();
                }
            }
            if let Some(ts) = po.get_mut("targets").and_then(Value::as_array_mut) {
                for (t, tj) in ts.iter_mut().enumerate() {
                    let keys: Vec<String> = tj.as_object().unwrap().keys().cloned().collect();
                    for k in keys {
                        if pin["targets"][t].get(&k).is_none() {
                            tj.as_object_mut().unwrap().remove(&k);
                        }
                    }
                }
            }
            if let Some(e) = po.get_mut("extras").and_then(Value::as_object_mut) {
                e.remove("curvbake");
                if e.is_empty() && pin.get("extras").is_none() {
                    po.as_object_mut().unwrap().remove("extras");
                }
            }
        }
    }
    o
}

fn lossless_inputs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = [
        "BoxVertexColors.gltf",
        "SimpleMorph.gltf",
        "SimpleSparseAccessor.gltf",
    ]
    .iter()
    .map(|f| root("fixtures/gltf-samples").join(f))
    .collect();
    for (name, bytes) in generated_fixtures() {
        v.push(write_fixture(dir, name, &bytes));
    }
    v
}

#[test]
fn output_json_minus_additions_equals_input_json_key_order_included() {
    let dir = temp_dir("lossless");
    for input in lossless_inputs(&dir) {
        let ij = read_json_any(&input);
        for ext in ["gltf", "glb"] {
            let out = dir.join(format!(
                "{}.out.{ext}",
                input.file_stem().unwrap().to_str().unwrap()
            ));
            bake(&input, &out, &["--principal", "--morph-targets"])
                .unwrap_or_else(|e| panic!("{}: {e}", input.display()));
            let oj = read_json_any(&out);
            let extra_data_uris = ij["buffers"]
                .as_array()
                .unwrap()
                .iter()
                .skip(1)
                .any(|b| b["uri"].as_str().is_some_and(|u| u.starts_with("data:")));
            if ext == "glb" && extra_data_uris {
                // GLB output moves other data-URI buffers into the BIN chunk (tested below).
                continue;
            }
            let stripped = strip_additions(&oj, &ij);
            // serde_json with preserve_order compares maps by content; compare the text too so
            // key order is checked.
            assert_eq!(stripped, ij, "{} -> {ext}", input.display());
            assert_eq!(
                serde_json::to_string(&stripped).unwrap(),
                serde_json::to_string(&ij).unwrap(),
                "key order {}",
                input.display()
            );
            // What was added is what the bake promises: an attribute per baked primitive.
            let added = oj["meshes"][0]["primitives"][0]["attributes"].get("_CURVATURE");
            assert!(added.is_some(), "{}: no _CURVATURE", input.display());
        }
    }
}

#[test]
fn binary_data_is_byte_identical_and_glb_is_well_formed() {
    let dir = temp_dir("bytes");
    for input in lossless_inputs(&dir) {
        let doc = curvbake::gltf::read::load(&input, Default::default()).unwrap();
        let out = dir.join("o.glb");
        bake(&input, &out, &[]).unwrap();
        let raw = std::fs::read(&out).unwrap();
        // Header: magic, version, total length; chunk lengths multiples of 4; JSON padded with
        // spaces; BIN padded with zeros; buffer 0 byteLength within 3 bytes of the chunk.
        assert_eq!(&raw[0..4], b"glTF");
        assert_eq!(u32::from_le_bytes(raw[4..8].try_into().unwrap()), 2);
        assert_eq!(
            u32::from_le_bytes(raw[8..12].try_into().unwrap()) as usize,
            raw.len()
        );
        let jl = u32::from_le_bytes(raw[12..16].try_into().unwrap()) as usize;
        assert_eq!(&raw[16..20], b"JSON");
        assert_eq!(jl % 4, 0);
        let text = &raw[20..20 + jl];
        let end = text.iter().rposition(|&c| c == b'}').unwrap();
        assert!(
            text[end + 1..].iter().all(|&c| c == b' '),
            "JSON padding must be spaces"
        );
        let at = 20 + jl;
        let bl = u32::from_le_bytes(raw[at..at + 4].try_into().unwrap()) as usize;
        assert_eq!(&raw[at + 4..at + 8], b"BIN\0");
        assert_eq!(bl % 4, 0);
        assert_eq!(at + 8 + bl, raw.len());
        let oj = read_json_any(&out);
        let b0 = oj["buffers"][0]["byteLength"].as_u64().unwrap() as usize;
        assert!(b0 <= bl && bl - b0 < 4, "byteLength {b0} vs chunk {bl}");
        assert!(
            raw[at + 8 + b0..].iter().all(|&c| c == 0),
            "BIN padding must be zeros"
        );
        assert!(oj["buffers"][0].get("uri").is_none());
        let bin = &raw[at + 8..at + 8 + b0];
        // Input buffer 0 is an unchanged prefix; other data-URI buffers are moved in unchanged.
        assert_eq!(
            &bin[..doc.buffers[0].len()],
            &doc.buffers[0][..],
            "{}",
            input.display()
        );
        for (k, b) in doc.buffers.iter().enumerate().skip(1) {
            assert!(
                bin.windows(b.len()).any(|w| w == &b[..]),
                "buffer {k} of {} not found intact",
                input.display()
            );
        }
        // Every bufferView and accessor of the input still reads the same bytes/values.
        let od = curvbake::gltf::read::load(&out, Default::default()).unwrap();
        for a in 0..doc.array("accessors").len() {
            let x = curvbake::gltf::accessor::decode(&doc, a).unwrap();
            let y = curvbake::gltf::accessor::decode(&od, a).unwrap();
            assert_eq!(x, y, "accessor {a} of {}", input.display());
        }
    }
}

#[test]
fn gltf_output_writes_a_new_bin_beside_it_and_resolves() {
    let dir = temp_dir("gltfout");
    let sub = dir.join("out");
    std::fs::create_dir_all(&sub).unwrap();
    let b = seam_split_sphere(false);
    std::fs::write(dir.join("in.bin"), &b.bin).unwrap();
    let input = write_fixture(&dir, "in.gltf", &b.gltf_external("in.bin"));
    let before = std::fs::read(dir.join("in.bin")).unwrap();
    let out = sub.join("baked model.gltf");
    bake(&input, &out, &[]).unwrap();
    let oj = read_json_any(&out);
    // `<stem>.<8 hex digits of a hash of its content>.bin`, percent-encoded in the URI.
    let uri = oj["buffers"][0]["uri"].as_str().unwrap().to_string();
    let hash = uri
        .strip_prefix("baked%20model.")
        .and_then(|r| r.strip_suffix(".bin"))
        .unwrap_or_else(|| panic!("{uri}"));
    assert!(
        hash.len() == 8 && hash.chars().all(|c| c.is_ascii_hexdigit()),
        "{uri}"
    );
    let bin = std::fs::read(sub.join(format!("baked model.{hash}.bin"))).unwrap();
    assert_eq!(
        oj["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
        bin.len()
    );
    assert_eq!(&bin[..before.len()], &before[..]);
    assert_eq!(
        std::fs::read(dir.join("in.bin")).unwrap(),
        before,
        "input .bin untouched"
    );
    // curvbake reads its own output back, and the attribute decodes to the same values.
    let od = curvbake::gltf::read::load(&out, Default::default()).unwrap();
    let acc = oj["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"]
        .as_u64()
        .unwrap() as usize;
    let h = curvbake::gltf::accessor::decode(&od, acc).unwrap();
    assert_eq!(h.values.len(), uv_sphere(1.0, 12, 24, false).0.len());
    // The gltf crate (an independent reader) accepts the output.
    gltf::Gltf::from_slice(&std::fs::read(&out).unwrap()).expect("gltf crate parses the output");
}

#[test]
fn new_accessors_have_exact_min_max_float_type_and_array_buffer_target() {
    let dir = temp_dir("minmax");
    let input = write_fixture(&dir, "s.glb", &multi_primitive().glb());
    let ij = read_json_any(&input);
    let (oj, bin, _) = bake_glb(&input, &dir, "o", &["--principal"]);
    let n_in = ij["accessors"].as_array().unwrap().len();
    let accs = oj["accessors"].as_array().unwrap();
    assert!(accs.len() > n_in);
    for (i, a) in accs.iter().enumerate().skip(n_in) {
        assert_eq!(a["componentType"], json!(FLOAT));
        let v = read_f32_accessor(&oj, &bin, i);
        let comps = v.len() / a["count"].as_u64().unwrap() as usize;
        for c in 0..comps {
            let col: Vec<f32> = v.iter().skip(c).step_by(comps).copied().collect();
            let lo = col.iter().copied().fold(f32::INFINITY, f32::min) as f64;
            let hi = col.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
            // Exact: the JSON number is the f32 value itself (float_roundtrip parsing).
            assert_eq!(a["min"][c].as_f64().unwrap(), lo, "accessor {i} min[{c}]");
            assert_eq!(a["max"][c].as_f64().unwrap(), hi, "accessor {i} max[{c}]");
        }
        let view = &oj["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        assert_eq!(view["target"], json!(34962));
        assert_eq!(
            view["byteOffset"].as_u64().unwrap() % 4,
            0,
            "4-byte aligned"
        );
    }
    let p = &oj["meshes"][0]["primitives"][0];
    assert_eq!(
        oj["accessors"][p["attributes"]["_CURVATURE_PRINCIPAL"].as_u64().unwrap() as usize]["type"],
        json!("VEC2")
    );
}

#[test]
fn rebaking_replaces_the_attribute_and_reuses_its_slots() {
    let dir = temp_dir("rebake");
    let input = write_fixture(&dir, "s.glb", &seam_split_sphere(true).glb());
    let once = dir.join("once.glb");
    let twice = dir.join("twice.glb");
    bake(&input, &once, &["--principal"]).unwrap();
    bake(&once, &twice, &["--principal", "--preset", "fast"]).unwrap();
    let (j1, j2) = (read_json_any(&once), read_json_any(&twice));
    assert_eq!(
        j1["accessors"].as_array().unwrap().len(),
        j2["accessors"].as_array().unwrap().len()
    );
    assert_eq!(
        j1["bufferViews"].as_array().unwrap().len(),
        j2["bufferViews"].as_array().unwrap().len()
    );
    let a1 = &j1["meshes"][0]["primitives"][0]["attributes"];
    let a2 = &j2["meshes"][0]["primitives"][0]["attributes"];
    assert_eq!(a1.as_object().unwrap().len(), a2.as_object().unwrap().len());
    assert_eq!(a1["_CURVATURE"], a2["_CURVATURE"]);
    assert_eq!(
        j2["meshes"][0]["primitives"][0]["extras"]["curvbake"]["preset"],
        json!("fast")
    );
    // A re-bake with the same options gives the same values as the first bake.
    let again = dir.join("again.glb");
    bake(&once, &again, &["--principal"]).unwrap();
    let (b1, b3) = (glb_bin(&once).unwrap(), glb_bin(&again).unwrap());
    let j3 = read_json_any(&again);
    assert_eq!(
        curvature_of(&j1, &b1, 0, 0, "_CURVATURE"),
        curvature_of(&j3, &b3, 0, 0, "_CURVATURE")
    );
}

#[test]
fn rebaking_with_other_options_leaves_no_stale_curvature() {
    let dir = temp_dir("stale");
    let input = write_fixture(&dir, "s.glb", &seam_split_sphere(true).glb());
    let a = dir.join("a.glb");
    let b = dir.join("b.glb");
    bake(&input, &a, &["--principal"]).unwrap();
    bake(&a, &b, &[]).unwrap();
    let attrs = &read_json_any(&b)["meshes"][0]["primitives"][0]["attributes"];
    assert!(attrs.get("_CURVATURE_PRINCIPAL").is_none(), "{attrs}");
    assert!(attrs.get("_CURVATURE").is_some());
    // custom -> texcoord:1: the old custom attribute goes.
    let c = dir.join("c.glb");
    bake(&a, &c, &["--pack", "texcoord:1"]).unwrap();
    let attrs = &read_json_any(&c)["meshes"][0]["primitives"][0]["attributes"];
    assert!(
        attrs.get("_CURVATURE").is_none() && attrs.get("TEXCOORD_1").is_some(),
        "{attrs}"
    );
    // color (created COLOR_0) -> custom: COLOR_0 removed again.
    let d = dir.join("d.glb");
    let e = dir.join("e.glb");
    bake(&input, &d, &["--pack", "color:a"]).unwrap();
    bake(&d, &e, &[]).unwrap();
    let attrs = &read_json_any(&e)["meshes"][0]["primitives"][0]["attributes"];
    assert!(
        attrs.get("COLOR_0").is_none() && attrs.get("_CURVATURE").is_some(),
        "{attrs}"
    );
    // color on an asset with its own COLOR_0 -> custom: the original COLOR_0 comes back.
    let boxin = root("fixtures/gltf-samples/BoxVertexColors.gltf");
    let orig = read_json_any(&boxin)["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"].clone();
    let f = dir.join("f.glb");
    let g = dir.join("g.glb");
    let h = dir.join("h.glb");
    bake(
        &boxin,
        &f,
        &["--pack", "color:r", "--replace-vertex-colors"],
    )
    .unwrap();
    assert_ne!(
        read_json_any(&f)["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"],
        orig
    );
    bake(&f, &g, &["--pack", "color:b"]).unwrap();
    bake(&g, &h, &[]).unwrap();
    assert_eq!(
        read_json_any(&h)["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"],
        orig
    );
}

#[test]
fn packing_modes_write_where_asked_and_record_the_range() {
    let dir = temp_dir("pack");
    let input = write_fixture(&dir, "s.glb", &seam_split_sphere(true).glb());
    let (base, bb, _) = bake_glb(&input, &dir, "custom", &[]);
    let h = curvature_of(&base, &bb, 0, 0, "_CURVATURE");

    // texcoord:1: float VEC2, curvature in x, 0 in y; TEXCOORD_0 untouched.
    let (tj, tb, _) = bake_glb(&input, &dir, "tex", &["--pack", "texcoord:1"]);
    let t = curvature_of(&tj, &tb, 0, 0, "TEXCOORD_1");
    assert_eq!(t.len(), 2 * h.len());
    for (i, &x) in h.iter().enumerate() {
        assert_eq!((t[2 * i], t[2 * i + 1]), (x, 0.0));
    }
    let ij = read_json_any(&input);
    assert_eq!(
        tj["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"],
        ij["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"]
    );
    assert!(tj["meshes"][0]["primitives"][0]["attributes"]
        .get("_CURVATURE")
        .is_none());
    // texcoord:0 would overwrite the UVs: refused.
    let e = bake(&input, &dir.join("bad.glb"), &["--pack", "texcoord:0"])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("TEXCOORD_0") && e.contains("mesh 0") && e.contains("primitive 0"),
        "{e}"
    );
    assert!(!dir.join("bad.glb").exists());
    // texcoord:2 without a TEXCOORD_1 would break the continuity of TEXCOORD sets: refused.
    let e = bake(&input, &dir.join("bad.glb"), &["--pack", "texcoord:2"])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no TEXCOORD_1") && e.contains("texcoord:1"),
        "{e}"
    );
    assert!(!dir.join("bad.glb").exists());

    // color:a on a mesh without COLOR_0: white RGB, alpha = encoded value, decodable.
    let (cj, cb, _) = bake_glb(&input, &dir, "color", &["--pack", "color:a"]);
    let c = curvature_of(&cj, &cb, 0, 0, "COLOR_0");
    let rec = &cj["meshes"][0]["primitives"][0]["extras"]["curvbake"];
    let (scale, offset) = (
        rec["encoding"]["scale"].as_f64().unwrap(),
        rec["encoding"]["offset"].as_f64().unwrap(),
    );
    assert_eq!(
        rec["range"]["min"].as_f64().unwrap() as f32,
        h.iter().copied().fold(f32::INFINITY, f32::min)
    );
    for (i, &x) in h.iter().enumerate() {
        assert_eq!(&c[4 * i..4 * i + 3], &[1.0, 1.0, 1.0]);
        let decoded = c[4 * i + 3] as f64 * scale + offset;
        assert!(
            (decoded - x as f64).abs() < 1e-5 * scale,
            "{decoded} vs {x}"
        );
        assert!((0.0..=1.0).contains(&c[4 * i + 3]));
    }

    // color:g on BoxVertexColors keeps the existing red, blue (and alpha) values.
    let box_in = root("fixtures/gltf-samples/BoxVertexColors.gltf");
    let doc = curvbake::gltf::read::load(&box_in, Default::default()).unwrap();
    let col_acc = doc.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"]
        .as_u64()
        .unwrap() as usize;
    let orig = curvbake::gltf::accessor::decode(&doc, col_acc).unwrap();
    // Without the explicit flag the asset's own vertex colours are never overwritten.
    let refused = bake(&box_in, &dir.join("refused.glb"), &["--pack", "color:g"])
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains("COLOR_0") && refused.contains("--replace-vertex-colors"),
        "{refused}"
    );
    assert!(!dir.join("refused.glb").exists());
    let (bj, bbin, _) = bake_glb(
        &box_in,
        &dir,
        "boxcolor",
        &["--pack", "color:g", "--replace-vertex-colors"],
    );
    let new = curvature_of(&bj, &bbin, 0, 0, "COLOR_0");
    let k = orig.layout.components;
    assert_eq!(new.len(), orig.values.len());
    for i in 0..orig.layout.count {
        for ch in [0, 2] {
            assert_eq!(new[i * k + ch], orig.values[i * k + ch] as f32);
        }
    }
    // Re-baking colour replaces our own COLOR_0 in place (no new accessor), other channels kept.
    let again = dir.join("boxcolor2.glb");
    bake(
        &dir.join("boxcolor.out.glb"),
        &again,
        &["--pack", "color:g"],
    )
    .unwrap();
    let aj = read_json_any(&again);
    assert_eq!(
        aj["accessors"].as_array().unwrap().len(),
        bj["accessors"].as_array().unwrap().len()
    );
    assert_eq!(
        curvature_of(&aj, &glb_bin(&again).unwrap(), 0, 0, "COLOR_0"),
        new
    );
}

#[test]
fn decoders_agree_with_plain_float_twins() {
    let dir = temp_dir("decode");
    // Quantized (unnormalized SHORT): the decoder must see the integers exactly.
    let q = write_fixture(&dir, "q.gltf", &quantized_sphere(false).gltf_embedded());
    let (qp, qt) = quantized_sphere_plain(false);
    let mut twin = Builder::new();
    let prim = twin.tri_primitive(&qp, &qt);
    twin.mesh("twin", vec![prim]);
    let tw = write_fixture(&dir, "qtwin.glb", &twin.glb());
    // (--space mesh: the integers as they are; world units are tests/space.rs's subject.)
    // (--preset balanced: this compares a quantized sphere with a clean one at 1 %; auto
    // rightly measures the quantization as noise and chooses differently for the two.)
    let (qj, qb, qr) = bake_glb(&q, &dir, "q", &["--space", "mesh", "--preset", "balanced"]);
    let (tj, tb, _) = bake_glb(&tw, &dir, "qt", &["--preset", "balanced"]);
    let hq = curvature_of(&qj, &qb, 0, 0, "_CURVATURE");
    assert_eq!(hq, curvature_of(&tj, &tb, 0, 0, "_CURVATURE"));
    // Radius 1000 in mesh space: H ~ 1/1000 of the unit sphere's (baked in mesh space).
    let w = write_fixture(&dir, "w1.glb", &seam_split_sphere(false).glb());
    let (wj1, wb1, _) = bake_glb(&w, &dir, "w1", &["--preset", "balanced"]);
    let hw = curvature_of(&wj1, &wb1, 0, 0, "_CURVATURE");
    for (a, b) in hq.iter().zip(&hw) {
        assert!((a * 1000.0 - b).abs() < 0.01 * b, "{a} vs {b}");
    }
    assert_eq!(qr["non_uniform_scale"], json!([]));
    // Normalized SHORT: value / 32767, radius 0.9 -> H ~ 1/0.9.
    let qn = write_fixture(&dir, "qn.glb", &quantized_sphere(true).glb());
    let (nj, nb, _) = bake_glb(
        &qn,
        &dir,
        "qn",
        &["--space", "mesh", "--preset", "balanced"],
    );
    let hn = curvature_of(&nj, &nb, 0, 0, "_CURVATURE");
    for (a, b) in hn.iter().zip(&hw) {
        assert!((a * 0.9 - b).abs() < 0.01 * b, "{a} vs {b}");
    }

    // Strided (interleaved POSITION/NORMAL/TEXCOORD_0) equals the tightly packed welded sphere.
    let s = write_fixture(&dir, "s.glb", &strided_sphere().glb());
    let w = write_fixture(&dir, "w.glb", &seam_split_sphere(false).glb());
    let (sj, sb, _) = bake_glb(&s, &dir, "s", &[]);
    let (wj, wb, _) = bake_glb(&w, &dir, "w", &[]);
    assert_eq!(
        curvature_of(&sj, &sb, 0, 0, "_CURVATURE"),
        curvature_of(&wj, &wb, 0, 0, "_CURVATURE")
    );

    // Strips and fan equal TRIANGLES twins built here from the spec's formulas
    // (strip: {v_i, v_i+1+i%2, v_i+2-i%2}; fan: {v_i+1, v_i+2, v_0}) over the same vertices.
    let sf = write_fixture(&dir, "sf.gltf", &strip_fan().gltf_embedded());
    let (fj, fb, fr) = bake_glb(&sf, &dir, "sf", &[]);
    assert_eq!(fr["baked"], json!(8));
    let doc = curvbake::gltf::read::load(&sf, Default::default()).unwrap();
    let pos_of = |m: usize, p: usize| {
        let a = doc.json["meshes"][m]["primitives"][p]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        curvbake::gltf::accessor::decode_vec3(&doc, a, "P").unwrap()
    };
    let mut twin = Builder::new();
    let mut prims = Vec::new();
    for p in 0..6 {
        let v = pos_of(1, p);
        let tris: Vec<[u32; 3]> = (0..v.len() as u32 - 2)
            .map(|i| [i, i + 1 + i % 2, i + 2 - i % 2])
            .collect();
        prims.push(twin.tri_primitive(&v, &tris));
    }
    twin.mesh("strips_as_triangles", prims);
    let fan_ix = curvbake::gltf::accessor::decode_indices(
        &doc,
        doc.json["meshes"][2]["primitives"][0]["indices"]
            .as_u64()
            .unwrap() as usize,
    )
    .unwrap();
    let fan_tris: Vec<[u32; 3]> = (0..fan_ix.len() - 2)
        .map(|i| [fan_ix[i + 1], fan_ix[i + 2], fan_ix[0]])
        .collect();
    let prim = twin.tri_primitive(&pos_of(2, 0), &fan_tris);
    twin.mesh("fan_as_triangles", vec![prim]);
    let tp = write_fixture(&dir, "sftwin.glb", &twin.glb());
    let (tj, tb, _) = bake_glb(&tp, &dir, "sftwin", &[]);
    for p in 0..6 {
        assert_eq!(
            curvature_of(&fj, &fb, 1, p, "_CURVATURE"),
            curvature_of(&tj, &tb, 0, p, "_CURVATURE"),
            "strip {p}"
        );
    }
    assert_eq!(
        curvature_of(&fj, &fb, 2, 0, "_CURVATURE"),
        curvature_of(&tj, &tb, 1, 0, "_CURVATURE"),
        "fan"
    );
    // The strips of one mesh are welded into one surface: a vertex shared by two rows has
    // one value.
    let (r0, r1) = (pos_of(1, 0), pos_of(1, 1));
    let (h0, h1) = (
        curvature_of(&fj, &fb, 1, 0, "_CURVATURE"),
        curvature_of(&fj, &fb, 1, 1, "_CURVATURE"),
    );
    let mut shared = 0;
    for (i, v) in r0.iter().enumerate() {
        if let Some(k) = r1.iter().position(|q| q == v) {
            assert_eq!(h0[i], h1[k]);
            shared += 1;
        }
    }
    assert_eq!(shared, 7);

    // Sparse (Khronos SimpleSparseAccessor): the sparse-substituted positions are baked; the
    // result equals baking a dense copy with the substitution applied.
    let sp = root("fixtures/gltf-samples/SimpleSparseAccessor.gltf");
    let sd = curvbake::gltf::read::load(&sp, Default::default()).unwrap();
    let pa = sd.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize;
    let dense = curvbake::gltf::accessor::decode_vec3(&sd, pa, "P").unwrap();
    let raw = curvbake::gltf::accessor::decode_indices(
        &sd,
        sd.json["meshes"][0]["primitives"][0]["indices"]
            .as_u64()
            .unwrap() as usize,
    )
    .unwrap();
    assert!(
        dense.iter().any(|p| p[1] > 1.5),
        "sparse values applied (some vertices lifted)"
    );
    let tris: Vec<[u32; 3]> = raw.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let mut db = Builder::new();
    let prim = db.tri_primitive(&dense, &tris);
    db.mesh("dense", vec![prim]);
    let dp = write_fixture(&dir, "dense.glb", &db.glb());
    let (spj, spb, _) = bake_glb(&sp, &dir, "sparse", &[]);
    let (dj, dbin, _) = bake_glb(&dp, &dir, "dense_out", &[]);
    assert_eq!(
        curvature_of(&spj, &spb, 0, 0, "_CURVATURE"),
        curvature_of(&dj, &dbin, 0, 0, "_CURVATURE")
    );
}

#[test]
fn primitives_of_a_mesh_are_welded_together_and_shared_accessors_baked_once() {
    let dir = temp_dir("multi");
    let input = write_fixture(&dir, "m.glb", &multi_primitive().glb());
    let (j, b, r) = bake_glb(&input, &dir, "m_out", &[]);
    // Hemispheres: the duplicated equator gets one value from both primitives.
    let doc = curvbake::gltf::read::load(&dir.join("m_out.out.glb"), Default::default()).unwrap();
    let pos = |p: usize| {
        curvbake::gltf::accessor::decode_vec3(
            &doc,
            j["meshes"][0]["primitives"][p]["attributes"]["POSITION"]
                .as_u64()
                .unwrap() as usize,
            "P",
        )
        .unwrap()
    };
    let (pn, ps) = (pos(0), pos(1));
    let (hn, hs) = (
        curvature_of(&j, &b, 0, 0, "_CURVATURE"),
        curvature_of(&j, &b, 0, 1, "_CURVATURE"),
    );
    let mut shared = 0;
    for (i, p) in pn.iter().enumerate() {
        if let Some(k) = ps.iter().position(|q| q == p) {
            assert_eq!(hn[i], hs[k], "equator vertex {p:?}");
            shared += 1;
        }
    }
    assert_eq!(shared, 24, "the equator ring is shared");
    // The whole sphere equals the single-primitive welded sphere at the same positions.
    let w = write_fixture(&dir, "w.glb", &seam_split_sphere(false).glb());
    let (wj, wb, _) = bake_glb(&w, &dir, "w", &[]);
    let hw = curvature_of(&wj, &wb, 0, 0, "_CURVATURE");
    let (pw, _) = uv_sphere(1.0, 12, 24, false);
    for (i, p) in pn.iter().enumerate() {
        let k = pw
            .iter()
            .position(|q| (*q).map(|x| x as f32) == p.map(|x| x as f32))
            .unwrap();
        assert!((hn[i] - hw[k]).abs() < 1e-6, "{} vs {}", hn[i], hw[k]);
    }
    // Shared POSITION accessor: both primitives point at one curvature accessor.
    let a0 = &j["meshes"][1]["primitives"][0]["attributes"]["_CURVATURE"];
    assert_eq!(
        a0,
        &j["meshes"][1]["primitives"][1]["attributes"]["_CURVATURE"]
    );
    assert_eq!(r["primitives"][2]["group"], r["primitives"][3]["group"]);
    assert_ne!(r["primitives"][0]["group"], r["primitives"][2]["group"]);
    // Existing extras keys stay next to the record.
    assert_eq!(j["materials"][1]["extras"]["keep"], json!("me"));
}

#[test]
fn points_and_lines_are_skipped_and_non_uniform_scale_reported() {
    let dir = temp_dir("mixed");
    let input = write_fixture(&dir, "x.glb", &lines_and_points().glb());
    let (j, _, r) = bake_glb(&input, &dir, "x_out", &[]);
    assert_eq!(r["baked"], json!(1));
    assert_eq!(r["primitives"][1]["status"], json!("skipped"));
    assert!(r["primitives"][1]["reason"]
        .as_str()
        .unwrap()
        .contains("LINES"));
    assert!(r["primitives"][2]["reason"]
        .as_str()
        .unwrap()
        .contains("POINTS"));
    assert!(j["meshes"][0]["primitives"][1]["attributes"]
        .get("_CURVATURE")
        .is_none());
    assert_eq!(r["non_uniform_scale"][0]["node"], json!(0));
    // EXT_mesh_gpu_instancing instances with non-uniform SCALE are reported too.
    let mut b = seam_split_sphere(false);
    let sc = b.vec3(&[[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [1.0, 3.0, 1.0]]);
    b.json["nodes"][0]["extensions"] =
        json!({"EXT_mesh_gpu_instancing": {"attributes": {"SCALE": sc}}});
    b.json["extensionsUsed"] = json!(["EXT_mesh_gpu_instancing"]);
    let inst = write_fixture(&dir, "inst.glb", &b.glb());
    let (_, _, ri) = bake_glb(&inst, &dir, "inst", &[]);
    assert_eq!(ri["non_uniform_scale"][0]["scale"], json!([1.0, 3.0, 1.0]));
    // A primitive with an empty POSITION accessor is skipped (an empty accessor is invalid).
    let mut b = lines_and_points();
    let empty = b.accessor(json!({"componentType": FLOAT, "count": 0, "type": "VEC3"}));
    b.json["meshes"][0]["primitives"]
        .as_array_mut()
        .unwrap()
        .push(json!({"attributes": {"POSITION": empty}}));
    let e = write_fixture(&dir, "empty.glb", &b.glb());
    let (_, _, r) = bake_glb(&e, &dir, "empty", &[]);
    assert_eq!(
        r["primitives"][3]["reason"],
        json!("POSITION has no vertices")
    );
    assert_eq!(r["non_uniform_scale"][0]["scale"], json!([1.0, 2.0, 1.0]));
}

#[test]
fn morph_targets_get_curvature_deltas() {
    let dir = temp_dir("morph");
    let input = write_fixture(&dir, "m.gltf", &morph_sphere().gltf_embedded());
    let (j, b, _) = bake_glb(&input, &dir, "m", &["--morph-targets"]);
    let p = &j["meshes"][0]["primitives"][0];
    let acc = p["targets"][0]["_CURVATURE"].as_u64().unwrap() as usize;
    let d = read_f32_accessor(&j, &b, acc);
    let h = curvature_of(&j, &b, 0, 0, "_CURVATURE");
    // The target is the base scaled by 2, and unnormalised curvature scales by 1/2: the
    // applied target's curvature H + delta must be H / 2 (to f32 rounding).
    for (x, dx) in h.iter().zip(&d) {
        assert!(
            (x + dx - x / 2.0).abs() < 1e-5 * x.abs().max(1.0),
            "H {x} + delta {dx}"
        );
    }
    assert_eq!(
        p["extras"]["curvbake"]["morph_targets"][0]["accessor"],
        json!(acc)
    );
    // Khronos SimpleMorph bakes with deltas too (a single triangle: finite zeros).
    let (sj, sb, _) = bake_glb(
        &root("fixtures/gltf-samples/SimpleMorph.gltf"),
        &dir,
        "sm",
        &["--morph-targets"],
    );
    for t in 0..2 {
        let a = sj["meshes"][0]["primitives"][0]["targets"][t]["_CURVATURE"]
            .as_u64()
            .unwrap() as usize;
        assert!(read_f32_accessor(&sj, &sb, a).iter().all(|v| v.is_finite()));
    }
    // Without the flag, targets are left alone.
    let (nj, _, _) = bake_glb(&input, &dir, "n", &[]);
    assert!(nj["meshes"][0]["primitives"][0]["targets"][0]
        .get("_CURVATURE")
        .is_none());
}

#[test]
fn effects_select_what_is_baked_and_are_written_into_materials() {
    let dir = temp_dir("effects");
    let input = write_fixture(&dir, "m.glb", &multi_primitive().glb());
    // --effects on material "south" only: the southern hemisphere is baked, the rest skipped.
    let (j, _, r) = bake_glb(
        &input,
        &dir,
        "e",
        &["--effects", "ambient-attenuation", "--material", "south"],
    );
    assert_eq!(r["effects_filter"], json!(true));
    assert_eq!(r["baked"], json!(1));
    assert_eq!(r["primitives"][1]["status"], json!("baked"));
    for k in [0, 2, 3] {
        assert_eq!(r["primitives"][k]["status"], json!("skipped"));
        assert!(r["primitives"][k]["reason"]
            .as_str()
            .unwrap()
            .contains("calls for no curvature effect"));
    }
    assert!(j["meshes"][0]["primitives"][0]["attributes"]
        .get("_CURVATURE")
        .is_none());
    assert!(j["meshes"][0]["primitives"][1]["attributes"]
        .get("_CURVATURE")
        .is_some());
    let ex = &j["materials"][1]["extras"];
    assert_eq!(ex["keep"], json!("me"), "other extras keys kept");
    assert!(ex["curvature_lighting"]["ambient_attenuation"]["lambda"].is_number());
    assert!(j["materials"][0].get("extras").is_none());
    // A profile file naming materials by index and name.
    let prof = dir.join("p.json");
    std::fs::write(
        &prof,
        r#"{"materials": {"0": {"diffuse_gain": {"alpha": 0.3, "mu": 0.0, "sigma": 1.0}}}}"#,
    )
    .unwrap();
    let (pj, _, pr) = bake_glb(&input, &dir, "p", &["--profile", prof.to_str().unwrap()]);
    assert_eq!(
        pj["materials"][0]["extras"]["curvature_lighting"]["diffuse_gain"]["alpha"],
        json!(0.3)
    );
    assert_eq!(
        pr["baked"],
        json!(3),
        "material 0 is used by three primitives"
    );
    // The written effects are read back by the shading side's parser.
    let e = curvbake::shading::effects::Effects::from_material(&pj["materials"][0]).unwrap();
    assert_eq!(e.diffuse_gain.unwrap().alpha, 0.3);
    // Unknown material: an error naming it, nothing written.
    let err = bake(
        &input,
        &dir.join("none.glb"),
        &["--effects", "diffuse-gain", "--material", "nope"],
    )
    .unwrap_err();
    assert!(err.to_string().contains("nope"));
    assert!(!dir.join("none.glb").exists());
}

#[test]
fn report_has_counts_percentiles_and_timings() {
    let dir = temp_dir("report");
    let input = write_fixture(&dir, "s.glb", &seam_split_sphere(true).glb());
    let (_, _, r) = bake_glb(&input, &dir, "s_out", &["--normalize", "bbox"]);
    let p = &r["primitives"][0];
    let (ps, _) = uv_sphere(1.0, 12, 24, true);
    assert_eq!(p["vertices"], json!(ps.len()));
    let v = &p["values"];
    let f = |k: &str| v[k].as_f64().unwrap();
    assert!(
        f("min") <= f("p1")
            && f("p1") <= f("p5")
            && f("p5") <= f("p50")
            && f("p50") <= f("p95")
            && f("p95") <= f("p99")
            && f("p99") <= f("max")
    );
    // bbox normalisation: values are the unnormalised ones times the recorded factor, which
    // is the bounding-box diagonal (2 * sqrt(3) for the unit sphere's box, up to f32 rounding).
    let (j, _, raw) = bake_glb(&input, &dir, "raw", &[]);
    let (nj, _, _) = bake_glb(&input, &dir, "s_out", &["--normalize", "bbox"]);
    let factor = nj["meshes"][0]["primitives"][0]["extras"]["curvbake"]["normalization"]["factor"]
        .as_f64()
        .unwrap();
    assert!((factor - 2.0 * 3f64.sqrt()).abs() < 1e-5, "{factor}");
    assert_eq!(
        j["meshes"][0]["primitives"][0]["extras"]["curvbake"]["normalization"]["factor"],
        json!(1.0)
    );
    let raw_p50 = raw["primitives"][0]["values"]["p50"].as_f64().unwrap();
    assert!(
        (f("p50") - raw_p50 * factor).abs() < 1e-9 * f("p50"),
        "{} vs {}",
        f("p50"),
        raw_p50 * factor
    );
    for k in ["decode", "weld", "estimate", "write"] {
        assert!(p["seconds"][k].as_f64().unwrap() >= 0.0);
    }
    assert!(p["fallbacks"].is_object());
}

#[test]
fn referenced_files_are_copied_when_the_output_goes_elsewhere() {
    let dir = temp_dir("copies");
    let src = dir.join("in");
    std::fs::create_dir_all(src.join("extra")).unwrap();
    std::fs::create_dir_all(src.join("tex")).unwrap();
    let mut b = seam_split_sphere(false);
    let second: Vec<u8> = (0..64u8).collect();
    let png = curvbake::gltf::datauri::base64_decode(PNG_1X1.as_bytes()).unwrap();
    b.json["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": 64, "uri": "extra/second.bin"}));
    b.json["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteLength": 64}));
    b.json["images"] = json!([{"uri": "tex/albedo%20map.png"}]);
    std::fs::write(src.join("m.bin"), &b.bin).unwrap();
    std::fs::write(src.join("extra/second.bin"), &second).unwrap();
    std::fs::write(src.join("tex/albedo map.png"), &png).unwrap();
    let input = write_fixture(&src, "m.gltf", &b.gltf_external("m.bin"));
    let snapshot = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v = Vec::new();
        for sub in ["", "extra", "tex"] {
            if let Ok(rd) = std::fs::read_dir(d.join(sub)) {
                for e in rd {
                    let p = e.unwrap().path();
                    if p.is_file() {
                        v.push((p.display().to_string(), std::fs::read(&p).unwrap()));
                    }
                }
            }
        }
        v.sort();
        v
    };
    let before = snapshot(&src);
    for (name, ext) in [("out", "gltf"), ("out2", "glb")] {
        let out_dir = dir.join(name);
        std::fs::create_dir_all(&out_dir).unwrap();
        let out = out_dir.join(format!("baked.{ext}"));
        bake(&input, &out, &[]).unwrap();
        assert_eq!(
            std::fs::read(out_dir.join("extra/second.bin")).unwrap(),
            second
        );
        assert_eq!(
            std::fs::read(out_dir.join("tex/albedo map.png")).unwrap(),
            png
        );
        let oj = read_json_any(&out);
        assert_eq!(oj["buffers"][1]["uri"], json!("extra/second.bin"));
        assert_eq!(oj["images"][0]["uri"], json!("tex/albedo%20map.png"));
        // The output loads with every buffer resolved.
        curvbake::gltf::read::load(&out, Default::default()).unwrap();
    }
    // Into the input's own folder: nothing is copied, only the output and its .bin appear.
    bake(&input, &src.join("baked.gltf"), &[]).unwrap();
    let after = snapshot(&src);
    let new: Vec<&String> = after
        .iter()
        .map(|(p, _)| p)
        .filter(|p| !before.iter().any(|(q, _)| q == *p))
        .collect();
    assert_eq!(new.len(), 2, "{new:?}");
    for (p, bytes) in &before {
        assert_eq!(
            &after.iter().find(|(q, _)| q == p).unwrap().1,
            bytes,
            "{p} unchanged"
        );
    }
}

#[test]
fn bare_profiles_apply_to_the_selected_materials_and_materials_need_effects() {
    let dir = temp_dir("profile");
    let input = write_fixture(&dir, "m.glb", &multi_primitive().glb());
    let prof = dir.join("bare.json");
    std::fs::write(
        &prof,
        r#"{"ambient_attenuation": {"lambda": 0.5, "gamma": 1.5}}"#,
    )
    .unwrap();
    let (j, _, r) = bake_glb(
        &input,
        &dir,
        "bare",
        &["--profile", prof.to_str().unwrap(), "--material", "1"],
    );
    assert_eq!(
        j["materials"][1]["extras"]["curvature_lighting"],
        json!({"ambient_attenuation": {"lambda": 0.5, "gamma": 1.5}})
    );
    assert_eq!(j["materials"][1]["extras"]["keep"], json!("me"));
    assert_eq!(r["baked"], json!(1));
    // A material that already calls for effects in the input is honoured without any flag.
    let called = write_fixture(
        &dir,
        "called.glb",
        &std::fs::read(dir.join("bare.out.glb")).unwrap(),
    );
    let (_, _, r2) = bake_glb(&called, &dir, "called", &[]);
    assert_eq!(r2["effects_filter"], json!(true));
    assert_eq!(r2["baked"], json!(1));
    // --material alone is a mistake, not a silent no-op.
    let e = bake(&input, &dir.join("x.glb"), &["--material", "1"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("--material needs --effects or --profile"), "{e}");
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"diffuse_gain": {"alpha": 1, "mu": 0, "sigma": 0}}"#,
    )
    .unwrap();
    let e = bake(
        &input,
        &dir.join("x.glb"),
        &["--profile", bad.to_str().unwrap()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sigma") && e.contains("bad.json"), "{e}");
    assert!(!dir.join("x.glb").exists());
}

#[test]
fn weld_tolerance_joins_nearly_equal_seam_vertices() {
    let dir = temp_dir("weldtol");
    // The seam-split sphere with the duplicated seam column moved by 1e-5: an exact weld
    // leaves the seam open, a 1e-4 tolerance closes it.
    let (mut p, t) = uv_sphere(1.0, 12, 24, true);
    let (pw, _) = uv_sphere(1.0, 12, 24, false);
    let mut seen = Vec::new();
    for v in p.iter_mut() {
        if seen.contains(v) && v[0].abs() + v[1].abs() > 1e-9 {
            v[0] += 1e-5; // a later duplicate (the u = 1 column), not a pole
        } else {
            seen.push(*v);
        }
    }
    let mut b = Builder::new();
    let prim = b.tri_primitive(&p, &t);
    b.mesh("nearly_split", vec![prim]);
    let input = write_fixture(&dir, "n.glb", &b.glb());
    let (_, _, exact) = bake_glb(&input, &dir, "exact", &[]);
    let (j, bin, tol) = bake_glb(&input, &dir, "tol", &["--weld-tolerance", "1e-4"]);
    assert!(exact["primitives"][0]["welded_vertices"].as_u64().unwrap() > pw.len() as u64);
    assert_eq!(tol["primitives"][0]["welded_vertices"], json!(pw.len()));
    let h = curvature_of(&j, &bin, 0, 0, "_CURVATURE");
    for (i, a) in p.iter().enumerate() {
        for (k, c) in p.iter().enumerate() {
            let d = ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2) + (a[2] - c[2]).powi(2)).sqrt();
            if i != k && d < 1e-4 {
                assert_eq!(h[i], h[k], "seam vertices {i} and {k}");
            }
        }
    }
}

#[test]
fn morph_deltas_use_the_base_normalisation() {
    let dir = temp_dir("morphnorm");
    let input = write_fixture(&dir, "m.gltf", &morph_sphere().gltf_embedded());
    let (j, b, _) = bake_glb(
        &input,
        &dir,
        "m",
        &["--morph-targets", "--normalize", "bbox"],
    );
    let p = &j["meshes"][0]["primitives"][0];
    let d = read_f32_accessor(
        &j,
        &b,
        p["targets"][0]["_CURVATURE"].as_u64().unwrap() as usize,
    );
    let h = curvature_of(&j, &b, 0, 0, "_CURVATURE");
    // Same factor (the base's diagonal) for the target: doubling the radius halves the value.
    for (x, dx) in h.iter().zip(&d) {
        assert!(
            (x + dx - x / 2.0).abs() < 1e-5 * x.abs().max(1.0),
            "H {x} + delta {dx}"
        );
    }
}
