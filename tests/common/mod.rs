//! Shared helpers for the glTF integration tests: a small glTF builder (JSON + one binary
//! buffer, written as .glb or .gltf with a data URI), shapes with and without seams, the
//! generated fixtures of fixtures/generated/, and CLI helpers.
//!
//! The builder writes its JSON and buffer by hand and the GLB container with the library's one
//! writer (`gltf::glb::write`); tests that read curvbake's output parse it with the independent
//! `gltf` crate.
#![allow(dead_code)]

use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const FLOAT: u32 = 5126;
pub const SHORT: u32 = 5122;
pub const UNSIGNED_SHORT: u32 = 5123;
pub const UNSIGNED_INT: u32 = 5125;

/// Builds a glTF asset with one buffer (buffer 0).
#[derive(Debug, Clone)]
pub struct Builder {
    pub json: Value,
    pub bin: Vec<u8>,
}

impl Default for Builder {
    fn default() -> Self {
        Self::new()
    }
}

impl Builder {
    pub fn new() -> Builder {
        Builder {
            json: json!({
                "asset": {"version": "2.0", "generator": "curvbake tests/common builder"},
                "scene": 0,
                "scenes": [{"nodes": []}],
                "nodes": [],
                "meshes": [],
                "accessors": [],
                "bufferViews": [],
                "buffers": [{"byteLength": 0}]
            }),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, v: Value) -> usize {
        let a = self.json[key].as_array_mut().expect("array");
        a.push(v);
        a.len() - 1
    }

    /// Appends `bytes` 4-byte aligned as a bufferView.
    pub fn view(&mut self, bytes: &[u8], stride: Option<usize>, target: Option<u32>) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let off = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.json["buffers"][0]["byteLength"] = json!(self.bin.len());
        let mut v = Map::new();
        v.insert("buffer".into(), json!(0));
        v.insert("byteOffset".into(), json!(off));
        v.insert("byteLength".into(), json!(bytes.len()));
        if let Some(s) = stride {
            v.insert("byteStride".into(), json!(s));
        }
        if let Some(t) = target {
            v.insert("target".into(), json!(t));
        }
        self.push("bufferViews", Value::Object(v))
    }

    /// A raw accessor entry.
    pub fn accessor(&mut self, a: Value) -> usize {
        self.push("accessors", a)
    }

    /// Tightly packed float VEC3 with min/max.
    pub fn vec3(&mut self, p: &[[f64; 3]]) -> usize {
        let bytes: Vec<u8> = p
            .iter()
            .flat_map(|v| v.iter().flat_map(|&x| (x as f32).to_le_bytes()))
            .collect();
        let view = self.view(&bytes, None, Some(34962));
        let (lo, hi) = bounds(p);
        self.accessor(json!({"bufferView": view, "componentType": FLOAT, "count": p.len(), "type": "VEC3", "min": lo, "max": hi}))
    }

    /// Float VEC2.
    pub fn vec2(&mut self, p: &[[f64; 2]]) -> usize {
        let bytes: Vec<u8> = p
            .iter()
            .flat_map(|v| v.iter().flat_map(|&x| (x as f32).to_le_bytes()))
            .collect();
        let view = self.view(&bytes, None, Some(34962));
        self.accessor(
            json!({"bufferView": view, "componentType": FLOAT, "count": p.len(), "type": "VEC2"}),
        )
    }

    /// u16 indices when they fit, else u32.
    pub fn indices(&mut self, idx: &[u32]) -> usize {
        let max = idx.iter().copied().max().unwrap_or(0);
        let (bytes, ct): (Vec<u8>, u32) = if max < 65535 {
            (
                idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
                UNSIGNED_SHORT,
            )
        } else {
            (
                idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
                UNSIGNED_INT,
            )
        };
        let view = self.view(&bytes, None, Some(34963));
        self.accessor(
            json!({"bufferView": view, "componentType": ct, "count": idx.len(), "type": "SCALAR"}),
        )
    }

