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

/// How a pack mode stores the values (what a reader undoes to get them back).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueEncoding {
    /// f32 as computed, in channel 0 (other channels 0).
    Float,
    /// One channel of COLOR_0 remapped into [0, 1] by the bake's affine [`Encoding`] (other
    /// channels keep the user's colour): decoded by [`COLOR_DECODE`].
    ColorChannel,
    /// The fixed scale-free 16-bit code of [`sf_encode`] over r and g ([`color1_values`]):
    /// decoded by [`FIXED_CODE_DECODE`] without the record.
    FixedCode,
}

/// The decode rule of [`ValueEncoding::ColorChannel`], as recorded.
pub const COLOR_DECODE: &str = "H = stored * scale + offset";
/// The encode rule of [`ValueEncoding::FixedCode`] ([`sf_encode`], [`color1_values`]).
pub const FIXED_CODE_ENCODE: &str = "q = round(65535 * (0.5 + 0.5 * asinh(k) / asinh(1e4))), r = (q >> 8) / 255, g = (q & 255) / 255, b = 0";
/// The decode rule of [`ValueEncoding::FixedCode`] ([`color1_decode`]).
pub const FIXED_CODE_DECODE: &str =
    "k = sinh((2 * (round(255 r) * 256 + round(255 g)) / 65535 - 1) * asinh(1e4))";
/// What a [`ValueEncoding::FixedCode`] value is.
pub const FIXED_CODE_VALUE: &str = "k = H * normalization.factor (scale-free)";

/// One pack mode as the writer (`bake::write`) and the record (`bake::record`: verification,
/// `encoding`, `code`, `companion`) both see it, so a new mode is its [`Pack::layout`] (plus
/// its spelling and [`Pack::semantic`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PackLayout {
    /// Float components per element of the main attribute that a record accepts; plain
    /// floats and the fixed code write the first, a colour channel 3 or 4 ([`color_values`]).
    pub components: &'static [usize],
    /// The component holding the value.
    pub channel: usize,
    pub encoding: ValueEncoding,
    /// A second attribute written beside the main one: the same values as VEC3
    /// [`ValueEncoding::FixedCode`] (`portable`: COLOR_1).
    pub companion: Option<&'static str>,
    /// The stored values must be scale-free (`--normalize bbox` or `length=L`): the fixed
    /// code, which every reader decodes the same way, is only meaningful for them.
    pub scale_free: bool,
}

impl PackLayout {
    /// True when morph-target deltas can be written in the main attribute's layout (plain
    /// floats without a companion).
    pub fn morph_deltas(&self) -> bool {
        self.encoding == ValueEncoding::Float && self.companion.is_none()
    }
}

impl Pack {
    /// The layout, encoding and decode rule of this mode.
    pub fn layout(&self) -> PackLayout {
        let float = |components| PackLayout {
            components,
            channel: 0,
            encoding: ValueEncoding::Float,
            companion: None,
            scale_free: false,
        };
        match *self {
            Pack::Custom => float(&[1]),
            Pack::TexCoord(_) => float(&[2]),
            Pack::Color(channel) => PackLayout {
                channel,
                encoding: ValueEncoding::ColorChannel,
                ..float(&[3, 4])
            },
            Pack::Color1 => PackLayout {
                encoding: ValueEncoding::FixedCode,
                scale_free: true,
                ..float(&[3])
            },
            Pack::Portable => PackLayout {
                companion: Some("COLOR_1"),
                scale_free: true,
                ..float(&[1])
            },
        }
    }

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

    /// [`PackLayout::scale_free`] of this mode.
    pub fn scale_free(&self) -> bool {
        self.layout().scale_free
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

/// [`ValueEncoding::Float`] data: `components` floats per value, the value first, zeros
/// after (SCALAR for `custom`, VEC2 for `texcoord`: x = value, y = 0).
pub fn plain_values(components: usize, values: &[f64]) -> Vec<f32> {
    let mut out = Vec::with_capacity(values.len() * components);
    for &h in values {
        out.push(h as f32);
        out.extend(std::iter::repeat_n(0.0, components - 1));
    }
    out
}

/// The stored data of `values` in `layout` (colour: through [`color_values`] over the
/// existing COLOR_0 `base`, with `enc`). Returns (data, components).
pub fn encode(
    layout: &PackLayout,
    values: &[f64],
    base: Option<(&[f64], usize)>,
    enc: Option<Encoding>,
) -> (Vec<f32>, usize) {
    match layout.encoding {
        ValueEncoding::Float => (
            plain_values(layout.components[0], values),
            layout.components[0],
        ),
        ValueEncoding::FixedCode => (color1_values(values), 3),
        ValueEncoding::ColorChannel => color_values(
            values,
            base,
            layout.channel,
            enc.expect("a colour channel has its encoding"),
        ),
    }
}

/// The value range `(lo, hi)` as stored in `layout`'s channel (f32; a colour channel through
/// `enc`, the fixed code as its high byte, red: the code is monotonic in the value, so red
/// spans the codes of the range's ends). `None`: a colour channel without its encoding.
pub fn stored_range(
    layout: &PackLayout,
    (lo, hi): (f64, f64),
    enc: Option<Encoding>,
) -> Option<(f64, f64)> {
    let f = |x: f64| f64::from(x as f32);
    match layout.encoding {
        ValueEncoding::Float => Some((f(lo), f(hi))),
        ValueEncoding::ColorChannel => {
            let e = enc?;
            let c = |h: f64| f(((h - e.offset) / e.scale).clamp(0.0, 1.0));
            Some((c(lo), c(hi)))
        }
        ValueEncoding::FixedCode => {
            let high = |k: f64| f64::from((sf_encode(k) >> 8) as f32 / 255.0);
            Some((high(lo), high(hi)))
        }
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
    fn every_layout_stores_what_its_record_range_predicts() {
        // The writer's data (`encode`) and the record's check (`stored_range`) read one
        // description: for each mode, the channel's stored min/max must equal the prediction
        // from the values' range, and the component count must be one the record accepts.
        let values: Vec<f64> = (0..200).map(|i| (i as f64 - 70.0) * 0.173).collect();
        let (lo, hi) = (values[0], values[199]);
        let modes = [
            Pack::Custom,
            Pack::TexCoord(1),
            Pack::Color(0),
            Pack::Color(3),
            Pack::Color1,
            Pack::Portable,
        ];
        for p in modes {
            let layout = p.layout();
            let enc = (layout.encoding == ValueEncoding::ColorChannel)
                .then(|| color_encoding(lo.abs().max(hi.abs())));
            for base in [None, Some(vec![0.25; 3 * values.len()])] {
                let base = base.as_deref().map(|b| (b, 3));
                let (data, comps) = encode(&layout, &values, base, enc);
                assert!(layout.components.contains(&comps), "{p}: {comps}");
                assert_eq!(data.len(), comps * values.len(), "{p}");
                let channel = data.iter().skip(layout.channel).step_by(comps);
                let got = channel.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(f64::from(x)), b.max(f64::from(x)))
                });
                assert_eq!(Some(got), stored_range(&layout, (lo, hi), enc), "{p}");
            }
        }
        assert_eq!(
            stored_range(&Pack::Color(1).layout(), (0.0, 1.0), None),
            None
        );
        assert!(Pack::Portable.layout().companion.is_some() && Pack::Portable.scale_free());
        assert!(Pack::TexCoord(0).layout().morph_deltas() && !Pack::Color1.layout().morph_deltas());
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
