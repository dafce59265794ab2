//! The `extras.curvbake` record against forged records and against the rewrites other tools
//! make (accessors renumbered, reordered, pruned, an attribute moved or dropped): curvbake
//! overwrites only accessors it can prove it wrote and nothing else uses, finds its bake by
//! attribute name (never by the recorded index alone), reports stale records, and a re-bake
//! leaves no unreferenced accessor or bufferView behind.

mod common;

use common::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Bakes `input` to `output` (a .glb) through the binary; panics on failure; returns stderr.
fn bake(input: &Path, output: &Path, flags: &[&str]) -> String {
    let (i, o) = (input.to_str().unwrap(), output.to_str().unwrap());
    let mut args = vec!["bake", i, "-o", o];
    args.extend(flags);
    let out = curvbake(&args, &[]);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    stderr(&out)
}

fn inspect(path: &Path) -> String {
    let out = curvbake(&["inspect", path.to_str().unwrap()], &[]);
    assert!(out.status.success(), "{}", stderr(&out));
    String::from_utf8(out.stdout).unwrap()
}

/// (JSON, BIN) of a GLB file.
fn load(path: &Path) -> (Value, Vec<u8>) {
    (read_json_any(path), glb_bin(path).unwrap_or_default())
}

fn save(dir: &Path, name: &str, json: &Value, bin: &[u8]) -> PathBuf {
    let p = dir.join(name);
    let b = Builder {
        json: json.clone(),
        bin: bin.to_vec(),
    };
    std::fs::write(&p, b.glb()).unwrap();
    p
}

fn prim(json: &Value) -> &Value {
    &json["meshes"][0]["primitives"][0]
}

fn attr(json: &Value, name: &str) -> usize {
    prim(json)["attributes"][name]
        .as_u64()
        .unwrap_or_else(|| panic!("no {name}")) as usize
}