    /// A mesh with the given primitives and a node (in scene 0) drawing it.
    pub fn mesh(&mut self, name: &str, primitives: Vec<Value>) -> usize {
        let m = self.push("meshes", json!({"name": name, "primitives": primitives}));
        let n = self.push("nodes", json!({"mesh": m, "name": name}));
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(n));
        m
    }

    /// A material with a name (and optional extras).
    pub fn material(&mut self, name: &str, extras: Option<Value>) -> usize {
        if self.json.get("materials").is_none() {
            self.json["materials"] = json!([]);
        }
        let mut m = json!({"name": name, "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0]}});
        if let Some(e) = extras {
            m["extras"] = e;
        }
        self.push("materials", m)
    }

    /// Indexed TRIANGLES primitive from positions and triangles (POSITION only).
    pub fn tri_primitive(&mut self, p: &[[f64; 3]], t: &[[u32; 3]]) -> Value {
        let pos = self.vec3(p);
        let flat: Vec<u32> = t.iter().flatten().copied().collect();
        let ind = self.indices(&flat);
        json!({"attributes": {"POSITION": pos}, "indices": ind})
    }

    /// The asset as GLB bytes, by the library's container writer.
    pub fn glb(&self) -> Vec<u8> {
        let json = serde_json::to_vec(&self.json).unwrap();
        curvbake::gltf::glb::write(&json, Some(&self.bin)).unwrap()
    }

    /// The asset as .gltf text with buffer 0 embedded as a base64 data URI.
    pub fn gltf_embedded(&self) -> Vec<u8> {
        let mut j = self.json.clone();
        j["buffers"][0]["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            base64(&self.bin)
        ));
        let mut t = serde_json::to_vec_pretty(&j).unwrap();
        t.push(b'\n');
        t
    }

    /// The asset as .gltf text referencing `bin_name` (write `self.bin` there yourself).
    pub fn gltf_external(&self, bin_name: &str) -> Vec<u8> {
        let mut j = self.json.clone();
        j["buffers"][0]["uri"] = json!(bin_name);
        serde_json::to_vec_pretty(&j).unwrap()
    }
}

pub fn bounds(p: &[[f64; 3]]) -> (Vec<f64>, Vec<f64>) {
    let mut lo = vec![f64::INFINITY; 3];
    let mut hi = vec![f64::NEG_INFINITY; 3];
    for v in p {
        for c in 0..3 {
            let x = v[c] as f32 as f64;
            lo[c] = lo[c].min(x);
            hi[c] = hi[c].max(x);
        }
    }
    (lo, hi)
}

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A UV sphere of radius `r` with `nlat` latitude bands and `nlon` longitude segments.
///
/// `split = false`: one vertex per position (single poles, the longitude wraps around).
/// `split = true`: what a UV-mapped export looks like: the seam column is duplicated
/// (u = 0 and u = 1) and each pole is one vertex per segment. Vertices are listed so that
/// welding the split sphere by position (first appearance order) reproduces the welded one
/// exactly: same positions, same triangle order.
pub fn uv_sphere(r: f64, nlat: usize, nlon: usize, split: bool) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    use std::f64::consts::PI;
    let point = |i: usize, j: usize| -> [f64; 3] {
        let th = PI * i as f64 / nlat as f64;
        let ph = 2.0 * PI * (j % nlon) as f64 / nlon as f64;
        if i == 0 {
            return [0.0, 0.0, r];
        }
        if i == nlat {
            return [0.0, 0.0, -r];
        }
        [
            r * th.sin() * ph.cos(),
            r * th.sin() * ph.sin(),
            r * th.cos(),
        ]
    };
    let mut pos = Vec::new();
    let mut id = std::collections::HashMap::new();
    // Grid (i, j) for j in 0..=nlon; in the welded version, identical positions share an id.
    let mut grid = vec![vec![0u32; nlon + 1]; nlat + 1];
    for (i, row) in grid.iter_mut().enumerate() {
        for (j, g) in row.iter_mut().enumerate() {
            let key = if split {
                (i, j)
            } else if i == 0 || i == nlat {
                (i, 0)
            } else {
                (i, j % nlon)
            };
            *g = *id.entry(key).or_insert_with(|| {
                pos.push(point(i, j));
                (pos.len() - 1) as u32
            });
        }
    }
    let mut tri = Vec::new();
    for i in 0..nlat {
        for j in 0..nlon {
            let (a, b, c, d) = (
                grid[i][j],
                grid[i + 1][j],
                grid[i + 1][j + 1],
                grid[i][j + 1],
            );
            if i != 0 {
                tri.push([a, b, d]);
            }
            if i != nlat - 1 {
                tri.push([b, c, d]);
            }
        }
    }
    (pos, tri)
}

