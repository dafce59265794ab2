//! Re-bake bookkeeping on verified records: which accessors curvbake may overwrite in place,
//! which slots hold the user's data, and which stale entries of an earlier bake to remove.

use super::verify::{attribute_index, RecordEntry};
use super::BakeRecord;
use crate::gltf::accessor;
use crate::gltf::pack::Pack;
use crate::gltf::refs::AccessorRef;
use crate::gltf::Document;
use crate::{bail, Result};
use serde_json::{json, Value};

/// True when curvbake may overwrite `entry`'s accessor in place: its bufferView is the tight,
/// unstrided float block in buffer 0 that curvbake writes, and every reference to it in the
/// document (`refs`, from [`crate::gltf::refs::accessor_refs`] before the bake) is this same
/// entry in one of `owners` (the primitives baked together with this one, sharing its
/// POSITION). Anything else (another attribute, indices, a morph target, a skin, an
/// animation, an extension) means the accessor is not curvbake's alone: a fresh one is written.
pub(in crate::bake) fn reusable(
    doc: &Document,
    refs: &[Vec<AccessorRef>],
    entry: &RecordEntry,
    owners: &[(usize, usize)],
) -> bool {
    let Some(acc) = doc.array("accessors").get(entry.accessor) else {
        return false;
    };
    let count = acc.get("count").and_then(Value::as_u64).unwrap_or(0);
    let view = acc
        .get("bufferView")
        .and_then(Value::as_u64)
        .and_then(|v| doc.array("bufferViews").get(v as usize));
    let tight = view.is_some_and(|v| {
        let elem = entry.components as u64 * 4;
        v.get("buffer").and_then(Value::as_u64) == Some(0)
            && v.get("byteStride").is_none_or(|s| s.as_u64() == Some(elem))
            && v.get("byteLength").and_then(Value::as_u64) == Some(count * elem)
            && acc.get("byteOffset").is_none_or(|o| o.as_u64() == Some(0))
    });
    let mine = |r: &AccessorRef| match r {
        AccessorRef::Attribute {
            mesh,
            prim,
            target,
            name,
        } => *target == entry.target && *name == entry.name && owners.contains(&(*mesh, *prim)),
        AccessorRef::Other(_) => false,
    };
    tight && refs.get(entry.accessor).is_some_and(|r| r.iter().all(mine))
}

/// Refuses to replace an attribute that holds the user's data (TEXCOORD_N, COLOR_1, or a
/// COLOR_0 channel unless `replace_colors`: `--replace-vertex-colors`); a custom attribute of
/// the same name from another tool is replaced (it is what was asked for).
pub(in crate::bake) fn check_slot_free(
    pj: &Value,
    semantic: &str,
    previous: Option<usize>,
    pack: Pack,
    replace_colors: bool,
) -> Result<()> {
    if let Pack::TexCoord(n) = pack {
        // glTF requires TEXCOORD_0..TEXCOORD_N-1 to exist before TEXCOORD_N.
        if let Some(k) = (0..n).find(|k| {
            pj.get("attributes")
                .and_then(|a| a.get(format!("TEXCOORD_{k}")))
                .is_none()
        }) {
            bail!("has no TEXCOORD_{k}, so {semantic} would break the continuity glTF requires of TEXCOORD sets; use --pack texcoord:{k}");
        }
    }
    let exists = pj.get("attributes").and_then(|a| a.get(semantic)).is_some();
    if !exists || previous.is_some() {
        return Ok(());
    }
    if let Pack::Color(_) = pack {
        if replace_colors {
            return Ok(());
        }
        bail!("has its own vertex colours (COLOR_0); --pack {pack} would overwrite a channel of them and tint the asset: \
               use --pack color1 (COLOR_1, which viewers do not multiply into the base colour) or pass --replace-vertex-colors");
    }
    if semantic == "COLOR_1" {
        bail!("COLOR_1 already holds data that curvbake did not write; --pack {pack} needs COLOR_1 (use custom or texcoord:N)");
    }
    if let Pack::TexCoord(_) = pack {
        bail!("{semantic} already holds data that curvbake did not write; choose another --pack texcoord:N");
    }
    // A custom attribute of the same name from another tool: replace it, it is what was asked.
    Ok(())
}

/// After a re-bake, removes attribute entries the previous bake wrote (`old`: its verified
/// entries) and this one did not rewrite (`now`: (target, name) pairs), so no stale curvature
/// is left behind: e.g. `_CURVATURE_PRINCIPAL` after a re-bake without --principal, or
/// `_CURVATURE` after a switch to texcoord packing. A COLOR_0 that curvbake replaced gets the
/// user's original back when that is still a colour accessor of the primitive's vertex count
/// that nothing references (else it is removed, as when curvbake created it). Entries that no longer point at the
/// verified accessor were changed by someone else and are left alone.
pub(in crate::bake) fn remove_stale(
    doc: &mut Document,
    refs: &[Vec<AccessorRef>],
    (mesh, prim): (usize, usize),
    old: (&BakeRecord, &[RecordEntry]),
    now: &[(Option<usize>, String)],
) -> Result<()> {
    let (rec, entries) = old;
    let pj = &doc.json["meshes"][mesh]["primitives"][prim];
    let vertices = attribute_index(pj, None, "POSITION")
        .and_then(|a| accessor::layout(doc, a).ok())
        .map(|l| l.count);
    let restore = rec.replaced.and_then(|r| r.color_0).filter(|&c| {
        let colour = accessor::layout(doc, c)
            .is_ok_and(|l| (l.kind == "VEC3" || l.kind == "VEC4") && Some(l.count) == vertices);
        // the user's colour is referenced by nothing since curvbake replaced it
        colour && refs.get(c).is_some_and(Vec::is_empty)
    });
    let pj = &mut doc.json["meshes"][mesh]["primitives"][prim];
    for e in entries {
        if now.iter().any(|(t, m)| *t == e.target && *m == e.name) {
            continue;
        }
        let obj = match e.target {
            None => pj.get_mut("attributes"),
            Some(t) => pj.get_mut("targets").and_then(|ts| ts.get_mut(t)),
        };
        let Some(obj) = obj.and_then(Value::as_object_mut) else {
            continue;
        };
        if obj.get(&e.name).and_then(Value::as_u64) != Some(e.accessor as u64) {
            continue;
        }
        match (e.target, e.name.as_str(), restore) {
            (None, "COLOR_0", Some(orig)) => {
                obj.insert(e.name.clone(), json!(orig));
            }
            _ => {
                obj.shift_remove(&e.name);
            }
        }
    }
    Ok(())
}