/// Every accessor-index slot of the JSON (attributes, targets, indices, skins, animations).
fn accessor_slots(json: &mut Value) -> Vec<&mut Value> {
    let mut out: Vec<&mut Value> = Vec::new();
    let Value::Object(root) = json else {
        return out;
    };
    for (k, v) in root.iter_mut() {
        match k.as_str() {
            "meshes" => {
                for m in v.as_array_mut().into_iter().flatten() {
                    for p in m["primitives"].as_array_mut().into_iter().flatten() {
                        let Value::Object(p) = p else { continue };
                        for (pk, pv) in p.iter_mut() {
                            match pk.as_str() {
                                "attributes" => {
                                    out.extend(pv.as_object_mut().unwrap().values_mut())
                                }
                                "indices" => out.push(pv),
                                "targets" => {
                                    for t in pv.as_array_mut().unwrap() {
                                        out.extend(t.as_object_mut().unwrap().values_mut());
                                    }
                                }
                                _ => {}
                            }
                        }
                    }
                }
            }
            "skins" => {
                for s in v.as_array_mut().into_iter().flatten() {
                    if let Some(x) = s.get_mut("inverseBindMatrices") {
                        out.push(x);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

/// What a glTF optimiser does to accessors: `order[new] = old` (accessors not listed are
/// deleted), every reference renumbered, extras (the curvbake record) left as they are.
fn renumber_accessors(json: &mut Value, order: &[usize]) {
    let old: Vec<Value> = json["accessors"].as_array().unwrap().clone();
    let mut new_of = vec![None; old.len()];
    for (n, &o) in order.iter().enumerate() {
        new_of[o] = Some(n);
    }
    for slot in accessor_slots(json) {
        let o = slot.as_u64().unwrap() as usize;
        *slot = json!(new_of[o].expect("a referenced accessor is kept"));
    }
    json["accessors"] = Value::Array(order.iter().map(|&o| old[o].clone()).collect());
}

/// (accessors nothing references, bufferViews nothing references).
fn unreferenced(json: &Value) -> (Vec<usize>, Vec<usize>) {
    let mut j = json.clone();
    let used_acc: Vec<usize> = accessor_slots(&mut j)
        .into_iter()
        .map(|s| s.as_u64().unwrap() as usize)
        .collect();
    let accessors = json["accessors"].as_array().unwrap();
    let acc: Vec<usize> = (0..accessors.len())
        .filter(|a| !used_acc.contains(a))
        .collect();
    let mut used_views: Vec<u64> = Vec::new();
    for a in accessors {
        used_views.extend(a["bufferView"].as_u64());
        for part in ["indices", "values"] {
            used_views.extend(a["sparse"][part]["bufferView"].as_u64());
        }
    }
    if let Some(images) = json["images"].as_array() {
        used_views.extend(images.iter().filter_map(|i| i["bufferView"].as_u64()));
    }
    let n_views = json["bufferViews"].as_array().map_or(0, Vec::len);
    let views = (0..n_views)
        .filter(|v| !used_views.contains(&(*v as u64)))
        .collect();
    (acc, views)
}

/// Float values of the accessor `attributes[name]` points at.
fn values(path: &Path, name: &str) -> Vec<f32> {
    let (j, bin) = load(path);
    read_f32_accessor(&j, &bin, attr(&j, name))
}

fn sphere(dir: &Path) -> PathBuf {
    let p = dir.join("sphere.glb");
    std::fs::write(&p, seam_split_sphere(true).glb()).unwrap();
    p
}

#[test]
fn a_forged_record_naming_position_never_overwrites_position() {
    // attributes._CURVATURE = extras.curvbake.accessor = POSITION's accessor.
    let dir = temp_dir("record-forged-position");
    let baked = dir.join("baked.glb");
    bake(&sphere(&dir), &baked, &[]);
    let (mut j, bin) = load(&baked);
    let pos = attr(&j, "POSITION");
    j["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"] = json!(pos);
    j["meshes"][0]["primitives"][0]["extras"]["curvbake"]["accessor"] = json!(pos);
    let forged = save(&dir, "forged.glb", &j, &bin);
    let before = values(&forged, "POSITION");

    let out = dir.join("out.glb");
    let err = bake(&forged, &out, &[]);
    let (oj, obin) = load(&out);
    assert_eq!(attr(&oj, "POSITION"), pos);
    assert_eq!(
        read_f32_accessor(&oj, &obin, pos),
        before,
        "POSITION was overwritten"
    );
    assert_eq!(oj["accessors"][pos]["type"], "VEC3");
    let curv = attr(&oj, "_CURVATURE");
    assert_ne!(curv, pos);
    assert_eq!(oj["accessors"][curv]["type"], "SCALAR");
    assert!(
        err.contains("does not match the data") && err.contains("mesh 0 primitive 0"),
        "the stale record is noted: {err}"
    );
    // The fresh bake equals a bake of the clean input.
    assert_eq!(values(&out, "_CURVATURE"), values(&baked, "_CURVATURE"));
}

#[test]
fn forged_principal_and_colour_entries_never_remove_or_redirect_the_users_attributes() {
    let dir = temp_dir("record-forged-entries");
    let baked = dir.join("baked.glb");
    bake(&sphere(&dir), &baked, &["--pack", "color:r"]);
    let (mut j, bin) = load(&baked);
    let uv = attr(&j, "TEXCOORD_0");
    let pos = attr(&j, "POSITION");
    let rec = &mut j["meshes"][0]["primitives"][0]["extras"]["curvbake"];
    // A principal entry naming the UVs, and a "replaced" COLOR_0 that is POSITION.
    rec["principal"] =
        json!({"attribute": "TEXCOORD_0", "accessor": uv, "components": ["k1", "k2"]});
    rec["replaced"] = json!({"COLOR_0": pos});
    let forged = save(&dir, "forged.glb", &j, &bin);
    let out = dir.join("out.glb");
    bake(&forged, &out, &[]); // custom pack, no --principal: both entries would be "stale"
    let (oj, _) = load(&out);
    assert_eq!(attr(&oj, "TEXCOORD_0"), uv, "the UVs are kept");
    assert!(
        prim(&oj)["attributes"].get("COLOR_0").is_none(),
        "COLOR_0 is removed, not pointed at POSITION: {}",
        prim(&oj)["attributes"]
    );
    assert_eq!(attr(&oj, "POSITION"), pos);
}

#[test]
fn an_accessor_something_else_also_uses_is_never_overwritten() {
    // A tool deduplicated the curvature data with a user attribute of equal bytes: a re-bake
    // must not change what `_USER` shows, even though the record verifies.
    let dir = temp_dir("record-shared-accessor");
    let baked = dir.join("baked.glb");
    bake(&sphere(&dir), &baked, &[]);
    let (mut j, bin) = load(&baked);
    let curv = attr(&j, "_CURVATURE");
    j["meshes"][0]["primitives"][0]["attributes"]["_USER"] = json!(curv);
    let shared = save(&dir, "shared.glb", &j, &bin);
    let user_before = values(&shared, "_USER");
    let out = dir.join("out.glb");
    bake(&shared, &out, &["--preset", "fast"]);
    assert_eq!(values(&out, "_USER"), user_before, "_USER was overwritten");
    let (oj, _) = load(&out);
    assert_ne!(attr(&oj, "_CURVATURE"), curv);
    assert_ne!(
        values(&out, "_CURVATURE"),
        user_before,
        "fast differs from balanced"
    );
}

#[test]
fn the_record_survives_renumbered_reordered_and_pruned_accessors() {
    let dir = temp_dir("record-rewrites");
    let input = sphere(&dir);
    let baked = dir.join("baked.glb");
    bake(&input, &baked, &["--principal"]);
    let (j, bin) = load(&baked);
    let n = j["accessors"].as_array().unwrap().len();
    let recorded = prim(&j)["extras"]["curvbake"]["accessor"].clone();
    let fresh_inspect = inspect(&baked);
    // `shader --scene` output, with the file name (in its header) taken out.
    let scene = |f: &Path| {
        let a = ["shader", "--lang", "glsl", "--scene", f.to_str().unwrap()];
        let s = curvbake(&a, &[]);
        assert!(s.status.success(), "{}", stderr(&s));
        String::from_utf8(s.stdout)
            .unwrap()
            .replace(f.to_str().unwrap(), "FILE")
    };
    let fresh_scene = scene(&baked);

    // Reversed order; an unused accessor inserted at the front (every index shifts).
    let mut rewrites: Vec<(&str, Value)> = Vec::new();
    let mut rev = j.clone();
    renumber_accessors(&mut rev, &(0..n).rev().collect::<Vec<_>>());
    rewrites.push(("reversed", rev));
    let mut shifted = j.clone();
    let mut acc = shifted["accessors"].as_array().unwrap().clone();
    acc.push(acc[0].clone()); // a copy nobody uses, then moved to the front
    shifted["accessors"] = Value::Array(acc);
    let mut order: Vec<usize> = vec![n];
    order.extend(0..n);
    renumber_accessors(&mut shifted, &order);
    rewrites.push(("shifted", shifted));
    // The attribute moved to a copy of its accessor at the end; the original pruned.
    let mut moved = j.clone();
    let curv = attr(&j, "_CURVATURE");
    let mut acc = moved["accessors"].as_array().unwrap().clone();
    acc.push(acc[curv].clone());
    moved["accessors"] = Value::Array(acc);
    moved["meshes"][0]["primitives"][0]["attributes"]["_CURVATURE"] = json!(n);
    let keep: Vec<usize> = (0..=n).filter(|&a| a != curv).collect();
    renumber_accessors(&mut moved, &keep);
    rewrites.push(("moved", moved));

    for (name, rj) in rewrites {
        assert_ne!(
            prim(&rj)["attributes"]["_CURVATURE"],
            recorded,
            "{name}: the rewrite moves the attribute away from the recorded index"
        );
        let file = save(&dir, &format!("{name}.glb"), &rj, &bin);
        // inspect finds the bake by name and shows the same record row
        let text = inspect(&file);
        assert!(!text.contains("stale"), "{name}: {text}");
        let rows = |t: &str| -> Vec<String> {
            t.split("curvature bakes")
                .nth(1)
                .unwrap()
                .lines()
                .map(str::to_string)
                .collect()
        };
        assert_eq!(rows(&text), rows(&fresh_inspect), "{name}");
        // shader --scene reads the rewritten file as the original
        assert_eq!(scene(&file), fresh_scene, "{name}");
        // a re-bake replaces the bake in place: same values, no new or orphaned accessor
        let out = dir.join(format!("{name}.out.glb"));
        let err = bake(&file, &out, &["--principal"]);
        assert!(!err.contains("does not match"), "{name}: {err}");
        let (oj, _) = load(&out);
        assert_eq!(
            values(&out, "_CURVATURE"),
            values(&baked, "_CURVATURE"),
            "{name}"
        );
        assert_eq!(
            values(&out, "_CURVATURE_PRINCIPAL"),
            values(&baked, "_CURVATURE_PRINCIPAL"),
            "{name}"
        );
        assert_eq!(
            oj["accessors"].as_array().unwrap().len(),
            rj["accessors"].as_array().unwrap().len(),
            "{name}: the re-bake reused curvbake's accessors"
        );
        assert_eq!(unreferenced(&oj), unreferenced(&rj), "{name}");
        assert_eq!(
            prim(&oj)["extras"]["curvbake"]["accessor"],
            json!(attr(&oj, "_CURVATURE"))
        );
    }
}

#[test]
fn a_record_whose_attribute_was_dropped_is_reported_stale_and_ignored() {
    // glTF-Transform prune drops an unused TEXCOORD_1 and keeps the primitive's extras.
    let dir = temp_dir("record-dropped");
    let baked = dir.join("baked.glb");
    bake(&sphere(&dir), &baked, &["--pack", "texcoord:1"]);
    let (mut j, bin) = load(&baked);
    let uv1 = attr(&j, "TEXCOORD_1");
    j["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .shift_remove("TEXCOORD_1");
    let keep: Vec<usize> = (0..j["accessors"].as_array().unwrap().len())
        .filter(|&a| a != uv1)
        .collect();
    renumber_accessors(&mut j, &keep);
    let pruned = save(&dir, "pruned.glb", &j, &bin);
    let text = inspect(&pruned);
    assert!(
        !text.contains("curvature bakes") && text.contains("stale curvature records"),
        "{text}"
    );
    assert!(
        text.contains("mesh 0 prim 0: TEXCOORD_1 is missing"),
        "{text}"
    );
    // A re-bake notes and ignores it, and bakes afresh.
    let out = dir.join("out.glb");
    let err = bake(&pruned, &out, &["--pack", "texcoord:1"]);
    assert!(
        err.contains("TEXCOORD_1 is missing") && err.contains("ignored"),
        "{err}"
    );
    assert!(!inspect(&out).contains("stale"));
    assert_eq!(values(&out, "TEXCOORD_1"), values(&baked, "TEXCOORD_1"));
    // shader --scene is unaffected
    let s = curvbake(
        &[
            "shader",
            "--lang",
            "wgsl",
            "--scene",
            pruned.to_str().unwrap(),
        ],
        &[],
    );
    assert!(s.status.success(), "{}", stderr(&s));
}

#[test]
fn re_bakes_leave_no_unreferenced_accessor_or_buffer_view() {
    let dir = temp_dir("record-orphans");
    let sphere = sphere(&dir);
    let morph = dir.join("morph.glb");
    std::fs::write(&morph, morph_sphere().glb()).unwrap();
    let shared = dir.join("shared.glb");
    std::fs::write(&shared, multi_primitive().glb()).unwrap();
    let chains: Vec<(&Path, Vec<Vec<&str>>)> = vec![
        (&sphere, vec![vec![], vec![], vec!["--preset", "fast"]]),
        (
            &sphere,
            vec![
                vec!["--principal"],
                vec![],
                vec!["--pack", "texcoord:1"],
                vec![],
            ],
        ),
        (
            &sphere,
            vec![vec!["--pack", "color:r"], vec!["--pack", "color:g"], vec![]],
        ),
        (
            &sphere,
            vec![
                vec!["--pack", "portable", "--normalize", "bbox"],
                vec!["--pack", "color1", "--normalize", "bbox"],
                vec!["--pack", "portable", "--normalize", "bbox"],
                vec![],
            ],
        ),
        (
            &morph,
            vec![
                vec!["--morph-targets", "--principal"],
                vec![],
                vec!["--morph-targets"],
            ],
        ),
        (
            &shared,
            vec![vec!["--principal"], vec!["--attribute", "_CURV"], vec![]],
        ),
    ];
    for (c, (input, steps)) in chains.into_iter().enumerate() {
        let (j0, _) = load(input);
        assert_eq!(
            unreferenced(&j0),
            (vec![], vec![]),
            "chain {c}: clean input"
        );
        let mut cur = input.to_path_buf();
        for (s, flags) in steps.iter().enumerate() {
            let out = dir.join(format!("c{c}s{s}.glb"));
            bake(&cur, &out, flags);
            let (j, _) = load(&out);
            assert_eq!(
                unreferenced(&j),
                (vec![], vec![]),
                "chain {c} step {s} {flags:?}: {}",
                serde_json::to_string(&j["meshes"]).unwrap()
            );
            cur = out;
        }
    }
}

#[test]
fn an_unknown_extension_keeps_unused_accessors_in_place_with_a_note() {
    // Removing an accessor renumbers the others; an extension curvbake does not know might
    // hold accessor indices, so there the unused accessor is left (and said so).
    let dir = temp_dir("record-unknown-extension");
    let input = dir.join("ext.glb");
    let mut b = seam_split_sphere(true);
    b.json["extensionsUsed"] = json!(["EXT_curvbake_test_unknown"]);
    std::fs::write(&input, b.glb()).unwrap();
    let first = dir.join("first.glb");
    bake(&input, &first, &["--principal"]);
    let out = dir.join("out.glb");
    let err = bake(&first, &out, &[]);
    assert!(
        err.contains(
            "no longer used; left in place because the asset uses EXT_curvbake_test_unknown"
        ),
        "{err}"
    );
    let (oj, _) = load(&out);
    let (fj, _) = load(&first);
    assert_eq!(oj["accessors"], fj["accessors"], "nothing renumbered");
    assert!(prim(&oj)["attributes"]
        .get("_CURVATURE_PRINCIPAL")
        .is_none());
}

#[test]
fn portable_and_color1_records_verify_after_renumbering() {
    let dir = temp_dir("record-portable");
    for pack in ["portable", "color1"] {
        let baked = dir.join(format!("{pack}.glb"));
        bake(
            &sphere(&dir),
            &baked,
            &["--pack", pack, "--normalize", "bbox"],
        );
        let (mut j, bin) = load(&baked);
        let n = j["accessors"].as_array().unwrap().len();
        renumber_accessors(&mut j, &(0..n).rev().collect::<Vec<_>>());
        let file = save(&dir, &format!("{pack}.rev.glb"), &j, &bin);
        let text = inspect(&file);
        assert!(
            text.contains("curvature bakes") && !text.contains("stale"),
            "{pack}: {text}"
        );
        let out = dir.join(format!("{pack}.out.glb"));
        let err = bake(&file, &out, &["--pack", pack, "--normalize", "bbox"]);
        assert!(!err.contains("does not match"), "{pack}: {err}");
        let (oj, _) = load(&out);
        assert_eq!(
            oj["accessors"].as_array().unwrap().len(),
            n,
            "{pack}: slots reused"
        );
        assert_eq!(unreferenced(&oj), (vec![], vec![]), "{pack}");
    }
}

#[test]
fn recorded_options_keep_the_schema_layout_for_every_method_and_read_back() {
    // The `options` object is written from the typed options through the curvature types'
    // own serde forms; its bytes are the schema's (key order, number forms) for every method,
    // and records of that form read back (a degree or ring count the types cannot hold is
    // refused, so the record is reported stale).
    use curvbake::bake::record::RecordedOptions;
    use curvbake::curvature::{CotanOptions, Degree, Method, Neighborhood, Options, Preset};
    let cotan = |p: Preset| {
        let m = p.options().method.summary();
        Options {
            method: Method::Cotan(CotanOptions {
                fallback: m.fit,
                smoothing: m.smoothing,
            }),
            ..p.options()
        }
    };
    let auto_fixed = Options {
        method: Preset::Auto.options().method.with_fixed(
            Some(Neighborhood::RadiusEdges(2.5)),
            Some(Degree::Three),
            Some(4),
        ),
        clamp_percentile: Some(1.0),
        ..Options::default()
    };
    let rest = r#""gaussian_weights":false,"refit":false,"smoothing":{"iterations":0,"step":0.5,"robust":false},"clamp_percentile":null,"offset":false,"weld_tolerance":0.0}"#;
    let cases = [
        (
            Options::default(),
            0.0,
            format!(r#"{{"method":"quadric","degree":2,"neighborhood":{{"rings":2}},{rest}"#),
        ),
        (
            Preset::Accurate.options(),
            0.0,
            r#"{"method":"quadric","degree":4,"neighborhood":{"rings":3},"gaussian_weights":true,"refit":false,"smoothing":{"iterations":0,"step":0.5,"robust":false},"clamp_percentile":null,"offset":false,"weld_tolerance":0.0}"#.to_string(),
        ),
        (
            auto_fixed,
            1e-4,
            r#"{"method":"quadric","degree":3,"neighborhood":{"radius_edges":2.5},"gaussian_weights":false,"refit":false,"smoothing":{"iterations":4,"step":0.5,"robust":false},"clamp_percentile":1.0,"offset":false,"weld_tolerance":0.0001}"#.to_string(),
        ),
        (
            cotan(Preset::Balanced),
            0.0,
            r#"{"method":"cotan","degree":2,"neighborhood":{"rings":2},"gaussian_weights":false,"refit":false,"smoothing":{"iterations":15,"step":0.5,"robust":false},"clamp_percentile":null,"offset":false,"weld_tolerance":0.0}"#.to_string(),
        ),
    ];
    for (opts, tol, want) in cases {
        let j = curvbake::bake::options_json(&opts, tol);
        assert_eq!(serde_json::to_string(&j).unwrap(), want, "{opts:?}");
        let back: RecordedOptions = serde_json::from_str(&want).unwrap();
        assert_eq!(back, RecordedOptions::new(&opts, tol));
    }
    let base = format!(r#"{{"method":"quadric","degree":2,"neighborhood":{{"rings":2}},{rest}"#);
    for bad in [
        base.replace(r#""degree":2"#, r#""degree":5"#),
        base.replace(r#"{"rings":2}"#, r#"{"rings":0}"#),
        base.replace(r#""quadric""#, r#""jet""#),
    ] {
        assert!(
            serde_json::from_str::<RecordedOptions>(&bad).is_err(),
            "{bad}"
        );
    }
}
