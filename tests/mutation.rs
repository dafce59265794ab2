//! Structure-aware mutation test: the project's own fixtures (fixtures/**, plus an external
//! `.bin` variant and curvbake's own baked outputs, so the re-bake path is hit too), mutated
//! by a seeded mutator that knows their structure — glTF JSON fields (counts, offsets,
//! strides, component types, indices, URIs, NaN/Inf, missing or mistyped fields, deep
//! nesting), GLB chunk headers and bytes, OBJ and MTL lines — and run through the real binary
//! (`bake` with varied options, and `inspect`). For every case:
//! - the process exits 0 or 1 (never a panic's 101, never a signal) within the time limit;
//! - exit 1 prints exactly one line on stderr, `curvbake: error: ...`, naming the input file,
//!   and leaves the folder exactly as it was (no output, no temporary file);
//! - exit 0 of a bake leaves an output that `curvbake inspect` reads back;
//! - the input and every file beside it are unchanged;
//! - every tenth successful bake's output has no glTF-Validator error its input did not have
//!   (the npm package in tests/node; skipped without node unless `CURVBAKE_REQUIRE_ALL=1`);
//!   a meshopt input is also judged by a decoded re-export (see tests/node/validate-pairs.mjs).
//!
//! About one case in seven is a batch of several mutated inputs (see [`batch_case`] for what
//! it must keep).
//!
//! `CURVBAKE_MUTATION_CASES` (default 2000), `CURVBAKE_MUTATION_SEED` (default 8) and
//! `CURVBAKE_MUTATION_VALIDATE_EVERY` (default 10) set the run; failing inputs are kept under `target/mutation-failures/` with the command to rerun.
//! `CURVBAKE_TEST_BIN` runs another build of the binary.

mod common;

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const CASE_LIMIT: Duration = Duration::from_secs(10);

fn bin() -> String {
    std::env::var("CURVBAKE_TEST_BIN").unwrap_or_else(|_| env!("CARGO_BIN_EXE_curvbake").into())
}

/// SplitMix64: small, seedable, the same on every platform.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
}

/// One seed input: its file name and the files of its folder (the input first).
#[derive(Clone)]
struct Seed {
    files: Vec<(String, Vec<u8>)>,
}

impl Seed {
    fn name(&self) -> &str {
        &self.files[0].0
    }
}

fn glb_split(b: &[u8]) -> Option<(Value, Vec<u8>)> {
    if b.len() < 20 || &b[0..4] != b"glTF" {
        return None;
    }
    let jl = u32::from_le_bytes(b[12..16].try_into().ok()?) as usize;
    let json = serde_json::from_slice(b.get(20..20 + jl)?).ok()?;
    let rest = b.get(20 + jl..)?;
    let bin = if rest.len() >= 8 {
        rest[8..].to_vec()
    } else {
        Vec::new()
    };
    Some((json, bin))
}

fn glb_join(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while b.len() % 4 != 0 {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if !b.is_empty() {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&b);
    }
    out
}

/// The fixtures, an external-.bin variant, and baked outputs (for the re-bake path).
fn seeds(work: &Path) -> Vec<Seed> {
    let mut out = Vec::new();
    for sub in [
        "fixtures/generated",
        "fixtures/gltf-samples",
        "fixtures/real-meshes",
    ] {
        let mut names: Vec<PathBuf> = std::fs::read_dir(common::root(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("glb" | "gltf" | "obj")
                )
            })
            .collect();
        names.sort();
        for p in names {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            out.push(Seed {
                files: vec![(name, std::fs::read(&p).unwrap())],
            });
        }
    }
    // welded_sphere as .gltf + external m.bin (file URIs get mutated too).
    let (mut j, bin_bytes) =
        glb_split(&std::fs::read(common::root("fixtures/generated/welded_sphere.glb")).unwrap())
            .unwrap();
    j["buffers"][0]["uri"] = json!("m.bin");
    j["images"] = json!([{"uri": "tex.png"}]);
    out.push(Seed {
        files: vec![
            (
                "external.gltf".into(),
                serde_json::to_vec_pretty(&j).unwrap(),
            ),
            ("m.bin".into(), bin_bytes),
            ("tex.png".into(), b"\x89PNG not really".to_vec()),
        ],
    });
    // An OBJ with a material library (MTL lines get mutated too).
    let cube_obj = "mtllib m.mtl\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        vt 0 0\nvt 1 0\nvt 1 1\nusemtl red\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nusemtl blue\nf 1 2 6\nf 1 6 5\n\
        f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
    let cube_mtl =
        "newmtl red\nKa 0.1 0.1 0.1\nKd 0.8 0.1 0.1\nKs 0.5 0.5 0.5\nNs 32\nd 1\nillum 2\n\
        map_Kd tex.png\nnewmtl blue\nKd 0.1 0.1 0.8\nKe 0 0 0\n";
    out.push(Seed {
        files: vec![
            ("cube.obj".into(), cube_obj.as_bytes().to_vec()),
            ("m.mtl".into(), cube_mtl.as_bytes().to_vec()),
            ("tex.png".into(), b"\x89PNG not really".to_vec()),
        ],
    });
    // Baked outputs: records, principal attributes, morph deltas, colour packing.
    for (src, args) in [
        (
            "fixtures/generated/multi_primitive.glb",
            vec!["--principal"],
        ),
        (
            "fixtures/generated/morph_sphere.gltf",
            vec!["--morph-targets"],
        ),
        (
            "fixtures/generated/seam_split_sphere.glb",
            vec!["--pack", "color:g"],
        ),
    ] {
        let out_path = work.join("baked-seed.glb");
        let o = Command::new(bin())
            .args([
                "bake",
                common::root(src).to_str().unwrap(),
                "-o",
                out_path.to_str().unwrap(),
                "-q",
            ])
            .args(&args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let name = format!(
            "baked_{}",
            Path::new(src).file_stem().unwrap().to_string_lossy()
        );
        out.push(Seed {
            files: vec![(format!("{name}.glb"), std::fs::read(&out_path).unwrap())],
        });
    }
    out
}

