//! The preview's layout: every view's panels ([`PANELS`]) in two rows of four, each titled,
//! the false-colour ones over a colour bar with its values and unit, the shaded ones over
//! their RMS against the reference; with several views a heading per view; a caption under
//! it all (mesh, rig, effects and parameters, RMS).
//!
//! Sizes follow the panel side `s`: titles `s / 16` pixels (11 to 28), small text `s / 20`
//! (10 to 22), so the default 256-pixel panels give a figure of about 1070 x 740 pixels with
//! 16-pixel titles (readable at 100 % on a laptop screen). A text wider than its room is
//! set smaller (down to 6 pixels); the caption wraps.

use super::image::{diverging, false_colour, Image};
use super::render::{self, Factor, Panel, Scales, View, BACKGROUND, ERROR_RANGE, PANELS};
use super::text::{self, Label, Role};

/// Colour of titles and headings.
const TITLE: [u8; 3] = [235, 235, 235];
/// Colour of values, units, notes and the caption.
const SMALL: [u8; 3] = [200, 200, 204];

/// The colour a text of `role` is drawn in.
pub fn colour(role: Role) -> [u8; 3] {
    match role {
        Role::Title(_) | Role::View(_) => TITLE,
        _ => SMALL,
    }
}

/// One view of the figure and where it was seen from.
pub struct Shot {
    /// Its pixels.
    pub view: View,
    /// Azimuth (degrees, about +Y from +Z).
    pub azimuth: f64,
    /// Elevation (degrees).
    pub elevation: f64,
}

/// Where a panel is in the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// What it shows.
    pub panel: Panel,
    /// Its view (index in the figure's views).
    pub view: usize,
    /// Its title.
    pub title: String,
    /// Left edge of the panel's pixels.
    pub x: usize,
    /// Top of the panel's pixels (its title band is the `title_band` pixels above).
    pub y: usize,
    /// Side in pixels.
    pub size: usize,
    /// Height of the title band above the panel.
    pub title_band: usize,
}

/// The rendered figure and how close each model image is to the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The whole figure.
    pub image: Image,
    /// Pixels of the mesh that the lights reach directly (some light with n . l > 0, none of
    /// those shadowed), over all views; every mesh pixel under a rig without directional
    /// lights.
    pub lit_pixels: usize,
    /// RMS over lit pixels of display values in [0, 1] (sRGB, all channels), all views.
    pub rms_standard: f64,
    /// The same for the curvature-lit image.
    pub rms_modulated: f64,
    /// Every panel, view by view in [`PANELS`] order.
    pub panels: Vec<Placed>,
    /// Every text drawn.
    pub labels: Vec<Label>,
    /// The colour bars' ranges.
    pub scales: Scales,
}

impl Figure {
    /// The modulated image's error against the standard's, for the summary line: a ratio when
    /// the standard's error is at least one 8-bit step (1/255); below that the ratio measures
    /// only rounding (it reaches 10^300 when the standard matches the reference exactly).
    pub fn ratio_text(&self) -> String {
        ratio_text(self.rms_standard, self.rms_modulated)
    }

    /// The pixels of panel `i` (an index in [`Figure::panels`]).
    pub fn panel_image(&self, i: usize) -> Image {
        let p = &self.panels[i];
        self.image.crop(p.x, p.y, p.size, p.size)
    }
}

/// `modulated / standard` as `0.98x`, or why there is no ratio (see [`Figure::ratio_text`]).
pub fn ratio_text(standard: f64, modulated: f64) -> String {
    const STEP: f64 = 1.0 / 255.0;
    if standard >= STEP {
        format!("{:.2}x", modulated / standard)
    } else {
        "standard within one 8-bit step of the reference".into()
    }
}

/// A value for a colour bar whose range spans `span`: enough decimals for three significant
/// digits of the span, a true minus sign.
pub fn value_text(v: f64, span: f64) -> String {
    let d = (1.0 - span.abs().max(1e-12).log10().floor()).clamp(0.0, 6.0) as usize;
    let s = format!("{:.*}", d, v);
    let s = if s.trim_start_matches(['-', '0', '.']).is_empty() {
        format!("{:.*}", d, 0.0)
    } else {
        s
    };
    s.replacen('-', "\u{2212}", 1)
}

