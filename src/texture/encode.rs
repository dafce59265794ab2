//! Curvature texels -> image codes and PNG bytes, and the decode rule a reader applies.
//!
//! Two layouts: one channel, signed (`t = 0.5 + 0.5 * H / range`, grey PNG), or two channels
//! as Knald writes them: concave in red (`max(-H, 0) / range`), convex in green
//! (`max(H, 0) / range`), blue 0 (RGB PNG). 8 or 16 bits per channel. `t` is what a GPU's
//! texture fetch returns (a normalised unsigned value in [0, 1]).

use crate::{bail_usage, Error, Result};
use std::fmt;
use std::str::FromStr;

/// The decode rule every layout shares, as recorded (`r`, `g`: the sampled red and green in
/// [0, 1], as a GPU's fetch of the linear, unsigned-normalised texture returns them; `k`: the
/// recorded coefficients). A grey PNG loaded as one channel reads `g = 0`; the signed layout
/// never uses it.
pub const DECODE_RULE: &str = "H = r * k[0] + g * k[1] + k[2]";

/// Share of covered texels whose |H| the robust range keeps unclipped.
pub const ROBUST_QUANTILE: f64 = 0.99;

/// The channel layout of the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Channels {
    /// One channel: `t = 0.5 + 0.5 * H / range` (grey PNG).
    #[default]
    Signed,
    /// Concave in red, convex in green (RGB PNG, blue 0), as Knald's dual-channel maps.
    Dual,
}

impl Channels {
    /// The recorded spelling (`signed`, `concave-convex`).
    pub fn name(self) -> &'static str {
        match self {
            Channels::Signed => "signed",
            Channels::Dual => "concave-convex",
        }
    }

    /// The decode coefficients `k` of [`DECODE_RULE`] for `range`: signed `[2R, 0, -R]`,
    /// concave-convex `[-R, R, 0]` (the snippets' `curv_map_decode` takes them as is).
    pub fn coefficients(self, range: f64) -> [f64; 3] {
        match self {
            Channels::Signed => [2.0 * range, 0.0, -range],
            Channels::Dual => [-range, range, 0.0],
        }
    }

    fn per_texel(self) -> usize {
        match self {
            Channels::Signed => 1,
            Channels::Dual => 3,
        }
    }
}

impl FromStr for Channels {
    type Err = Error;
    fn from_str(s: &str) -> Result<Channels> {
        match s {
            "signed" => Ok(Channels::Signed),
            "concave-convex" | "dual" => Ok(Channels::Dual),
            _ => bail_usage!("unknown channel layout '{s}' (expected signed or concave-convex)"),
        }
    }
}

impl fmt::Display for Channels {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Bits per channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Depth {
    /// 8-bit PNG.
    Eight,
    /// 16-bit PNG (browsers decode it to 8 bits; native loaders keep 16).
    #[default]
    Sixteen,
}

impl Depth {
    /// 8 or 16.
    pub fn bits(self) -> u32 {
        match self {
            Depth::Eight => 8,
            Depth::Sixteen => 16,
        }
    }

    /// The largest code.
    pub fn max_code(self) -> f64 {
        ((1u32 << self.bits()) - 1) as f64
    }

    /// From 8 or 16.
    pub fn from_bits(bits: u32) -> Result<Depth> {
        match bits {
            8 => Ok(Depth::Eight),
            16 => Ok(Depth::Sixteen),
            _ => bail_usage!("--bits must be 8 or 16, got {bits}"),
        }
    }
}

/// How the range is chosen (`--range`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum RangeChoice {
    /// The asset's robust range: the [`ROBUST_QUANTILE`] of |H| over the covered texels.
    #[default]
    Robust,
    /// This |H| maps to full scale (shared by a set of assets or tiles).
    Fixed(f64),
}

impl FromStr for RangeChoice {
    type Err = Error;
    fn from_str(s: &str) -> Result<RangeChoice> {
        if s == "robust" {
            return Ok(RangeChoice::Robust);
        }
        match s.parse::<f64>() {
            Ok(r) if r.is_finite() && r > 0.0 => Ok(RangeChoice::Fixed(r)),
            _ => bail_usage!("--range must be 'robust' or a finite number > 0, got '{s}'"),
        }
    }
}

/// The range in force for `values` (covered texels): [`RangeChoice::Fixed`] as given, or the
/// robust quantile (1 when every value is 0, so the decode stays finite).
pub fn choose_range(choice: RangeChoice, covered_values: &[f64]) -> f64 {
    match choice {
        RangeChoice::Fixed(r) => r,
        RangeChoice::Robust => {
            let mut a: Vec<f64> = covered_values.iter().map(|v| v.abs()).collect();
            if a.is_empty() {
                return 1.0;
            }
            let k = ((a.len() - 1) as f64 * ROBUST_QUANTILE).round() as usize;
            let (_, q, _) = a.select_nth_unstable_by(k, f64::total_cmp);
            if *q > 0.0 && q.is_finite() {
                *q
            } else {
                1.0
            }
        }
    }
}

