//! How curvature values become vertex attribute data: `custom` (a float SCALAR underscore
//! attribute, default `_CURVATURE`), `texcoord:N` (a float VEC2 `TEXCOORD_N`, curvature in x,
//! 0 in y) or `color:r|g|b|a` (one channel of `COLOR_0`, remapped into [0, 1]).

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
}

impl FromStr for Pack {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<Pack> {
        if s == "custom" {
            return Ok(Pack::Custom);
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
        bail!("unknown --pack '{s}' (expected custom, texcoord:N or color:r|g|b|a)")
    }
}

impl fmt::Display for Pack {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Pack::Custom => f.write_str("custom"),
            Pack::TexCoord(n) => write!(f, "texcoord:{n}"),
            Pack::Color(c) => write!(f, "color:{}", ["r", "g", "b", "a"][*c]),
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
        }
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