/// Path to a file under the crate root.
pub fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A fresh, empty temporary folder for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("curvbake-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the curvbake binary with `args` (and optional extra environment).
pub fn curvbake(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_curvbake"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run curvbake")
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// JSON of a .gltf or .glb file (parsed independently of curvbake's reader).
pub fn read_json_any(path: &Path) -> Value {
    let b = std::fs::read(path).unwrap();
    if b.starts_with(b"glTF") {
        let jl = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
        serde_json::from_slice(&b[20..20 + jl]).unwrap()
    } else {
        serde_json::from_slice(&b).unwrap()
    }
}

/// The BIN chunk of a GLB file (None if absent).
pub fn glb_bin(path: &Path) -> Option<Vec<u8>> {
    let b = std::fs::read(path).unwrap();
    let jl = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    let at = 20 + jl;
    if at >= b.len() {
        return None;
    }
    let bl = u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize;
    Some(b[at + 8..at + 8 + bl].to_vec())
}

/// Reads float SCALAR accessor `acc` of a GLB output (tightly packed, buffer 0).
pub fn read_f32_accessor(json: &Value, bin: &[u8], acc: usize) -> Vec<f32> {
    let a = &json["accessors"][acc];
    assert_eq!(a["componentType"], json!(FLOAT));
    let n = a["count"].as_u64().unwrap() as usize;
    let comps = match a["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        t => panic!("type {t}"),
    };
    let v = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    assert_eq!(v["buffer"], json!(0));
    let off = v["byteOffset"].as_u64().unwrap_or(0) as usize
        + a["byteOffset"].as_u64().unwrap_or(0) as usize;
    (0..n * comps)
        .map(|k| f32::from_le_bytes(bin[off + 4 * k..off + 4 * k + 4].try_into().unwrap()))
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Generated fixtures (fixtures/generated/): each built from code; a test keeps the files equal
// to what these functions produce (set CURVBAKE_REGENERATE_FIXTURES=1 to rewrite them).

/// (file name, bytes) of every generated fixture.
pub fn generated_fixtures() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("seam_split_sphere.glb", seam_split_sphere(true).glb()),
        ("welded_sphere.glb", seam_split_sphere(false).glb()),
        (
            "quantized_sphere.gltf",
            quantized_sphere(false).gltf_embedded(),
        ),
        (
            "quantized_normalized_sphere.glb",
            quantized_sphere(true).glb(),
        ),
        ("strided_sphere.glb", strided_sphere().glb()),
        ("strip_fan.gltf", strip_fan().gltf_embedded()),
        ("multi_primitive.glb", multi_primitive().glb()),
        ("morph_sphere.gltf", morph_sphere().gltf_embedded()),
        ("lines_and_points.glb", lines_and_points().glb()),
        ("extras_and_extensions.glb", extras_and_extensions().glb()),
        ("ellipsoid.glb", ellipsoid().glb()),
    ]
}

/// Ellipsoid with semi-axes (2, 1, 0.5), 16 x 32 UV grid with the seam split, float POSITION,
/// NORMAL (analytic) and TEXCOORD_0: the source of the gltfpack-made fixtures
/// (`ellipsoid.meshopt*.glb`, `ellipsoid.gltfpack.glb`; fixtures/generated/README.md).
pub fn ellipsoid() -> Builder {
    let (p, t) = uv_sphere(1.0, 16, 32, true);
    let axes = [2.0, 1.0, 0.5];
    let pos: Vec<[f64; 3]> = p
        .iter()
        .map(|v| [0, 1, 2].map(|c| v[c] * axes[c]))
        .collect();
    let nrm: Vec<[f64; 3]> = p
        .iter()
        .map(|v| {
            let n = [0, 1, 2].map(|c| v[c] / axes[c]);
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            n.map(|x| x / l)
        })
        .collect();
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(&pos, &t);
    prim["attributes"]["NORMAL"] = json!(b.vec3(&nrm));
    let uv: Vec<[f64; 2]> = p
        .iter()
        .map(|v| {
            [
                v[1].atan2(v[0]) / std::f64::consts::TAU + 0.5,
                0.5 - v[2] * 0.5,
            ]
        })
        .collect();
    prim["attributes"]["TEXCOORD_0"] = json!(b.vec2(&uv));
    b.mesh("ellipsoid", vec![prim]);
    b
}

