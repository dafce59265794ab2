//! Models -> glTF: one mesh per object/group, one primitive per material and vertex layout,
//! a glTF vertex per distinct (v, vt, vn) triplet in a primitive, n-gons triangulated
//! ([`polygon`](super::polygon)), normals generated ([`normals`]) or repaired, all data in
//! buffer 0.

use super::models::Model;
use super::mtl::Material;
use super::normals;
use super::parse::{Parsed, MISSING};
use super::polygon::{triangulate_polygon, PolygonOutcome};
use super::ObjStats;
use crate::gltf::accessor::{FLOAT, UNSIGNED_INT, UNSIGNED_SHORT};
use crate::gltf::append::{self, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER};
use serde_json::{json, Map, Value};
use std::collections::HashMap;

/// How many individual polygon notes the stats (and the asset extras) keep.
const MAX_NOTES: usize = 16;

/// One glTF primitive being assembled.
#[derive(Default)]
struct PrimitiveData {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    colors: Vec<[f32; 3]>,
    /// The OBJ position (`v` index) of each vertex.
    source: Vec<u32>,
    triangles: Vec<[u32; 3]>,
    /// The `s` smoothing group of each triangle's face.
    groups: Vec<u32>,
}

/// The vertex of each (primitive, v, vt, vn) of one mesh: the first triplet seen at each OBJ
/// position inline (most positions have one), further ones (seams, other primitives) in a
/// foldhash map; only lookups are made, so no output depends on an order.
#[derive(Default)]
struct VertexIndex {
    /// (primitive, vt, vn, vertex) per position; vertex u32::MAX: none yet.
    first: Vec<[u32; 4]>,
    touched: Vec<u32>,
    more: foldhash::HashMap<(u32, [u32; 3]), u32>,
}

impl VertexIndex {
    fn new(positions: usize) -> Self {
        VertexIndex {
            first: vec![[0, 0, 0, u32::MAX]; positions],
            ..Self::default()
        }
    }

    /// The vertex of `(prim, v, vt, vn)` if it was inserted.
    fn get(&self, prim: u32, key: [u32; 3]) -> Option<u32> {
        let f = self.first[key[0] as usize];
        if f[3] == u32::MAX {
            None
        } else if f[..3] == [prim, key[1], key[2]] {
            Some(f[3])
        } else {
            self.more.get(&(prim, key)).copied()
        }
    }

    fn insert(&mut self, prim: u32, key: [u32; 3], vertex: u32) {
        let f = &mut self.first[key[0] as usize];
        if f[3] == u32::MAX {
            *f = [prim, key[1], key[2], vertex];
            self.touched.push(key[0]);
        } else {
            self.more.insert((prim, key), vertex);
        }
    }

    fn clear(&mut self) {
        for &v in &self.touched {
            self.first[v as usize][3] = u32::MAX;
        }
        self.touched.clear();
        self.more.clear();
    }
}

impl PrimitiveData {
    /// Creates the vertex for an OBJ index triplet (position, flipped texcoord, normal, and the
    /// position's colour when `colors`); `position` is the triplet's position, already looked up.
    fn push_vertex(&mut self, key: [u32; 3], position: [f64; 3], p: &Parsed, colors: bool) -> u32 {
        let [pi, ti, ni] = key.map(|i| i as usize);
        if colors {
            // glTF colours are linear [0, 1]; OBJ's are unconstrained.
            let rgb = &p.colors[3 * pi..3 * pi + 3];
            self.colors
                .push([rgb[0], rgb[1], rgb[2]].map(|x| x.clamp(0.0, 1.0)));
        }
        if key[1] != MISSING {
            // OBJ's v axis points up from the bottom-left; glTF's down from the top-left.
            let uv = &p.texcoords[2 * ti..2 * ti + 2];
            self.texcoords.push([uv[0], 1.0 - uv[1]]);
        }
        if key[2] != MISSING {
            let nv = &p.normals[3 * ni..3 * ni + 3];
            self.normals.push([nv[0], nv[1], nv[2]]);
        }
        // Exact: the f64 came from this f32.
        self.positions.push(position.map(|x| x as f32));
        self.source.push(key[0]);
        self.positions.len() as u32 - 1
    }
}

