//! A glTF document's meshes as welded surfaces for lighting: every triangle-mode primitive
//! of a mesh decoded and welded by position with the bake's weld
//! ([`crate::mesh::weld::weld_by_position`], same tolerance), so AO and curvature are
//! computed per welded vertex, as the bake computes curvature. Each triangle keeps the
//! material of its primitive. Points and lines are skipped.
//!
//! Difference from the bake: the bake also bakes two *meshes* that share a POSITION accessor
//! as one group; here each mesh is its own surface (lighting is per mesh, in mesh space).

use crate::gltf::{accessor, array, geometry, Document};
use crate::mesh::weld::{weld_by_position, Welded};
use crate::{bail, Context, Result};
use serde_json::Value;

/// One glTF mesh, welded.
#[derive(Debug, Clone)]
pub struct MeshSource {
    /// Index in `meshes`.
    pub mesh: usize,
    /// The mesh's `name`, if it has one.
    pub name: Option<String>,
    /// Welded positions and triangles (all triangle primitives, in primitive order) and the
    /// remap from the concatenated primitive vertices.
    pub welded: Welded,
    /// Material index of each triangle (`None`: the primitive has no material).
    pub triangle_material: Vec<Option<usize>>,
}

/// Every mesh with at least one triangle. Errors name the mesh, primitive and accessor.
/// Decoded data are capped like the bake's (16x the buffer bytes + 16 MiB over the whole
/// document). Cost: O(decoded data).
pub fn mesh_sources(doc: &Document, weld_tolerance: f64) -> Result<Vec<MeshSource>> {
    let buffer_bytes: usize = doc.buffers.iter().map(Vec::len).sum();
    let mut budget = buffer_bytes.saturating_mul(16).saturating_add(16 << 20);
    let mut out = Vec::new();
    for (m, mesh) in doc.array("meshes").iter().enumerate() {
        let src = decode_mesh(doc, m, mesh, &mut budget).with_context(|| format!("mesh {m}"))?;
        if let Some(s) = src {
            out.push(s);
        }
    }
    for s in &mut out {
        let w = weld_by_position(
            &s.welded.mesh.positions,
            &s.welded.mesh.triangles,
            weld_tolerance,
        )
        .with_context(|| format!("mesh {}: welding", s.mesh))?;
        s.welded = Welded {
            remap: w.remap,
            mesh: w.mesh,
        };
    }
    Ok(out)
}

fn index_of(v: &Value, key: &str) -> Result<Option<usize>> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => match x.as_u64() {
            Some(n) => Ok(Some(n as usize)),
            None => bail!("'{key}' must be an index, got {x}"),
        },
    }
}

/// The mesh's triangle primitives concatenated (not yet welded); `None` without triangles.
fn decode_mesh(
    doc: &Document,
    m: usize,
    mesh: &Value,
    budget: &mut usize,
) -> Result<Option<MeshSource>> {
    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut materials = Vec::new();
    let mut seen: Vec<(usize, u32)> = Vec::new(); // POSITION accessor -> first vertex
    for (p, pj) in array(mesh, "primitives").iter().enumerate() {
        let ctx = || format!("primitive {p}");
        let mode = match pj.get("mode") {
            None => geometry::TRIANGLES,
            Some(v) => match v.as_u64() {
                Some(x) => x,
                None => bail!("primitive {p}: 'mode' must be an integer"),
            },
        };
        let Some(attrs) = pj.get("attributes") else {
            bail!("primitive {p}: 'attributes' is missing");
        };
        let Some(pos) = index_of(attrs, "POSITION").with_context(ctx)? else {
            continue;
        };
        if !geometry::is_triangle_mode(mode) {
            continue;
        }
        let count = accessor::layout(doc, pos).with_context(ctx)?.count;
        let off = match seen.iter().find(|(a, _)| *a == pos) {
            Some(&(_, o)) => o,
            None => {
                let v = accessor::decode_vec3(doc, pos, "POSITION").with_context(ctx)?;
                take_budget(budget, v.len() * 24).with_context(ctx)?;
                let o = positions.len() as u32;
                if positions.len() + v.len() > u32::MAX as usize {
                    bail!("primitive {p}: more than 2^32 vertices in one mesh");
                }
                positions.extend(v);
                seen.push((pos, o));
                o
            }
        };
        let indices = match index_of(pj, "indices").with_context(ctx)? {
            Some(ix) => Some(
                accessor::decode_indices(doc, ix)
                    .with_context(|| format!("primitive {p}: accessor {ix}"))?,
            ),
            None => None,
        };
        let tris = geometry::triangles(mode, indices.as_deref(), count).with_context(ctx)?;
        take_budget(budget, tris.len() * 12).with_context(ctx)?;
        let material = index_of(pj, "material").with_context(ctx)?;
        materials.extend(std::iter::repeat_n(material, tris.len()));
        triangles.extend(tris.into_iter().map(|t| t.map(|v| v + off)));
    }
    if triangles.is_empty() {
        return Ok(None);
    }
    Ok(Some(MeshSource {
        mesh: m,
        name: mesh.get("name").and_then(Value::as_str).map(str::to_string),
        welded: Welded {
            remap: Vec::new(),
            mesh: crate::mesh::TriMesh::new(positions, triangles),
        },
        triangle_material: materials,
    }))
}

fn take_budget(budget: &mut usize, bytes: usize) -> Result<()> {
    if bytes > *budget {
        bail!("decoding it would exceed the decode budget (accessors alias the same data implausibly often); refusing");
    }
    *budget -= bytes;
    Ok(())
}

/// Linear base colour of material `index` (`pbrMetallicRoughness.baseColorFactor` RGB;
/// textures are not sampled), white without one.
pub fn base_color(json: &Value, index: Option<usize>) -> [f64; 3] {
    let f = index
        .and_then(|i| json.get("materials")?.get(i))
        .and_then(|m| {
            m.get("pbrMetallicRoughness")?
                .get("baseColorFactor")?
                .as_array()
                .cloned()
        });
    match f {
        Some(a) if a.len() >= 3 => std::array::from_fn(|k| {
            a[k].as_f64()
                .filter(|x| x.is_finite())
                .unwrap_or(1.0)
                .clamp(0.0, 1.0)
        }),
        _ => [1.0; 3],
    }
}
