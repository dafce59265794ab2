//! OBJ import: n-gon triangulation (constrained Delaunay, not a fan), vertex splitting by index
//! triplet, object/group/material structure, and errors that name file and line.
//!
//! Expected counts are computed here from the OBJ text with an independent little parser, and
//! the produced glTF is decoded here from its JSON and buffer bytes (not through curvbake).

use curvbake::gltf::Document;
use curvbake::obj::{load, ObjNormals, ObjOptions, ObjStats};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- helpers: files

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/real-meshes")
        .join(name)
}

/// A fresh directory for one test's files.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("curvbake-obj-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The OBJ loader with default options, without its stats.
fn load_doc(path: &Path) -> curvbake::Result<Document> {
    load(path, &ObjOptions::default()).map(|(doc, _)| doc)
}

/// The OBJ loader with the normal generation chosen.
fn load_with_normals(path: &Path, normals: ObjNormals) -> curvbake::Result<(Document, ObjStats)> {
    load(path, &ObjOptions { normals })
}

// ---------------------------------------------------------------- helpers: independent glTF decoding

/// Reads accessor `index` of the document as f64 components (float, u16 or u32 only: what an
/// OBJ import writes), checking it lies inside its bufferView and buffer.
fn accessor(doc: &Document, index: usize) -> (Vec<f64>, usize) {
    let acc = &doc.json["accessors"][index];
    let view = &doc.json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let buffer = &doc.buffers[view["buffer"].as_u64().unwrap() as usize];
    let count = acc["count"].as_u64().unwrap() as usize;
    let width = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        t => panic!("unexpected type {t}"),
    };
    let (size, read): (usize, fn(&[u8]) -> f64) = match acc["componentType"].as_u64().unwrap() {
        5126 => (4, |b| f32::from_le_bytes(b.try_into().unwrap()) as f64),
        5125 => (4, |b| u32::from_le_bytes(b.try_into().unwrap()) as f64),
        5123 => (2, |b| u16::from_le_bytes(b.try_into().unwrap()) as f64),
        c => panic!("unexpected componentType {c}"),
    };
    let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    assert!(
        view.get("byteStride").is_none(),
        "OBJ import writes tight views"
    );
    let len = count * width * size;
    assert!(len <= view["byteLength"].as_u64().unwrap() as usize);
    assert!(offset + len <= buffer.len());
    assert_eq!(offset % 4, 0, "accessor {index} 4-byte aligned");
    let bytes = &buffer[offset..offset + len];
    (bytes.chunks(size).map(read).collect(), width)
}

struct Prim {
    positions: Vec<[f64; 3]>,
    normals: Option<Vec<[f64; 3]>>,
    uvs: Option<Vec<[f64; 2]>>,
    triangles: Vec<[usize; 3]>,
    material: usize,
}

fn vec3(v: Vec<f64>) -> Vec<[f64; 3]> {
    v.chunks(3).map(|c| [c[0], c[1], c[2]]).collect()
}

fn primitive(doc: &Document, mesh: usize, prim: usize) -> Prim {
    let p = &doc.json["meshes"][mesh]["primitives"][prim];
    assert_eq!(p["mode"], 4, "TRIANGLES");
    let attr = |name: &str| {
        p["attributes"]
            .get(name)
            .map(|a| a.as_u64().unwrap() as usize)
    };
    let (pos, w) = accessor(doc, attr("POSITION").unwrap());
    assert_eq!(w, 3);
    let normals = attr("NORMAL").map(|a| vec3(accessor(doc, a).0));
    let uvs =
        attr("TEXCOORD_0").map(|a| accessor(doc, a).0.chunks(2).map(|c| [c[0], c[1]]).collect());
    let (idx, _) = accessor(doc, p["indices"].as_u64().unwrap() as usize);
    assert_eq!(idx.len() % 3, 0);
    let triangles = idx
        .chunks(3)
        .map(|c| [c[0] as usize, c[1] as usize, c[2] as usize])
        .collect();
    Prim {
        positions: vec3(pos),
        normals,
        uvs,
        triangles,
        material: p["material"].as_u64().unwrap() as usize,
    }
}

/// Checks what the glTF spec and validator require of every accessor we write: POSITION
/// min/max equal to the data, indices in range, all values finite, buffer length consistent.
fn assert_well_formed(doc: &Document) {
    assert_eq!(doc.json["asset"]["version"], "2.0");
    assert_eq!(doc.buffers.len(), 1);
    assert_eq!(
        doc.json["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
        doc.buffers[0].len()
    );
    assert!(doc.json["buffers"][0].get("uri").is_none());
    let meshes = doc.json["meshes"].as_array().unwrap();
    for (m, mesh) in meshes.iter().enumerate() {
        for (k, p) in mesh["primitives"].as_array().unwrap().iter().enumerate() {
            let prim = primitive(doc, m, k);
            let pos_acc =
                &doc.json["accessors"][p["attributes"]["POSITION"].as_u64().unwrap() as usize];
            for axis in 0..3 {
                let lo = prim
                    .positions
                    .iter()
                    .map(|q| q[axis])
                    .fold(f64::INFINITY, f64::min);
                let hi = prim
                    .positions
                    .iter()
                    .map(|q| q[axis])
                    .fold(f64::NEG_INFINITY, f64::max);
                assert_eq!(pos_acc["min"][axis].as_f64().unwrap(), lo);
                assert_eq!(pos_acc["max"][axis].as_f64().unwrap(), hi);
            }
            assert!(prim.positions.iter().flatten().all(|x| x.is_finite()));
            if let Some(n) = &prim.normals {
                for v in n {
                    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    assert!((len - 1.0).abs() < 1e-6, "unit normal, got length {len}");
                }
            }
            let used: HashSet<usize> = prim.triangles.iter().flatten().copied().collect();
            assert_eq!(used.len(), prim.positions.len(), "no unused vertices");
            assert!(used.iter().all(|&i| i < prim.positions.len()));
            assert!(prim.material < doc.json["materials"].as_array().unwrap().len());
        }
    }
    // One node per mesh, all in scene 0.
    let nodes = doc.json["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), meshes.len());
    for (i, n) in nodes.iter().enumerate() {
        assert_eq!(n["mesh"], i);
    }
    assert_eq!(
        doc.json["scenes"][0]["nodes"].as_array().unwrap().len(),
        nodes.len()
    );
}

// ---------------------------------------------------------------- helpers: independent OBJ reading

struct ObjText {
    v: Vec<[f64; 3]>,
    vt: Vec<[f64; 2]>,
    vn: Vec<[f64; 3]>,
    /// Faces as corner triplets (v, vt, vn), 0-based, usize::MAX = absent.
    faces: Vec<Vec<(usize, usize, usize)>>,
}

fn read_obj_text(path: &Path) -> ObjText {
    let text = std::fs::read_to_string(path).unwrap();
    let mut o = ObjText {
        v: vec![],
        vt: vec![],
        vn: vec![],
        faces: vec![],
    };
    let nums = |w: std::str::SplitWhitespace, n: usize| -> Vec<f64> {
        w.take(n).map(|x| x.parse().unwrap()).collect()
    };
    for line in text.lines() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let p = nums(w, 3);
                o.v.push([p[0], p[1], p[2]]);
            }
            Some("vt") => {
                let p = nums(w, 2);
                o.vt.push([p[0], p[1]]);
            }
            Some("vn") => {
                let p = nums(w, 3);
                o.vn.push([p[0], p[1], p[2]]);
            }
            Some("f") => {
                let face = w
                    .map(|c| {
                        let mut it = c.split('/');
                        let mut idx = || {
                            it.next()
                                .filter(|s| !s.is_empty())
                                .map_or(usize::MAX, |s| s.parse::<usize>().unwrap() - 1)
                        };
                        (idx(), idx(), idx())
                    })
                    .collect();
                o.faces.push(face);
            }
            _ => {}
        }
    }
    o
}