/// Collects meshes, materials and binary data in output order.
pub(super) struct Builder<'a> {
    parsed: &'a Parsed,
    materials_in: &'a [Material],
    vertex_index: VertexIndex,
    /// Position classes for generated normals, made on first need.
    position_ids: Option<PositionIds>,
    pub bin: Vec<u8>,
    buffer_views: Vec<Value>,
    accessors: Vec<Value>,
    pub meshes: Vec<Value>,
    nodes: Vec<Value>,
    materials: Vec<Value>,
    /// Library material index (None = no material) -> glTF material index.
    material_index: HashMap<Option<usize>, usize>,
    /// Write COLOR_0 from the `v` lines' colours.
    colors: bool,
    /// Generate NORMAL for faces without `vn` (None: don't).
    smoothing: Option<normals::Smoothing>,
}

impl<'a> Builder<'a> {
    pub fn new(
        parsed: &'a Parsed,
        materials: &'a [Material],
        colors: bool,
        smoothing: Option<normals::Smoothing>,
    ) -> Self {
        Builder {
            parsed,
            materials_in: materials,
            vertex_index: VertexIndex::new(parsed.positions.len() / 3),
            position_ids: None,
            bin: Vec::new(),
            buffer_views: Vec::new(),
            accessors: Vec::new(),
            meshes: Vec::new(),
            nodes: Vec::new(),
            materials: Vec::new(),
            material_index: HashMap::new(),
            colors,
            smoothing,
        }
    }

    /// Adds one mesh (one node) from consecutive models sharing a name; one primitive per
    /// material and vertex layout. Objects whose faces are all points/lines/degenerate add
    /// nothing.
    pub fn add_mesh(&mut self, name: &str, models: &[Model], stats: &mut ObjStats) {
        let mut prims: Vec<(Layout, PrimitiveData)> = Vec::new();
        let mut face_number = 0usize;
        for model in models {
            let mat = model.material.filter(|&m| m < self.materials_in.len());
            self.add_faces(name, model, mat, &mut prims, &mut face_number, stats);
        }
        self.vertex_index.clear();
        prims.retain(|(_, p)| !p.triangles.is_empty());
        let missing = prims.iter().any(|(_, p)| p.normals.is_empty());
        if let (Some(sm), true) = (self.smoothing, missing) {
            let positions = &self.parsed.positions;
            let ids = self
                .position_ids
                .get_or_insert_with(|| PositionIds::new(positions));
            stats.normals_generated += generate_normals(&mut prims, sm, ids);
        }
        let mut primitives = Vec::new();
        for ((mat, _, _), mut prim) in prims {
            if prim.triangles.is_empty() {
                continue;
            }
            stats.normals_repaired += repair_normals(&mut prim);
            stats.triangles += prim.triangles.len();
            stats.vertices += prim.positions.len();
            let material = self.material(mat);
            primitives.push(self.write_primitive(&prim, material));
        }
        if primitives.is_empty() {
            return;
        }
        let mesh = self.meshes.len();
        self.meshes
            .push(json!({ "name": name, "primitives": primitives }));
        self.nodes.push(json!({ "name": name, "mesh": mesh }));
    }

