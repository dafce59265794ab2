//! How curvature values become vertex attribute data: `custom` (a float SCALAR underscore
//! attribute, default `_CURVATURE`), `texcoord:N` (a float VEC2 `TEXCOORD_N`, curvature in x,
//! 0 in y), `color:r|g|b|a` (one channel of `COLOR_0`, remapped into [0, 1]), and the two
//! modes made to survive optimisers and to decode without the record: `color1` (`COLOR_1`,
//! the fixed 16-bit code of [`sf_encode`] split over two 8-bit-exact channels) and `portable`
//! (`color1` plus the float `_CURVATURE_SF`).
//!
//! Why these two: glTF-Transform `prune` (and `optimize`) deletes every `TEXCOORD_n` no
//! texture reads and every `COLOR_n` but `COLOR_0` (on primitives with a material), and keeps
//! `_` attributes; gltfpack deletes `_` attributes and unused `TEXCOORD_n` (even `-kv` remaps
//! texcoords to their bounds without a transform for sets no texture reads) but keeps
//! `COLOR_1`, quantised to 8-bit UNORM (also with `-noq`). An 8-bit UNORM channel that holds
//! `k / 255` survives such quantisation exactly, so two channels carry 16 bits. `COLOR_1` is
//! not multiplied into the base colour by glTF viewers (only `COLOR_0` is), so it never tints.

use crate::{bail, Result};
use std::fmt;
use std::str::FromStr;

/// A packing mode (parsed from `--pack`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pack {
    #[default]
    Custom,
    TexCoord(u32),
    /// Channel 0..=3 (r, g, b, a) of COLOR_0.
    Color(usize),
    /// `COLOR_1` (VEC3): the 16-bit scale-free code of [`sf_encode`], high byte in r, low in g.
    Color1,
    /// [`Pack::Color1`] plus a float SCALAR [`SF_ATTRIBUTE`] holding the same scale-free values.
    Portable,
}

/// The float attribute of `--pack portable`: scale-free curvature `H * L` (L = the
/// normalisation length, by default the bounding-box diagonal), no encoding.
pub const SF_ATTRIBUTE: &str = "_CURVATURE_SF";

/// Largest |value| the scale-free code represents (larger values are clamped): curvature
/// radii down to 1e-4 of the normalisation length.
pub const SF_MAX: f64 = 1e4;

/// `asinh(SF_MAX)`.
fn sf_span() -> f64 {
    SF_MAX.asinh()
}

/// The fixed, scale-free 16-bit code of a normalised curvature `k` (= H * L):
/// `q = round(65535 * (0.5 + 0.5 * asinh(k) / asinh(1e4)))`, `k` clamped to ±1e4.
///
/// asinh is linear near 0 and logarithmic far out, so the error of [`sf_decode`] is relative:
/// at most `1.001 * asinh(1e4) / 65535 * sqrt(1 + k^2)` (1.52e-4 at k = 0, 0.015 % of |k| for
/// |k| > 1). Non-finite input maps to the code of 0. Cost: O(1).
pub fn sf_encode(k: f64) -> u16 {
    let k = if k.is_finite() {
        k.clamp(-SF_MAX, SF_MAX)
    } else {
        0.0
    };
    let t = 0.5 + 0.5 * k.asinh() / sf_span();
    (t * 65535.0).round().clamp(0.0, 65535.0) as u16
}

/// Inverse of [`sf_encode`]: `k = sinh((2 q / 65535 - 1) * asinh(1e4))`.
pub fn sf_decode(q: u16) -> f64 {
    ((2.0 * q as f64 / 65535.0 - 1.0) * sf_span()).sinh()
}

/// `COLOR_1` data (VEC3 float) for normalised values: r = (q >> 8) / 255, g = (q & 255) / 255,
/// b = 0. Every channel is a multiple of 1/255, so 8-bit (or finer) UNORM quantisation keeps
/// it exactly.
pub fn color1_values(values: &[f64]) -> Vec<f32> {
    values
        .iter()
        .flat_map(|&k| {
            let q = sf_encode(k);
            [(q >> 8) as f32 / 255.0, (q & 255) as f32 / 255.0, 0.0]
        })
        .collect()
}

/// Decodes one `COLOR_1` colour (channels as read, in [0, 1]) back to the normalised value:
/// `q = round(255 r) * 256 + round(255 g)`, then [`sf_decode`]. The rounding makes it exact
/// after any UNORM quantisation of 8 bits or more.
pub fn color1_decode(r: f64, g: f64) -> f64 {
    let byte = |c: f64| (c.clamp(0.0, 1.0) * 255.0).round() as u16;
    sf_decode(byte(r) * 256 + byte(g))
}