/// The title of `panel` under the factor `factor`.
pub fn title(panel: Panel, factor: Factor) -> &'static str {
    match panel {
        Panel::Curvature => "curvature C",
        Panel::Standard => "standard",
        Panel::Modulated => "curvature lighting",
        Panel::Reference => "reference (ray-traced)",
        Panel::Factor => match factor {
            Factor::Gain => "diffuse gain G_D",
            Factor::Ambient => "ambient factor k·A_A",
        },
        Panel::ErrorStandard => "error: standard",
        Panel::ErrorModulated => "error: curvature lighting",
        Panel::Difference => "curvature lighting − standard",
    }
}

/// A colour bar: its range, its map and its unit.
struct Bar {
    lo: f64,
    hi: f64,
    colour: fn(f64, &Scales) -> [u8; 3],
    unit: &'static str,
}

fn bar(panel: Panel, sc: &Scales) -> Option<Bar> {
    let (lo, hi) = sc.factor_range;
    Some(match panel {
        Panel::Curvature => Bar {
            lo: -sc.curvature,
            hi: sc.curvature,
            colour: |t, _| diverging(2.0 * t - 1.0),
            unit: "1/diagonal (− convex, + concave)",
        },
        Panel::Factor => Bar {
            lo,
            hi,
            colour: |t, _| false_colour(t),
            unit: match sc.factor {
                Factor::Gain => "× the diffuse term",
                Factor::Ambient => "× the ambient term",
            },
        },
        Panel::ErrorStandard | Panel::ErrorModulated => Bar {
            lo: 0.0,
            hi: ERROR_RANGE,
            colour: |t, _| false_colour(t),
            unit: "|image − reference|, sRGB 0–1",
        },
        Panel::Difference => Bar {
            lo: -ERROR_RANGE,
            hi: ERROR_RANGE,
            colour: |t, _| false_colour(t),
            unit: "sRGB 0–1 (+ brighter)",
        },
        Panel::Standard | Panel::Modulated | Panel::Reference => return None,
    })
}

/// Pixel sizes of the layout for panels of side `s`.
struct Metrics {
    s: usize,
    gap: usize,
    title_px: f32,
    small_px: f32,
    title_h: usize,
    bar_h: usize,
    heading_h: usize,
    cell_h: usize,
}

impl Metrics {
    fn new(s: usize, views: usize) -> Metrics {
        let title_px = (s as f32 / 16.0).clamp(11.0, 28.0);
        let small_px = (s as f32 / 20.0).clamp(10.0, 22.0);
        let gap = (s / 24).max(4);
        let title_h = text::line_height(title_px) + gap / 2;
        let bar_h = (s / 24).max(4);
        let footer_h = gap / 3 + bar_h + 2 + 2 * text::line_height(small_px) + gap;
        Metrics {
            s,
            gap,
            title_px,
            small_px,
            title_h,
            bar_h,
            heading_h: if views > 1 {
                text::line_height(title_px) + gap / 2
            } else {
                0
            },
            cell_h: title_h + s + footer_h,
        }
    }

    fn width(&self) -> usize {
        4 * self.s + 5 * self.gap
    }

    /// Top of view `v`'s block.
    fn view_y(&self, v: usize) -> usize {
        self.gap + v * (self.heading_h + 2 * self.cell_h + self.gap)
    }
}

/// A label of `text` at `px` (set smaller to fit `room` pixels) placed in `room` from `x`:
/// left, centred or right by `align` (0, 1, 2).
fn placed(text: &str, px: f32, x: usize, y: usize, room: usize, align: u8, role: Role) -> Label {
    let px = text::fit(text, px, room);
    let w = text::width(text, px).min(room);
    let x = match align {
        0 => x,
        1 => x + (room - w) / 2,
        _ => x + room - w,
    };
    Label {
        text: text.to_string(),
        x,
        y,
        px,
        role,
    }
}