// ---------------------------------------------------------------- helpers: 2D geometry

fn area2(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn shoelace(poly: &[[f64; 2]]) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        / 2.0
}

/// Even-odd point-in-polygon test (the point must not lie on an edge).
fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut c = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

fn centroid(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> [f64; 2] {
    [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0]
}

/// Writes a one-face OBJ of a planar 2D outline lifted into the plane z = 0.25 x + 0.5 y (so
/// the triangulator must find the plane), loads it, and returns the triangles mapped back to 2D.
fn triangulate_via_obj(test: &str, outline: &[[f64; 2]]) -> Vec<[[f64; 2]; 3]> {
    let dir = temp_dir(test);
    let mut text = String::from("# one n-gon\n");
    for p in outline {
        text += &format!("v {} {} {}\n", p[0], p[1], 0.25 * p[0] + 0.5 * p[1]);
    }
    text += "f";
    for i in 1..=outline.len() {
        text += &format!(" {i}");
    }
    text += "\n";
    let path = write(&dir, "ngon.obj", &text);
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_well_formed(&doc);
    assert_eq!(stats.polygons_cdt, 1);
    assert_eq!(stats.polygons_fan, 0);
    let prim = primitive(&doc, 0, 0);
    assert_eq!(prim.positions.len(), outline.len());
    prim.triangles
        .iter()
        .map(|t| t.map(|i| [prim.positions[i][0], prim.positions[i][1]]))
        .collect()
}

/// The polygon's own triangulation must cover it exactly: every triangle inside, wound like the
/// outline, m - 2 of them, and their areas summing to the outline's area.
fn assert_exact_cover(outline: &[[f64; 2]], tris: &[[[f64; 2]; 3]]) {
    let area = shoelace(outline);
    assert!(area > 0.0, "test outlines are counter-clockwise");
    assert_eq!(tris.len(), outline.len() - 2);
    let mut sum = 0.0;
    for t in tris {
        let a = area2(t[0], t[1], t[2]) / 2.0;
        assert!(a > 0.0, "triangle {t:?} wound against the outline");
        assert!(
            inside(outline, centroid(t[0], t[1], t[2])),
            "triangle {t:?} outside"
        );
        sum += a;
    }
    // f32 positions: relative error ~1e-7.
    assert!(((sum - area) / area).abs() < 1e-6, "area {sum} vs {area}");
}

/// A fan from corner 0 (what a naive importer does) is wrong for this outline: a triangle is
/// wound backwards, or the fan's triangles overlap or leave the outline (their unsigned areas
/// add up to more than the outline's), or one's centroid lies outside.
fn assert_fan_is_wrong(outline: &[[f64; 2]]) {
    let fan: Vec<_> = (1..outline.len() - 1)
        .map(|i| (outline[0], outline[i], outline[i + 1]))
        .collect();
    let backwards = fan.iter().any(|&(a, b, c)| area2(a, b, c) <= 0.0);
    let unsigned: f64 = fan
        .iter()
        .map(|&(a, b, c)| area2(a, b, c).abs() / 2.0)
        .sum();
    let overlaps = unsigned > shoelace(outline) * (1.0 + 1e-9);
    let outside = fan
        .iter()
        .any(|&(a, b, c)| !inside(outline, centroid(a, b, c)));
    assert!(
        backwards || overlaps || outside,
        "the test outline must defeat a fan"
    );
}

// ---------------------------------------------------------------- tests: n-gons

#[test]
fn concave_l_shape_is_covered_exactly_where_a_fan_fails() {
    // Starts at the corner next to the reflex corner: a fan from there leaves the L.
    let l = [
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
        [0.0, 0.0],
        [2.0, 0.0],
    ];
    assert_fan_is_wrong(&l);
    let tris = triangulate_via_obj("lshape", &l);
    assert_exact_cover(&l, &tris);
    assert!((shoelace(&l) - 3.0).abs() < 1e-12);
}

#[test]
fn five_pointed_star_is_covered_exactly_where_a_fan_fails() {
    // Starts at a tip: the inner corners see the whole star (they bound its kernel), a tip
    // does not, so a fan from it is wrong.
    let star: Vec<[f64; 2]> = (0..10)
        .map(|k| {
            let r = if k % 2 == 0 { 1.0 } else { 0.4 };
            let a = std::f64::consts::PI / 2.0 + k as f64 * std::f64::consts::PI / 5.0;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    assert_fan_is_wrong(&star);
    let tris = triangulate_via_obj("star", &star);
    assert_exact_cover(&star, &tris);
}

#[test]
fn comb_with_many_teeth_is_covered_exactly() {
    // A 12-tooth comb (52 corners, 12 reflex pairs): long thin pockets a fan crosses.
    let mut comb = vec![[0.0, 0.0], [24.0, 0.0]];
    for k in (0..12).rev() {
        let x = 2.0 * k as f64;
        comb.extend([
            [x + 2.0, 5.0],
            [x + 1.5, 5.0],
            [x + 1.5, 1.0],
            [x + 0.5, 1.0],
        ]);
        comb.extend([[x + 0.5, 5.0], [x, 5.0]]);
    }
    comb.dedup(); // neighbouring teeth share their top corner
    assert!(shoelace(&comb) > 0.0);
    assert_fan_is_wrong(&comb);
    let tris = triangulate_via_obj("comb", &comb);
    assert_exact_cover(&comb, &tris);
}

#[test]
fn self_intersecting_polygon_falls_back_and_is_reported() {
    let dir = temp_dir("bowtie");
    let path = write(
        &dir,
        "bowtie.obj",
        "o Tie\nv 0 0 0\nv 2 2 0\nv 2 0 0\nv 0 2 0\nf 1 2 3 4\nv 5 5 5\nv 5 5 5\nv 5 5 5\nv 5 5 5\nf 5 6 7 8\n",
    );
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_eq!(stats.polygons, 2);
    assert_eq!(stats.polygons_fan, 1);
    assert_eq!(stats.polygons_degenerate, 1);
    assert_eq!(stats.notes.len(), 2);
    assert!(
        stats.notes[0].contains("object 'Tie' face 1"),
        "{:?}",
        stats.notes
    );
    assert!(
        stats.notes[0].contains("self-intersecting"),
        "{:?}",
        stats.notes
    );
    assert!(stats.notes[1].contains("face 2"), "{:?}", stats.notes);
    let prim = primitive(&doc, 0, 0);
    assert_eq!(
        prim.triangles.len(),
        2,
        "fan of the bow tie; the point-quad dropped"
    );
    let record = &doc.json["asset"]["extras"]["curvbake_obj_import"];
    assert_eq!(record["polygons_fan_fallback"], 1);
    assert_eq!(record["polygons_degenerate_dropped"], 1);
    assert_well_formed(&doc);
}

// ---------------------------------------------------------------- tests: real meshes

#[test]
fn suzanne_quads_are_split_along_a_diagonal_with_exact_counts() {
    let path = fixture("suzanne.obj");
    let obj = read_obj_text(&path);
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_well_formed(&doc);
    let quads = obj.faces.iter().filter(|f| f.len() == 4).count();
    let tris = obj.faces.iter().filter(|f| f.len() == 3).count();
    assert_eq!(quads, 468, "fixture unchanged");
    let expected_triangles = tris + 2 * quads;
    let triplets: HashSet<_> = obj.faces.iter().flatten().collect();

    assert_eq!(doc.json["meshes"].as_array().unwrap().len(), 1);
    let prim = primitive(&doc, 0, 0);
    assert_eq!(prim.triangles.len(), expected_triangles);
    assert_eq!(stats.triangles, expected_triangles);
    assert_eq!(prim.positions.len(), triplets.len());
    assert_eq!(stats.polygons_cdt, quads);
    assert!(prim.uvs.is_none());
    let normals = prim.normals.as_ref().expect("suzanne has normals");

    // Triangles come out face by face: map each back to its OBJ face.
    let mut t = 0;
    let mut vertex_of: HashMap<(usize, usize, usize), usize> = HashMap::new();
    for face in &obj.faces {
        let n = face.len() - 2;
        let mine = &prim.triangles[t..t + n];
        t += n;
        for tri in mine {
            for (&vi, k) in tri.iter().zip(0..) {
                // The vertex is one of this face's corners, by exact position and normal.
                let p = prim.positions[vi];
                let corner = face
                    .iter()
                    .find(|c| obj.v[c.0].map(|x| x as f32 as f64) == p)
                    .unwrap_or_else(|| panic!("vertex {k} of {tri:?} is not a corner"));
                let vn = obj.vn[corner.2];
                let len = (vn[0] * vn[0] + vn[1] * vn[1] + vn[2] * vn[2]).sqrt();
                for a in 0..3 {
                    assert!((normals[vi][a] - vn[a] / len).abs() < 1e-6);
                }
                assert_eq!(
                    *vertex_of.entry(*corner).or_insert(vi),
                    vi,
                    "one vertex per triplet"
                );
            }
        }
        if face.len() == 4 {
            // Two triangles sharing one diagonal of the quad, covering all four corners.
            let corners: Vec<[f64; 3]> = face.iter().map(|c| obj.v[c.0]).collect();
            let pos_index = |p: [f64; 3]| {
                corners
                    .iter()
                    .position(|c| c.map(|x| x as f32 as f64) == p)
                    .unwrap()
            };
            let a: HashSet<usize> = mine[0]
                .iter()
                .map(|&v| pos_index(prim.positions[v]))
                .collect();
            let b: HashSet<usize> = mine[1]
                .iter()
                .map(|&v| pos_index(prim.positions[v]))
                .collect();
            let shared: Vec<usize> = a.intersection(&b).copied().collect();
            assert_eq!(shared.len(), 2);
            assert_eq!(
                (shared[0] as i32 - shared[1] as i32).abs(),
                2,
                "a diagonal, not an edge"
            );
            assert_eq!(a.union(&b).count(), 4);
            // Winding follows the quad (Newell normal).
            let mut newell = [0.0; 3];
            for i in 0..4 {
                let (p, q) = (corners[i], corners[(i + 1) % 4]);
                newell[0] += (p[1] - q[1]) * (p[2] + q[2]);
                newell[1] += (p[2] - q[2]) * (p[0] + q[0]);
                newell[2] += (p[0] - q[0]) * (p[1] + q[1]);
            }
            for tri in mine {
                let [p, q, r] = tri.map(|v| prim.positions[v]);
                let e1 = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let e2 = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
                let cr = [
                    e1[1] * e2[2] - e1[2] * e2[1],
                    e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0],
                ];
                assert!(cr[0] * newell[0] + cr[1] * newell[1] + cr[2] * newell[2] > 0.0);
            }
        }
    }
    assert_eq!(t, prim.triangles.len());
}

#[test]
fn spot_uv_seams_split_vertices_with_identical_positions() {
    let path = fixture("spot.obj");
    let obj = read_obj_text(&path);
    // (--obj-normals none: the vertices exactly as the OBJ's triplets make them.)
    let doc = load_with_normals(&path, ObjNormals::None).unwrap().0;
    assert_well_formed(&doc);
    let prim = primitive(&doc, 0, 0);
    let uvs = prim.uvs.as_ref().expect("spot has texcoords");
    assert!(prim.normals.is_none());

    let triplets: HashSet<_> = obj.faces.iter().flatten().collect();
    let positions_used: HashSet<usize> = obj.faces.iter().flatten().map(|c| c.0).collect();
    assert_eq!(
        prim.positions.len(),
        triplets.len(),
        "one vertex per v/vt pair"
    );
    assert_eq!(prim.triangles.len(), obj.faces.len());
    assert!(
        triplets.len() > positions_used.len() + 100,
        "spot's seams split hundreds of vertices ({} pairs, {} positions)",
        triplets.len(),
        positions_used.len()
    );

    // Every corner: exact position and flipped texcoord; split twins share positions bit for bit.
    let mut vertices_of_position: HashMap<usize, HashSet<usize>> = HashMap::new();
    for (face, tri) in obj.faces.iter().zip(&prim.triangles) {
        for (c, &vi) in face.iter().zip(tri) {
            assert_eq!(prim.positions[vi], obj.v[c.0].map(|x| x as f32 as f64));
            let vt = obj.vt[c.1];
            assert_eq!(uvs[vi][0], vt[0] as f32 as f64);
            assert_eq!(
                uvs[vi][1],
                (1.0 - vt[1] as f32) as f64,
                "glTF v = 1 - OBJ v"
            );
            vertices_of_position.entry(c.0).or_default().insert(vi);
        }
    }
    let split: Vec<&HashSet<usize>> = vertices_of_position
        .values()
        .filter(|s| s.len() > 1)
        .collect();
    assert_eq!(
        split.iter().map(|s| s.len() - 1).sum::<usize>(),
        triplets.len() - positions_used.len()
    );
    for twins in split {
        let mut it = twins.iter();
        let first = prim.positions[*it.next().unwrap()];
        assert!(it.all(|&v| prim.positions[v] == first));
        let distinct_uvs: HashSet<[u64; 2]> =
            twins.iter().map(|&v| uvs[v].map(f64::to_bits)).collect();
        assert_eq!(
            distinct_uvs.len(),
            twins.len(),
            "split only where texcoords differ"
        );
    }
}

#[test]
fn every_real_mesh_converts_with_exact_counts() {
    for name in [
        "cow.obj",
        "fandisk.obj",
        "spot.obj",
        "suzanne.obj",
        "teapot.obj",
    ] {
        let path = fixture(name);
        let obj = read_obj_text(&path);
        // Exact counts of the import itself (generated normals would split at creases).
        let (doc, stats) = load_with_normals(&path, ObjNormals::None).unwrap();
        assert_well_formed(&doc);
        let triplets: HashSet<_> = obj.faces.iter().flatten().collect();
        let triangles: usize = obj.faces.iter().map(|f| f.len() - 2).sum();
        let prim = primitive(&doc, 0, 0);
        assert_eq!(prim.positions.len(), triplets.len(), "{name} vertices");
        assert_eq!(prim.triangles.len(), triangles, "{name} triangles");
        assert_eq!(stats.polygons, obj.faces.len(), "{name} polygons");
        assert_eq!(stats.polygons_fan + stats.polygons_degenerate, 0, "{name}");
        assert_eq!(doc.json["meshes"][0]["name"], name.trim_end_matches(".obj"));
    }
}

// ---------------------------------------------------------------- tests: structure

#[test]
fn objects_groups_and_materials_become_meshes_nodes_and_primitives() {
    let dir = temp_dir("structure");
    write(
        &dir,
        "mats.mtl",
        "newmtl red\nKd 1 0 0\nnewmtl glass\nKd 0.2 0.4 2.0\nd 0.5\n",
    );
    let text = "mtllib mats.mtl\n\
        v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\n\
        vn 0 0 2\nvn 0 0 0\n\
        o Plain\nf 1 2 3\n\
        o Box\nusemtl red\nf 1//1 2//1 3//1\nusemtl glass\nf 1//1 3//1 4//1\n\
        g Lid\nf 5//2 6//2 3//2 4//2\nl 1 2\nl 1 2 3 4 5\nf 1 2 1\n";
    let path = write(&dir, "scene.obj", text);
    let (doc, stats) = load_with_normals(&path, ObjNormals::None).unwrap();
    assert_well_formed(&doc);
    assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
    let meshes = doc.json["meshes"].as_array().unwrap();
    let names: Vec<&str> = meshes.iter().map(|m| m["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["Plain", "Box", "Lid"]);
    assert_eq!(doc.json["nodes"][2]["name"], "Lid");
    assert_eq!(
        meshes[1]["primitives"].as_array().unwrap().len(),
        2,
        "one per material"
    );
    let materials = doc.json["materials"].as_array().unwrap();
    assert_eq!(materials.len(), 3, "default, red, glass: only those used");
    // Faces before any usemtl get the shared default material.
    assert_eq!(materials[primitive(&doc, 0, 0).material]["name"], "default");
    let red = &materials[primitive(&doc, 1, 0).material];
    let glass = &materials[primitive(&doc, 1, 1).material];
    assert_eq!(red["name"], "red");
    assert_eq!(
        red["pbrMetallicRoughness"]["baseColorFactor"],
        serde_json::json!([1.0, 0.0, 0.0, 1.0])
    );
    assert_eq!(glass["alphaMode"], "BLEND");
    let bc = &glass["pbrMetallicRoughness"]["baseColorFactor"];
    assert_eq!(bc[2], 1.0, "Kd above 1 clamped to glTF's range");
    // OBJ's material state carries over a group change: the Lid is glass.
    let lid = primitive(&doc, 2, 0);
    assert_eq!(materials[lid.material]["name"], "glass");
    assert_eq!(lid.triangles.len(), 2);
    // The Lid's four vertices name the zero normal: repaired from the faces. (0,0,2) is
    // renormalised.
    assert_eq!(stats.normals_repaired, 4);
    let n = lid.normals.as_ref().unwrap();
    for v in n {
        let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-6);
    }
    assert_eq!(primitive(&doc, 1, 0).normals.unwrap()[0], [0.0, 0.0, 1.0]);
    assert!(
        primitive(&doc, 0, 0).normals.is_none(),
        "'f 1 2 3' has no normals"
    );
    assert_eq!(
        stats.points_and_lines, 2,
        "polylines are not faces, however long"
    );
    assert_eq!(stats.polygons_degenerate, 1, "f 1 2 1 dropped");
    assert_eq!(stats.triangles, 5);
}

#[test]
fn faces_without_texcoords_or_normals_get_none_instead_of_borrowed_ones() {
    // tobj would give the second face the first face's texcoord and normal; an engine gives it
    // none. It lands in its own primitive (one vertex layout per primitive).
    let dir = temp_dir("mixed");
    let path = write(
        &dir,
        "mixed.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.25 0.75\nvn 0 0 1\n\
         f 1/1/1 2/1/1 3/1/1\nf 2 4 3\nf 2//1 4//1 3//1\n",
    );
    let doc = load_with_normals(&path, ObjNormals::None).unwrap().0;
    assert_well_formed(&doc);
    let prims = doc.json["meshes"][0]["primitives"].as_array().unwrap();
    assert_eq!(prims.len(), 3);
    let full = primitive(&doc, 0, 0);
    assert_eq!(full.uvs.as_ref().unwrap()[0], [0.25, 0.25]);
    assert!(full.normals.is_some());
    let bare = primitive(&doc, 0, 1);
    assert!(bare.uvs.is_none() && bare.normals.is_none());
    assert_eq!(
        bare.positions,
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]
    );
    let normal_only = primitive(&doc, 0, 2);
    assert!(normal_only.uvs.is_none() && normal_only.normals.is_some());
}

#[test]
fn crlf_relative_indices_and_w_coordinates_are_read_like_lf() {
    let dir = temp_dir("crlf");
    let lf = "o Quad\nv 0 0 0\nv 2 0 0 2\nv 1 1 0\nv 0 1 0\nvt 0 0\nf -4/1 -3/1 -2/1 -1/1\n";
    let a = load_doc(&write(&dir, "lf.obj", lf)).unwrap();
    let b = load_doc(&write(&dir, "crlf.obj", &lf.replace('\n', "\r\n"))).unwrap();
    assert_eq!(a.json["meshes"], b.json["meshes"]);
    assert_eq!(a.buffers, b.buffers);
    assert_eq!(
        a.json["meshes"][0]["name"], "Quad",
        "no trailing CR in names"
    );
    let bom = load_doc(&write(&dir, "bom.obj", &format!("\u{feff}{}", &lf[7..]))).unwrap();
    assert_eq!(bom.buffers, a.buffers, "a UTF-8 BOM before 'v' is ignored");
    let prim = primitive(&a, 0, 0);
    assert_eq!(prim.triangles.len(), 2);
    assert!(
        prim.positions.contains(&[1.0, 0.0, 0.0]),
        "v 2 0 0 2 divides by w"
    );
}

#[test]
fn vertex_colours_become_color_0_only_when_every_vertex_has_one() {
    let dir = temp_dir("colours");
    let path = write(
        &dir,
        "c.obj",
        "v 0 0 0 1 0 0\nv 1 0 0 0 0.5 0\nv 1 1 0 0 0 2\nv 0 1 0 -1 1 1\nf 1 2 3 4\n",
    );
    let doc = load_doc(&path).unwrap();
    assert_well_formed(&doc);
    let p = &doc.json["meshes"][0]["primitives"][0];
    let (c, width) = accessor(&doc, p["attributes"]["COLOR_0"].as_u64().unwrap() as usize);
    assert_eq!(width, 3);
    let prim = primitive(&doc, 0, 0);
    // Vertex order follows first use; match colours through the positions.
    let expected = [
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([1.0, 0.0, 0.0], [0.0, 0.5, 0.0]),
        ([1.0, 1.0, 0.0], [0.0, 0.0, 1.0]), // 2 clamped to glTF's [0, 1]
        ([0.0, 1.0, 0.0], [0.0, 1.0, 1.0]), // -1 clamped
    ];
    for (pos, rgb) in expected {
        let v = prim.positions.iter().position(|q| *q == pos).unwrap();
        assert_eq!(&c[3 * v..3 * v + 3], &rgb);
    }
    // Colours on some lines only: not written (tobj would attach them to the wrong vertices),
    // with a warning; or, where tobj's colour list runs short, a clear error.
    let path = write(
        &dir,
        "partial.obj",
        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 5 5 5\nf 1 2 3\n",
    );
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert!(doc.json["meshes"][0]["primitives"][0]["attributes"]
        .get("COLOR_0")
        .is_none());
    assert!(
        stats.warnings[0].contains("only 3 of 4"),
        "{:?}",
        stats.warnings
    );
    let path = write(
        &dir,
        "short.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0 0 1 0\nf 1 2 3\n",
    );
    let e = load_doc(&path).unwrap_err().to_string();
    assert!(
        e.contains("short.obj") && e.contains("vertex colours"),
        "{e}"
    );
}

#[test]
fn material_library_outside_the_folder_is_not_read() {
    let dir = temp_dir("mtl-escape");
    let path = write(
        &dir,
        "a.obj",
        "mtllib ../../etc/passwd\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_eq!(stats.warnings.len(), 1);
    assert!(
        stats.warnings[0].contains("outside the OBJ's folder"),
        "{:?}",
        stats.warnings
    );
    assert_eq!(doc.json["materials"][0]["name"], "default");
    let record = &doc.json["asset"]["extras"]["curvbake_obj_import"];
    assert_eq!(record["warnings"].as_array().unwrap().len(), 1);
}

#[test]
fn short_colour_lines_in_a_material_library_are_skipped_with_a_warning() {
    // `Kd 1` made tobj's MTL reader panic; the line is skipped, the rest of the library read.
    let dir = temp_dir("mtl-short");
    write(
        &dir,
        "m.mtl",
        "newmtl red\nKd 1\nKa 0 0\nKs\nKe 1 1\nd 0.5\nnewmtl blue\nKd 0 0 1\n",
    );
    let path = write(
        &dir,
        "a.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\n",
    );
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_well_formed(&doc);
    let lines: Vec<&String> = stats.warnings.iter().collect();
    assert_eq!(lines.len(), 4, "{lines:?}");
    for (w, line) in lines.iter().zip(["line 2", "line 3", "line 4", "line 5"]) {
        assert!(w.contains("'m.mtl'") && w.contains(line), "{w}");
        assert!(!w.contains('\n'), "one line: {w}");
    }
    assert!(
        lines[0].contains("'Kd' needs 3 numbers, has 1"),
        "{}",
        lines[0]
    );
    let materials = doc.json["materials"].as_array().unwrap();
    assert_eq!(materials[0]["name"], "red");
    assert_eq!(
        materials[0]["pbrMetallicRoughness"]["baseColorFactor"],
        serde_json::json!([1.0, 1.0, 1.0, 0.5])
    );
    assert_eq!(materials[1]["name"], "blue");
    assert_eq!(
        materials[1]["pbrMetallicRoughness"]["baseColorFactor"],
        serde_json::json!([0.0, 0.0, 1.0, 1.0])
    );
}

#[test]
fn latin1_bytes_in_comments_and_names_are_read() {
    // Comments are bytes; names are read lossily (one invalid byte, one replacement character).
    let dir = temp_dir("latin1");
    let path = dir.join("latin1.obj");
    let text = b"# caf\xe9 cr\xe8me\nv 0 0 0\nv 1 0 0\nv 0 1 0\no caf\xe9\nf 1 2 3\n";
    std::fs::write(&path, text).unwrap();
    let doc = load_doc(&path).unwrap();
    assert_well_formed(&doc);
    assert_eq!(doc.json["meshes"][0]["name"], "caf\u{fffd}");
    assert_eq!(primitive(&doc, 0, 0).triangles.len(), 1);
    // A number that is not ASCII is still an error naming its line.
    std::fs::write(&path, b"v 0 0 0\nv 1 0\xe9 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = load_doc(&path).unwrap_err().to_string();
    assert!(
        e.contains("line 2") && e.contains("position parse error"),
        "{e}"
    );
}

#[test]
fn a_backslash_continues_a_line() {
    let dir = temp_dir("continuation");
    let text = "v 0 0 0\nv 1 0 \\\r\n 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\\n 3\nf 2 4 3\nv 1 x\n";
    let e = load_doc(&write(&dir, "c.obj", text))
        .unwrap_err()
        .to_string();
    // Line numbers stay physical: the bad `v` is line 9.
    assert!(
        e.contains("line 9") && e.contains("position parse error"),
        "{e}"
    );
    let doc = load_doc(&write(&dir, "c.obj", text.trim_end_matches("v 1 x\n"))).unwrap();
    let prim = primitive(&doc, 0, 0);
    assert_eq!(prim.triangles.len(), 2);
    assert!(prim.positions.contains(&[1.0, 0.0, 0.0]));
}

#[test]
fn one_object_switching_back_to_a_material_keeps_every_face() {
    // usemtl a, b, a in one object: the second run of `a` must not reuse the first's vertices.
    let dir = temp_dir("mtl-abab");
    write(&dir, "m.mtl", "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n");
    let mut text = String::from("mtllib m.mtl\n");
    for k in 0..3 {
        text += &format!("v {k} 0 0\nv {k}.5 0 0\nv {k} 1 0\n");
    }
    text += "usemtl a\nf 1 2 3\nusemtl b\nf 4 5 6\nusemtl a\nf 7 8 9\n";
    let doc = load_with_normals(&write(&dir, "a.obj", &text), ObjNormals::None)
        .unwrap()
        .0;
    let a = primitive(&doc, 0, 0);
    assert_eq!(a.positions.len(), 6);
    let xs: Vec<f64> = a.triangles.iter().map(|t| a.positions[t[0]][0]).collect();
    assert_eq!(xs, [0.0, 2.0]);
}

#[test]
fn import_agrees_with_tobj_on_what_loads() {
    // The import reads tobj's grammar: on random OBJ-like text (no material libraries, ASCII),
    // tobj failing means the import fails; tobj succeeding means the import succeeds unless the
    // file has no polygon or a non-finite number a face uses. Splitting into parallel ranges
    // must not matter: each file is also read padded to more than one range.
    let keywords = ["v", "vt", "vn", "l", "o", "g", "s", "#", "f", "p", "usemtl"];
    let numbers = [
        "0", "1", "0.5", "-2", "+3e2", "nan", "1e39", "x", ".5", "-0",
    ];
    let corners = [
        "1", "2", "3", "4", "-1", "-2", "1/1", "2//1", "3/1/1", "1/1/1/", "-7", "0", "9", "4/1",
        "1/2", "1/1/1/1", "+2", "//1",
    ];
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut next = |n: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % n as u64) as usize
    };
    let dir = temp_dir("tobj-agree");
    let (mut both_ok, mut both_err) = (0, 0);
    for case in 0..400 {
        let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.5\nvt 0 0\nvn 0 0 1\n");
        for _ in 0..8 {
            let (keyword, args): (&str, &[&str]) = match next(5) {
                0 => (keywords[next(keywords.len())], &numbers),
                // Mostly valid corners, sometimes any (bad syntax, out of range).
                _ if next(10) == 0 => ("f", &corners),
                _ => ("f", &corners[..9]),
            };
            text += keyword;
            for _ in 0..next(7) {
                text += " ";
                text += args[next(args.len())];
            }
            text += "\n";
        }
        let options = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ignore_points: false,
            ignore_lines: false,
        };
        let reference = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
            Err(tobj::LoadError::OpenFileFailed)
        });
        // A comment of 600 KB in front splits the file into ranges read in parallel.
        let padded = format!("# {}\n{text}", "x".repeat(600 << 10));
        for (name, body) in [("plain", &text), ("padded", &padded)] {
            let path = write(&dir, &format!("case{case}-{name}.obj"), body);
            let ours = load_doc(&path);
            match (&reference, &ours) {
                (Err(e), Ok(_)) => {
                    panic!("case {case} ({name}): tobj failed ({e}), import loaded:\n{text}")
                }
                (Ok(_), Err(e)) => {
                    let e = e.to_string();
                    assert!(
                        e.contains("no polygons") || e.contains("non-finite"),
                        "case {case} ({name}): tobj loaded, import failed: {e}\n{text}"
                    );
                }
                (Ok(_), Ok(_)) => both_ok += 1,
                (Err(_), Err(_)) => both_err += 1,
            }
        }
    }
    assert!(
        both_ok > 100 && both_err > 100,
        "{both_ok} loaded, {both_err} failed"
    );
}

