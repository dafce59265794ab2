//! Wavefront OBJ loading (tobj) into an in-memory glTF [`Document`], with n-gons triangulated
//! by constrained Delaunay in their best-fit plane ([`polygon`]).
//!
//! Entry points: [`load_obj`] (what the bake calls for `.obj` inputs) and [`load_obj_with_stats`]
//! (the same, plus what the import had to repair, for reports). The produced document looks like
//! what an engine's importer would build:
//! - each OBJ object/group (`o`/`g`, consecutive statements with one name) is one glTF mesh with
//!   one node, all nodes in scene 0; within a mesh, one primitive per material (`usemtl`);
//! - a glTF vertex per distinct OBJ index triplet `v/vt/vn` in a primitive, so UV and normal seams
//!   split vertices exactly where the OBJ says (positions repeat across the split);
//! - POSITION (with min/max), NORMAL (renormalised; zero normals repaired from faces),
//!   TEXCOORD_0 (`v` flipped to glTF's top-left origin: `1 - v`) and COLOR_0 (float RGB from
//!   `v x y z r g b`, clamped to [0, 1], when every `v` line has a colour), u16 or u32 indices,
//!   mode TRIANGLES; all data in buffer 0 with no `uri`, 4-byte aligned views;
//! - MTL materials used by faces become glTF materials (name, `Kd`, `d`; no textures), faces with
//!   no material get one shared default (non-metallic white);
//! - `asset.extras.curvbake_obj_import` records what was repaired (polygon fallbacks, dropped
//!   points/lines/degenerate polygons, repaired normals), so it reaches the output and the user.
//!
//! Errors name the file and line (parse errors, bad indices, non-finite numbers) or the object.
//! Never panics on bad input; never reads an `mtllib` outside the OBJ's folder.

pub mod polygon;

use crate::gltf::accessor::{FLOAT, UNSIGNED_INT, UNSIGNED_SHORT};
use crate::gltf::append::{self, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER};
use crate::gltf::{Document, SourceKind};
use crate::{bail, Context, Error, Result};
use polygon::{triangulate_polygon, PolygonOutcome};
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::{Component, Path};

/// How many individual polygon notes the stats (and the asset extras) keep.
const MAX_NOTES: usize = 16;

/// What [`load_obj_with_stats`] had to triangulate, repair or drop.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjStats {
    /// Faces with three or more corners read from the file.
    pub polygons: usize,
    /// Faces with more than three corners triangulated by constrained Delaunay.
    pub polygons_cdt: usize,
    /// Faces with more than three corners that fell back to a fan (self-intersecting outline).
    pub polygons_fan: usize,
    /// Faces dropped because they have no area (fewer than three distinct corners, collinear) or
    /// are triangles repeating a vertex.
    pub polygons_degenerate: usize,
    /// `l` polylines and `f` statements with fewer than three corners, skipped (not faces).
    pub points_and_lines: usize,
    /// Vertex normals that were zero or non-finite and were replaced by the face normal.
    pub normals_repaired: usize,
    /// Triangles written.
    pub triangles: usize,
    /// glTF vertices written (after splitting by index triplet).
    pub vertices: usize,
    /// The first few individual fallbacks/drops: "object 'name' face 12: reason".
    pub notes: Vec<String>,
    /// Non-fatal problems with the file as a whole (e.g. an unreadable material library).
    pub warnings: Vec<String>,
}

/// Loads a Wavefront OBJ file as an in-memory glTF [`Document`] (`kind` = `SourceKind::Obj`).
///
/// The bake pipeline calls this for `.obj` inputs; the result is then baked exactly like a glTF
/// input (see the module docs for the document's shape). Errors name the file and the line or
/// object at fault. Cost: linear in the file size plus O(n log n) per n-gon.
pub fn load_obj(path: &Path) -> Result<Document> {
    load_obj_with_stats(path).map(|(doc, _)| doc)
}

/// [`load_obj`], also returning what the import triangulated, repaired or dropped.
pub fn load_obj_with_stats(path: &Path) -> Result<(Document, ObjStats)> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    obj_bytes_to_document(&bytes, path).with_context(|| path.display().to_string())
}

