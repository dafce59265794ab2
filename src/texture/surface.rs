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

/// A primitive's values per vertex: `None` when it was not baked.
pub type Values<'a> = &'a dyn Fn(usize, usize) -> Result<Option<Vec<f64>>>;

/// The triangles the triangle-mode primitives declare (index or POSITION count / 3), for the
/// memory estimate; 0 where a count is missing.
pub fn triangle_count(doc: &Document) -> u64 {
    let accessors = doc.array("accessors");
    let count = |i: Option<u64>| {
        i.and_then(|i| accessors.get(i as usize))
            .and_then(|a| a.get("count"))
            .and_then(Value::as_u64)
            .unwrap_or(0)
    };
    let mut total = 0u64;
    for mesh in doc.array("meshes") {
        for pj in array(mesh, "primitives") {
            let ix = pj.get("indices").and_then(Value::as_u64);
            let pos = pj
                .get("attributes")
                .and_then(|a| a.get("POSITION"))
                .and_then(Value::as_u64);
            total = total.saturating_add(count(ix.or(pos)) / 3);
        }
    }
    total
}

/// Gathers `prims` by material (ascending). `values(mesh, prim)` gives a primitive's baked
/// values per vertex (a primitive it gives `None` for is left out); without `values` every
/// primitive is gathered and [`UvSurface::values`] stays empty (a source supplies them).
/// Errors name the mesh, primitive and accessor.
pub fn gather(
    doc: &Document,
    prims: &[(usize, usize)],
    uv: u32,
    values: Option<Values>,
) -> Result<Vec<UvSurface>> {
    let mut out: Vec<UvSurface> = Vec::new();
    for &(m, p) in prims {
        let ctx = || format!("mesh {m} primitive {p}");
        let vals = match values {
            Some(f) => match f(m, p).with_context(ctx)? {
                Some(v) => Some(v),
                None => continue,
            },
            None => None,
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
            || vals.as_ref().is_some_and(|v| v.len() != positions.len())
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
        let tris = triangles_of(doc, m, p, positions.len())?;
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
        s.values.extend(vals.into_iter().flatten());
    }
    out.sort_by_key(|s| s.material);
    Ok(out)
}

/// The triangles of primitive (`m`, `p`) with `vertices` vertices (its indices, or the
/// implicit order, in its mode). Errors name the primitive and accessor.
fn triangles_of(doc: &Document, m: usize, p: usize, vertices: usize) -> Result<Vec<[u32; 3]>> {
    let ctx = || format!("mesh {m} primitive {p}");
    let pj = &doc.json["meshes"][m]["primitives"][p];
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
    geometry::triangles(mode, indices.as_deref(), vertices).with_context(ctx)
}

/// A triangle soup with one value per vertex: a `--from` source.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Soup {
    /// Mesh-space positions.
    pub positions: Vec<[f64; 3]>,
    /// Vertex indices per triangle.
    pub triangles: Vec<[u32; 3]>,
    /// One value per vertex.
    pub values: Vec<f64>,
}

/// Every primitive of `prims` that `values` gives values for, concatenated in mesh space
/// (no node transforms: the source and the low-poly share one frame). Errors name the mesh,
/// primitive and accessor.
pub fn soup(doc: &Document, prims: &[(usize, usize)], values: Values) -> Result<Soup> {
    let mut out = Soup::default();
    for &(m, p) in prims {
        let ctx = || format!("mesh {m} primitive {p}");
        let Some(vals) = values(m, p).with_context(ctx)? else {
            continue;
        };
        let attrs = &doc.json["meshes"][m]["primitives"][p]["attributes"];
        let pos_acc = index(attrs, "POSITION")
            .with_context(ctx)?
            .expect("selected with POSITION");
        let positions = accessor::decode_vec3(doc, pos_acc, "POSITION").with_context(ctx)?;
        if vals.len() != positions.len() {
            bail!(
                "mesh {m} primitive {p}: {} values for {} vertices",
                vals.len(),
                positions.len()
            );
        }
        let tris = triangles_of(doc, m, p, positions.len())?;
        let off = out.positions.len();
        if off + positions.len() > u32::MAX as usize {
            bail!("mesh {m} primitive {p}: the source has more than 2^32 vertices");
        }
        out.triangles
            .extend(tris.into_iter().map(|t| t.map(|v| v + off as u32)));
        out.positions.extend(positions);
        out.values.extend(vals);
    }
    Ok(out)
}
