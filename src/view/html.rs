//! The page's bytes: the template (`page.html`), the vendored three.js build, the shipped
//! GLSL snippet and the mesh, all in one HTML file.

use crate::Result;
use serde_json::{json, Value};

/// three.js 0.187.0 as published on npm (`build/three.core.js`, `build/three.module.js`,
/// MIT licence in `assets/three/LICENSE`); a test keeps them byte-identical to the package.
pub const THREE_CORE: &str = include_str!("../../assets/three/three.core.js");
/// See [`THREE_CORE`].
pub const THREE_MODULE: &str = include_str!("../../assets/three/three.module.js");
/// three.js's licence, embedded in every page beside the code.
pub const THREE_LICENSE: &str = include_str!("../../assets/three/LICENSE");
/// The shipped snippet `shader_snippets/curvature_lighting.glsl` (both effects), embedded as
/// is: the page shades with it and nothing else. An effect the page leaves off gets its
/// neutral parameters (`alpha = 0`, `lambda = 0`: the snippet's identity, exactly).
pub const GLSL_SNIPPET: &str = include_str!("../../shader_snippets/curvature_lighting.glsl");
/// The page: markup, style and the viewer's script; `/*CURVBAKE_PAYLOAD*/null` is replaced.
const TEMPLATE: &str = include_str!("page.html");
const MARK: &str = "/*CURVBAKE_PAYLOAD*/null";

/// What the page embeds.
pub struct Inputs<'a> {
    /// The settings the page starts from (title, effects, scale, rigs, notes...).
    pub data: Value,
    /// Vertex positions (mesh units).
    pub positions: &'a [[f64; 3]],
    /// Outward unit vertex normals.
    pub normals: &'a [[f64; 3]],
    /// Triangles (vertex indices).
    pub triangles: &'a [[u32; 3]],
    /// Baked `H` per vertex.
    pub h: &'a [f64],
    /// AO per vertex, if any.
    pub ao: Option<&'a [f64]>,
}

/// The HTML document. Geometry goes in as base64 little-endian f32 / u32 arrays (what the
/// page hands to WebGL as is); the payload is one JSON value whose `</` are escaped so no
/// string in it can end the script element.
pub fn render(i: &Inputs) -> Result<String> {
    let f32s = |it: &mut dyn Iterator<Item = f64>| {
        let bytes: Vec<u8> = it.flat_map(|x| (x as f32).to_le_bytes()).collect();
        base64(&bytes)
    };
    let positions = f32s(&mut i.positions.iter().flatten().copied());
    let normals = f32s(&mut i.normals.iter().flatten().copied());
    let indices: Vec<u8> = i
        .triangles
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let payload = json!({
        "data": i.data,
        "geometry": {
            "positions": positions,
            "normals": normals,
            "h": f32s(&mut i.h.iter().copied()),
            "ao": i.ao.map(|a| f32s(&mut a.iter().copied())),
            "indices": base64(&indices),
        },
        "snippet": GLSL_SNIPPET,
        "three": {"core": THREE_CORE, "module": THREE_MODULE, "license": THREE_LICENSE},
    });
    let text = serde_json::to_string(&payload)?.replace("</", "<\\/");
    let (head, tail) = TEMPLATE
        .split_once(MARK)
        .expect("the template holds the payload mark");
    let mut out = String::with_capacity(head.len() + text.len() + tail.len());
    out.push_str(head);
    out.push_str(&text);
    out.push_str(tail);
    Ok(out)
}

/// Standard base64 with padding (RFC 4648), for the page's typed arrays.
fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                out.push(ABC[(n >> (18 - 6 * k)) as usize & 63] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_trips_through_the_decoder_every_length() {
        let data: Vec<u8> = (0..=255u8).chain((0..100).map(|i| i * 7)).collect();
        for len in [0, 1, 2, 3, 4, 5, 255, data.len()] {
            let enc = base64(&data[..len]);
            assert_eq!(enc.len(), len.div_ceil(3) * 4);
            let dec = crate::gltf::datauri::base64_decode(enc.as_bytes()).unwrap();
            assert_eq!(dec, &data[..len]);
        }
        assert_eq!(base64(b"Man"), "TWFu");
        assert_eq!(base64(b"Ma"), "TWE=");
        assert_eq!(base64(b"M"), "TQ==");
    }

    #[test]
    fn the_template_holds_one_payload_mark() {
        assert_eq!(TEMPLATE.matches(MARK).count(), 1);
    }
}
