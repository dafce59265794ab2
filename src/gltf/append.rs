//! New float accessors appended to buffer 0: bytes 4-byte aligned at the end of the buffer,
//! a bufferView with target ARRAY_BUFFER, an accessor with exact min/max, and the buffer's
//! `byteLength` updated. Existing bytes are never moved or changed, except those of an
//! accessor being rewritten whose bufferView nothing else uses (a re-bake's own): its new
//! bytes go where the old ones were when they fit, or replace them at the buffer's end.

use super::fields::usize_field;
use super::Document;
use crate::{bail, Result};
use serde_json::{json, Map, Value};

/// bufferView targets.
pub const ARRAY_BUFFER: u64 = 34962;
pub const ELEMENT_ARRAY_BUFFER: u64 = 34963;

/// Appends `data` to `bin` at the next 4-byte boundary (zero padding); returns its offset.
/// Every accessor curvbake writes starts 4-byte aligned, as glTF requires for floats.
pub fn append_aligned(bin: &mut Vec<u8>, data: &[u8]) -> usize {
    bin.resize((bin.len() + 3) & !3, 0);
    let offset = bin.len();
    bin.extend_from_slice(data);
    offset
}

/// The bufferView object over `len` bytes of buffer 0 at `offset`, with `target`.
pub fn view_json(offset: usize, len: usize, target: u64) -> Value {
    json!({"buffer": 0, "byteOffset": offset, "byteLength": len, "target": target})
}

/// Little-endian bytes of `values`.
pub fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Per-component min and max of element-major `values` (`components` per element), as the
/// f64 of the stored f32 (exact). Infinite when `values` is empty. O(values).
pub fn min_max(values: &[f32], components: usize) -> (Vec<f64>, Vec<f64>) {
    let mut min = vec![f32::INFINITY; components];
    let mut max = vec![f32::NEG_INFINITY; components];
    for e in values.chunks_exact(components) {
        for c in 0..components {
            min[c] = min[c].min(e[c]);
            max[c] = max[c].max(e[c]);
        }
    }
    let wide = |v: Vec<f32>| v.into_iter().map(f64::from).collect();
    (wide(min), wide(max))
}

/// Makes sure buffer 0 exists (an empty one without `uri` if the asset had no buffers).
pub fn ensure_buffer0(doc: &mut Document) -> Result<()> {
    let obj = doc
        .json
        .as_object_mut()
        .ok_or_else(|| crate::Error::new("glTF JSON is not an object"))?;
    let buffers = obj
        .entry("buffers")
        .or_insert_with(|| Value::Array(Vec::new()));
    let Some(buffers) = buffers.as_array_mut() else {
        bail!("'buffers' is not an array")
    };
    if buffers.is_empty() {
        buffers.push(json!({"byteLength": 0}));
        doc.buffers = vec![Vec::new()];
    }
    Ok(())
}

fn array_mut<'a>(doc: &'a mut Document, key: &str) -> Result<&'a mut Vec<Value>> {
    let obj = doc
        .json
        .as_object_mut()
        .ok_or_else(|| crate::Error::new("glTF JSON is not an object"))?;
    obj.entry(key)
        .or_insert_with(|| Value::Array(Vec::new()))
        .as_array_mut()
        .ok_or_else(|| crate::Error::new(format!("'{key}' is not an array")))
}

/// True when accessor `acc`'s bufferView is referenced by nothing else (no other accessor,
/// sparse section, image, or anything under an `extensions` object), so its slot can be
/// reused when the accessor is rewritten.
fn view_exclusive_to(doc: &Document, acc: usize) -> Option<usize> {
    let accessors = doc.array("accessors");
    let bv = accessors.get(acc)?.get("bufferView")?.as_u64()? as usize;
    if accessors.get(acc)?.get("sparse").is_some() {
        return None;
    }
    for (i, a) in accessors.iter().enumerate() {
        let uses = |v: Option<&Value>| v.and_then(Value::as_u64) == Some(bv as u64);
        let sparse = a.get("sparse");
        if (i != acc && uses(a.get("bufferView")))
            || uses(
                sparse
                    .and_then(|s| s.get("indices"))
                    .and_then(|s| s.get("bufferView")),
            )
            || uses(
                sparse
                    .and_then(|s| s.get("values"))
                    .and_then(|s| s.get("bufferView")),
            )
        {
            return None;
        }
    }
    if doc
        .array("images")
        .iter()
        .any(|im| im.get("bufferView").and_then(Value::as_u64) == Some(bv as u64))
    {
        return None;
    }
    // Extensions may refer to bufferViews by keys we do not know; be conservative.
    if doc.json.get("extensions").is_some()
        || doc
            .array("bufferViews")
            .iter()
            .any(|v| v.get("extensions").is_some())
    {
        return None;
    }
    let view = doc.array("bufferViews").get(bv)?;
    (view.get("buffer")?.as_u64()? == 0).then_some(bv)
}