/// UV sphere (radius 1, 12 x 24), seam-split or welded, one TRIANGLES primitive with
/// TEXCOORD_0 (so the split has a reason to exist).
pub fn seam_split_sphere(split: bool) -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, split);
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(&p, &t);
    let uv: Vec<[f64; 2]> = p
        .iter()
        .map(|v| {
            [
                v[1].atan2(v[0]) / std::f64::consts::TAU + 0.5,
                0.5 - v[2] * 0.5,
            ]
        })
        .collect();
    prim["attributes"]["TEXCOORD_0"] = json!(b.vec2(&uv));
    b.mesh(
        if split {
            "seam_split_sphere"
        } else {
            "welded_sphere"
        },
        vec![prim],
    );
    b
}

/// Sphere of radius 1000 quantized to SHORT positions (KHR_mesh_quantization). With
/// `normalized`, positions are normalized shorts (value / 32767) of a radius-0.9 sphere.
/// The node carries the dequantization scale, as quantizers emit it.
pub fn quantized_sphere(normalized: bool) -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let scale = if normalized { 0.9 * 32767.0 } else { 1000.0 };
    let q: Vec<[i16; 3]> = p
        .iter()
        .map(|v| v.map(|x| (x * scale).round() as i16))
        .collect();
    let mut bytes = Vec::new();
    for v in &q {
        for c in v {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
        bytes.extend_from_slice(&[0, 0]); // pad each element to 8 bytes (4-byte alignment)
    }
    let mut b = Builder::new();
    let view = b.view(&bytes, Some(8), Some(34962));
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..3)
        .map(|c| {
            let it = q.iter().map(|v| v[c] as f64);
            // min/max hold raw component values, also for normalized accessors (spec 3.6.2).
            (
                it.clone().fold(f64::MAX, f64::min),
                it.fold(f64::MIN, f64::max),
            )
        })
        .unzip();
    let mut acc = json!({"bufferView": view, "componentType": SHORT, "count": q.len(), "type": "VEC3", "min": lo, "max": hi});
    if normalized {
        acc["normalized"] = json!(true);
    }
    let pos = b.accessor(acc);
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    let ind = b.indices(&flat);
    b.mesh(
        "quantized_sphere",
        vec![json!({"attributes": {"POSITION": pos}, "indices": ind})],
    );
    let s = if normalized { 1.0 / 0.9 } else { 1.0 / 1000.0 };
    b.json["nodes"][0]["scale"] = json!([s, s, s]);
    b.json["extensionsUsed"] = json!(["KHR_mesh_quantization"]);
    b.json["extensionsRequired"] = json!(["KHR_mesh_quantization"]);
    b
}

/// The quantized sphere's geometry as plain floats (what the decoder must produce).
pub fn quantized_sphere_plain(normalized: bool) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let scale = if normalized { 0.9 * 32767.0 } else { 1000.0 };
    let q: Vec<[f64; 3]> = p
        .iter()
        .map(|v| {
            v.map(|x| {
                let s = (x * scale).round();
                if normalized {
                    (s / 32767.0).max(-1.0)
                } else {
                    s
                }
            })
        })
        .collect();
    (q, t)
}

