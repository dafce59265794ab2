//! Who references each accessor: primitive attributes, indices and morph targets, skins,
//! animation samplers, and anything inside an `extensions` object (e.g.
//! `EXT_mesh_gpu_instancing` attributes), so a writer can prove an accessor is used only where
//! it expects before replacing it. Extras are not references (they are application data).

use super::fields::array;
use serde_json::Value;

/// One place that names an accessor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AccessorRef {
    /// `meshes[mesh].primitives[prim].attributes[name]` (`target: None`) or
    /// `.targets[t][name]` (`target: Some(t)`).
    Attribute {
        /// Index in `meshes`.
        mesh: usize,
        /// Index in the mesh's `primitives`.
        prim: usize,
        /// The morph target, or `None` for the primitive's own attributes.
        target: Option<usize>,
        /// The attribute semantic (`POSITION`, `_CURVATURE`, ...).
        name: String,
    },
    /// Anything else: indices, a skin, an animation sampler, an extension (described).
    Other(String),
}

/// The first reference of a primitive (attribute, morph target attribute, indices), a skin or
/// an animation sampler to an accessor the file does not have (an integer, or a float with an
/// integer value), described; None when every one
/// names an existing accessor. Such a file is refused: an accessor the bake appends would take
/// the missing index, and the dangling reference would silently name the new data (a
/// `TEXCOORD_0` reading the curvature). O(size of the JSON).
pub fn dangling_accessor_ref(json: &Value) -> Option<String> {
    let n = array(json, "accessors").len() as u64;
    // JSON does not tell 4 from 4.0; neither do other readers (glTF-Validator).
    let index = |v: &Value| {
        v.as_u64().or_else(|| {
            v.as_f64()
                .filter(|f| f.fract() == 0.0 && (0.0..9e15).contains(f))
                .map(|f| f as u64)
        })
    };
    let bad = |v: Option<&Value>| v.and_then(index).filter(|&a| a >= n);
    let named = |what: String, a: u64| {
        Some(format!(
            "{what} names accessor {a}, but the file has {n} accessors"
        ))
    };
    for (m, mesh) in array(json, "meshes").iter().enumerate() {
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let attrs = pj.get("attributes").and_then(Value::as_object);
            for (k, v) in attrs.into_iter().flatten() {
                if let Some(a) = bad(Some(v)) {
                    return named(format!("mesh {m} primitive {p} attribute {k}"), a);
                }
            }
            for (t, tj) in array(pj, "targets").iter().enumerate() {
                for (k, v) in tj.as_object().into_iter().flatten() {
                    if let Some(a) = bad(Some(v)) {
                        return named(format!("mesh {m} primitive {p} target {t} {k}"), a);
                    }
                }
            }
            if let Some(a) = bad(pj.get("indices")) {
                return named(format!("mesh {m} primitive {p} indices"), a);
            }
        }
    }
    for (s, skin) in array(json, "skins").iter().enumerate() {
        if let Some(a) = bad(skin.get("inverseBindMatrices")) {
            return named(format!("skin {s} inverseBindMatrices"), a);
        }
    }
    for (i, anim) in array(json, "animations").iter().enumerate() {
        for (s, sampler) in array(anim, "samplers").iter().enumerate() {
            for key in ["input", "output"] {
                if let Some(a) = bad(sampler.get(key)) {
                    return named(format!("animation {i} sampler {s} {key}"), a);
                }
            }
        }
    }
    None
}

