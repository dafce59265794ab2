//! Text of the preview (titles, colour-bar values, caption): glyphs of the embedded DejaVu
//! Sans subset (`assets/fonts`, its licence beside it) rasterised by `ab_glyph`.
//!
//! Glyph origins sit on whole pixels and advances are rounded, so a string's pixels do not
//! depend on where it starts: the pixels of a substring drawn inside a line are the pixels of
//! that substring drawn alone at its offset ([`width`] of the prefix), which is what the tests
//! check a figure's text against. Characters the subset lacks are drawn as `?`.

use super::image::Image;
use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use std::sync::OnceLock;

/// The embedded font: DejaVu Sans, printable ASCII plus `° ± ² · × α γ λ μ σ – — − ≈ ≤ ≥`.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

fn font() -> &'static FontRef<'static> {
    static F: OnceLock<FontRef<'static>> = OnceLock::new();
    F.get_or_init(|| FontRef::try_from_slice(FONT).expect("the embedded font parses"))
}

/// One line of text placed in a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The characters drawn.
    pub text: String,
    /// Left edge of the line box, pixels from the image's left.
    pub x: usize,
    /// Top of the line box (the baseline is [`ascent`] below), pixels from the image's top.
    pub y: usize,
    /// Font size: the em height in pixels.
    pub px: f32,
    /// What the text is.
    pub role: Role,
}

/// The part of a figure a [`Label`] belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The title of panel `n` (an index in [`super::figure::Figure::panels`]).
    Title(usize),
    /// A value or the unit under the colour bar of panel `n`.
    Bar(usize),
    /// A line under a shaded panel `n` (its RMS against the reference).
    Note(usize),
    /// A heading above one view's panels (with several views).
    View(usize),
    /// A line of the caption under the panels.
    Caption,
}

fn glyph(c: char) -> ab_glyph::GlyphId {
    let f = font();
    match f.glyph_id(c) {
        ab_glyph::GlyphId(0) => f.glyph_id('?'),
        g => g,
    }
}

/// Pixels from the top of the line box to the baseline at size `px`.
pub fn ascent(px: f32) -> usize {
    font().as_scaled(PxScale::from(px)).ascent().ceil() as usize
}

/// Height of a line box at size `px` (ascent to descent, rounded up).
pub fn line_height(px: f32) -> usize {
    let s = font().as_scaled(PxScale::from(px));
    (s.ascent() - s.descent()).ceil() as usize
}

/// Whole-pixel pen positions of `text`'s glyphs, from 0, and the total advance.
fn advances(text: &str, px: f32) -> (Vec<(ab_glyph::GlyphId, usize)>, usize) {
    let s = font().as_scaled(PxScale::from(px));
    let mut pen = 0usize;
    let mut out = Vec::with_capacity(text.len());
    for c in text.chars() {
        let g = glyph(c);
        out.push((g, pen));
        pen += s.h_advance(g).round().max(0.0) as usize;
    }
    (out, pen)
}

/// Width in pixels of `text` at size `px` (the sum of its rounded advances).
pub fn width(text: &str, px: f32) -> usize {
    advances(text, px).1
}

/// The largest size at most `px` (and at least 6) at which `text` fits in `max_width` pixels.
pub fn fit(text: &str, px: f32, max_width: usize) -> f32 {
    let mut p = px;
    while p > 6.0 && width(text, p) > max_width {
        p = (p - 0.5).max(6.0);
    }
    p
}

/// Breaks `text` at spaces into lines no wider than `max_width` at size `px` (a word wider
/// than that gets a line of its own).
pub fn wrap(text: &str, px: f32, max_width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split(' ').filter(|w| !w.is_empty()) {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && width(&candidate, px) > max_width {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Draws `label` in `colour` over `img` (coverage blended with what is there; clipped to the
/// image).
pub fn draw(img: &mut Image, label: &Label, colour: [u8; 3]) {
    let f = font();
    let scale = PxScale::from(label.px);
    let base = (label.y + ascent(label.px)) as f32;
    let (glyphs, _) = advances(&label.text, label.px);
    for (g, pen) in glyphs {
        let placed =
            g.with_scale_and_position(scale, ab_glyph::point((label.x + pen) as f32, base));
        let Some(outline) = f.outline_glyph(placed) else {
            continue; // a space
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, cov| {
            let (x, y) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
            if x < 0 || y < 0 || x as usize >= img.width || y as usize >= img.height {
                return;
            }
            let i = (y as usize * img.width + x as usize) * 3;
            let a = cov.clamp(0.0, 1.0);
            for (px, &c) in img.rgb[i..i + 3].iter_mut().zip(&colour) {
                *px = (*px as f32 + a * (c as f32 - *px as f32)).round() as u8;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_drawn_where_it_is_laid_out_and_does_not_depend_on_its_offset() {
        let px = 15.0;
        let (bg, fg) = ([30, 30, 30], [240, 240, 240]);
        let line = "rig overcast: sky 0.8 × AO, α ≤ 1";
        let mut a = Image::new(width(line, px) + 4, line_height(px) + 2, bg);
        let l = |text: &str, x| Label {
            text: text.into(),
            x,
            y: 1,
            px,
            role: Role::Caption,
        };
        draw(&mut a, &l(line, 2), fg);
        // "overcast" alone at the offset of its prefix: the same pixels.
        let x0 = 2 + width("rig ", px);
        let mut b = Image::new(a.width, a.height, bg);
        draw(&mut b, &l("overcast", x0), fg);
        let mut inked = 0;
        for y in 0..a.height {
            for x in x0..x0 + width("overcast", px) {
                let i = (y * a.width + x) * 3;
                if b.rgb[i..i + 3] != bg {
                    inked += 1;
                    assert_eq!(a.rgb[i..i + 3], b.rgb[i..i + 3], "({x}, {y})");
                }
            }
        }
        assert!(inked > 40, "{inked}");
        // Every glyph of the line is in the font (none fell back to '?').
        assert!(line.chars().all(|c| c == '?' || font().glyph_id(c).0 != 0));
        assert_ne!(width("ab", px), width("a", px));
        assert!(wrap("one two three four", px, width("one two", px))
            .iter()
            .all(|s| width(s, px) <= width("one two", px)));
        assert!(fit("a long title", 20.0, 30) <= 20.0);
        assert!(width("a long title", fit("a long title", 20.0, 60)) <= 60);
    }
}