/// Lays out `shots` with the common `scales` and the `caption` paragraphs (wrapped to the
/// figure's width). `rig` names the reference's rig under it.
pub fn compose(shots: &[Shot], scales: Scales, caption: &[String], rig: &str) -> Figure {
    let s = shots.first().map_or(16, |v| v.view.size);
    let m = Metrics::new(s, shots.len());
    let caption_px = (s as f32 / 18.0).clamp(11.0, 24.0);
    let caption_lh = text::line_height(caption_px) + 2;
    let lines: Vec<String> = caption
        .iter()
        .flat_map(|p| text::wrap(p, caption_px, m.width() - 2 * m.gap))
        .collect();
    let height = m.view_y(shots.len()) + lines.len() * caption_lh + m.gap;
    let mut img = Image::new(m.width(), height, BACKGROUND);
    let mut panels = Vec::new();
    let mut labels = Vec::new();
    for (v, shot) in shots.iter().enumerate() {
        let top = m.view_y(v);
        if shots.len() > 1 {
            let h = format!(
                "view {} of {}: azimuth {}°, elevation {}°",
                v + 1,
                shots.len(),
                shot.azimuth,
                shot.elevation
            );
            labels.push(placed(
                &h,
                m.title_px,
                m.gap,
                top,
                m.width() - 2 * m.gap,
                0,
                Role::View(v),
            ));
        }
        let images = shot.view.paint(&scales);
        let (rs, rm) = shot.view.rms();
        for (k, (&panel, pimg)) in PANELS.iter().zip(&images).enumerate() {
            let n = panels.len();
            let x = m.gap + (k % 4) * (s + m.gap);
            let cell = top + m.heading_h + (k / 4) * m.cell_h;
            let t = title(panel, scales.factor);
            labels.push(placed(t, m.title_px, x, cell, s, 1, Role::Title(n)));
            let y = cell + m.title_h;
            img.blit(pimg, x, y);
            let foot = y + s + m.gap / 3;
            let note = match panel {
                Panel::Standard => Some(format!("RMS {rs:.4} vs reference")),
                Panel::Modulated => Some(format!("RMS {rm:.4} ({})", ratio_text(rs, rm))),
                Panel::Reference => Some(format!("rig {rig}")),
                _ => None,
            };
            if let Some(note) = note {
                labels.push(placed(&note, m.small_px, x, foot, s, 1, Role::Note(n)));
            }
            if let Some(b) = bar(panel, &scales) {
                for xx in 0..s {
                    let t = xx as f64 / (s.max(2) - 1) as f64;
                    img.fill(x + xx, foot, 1, m.bar_h, (b.colour)(t, &scales));
                }
                let vy = foot + m.bar_h + 2;
                let span = b.hi - b.lo;
                let third = s / 3;
                for (j, v) in [b.lo, 0.5 * (b.lo + b.hi), b.hi].into_iter().enumerate() {
                    let tx = value_text(v, span);
                    let (rx, align) = [(x, 0), (x + third, 1), (x + s - third, 2)][j];
                    labels.push(placed(&tx, m.small_px, rx, vy, third, align, Role::Bar(n)));
                }
                let uy = vy + text::line_height(m.small_px);
                labels.push(placed(b.unit, m.small_px, x, uy, s, 1, Role::Bar(n)));
            }
            panels.push(Placed {
                panel,
                view: v,
                title: t.to_string(),
                x,
                y,
                size: s,
                title_band: m.title_h,
            });
        }
    }
    let cy = m.view_y(shots.len());
    for (i, l) in lines.iter().enumerate() {
        labels.push(Label {
            text: l.clone(),
            x: m.gap,
            y: cy + i * caption_lh,
            px: caption_px,
            role: Role::Caption,
        });
    }
    for l in &labels {
        text::draw(&mut img, l, colour(l.role));
    }
    let lit: usize = shots.iter().map(|v| v.view.lit_pixels).sum();
    let se_s: f64 = shots.iter().map(|v| v.view.se_standard).sum();
    let se_m: f64 = shots.iter().map(|v| v.view.se_modulated).sum();
    let (rms_standard, rms_modulated) = render::rms(lit, se_s, se_m);
    Figure {
        image: img,
        lit_pixels: lit,
        rms_standard,
        rms_modulated,
        panels,
        labels,
        scales,
    }
}
