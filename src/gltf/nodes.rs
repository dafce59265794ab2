//! Node hierarchy: which nodes instance which mesh, and with what world scale.
//!
//! Curvature is one value per vertex, whatever the instance: the bake uses the world scale
//! of the mesh's instances when they agree on one uniform scale ([`mesh_instances`]), mesh
//! units otherwise; the bake report lists non-uniformly scaled instances
//! ([`non_uniform_instances`]).

use super::fields::usize_field;
use super::Document;
use crate::{bail, Result};
use serde_json::Value;

/// A node that draws a mesh with a non-uniform world scale.
#[derive(Debug, Clone, PartialEq)]
pub struct NonUniformInstance {
    /// The node's index.
    pub node: usize,
    /// The mesh it draws.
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
    let Some(scales) = instancing_scales(doc, node)? else {
        return Ok(None);
    };
    let base = column_norms(world);
    Ok(scales
        .iter()
        .map(|e| [0, 1, 2].map(|c| base[c] * e[c].abs()))
        .find(|&s| non_uniform(s)))
}

/// World matrix of every node (index = node), from the hierarchy's roots down.
///
/// Node cycles or a node with two parents are errors (the glTF hierarchy must be a forest).
/// Cost: O(nodes).
fn world_matrices(doc: &Document) -> Result<Vec<Mat4>> {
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
    let mut world: Vec<Option<Mat4>> = vec![None; nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = (0..nodes.len())
        .filter(|&i| parent[i] == usize::MAX)
        .map(|i| (i, IDENTITY))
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
        for c in super::array(&nodes[i], "children") {
            stack.push((c.as_u64().unwrap_or(0) as usize, m));
        }
    }
    if let Some(i) = world.iter().position(Option::is_none) {
        bail!("node {i} is part of a cycle in the node hierarchy");
    }
    Ok(world.into_iter().map(|m| m.unwrap_or(IDENTITY)).collect())
}

const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

/// Column norms of the upper 3x3 of `m` (the scale along the mesh's x, y, z axes).
fn column_norms(m: &Mat4) -> [f64; 3] {
    [0, 1, 2].map(|c| (m[c][0].powi(2) + m[c][1].powi(2) + m[c][2].powi(2)).sqrt())
}

/// Every node that draws a mesh with a world scale whose axes differ by more than 1e-4
/// relative (its own transform chain, or any of its EXT_mesh_gpu_instancing instances).
///
/// Node cycles or a node with two parents are errors (the glTF hierarchy must be a forest).
/// Cost: O(nodes).
pub fn non_uniform_instances(doc: &Document) -> Result<Vec<NonUniformInstance>> {
    let nodes = doc.array("nodes");
    let world = world_matrices(doc)?;
    let mut out = Vec::new();
    for (i, m) in world.iter().enumerate() {
        if nodes[i].get("mesh").is_some() {
            let mesh =
                usize_field(&nodes[i], "mesh").map_err(|e| e.context(format!("node {i}")))?;
            let s = column_norms(m);
            if non_uniform(s) {
                out.push(NonUniformInstance {
                    node: i,
                    mesh,
                    scale: s,
                });
            } else if let Some(s) = instancing_scale(doc, &nodes[i], m)
                .map_err(|e| e.context(format!("node {i} EXT_mesh_gpu_instancing")))?
            {
                out.push(NonUniformInstance {
                    node: i,
                    mesh,
                    scale: s,
                });
            }
        }
    }
    Ok(out)
}

/// How one drawing of a mesh maps mesh units to world units.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// The node that draws the mesh.
    pub node: usize,
    /// What supplies the transform: `"node"`, `"instance K"` (EXT_mesh_gpu_instancing) or
    /// `"joint J"` (a skin joint's world matrix times its inverse bind matrix).
    pub via: String,
    /// World scale along the mesh's x, y, z axes (column norms of the linear part).
    pub axes: [f64; 3],
    /// `Some(s)` when the linear part is a similarity (rotation/reflection times `s`, axes
    /// equal and orthogonal within 1e-4 relative), else `None` (non-uniform or sheared).
    pub uniform: Option<f64>,
}

/// The uniform scale of the linear part of `m` if it is a similarity within 1e-4 relative.
fn similarity_scale(m: &Mat4) -> Option<f64> {
    let s = column_norms(m);
    if non_uniform(s) || s.iter().any(|&x| !(x > 0.0 && x.is_finite())) {
        return None;
    }
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        let dot: f64 = (0..3).map(|r| m[a][r] * m[b][r]).sum();
        if dot.abs() > 1e-4 * s[a] * s[b] {
            return None;
        }
    }
    Some((s[0] + s[1] + s[2]) / 3.0)
}

fn instance(node: usize, via: String, m: &Mat4) -> Instance {
    Instance {
        node,
        via,
        axes: column_norms(m),
        uniform: similarity_scale(m),
    }
}