const KEYS: &[&str] = &[
    "count",
    "byteOffset",
    "byteStride",
    "byteLength",
    "componentType",
    "type",
    "bufferView",
    "buffer",
    "indices",
    "POSITION",
    "NORMAL",
    "TEXCOORD_0",
    "COLOR_0",
    "_CURVATURE",
    "mode",
    "uri",
    "sparse",
    "targets",
    "extras",
    "attributes",
    "normalized",
    "material",
    "mesh",
    "nodes",
    "scale",
    "matrix",
    "accessor",
    "curvbake",
    "values",
    "min",
    "max",
    "weights",
];

fn interesting_number(r: &mut Rng, orig: Option<f64>) -> Value {
    let o = orig.unwrap_or(1.0);
    match r.below(22) {
        0 => json!(0),
        1 => json!(1),
        2 => json!(-1),
        3 => json!(2),
        4 => json!(3),
        5 => json!(255),
        6 => json!(65535),
        7 => json!(65536),
        8 => json!(2147483647u64),
        9 => json!(4294967295u64),
        10 => json!(4294967296u64),
        11 => json!(9007199254740993u64),
        12 => json!(1e308),
        13 => json!(-1e308),
        14 => json!(0.5),
        15 => json!(o + 1.0),
        16 => json!(o - 1.0),
        17 => json!(o * 2.0),
        18 => json!((o / 2.0).floor()),
        19 => json!(*r.pick(&[5120, 5121, 5122, 5123, 5125, 5126, 5130, 0])),
        20 => json!(r.below(8)),
        _ => json!(*r.pick(&[34962.0, 34963.0, 4.0, 252.0, 256.0, 1e-300, 3.4e38])),
    }
}

fn interesting_string(r: &mut Rng) -> Value {
    let long = "x".repeat(70_000);
    json!(match r.below(16) {
        0 => "../m.bin",
        1 => "/etc/passwd",
        2 => "data:application/octet-stream;base64,AAAA",
        3 => "data:application/octet-stream;base64,!!!",
        4 => "data:,",
        5 => "m.bin",
        6 => "tex.png",
        7 => "a\nb\r\u{1b}[2J.bin",
        8 => "%zz",
        9 => "https://example.com/x.bin",
        10 => "MAT4",
        11 => "VEC3",
        12 => "SCALAR",
        13 => "VEC5",
        14 => "out.glb",
        _ => return json!(long),
    })
}