/// The encoded image: codes per texel, row-major, `Channels::per_texel` codes each.
#[derive(Debug, Clone, PartialEq)]
pub struct Encoded {
    /// Codes (8-bit values use 0..=255).
    pub codes: Vec<u16>,
    /// Texels whose |H| exceeded the range (stored at full scale).
    pub clipped: usize,
}

/// Encodes `values` with `range`. Cost: O(texels).
pub fn encode(values: &[f64], channels: Channels, depth: Depth, range: f64) -> Encoded {
    let max = depth.max_code();
    let q = |t: f64| (t.clamp(0.0, 1.0) * max).round() as u16;
    let mut codes = Vec::with_capacity(values.len() * channels.per_texel());
    let mut clipped = 0;
    for &v in values {
        let x = v / range;
        if x.abs() > 1.0 {
            clipped += 1;
        }
        let x = x.clamp(-1.0, 1.0);
        match channels {
            Channels::Signed => codes.push(q(0.5 + 0.5 * x)),
            Channels::Dual => codes.extend([q(-x), q(x), 0]),
        }
    }
    Encoded { codes, clipped }
}

/// The value a reader decodes from texel codes (`codes`: one texel's channels), by
/// [`DECODE_RULE`] with [`Channels::coefficients`].
pub fn decode(codes: &[u16], channels: Channels, depth: Depth, range: f64) -> f64 {
    let t = |c: u16| c as f64 / depth.max_code();
    let g = if codes.len() > 1 { t(codes[1]) } else { 0.0 };
    crate::shading::model::map_decode([t(codes[0]), g], channels.coefficients(range))
}

/// The largest decode error of an unclipped value: half a code step of the layout.
pub fn step(channels: Channels, depth: Depth, range: f64) -> f64 {
    match channels {
        Channels::Signed => range / depth.max_code(),
        Channels::Dual => 0.5 * range / depth.max_code(),
    }
}

/// PNG bytes of the encoded image (fixed encoder settings: the same bytes every run).
pub fn png(
    e: &Encoded,
    width: usize,
    height: usize,
    channels: Channels,
    depth: Depth,
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let fail = |e: png::EncodingError| Error::new(format!("PNG: {e}"));
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(match channels {
            Channels::Signed => png::ColorType::Grayscale,
            Channels::Dual => png::ColorType::Rgb,
        });
        enc.set_compression(png::Compression::Fast);
        let data: Vec<u8> = match depth {
            Depth::Eight => {
                enc.set_depth(png::BitDepth::Eight);
                e.codes.iter().map(|&c| c as u8).collect()
            }
            Depth::Sixteen => {
                enc.set_depth(png::BitDepth::Sixteen);
                e.codes.iter().flat_map(|c| c.to_be_bytes()).collect()
            }
        };
        let mut w = enc.write_header().map_err(fail)?;
        w.write_image_data(&data).map_err(fail)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_layout_decodes_within_its_step() {
        for channels in [Channels::Signed, Channels::Dual] {
            for depth in [Depth::Eight, Depth::Sixteen] {
                let range = 2.5;
                let values: Vec<f64> = (-100..=100).map(|i| i as f64 * 0.025).collect();
                let e = encode(&values, channels, depth, range);
                assert_eq!(e.clipped, 0);
                let n = channels.per_texel();
                let s = step(channels, depth, range);
                for (i, &v) in values.iter().enumerate() {
                    let d = decode(&e.codes[i * n..(i + 1) * n], channels, depth, range);
                    assert!((d - v).abs() <= s + 1e-12, "{channels} {depth:?} {v} {d}");
                }
            }
        }
    }

    #[test]
    fn out_of_range_values_clip_and_are_counted() {
        let e = encode(&[3.0, -3.0, 0.5], Channels::Signed, Depth::Eight, 1.0);
        assert_eq!((e.codes[0], e.codes[1], e.clipped), (255, 0, 2));
    }

    #[test]
    fn the_robust_range_ignores_the_top_percent() {
        let mut v: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        v[5] = 1e6;
        let r = choose_range(RangeChoice::Robust, &v);
        assert!((0.98..=1.0).contains(&r), "{r}");
        assert_eq!(choose_range(RangeChoice::Robust, &[0.0, 0.0]), 1.0);
        assert_eq!(
            "0.5".parse::<RangeChoice>().unwrap(),
            RangeChoice::Fixed(0.5)
        );
        assert!("-1".parse::<RangeChoice>().is_err() && "nan".parse::<RangeChoice>().is_err());
    }

    #[test]
    fn png_bytes_have_the_requested_format() {
        let e = encode(&[0.0, 1.0, -1.0, 0.25], Channels::Dual, Depth::Sixteen, 1.0);
        let bytes = png(&e, 2, 2, Channels::Dual, Depth::Sixteen).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let info = r.info();
        assert_eq!(
            (info.width, info.height, info.bit_depth),
            (2, 2, png::BitDepth::Sixteen)
        );
        assert_eq!(info.color_type, png::ColorType::Rgb);
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        r.next_frame(&mut buf).unwrap();
        assert_eq!(
            u16::from_be_bytes([buf[6], buf[7]]),
            0,
            "texel 1: concave 0"
        );
        assert_eq!(
            u16::from_be_bytes([buf[8], buf[9]]),
            65535,
            "texel 1: convex full"
        );
    }
}