/// Every drawing of every mesh (index = mesh), with its world scale.
///
/// A plain node contributes its world matrix. A node with EXT_mesh_gpu_instancing contributes
/// one entry per instance: its world matrix times the instance's SCALE (instance rotation and
/// translation do not change a uniform scale). A skinned node's own transform is ignored, as
/// the glTF spec requires; it contributes one entry per joint: the joint's world matrix times
/// its inverse bind matrix (the bind pose, which maps mesh units to world units). A mesh no
/// node draws has no entry. Cost: O(nodes + instances + joints).
pub fn mesh_instances(doc: &Document) -> Result<Vec<Vec<Instance>>> {
    let nodes = doc.array("nodes");
    let world = world_matrices(doc)?;
    let mut out: Vec<Vec<Instance>> = vec![Vec::new(); doc.array("meshes").len()];
    for (i, node) in nodes.iter().enumerate() {
        if node.get("mesh").is_none() {
            continue;
        }
        let ctx = |e: crate::Error| e.context(format!("node {i}"));
        let mesh = usize_field(node, "mesh").map_err(ctx)?;
        let Some(list) = out.get_mut(mesh) else {
            bail!("node {i}: mesh {mesh} does not exist");
        };
        if node.get("skin").is_some() {
            let skin = usize_field(node, "skin").map_err(ctx)?;
            list.extend(skin_instances(doc, &world, i, skin).map_err(ctx)?);
            continue;
        }
        match instancing_scales(doc, node).map_err(ctx)? {
            Some(scales) => {
                for (k, s) in scales.iter().enumerate() {
                    let mut m = world[i];
                    for (col, sc) in m.iter_mut().zip(s) {
                        for x in &mut col[..3] {
                            *x *= sc;
                        }
                    }
                    list.push(instance(i, format!("instance {k}"), &m));
                }
            }
            None => list.push(instance(i, "node".into(), &world[i])),
        }
    }
    Ok(out)
}

/// The per-instance SCALE of a node's EXT_mesh_gpu_instancing (None without one; [1,1,1]
/// per instance when the extension has no SCALE but a TRANSLATION/ROTATION).
fn instancing_scales(doc: &Document, node: &Value) -> Result<Option<Vec<[f64; 3]>>> {
    let Some(attrs) = node
        .get("extensions")
        .and_then(|e| e.get("EXT_mesh_gpu_instancing"))
        .and_then(|e| e.get("attributes"))
    else {
        return Ok(None);
    };
    let Some(acc) = attrs.get("SCALE") else {
        return Ok(None);
    };
    let acc = acc.as_u64().ok_or_else(|| {
        crate::Error::new("EXT_mesh_gpu_instancing SCALE must be an accessor index")
    })? as usize;
    let d = super::accessor::decode(doc, acc)?;
    if d.layout.kind != "VEC3" {
        bail!("accessor {acc} (EXT_mesh_gpu_instancing SCALE) must be VEC3");
    }
    Ok(Some(
        d.values
            .chunks_exact(3)
            .map(|e| [e[0], e[1], e[2]])
            .collect(),
    ))
}

/// One [`Instance`] per joint of `skin`: world(joint) x inverseBindMatrix(joint).
fn skin_instances(
    doc: &Document,
    world: &[Mat4],
    node: usize,
    skin: usize,
) -> Result<Vec<Instance>> {
    let Some(s) = doc.array("skins").get(skin) else {
        bail!("skin {skin} does not exist");
    };
    let joints: Vec<usize> = super::array(s, "joints")
        .iter()
        .map(|j| j.as_u64().map(|j| j as usize).filter(|&j| j < world.len()))
        .collect::<Option<_>>()
        .ok_or_else(|| crate::Error::new(format!("skin {skin}: a joint is not a node index")))?;
    let ibm = match s.get("inverseBindMatrices") {
        None => None,
        Some(_) => {
            let a = usize_field(s, "inverseBindMatrices")?;
            let d = super::accessor::decode(doc, a)
                .map_err(|e| e.context(format!("skin {skin} inverseBindMatrices")))?;
            if d.layout.kind != "MAT4" || d.layout.count < joints.len() {
                bail!("skin {skin}: accessor {a} (inverseBindMatrices) must be MAT4 with one matrix per joint");
            }
            Some(d)
        }
    };
    let mut out = Vec::with_capacity(joints.len());
    for (k, &j) in joints.iter().enumerate() {
        let mut b = IDENTITY;
        if let Some(d) = &ibm {
            let e = d.element(k);
            for c in 0..4 {
                for r in 0..4 {
                    b[c][r] = e[c * 4 + r];
                }
            }
        }
        out.push(instance(node, format!("joint {j}"), &mul(&world[j], &b)));
    }
    Ok(out)
}
