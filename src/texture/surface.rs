//! A document's UV surfaces: per material, the triangles of every primitive that has the UV
//! set, with their UVs, positions, normals and baked values, concatenated (the glTF end of
//! the rasteriser's plain arrays).

use crate::gltf::{accessor, array, geometry, Document};
use crate::{bail, Context, Result};
use serde_json::Value;

/// The triangles of one material in UV space, with what the samplers need per vertex.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UvSurface {
    /// The material (every primitive has one: see [`super::embed::explicit_materials`]).
    pub material: usize,
    /// `(mesh, primitive)` of each primitive gathered.
    pub primitives: Vec<(usize, usize)>,
    /// UV per vertex.
    pub uvs: Vec<[f64; 2]>,
    /// Mesh-space position per vertex.
    pub positions: Vec<[f64; 3]>,
    /// The NORMAL attribute per vertex, when every primitive has one.
    pub normals: Option<Vec<[f64; 3]>>,
    /// Baked value per vertex (empty until [`gather`] is given values).
    pub values: Vec<f64>,
    /// Vertex indices per triangle.
    pub triangles: Vec<[u32; 3]>,
}

/// Triangle-mode primitives (`(mesh, primitive)`) and whether each has `TEXCOORD_uv`.
pub fn triangle_primitives(doc: &Document, uv: u32) -> Vec<((usize, usize), bool)> {
    let key = format!("TEXCOORD_{uv}");
    let mut out = Vec::new();
    for (m, mesh) in doc.array("meshes").iter().enumerate() {
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let mode = pj
                .get("mode")
                .and_then(Value::as_u64)
                .unwrap_or(geometry::TRIANGLES);
            let attrs = pj.get("attributes");
            if !geometry::is_triangle_mode(mode) || attrs.and_then(|a| a.get("POSITION")).is_none()
            {
                continue;
            }
            out.push(((m, p), attrs.and_then(|a| a.get(&key)).is_some()));
        }
    }
    out
}

fn index(v: &Value, key: &str) -> Result<Option<usize>> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => match x.as_u64() {
            Some(i) => Ok(Some(i as usize)),
            None => bail!("'{key}' must be an index"),
        },
    }
}

/// Gathers `prims` by material (ascending). `values(mesh, prim)` gives a primitive's baked
/// values per vertex (`None`: the primitive was not baked; it is left out). Errors name the
/// mesh, primitive and accessor.
pub fn gather(
    doc: &Document,
    prims: &[(usize, usize)],
    uv: u32,
    values: &dyn Fn(usize, usize) -> Result<Option<Vec<f64>>>,
) -> Result<Vec<UvSurface>> {
    let mut out: Vec<UvSurface> = Vec::new();
    for &(m, p) in prims {
        let ctx = || format!("mesh {m} primitive {p}");
        let Some(vals) = values(m, p).with_context(ctx)? else {
            continue;
        };
        let pj = &doc.json["meshes"][m]["primitives"][p];
        let attrs = &pj["attributes"];
        let material = index(pj, "material")
            .with_context(ctx)?
            .unwrap_or(usize::MAX);
        let s = match out.iter_mut().position(|s| s.material == material) {
            Some(i) => &mut out[i],
            None => {
                out.push(UvSurface {
                    material,
                    normals: Some(Vec::new()),
                    ..UvSurface::default()
                });
                out.last_mut().expect("just pushed")
            }
        };
        let pos_acc = index(attrs, "POSITION")
            .with_context(ctx)?
            .expect("selected with POSITION");
        let positions = accessor::decode_vec3(doc, pos_acc, "POSITION").with_context(ctx)?;
        let key = format!("TEXCOORD_{uv}");
        let uv_acc = index(attrs, &key)
            .with_context(ctx)?
            .expect("selected with UVs");
        let uvs = accessor::decode(doc, uv_acc)
            .with_context(|| format!("mesh {m} primitive {p}: {key} accessor {uv_acc}"))?;
        if uvs.layout.components != 2
            || uvs.layout.count != positions.len()
            || vals.len() != positions.len()
        {
            bail!("mesh {m} primitive {p}: {key} accessor {uv_acc} must be VEC2 with POSITION's {} elements", positions.len());
        }
        if let Some(i) = uvs.values.iter().position(|v| !v.is_finite()) {
            bail!(
                "mesh {m} primitive {p}: {key} accessor {uv_acc} element {} is not finite",
                i / 2
            );
        }
        let normals = match index(attrs, "NORMAL").with_context(ctx)? {
            Some(n) => Some(accessor::decode_vec3(doc, n, "NORMAL").with_context(ctx)?)
                .filter(|v| v.len() == positions.len()),
            None => None,
        };
        let indices = match index(pj, "indices").with_context(ctx)? {
            Some(ix) => Some(
                accessor::decode_indices(doc, ix)
                    .with_context(|| format!("mesh {m} primitive {p}: accessor {ix}"))?,
            ),
            None => None,
        };
        let mode = pj
            .get("mode")
            .and_then(Value::as_u64)
            .unwrap_or(geometry::TRIANGLES);
        let tris =
            geometry::triangles(mode, indices.as_deref(), positions.len()).with_context(ctx)?;
        let off = s.positions.len();
        if off + positions.len() > u32::MAX as usize {
            bail!("mesh {m} primitive {p}: more than 2^32 vertices under material {material}");
        }
        s.primitives.push((m, p));
        s.triangles
            .extend(tris.into_iter().map(|t| t.map(|v| v + off as u32)));
        s.uvs
            .extend((0..uvs.layout.count).map(|i| [uvs.values[2 * i], uvs.values[2 * i + 1]]));
        s.normals = match (s.normals.take(), normals) {
            (Some(mut all), Some(n)) if all.len() == off => {
                all.extend(n);
                Some(all)
            }
            _ => None,
        };
        s.positions.extend(positions);
        s.values.extend(vals);
    }
    out.sort_by_key(|s| s.material);
    Ok(out)
}