    /// The glTF material index for a library material (None: the shared default), created on
    /// first use so no unused material is written.
    fn material(&mut self, mat: Option<usize>) -> usize {
        if let Some(&i) = self.material_index.get(&mat) {
            return i;
        }
        let unit = |x: f32| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                1.0
            }
        };
        let value = match mat.map(|m| &self.materials_in[m]) {
            Some(m) => {
                let kd = m.diffuse.unwrap_or([1.0, 1.0, 1.0]).map(unit);
                let alpha = unit(m.dissolve.unwrap_or(1.0));
                let mut v = json!({
                    "name": m.name,
                    "pbrMetallicRoughness": {
                        "baseColorFactor": [kd[0], kd[1], kd[2], alpha],
                        "metallicFactor": 0.0,
                        "roughnessFactor": 1.0
                    }
                });
                if alpha < 1.0 {
                    v["alphaMode"] = json!("BLEND");
                }
                v
            }
            None => json!({
                "name": "default",
                "pbrMetallicRoughness": { "metallicFactor": 0.0, "roughnessFactor": 1.0 }
            }),
        };
        let i = self.materials.len();
        self.materials.push(value);
        self.material_index.insert(mat, i);
        i
    }

    /// Appends a 4-byte aligned bufferView holding `data` (as [`append`] lays it out); returns
    /// its index.
    fn push_view<T, const W: usize>(
        &mut self,
        values: &[T],
        le_bytes: impl Fn(&T) -> [u8; W],
        target: u64,
    ) -> usize {
        let offset = append::append_aligned(&mut self.bin, &[]);
        let len = values.len() * W;
        self.bin.resize(offset + len, 0);
        for (out, v) in self.bin[offset..].chunks_exact_mut(W).zip(values) {
            out.copy_from_slice(&le_bytes(v));
        }
        self.buffer_views
            .push(append::view_json(offset, len, target));
        self.buffer_views.len() - 1
    }

    /// Appends a float accessor over `values` (VEC2/VEC3); POSITION gets min/max.
    fn push_float_accessor<const N: usize>(&mut self, values: &[[f32; N]], min_max: bool) -> usize {
        let flat = values.as_flattened();
        let view = self.push_view(flat, |x| x.to_le_bytes(), ARRAY_BUFFER);
        let mut acc = json!({
            "bufferView": view,
            "componentType": FLOAT,
            "count": values.len(),
            "type": if N == 2 { "VEC2" } else { "VEC3" }
        });
        if min_max {
            let (lo, hi) = append::min_max(flat, N);
            acc["min"] = json!(lo);
            acc["max"] = json!(hi);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn write_primitive(&mut self, prim: &PrimitiveData, material: usize) -> Value {
        let mut attributes = Map::new();
        let pos = self.push_float_accessor(&prim.positions, true);
        attributes.insert("POSITION".into(), json!(pos));
        if !prim.normals.is_empty() {
            let nrm = self.push_float_accessor(&prim.normals, false);
            attributes.insert("NORMAL".into(), json!(nrm));
        }
        if !prim.texcoords.is_empty() {
            let uv = self.push_float_accessor(&prim.texcoords, false);
            attributes.insert("TEXCOORD_0".into(), json!(uv));
        }
        if !prim.colors.is_empty() {
            let color = self.push_float_accessor(&prim.colors, false);
            attributes.insert("COLOR_0".into(), json!(color));
        }
        // u16 indices when they fit, as exporters do; u32 otherwise.
        let flat = prim.triangles.as_flattened();
        let (view, component) = if prim.positions.len() <= u16::MAX as usize {
            let view = self.push_view(flat, |&i| (i as u16).to_le_bytes(), ELEMENT_ARRAY_BUFFER);
            (view, UNSIGNED_SHORT)
        } else {
            let view = self.push_view(flat, |i| i.to_le_bytes(), ELEMENT_ARRAY_BUFFER);
            (view, UNSIGNED_INT)
        };
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": component,
            "count": prim.triangles.len() * 3,
            "type": "SCALAR"
        }));
        let indices = self.accessors.len() - 1;
        json!({
            "attributes": attributes,
            "indices": indices,
            "material": material,
            "mode": 4
        })
    }

    /// The complete glTF JSON (buffer 0 without a `uri`, like a GLB's BIN chunk).
    pub fn finish(&mut self, stats: &ObjStats) -> Value {
        append::append_aligned(&mut self.bin, &[]);
        let node_indices: Vec<usize> = (0..self.nodes.len()).collect();
        json!({
            "asset": {
                "version": "2.0",
                "generator": concat!("curvbake ", env!("CARGO_PKG_VERSION"), " OBJ import"),
                "extras": { "curvbake_obj_import": import_record(stats) }
            },
            "scene": 0,
            "scenes": [{ "nodes": node_indices }],
            "nodes": self.nodes,
            "meshes": self.meshes,
            "materials": self.materials,
            "accessors": self.accessors,
            "bufferViews": self.buffer_views,
            "buffers": [{ "byteLength": self.bin.len() }]
        })
    }

    /// Adds the faces of one model (material `mat`) to the primitive of each face's layout in
    /// `prims`: splits vertices by index triplet and triangulates each face. `face_number`
    /// counts faces across the object (for notes).
    fn add_faces(
        &mut self,
        object: &str,
        model: &Model,
        mat: Option<usize>,
        prims: &mut Vec<(Layout, PrimitiveData)>,
        face_number: &mut usize,
        stats: &mut ObjStats,
    ) {
        let p = self.parsed;
        let mut corner = model.corners.start;
        let mut corner_pos: Vec<[f64; 3]> = Vec::new();
        let mut corner_key: Vec<[u32; 3]> = Vec::new();
        let mut local: Vec<[u32; 3]> = Vec::new();
        for face in &p.faces[model.faces.clone()] {
            let arity = face.arity as usize;
            let has_uv = model.has_texcoords && face.uv;
            let has_normal = model.has_normals && face.normal;
            let corners = &p.corners[corner..corner + arity];
            corner += arity;
            *face_number += 1;
            if arity < 3 || face.line {
                stats.points_and_lines += 1;
                continue;
            }
            stats.polygons += 1;
            let layout = (mat, has_uv, has_normal);
            if arity == 3 {
                let key = |&[v, t, n]: &[u32; 3]| {
                    let t = if has_uv { t } else { MISSING };
                    let n = if has_normal { n } else { MISSING };
                    [v, t, n]
                };
                let keys = [&corners[0], &corners[1], &corners[2]].map(key);
                let slot = Self::primitive_slot(prims, layout);
                if !self.add_triangle(&mut prims[slot].1, slot, keys, face.group) {
                    stats.polygons_degenerate += 1;
                    if stats.notes.len() < MAX_NOTES {
                        stats.notes.push(format!(
                            "object '{object}' face {}: triangle repeats a vertex: dropped",
                            *face_number
                        ));
                    }
                }
                continue;
            }
            corner_pos.clear();
            corner_key.clear();
            for &[v, t, n] in corners {
                let at = 3 * v as usize;
                let xyz = &p.positions[at..at + 3];
                corner_pos.push([xyz[0], xyz[1], xyz[2]].map(f64::from));
                let t = if has_uv { t } else { MISSING };
                let n = if has_normal { n } else { MISSING };
                corner_key.push([v, t, n]);
            }

            local.clear();
            let outcome = triangulate_polygon(&corner_pos, &mut local);
            let note = |stats: &mut ObjStats, what: String| {
                if stats.notes.len() < MAX_NOTES {
                    stats
                        .notes
                        .push(format!("object '{object}' face {}: {what}", *face_number));
                }
            };
            match outcome {
                PolygonOutcome::Cdt => stats.polygons_cdt += 1,
                PolygonOutcome::Fan(reason) => {
                    stats.polygons_fan += 1;
                    note(
                        stats,
                        format!("{arity}-gon triangulated as a fan ({reason})"),
                    );
                }
                PolygonOutcome::Degenerate => {
                    stats.polygons_degenerate += 1;
                    note(stats, format!("{arity}-gon has no area: dropped"));
                }
                PolygonOutcome::Triangle => {}
            }
            // A triangle repeating a vertex (same index triplet) has no area: not kept.
            local.retain(|t| {
                let [a, b, c] = t.map(|k| corner_key[k as usize]);
                a != b && b != c && a != c
            });
            // Vertices only for corners that a kept triangle uses, so no vertex is left unused.
            let slot = Self::primitive_slot(prims, layout);
            let prim = &mut prims[slot].1;
            let before = prim.triangles.len();
            for t in &local {
                let mut tri = [0u32; 3];
                for (out, &k) in tri.iter_mut().zip(t) {
                    let key = corner_key[k as usize];
                    *out = match self.vertex_index.get(slot as u32, key) {
                        Some(v) => v,
                        None => {
                            let v = prim.push_vertex(key, corner_pos[k as usize], p, self.colors);
                            self.vertex_index.insert(slot as u32, key, v);
                            v
                        }
                    };
                }
                prim.triangles.push(tri);
                prim.groups.push(face.group);
            }
            if outcome == PolygonOutcome::Triangle && prim.triangles.len() == before {
                stats.polygons_degenerate += 1;
                note(stats, "triangle repeats a vertex: dropped".to_owned());
            }
        }
    }

    /// The index in `prims` of the primitive with `layout`, created (last) on first use.
    fn primitive_slot(prims: &mut Vec<(Layout, PrimitiveData)>, layout: Layout) -> usize {
        match prims.iter().rposition(|(l, _)| *l == layout) {
            Some(s) => s,
            None => {
                prims.push((layout, PrimitiveData::default()));
                prims.len() - 1
            }
        }
    }

    /// Adds one triangle face (index triplets `keys`, smoothing group `group`) to primitive
    /// `slot`, creating its vertices in corner order; what [`Self::add_faces`] does for a face
    /// of three corners. Returns false (nothing added) when two corners are one triplet.
    fn add_triangle(
        &mut self,
        prim: &mut PrimitiveData,
        slot: usize,
        keys: [[u32; 3]; 3],
        group: u32,
    ) -> bool {
        let [a, b, c] = keys;
        if a == b || b == c || a == c {
            return false;
        }
        let p = self.parsed;
        let tri = keys.map(|key| match self.vertex_index.get(slot as u32, key) {
            Some(v) => v,
            None => {
                let at = 3 * key[0] as usize;
                let xyz = &p.positions[at..at + 3];
                let position = [xyz[0], xyz[1], xyz[2]].map(f64::from);
                let v = prim.push_vertex(key, position, p, self.colors);
                self.vertex_index.insert(slot as u32, key, v);
                v
            }
        });
        prim.triangles.push(tri);
        prim.groups.push(group);
        true
    }
}

