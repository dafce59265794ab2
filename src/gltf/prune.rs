//! Removing accessors (and the bufferViews only they used) that nothing references any more:
//! how a re-bake drops the data of attributes it no longer writes (e.g. `_CURVATURE_PRINCIPAL`
//! after a re-bake without --principal). Removal renumbers every accessor and bufferView
//! reference, so it is done only where every reference is known: an asset using an extension
//! outside [`RENUMBER_SAFE_EXTENSIONS`] keeps the unused objects (the caller notes it).
//! The buffer bytes stay (buffer 0's original bytes are never moved); [`compact_own_tail`]
//! closes the gaps a re-bake leaves among curvbake's own bytes at the end of buffer 0.

use super::fields::array;
use super::refs::accessor_refs;
use super::Document;
use serde_json::{json, Value};

/// Extensions known to reference no accessor or bufferView (materials, textures, lights,
/// quantization, variants), so renumbering cannot break them.
pub const RENUMBER_SAFE_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_materials_variants",
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
];

/// Why renumbering is unsafe for this asset (the first unknown extension), or None.
pub fn renumber_blocker(json: &Value) -> Option<String> {
    let used = array(json, "extensionsUsed")
        .iter()
        .filter_map(Value::as_str);
    used.into_iter()
        .find(|e| !e.starts_with("KHR_materials_") && !RENUMBER_SAFE_EXTENSIONS.contains(e))
        .map(str::to_string)
}

/// Removes each accessor of `candidates` that nothing references, then every bufferView that
/// only removed accessors used; renumbers the rest. Returns `new[old]` accessor indices
/// (None: removed), or None when nothing was removed. Requires [`renumber_blocker`] to be
/// None. Extras are not touched: a caller that records indices there updates them. Cost:
/// O(size of the JSON).
pub fn remove_unreferenced_accessors(
    doc: &mut Document,
    candidates: &[usize],
) -> Option<Vec<Option<usize>>> {
    let refs = accessor_refs(&doc.json);
    let mut gone: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&a| refs.get(a).is_some_and(Vec::is_empty))
        .collect();
    gone.sort_unstable();
    gone.dedup();
    if gone.is_empty() {
        return None;
    }
    let views_of_gone: Vec<u64> = gone
        .iter()
        .filter_map(|&a| {
            doc.array("accessors")[a]
                .get("bufferView")
                .and_then(Value::as_u64)
        })
        .collect();
    let n = doc.array("accessors").len();
    let new_index = renumbering(n, &gone);
    renumber_accessor_refs(&mut doc.json, &new_index);
    retain(at(&mut doc.json, &["accessors"]), &new_index);
    // bufferViews: those only the removed accessors used
    let mut used: Vec<u64> = Vec::new();
    for a in doc.array("accessors") {
        used.extend(a.get("bufferView").and_then(Value::as_u64));
        for part in ["indices", "values"] {
            used.extend(a["sparse"][part]["bufferView"].as_u64());
        }
    }
    used.extend(
        doc.array("images")
            .iter()
            .filter_map(|i| i["bufferView"].as_u64()),
    );
    let mut dead: Vec<usize> = views_of_gone
        .into_iter()
        .filter(|v| !used.contains(v))
        .map(|v| v as usize)
        .collect();
    dead.sort_unstable();
    dead.dedup();
    if !dead.is_empty() {
        let dead_ranges: Vec<(usize, usize)> =
            dead.iter().filter_map(|&v| buffer0_range(doc, v)).collect();
        let views = renumbering(doc.array("bufferViews").len(), &dead);
        renumber_view_refs(&mut doc.json, &views);
        retain(at(&mut doc.json, &["bufferViews"]), &views);
        trim_dead_tail(doc, &dead_ranges);
    }
    Some(new_index)
}

/// (start, end) of bufferView `v`'s bytes when it is a view of buffer 0.
pub fn buffer0_range(doc: &Document, v: usize) -> Option<(usize, usize)> {
    let w = doc.array("bufferViews").get(v)?;
    if w.get("buffer").and_then(Value::as_u64) != Some(0) {
        return None;
    }
    let off = w.get("byteOffset").map_or(Some(0), Value::as_u64)? as usize;
    let len = w.get("byteLength")?.as_u64()? as usize;
    Some((off, off.checked_add(len)?))
}

