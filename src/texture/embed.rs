//! A map into a glTF document: the PNG as an image in buffer 0 (a bufferView, so a .glb is
//! self-contained), a sampler (linear, mipmapped, clamped), a texture, and the map's record
//! in the material's `extras.curvature_lighting.curvature_map`.
//!
//! The record is the map's schema, documented once here (and in docs/output-format.md):
//! `{"texture": T, "texCoord": N, "name": "...", "channels": "signed"|"concave-convex",
//! "bits": 8|16, "range": R, "range_from": "robust"|"fixed", "decode": "...", "size": S,
//! "normalize": "...", "normalization_factor": F, "source": "self"|"high-poly"}`. Optimisers
//! renumber textures but keep names and extras: find the texture by `name` when `texture`
//! does not name it.

use super::EncodedMap;
use crate::gltf::append::{append_aligned, ensure_buffer0};
use crate::gltf::fields::usize_field;
use crate::gltf::Document;
use crate::shading::effects::{EXTRAS_KEY, MAP_KEY};
use crate::{bail, Result};
use serde_json::{json, Map, Value};

/// glTF sampler filters and wrap mode.
const LINEAR: u64 = 9729;
const LINEAR_MIPMAP_LINEAR: u64 = 9987;
const CLAMP_TO_EDGE: u64 = 33071;

/// What the record says about a map besides its encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct MapRecord {
    /// The UV set rasterised (`TEXCOORD_n`).
    pub texcoord: u32,
    /// Texels per side.
    pub size: usize,
    /// The values' normalisation, as the bake record spells it (`bbox`, `none`, `length=L`).
    pub normalize: String,
    /// The factor the normalisation multiplied by.
    pub normalization_factor: f64,
    /// Whether the values came from a high-poly source (`--from`).
    pub from_source: bool,
}

/// The name given to the image and texture of material `material`'s map.
pub fn map_name(material: usize) -> String {
    format!("curvature_map_{material}")
}

/// The record JSON of `map` with `record`, pointing at texture `texture`.
pub fn record_json(map: &EncodedMap, record: &MapRecord, texture: usize, name: &str) -> Value {
    json!({
        "texture": texture,
        "texCoord": record.texcoord,
        "name": name,
        "channels": map.channels.name(),
        "bits": map.depth.bits(),
        "range": map.range,
        "range_from": if map.robust { "robust" } else { "fixed" },
        "decode": map.channels.decode_rule(),
        "size": record.size,
        "normalize": record.normalize,
        "normalization_factor": record.normalization_factor,
        "source": if record.from_source { "high-poly" } else { "self" },
    })
}

/// Appends the image, sampler and texture of `map` and records it on `material` (which must
/// exist); returns the texture index. Only appends: nothing existing is renumbered.
pub fn embed(
    doc: &mut Document,
    map: &EncodedMap,
    material: usize,
    record: &MapRecord,
) -> Result<usize> {
    ensure_buffer0(doc)?;
    let declared = usize_field(&doc.json["buffers"][0], "byteLength")?;
    if declared != doc.buffers[0].len() {
        bail!(
            "internal: buffer 0 byteLength {declared} != its {} bytes",
            doc.buffers[0].len()
        );
    }
    let offset = append_aligned(&mut doc.buffers[0], &map.png);
    let len = doc.buffers[0].len();
    doc.json["buffers"][0]["byteLength"] = json!(len);
    let name = map_name(material);
    let view = push(
        doc,
        "bufferViews",
        json!({"buffer": 0, "byteOffset": offset, "byteLength": map.png.len()}),
    )?;
    let image = push(
        doc,
        "images",
        json!({"name": name, "bufferView": view, "mimeType": "image/png"}),
    )?;
    let sampler = push(
        doc,
        "samplers",
        json!({"magFilter": LINEAR, "minFilter": LINEAR_MIPMAP_LINEAR, "wrapS": CLAMP_TO_EDGE, "wrapT": CLAMP_TO_EDGE}),
    )?;
    let texture = push(
        doc,
        "textures",
        json!({"name": name, "source": image, "sampler": sampler}),
    )?;
    let Some(mat) = doc.json["materials"]
        .get_mut(material)
        .and_then(Value::as_object_mut)
    else {
        bail!("material {material} does not exist or is not an object")
    };
    let extras = mat
        .entry("extras")
        .or_insert_with(|| Value::Object(Map::new()));
    let Some(extras) = extras.as_object_mut() else {
        bail!("material {material}: 'extras' is not an object, cannot add '{EXTRAS_KEY}'")
    };
    let lighting = extras
        .entry(EXTRAS_KEY)
        .or_insert_with(|| Value::Object(Map::new()));
    let Some(lighting) = lighting.as_object_mut() else {
        bail!("material {material}: 'extras.{EXTRAS_KEY}' is not an object")
    };
    lighting.insert(MAP_KEY.into(), record_json(map, record, texture, &name));
    Ok(texture)
}

/// Appends `value` to the top-level array `key` (created if absent); returns its index.
fn push(doc: &mut Document, key: &str, value: Value) -> Result<usize> {
    let Some(obj) = doc.json.as_object_mut() else {
        bail!("glTF JSON is not an object")
    };
    let Some(list) = obj
        .entry(key)
        .or_insert_with(|| Value::Array(Vec::new()))
        .as_array_mut()
    else {
        bail!("'{key}' is not an array")
    };
    list.push(value);
    Ok(list.len() - 1)
}

/// Gives every triangle primitive without a material a new empty one (the glTF default
/// material, made explicit so it can hold the record); returns how many were added.
pub fn explicit_materials(doc: &mut Document, prims: &[(usize, usize)]) -> Result<usize> {
    let mut added = None;
    for &(m, p) in prims {
        if doc.json["meshes"][m]["primitives"][p]
            .get("material")
            .is_some()
        {
            continue;
        }
        let index = match added {
            Some(i) => i,
            None => {
                let i = push(doc, "materials", json!({}))?;
                added = Some(i);
                i
            }
        };
        doc.json["meshes"][m]["primitives"][p]["material"] = json!(index);
    }
    Ok(added.map_or(0, |_| 1))
}