/// What reaches the output's `asset.extras`: counts of everything not copied as-is.
fn import_record(stats: &ObjStats) -> Value {
    json!({
        "polygons": stats.polygons,
        "polygons_triangulated_cdt": stats.polygons_cdt,
        "polygons_fan_fallback": stats.polygons_fan,
        "polygons_degenerate_dropped": stats.polygons_degenerate,
        "points_and_lines_skipped": stats.points_and_lines,
        "normals_repaired": stats.normals_repaired,
        "normals_generated": stats.normals_generated,
        "normals_smoothing": stats.normals_smoothing,
        "notes": stats.notes,
        "warnings": stats.warnings
    })
}

/// A primitive's key: material and which attributes its vertices carry (one vertex layout per
/// primitive, so faces with and without texcoords/normals go to different primitives).
type Layout = (Option<usize>, bool, bool);

/// Exact-position classes of the file's OBJ positions (equal f32 bits share one class), so
/// generated normals are smooth across UV seams and across repeated `v` lines alike.
struct PositionIds {
    /// The first position of each position's class.
    class: Vec<u32>,
    /// Scratch: class -> id within the mesh being built (u32::MAX: none yet).
    local: Vec<u32>,
}

impl PositionIds {
    /// One pass in file order: a position's class is the first position with its bits.
    fn new(positions: &[f32]) -> Self {
        let n = positions.len() / 3;
        let mut first: foldhash::HashMap<[u32; 3], u32> = foldhash::HashMap::default();
        first.reserve(n);
        let class = positions
            .chunks_exact(3)
            .zip(0u32..)
            .map(|(p, i)| {
                let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
                *first.entry(key).or_insert(i)
            })
            .collect();
        PositionIds {
            class,
            local: vec![u32::MAX; n],
        }
    }
}