/// Cuts from buffer 0 the bytes of removed views (`dead`) that end it (with their alignment
/// padding) and that no remaining view reaches, so removed accessors do not keep growing a
/// file that is re-baked again and again.
fn trim_dead_tail(doc: &mut Document, dead: &[(usize, usize)]) {
    let live_end = (0..doc.array("bufferViews").len())
        .filter_map(|v| buffer0_range(doc, v))
        .map(|(_, e)| e)
        .max()
        .unwrap_or(0);
    let Some(len) = doc.buffers.first().map(Vec::len) else {
        return;
    };
    let mut end = len;
    while let Some(&(off, _)) = dead
        .iter()
        .find(|&&(off, e)| off < end && e <= end && (e + 3) & !3 >= end && off >= live_end)
    {
        end = off;
    }
    if end < len {
        doc.buffers[0].truncate(end);
        doc.json["buffers"][0]["byteLength"] = serde_json::json!(end);
    }
}

/// (start, end) in buffer 0 of accessor `a`'s bufferView, when it has one there.
pub fn accessor_bytes_in_buffer0(doc: &Document, a: usize) -> Option<(usize, usize)> {
    let v = doc.array("accessors").get(a)?.get("bufferView")?.as_u64()?;
    buffer0_range(doc, v as usize)
}

/// Closes the gaps curvbake's own superseded bytes leave in buffer 0 from byte `from` on: the
/// bufferViews there are moved down, in their order, to consecutive 4-byte-aligned offsets and
/// the buffer ends after the last one. Done only when every view of buffer 0 that reaches past
/// `from` starts at or after it, is one of `own` (curvbake's, from this bake's records), and
/// overlaps no other, and no view carries an extension (which may address buffer bytes
/// itself); otherwise nothing changes. Bytes before `from` are never moved. Returns whether
/// anything moved. Cost: O(views log views + bytes from `from`).
pub fn compact_own_tail(doc: &mut Document, from: usize, own: &[usize]) -> bool {
    let Some(len) = doc.buffers.first().map(Vec::len) else {
        return false;
    };
    if from % 4 != 0 || from > len {
        return false;
    }
    let views = doc.array("bufferViews");
    if views.iter().any(|v| v.get("extensions").is_some()) {
        return false;
    }
    let mut moved: Vec<(usize, usize, usize)> = Vec::new(); // (start, end, view)
    for (v, w) in views.iter().enumerate() {
        if w.get("buffer").and_then(Value::as_u64) != Some(0) {
            continue;
        }
        let Some((off, end)) = buffer0_range(doc, v) else {
            return false; // a view of buffer 0 without a readable range: leave it all
        };
        if end > from {
            if off < from || !own.contains(&v) || end > len {
                return false;
            }
            moved.push((off, end, v));
        }
    }
    moved.sort_unstable();
    if moved.windows(2).any(|w| w[1].0 < w[0].1) {
        return false;
    }
    let mut layout = Vec::with_capacity(moved.len());
    let mut cursor = from;
    for &(off, end, v) in &moved {
        let to = (cursor + 3) & !3;
        layout.push((off, end, v, to));
        cursor = to + (end - off);
    }
    if cursor == len && layout.iter().all(|&(off, _, _, to)| off == to) {
        return false;
    }
    let buf = &mut doc.buffers[0];
    let mut tail = Vec::with_capacity(cursor - from);
    for &(off, end, _, to) in &layout {
        tail.resize(to - from, 0);
        tail.extend_from_slice(&buf[off..end]);
    }
    buf.truncate(from);
    buf.extend_from_slice(&tail);
    for &(_, _, v, to) in &layout {
        doc.json["bufferViews"][v]["byteOffset"] = json!(to);
    }
    doc.json["buffers"][0]["byteLength"] = json!(cursor);
    true
}

/// `new[old]`: the index after removing `gone` (sorted), None for a removed one.
fn renumbering(n: usize, gone: &[usize]) -> Vec<Option<usize>> {
    let mut k = 0;
    (0..n)
        .map(|i| {
            if gone.binary_search(&i).is_ok() {
                None
            } else {
                k += 1;
                Some(k - 1)
            }
        })
        .collect()
}

fn retain(list: Option<&mut Value>, new_index: &[Option<usize>]) {
    if let Some(items) = list.and_then(Value::as_array_mut) {
        let mut i = 0;
        items.retain(|_| {
            i += 1;
            new_index[i - 1].is_some()
        });
    }
}

/// The value at `path` under `v`, without creating anything on the way (IndexMut would).
fn at<'a>(v: &'a mut Value, path: &[&str]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, k| v.get_mut(*k))
}

/// Elements of the array at `path` (none when absent or not an array).
fn items<'a>(v: &'a mut Value, path: &[&str]) -> impl Iterator<Item = &'a mut Value> {
    at(v, path)
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
}