/// Converts OBJ text (already read from `path`; `path` locates `mtllib` files and names the
/// document) into a glTF document. Errors carry the line number but not the file name.
pub fn obj_bytes_to_document(bytes: &[u8], path: &Path) -> Result<(Document, ObjStats)> {
    // A UTF-8 byte order mark would turn the first statement into an unknown keyword.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut stats = ObjStats::default();
    let (models, materials) = parse_with_tobj(bytes, path, &mut stats)?;
    check_finite(bytes, &models)?;
    let colors = use_vertex_colors(bytes, &models, &mut stats);

    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "obj".to_owned());
    let faces_total: usize = models.iter().map(|m| face_count(&m.mesh)).sum();
    let mut flags = face_attribute_flags(bytes);
    if flags.len() != faces_total {
        // Cannot happen with tobj 4 (one face per f/l statement); keep tobj's view if it does.
        stats.warnings.push(format!(
            "{} face statements found but tobj read {faces_total}: missing vt/vn not detected",
            flags.len()
        ));
        flags = vec![
            FaceFlags {
                uv: true,
                normal: true,
                line: false
            };
            faces_total
        ];
    }
    let mut builder = Builder {
        colors,
        ..Builder::default()
    };
    let mut face_cursor = 0usize;
    // Consecutive models with one name are one object/group split by `usemtl`: one mesh.
    let mut i = 0;
    while i < models.len() {
        let name = models[i].name.clone();
        let mut j = i;
        while j < models.len() && models[j].name == name {
            j += 1;
        }
        let group = &models[i..j];
        i = j;
        let mesh_name = if name == "unnamed_object" {
            stem.clone()
        } else {
            name
        };
        let group_faces: usize = group.iter().map(|m| face_count(&m.mesh)).sum();
        let group_flags = &flags[face_cursor..face_cursor + group_faces];
        face_cursor += group_faces;
        builder.add_mesh(&mesh_name, group, group_flags, &materials, &mut stats)?;
    }
    if builder.meshes.is_empty() {
        bail!("no polygons (faces with three or more corners) in the file");
    }
    let json = builder.finish(&stats);
    let doc = Document {
        json,
        buffers: vec![builder.bin],
        path: path.to_path_buf(),
        kind: SourceKind::Obj,
    };
    Ok((doc, stats))
}

/// A reader over the bytes that counts consumed lines, so tobj's line-by-line errors can be
/// reported with the line they happened on.
struct LineCountingReader<'a> {
    data: &'a [u8],
    pos: usize,
    newlines: usize,
}

impl Read for LineCountingReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.data.len() - self.pos);
        buf[..n].copy_from_slice(&self.data[self.pos..self.pos + n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for LineCountingReader<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }
    fn consume(&mut self, amt: usize) {
        let end = (self.pos + amt).min(self.data.len());
        self.newlines += self.data[self.pos..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.pos = end;
    }
}

impl LineCountingReader<'_> {
    /// The 1-based number of the line read last.
    fn current_line(&self) -> usize {
        let unterminated = self.pos == self.data.len() && !self.data.ends_with(b"\n");
        self.newlines + usize::from(unterminated || self.newlines == 0)
    }
}

/// Runs tobj without triangulation (faces keep their arities) and with a material loader that
/// stays inside the OBJ's folder.
fn parse_with_tobj(
    bytes: &[u8],
    path: &Path,
    stats: &mut ObjStats,
) -> Result<(Vec<tobj::Model>, Vec<tobj::Material>)> {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: false,
        ignore_lines: false,
    };
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let mtl_warnings = std::cell::RefCell::new(Vec::new());
    let load_mtl = |mtl: &Path| -> tobj::MTLLoadResult {
        let inside = mtl
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
        if !inside {
            mtl_warnings.borrow_mut().push(format!(
                "material library '{}' is outside the OBJ's folder: not read",
                mtl.display()
            ));
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let result = tobj::load_mtl(base.join(mtl));
        if let Err(e) = &result {
            mtl_warnings.borrow_mut().push(format!(
                "material library '{}' not read ({e}): default material used",
                mtl.display()
            ));
        }
        result
    };
    let mut reader = LineCountingReader {
        data: bytes,
        pos: 0,
        newlines: 0,
    };
    let parsed = tobj::load_obj_buf(&mut reader, &options, load_mtl);
    stats.warnings.extend(mtl_warnings.into_inner());
    match parsed {
        Ok((models, materials)) => Ok((models, materials.unwrap_or_default())),
        Err(e) => Err(describe_tobj_error(bytes, e, reader.current_line())),
    }
}