/// Gives every primitive of one mesh that has no normals generated ones ([`normals`]), smooth
/// across primitives and UV seams (vertices are identified by exact position), and splits its
/// vertices where corners of one vertex get different normals. Returns the number of vertices
/// that got a generated normal. Cost: O(triangles * valence).
fn generate_normals(
    prims: &mut [(Layout, PrimitiveData)],
    smoothing: normals::Smoothing,
    ids: &mut PositionIds,
) -> usize {
    if prims.iter().all(|(_, p)| !p.normals.is_empty()) {
        return 0;
    }
    let vertices: usize = prims.iter().map(|(_, p)| p.positions.len()).sum();
    let (mut pos, mut idv) = (Vec::with_capacity(vertices), Vec::with_capacity(vertices));
    let mut touched = Vec::new();
    let mut first_tri = Vec::with_capacity(prims.len());
    // One primitive (the common case) is solved on its own arrays; several are concatenated
    // with their vertices renumbered.
    let (mut tris, mut groups) = (Vec::new(), Vec::new());
    let mut triangles = 0;
    for (_, p) in prims.iter() {
        let off = pos.len() as u32;
        first_tri.push(triangles);
        triangles += p.triangles.len();
        for (v, &source) in p.positions.iter().zip(&p.source) {
            let class = ids.class[source as usize] as usize;
            if ids.local[class] == u32::MAX {
                ids.local[class] = touched.len() as u32;
                touched.push(class);
            }
            idv.push(ids.local[class]);
            pos.push(v.map(f64::from));
        }
        if prims.len() > 1 {
            tris.extend(p.triangles.iter().map(|t| t.map(|i| i + off)));
            groups.extend_from_slice(&p.groups);
        }
    }
    let (tris, groups): (&[[u32; 3]], &[u32]) = match &*prims {
        [(_, p)] => (&p.triangles, &p.groups),
        _ => (&tris, &groups),
    };
    let mesh = (&pos[..], &idv[..], touched.len());
    let (corner, _) = normals::corner_normals_counted(mesh, tris, groups, smoothing);
    for &class in &touched {
        ids.local[class] = u32::MAX;
    }
    let mut generated = 0;
    for ((_, p), &t0) in prims.iter_mut().zip(&first_tri) {
        if p.normals.is_empty() {
            p.split_by_corner_normals(&corner, 3 * t0);
            generated += p.positions.len();
        }
    }
    generated
}

