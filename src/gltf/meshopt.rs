//! EXT_meshopt_compression / KHR_meshopt_compression input: every compressed bufferView is
//! decoded by meshoptimizer's reference decoder (the `meshopt` crate's bindings), its bytes
//! appended to buffer 0 and the view re-pointed there, so the rest of curvbake (and the
//! output) sees a plain, uncompressed asset: the extension is removed from the views and from
//! `extensionsUsed` / `extensionsRequired`, and the data-less fallback buffers are dropped
//! (other buffers renumbered). The compressed bytes stay in their buffer, unreferenced.
//!
//! Every size the decoder relies on is checked first (the C decoder is built without its
//! asserts): mode, count, byteStride, filter and the source range, and the decoded total is
//! capped (see [`MAX_RATIO`]). Errors name the bufferView.

use super::fields::{usize_field, usize_field_or};
use super::Document;
use crate::{bail, Context, Result};
use serde_json::{json, Value};

/// The two names of the extension (same bitstream; KHR adds the COLOR filter).
pub const EXTENSIONS: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// Most decoded bytes per compressed byte accepted, plus [`MIN_ALLOWANCE`] over the asset.
/// meshopt's codecs reach a few hundred to one on constant data; this bounds the memory a
/// small hostile file can demand.
pub const MAX_RATIO: usize = 1024;
/// Decoded bytes every asset may use regardless of its compressed size.
pub const MIN_ALLOWANCE: usize = 64 << 20;

/// The meshopt extension object of a JSON object, if any (EXT or KHR).
fn extension(v: &Value) -> Option<(&'static str, &Value)> {
    let ext = v.get("extensions")?;
    EXTENSIONS.iter().find_map(|&n| ext.get(n).map(|e| (n, e)))
}

/// True for a buffer that only stands in for decoded data (`"fallback": true`, no bytes of
/// its own needed): the reader must not load it.
pub fn is_fallback(buffer: &Value) -> bool {
    extension(buffer)
        .and_then(|(_, e)| e.get("fallback"))
        .and_then(Value::as_bool)
        == Some(true)
}

/// Decodes every meshopt-compressed bufferView of `doc` in place (see the module docs).
/// A document without the extension is left untouched. Returns the number of views decoded.
///
/// Cost: linear in the decoded bytes (meshoptimizer decodes at several GB/s).
pub fn decompress(doc: &mut Document) -> Result<usize> {
    let mut allowance = doc
        .buffers
        .iter()
        .map(Vec::len)
        .sum::<usize>()
        .saturating_mul(MAX_RATIO)
        .saturating_add(MIN_ALLOWANCE);
    let views = doc.array("bufferViews").len();
    let mut decoded = 0;
    for v in 0..views {
        let Some((_, ext)) = extension(&doc.json["bufferViews"][v]) else {
            continue;
        };
        let ext = ext.clone();
        let data =
            decode_view(doc, &ext, &mut allowance).with_context(|| format!("bufferView {v}"))?;
        let b0 = doc.buffers.first_mut().ok_or_else(|| {
            crate::Error::new("meshopt-compressed asset has no buffer 0 to hold the decoded data")
        })?;
        while b0.len() % 16 != 0 {
            b0.push(0);
        }
        let offset = b0.len();
        b0.extend_from_slice(&data);
        let len = b0.len();
        doc.json["buffers"][0]["byteLength"] = json!(len);
        let view = doc.json["bufferViews"][v]
            .as_object_mut()
            .ok_or_else(|| crate::Error::new(format!("bufferView {v} is not an object")))?;
        view.insert("buffer".into(), json!(0));
        view.insert("byteOffset".into(), json!(offset));
        view.insert("byteLength".into(), json!(data.len()));
        if let Some(e) = view.get_mut("extensions").and_then(Value::as_object_mut) {
            for n in EXTENSIONS {
                e.shift_remove(n);
            }
            if e.is_empty() {
                view.shift_remove("extensions");
            }
        }
        decoded += 1;
    }
    if decoded > 0 || EXTENSIONS.iter().any(|n| declared(&doc.json, n)) {
        drop_fallback_buffers(doc)?;
        for key in ["extensionsUsed", "extensionsRequired"] {
            if let Some(list) = doc.json.get_mut(key).and_then(Value::as_array_mut) {
                list.retain(|e| !e.as_str().is_some_and(|s| EXTENSIONS.contains(&s)));
                if list.is_empty() {
                    doc.json.as_object_mut().map(|o| o.shift_remove(key));
                }
            }
        }
    }
    Ok(decoded)
}

fn declared(json: &Value, name: &str) -> bool {
    ["extensionsUsed", "extensionsRequired"].iter().any(|k| {
        super::array(json, k)
            .iter()
            .any(|e| e.as_str() == Some(name))
    })
}