impl FromStr for Pack {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<Pack> {
        match s {
            "custom" => return Ok(Pack::Custom),
            "color1" => return Ok(Pack::Color1),
            "portable" => return Ok(Pack::Portable),
            _ => {}
        }
        if let Some(n) = s.strip_prefix("texcoord:") {
            return match n.parse::<u32>() {
                Ok(n) if n < 16 => Ok(Pack::TexCoord(n)),
                _ => bail!("--pack texcoord:N needs N in 0..16, got '{n}'"),
            };
        }
        if let Some(c) = s.strip_prefix("color:") {
            return match c {
                "r" => Ok(Pack::Color(0)),
                "g" => Ok(Pack::Color(1)),
                "b" => Ok(Pack::Color(2)),
                "a" => Ok(Pack::Color(3)),
                _ => bail!("--pack color:C needs C in r, g, b, a, got '{c}'"),
            };
        }
        bail!(
            "unknown --pack '{s}' (expected custom, texcoord:N, color:r|g|b|a, color1 or portable)"
        )
    }
}

impl fmt::Display for Pack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Pack::Custom => f.write_str("custom"),
            Pack::TexCoord(n) => write!(f, "texcoord:{n}"),
            Pack::Color(c) => write!(f, "color:{}", ["r", "g", "b", "a"][*c]),
            Pack::Color1 => f.write_str("color1"),
            Pack::Portable => f.write_str("portable"),
        }
    }
}

impl Pack {
    /// The attribute semantic this mode writes, given the custom attribute name.
    pub fn semantic(&self, custom: &str) -> String {
        match self {
            Pack::Custom => custom.to_string(),
            Pack::TexCoord(n) => format!("TEXCOORD_{n}"),
            Pack::Color(_) => "COLOR_0".to_string(),
            Pack::Color1 => "COLOR_1".to_string(),
            Pack::Portable => SF_ATTRIBUTE.to_string(),
        }
    }

    /// The second attribute a mode writes besides [`Pack::semantic`] (`portable`: COLOR_1).
    pub fn companion(&self) -> Option<&'static str> {
        match self {
            Pack::Portable => Some("COLOR_1"),
            _ => None,
        }
    }

    /// True for the modes whose stored values are the fixed scale-free encoding, which need a
    /// scale-free normalisation (`--normalize bbox` or `length=L`).
    pub fn scale_free(&self) -> bool {
        matches!(self, Pack::Color1 | Pack::Portable)
    }
}

/// Checks a custom attribute name: glTF requires application-specific semantics to start
/// with `_`; the rest must be `[A-Za-z0-9_]` so every engine's name mangling keeps it.
pub fn check_custom_name(name: &str) -> Result<()> {
    if !name.starts_with('_')
        || name.len() < 2
        || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
    {
        bail!("--attribute '{name}' must start with '_' and use only A-Z, a-z, 0-9 and '_' (glTF application-specific semantic)");
    }
    Ok(())
}

/// Affine map from stored value `s` to curvature: `H = s * scale + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoding {
    pub scale: f64,
    pub offset: f64,
}

/// The colour encoding for a group whose largest |H| is `max_abs`: 0 maps to 0.5 and
/// `±max_abs` to 1 and 0, so the sign survives and the range is symmetric.
pub fn color_encoding(max_abs: f64) -> Encoding {
    let m = if max_abs > 0.0 && max_abs.is_finite() {
        max_abs
    } else {
        1.0
    };
    Encoding {
        scale: 2.0 * m,
        offset: -m,
    }
}

/// Values for `custom` (SCALAR) or `texcoord` (VEC2: x = value, y = 0). Returns
/// (data, components). Colour packing goes through [`color_values`].
pub fn plain_values(pack: Pack, values: &[f64]) -> (Vec<f32>, usize) {
    match pack {
        Pack::TexCoord(_) => (values.iter().flat_map(|&h| [h as f32, 0.0]).collect(), 2),
        _ => (values.iter().map(|&h| h as f32).collect(), 1),
    }
}