// ---------------------------------------------------------------- tests: errors

fn load_err(test: &str, text: &str) -> String {
    let dir = temp_dir(test);
    let path = write(&dir, "bad.obj", text);
    let e = load_doc(&path).expect_err("must fail").to_string();
    assert!(e.contains("bad.obj"), "error names the file: {e}");
    e
}

#[test]
fn errors_name_file_and_line() {
    let e = load_err(
        "oob",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\nf 1 2 9\ng next\n",
    );
    assert!(
        e.contains("line 6") && e.contains("position ('v') 9"),
        "{e}"
    );
    let e = load_err("zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    assert!(e.contains("line 4") && e.contains("start at 1"), "{e}");
    let e = load_err("nan", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(
        e.contains("line 2") && e.contains("non-finite position"),
        "{e}"
    );
    let e = load_err(
        "overflow",
        "v 0 0 0\nv 1 0 0\nvt 1e39 0\nv 0 1 0\nf 1/1 2/1 3/1\n",
    );
    assert!(
        e.contains("line 3") && e.contains("non-finite texcoord"),
        "{e}"
    );
    let e = load_err("parse", "v 0 0 0\nv 1 zero 0\n");
    assert!(
        e.contains("line 2") && e.contains("position parse error"),
        "{e}"
    );
    let e = load_err("face", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n");
    assert!(
        e.contains("line 4") && e.contains("face parse error"),
        "{e}"
    );
    let e = load_err("colors", "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert!(e.contains("vertex colours"), "{e}");
    let e = load_err("empty", "# nothing\nv 0 0 0\n");
    assert!(e.contains("no polygons"), "{e}");
    let missing = std::env::temp_dir().join("curvbake-obj-missing-file.obj");
    let e = load_doc(&missing).unwrap_err().to_string();
    assert!(
        e.contains("curvbake-obj-missing-file.obj") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn garbage_never_panics() {
    // Deterministic xorshift fuzz over OBJ-like tokens: any outcome but a panic is fine, and a
    // success is a well-formed document.
    let keywords = ["v", "vt", "vn", "l", "o", "g", "usemtl", "s", "#", "f"];
    let numbers = ["0", "1", "0.5", "-2", "3e2", "nan", "1e39", "x", "A"];
    // The first nine corners exist; the last five may not.
    let corners = [
        "1", "2", "3", "4", "-1", "-2", "1/1", "2//1", "3/1/1", "-7", "0", "9", "4/1", "1/2",
    ];
    let mut s = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = |n: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % n as u64) as usize
    };
    let dir = temp_dir("fuzz");
    let mut ok = 0;
    for case in 0..300 {
        let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0.5\nvt 0 0\nvn 0 0 1\n");
        for _ in 0..6 {
            let (keyword, args): (&str, &[&str]) = match next(6) {
                0 => (keywords[next(keywords.len())], &numbers),
                _ => ("f", &corners[..9 + (next(3) / 2) * 5]),
            };
            text += keyword;
            for _ in 0..next(7) {
                text += " ";
                text += args[next(args.len())];
            }
            text += "\n";
        }
        let path = write(&dir, &format!("case{case}.obj"), &text);
        match load_doc(&path) {
            Ok(doc) => {
                assert_well_formed(&doc);
                ok += 1;
            }
            Err(e) => {
                if std::env::var_os("FUZZ_DEBUG").is_some() {
                    eprintln!("{e}");
                }
            }
        }
    }
    // Both outcomes must be exercised for the test to mean anything.
    assert!(ok > 30 && ok < 270, "{ok} of 300 random files loaded");
}

// ---------------------------------------------------------------- tests: generated normals

/// A UV sphere (radius 2, `nlat` x `nlon`) as OBJ text without `vn`: quads and polar
/// triangles, with a `vt` seam (the first column's texcoords duplicated at u = 1).
fn sphere_obj(nlat: usize, nlon: usize) -> String {
    let mut t = String::new();
    t.push_str("v 0 0 2\n");
    for i in 1..nlat {
        let th = std::f64::consts::PI * i as f64 / nlat as f64;
        for j in 0..nlon {
            let ph = std::f64::consts::TAU * j as f64 / nlon as f64;
            t.push_str(&format!(
                "v {} {} {}\n",
                2.0 * th.sin() * ph.cos(),
                2.0 * th.sin() * ph.sin(),
                2.0 * th.cos()
            ));
        }
    }
    t.push_str("v 0 0 -2\n");
    for i in 0..=nlat {
        for j in 0..=nlon {
            t.push_str(&format!(
                "vt {} {}\n",
                j as f64 / nlon as f64,
                1.0 - i as f64 / nlat as f64
            ));
        }
    }
    let v = |i: usize, j: usize| -> usize {
        match i {
            0 => 1,
            i if i == nlat => 2 + (nlat - 1) * nlon,
            _ => 2 + (i - 1) * nlon + j % nlon,
        }
    };
    let vt = |i: usize, j: usize| 1 + i * (nlon + 1) + j;
    for i in 0..nlat {
        for j in 0..nlon {
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let mut f: Vec<String> = c
                .iter()
                .map(|&(a, b)| format!("{}/{}", v(a, b), vt(a, b)))
                .collect();
            if i == 0 {
                f.remove(3);
            } else if i == nlat - 1 {
                f.remove(2);
            }
            t.push_str(&format!("f {}\n", f.join(" ")));
        }
    }
    t
}

#[test]
fn obj_without_normals_gets_smooth_normals_of_the_analytic_sphere() {
    let dir = temp_dir("gen_normals");
    let mut errors = Vec::new();
    for (nlat, nlon) in [(24, 48), (48, 96)] {
        let path = write(&dir, &format!("sphere{nlat}.obj"), &sphere_obj(nlat, nlon));
        let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
        assert_well_formed(&doc);
        let prim = primitive(&doc, 0, 0);
        let n = prim.normals.as_ref().expect("NORMAL generated");
        let mut angles: Vec<f64> = prim
            .positions
            .iter()
            .zip(n)
            .map(|(p, n)| {
                let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
                let dot = (0..3).map(|k| p[k] / l * n[k]).sum::<f64>();
                dot.clamp(-1.0, 1.0).acos().to_degrees()
            })
            .collect();
        angles.sort_by(f64::total_cmp);
        errors.push((angles[angles.len() / 2], angles[angles.len() - 1]));
        // Smooth across the UV seam: no vertex added beyond the v/vt split.
        let raw = primitive(&load_with_normals(&path, ObjNormals::None).unwrap().0, 0, 0);
        assert!(raw.normals.is_none());
        assert_eq!(prim.positions.len(), raw.positions.len());
        assert_eq!(stats.normals_generated, prim.positions.len());
        let rec = &doc.json["asset"]["extras"]["curvbake_obj_import"];
        assert_eq!(rec["normals_smoothing"], "crease 60°");
        // Seam twins (same position, different texcoord) have the same normal.
        for a in 0..prim.positions.len() {
            for b in a + 1..prim.positions.len() {
                if prim.positions[a] == prim.positions[b] {
                    assert_eq!(n[a], n[b]);
                }
            }
        }
    }
    // Area-weighted normals lean towards the larger (equator-side) faces by O(edge length):
    // 0.79° median / 1.87° worst at 24 x 48, and half that at twice the resolution.
    let ((m1, w1), (m2, w2)) = (errors[0], errors[1]);
    assert!(m1 < 1.0 && w1 < 2.0, "{errors:?}");
    assert!(
        m2 < 0.6 * m1 && w2 < 0.6 * w1,
        "converges to the analytic normal: {errors:?}"
    );
}

const CUBE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
    f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";

#[test]
fn cube_keeps_hard_edges_and_smoothing_groups_decide_when_present() {
    let dir = temp_dir("gen_normals_cube");
    let path = write(&dir, "cube.obj", CUBE);
    let doc = load_doc(&path).unwrap();
    assert_well_formed(&doc);
    let prim = primitive(&doc, 0, 0);
    let n = prim.normals.as_ref().unwrap();
    assert_eq!(prim.positions.len(), 24, "every corner split: 6 faces x 4");
    for t in &prim.triangles {
        let [a, b, c] = t.map(|i| prim.positions[i]);
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let f = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let l = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        for &v in t {
            for k in 0..3 {
                assert_eq!(n[v][k], f[k] / l, "flat face normal");
            }
        }
    }
    // `s 1`: one smoothing group -> 8 smooth vertices pointing out of the corners.
    let path = write(&dir, "cube_s1.obj", &format!("s 1\n{CUBE}"));
    let prim = primitive(&load_doc(&path).unwrap(), 0, 0);
    assert_eq!(prim.positions.len(), 8);
    for (p, n) in prim.positions.iter().zip(prim.normals.as_ref().unwrap()) {
        for k in 0..3 {
            assert_eq!(n[k] > 0.0, p[k] > 0.5);
        }
    }
    // `s off` -> flat, whatever the angle (a 179° crease angle would smooth the cube).
    let path = write(&dir, "cube_soff.obj", &format!("s off\n{CUBE}"));
    let (doc, stats) = load_with_normals(
        &path,
        ObjNormals::Auto {
            crease_degrees: 179.0,
        },
    )
    .unwrap();
    assert_eq!(primitive(&doc, 0, 0).positions.len(), 24);
    assert_eq!(stats.normals_smoothing, "smoothing groups");
    let prim = primitive(
        &load_with_normals(
            &write(&dir, "c.obj", CUBE),
            ObjNormals::Auto {
                crease_degrees: 179.0,
            },
        )
        .unwrap()
        .0,
        0,
        0,
    );
    assert_eq!(prim.positions.len(), 8, "crease 179°: smooth");
}

#[test]
fn spot_gets_normals_without_inflating_its_vertices() {
    let path = fixture("spot.obj");
    let raw = primitive(&load_with_normals(&path, ObjNormals::None).unwrap().0, 0, 0);
    let (doc, stats) = load(&path, &ObjOptions::default()).unwrap();
    assert_well_formed(&doc);
    let prim = primitive(&doc, 0, 0);
    assert!(prim.normals.is_some());
    assert_eq!(stats.normals_generated, prim.positions.len());
    // Spot is smooth: 3225 -> 3301 vertices (the 60° crease splits at ears and horns), not
    // the 17 564 of a re-export with every face sharp; at most 3 % more.
    assert!(
        prim.positions.len() * 100 <= raw.positions.len() * 103,
        "{} -> {}",
        raw.positions.len(),
        prim.positions.len()
    );
}