/// Removes the fallback buffers (no view may still use one) and renumbers the others.
fn drop_fallback_buffers(doc: &mut Document) -> Result<()> {
    let fallback: Vec<bool> = doc.array("buffers").iter().map(is_fallback).collect();
    if !fallback.iter().any(|&f| f) {
        return Ok(());
    }
    if fallback[0] {
        bail!("buffer 0 is a meshopt fallback buffer; the decoded data would have no home");
    }
    let mut new_index = Vec::with_capacity(fallback.len());
    let mut n = 0;
    for &f in &fallback {
        new_index.push(n);
        if !f {
            n += 1;
        }
    }
    let views = doc
        .json
        .get_mut("bufferViews")
        .and_then(Value::as_array_mut);
    for (i, view) in views.into_iter().flatten().enumerate() {
        let b = usize_field(view, "buffer").with_context(|| format!("bufferView {i}"))?;
        if fallback.get(b) == Some(&true) {
            bail!("bufferView {i} uses meshopt fallback buffer {b} but is not compressed: it has no data");
        }
        if let Some(&nb) = new_index.get(b) {
            view["buffer"] = json!(nb);
        }
    }
    let mut k = 0;
    doc.buffers.retain(|_| {
        k += 1;
        !fallback[k - 1]
    });
    if let Some(list) = doc.json.get_mut("buffers").and_then(Value::as_array_mut) {
        let mut k = 0;
        list.retain(|_| {
            k += 1;
            !fallback[k - 1]
        });
    }
    Ok(())
}

/// The decoded bytes of one compressed view (`ext` = its extension object).
fn decode_view(doc: &Document, ext: &Value, allowance: &mut usize) -> Result<Vec<u8>> {
    let buffer = usize_field(ext, "buffer")?;
    let offset = usize_field_or(ext, "byteOffset", 0)?;
    let length = usize_field(ext, "byteLength")?;
    let stride = usize_field(ext, "byteStride")?;
    let count = usize_field(ext, "count")?;
    let mode = ext.get("mode").and_then(Value::as_str).unwrap_or("");
    let filter = ext.get("filter").and_then(Value::as_str).unwrap_or("NONE");
    let Some(src) = doc.buffers.get(buffer) else {
        bail!("meshopt source buffer {buffer} does not exist");
    };
    let Some(src) = offset
        .checked_add(length)
        .and_then(|end| src.get(offset..end))
    else {
        bail!(
            "meshopt source range {offset}..+{length} exceeds the {} bytes of buffer {buffer}",
            src.len()
        );
    };
    let size = count
        .checked_mul(stride)
        .filter(|&s| s <= *allowance)
        .ok_or_else(|| {
            crate::Error::new(format!(
                "meshopt count {count} x byteStride {stride} exceeds the decoded-size cap ({allowance} bytes left)"
            ))
        })?;
    *allowance -= size;
    let mut out = vec![0u8; size];
    let rc = match mode {
        "ATTRIBUTES" => {
            if stride == 0 || stride > 256 || stride % 4 != 0 {
                bail!("meshopt ATTRIBUTES byteStride {stride} must be a multiple of 4 in 4..=256");
            }
            // SAFETY: `out` holds exactly count * stride bytes; sizes checked above.
            let rc = unsafe {
                meshopt::ffi::meshopt_decodeVertexBuffer(
                    out.as_mut_ptr().cast(),
                    count,
                    stride,
                    src.as_ptr(),
                    src.len(),
                )
            };
            if rc == 0 {
                apply_filter(&mut out, count, stride, filter)?;
            }
            rc
        }
        "TRIANGLES" | "INDICES" => {
            if stride != 2 && stride != 4 {
                bail!("meshopt {mode} byteStride {stride} must be 2 or 4");
            }
            if filter != "NONE" {
                bail!("meshopt {mode} cannot use filter {filter}");
            }
            if mode == "TRIANGLES" && count % 3 != 0 {
                bail!("meshopt TRIANGLES count {count} is not a multiple of 3");
            }
            let f = if mode == "TRIANGLES" {
                meshopt::ffi::meshopt_decodeIndexBuffer
            } else {
                meshopt::ffi::meshopt_decodeIndexSequence
            };
            // SAFETY: `out` holds exactly count * stride bytes, stride is 2 or 4.
            unsafe {
                f(
                    out.as_mut_ptr().cast(),
                    count,
                    stride,
                    src.as_ptr(),
                    src.len(),
                )
            }
        }
        other => bail!("unknown meshopt mode '{other}' (ATTRIBUTES, TRIANGLES, INDICES)"),
    };
    if rc != 0 {
        bail!(
            "meshopt {mode} data does not decode (meshoptimizer error {rc}): corrupt or truncated"
        );
    }
    Ok(out)
}