/// COLOR_0 data with `channel` replaced by the encoded curvature.
///
/// `base` is the existing COLOR_0 decoded to floats (`base_components` 3 or 4 per vertex) or
/// `None` (white). Writing alpha into a VEC3 colour widens it to VEC4 with the old RGB kept.
/// Returns (data, components: 3 or 4). Stored values are clamped to [0, 1].
pub fn color_values(
    values: &[f64],
    base: Option<(&[f64], usize)>,
    channel: usize,
    enc: Encoding,
) -> (Vec<f32>, usize) {
    let comps = match base {
        Some((_, 3)) if channel < 3 => 3,
        _ => 4,
    };
    let mut out = Vec::with_capacity(values.len() * comps);
    for (i, &h) in values.iter().enumerate() {
        for c in 0..comps {
            let v = if c == channel {
                ((h - enc.offset) / enc.scale).clamp(0.0, 1.0)
            } else {
                match base {
                    Some((b, bc)) if c < bc => b[i * bc + c],
                    _ => 1.0,
                }
            };
            out.push(v as f32);
        }
    }
    (out, comps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The error bound documented on [`sf_encode`].
    fn sf_bound(k: f64) -> f64 {
        sf_span() / 65535.0 * (1.0 + k * k).sqrt() * 1.001
    }

    #[test]
    fn scale_free_code_meets_its_relative_error_bound_and_is_monotonic() {
        let mut prev = 0u16;
        let mut k = -2e4;
        while k <= 2e4 {
            let q = sf_encode(k);
            assert!(q >= prev, "monotonic at {k}");
            prev = q;
            let kc = k.clamp(-SF_MAX, SF_MAX);
            let d = sf_decode(q);
            assert!((d - kc).abs() <= sf_bound(kc), "{k}: {d}");
            k += if k.abs() < 10.0 {
                0.001
            } else {
                k.abs() * 1e-3
            };
        }
        assert_eq!(sf_encode(f64::NAN), sf_encode(0.0));
        assert!(sf_decode(sf_encode(0.0)).abs() <= 1.52e-4);
        assert_eq!(sf_encode(1e30), 65535);
        assert_eq!(sf_encode(-1e30), 0);
        // Antisymmetric up to the half step around 0.5.
        assert!(
            (sf_decode(sf_encode(3.0)) + sf_decode(sf_encode(-3.0))).abs() < 2.0 * sf_bound(3.0)
        );
    }

    #[test]
    fn color1_survives_8_bit_and_10_bit_unorm_quantisation_exactly() {
        let ks: Vec<f64> = (-2000..=2000).map(|i| i as f64 * 0.0371).collect();
        let c = color1_values(&ks);
        for (i, &k) in ks.iter().enumerate() {
            let (r, g, b) = (c[3 * i] as f64, c[3 * i + 1] as f64, c[3 * i + 2]);
            assert_eq!(b, 0.0);
            let exact = sf_decode(sf_encode(k));
            assert_eq!(color1_decode(r, g), exact);
            // What gltfpack / glTF-Transform write for an 8-bit colour, read back as UNORM.
            for bits in [8u32, 10, 12, 16] {
                let m = ((1u32 << bits) - 1) as f64;
                let q = |x: f64| (x * m).round() / m;
                assert_eq!(color1_decode(q(r), q(g)), exact, "{bits} bits, k = {k}");
            }
            assert!((exact - k).abs() <= sf_bound(k));
        }
    }

    #[test]
    fn parses_and_encodes() {
        assert_eq!("texcoord:2".parse::<Pack>().unwrap(), Pack::TexCoord(2));
        assert_eq!("color:a".parse::<Pack>().unwrap(), Pack::Color(3));
        assert!("color:x".parse::<Pack>().is_err());
        assert_eq!(Pack::Color(1).to_string(), "color:g");
        let enc = color_encoding(2.0);
        let (c, n) = color_values(
            &[-2.0, 0.0, 2.0],
            Some((&[0.1, 0.2, 0.3].repeat(3), 3)),
            1,
            enc,
        );
        assert_eq!(n, 3);
        assert_eq!(c[1], 0.0);
        assert_eq!(c[4], 0.5);
        assert_eq!(c[7], 1.0);
        assert_eq!(c[0], 0.1f32);
        let h = c[4] as f64 * enc.scale + enc.offset;
        assert!(h.abs() < 1e-12);
        let (w, n) = color_values(&[0.0], None, 3, enc);
        assert_eq!((w, n), (vec![1.0, 1.0, 1.0, 0.5], 4));
        assert!(check_custom_name("CURV").is_err());
        assert!(check_custom_name("_CURVATURE").is_ok());
    }
}