/// Every path (object keys / array indices) in `v`, depth-first, up to a limit.
fn paths(v: &Value, prefix: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    if out.len() > 20_000 || prefix.len() > 12 {
        return;
    }
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                prefix.push(json!(k));
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            // Long arrays (matrices, min/max, many nodes) are sampled.
            for (i, x) in a.iter().enumerate().take(64) {
                prefix.push(json!(i));
                paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    let mut cur = v;
    for p in path {
        cur = match p {
            Value::String(k) => &mut cur[k.as_str()],
            Value::Number(n) => &mut cur[n.as_u64().unwrap() as usize],
            _ => unreachable!(),
        };
    }
    cur
}

/// Tokens serde_json cannot hold, swapped in textually.
const BAD_NUMBERS: &[&str] = &[
    "NaN",
    "Infinity",
    "-Infinity",
    "1e999",
    "-1e999",
    "1e-999",
    "-0",
    "01",
];

/// Mutates glTF JSON once or a few times; returns the text (which may no longer parse).
fn mutate_json(r: &mut Rng, mut j: Value) -> Vec<u8> {
    let mut textual: Option<&str> = None;
    let mut deep: Option<String> = None;
    for _ in 0..1 + r.below(3) {
        let mut all = Vec::new();
        paths(&j, &mut Vec::new(), &mut all);
        // Prefer paths that end in a field the readers care about.
        let wanted: Vec<&Vec<Value>> = all
            .iter()
            .filter(|p| {
                p.last()
                    .and_then(Value::as_str)
                    .is_some_and(|k| KEYS.contains(&k))
            })
            .collect();
        let path = if !wanted.is_empty() && r.chance(70) {
            (*r.pick(&wanted)).clone()
        } else {
            r.pick(&all).clone()
        };
        let node = at(&mut j, &path);
        match r.below(10) {
            0..=2 => *node = interesting_number(r, node.as_f64()),
            3 => *node = interesting_string(r),
            4 => {
                *node = match r.below(6) {
                    0 => Value::Null,
                    1 => json!(true),
                    2 => json!([]),
                    3 => json!({}),
                    4 => json!("0"),
                    _ => json!([0, 1, 2]),
                }
            }
            5 => {
                // Remove a field of the enclosing object (or this node's own field).
                if let Some(m) = node.as_object_mut() {
                    let keys: Vec<String> = m.keys().cloned().collect();
                    if !keys.is_empty() {
                        m.shift_remove(r.pick(&keys).as_str());
                    }
                } else if path.len() > 1 {
                    let last = path.last().unwrap().clone();
                    let parent = at(&mut j, &path[..path.len() - 1]);
                    match (parent, last) {
                        (Value::Object(m), Value::String(k)) => {
                            m.shift_remove(k.as_str());
                        }
                        (Value::Array(a), Value::Number(n)) => {
                            let i = n.as_u64().unwrap() as usize;
                            if i < a.len() {
                                a.remove(i);
                            }
                        }
                        _ => {}
                    }
                }
            }
            6 => {
                if let Some(m) = node.as_object_mut() {
                    let k = *r.pick(KEYS);
                    let v = if r.chance(70) {
                        interesting_number(r, None)
                    } else {
                        interesting_string(r)
                    };
                    m.insert(k.into(), v);
                } else if let Some(a) = node.as_array_mut() {
                    if !a.is_empty() {
                        let x = a[r.below(a.len())].clone();
                        let many = if r.chance(10) { 3000 } else { 3 };
                        for _ in 0..1 + r.below(many) {
                            a.push(x.clone());
                        }
                    }
                }
            }
            7 => {
                // Deep nesting, spliced in as text (a deep Value would only test serde).
                let depth = *r.pick(&[20, 127, 129, 100_000]);
                let (open, close) = if r.chance(50) {
                    ("[", "]")
                } else {
                    ("{\"a\":", "}")
                };
                deep = Some(format!("{}1{}", open.repeat(depth), close.repeat(depth)));
                *node = json!("__DEEP__");
            }
            8 => {
                *node = json!("__BAD_NUMBER__");
                textual = Some(*r.pick(BAD_NUMBERS));
            }
            _ => {
                if let Some(a) = node.as_array_mut() {
                    match r.below(3) {
                        0 => a.truncate(r.below(a.len() + 1)),
                        1 => a.reverse(),
                        _ => a.clear(),
                    }
                } else {
                    *node = interesting_number(r, node.as_f64());
                }
            }
        }
    }
    let mut text = serde_json::to_vec(&j).unwrap();
    if let Some(tok) = textual {
        let s = String::from_utf8(text)
            .unwrap()
            .replace("\"__BAD_NUMBER__\"", tok);
        text = s.into_bytes();
    }
    if let Some(d) = deep {
        let s = String::from_utf8(text).unwrap().replace("\"__DEEP__\"", &d);
        text = s.into_bytes();
    }
    text
}

fn mutate_bytes(r: &mut Rng, b: &mut Vec<u8>) {
    if b.is_empty() {
        return;
    }
    match r.below(5) {
        0 => b.truncate(r.below(b.len())),
        1 => {
            for _ in 0..1 + r.below(8) {
                let i = r.below(b.len());
                b[i] = r.next() as u8;
            }
        }
        2 => {
            // A float-sized word set to NaN / Inf / huge / subnormal.
            let i = r.below(b.len() / 4) * 4;
            let v: f32 = *r.pick(&[f32::NAN, f32::INFINITY, f32::MAX, 1e-44, -0.0, 3e38]);
            if i + 4 <= b.len() {
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        3 => b.extend((0..r.below(64)).map(|_| r.next() as u8)),
        _ => {
            let i = r.below(b.len() / 4) * 4;
            let v: u32 = *r.pick(&[0, 1, 0xFFFF, 0xFFFF_FFFF, 0x8000_0000, 4096]);
            if i + 4 <= b.len() {
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
    }
}

fn mutate_glb(r: &mut Rng, b: &[u8]) -> Vec<u8> {
    let (j, mut bin) = glb_split(b).unwrap();
    match r.below(10) {
        0..=4 => glb_join(&mutate_json(r, j), &bin),
        5 | 6 => {
            mutate_bytes(r, &mut bin);
            glb_join(&serde_json::to_vec(&j).unwrap(), &bin)
        }
        _ => {
            // Container header fields: magic, version, total length, chunk lengths and types.
            let mut out = b.to_vec();
            let jl = u32::from_le_bytes(out[12..16].try_into().unwrap()) as usize;
            let fields = [0usize, 4, 8, 12, 16, 20 + jl, 24 + jl];
            let f = *r.pick(&fields);
            if f + 4 <= out.len() {
                let orig = u32::from_le_bytes(out[f..f + 4].try_into().unwrap());
                let v = match r.below(6) {
                    0 => 0,
                    1 => u32::MAX,
                    2 => orig.wrapping_add(1 + r.below(8) as u32),
                    3 => orig.wrapping_sub(1 + r.below(8) as u32),
                    4 => 0x004E_4942, // BIN
                    _ => 0x4E4F_534A, // JSON
                };
                out[f..f + 4].copy_from_slice(&v.to_le_bytes());
            }
            out
        }
    }
}

fn mutate_obj(r: &mut Rng, b: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(b);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let nv = lines.iter().filter(|l| l.starts_with("v ")).count().max(1);
    for _ in 0..1 + r.below(4) {
        if lines.is_empty() {
            lines.push("v 0 0 0".into());
        }
        let i = r.below(lines.len());
        match r.below(9) {
            0 => {
                lines.remove(i);
            }
            1 => {
                let l = lines[i].clone();
                lines.insert(r.below(lines.len() + 1), l);
            }
            2 => {
                // A number replaced by a hostile one.
                let bad = *r.pick(&[
                    "nan",
                    "inf",
                    "-inf",
                    "1e39",
                    "-0",
                    "1e-45",
                    "99999999999",
                    "0",
                    "-99999",
                    "1e308",
                    "0x10",
                    "",
                ]);
                let mut toks: Vec<String> =
                    lines[i].split_whitespace().map(str::to_string).collect();
                if toks.len() > 1 {
                    let k = 1 + r.below(toks.len() - 1);
                    let t = &mut toks[k];
                    *t = if t.contains('/') && r.chance(50) {
                        t.split('/').map(|_| bad).collect::<Vec<_>>().join("/")
                    } else {
                        bad.to_string()
                    };
                    lines[i] = toks.join(" ");
                }
            }
            3 => {
                // A face with many corners, possibly out of range or repeated.
                let n = *r.pick(&[3, 4, 7, 100, 2000]);
                let f: Vec<String> = (0..n)
                    .map(|_| match r.below(10) {
                        0 => "0".to_string(),
                        1 => format!("-{}", 1 + r.below(nv + 2)),
                        2 => (nv + 1 + r.below(5)).to_string(),
                        _ => (1 + r.below(nv)).to_string(),
                    })
                    .collect();
                lines.insert(i, format!("f {}", f.join(" ")));
            }
            4 => lines.insert(
                i,
                r.pick(&[
                    "mtllib ../../etc/passwd",
                    "mtllib missing.mtl",
                    "mtllib /dev/zero",
                    "usemtl nothing",
                    "l 1 2 3",
                    "p 1",
                    "g",
                    "s off",
                    "vt nan nan",
                    "vn 0 0 0",
                ])
                .to_string(),
            ),
            5 => lines.insert(i, format!("o {}", "n".repeat(*r.pick(&[1, 70_000])))),
            6 => {
                let cut = r.below(lines[i].len() + 1);
                lines[i] = lines[i].chars().take(cut).collect();
            }
            7 => {
                let tail = *r.pick(&["\0", "\r", "\u{1b}[2J", " \u{202e}", " 1 2 3 4"]);
                lines[i].push_str(tail)
            }
            _ => lines.insert(
                i,
                format!(
                    "v {} {} {}",
                    r.next() as f32 as f64 * 1e-30,
                    f32::MAX,
                    1e-44
                ),
            ),
        }
    }
    let mut out = lines.join("\n").into_bytes();
    out.push(b'\n');
    out
}

fn mutate(r: &mut Rng, seed: &Seed) -> Vec<(String, Vec<u8>)> {
    let mut files = seed.files.clone();
    let (name, bytes) = files[0].clone();
    files[0].1 = if name.ends_with(".glb") {
        mutate_glb(r, &bytes)
    } else if name.ends_with(".gltf") {
        if r.chance(85) {
            mutate_json(r, serde_json::from_slice(&bytes).unwrap())
        } else {
            let mut b = bytes.clone();
            mutate_bytes(r, &mut b);
            b
        }
    } else {
        mutate_obj(r, &bytes)
    };
    // Sometimes the side files (external .bin, .mtl) are damaged instead/as well.
    if files.len() > 1 && files[1].0.ends_with(".mtl") && r.chance(60) {
        files[1].1 = mutate_mtl(r, &files[1].1);
    } else if files.len() > 1 && r.chance(25) {
        mutate_bytes(r, &mut files[1].1);
    }
    files
}

/// MTL lines: colour statements with too few or hostile numbers, bad scalars, texture paths
/// out of the folder or onto devices, huge or non-UTF-8 names, cut and repeated lines.
fn mutate_mtl(r: &mut Rng, b: &[u8]) -> Vec<u8> {
    let mut lines: Vec<Vec<u8>> = b.split(|&c| c == b'\n').map(<[u8]>::to_vec).collect();
    for _ in 0..1 + r.below(4) {
        if lines.is_empty() {
            lines.push(b"newmtl m".to_vec());
        }
        let i = r.below(lines.len());
        match r.below(7) {
            0 => {
                let key = *r.pick(&["Kd", "Ka", "Ks", "Ke", "Tf"]);
                let args = *r.pick(&[
                    "",
                    " 1",
                    " 0.5 0.5",
                    " nan nan nan",
                    " 1e39 0 0",
                    " -1 2 3",
                    " x y z",
                    " 1 2 3 4 5",
                ]);
                lines.insert(i, format!("{key}{args}").into_bytes());
            }
            1 => {
                let l = *r.pick(&["Ns", "Ni", "d", "Tr", "illum", "sharpness"]);
                let v = *r.pick(&["", " abc", " nan", " -1", " 99999999999999999999", " 1e309"]);
                lines.insert(i, format!("{l}{v}").into_bytes());
            }
            2 => {
                let key = *r.pick(&["map_Kd", "map_Ks", "map_Bump", "bump", "map_d", "disp"]);
                let path = *r.pick(&[
                    "../../etc/passwd",
                    "/dev/zero",
                    "missing.png",
                    "tex.png",
                    "-bm 1 tex.png",
                    "",
                ]);
                lines.insert(i, format!("{key} {path}").into_bytes());
            }
            3 => {
                let name = match r.below(3) {
                    0 => "n".repeat(70_000).into_bytes(),
                    1 => b"caf\xe9".to_vec(),
                    _ => b"red".to_vec(),
                };
                let mut l = b"newmtl ".to_vec();
                l.extend(name);
                lines.insert(i, l);
            }
            4 => {
                let cut = r.below(lines[i].len() + 1);
                lines[i].truncate(cut);
            }
            5 => {
                let l = lines[i].clone();
                lines.insert(r.below(lines.len() + 1), l);
            }
            _ => {
                lines.remove(i);
            }
        }
    }
    lines.join(&b'\n')
}

fn listing(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut m = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        let key = e.file_name().to_string_lossy().into_owned();
        let v = if p.is_file() {
            std::fs::read(&p).unwrap()
        } else {
            b"<dir>".to_vec()
        };
        m.insert(key, v);
    }
    m
}

/// Runs one command with the deadline; (exit code or None for a signal/timeout, stderr,
/// elapsed, timed out).
fn run_case(dir: &Path, args: &[String]) -> (Option<i32>, String, Duration, bool) {
    let r = run_capturing(dir, args);
    (r.code, r.stderr, r.took, r.timed_out)
}

/// What one run of the binary did.
struct Ran {
    /// The exit code, None for a signal or a timeout.
    code: Option<i32>,
    stdout: Vec<u8>,
    stderr: String,
    took: Duration,
    timed_out: bool,
}

/// Runs one command in `dir` with the deadline, capturing stdout and stderr.
fn run_capturing(dir: &Path, args: &[String]) -> Ran {
    let start = Instant::now();
    let mut child = Command::new(bin())
        .args(args)
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let drain = |mut pipe: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = pipe.read_to_end(&mut v);
            v
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    let (status, timed_out) = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break (st, false);
        }
        if start.elapsed() > CASE_LIMIT {
            let _ = child.kill();
            break (child.wait().unwrap(), true);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stdout = out.join().unwrap();
    let stderr = String::from_utf8_lossy(&err.join().unwrap()).into_owned();
    Ran {
        code: status.code().filter(|_| !timed_out),
        stdout,
        stderr,
        took: start.elapsed(),
        timed_out,
    }
}

/// Every this many cases (`CURVBAKE_MUTATION_VALIDATE_EVERY`, default 10), a successful
/// bake's output is also run through glTF-Validator.
fn validate_every() -> usize {
    std::env::var("CURVBAKE_MUTATION_VALIDATE_EVERY")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&k| k > 0)
        .unwrap_or(10)
}

/// (input, output) pairs kept for the validator.
static VALIDATE: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Runs glTF-Validator (the npm package in tests/node) over the kept pairs; returns the
/// outputs with an error their input did not have. `None` when node or the package is missing
/// (a failure under `CURVBAKE_REQUIRE_ALL=1`).
fn validate_sample(work: &Path) -> Option<Vec<String>> {
    let pairs = VALIDATE.lock().unwrap().clone();
    let node_dir = common::root("tests/node");
    let missing = !node_dir.join("node_modules/gltf-validator").exists()
        || Command::new("node").arg("--version").output().is_err();
    if missing {
        assert!(
            std::env::var("CURVBAKE_REQUIRE_ALL").as_deref() != Ok("1"),
            "node or tests/node/node_modules/gltf-validator is missing (CURVBAKE_REQUIRE_ALL=1)"
        );
        return None;
    }
    let list: Vec<Value> = pairs
        .iter()
        .map(|(i, o)| json!({"input": i, "output": o}))
        .collect();
    let file = work.join("validate-pairs.json");
    std::fs::write(&file, serde_json::to_vec(&list).unwrap()).unwrap();
    let o = Command::new("node")
        .arg(node_dir.join("validate-pairs.mjs"))
        .arg(&file)
        .current_dir(&node_dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "validator: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut bad = Vec::new();
    // Error codes over the sample: inherited from the input / introduced by the bake.
    let (mut kept, mut fresh) = (BTreeMap::<String, usize>::new(), BTreeMap::new());
    let code = |e: &Value| {
        e.as_str()
            .unwrap_or("")
            .split(' ')
            .next()
            .unwrap_or("")
            .to_string()
    };
    let (mut checked, mut reexported) = (0, 0);
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        checked += 1;
        reexported += usize::from(v["reexported"] == true);
        for (list, tally) in [("kept", &mut kept), ("fresh", &mut fresh)] {
            for e in v[list].as_array().into_iter().flatten() {
                *tally.entry(code(e)).or_insert(0) += 1;
            }
        }
        if v["fresh"].as_array().is_some_and(|f| !f.is_empty()) {
            // Kept with its input for reproduction, like the other failures.
            let out = PathBuf::from(v["output"].as_str().unwrap_or_default());
            // The case's folder under work/validate (a batch's output is in its out/).
            let validate = work.join("validate");
            let case = out
                .strip_prefix(&validate)
                .ok()
                .and_then(|r| r.components().next())
                .map_or(validate.clone(), |c| validate.join(c));
            let keep = failure_dir().join(format!(
                "validator-{}",
                case.file_name().unwrap_or_default().to_string_lossy()
            ));
            let _ = std::fs::remove_dir_all(&keep);
            copy_tree(&case, &keep);
            let all = v["fresh"].as_array().cloned().unwrap_or_default();
            let first: Vec<&str> = all.iter().take(3).filter_map(Value::as_str).collect();
            bad.push(format!(
                "{}: {} new errors: {}",
                keep.display(),
                all.len(),
                first.join("; ")
            ));
        }
    }
    eprintln!(
        "mutation: glTF-Validator over {} sampled outputs ({checked} with a readable input, \
         {reexported} meshopt inputs judged by a decoded re-export): {} with new errors; errors inherited from the input: {kept:?}; new: {fresh:?}",
        pairs.len(),
        bad.len()
    );
    Some(bad)
}

/// Where failing cases are kept for reproduction.
fn failure_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mutation-failures")
}

/// Outcome counters: [bake ok, bake refused, inspect ok, inspect refused, batches, batch
/// files baked, batch files failed].
static OUTCOMES: [AtomicUsize; 7] = [const { AtomicUsize::new(0) }; 7];

/// Adds up to two bake options (each flag once, never a usage clash) and `--preset fast` unless
/// a preset was picked; a batch gets batch options instead of `--report`.
fn add_bake_options(r: &mut Rng, args: &mut Vec<String>, batch: bool) {
    let opts: &[&[&str]] = &[
        &[],
        &["--preset", "fast"],
        &["--principal"],
        &["--morph-targets"],
        &["--pack", "color:r"],
        &["--pack", "texcoord:1"],
        &["--normalize", "bbox"],
        &["--method", "cotan"],
        &["--report", "r.json"],
        &["--weld-tolerance", "0.01"],
        &["--effects", "diffuse-gain"],
        &["--pack", "color1"],
        &["--pack", "portable"],
    ];
    let batch_opts: &[&[&str]] = &[
        &["--summary", "s.json"],
        &["--max-memory", "200M"],
        &["--shard", "0/1"],
        &["--same-scale"],
    ];
    for _ in 0..r.below(3) {
        let o = if batch && r.chance(40) {
            r.pick(batch_opts)
        } else {
            r.pick(opts)
        };
        // Each flag once; --morph-targets and colour packing is a usage error, and so is
        // --report in a batch.
        let clash = |a: &str| {
            args.iter().any(|x| x == a)
                || (a == "--pack" && args.iter().any(|x| x == "--morph-targets"))
                || (a == "--morph-targets" && args.iter().any(|x| x == "color:r"))
                || (batch && a == "--report")
        };
        if !o.is_empty() && !clash(o[0]) {
            args.extend(o.iter().map(|s| s.to_string()));
        }
    }
    if !args.iter().any(|a| a == "--preset") {
        args.extend(["--preset".into(), "fast".into()]); // keep cases quick
    }
}

/// The share of cases (percent) that bake several mutated inputs in one batch.
const BATCH_PERCENT: u64 = 15;

/// Every file under `dir` (relative path -> bytes), recursively.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, d: &Path, m: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(rd) = std::fs::read_dir(d) else {
            return;
        };
        for e in rd {
            let p = e.unwrap().path();
            let key = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                m.insert(key, b"<dir>".to_vec());
                walk(base, &p, m);
            } else {
                m.insert(key, std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

/// The file names a `.gltf` output references (buffers and images with a plain URI).
fn referenced_names(gltf: &Path) -> Vec<String> {
    let Ok(j) = serde_json::from_slice::<Value>(&std::fs::read(gltf).unwrap_or_default()) else {
        return Vec::new();
    };
    ["buffers", "images"]
        .iter()
        .filter_map(|k| j[*k].as_array())
        .flatten()
        .filter_map(|b| b["uri"].as_str())
        .filter(|u| !u.starts_with("data:"))
        .map(str::to_string)
        .collect()
}

/// A batch case: two to four distinct seeds, most of them mutated, each in its own folder
/// (`inK/`), given as a file, `./` spelling, folder or glob (sometimes twice under two
/// spellings), baked with `--out-dir out`. Beyond the single-file promises: the run exits 1
/// exactly when a file failed; the summary (stdout or `--summary`) lists every input once, as
/// ok with an output that inspects or failed with an error naming it; stderr is one error
/// line per failed file plus the count; the output folder holds the outputs of the files that
/// succeeded (and the files their `.gltf`s name), nothing else.
fn batch_case(i: usize, r: &mut Rng, seeds: &[Seed], work: &Path) -> Option<String> {
    let dir = work.join(format!("case-{i}"));
    std::fs::create_dir_all(&dir).unwrap();
    let stem = |s: &Seed| Path::new(s.name()).file_stem().unwrap().to_owned();
    let k = 2 + r.below(3);
    let mut picked: Vec<usize> = Vec::new();
    for _ in 0..50 {
        let c = r.below(seeds.len());
        if picked.len() < k && !picked.iter().any(|&p| stem(&seeds[p]) == stem(&seeds[c])) {
            picked.push(c);
        }
    }
    let mut args: Vec<String> = vec!["bake".into()];
    let mut written: Vec<(String, Vec<u8>)> = Vec::new();
    for (j, &s) in picked.iter().enumerate() {
        let files = if r.chance(80) {
            mutate(r, &seeds[s])
        } else {
            seeds[s].files.clone()
        };
        for (n, b) in files {
            let rel = format!("in{j}/{n}");
            std::fs::create_dir_all(dir.join(format!("in{j}"))).unwrap();
            std::fs::write(dir.join(&rel), &b).unwrap();
            written.push((rel, b));
        }
        let name = seeds[s].name();
        let spellings = [
            format!("in{j}/{name}"),
            format!("./in{j}/{name}"),
            format!("in{j}"),
            format!("in{j}/*"),
            format!("in{j}/./{name}"),
        ];
        args.push(r.pick(&spellings).clone());
        if r.chance(10) {
            args.push(r.pick(&spellings).clone());
        }
    }
    args.extend(["--out-dir".into(), "out".into(), "-q".into()]);
    add_bake_options(r, &mut args, true);
    let summary_file = args.iter().any(|a| a == "--summary");
    let before = tree(&dir);
    let ran = run_capturing(&dir, &args);
    let mut problems = Vec::new();
    if ran.timed_out {
        problems.push(format!("did not finish in {CASE_LIMIT:?}"));
    }
    let out_dir = dir.join("out");
    let mut after = tree(&dir);
    after.retain(|k, _| !k.starts_with("out") && k != "s.json");
    if after != before {
        problems.push("an input or a file beside it changed".into());
    }
    let lines: Vec<&str> = ran.stderr.lines().collect();
    match ran.code {
        Some(c @ (0 | 1)) => {
            let text = if summary_file {
                std::fs::read(dir.join("s.json")).unwrap_or_default()
            } else {
                ran.stdout.clone()
            };
            match serde_json::from_slice::<Value>(&text) {
                Ok(summary) => check_batch_summary(&summary, c, &lines, &dir, &picked, seeds)
                    .into_iter()
                    .for_each(|p| problems.push(p)),
                // The whole batch refused before any work: one line, no output.
                Err(_) if c == 1 => {
                    if lines.len() != 1 || !lines[0].starts_with("curvbake: error: ") {
                        problems.push(format!("no summary and {} stderr lines", lines.len()));
                    }
                    if !tree(&out_dir).is_empty() {
                        problems.push("no summary but outputs were written".into());
                    }
                }
                Err(e) => problems.push(format!("exit 0 without a summary: {e}")),
            }
            if i % validate_every() == 0 && problems.is_empty() {
                keep_batch_for_validation(i, &dir, work, &picked, seeds);
            }
        }
        other => problems.push(format!("exit {other:?} (panic or signal)")),
    }
    let _ = std::fs::remove_dir_all(&dir);
    if problems.is_empty() {
        return None;
    }
    let keep = failure_dir().join(format!("case-{i}"));
    let _ = std::fs::remove_dir_all(&keep);
    for (rel, b) in &written {
        let p = keep.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b).unwrap();
    }
    let short: String = ran.stderr.chars().take(600).collect();
    Some(format!(
        "batch case {i} ({:.1?}): {}\n    cd {} && curvbake {}\n    stderr: {short}",
        ran.took,
        problems.join("; "),
        keep.display(),
        args.join(" ")
    ))
}

/// The promises a batch's summary, stderr and output folder keep (see [`batch_case`]).
fn check_batch_summary(
    summary: &Value,
    code: i32,
    lines: &[&str],
    dir: &Path,
    picked: &[usize],
    seeds: &[Seed],
) -> Vec<String> {
    let mut problems = Vec::new();
    let files = summary["files"].as_array().cloned().unwrap_or_default();
    let n = |k: &str| summary[k].as_u64().unwrap_or(u64::MAX) as usize;
    let failed = files.iter().filter(|f| f["status"] == "failed").count();
    OUTCOMES[4].fetch_add(1, Ordering::Relaxed);
    OUTCOMES[5].fetch_add(files.len() - failed, Ordering::Relaxed);
    OUTCOMES[6].fetch_add(failed, Ordering::Relaxed);
    if n("inputs") != picked.len() || files.len() != picked.len() {
        problems.push(format!(
            "{} inputs, the summary lists {} ({} files)",
            picked.len(),
            n("inputs"),
            files.len()
        ));
    }
    if n("failed") != failed || n("ok") + failed != files.len() {
        problems.push("the summary's counts do not match its files".into());
    }
    if (code == 1) != (failed > 0) {
        problems.push(format!("exit {code} with {failed} failed files"));
    }
    let errors = lines
        .iter()
        .filter(|l| l.starts_with("curvbake: error: "))
        .count();
    if errors != failed + usize::from(failed > 0)
        || lines.iter().any(|l| !l.starts_with("curvbake: "))
    {
        problems.push(format!(
            "{} stderr lines ({errors} errors) for {failed} failed files",
            lines.len()
        ));
    }
    let mut allowed: Vec<String> = Vec::new();
    for f in &files {
        let input = f["input"].as_str().unwrap_or_default();
        let name = Path::new(input)
            .file_name()
            .unwrap_or_default()
            .to_string_lossy();
        if !picked.iter().any(|&p| seeds[p].name() == name) {
            problems.push(format!("the summary lists an unknown input {input}"));
        }
        match f["status"].as_str() {
            Some("ok") => {
                let out = dir.join(f["output"].as_str().unwrap_or_default());
                let (c, e, _, _) = run_case(dir, &["inspect".into(), out.display().to_string()]);
                if !out.is_file() {
                    problems.push(format!("{input}: ok but no output"));
                } else if c != Some(0)
                    && run_case(dir, &["inspect".into(), input.into()]).0 == Some(0)
                {
                    problems.push(format!("{input}: its own output does not inspect: {e}"));
                }
                allowed.push(out.file_name().unwrap().to_string_lossy().into_owned());
                allowed.extend(referenced_names(&out));
            }
            Some("failed") => {
                let e = f["error"].as_str().unwrap_or_default();
                if !e.contains(name.as_ref()) {
                    problems.push(format!("{input}: the error does not name it: {e}"));
                }
                if !lines.iter().any(|l| l.ends_with(e)) {
                    problems.push(format!("{input}: its error is not on stderr"));
                }
            }
            other => problems.push(format!("{input}: status {other:?}")),
        }
    }
    for k in tree(&dir.join("out")).keys() {
        if !allowed.contains(k) {
            problems.push(format!("out/{k} is no output of a baked file"));
        }
    }
    problems
}

/// Copies every file under `from` to the same place under `to`.
fn copy_tree(from: &Path, to: &Path) {
    for rel in tree(from).keys() {
        let (src, dst) = (from.join(rel), to.join(rel));
        if src.is_file() {
            std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
            std::fs::copy(src, dst).unwrap();
        }
    }
}

/// Keeps a successful batch's folder and queues its (input, output) pairs for the validator.
fn keep_batch_for_validation(i: usize, dir: &Path, work: &Path, picked: &[usize], seeds: &[Seed]) {
    let keep = work.join("validate").join(format!("batch-{i}"));
    copy_tree(dir, &keep);
    for (j, &s) in picked.iter().enumerate() {
        let name = seeds[s].name();
        let stem = Path::new(name).file_stem().unwrap().to_string_lossy();
        let ext = if name.ends_with(".gltf") {
            "gltf"
        } else {
            "glb"
        };
        let out = keep.join(format!("out/{stem}.{ext}"));
        if out.is_file() {
            VALIDATE
                .lock()
                .unwrap()
                .push((keep.join(format!("in{j}/{name}")), out));
        }
    }
}

/// Runs case `i`; returns a failure description, or None.
fn one_case(i: usize, seed0: u64, seeds: &[Seed], work: &Path) -> Option<String> {
    let mut r = Rng(seed0 ^ (i as u64).wrapping_mul(0xA24B_AED4_963E_E407));
    if r.chance(BATCH_PERCENT) {
        return batch_case(i, &mut r, seeds, work);
    }
    let seed = &seeds[r.below(seeds.len())];
    let files = mutate(&mut r, seed);
    let dir = work.join(format!("case-{i}"));
    std::fs::create_dir_all(&dir).unwrap();
    for (n, b) in &files {
        std::fs::write(dir.join(n), b).unwrap();
    }
    let input = seed.name().to_string();
    let mut args: Vec<String> = Vec::new();
    let bake = r.chance(70);
    if bake {
        let out = if r.chance(60) { "out.glb" } else { "out.gltf" };
        args.extend([
            "bake".into(),
            input.clone(),
            "-o".into(),
            out.into(),
            "-q".into(),
        ]);
        add_bake_options(&mut r, &mut args, false);
    } else {
        args.extend(["inspect".into(), input.clone()]);
    }
    let before = listing(&dir);
    let (code, err, took, timed_out) = run_case(&dir, &args);
    let after = listing(&dir);
    let mut problems = Vec::new();
    if let Some(c @ (0 | 1)) = code {
        OUTCOMES[2 * usize::from(!bake) + c as usize].fetch_add(1, Ordering::Relaxed);
    }
    if timed_out {
        problems.push(format!("did not finish in {CASE_LIMIT:?}"));
    }
    match code {
        Some(0) => {
            if bake {
                let out = args[3].clone();
                if !dir.join(&out).exists() {
                    problems.push("exit 0 but no output".into());
                } else {
                    // What the bake wrote must read back, unless the input carried the same
                    // fault in a part the bake keeps unchanged (then the input fails too).
                    let (c2, e2, _, _) = run_case(&dir, &["inspect".into(), out.clone()]);
                    if c2 != Some(0) {
                        let (c3, _, _, _) = run_case(&dir, &["inspect".into(), input.clone()]);
                        if c3 == Some(0) {
                            problems.push(format!("its own output does not inspect: {e2}"));
                        }
                    } else if i % validate_every() == 0 {
                        // Kept (with its input) for the glTF-Validator pass at the end.
                        let keep = work.join("validate").join(format!("case-{i}"));
                        copy_dir(&dir, &keep);
                        std::fs::write(keep.join("command.txt"), args.join(" ")).unwrap();
                        VALIDATE
                            .lock()
                            .unwrap()
                            .push((keep.join(&input), keep.join(&out)));
                    }
                }
            }
            for (n, b) in &before {
                if after.get(n) != Some(b) {
                    problems.push(format!("{n} changed or removed"));
                }
            }
        }
        Some(1) => {
            let lines = err.lines().count();
            if lines != 1 || !err.starts_with("curvbake: error: ") {
                problems.push(format!("stderr is not one error line ({lines} lines)"));
            }
            if !err.contains(&input) {
                problems.push("the error does not name the input file".into());
            }
            if after != before {
                let extra: Vec<&String> =
                    after.keys().filter(|k| !before.contains_key(*k)).collect();
                problems.push(format!("the folder changed on failure (new: {extra:?})"));
            }
        }
        other => problems.push(format!("exit {other:?} (panic or signal)")),
    }
    if problems.is_empty() {
        let _ = std::fs::remove_dir_all(&dir);
        return None;
    }
    // Keep the case for reproduction.
    let keep = failure_dir().join(format!("case-{i}"));
    let _ = std::fs::remove_dir_all(&keep);
    std::fs::create_dir_all(&keep).unwrap();
    for (n, b) in &files {
        std::fs::write(keep.join(n), b).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
    let short: String = err.chars().take(300).collect();
    Some(format!(
        "case {i} (seed {}, {took:.1?}): {}\n    cd {} && curvbake {}\n    stderr: {short}",
        seed.name(),
        problems.join("; "),
        keep.display(),
        args.join(" ")
    ))
}

#[test]
fn mutated_fixtures_keep_every_safety_promise() {
    let cases: usize = std::env::var("CURVBAKE_MUTATION_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let seed0: u64 = std::env::var("CURVBAKE_MUTATION_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(8);
    let work = common::temp_dir("mutation");
    let seeds = Arc::new(seeds(&work));
    let next = Arc::new(AtomicUsize::new(0));
    let failures = Arc::new(Mutex::new(Vec::new()));
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()) + 1;
    let start = Instant::now();
    let handles: Vec<_> = (0..threads)
        .map(|_| {
            let (seeds, next, failures, work) =
                (seeds.clone(), next.clone(), failures.clone(), work.clone());
            std::thread::spawn(move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= cases {
                    break;
                }
                if let Some(f) = one_case(i, seed0, &seeds, &work) {
                    failures.lock().unwrap().push(f);
                }
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
    let took = start.elapsed();
    let n = |k: usize| OUTCOMES[k].load(Ordering::Relaxed);
    eprintln!(
        "mutation: {cases} cases from {} seeds in {took:.1?} on {threads} threads (seed {seed0}); \
         bake: {} baked, {} refused; inspect: {} read, {} refused; {} batches: {} files baked, \
         {} refused",
        seeds.len(),
        n(0),
        n(1),
        n(2),
        n(3),
        n(4),
        n(5),
        n(6)
    );
    let invalid = validate_sample(&work).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&work);
    assert!(
        invalid.is_empty(),
        "{} sampled outputs have glTF-Validator errors their input did not have:\n{}",
        invalid.len(),
        invalid.join("\n")
    );
    let f = failures.lock().unwrap();
    assert!(
        f.is_empty(),
        "{} of {cases} cases broke a promise:\n{}",
        f.len(),
        f.join("\n")
    );
}
