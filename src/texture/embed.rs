//! A map into a glTF document: the PNG as an image in buffer 0 (a bufferView, so a .glb is
//! self-contained), a sampler (linear, mipmapped, clamped), a texture, and the map's record
//! in the material's `extras.curvature_lighting.curvature_map`.
//!
//! The record is the map's schema, documented once here (and in docs/texture.md):
//! `{"texture": T, "texCoord": N, "name": "...", "quantity": "mean_curvature",
//! "channels": "signed"|"concave-convex", "bits": 8|16, "range": R,
//! "range_from": "robust"|"fixed", "decode": "H = r * k[0] + g * k[1] + k[2]",
//! "coefficients": [k0, k1, k2], "color_space": "linear", "size": S, "normalize": "...",
//! "normalization_factor": F, "source": "self"|"high-poly", "slot": "occlusionTexture"|null}`:
//! `range` is the |H| at full scale, `coefficients` the decode rule's (signed: `[2R, 0, -R]`,
//! concave-convex: `[-R, R, 0]`; the snippets' `curv_map_decode` takes them as is), `r` and
//! `g` the sampled channels in [0, 1] (read as linear data, not sRGB).
//!
//! The carrier: a texture that only extras name is unused to glTF tools, and they drop it
//! (glTF-Transform writes the image without its texture and sampler, `prune` deletes it;
//! gltfpack keeps the image without a texture). So when the material has no occlusion
//! texture, the map is also its `occlusionTexture` with `strength` 0, which the glTF spec
//! defines as no occlusion (`1 + strength * (r - 1)` = 1), and the record says `"slot":
//! "occlusionTexture"`: tools then keep, renumber and (gltfpack's UV quantisation) transform
//! the reference, and engines load it as linear data. Readers take the texture and its
//! `KHR_texture_transform` from the slot when the record names one, else from `texture`, else
//! by the texture's or image's `name` (optimisers renumber textures but keep image names).

use super::encode::DECODE_RULE;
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
        "quantity": "mean_curvature",
        "channels": map.channels.name(),
        "bits": map.depth.bits(),
        "range": map.range,
        "range_from": if map.robust { "robust" } else { "fixed" },
        "decode": DECODE_RULE,
        "coefficients": map.channels.coefficients(map.range),
        "color_space": "linear",
        "size": record.size,
        "normalize": record.normalize,
        "normalization_factor": record.normalization_factor,
        "source": if record.from_source { "high-poly" } else { "self" },
        "slot": Value::Null,
    })
}

/// The material slot that carries the map (see the module docs).
pub const CARRIER_SLOT: &str = "occlusionTexture";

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
    let Some(lighting) = extras
        .entry(EXTRAS_KEY)
        .or_insert_with(|| Value::Object(Map::new()))
        .as_object_mut()
    else {
        bail!("material {material}: 'extras.{EXTRAS_KEY}' is not an object")
    };
    let mut rec = record_json(map, record, texture, &name);
    lighting.insert(MAP_KEY.into(), Value::Null);
    if !mat.contains_key(CARRIER_SLOT) {
        mat.insert(
            CARRIER_SLOT.into(),
            json!({"index": texture, "texCoord": record.texcoord, "strength": 0.0}),
        );
        rec["slot"] = json!(CARRIER_SLOT);
    }
    mat["extras"][EXTRAS_KEY][MAP_KEY] = rec;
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

/// One header note per material recording a map (`shader --scene`): where the map is and
/// the coefficients to decode it with. Values are printed as recorded (a record that is not
/// an object, or lacks a key, prints what is there).
pub fn map_notes(json: &Value) -> Vec<String> {
    let Some(materials) = json.get("materials").and_then(Value::as_array) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, m) in materials.iter().enumerate() {
        let Some(r) = m
            .get("extras")
            .and_then(|x| x.get(EXTRAS_KEY))
            .and_then(|x| x.get(MAP_KEY))
        else {
            continue;
        };
        let field = |k: &str| r.get(k).map_or("?".to_string(), Value::to_string);
        if out.is_empty() {
            out.push("Curvature maps (h = curv_sample_map(map, uv, k), linear data):".into());
        }
        out.push(format!(
            "material {i}: texture {} {} (TEXCOORD_{}), {} {}-bit: k = {}",
            field("texture"),
            field("name"),
            field("texCoord"),
            field("channels"),
            field("bits"),
            field("coefficients")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf::SourceKind;
    use crate::texture::{Channels, Depth};

    fn doc(materials: Value) -> Document {
        Document {
            json: json!({"asset": {"version": "2.0"}, "materials": materials,
                         "buffers": [{"byteLength": 4}]}),
            buffers: vec![vec![0; 4]],
            path: "m.glb".into(),
            kind: SourceKind::Glb,
        }
    }

    fn map() -> EncodedMap {
        EncodedMap {
            png: vec![1, 2, 3],
            channels: Channels::Signed,
            depth: Depth::Sixteen,
            range: 2.0,
            robust: true,
            clipped: 0,
        }
    }

    fn record() -> MapRecord {
        MapRecord {
            texcoord: 1,
            size: 4,
            normalize: "bbox".into(),
            normalization_factor: 3.0,
            from_source: false,
        }
    }

    #[test]
    fn the_occlusion_slot_carries_the_map_only_when_free() {
        let own = json!({"index": 7, "strength": 0.5});
        let mut d = doc(json!([{"name": "free"}, {"occlusionTexture": own}]));
        let t0 = embed(&mut d, &map(), 0, &record()).unwrap();
        let t1 = embed(&mut d, &map(), 1, &record()).unwrap();
        assert_eq!((t0, t1), (0, 1));
        let m = &d.json["materials"];
        assert_eq!(
            m[0]["occlusionTexture"],
            json!({"index": 0, "texCoord": 1, "strength": 0.0})
        );
        assert_eq!(m[0]["extras"][EXTRAS_KEY][MAP_KEY]["slot"], CARRIER_SLOT);
        // A material's own occlusion texture is left alone; the record names no slot.
        assert_eq!(m[1]["occlusionTexture"], own);
        let r = &m[1]["extras"][EXTRAS_KEY][MAP_KEY];
        assert_eq!(r["slot"], Value::Null);
        assert_eq!(r["texture"], 1);
        assert_eq!(r["coefficients"], json!([4.0, 0.0, -2.0]));
        // Appended: the PNG at the end of buffer 0, 4-byte aligned.
        assert_eq!(
            d.json["buffers"][0]["byteLength"],
            json!(d.buffers[0].len())
        );
        assert_eq!(d.json["images"][1]["name"], "curvature_map_1");
    }
}