/// Turns a tobj error into one naming the line. Index errors are detected by tobj only when an
/// object ends, so their line is found by a diagnostic rescan of the face statements.
fn describe_tobj_error(bytes: &[u8], e: tobj::LoadError, line: usize) -> Error {
    use tobj::LoadError as E;
    match e {
        // tobj keeps one colour list for all `v` lines; it runs short when only some have one.
        E::FaceColorOutOfBounds => Error::new(
            "some 'v' lines carry vertex colours (v x y z r g b) and others do not; \
             give every vertex a colour or none (tobj cannot read mixed colours)",
        ),
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds => {
            match find_bad_face_index(bytes) {
                Some((line, msg)) => Error::new(format!("line {line}: {msg}")),
                None => Error::new(format!("{e} (in the object ending at line {line})")),
            }
        }
        E::ReadError => Error::new(format!("line {line}: cannot read (not UTF-8 text?)")),
        _ => {
            let text = line_text(bytes, line);
            Error::new(format!("line {line}: {e}: '{text}'"))
        }
    }
}

/// The text of a 1-based line, trimmed and shortened for messages.
fn line_text(bytes: &[u8], line: usize) -> String {
    let raw = bytes.split(|&b| b == b'\n').nth(line.saturating_sub(1));
    let s = String::from_utf8_lossy(raw.unwrap_or_default());
    let s = s.trim();
    if s.chars().count() > 80 {
        format!("{}...", s.chars().take(80).collect::<String>())
    } else {
        s.to_owned()
    }
}