/// (offset, length, whether no other view of buffer 0 reaches past it) of bufferView `bv` of
/// buffer 0, when it is 4-byte aligned and no other view overlaps it.
fn old_bytes(doc: &Document, bv: usize) -> Option<(usize, usize, bool)> {
    let range = |w: &Value| -> Option<(usize, usize)> {
        let off = w.get("byteOffset").map_or(Some(0), Value::as_u64)? as usize;
        let len = w.get("byteLength")?.as_u64()? as usize;
        Some((off, off.checked_add(len)?))
    };
    let views = doc.array("bufferViews");
    let (off, end) = range(views.get(bv)?)?;
    let mut last = true;
    for (i, w) in views.iter().enumerate() {
        if i == bv || w.get("buffer").and_then(Value::as_u64) != Some(0) {
            continue;
        }
        let (w_off, w_end) = range(w)?;
        if w_off < end && w_end > off {
            return None;
        }
        last &= w_end <= off;
    }
    (off % 4 == 0).then_some((off, end - off, last))
}

/// Appends `values` (element-major, `components` per element) as a float accessor of `kind`
/// ("SCALAR", "VEC2", "VEC3", "VEC4") and returns its index.
///
/// Requires finite values (checked; a non-finite value is an error, never written). With
/// `replace = Some(i)`, accessor slot `i` is overwritten instead of a new one appended (and
/// its bufferView slot too when nothing else uses it): this is how a re-bake replaces its
/// attribute without renumbering anything. min/max are computed from the f32 values as
/// stored. Cost: O(values) time, bytes appended to buffer 0.
pub fn push_f32(
    doc: &mut Document,
    values: &[f32],
    components: usize,
    kind: &str,
    replace: Option<usize>,
) -> Result<usize> {
    if components == 0 || values.len() % components != 0 {
        bail!(
            "internal: {} values do not form {kind} elements",
            values.len()
        );
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        bail!(
            "internal: refusing to write non-finite value at element {}",
            i / components
        );
    }
    ensure_buffer0(doc)?;
    let count = values.len() / components;
    let reuse_view = replace.and_then(|a| view_exclusive_to(doc, a));

    let declared = usize_field(&doc.json["buffers"][0], "byteLength")?;
    if declared != doc.buffers[0].len() {
        bail!(
            "internal: buffer 0 byteLength {declared} != its {} bytes",
            doc.buffers[0].len()
        );
    }
    let bytes = f32_bytes(values);
    // The old bytes of an exclusive view being rewritten: reused when the new ones fit (so a
    // re-bake with the same settings leaves the buffer as it was), dropped when they end the
    // buffer; otherwise they stay (dead) and the new bytes are appended. Never when another
    // view holds any of them.
    let old = reuse_view.and_then(|bv| old_bytes(doc, bv));
    let buf = &mut doc.buffers[0];
    let offset = match old {
        Some((off, len, _)) if off + len <= buf.len() && bytes.len() <= len => {
            buf[off..off + bytes.len()].copy_from_slice(&bytes);
            off
        }
        Some((off, len, last)) if last && off <= buf.len() && (off + len + 3) & !3 >= buf.len() => {
            buf.truncate(off);
            append_aligned(buf, &bytes)
        }
        _ => append_aligned(buf, &bytes),
    };
    let new_len = buf.len();
    doc.json["buffers"][0]["byteLength"] = json!(new_len);

    let view = view_json(offset, values.len() * 4, ARRAY_BUFFER);
    let views = array_mut(doc, "bufferViews")?;
    let bv = match reuse_view {
        Some(bv) => {
            views[bv] = view;
            bv
        }
        None => {
            views.push(view);
            views.len() - 1
        }
    };

    let (min, max) = min_max(values, components);
    let mut acc = Map::new();
    acc.insert("bufferView".into(), json!(bv));
    acc.insert("componentType".into(), json!(super::accessor::FLOAT));
    acc.insert("count".into(), json!(count));
    acc.insert("type".into(), json!(kind));
    if count > 0 {
        acc.insert("max".into(), json!(max));
        acc.insert("min".into(), json!(min));
    }
    let accessors = array_mut(doc, "accessors")?;
    Ok(match replace {
        Some(i) if i < accessors.len() => {
            accessors[i] = Value::Object(acc);
            i
        }
        _ => {
            accessors.push(Value::Object(acc));
            accessors.len() - 1
        }
    })
}