/// References to every accessor index (`out[a]` lists the references to accessor `a`; indices
/// beyond the `accessors` array are dropped). O(size of the JSON).
pub fn accessor_refs(json: &Value) -> Vec<Vec<AccessorRef>> {
    let n = array(json, "accessors").len();
    let mut out: Vec<Vec<AccessorRef>> = vec![Vec::new(); n];
    let mut add = |a: Option<u64>, r: AccessorRef| {
        if let Some(v) = a.and_then(|a| out.get_mut(a as usize)) {
            v.push(r);
        }
    };
    for (m, mesh) in array(json, "meshes").iter().enumerate() {
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let attrs = pj.get("attributes").and_then(Value::as_object);
            for (k, v) in attrs.into_iter().flatten() {
                let r = AccessorRef::Attribute {
                    mesh: m,
                    prim: p,
                    target: None,
                    name: k.clone(),
                };
                add(v.as_u64(), r);
            }
            for (t, tj) in array(pj, "targets").iter().enumerate() {
                for (k, v) in tj.as_object().into_iter().flatten() {
                    let r = AccessorRef::Attribute {
                        mesh: m,
                        prim: p,
                        target: Some(t),
                        name: k.clone(),
                    };
                    add(v.as_u64(), r);
                }
            }
            let what = || AccessorRef::Other(format!("mesh {m} primitive {p} indices"));
            add(pj.get("indices").and_then(Value::as_u64), what());
        }
    }
    for (s, skin) in array(json, "skins").iter().enumerate() {
        let r = AccessorRef::Other(format!("skin {s} inverseBindMatrices"));
        add(skin.get("inverseBindMatrices").and_then(Value::as_u64), r);
    }
    for (a, anim) in array(json, "animations").iter().enumerate() {
        for (s, sampler) in array(anim, "samplers").iter().enumerate() {
            for key in ["input", "output"] {
                let r = AccessorRef::Other(format!("animation {a} sampler {s} {key}"));
                add(sampler.get(key).and_then(Value::as_u64), r);
            }
        }
    }
    // Extensions may name accessors under keys we do not know: every integer under an
    // `accessor`-like key or in an `attributes` object inside any `extensions` counts.
    let mut ext = Vec::new();
    extension_indices(json, false, "", &mut ext);
    for (a, path) in ext {
        add(Some(a), AccessorRef::Other(format!("extension {path}")));
    }
    out
}

/// Collects (index, path) of integers inside `extensions` objects that may be accessor
/// references: values of keys containing "accessor" (any case), and every value of an
/// `attributes` object. Skips `extras`.
fn extension_indices(v: &Value, inside: bool, path: &str, out: &mut Vec<(u64, String)>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                if k == "extras" {
                    continue;
                }
                let p = format!("{path}/{k}");
                let now_inside = inside || k == "extensions";
                if now_inside && (k.to_ascii_lowercase().contains("accessor") || k == "attributes")
                {
                    collect_ints(x, &p, out);
                }
                extension_indices(x, now_inside, &p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                extension_indices(x, inside, &format!("{path}/{i}"), out);
            }
        }
        _ => {}
    }
}

fn collect_ints(v: &Value, path: &str, out: &mut Vec<(u64, String)>) {
    match v {
        Value::Number(n) => out.extend(n.as_u64().map(|a| (a, path.to_string()))),
        Value::Object(o) => o
            .iter()
            .for_each(|(k, x)| collect_ints(x, &format!("{path}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| collect_ints(x, &format!("{path}/{i}"), out)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn finds_every_kind_of_reference() {
        let j = json!({
            "accessors": [{}, {}, {}, {}, {}, {}, {}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "_CURVATURE": 1},
                "indices": 2, "targets": [{"POSITION": 3}], "extras": {"curvbake": {"accessor": 6}}}]}],
            "skins": [{"inverseBindMatrices": 4}],
            "animations": [{"samplers": [{"input": 5, "output": 5}]}],
            "nodes": [{"extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 6}}}}]
        });
        let r = accessor_refs(&j);
        assert_eq!(
            r[1],
            vec![AccessorRef::Attribute {
                mesh: 0,
                prim: 0,
                target: None,
                name: "_CURVATURE".into()
            }]
        );
        assert!(matches!(&r[2][0], AccessorRef::Other(s) if s.contains("indices")));
        assert!(matches!(
            &r[3][0],
            AccessorRef::Attribute {
                target: Some(0),
                ..
            }
        ));
        assert_eq!(r[4].len(), 1);
        assert_eq!(r[5].len(), 2);
        // the instancing extension counts; the curvbake record in extras does not
        assert_eq!(r[6].len(), 1, "{:?}", r[6]);
        assert!(matches!(&r[6][0], AccessorRef::Other(s) if s.contains("EXT_mesh_gpu_instancing")));
    }
}