/// Scans face/line/point statements for the first index that refers to no element (0, beyond
/// the elements defined so far, or a negative index reaching before the first). Diagnostic only.
fn find_bad_face_index(bytes: &[u8]) -> Option<(usize, String)> {
    let text = String::from_utf8_lossy(bytes);
    let mut counts = [0usize; 3]; // v, vt, vn
    const KINDS: [&str; 3] = ["position ('v')", "texcoord ('vt')", "normal ('vn')"];
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") | Some("l") | Some("p") => {
                for word in words {
                    for (slot, idx) in word.split('/').enumerate().take(3) {
                        if idx.is_empty() {
                            continue;
                        }
                        let Ok(x) = idx.parse::<i64>() else { continue };
                        let n = counts[slot] as i64;
                        let ok = (x > 0 && x <= n) || (x < 0 && -x <= n);
                        if !ok {
                            let msg = format!(
                                "face corner '{word}' refers to {} {x}, but {n} are defined before this line{}",
                                KINDS[slot],
                                if x == 0 { " (OBJ indices start at 1)" } else { "" }
                            );
                            return Some((k + 1, msg));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// Faces (f/l statements) in a tobj mesh; tobj leaves `face_arities` empty when all are triangles.
fn face_count(mesh: &tobj::Mesh) -> usize {
    if mesh.face_arities.is_empty() {
        mesh.indices.len() / 3
    } else {
        mesh.face_arities.len()
    }
}

/// Which attributes a face statement gives for every one of its corners.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FaceFlags {
    uv: bool,
    normal: bool,
    /// An `l` statement: a polyline, never a face (tobj reads `l a b c ...` as a polygon).
    line: bool,
}

/// Per `f`/`l` statement in file order (tobj's face order): does every corner name a texcoord
/// (`v/vt`) and a normal (`v//vn`, `v/vt/vn`)? Needed because tobj, when a corner gives none,
/// silently reuses the previous corner's texcoord/normal (or the file's first); a face without
/// them must get no TEXCOORD_0/NORMAL instead, as an engine's importer would do.
fn face_attribute_flags(bytes: &[u8]) -> Vec<FaceFlags> {
    let text = String::from_utf8_lossy(bytes);
    let mut flags = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        let keyword = words.next();
        if !matches!(keyword, Some("f") | Some("l")) {
            continue;
        }
        let mut f = FaceFlags {
            uv: true,
            normal: true,
            line: keyword == Some("l"),
        };
        for corner in words {
            let mut parts = corner.split('/').skip(1);
            f.uv &= parts.next().is_some_and(|t| !t.is_empty());
            f.normal &= parts.next().is_some_and(|t| !t.is_empty());
        }
        flags.push(f);
    }
    flags
}

/// Whether to write COLOR_0: only when every `v` line carries a colour (`v x y z r g b`). tobj
/// keeps one colour list for all positions, so with colours on some lines only they would be
/// attached to the wrong vertices; then colours are dropped with a warning.
fn use_vertex_colors(bytes: &[u8], models: &[tobj::Model], stats: &mut ObjStats) -> bool {
    if models.iter().all(|m| m.mesh.vertex_color.is_empty()) {
        return false;
    }
    let text = String::from_utf8_lossy(bytes);
    let (mut lines, mut colored) = (0usize, 0usize);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("v") {
            lines += 1;
            colored += usize::from(words.count() >= 6);
        }
    }
    if colored == lines {
        return true;
    }
    stats.warnings.push(format!(
        "only {colored} of {lines} 'v' lines carry a vertex colour: colours not written"
    ));
    false
}

/// Fails, naming the line, when any position, normal or texcoord used by a face is NaN or
/// infinite (tobj parses "nan"/"inf" and f32 overflow such as 1e39 without complaint).
fn check_finite(bytes: &[u8], models: &[tobj::Model]) -> Result<()> {
    let bad = models.iter().any(|m| {
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        !(finite(&m.mesh.positions)
            && finite(&m.mesh.normals)
            && finite(&m.mesh.texcoords)
            && finite(&m.mesh.vertex_color))
    });
    if !bad {
        return Ok(());
    }
    let text = String::from_utf8_lossy(bytes);
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let (kind, n) = match words.next() {
            // x y z, then w or r g b.
            Some("v") => ("position or colour", 6),
            Some("vn") => ("normal", 3),
            Some("vt") => ("texcoord", 2),
            _ => continue,
        };
        if words
            .take(n)
            .any(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite()))
        {
            bail!(
                "line {}: non-finite {kind} (NaN, infinite or beyond f32 range): '{}'",
                k + 1,
                line_text(bytes, k + 1)
            );
        }
    }
    bail!("a non-finite position, normal or texcoord is used by a face")
}

/// One glTF primitive being assembled: vertices keyed by OBJ index triplet.
#[derive(Default)]
struct PrimitiveData {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    colors: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    /// (position, texcoord, normal) indices of the model -> vertex; u32::MAX = absent.
    vertex_of: HashMap<(u32, u32, u32), u32>,
}

impl PrimitiveData {
    /// The vertex for an OBJ index triplet, created (position, flipped texcoord, normal, and
    /// the position's colour when `colors`) on first use. `position` is the triplet's position,
    /// already looked up.
    fn vertex(
        &mut self,
        key: (u32, u32, u32),
        position: [f64; 3],
        mesh: &tobj::Mesh,
        colors: bool,
    ) -> Result<u32> {
        if let Some(&v) = self.vertex_of.get(&key) {
            return Ok(v);
        }
        let (pi, ti, ni) = key;
        if colors {
            let c = pi as usize * 3;
            let rgb = mesh
                .vertex_color
                .get(c..c + 3)
                .ok_or_else(|| Error::new("vertex colour index out of range"))?;
            // glTF colours are linear [0, 1]; OBJ's are unconstrained.
            self.colors
                .push([rgb[0], rgb[1], rgb[2]].map(|x| x.clamp(0.0, 1.0)));
        }
        if ti != u32::MAX {
            let t = ti as usize * 2;
            let uv = mesh
                .texcoords
                .get(t..t + 2)
                .ok_or_else(|| Error::new("texcoord index out of range"))?;
            // OBJ's v axis points up from the bottom-left; glTF's down from the top-left.
            self.texcoords.push([uv[0], 1.0 - uv[1]]);
        }
        if ni != u32::MAX {
            let n = ni as usize * 3;
            let nv = mesh
                .normals
                .get(n..n + 3)
                .ok_or_else(|| Error::new("normal index out of range"))?;
            self.normals.push([nv[0], nv[1], nv[2]]);
        }
        // Exact: the f64 came from this f32.
        self.positions.push(position.map(|x| x as f32));
        let v = self.positions.len() as u32 - 1;
        self.vertex_of.insert(key, v);
        Ok(v)
    }
}