impl PrimitiveData {
    /// Sets NORMAL from one normal per corner (this primitive's corners from `corner0` on in
    /// `corner`), duplicating a vertex (position, texcoord, colour) for every distinct normal
    /// its corners get. Vertex order: first use.
    fn split_by_corner_normals(&mut self, corner: &normals::CornerSlots, corner0: usize) {
        // The new vertex of each (old vertex, normal bits): the first inline, others in a map.
        let mut first: Vec<([u32; 3], u32)> = vec![([0; 3], u32::MAX); self.positions.len()];
        let mut more: foldhash::HashMap<(u32, [u32; 3]), u32> = Default::default();
        // Most vertices keep one normal: room for one new vertex each.
        let n = self.positions.len();
        let cap = |on: bool| if on { n } else { 0 };
        let (mut pos, mut uv, mut col, mut nrm, mut src) = (
            Vec::with_capacity(n),
            Vec::with_capacity(cap(!self.texcoords.is_empty())),
            Vec::with_capacity(cap(!self.colors.is_empty())),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for (c, v) in self.triangles.iter_mut().flatten().enumerate() {
            let n = corner.get(corner0 + c);
            let bits = n.map(f32::to_bits);
            let i = *v as usize;
            let (fb, fv) = first[i];
            let found = if fv == u32::MAX {
                None
            } else if fb == bits {
                Some(fv)
            } else {
                more.get(&(i as u32, bits)).copied()
            };
            *v = match found {
                Some(nv) => nv,
                None => {
                    let next = pos.len() as u32;
                    pos.push(self.positions[i]);
                    src.push(self.source[i]);
                    if !self.texcoords.is_empty() {
                        uv.push(self.texcoords[i]);
                    }
                    if !self.colors.is_empty() {
                        col.push(self.colors[i]);
                    }
                    nrm.push(n);
                    if fv == u32::MAX {
                        first[i] = (bits, next);
                    } else {
                        more.insert((i as u32, bits), next);
                    }
                    next
                }
            };
        }
        self.positions = pos;
        self.texcoords = uv;
        self.colors = col;
        self.normals = nrm;
        self.source = src;
    }
}

/// Normalises the primitive's normals; a zero or non-finite normal is replaced by the
/// area-weighted normal of its triangles (or +Z if it has none with area). Returns the number
/// replaced. glTF requires unit NORMALs; OBJ does not.
fn repair_normals(prim: &mut PrimitiveData) -> usize {
    if prim.normals.is_empty() {
        return 0;
    }
    let len = |n: [f64; 3]| (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let bad: Vec<bool> = prim
        .normals
        .iter()
        .map(|n| {
            let l = len(n.map(f64::from));
            !(l.is_finite() && l > 1e-20)
        })
        .collect();
    let repaired = bad.iter().filter(|&&b| b).count();
    let mut face_sum = vec![[0.0f64; 3]; if repaired > 0 { prim.normals.len() } else { 0 }];
    if repaired > 0 {
        for t in &prim.triangles {
            let [a, b, c] = t.map(|i| prim.positions[i as usize].map(f64::from));
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let cr = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            for &i in t {
                if bad[i as usize] {
                    for k in 0..3 {
                        face_sum[i as usize][k] += cr[k];
                    }
                }
            }
        }
    }
    for (i, n) in prim.normals.iter_mut().enumerate() {
        let v = if bad[i] {
            face_sum[i]
        } else {
            n.map(f64::from)
        };
        let l = len(v);
        *n = if l.is_finite() && l > 1e-300 {
            v.map(|x| (x / l) as f32)
        } else {
            [0.0, 0.0, 1.0]
        };
    }
    repaired
}