/// Welded sphere with POSITION, NORMAL and TEXCOORD_0 interleaved in one strided view
/// (stride 32: 12 + 12 + 8 bytes).
pub fn strided_sphere() -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let mut bytes = Vec::new();
    for v in &p {
        for x in v.iter().chain(v.iter()) {
            bytes.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        bytes.extend_from_slice(&0.25f32.to_le_bytes());
        bytes.extend_from_slice(&0.75f32.to_le_bytes());
    }
    let mut b = Builder::new();
    let view = b.view(&bytes, Some(32), Some(34962));
    let (lo, hi) = bounds(&p);
    let pos = b.accessor(json!({"bufferView": view, "byteOffset": 0, "componentType": FLOAT, "count": p.len(), "type": "VEC3", "min": lo, "max": hi}));
    let nrm = b.accessor(json!({"bufferView": view, "byteOffset": 12, "componentType": FLOAT, "count": p.len(), "type": "VEC3"}));
    let uv = b.accessor(json!({"bufferView": view, "byteOffset": 24, "componentType": FLOAT, "count": p.len(), "type": "VEC2"}));
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    let ind = b.indices(&flat);
    b.mesh("strided_sphere", vec![json!({"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, "indices": ind})]);
    b
}

/// A 6 x 6 height-field patch z = 0.1 (x^2 - y^2) drawn three ways: TRIANGLES, one
/// TRIANGLE_STRIP per row (non-indexed) and a TRIANGLE_FAN disc; three meshes.
pub fn strip_fan() -> Builder {
    let n = 6;
    let h = |x: f64, y: f64| 0.1 * (x * x - y * y);
    let mut grid = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let (x, y) = (
                j as f64 / n as f64 * 2.0 - 1.0,
                i as f64 / n as f64 * 2.0 - 1.0,
            );
            grid.push([x, y, h(x, y)]);
        }
    }
    let w = (n + 1) as u32;
    let mut tris = Vec::new();
    for i in 0..n as u32 {
        for j in 0..n as u32 {
            let a = i * w + j;
            tris.push([a, a + 1, a + w]);
            tris.push([a + 1, a + w + 1, a + w]);
        }
    }
    let mut b = Builder::new();
    let prim = b.tri_primitive(&grid, &tris);
    b.mesh("triangles", vec![prim]);
    // Strips: for each row, vertices alternate bottom/top: (i, j), (i+1, j) ... non-indexed.
    let mut strips = Vec::new();
    for i in 0..n {
        let mut sp = Vec::new();
        for j in 0..=n {
            sp.push(grid[(i + 1) * (n + 1) + j]);
            sp.push(grid[i * (n + 1) + j]);
        }
        let pos = b.vec3(&sp);
        strips.push(json!({"attributes": {"POSITION": pos}, "mode": 5}));
    }
    b.mesh("strips", strips);
    // Fan: centre plus a ring of 16, indexed, closed.
    let mut fp = vec![[0.0, 0.0, 0.0]];
    for k in 0..16 {
        let a = k as f64 / 16.0 * std::f64::consts::TAU;
        let (x, y) = (0.8 * a.cos(), 0.8 * a.sin());
        fp.push([x, y, h(x, y)]);
    }
    let pos = b.vec3(&fp);
    let mut idx: Vec<u32> = vec![0];
    idx.extend(1..=16);
    idx.push(1);
    let ind = b.indices(&idx);
    b.mesh(
        "fan",
        vec![json!({"attributes": {"POSITION": pos}, "indices": ind, "mode": 6})],
    );
    b
}

/// One mesh, two primitives (northern and southern hemispheres of a welded UV sphere, each with
/// its own vertices: the equator is duplicated), two materials; plus a second mesh whose two
/// primitives share one POSITION accessor (with different index sets).
pub fn multi_primitive() -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let mut b = Builder::new();
    let m0 = b.material("north", None);
    let m1 = b.material("south", Some(json!({"keep": "me"})));
    let mut prims = Vec::new();
    for (north, mat) in [(true, m0), (false, m1)] {
        let sel: Vec<[u32; 3]> = t
            .iter()
            .copied()
            .filter(|tr| {
                let z: f64 = tr.iter().map(|&v| p[v as usize][2]).sum::<f64>() / 3.0;
                (z >= 0.0) == north
            })
            .collect();
        let mut map = std::collections::BTreeMap::new();
        let mut lp = Vec::new();
        let lt: Vec<[u32; 3]> = sel
            .iter()
            .map(|tr| {
                tr.map(|v| {
                    *map.entry(v).or_insert_with(|| {
                        lp.push(p[v as usize]);
                        (lp.len() - 1) as u32
                    })
                })
            })
            .collect();
        let mut prim = b.tri_primitive(&lp, &lt);
        prim["material"] = json!(mat);
        prims.push(prim);
    }
    b.mesh("hemispheres", prims);
    // Shared POSITION accessor: one sphere's triangles split by x sign into two primitives.
    let (p2, t2) = uv_sphere(0.5, 8, 16, false);
    let pos = b.vec3(&p2);
    let mut shared = Vec::new();
    for east in [true, false] {
        let flat: Vec<u32> = t2
            .iter()
            .filter(|tr| (tr.iter().map(|&v| p2[v as usize][0]).sum::<f64>() >= 0.0) == east)
            .flatten()
            .copied()
            .collect();
        let ind = b.indices(&flat);
        shared.push(json!({"attributes": {"POSITION": pos}, "indices": ind, "material": m0}));
    }
    b.mesh("shared_position", shared);
    b
}

/// A sphere (radius 1) with one morph target that scales it to radius 2 (delta = p), so the
/// baked delta of unnormalised mean curvature is 1/2 - 1 = -0.5 everywhere.
pub fn morph_sphere() -> Builder {
    let (p, t) = uv_sphere(1.0, 12, 24, false);
    let mut b = Builder::new();
    let mut prim = b.tri_primitive(&p, &t);
    let d = b.vec3(&p);
    prim["targets"] = json!([{"POSITION": d}]);
    b.mesh("morph_sphere", vec![prim]);
    b.json["meshes"][0]["weights"] = json!([0.0]);
    b
}

/// A mesh with a LINES and a POINTS primitive next to a triangle primitive, and a node that
/// scales the triangle mesh non-uniformly.
pub fn lines_and_points() -> Builder {
    let (p, t) = uv_sphere(1.0, 6, 12, false);
    let mut b = Builder::new();
    let tri = b.tri_primitive(&p, &t);
    let lp = b.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]);
    let pp = b.vec3(&[[0.0, 1.0, 0.0]]);
    b.mesh(
        "mixed",
        vec![
            tri,
            json!({"attributes": {"POSITION": lp}, "mode": 1}),
            json!({"attributes": {"POSITION": pp}, "mode": 0}),
        ],
    );
    b.json["nodes"][0]["scale"] = json!([1.0, 2.0, 1.0]);
    b
}