/// Collects meshes, materials and binary data in output order.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    buffer_views: Vec<Value>,
    accessors: Vec<Value>,
    meshes: Vec<Value>,
    nodes: Vec<Value>,
    materials: Vec<Value>,
    /// tobj material index (None = no material) -> glTF material index.
    material_index: HashMap<Option<usize>, usize>,
    /// Write COLOR_0 from the `v` lines' colours (see [`use_vertex_colors`]).
    colors: bool,
}

impl Builder {
    /// Adds one mesh (one node) from consecutive tobj models sharing a name; one primitive per
    /// material. Objects whose faces are all points/lines/degenerate add nothing.
    fn add_mesh(
        &mut self,
        name: &str,
        models: &[tobj::Model],
        flags: &[FaceFlags],
        materials: &[tobj::Material],
        stats: &mut ObjStats,
    ) -> Result<()> {
        let mut prims: Vec<(Layout, PrimitiveData)> = Vec::new();
        let mut face_number = 0usize;
        for model in models {
            let mat = model.mesh.material_id.filter(|&m| m < materials.len());
            let n = face_count(&model.mesh);
            let model_flags = &flags[face_number..face_number + n];
            add_faces(
                name,
                &model.mesh,
                (mat, self.colors),
                model_flags,
                &mut prims,
                &mut face_number,
                stats,
            )
            .with_context(|| format!("object '{name}'"))?;
        }
        let mut primitives = Vec::new();
        for ((mat, _, _), mut prim) in prims {
            if prim.triangles.is_empty() {
                continue;
            }
            stats.normals_repaired += repair_normals(&mut prim);
            stats.triangles += prim.triangles.len();
            stats.vertices += prim.positions.len();
            let material = self.material(mat, materials);
            primitives.push(self.write_primitive(&prim, material));
        }
        if primitives.is_empty() {
            return Ok(());
        }
        let mesh = self.meshes.len();
        self.meshes
            .push(json!({ "name": name, "primitives": primitives }));
        self.nodes.push(json!({ "name": name, "mesh": mesh }));
        Ok(())
    }

