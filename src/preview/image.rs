//! Pixels of the preview: sRGB encoding, false colours, and PNG bytes (the `png` crate,
//! image-rs; fixed settings, so the bytes depend on the pixels alone).

use crate::Result;

/// An 8-bit RGB image, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// 8-bit sRGB triples, row-major from the top-left pixel.
    pub rgb: Vec<u8>,
}

impl Image {
    /// An image of one colour.
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Image {
        Image {
            width,
            height,
            rgb: fill
                .iter()
                .copied()
                .cycle()
                .take(width * height * 3)
                .collect(),
        }
    }

    /// Sets pixel (x, y), which must lie inside the image.
    pub fn set(&mut self, x: usize, y: usize, c: [u8; 3]) {
        let i = (y * self.width + x) * 3;
        self.rgb[i..i + 3].copy_from_slice(&c);
    }

    /// PNG bytes: 8-bit RGB, no interlacing, fixed compression and filter, no metadata.
    pub fn png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Fast);
            let mut w = enc
                .write_header()
                .map_err(|e| crate::Error::new(format!("PNG: {e}")))?;
            w.write_image_data(&self.rgb)
                .map_err(|e| crate::Error::new(format!("PNG: {e}")))?;
        }
        Ok(out)
    }
}

/// Linear [0, 1] -> sRGB-encoded [0, 1] (IEC 61966-2-1), clamped.
pub fn srgb(x: f64) -> f64 {
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// A display value in [0, 1] to a byte, rounded.
pub fn byte(x: f64) -> u8 {
    (x.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// False colour of `t` in [0, 1]: dark blue -> blue -> green -> yellow -> red (a simple
/// perceptually ordered ramp; 0.5 is green).
pub fn false_colour(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.05, 0.05, 0.35],
        [0.10, 0.35, 0.90],
        [0.15, 0.75, 0.35],
        [0.95, 0.85, 0.15],
        [0.85, 0.15, 0.10],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    } * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    std::array::from_fn(|k| byte(STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])))
}

/// Diverging colour of `t` in [-1, 1]: blue (-1) -> light grey (0) -> red (+1); clamped,
/// non-finite as 0.
pub fn diverging(t: f64) -> [u8; 3] {
    const BLUE: [f64; 3] = [0.15, 0.35, 0.85];
    const MID: [f64; 3] = [0.92, 0.92, 0.92];
    const RED: [f64; 3] = [0.80, 0.15, 0.12];
    let t = if t.is_finite() {
        t.clamp(-1.0, 1.0)
    } else {
        0.0
    };
    let end = if t < 0.0 { BLUE } else { RED };
    let f = t.abs();
    std::array::from_fn(|k| byte(MID[k] + f * (end[k] - MID[k])))
}

impl Image {
    /// Fills the rectangle at (x, y) of `w` x `h` pixels, clipped to the image.
    pub fn fill(&mut self, x: usize, y: usize, w: usize, h: usize, c: [u8; 3]) {
        for yy in y..(y + h).min(self.height) {
            for xx in x..(x + w).min(self.width) {
                self.set(xx, yy, c);
            }
        }
    }

    /// Copies `src` with its top-left corner at (x, y), clipped to the image.
    pub fn blit(&mut self, src: &Image, x: usize, y: usize) {
        let w = src.width.min(self.width.saturating_sub(x));
        for yy in 0..src.height.min(self.height.saturating_sub(y)) {
            let to = ((y + yy) * self.width + x) * 3;
            let from = yy * src.width * 3;
            self.rgb[to..to + 3 * w].copy_from_slice(&src.rgb[from..from + 3 * w]);
        }
    }

    /// The `w` x `h` pixels at (x, y), as an image (clipped to this one).
    pub fn crop(&self, x: usize, y: usize, w: usize, h: usize) -> Image {
        let mut out = Image::new(w, h, [0; 3]);
        for yy in 0..h.min(self.height.saturating_sub(y)) {
            for xx in 0..w.min(self.width.saturating_sub(x)) {
                let i = ((y + yy) * self.width + x + xx) * 3;
                out.set(xx, yy, [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]);
            }
        }
        out
    }
}