/// Values of the object at `path` (none when absent or not an object).
fn values<'a>(v: &'a mut Value, path: &[&str]) -> impl Iterator<Item = &'a mut Value> {
    at(v, path)
        .and_then(Value::as_object_mut)
        .into_iter()
        .flat_map(|o| o.values_mut())
}

fn remap(slot: Option<&mut Value>, new_index: &[Option<usize>]) {
    let Some(slot) = slot else { return };
    if let Some(n) = slot
        .as_u64()
        .and_then(|o| new_index.get(o as usize))
        .copied()
        .flatten()
    {
        *slot = json!(n);
    }
}

fn renumber_accessor_refs(json: &mut Value, new_index: &[Option<usize>]) {
    for mesh in items(json, &["meshes"]) {
        for p in items(mesh, &["primitives"]) {
            for v in values(p, &["attributes"]) {
                remap(Some(v), new_index);
            }
            remap(at(p, &["indices"]), new_index);
            for t in items(p, &["targets"]) {
                for v in values(t, &[]) {
                    remap(Some(v), new_index);
                }
            }
        }
    }
    for skin in items(json, &["skins"]) {
        remap(at(skin, &["inverseBindMatrices"]), new_index);
    }
    for anim in items(json, &["animations"]) {
        for s in items(anim, &["samplers"]) {
            remap(at(s, &["input"]), new_index);
            remap(at(s, &["output"]), new_index);
        }
    }
}

fn renumber_view_refs(json: &mut Value, new_index: &[Option<usize>]) {
    for a in items(json, &["accessors"]) {
        remap(at(a, &["bufferView"]), new_index);
        remap(at(a, &["sparse", "indices", "bufferView"]), new_index);
        remap(at(a, &["sparse", "values", "bufferView"]), new_index);
    }
    for im in items(json, &["images"]) {
        remap(at(im, &["bufferView"]), new_index);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf::SourceKind;

    #[test]
    fn removes_only_unreferenced_candidates_and_renumbers_every_reference() {
        let json = json!({
            "accessors": [
                {"bufferView": 0}, {"bufferView": 1}, {"bufferView": 2},
                {"bufferView": 3, "sparse": {"indices": {"bufferView": 4}, "values": {"bufferView": 5}}},
                {"bufferView": 6}
            ],
            "bufferViews": [{}, {}, {}, {}, {}, {}, {}, {}],
            "images": [{"bufferView": 7}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 3,
                "targets": [{"POSITION": 4}]}]}],
            "skins": [{"inverseBindMatrices": 4}],
            "animations": [{"samplers": [{"input": 3, "output": 4}]}]
        });
        let mut doc = Document {
            json,
            buffers: vec![],
            path: "x.glb".into(),
            kind: SourceKind::Glb,
        };
        // 1 and 2 are unused; 0 is used, so it stays although it is a candidate
        let new = remove_unreferenced_accessors(&mut doc, &[0, 1, 2]).unwrap();
        assert_eq!(new, vec![Some(0), None, None, Some(1), Some(2)]);
        let j = &doc.json;
        assert_eq!(j["accessors"].as_array().unwrap().len(), 3);
        let p = &j["meshes"][0]["primitives"][0];
        assert_eq!(
            (p["indices"].clone(), p["targets"][0]["POSITION"].clone()),
            (json!(1), json!(2))
        );
        assert_eq!(j["skins"][0]["inverseBindMatrices"], 2);
        assert_eq!(
            j["animations"][0]["samplers"][0],
            json!({"input": 1, "output": 2})
        );
        // views 1 and 2 went with their accessors; the rest shift down by two
        assert_eq!(j["bufferViews"].as_array().unwrap().len(), 6);
        assert_eq!(
            j["accessors"][1],
            json!({"bufferView": 1, "sparse": {"indices": {"bufferView": 2}, "values": {"bufferView": 3}}})
        );
        assert_eq!(j["accessors"][2]["bufferView"], 4);
        assert_eq!(j["images"][0]["bufferView"], 5);
        // nothing created on the way (no "skins": null and the like)
        assert!(j.get("nodes").is_none());
        assert!(remove_unreferenced_accessors(&mut doc, &[0]).is_none());
    }

    #[test]
    fn unknown_extensions_block_renumbering() {
        assert_eq!(renumber_blocker(&json!({})), None);
        let known = json!({"extensionsUsed": ["KHR_materials_unlit", "KHR_mesh_quantization"]});
        assert_eq!(renumber_blocker(&known), None);
        let inst = json!({"extensionsUsed": ["EXT_mesh_gpu_instancing"]});
        assert_eq!(
            renumber_blocker(&inst).as_deref(),
            Some("EXT_mesh_gpu_instancing")
        );
    }
}