    /// The glTF material index for a tobj material (None: the shared default), created on
    /// first use so no unused material is written.
    fn material(&mut self, mat: Option<usize>, materials: &[tobj::Material]) -> usize {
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
        let value = match mat.map(|m| &materials[m]) {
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
    fn push_view(&mut self, data: &[u8], target: u64) -> usize {
        let offset = append::append_aligned(&mut self.bin, data);
        self.buffer_views
            .push(append::view_json(offset, data.len(), target));
        self.buffer_views.len() - 1
    }

    /// Appends a float accessor over `values` (VEC2/VEC3); POSITION gets min/max.
    fn push_float_accessor<const N: usize>(&mut self, values: &[[f32; N]], min_max: bool) -> usize {
        let flat = values.as_flattened();
        let view = self.push_view(&append::f32_bytes(flat), ARRAY_BUFFER);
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
        let flat = prim.triangles.iter().flatten();
        let (bytes, component): (Vec<u8>, u32) = if prim.positions.len() <= u16::MAX as usize {
            (
                flat.flat_map(|&i| (i as u16).to_le_bytes()).collect(),
                UNSIGNED_SHORT,
            )
        } else {
            (flat.flat_map(|&i| i.to_le_bytes()).collect(), UNSIGNED_INT)
        };
        let view = self.push_view(&bytes, ELEMENT_ARRAY_BUFFER);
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
    fn finish(&mut self, stats: &ObjStats) -> Value {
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
        "notes": stats.notes,
        "warnings": stats.warnings
    })
}

/// A primitive's key: material and which attributes its vertices carry (one vertex layout per
/// primitive, so faces with and without texcoords/normals go to different primitives).
type Layout = (Option<usize>, bool, bool);

/// Adds the faces of one tobj mesh (material `mat`, colours or not, per-face `flags`) to the
/// primitive of each face's layout in `prims`: splits vertices by index triplet and
/// triangulates each face. `face_number` counts faces across the object (for notes and for
/// indexing `flags`).
fn add_faces(
    object: &str,
    mesh: &tobj::Mesh,
    (mat, colors): (Option<usize>, bool),
    flags: &[FaceFlags],
    prims: &mut Vec<(Layout, PrimitiveData)>,
    face_number: &mut usize,
    stats: &mut ObjStats,
) -> Result<()> {
    let corners_total = mesh.indices.len();
    let tobj_uv = !mesh.texcoord_indices.is_empty();
    let tobj_normal = !mesh.normal_indices.is_empty();
    if (tobj_uv && mesh.texcoord_indices.len() != corners_total)
        || (tobj_normal && mesh.normal_indices.len() != corners_total)
    {
        bail!("texcoord/normal index count differs from position index count (malformed faces)");
    }
    // tobj leaves face_arities empty when every face is a triangle.
    let arities: Vec<u32> = if mesh.face_arities.is_empty() {
        vec![3; corners_total / 3]
    } else {
        mesh.face_arities.clone()
    };
    if arities.len() != flags.len() {
        bail!("face count differs between tobj and the face statements (malformed faces)");
    }
    let position = |i: u32| -> Result<[f32; 3]> {
        let i = i as usize * 3;
        match mesh.positions.get(i..i + 3) {
            Some(p) => Ok([p[0], p[1], p[2]]),
            None => bail!("position index {i} out of range"),
        }
    };

    let mut start = 0usize;
    let mut corner_pos: Vec<[f64; 3]> = Vec::new();
    let mut corner_key: Vec<(u32, u32, u32)> = Vec::new();
    let mut local: Vec<[u32; 3]> = Vec::new();
    for (&arity, face_flags) in arities.iter().zip(flags) {
        let arity = arity as usize;
        let has_uv = tobj_uv && face_flags.uv;
        let has_normal = tobj_normal && face_flags.normal;
        let end = start + arity;
        if end > corners_total {
            bail!("face arities exceed the index list (malformed faces)");
        }
        *face_number += 1;
        if arity < 3 || face_flags.line {
            stats.points_and_lines += 1;
            start = end;
            continue;
        }
        stats.polygons += 1;
        corner_pos.clear();
        corner_key.clear();
        for c in start..end {
            let pi = mesh.indices[c];
            let ti = if has_uv {
                mesh.texcoord_indices[c]
            } else {
                u32::MAX
            };
            let ni = if has_normal {
                mesh.normal_indices[c]
            } else {
                u32::MAX
            };
            corner_pos.push(position(pi)?.map(f64::from));
            corner_key.push((pi, ti, ni));
        }
        start = end;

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
        let layout = (mat, has_uv, has_normal);
        let slot = match prims.iter().position(|(l, _)| *l == layout) {
            Some(s) => s,
            None => {
                prims.push((layout, PrimitiveData::default()));
                prims.len() - 1
            }
        };
        let prim = &mut prims[slot].1;
        let before = prim.triangles.len();
        for t in &local {
            let mut tri = [0u32; 3];
            for (slot, &k) in tri.iter_mut().zip(t) {
                *slot =
                    prim.vertex(corner_key[k as usize], corner_pos[k as usize], mesh, colors)?;
            }
            prim.triangles.push(tri);
        }
        if outcome == PolygonOutcome::Triangle && prim.triangles.len() == before {
            stats.polygons_degenerate += 1;
            note(stats, "triangle repeats a vertex: dropped".to_owned());
        }
    }
    if start != corners_total {
        bail!("face arities do not cover the index list (malformed faces)");
    }
    Ok(())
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