/// Applies a meshopt decode filter in place, after checking the stride it requires.
fn apply_filter(data: &mut [u8], count: usize, stride: usize, filter: &str) -> Result<()> {
    type Filter = unsafe extern "C" fn(*mut std::os::raw::c_void, usize, usize);
    let (f, ok): (Filter, bool) = match filter {
        "NONE" => return Ok(()),
        "OCTAHEDRAL" => (
            meshopt::ffi::meshopt_decodeFilterOct,
            stride == 4 || stride == 8,
        ),
        "QUATERNION" => (meshopt::ffi::meshopt_decodeFilterQuat, stride == 8),
        "EXPONENTIAL" => (meshopt::ffi::meshopt_decodeFilterExp, stride % 4 == 0),
        "COLOR" => (
            meshopt::ffi::meshopt_decodeFilterColor,
            stride == 4 || stride == 8,
        ),
        other => bail!("unknown meshopt filter '{other}'"),
    };
    if !ok {
        bail!("meshopt filter {filter} cannot use byteStride {stride}");
    }
    // SAFETY: `data` holds count * stride bytes and the stride is one the filter accepts.
    unsafe { f(data.as_mut_ptr().cast(), count, stride) };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf::SourceKind;
    use std::path::PathBuf;

    /// A document whose bufferView 0 is `data` vertex-encoded by meshoptimizer's encoder.
    fn encoded_doc(vertices: &[[u32; 2]]) -> Document {
        let enc = meshopt::encoding::encode_vertex_buffer(vertices).unwrap();
        let n = enc.len();
        Document {
            json: json!({
                "asset": {"version": "2.0"},
                "extensionsUsed": ["EXT_meshopt_compression"],
                "extensionsRequired": ["EXT_meshopt_compression"],
                "buffers": [{"byteLength": n},
                            {"byteLength": vertices.len() * 8, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}],
                "bufferViews": [{"buffer": 1, "byteLength": vertices.len() * 8, "byteStride": 8,
                    "extensions": {"EXT_meshopt_compression": {"buffer": 0, "byteLength": n, "byteStride": 8,
                        "count": vertices.len(), "mode": "ATTRIBUTES"}}}]
            }),
            buffers: vec![enc, Vec::new()],
            path: PathBuf::from("t.glb"),
            kind: SourceKind::Glb,
        }
    }

    #[test]
    fn decodes_views_drops_fallback_buffers_and_the_extension() {
        let v: Vec<[u32; 2]> = (0..100u32).map(|i| [i * 7, 1000 - i]).collect();
        let mut doc = encoded_doc(&v);
        assert_eq!(decompress(&mut doc).unwrap(), 1);
        assert!(doc.json.get("extensionsUsed").is_none());
        assert!(doc.json.get("extensionsRequired").is_none());
        assert_eq!(doc.buffers.len(), 1);
        assert_eq!(doc.json["buffers"].as_array().unwrap().len(), 1);
        let view = &doc.json["bufferViews"][0];
        assert!(view.get("extensions").is_none());
        let off = view["byteOffset"].as_u64().unwrap() as usize;
        assert_eq!(off % 16, 0);
        let bytes = &doc.buffers[0][off..off + 800];
        let expect: Vec<u8> = v.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        assert_eq!(bytes, &expect[..]);
        assert_eq!(
            doc.json["buffers"][0]["byteLength"],
            json!(doc.buffers[0].len())
        );
    }

    #[test]
    fn bad_sizes_and_corrupt_data_are_errors_not_crashes() {
        let v: Vec<[u32; 2]> = (0..64u32).map(|i| [i, i * i]).collect();
        let cases: Vec<(&str, Value, &str)> = vec![
            ("byteStride", json!(6), "multiple of 4"),
            ("byteStride", json!(1024), "multiple of 4"),
            ("count", json!(1u64 << 40), "decoded-size cap"),
            ("mode", json!("SPLINES"), "unknown meshopt mode"),
            ("filter", json!("SPLINE"), "unknown meshopt filter"),
            ("byteLength", json!(3), "does not decode"),
            ("byteOffset", json!(1 << 20), "exceeds"),
        ];
        for (key, val, msg) in cases {
            let mut doc = encoded_doc(&v);
            doc.json["bufferViews"][0]["extensions"]["EXT_meshopt_compression"][key] = val;
            let e = decompress(&mut doc).unwrap_err().to_string();
            assert!(e.contains(msg) && e.contains("bufferView 0"), "{key}: {e}");
        }
        // Truncated source: the decoder reports it.
        let mut doc = encoded_doc(&v);
        doc.buffers[0].truncate(10);
        doc.json["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["byteLength"] =
            json!(10);
        assert!(decompress(&mut doc)
            .unwrap_err()
            .to_string()
            .contains("does not decode"));
        // TRIANGLES needs a multiple of 3 and 2/4-byte indices.
        let mut doc = encoded_doc(&v);
        let e = &mut doc.json["bufferViews"][0]["extensions"]["EXT_meshopt_compression"];
        e["mode"] = json!("TRIANGLES");
        e["byteStride"] = json!(4);
        e["count"] = json!(64);
        assert!(decompress(&mut doc)
            .unwrap_err()
            .to_string()
            .contains("multiple of 3"));
    }
}