/// A 1 x 1 PNG (for an image stored in a bufferView).
pub const PNG_1X1: &str = "iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mNkYPhfDwAChwGA60e6kgAAAABJRU5ErkJggg==";

/// Everything a lossless writer must keep: unknown extensions (root, material, primitive),
/// extras of every shape (object, array, string) at many levels, an image in a bufferView
/// with a texture and sampler, asset copyright, a primitive whose extras is a string (so the
/// bake cannot put its record there).
pub fn extras_and_extensions() -> Builder {
    let mut b = seam_split_sphere(true);
    let png = curvbake::gltf::datauri::base64_decode(PNG_1X1.as_bytes()).unwrap();
    let iv = b.view(&png, None, None);
    let j = &mut b.json;
    j["asset"]["copyright"] = json!("CC0-1.0");
    j["asset"]["extras"] = json!({"pipeline": ["a", "b"]});
    j["extensionsUsed"] = json!(["EXT_curvbake_test_root", "EXT_curvbake_test_material"]);
    j["extensions"] = json!({"EXT_curvbake_test_root": {"flag": true, "list": [1, 2.5, "x"]}});
    j["images"] = json!([{"bufferView": iv, "mimeType": "image/png", "name": "pixel"}]);
    j["samplers"] = json!([{"magFilter": 9729, "minFilter": 9987, "extras": ["sampler", 1]}]);
    j["textures"] = json!([{"source": 0, "sampler": 0}]);
    j["materials"] = json!([{
        "name": "painted",
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 0}, "metallicFactor": 0.0},
        "extensions": {"EXT_curvbake_test_material": {"strength": 0.25}},
        "extras": {"artist": "n/a", "tags": ["x"], "nested": {"deep": {"deeper": null}}}
    }]);
    j["meshes"][0]["primitives"][0]["material"] = json!(0);
    j["meshes"][0]["primitives"][0]["extras"] = json!({"existing": 1});
    j["meshes"][0]["extras"] = json!({"lod": 0});
    j["nodes"][0]["extras"] = json!("node extras as a string");
    j["nodes"][0]["translation"] = json!([0.5, 0.0, -0.25]);
    j["scenes"][0]["name"] = json!("main");
    let (p, t) = uv_sphere(0.5, 6, 12, false);
    let mut prim = b.tri_primitive(&p, &t);
    prim["extras"] = json!("string extras");
    b.mesh("string_extras", vec![prim]);
    b
}
