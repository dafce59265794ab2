//! Node hierarchy: which nodes instance which mesh, and with what world scale.
//!
//! Curvature is baked in mesh space (one value per vertex, whatever the instance), so a node
//! that scales its mesh non-uniformly sees different curvature than was baked; the bake
//! report lists such instances.

use super::fields::usize_field;
use super::Document;
use crate::{bail, Result};
use serde_json::Value;

/// A node that draws a mesh with a non-uniform world scale.
#[derive(Debug, Clone, PartialEq)]
pub struct NonUniformInstance {
    pub node: usize,
    pub mesh: usize,
    /// World-space scale along the mesh's x, y, z axes (column norms of the world matrix).
    pub scale: [f64; 3],
}

type Mat4 = [[f64; 4]; 4]; // column-major: m[col][row]

fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut r = [[0.0; 4]; 4];
    for (c, rc) in r.iter_mut().enumerate() {
        for (row, x) in rc.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[k][row] * b[c][k]).sum();
        }
    }
    r
}

fn num_array<const N: usize>(v: Option<&Value>, default: [f64; N], what: &str) -> Result<[f64; N]> {
    let Some(v) = v else { return Ok(default) };
    let a = v.as_array().filter(|a| a.len() == N);
    let mut out = default;
    match a {
        Some(a) => {
            for (o, x) in out.iter_mut().zip(a) {
                *o = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    crate::Error::new(format!("'{what}' must hold {N} finite numbers"))
                })?;
            }
        }
        None => bail!("'{what}' must be an array of {N} numbers"),
    }
    Ok(out)
}

/// The local matrix of a node from `matrix` or `translation`/`rotation`/`scale`.
fn local_matrix(node: &Value) -> Result<Mat4> {
    if let Some(m) = node.get("matrix") {
        let m = num_array::<16>(Some(m), [0.0; 16], "matrix")?;
        let mut r = [[0.0; 4]; 4];
        for c in 0..4 {
            for row in 0..4 {
                r[c][row] = m[c * 4 + row];
            }
        }
        return Ok(r);
    }
    let t = num_array::<3>(node.get("translation"), [0.0; 3], "translation")?;
    let q = num_array::<4>(node.get("rotation"), [0.0, 0.0, 0.0, 1.0], "rotation")?;
    let s = num_array::<3>(node.get("scale"), [1.0; 3], "scale")?;
    let [x, y, z, w] = q;
    let rot = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + z * w),
            2.0 * (x * z - y * w),
        ],
        [
            2.0 * (x * y - z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + x * w),
        ],
        [
            2.0 * (x * z + y * w),
            2.0 * (y * z - x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut r = [[0.0; 4]; 4];
    for c in 0..3 {
        for row in 0..3 {
            r[c][row] = rot[c][row] * s[c];
        }
    }
    r[3] = [t[0], t[1], t[2], 1.0];
    Ok(r)
}

/// True when the axes of a scale differ by more than 1e-4 relative.
fn non_uniform(s: [f64; 3]) -> bool {
    let lo = s.iter().cloned().fold(f64::MAX, f64::min);
    let hi = s.iter().cloned().fold(0.0, f64::max);
    hi > 0.0 && (hi - lo) / hi > 1e-4
}

/// The first non-uniform world scale among a node's EXT_mesh_gpu_instancing instances (the
/// per-instance SCALE accessor times the node's own world matrix), if any. Instance rotations
/// are ignored: a rotated non-uniform scale is still non-uniform, which is all we report.
fn instancing_scale(doc: &Document, node: &Value, world: &Mat4) -> Result<Option<[f64; 3]>> {
    let Some(acc) = node
        .get("extensions")
        .and_then(|e| e.get("EXT_mesh_gpu_instancing"))
        .and_then(|e| e.get("attributes"))
        .and_then(|a| a.get("SCALE"))
    else {
        return Ok(None);
    };
    let acc =
        acc.as_u64()
            .ok_or_else(|| crate::Error::new("SCALE must be an accessor index"))? as usize;
    let d = super::accessor::decode(doc, acc)?;
    if d.layout.kind != "VEC3" {
        bail!("accessor {acc} (SCALE) must be VEC3");
    }
    let base =
        [0, 1, 2].map(|c| (world[c][0].powi(2) + world[c][1].powi(2) + world[c][2].powi(2)).sqrt());
    for e in d.values.chunks_exact(3) {
        let s = [
            base[0] * e[0].abs(),
            base[1] * e[1].abs(),
            base[2] * e[2].abs(),
        ];
        if non_uniform(s) {
            return Ok(Some(s));
        }
    }
    Ok(None)
}

/// Every node that draws a mesh with a world scale whose axes differ by more than 1e-4
/// relative (its own transform chain, or any of its EXT_mesh_gpu_instancing instances).
///
/// Node cycles or a node with two parents are errors (the glTF hierarchy must be a forest).
/// Cost: O(nodes).
pub fn non_uniform_instances(doc: &Document) -> Result<Vec<NonUniformInstance>> {
    let nodes = doc.array("nodes");
    let mut parent = vec![usize::MAX; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in super::array(n, "children") {
            let c = c.as_u64().map(|c| c as usize).filter(|&c| c < nodes.len());
            let Some(c) = c else {
                bail!("node {i}: child index out of range")
            };
            if parent[c] != usize::MAX || c == i {
                bail!("node {c} has more than one parent or is its own child");
            }
            parent[c] = i;
        }
    }
    let mut out = Vec::new();
    let mut world: Vec<Option<Mat4>> = vec![None; nodes.len()];
    let identity = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    let mut stack: Vec<(usize, Mat4)> = (0..nodes.len())
        .filter(|&i| parent[i] == usize::MAX)
        .map(|i| (i, identity))
        .collect();
    while let Some((i, p)) = stack.pop() {
        if world[i].is_some() {
            bail!("node {i} is reached twice (cycle in the node hierarchy)");
        }
        let m = mul(
            &p,
            &local_matrix(&nodes[i]).map_err(|e| e.context(format!("node {i}")))?,
        );
        world[i] = Some(m);
        if nodes[i].get("mesh").is_some() {
            let mesh =
                usize_field(&nodes[i], "mesh").map_err(|e| e.context(format!("node {i}")))?;
            let s = [0, 1, 2].map(|c| (m[c][0].powi(2) + m[c][1].powi(2) + m[c][2].powi(2)).sqrt());
            if non_uniform(s) {
                out.push(NonUniformInstance {
                    node: i,
                    mesh,
                    scale: s,
                });
            } else if let Some(s) = instancing_scale(doc, &nodes[i], &m)
                .map_err(|e| e.context(format!("node {i} EXT_mesh_gpu_instancing")))?
            {
                out.push(NonUniformInstance {
                    node: i,
                    mesh,
                    scale: s,
                });
            }
        }
        for c in super::array(&nodes[i], "children") {
            stack.push((c.as_u64().unwrap_or(0) as usize, m));
        }
    }
    if let Some(i) = world.iter().position(Option::is_none) {
        bail!("node {i} is part of a cycle in the node hierarchy");
    }
    out.sort_by_key(|n| n.node);
    Ok(out)
}
