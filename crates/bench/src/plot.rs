//! A small log-log scatter plot written as SVG: error against time, Pareto front marked.
//!
//! Self-contained (no plotting crate): decade ticks with labels, minor ticks, one colour per
//! series, each series' Pareto front drawn as a line through its filled points, a legend.

use std::fmt::Write;

/// One point of a series.
#[derive(Debug, Clone)]
pub struct PlotPoint {
    pub x: f64,
    pub y: f64,
    /// Shown as the point's tooltip (`<title>`).
    pub name: String,
    /// On the series' Pareto front: drawn filled and joined by the front line.
    pub front: bool,
    /// Short text drawn beside the point (e.g. a preset name).
    pub tag: Option<String>,
}

/// Points of one colour (e.g. one noise level).
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<PlotPoint>,
}

/// A whole figure.
#[derive(Debug, Clone)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

const WIDTH: f64 = 820.0;
const HEIGHT: f64 = 560.0;
const LEFT: f64 = 86.0;
const RIGHT: f64 = 210.0;
const TOP: f64 = 48.0;
const BOTTOM: f64 = 64.0;
const PALETTE: [&str; 6] = [
    "#1f77b4", "#ff7f0e", "#d62728", "#2ca02c", "#9467bd", "#8c564b",
];

/// A log10 axis spanning whole decades.
struct LogAxis {
    lo: i32,
    hi: i32,
    pixel_lo: f64,
    pixel_hi: f64,
}

impl LogAxis {
    /// Decades covering all positive finite `values` (one decade around 1 if there are none).
    fn covering(values: impl Iterator<Item = f64>, pixel_lo: f64, pixel_hi: f64) -> LogAxis {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite() && *v > 0.0) {
            min = min.min(v);
            max = max.max(v);
        }
        if !min.is_finite() {
            (min, max) = (1.0, 10.0);
        }
        // Small epsilon so a value of exactly 10^k does not open an empty decade.
        let lo = (min.log10() + 1e-9).floor() as i32;
        let mut hi = (max.log10() - 1e-9).ceil() as i32;
        if hi <= lo {
            hi = lo + 1;
        }
        LogAxis {
            lo,
            hi,
            pixel_lo,
            pixel_hi,
        }
    }

    fn pixel(&self, v: f64) -> f64 {
        let t = (v.log10() - self.lo as f64) / (self.hi - self.lo) as f64;
        self.pixel_lo + t * (self.pixel_hi - self.pixel_lo)
    }
}

/// `10^e` as a readable label: plain decimals for moderate exponents, `1e-5` otherwise.
pub fn decade_label(e: i32) -> String {
    if (0..=4).contains(&e) {
        format!("{}", 10f64.powi(e) as u64)
    } else if (-4..0).contains(&e) {
        format!("{:.*}", (-e) as usize, 10f64.powi(e))
    } else {
        format!("1e{e}")
    }
}

/// Escapes text for SVG element content and attribute values.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Number of points [`render_svg`] draws: those with positive finite coordinates.
pub fn drawable_points(plot: &Plot) -> usize {
    plot.series
        .iter()
        .flat_map(|s| &s.points)
        .filter(|p| drawable(p))
        .count()
}

fn drawable(p: &PlotPoint) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.x > 0.0 && p.y > 0.0
}

/// Renders `plot` as a standalone SVG document.
///
/// Points with a non-positive or non-finite coordinate cannot sit on log axes and are left
/// out (counted in a comment). Every drawn point is a `<circle class="pt ...">`, front points
/// also carry class `front`; each series' front is one `<polyline class="front-line">`.
/// Costs O(points).
pub fn render_svg(plot: &Plot) -> String {
    let all = || plot.series.iter().flat_map(|s| s.points.iter());
    let xa = LogAxis::covering(all().map(|p| p.x), LEFT, WIDTH - RIGHT);
    let ya = LogAxis::covering(all().map(|p| p.y), HEIGHT - BOTTOM, TOP);
    let mut s = String::new();
    svg_header(&mut s, plot);
    svg_axes(&mut s, plot, &xa, &ya);
    svg_series(&mut s, plot, &xa, &ya);
    svg_legend(&mut s, plot);
    let _ = writeln!(s, "</g>\n</svg>");
    s
}

/// The `<svg>` element, the point count comment, the background and the title.
fn svg_header(s: &mut String, plot: &Plot) {
    let all = || plot.series.iter().flat_map(|s| s.points.iter());
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="sans-serif" font-size="12">"#
    );
    let skipped = all().filter(|p| !drawable(p)).count();
    let _ = writeln!(
        s,
        "<!-- points drawn: {}, left out (non-positive or non-finite): {skipped} -->",
        drawable_points(plot)
    );
    let _ = writeln!(
        s,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="white"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
        (LEFT + WIDTH - RIGHT) / 2.0,
        xml_escape(&plot.title)
    );
}

/// Grid, ticks, tick labels, the frame and the axis labels.
fn svg_axes(s: &mut String, plot: &Plot, xa: &LogAxis, ya: &LogAxis) {
    // Grid, ticks and tick labels.
    let (x0, x1, y0, y1) = (LEFT, WIDTH - RIGHT, HEIGHT - BOTTOM, TOP);
    let _ = writeln!(s, r##"<g class="grid" stroke="#e3e3e3">"##);
    for e in xa.lo..=xa.hi {
        let x = xa.pixel(10f64.powi(e));
        let _ = writeln!(s, r#"<line x1="{x:.2}" y1="{y0}" x2="{x:.2}" y2="{y1}"/>"#);
    }
    for e in ya.lo..=ya.hi {
        let y = ya.pixel(10f64.powi(e));
        let _ = writeln!(s, r#"<line x1="{x0}" y1="{y:.2}" x2="{x1}" y2="{y:.2}"/>"#);
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, r#"<g class="ticks" stroke="black">"#);
    for e in xa.lo..=xa.hi {
        for m in 1..10 {
            if e == xa.hi && m > 1 {
                break;
            }
            let x = xa.pixel(m as f64 * 10f64.powi(e));
            let len = if m == 1 { 7.0 } else { 4.0 };
            let _ = writeln!(
                s,
                r#"<line x1="{x:.2}" y1="{y0}" x2="{x:.2}" y2="{}"/>"#,
                y0 + len
            );
        }
    }
    for e in ya.lo..=ya.hi {
        for m in 1..10 {
            if e == ya.hi && m > 1 {
                break;
            }
            let y = ya.pixel(m as f64 * 10f64.powi(e));
            let len = if m == 1 { 7.0 } else { 4.0 };
            let _ = writeln!(
                s,
                r#"<line x1="{}" y1="{y:.2}" x2="{x0}" y2="{y:.2}"/>"#,
                x0 - len
            );
        }
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(s, r#"<g class="tick-labels">"#);
    for e in xa.lo..=xa.hi {
        let x = xa.pixel(10f64.powi(e));
        let _ = writeln!(
            s,
            r#"<text x="{x:.2}" y="{}" text-anchor="middle">{}</text>"#,
            y0 + 21.0,
            decade_label(e)
        );
    }
    for e in ya.lo..=ya.hi {
        let y = ya.pixel(10f64.powi(e));
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{:.2}" text-anchor="end">{}</text>"#,
            x0 - 10.0,
            y + 4.0,
            decade_label(e)
        );
    }
    let _ = writeln!(s, "</g>");
    let _ = writeln!(
        s,
        r#"<rect x="{x0}" y="{y1}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        x1 - x0,
        y0 - y1
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
        (x0 + x1) / 2.0,
        HEIGHT - 18.0,
        xml_escape(&plot.x_label)
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(22 {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        (y0 + y1) / 2.0,
        xml_escape(&plot.y_label)
    );
}

/// One group per series: front line under the points, then points, then tags.
fn svg_series(s: &mut String, plot: &Plot, xa: &LogAxis, ya: &LogAxis) {
    for (k, series) in plot.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let _ = writeln!(
            s,
            r#"<g class="series" data-label="{}" fill="{colour}" stroke="{colour}">"#,
            xml_escape(&series.label)
        );
        let mut front: Vec<&PlotPoint> = series
            .points
            .iter()
            .filter(|p| p.front && drawable(p))
            .collect();
        front.sort_by(|a, b| a.x.total_cmp(&b.x));
        let coords: Vec<String> = front
            .iter()
            .map(|p| format!("{:.2},{:.2}", xa.pixel(p.x), ya.pixel(p.y)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline class="front-line" fill="none" stroke-width="1.6" points="{}"/>"#,
            coords.join(" ")
        );
        for p in series.points.iter().filter(|p| drawable(p)) {
            let (cx, cy) = (xa.pixel(p.x), ya.pixel(p.y));
            let (class, style) = if p.front {
                ("pt front", r#"r="4.5""#)
            } else {
                (
                    "pt",
                    r#"r="3.2" fill="white" stroke-width="1.2" fill-opacity="0.6""#,
                )
            };
            let _ = writeln!(
                s,
                r#"<circle class="{class}" cx="{cx:.2}" cy="{cy:.2}" {style}><title>{}</title></circle>"#,
                xml_escape(&p.name)
            );
            if let Some(tag) = &p.tag {
                let _ = writeln!(
                    s,
                    r#"<text x="{:.2}" y="{:.2}" font-size="10" stroke="none">{}</text>"#,
                    cx + 6.0,
                    cy - 5.0,
                    xml_escape(tag)
                );
            }
        }
        let _ = writeln!(s, "</g>");
    }
}

/// The legend: one entry per series, then the front / dominated markers (its `<g>` is closed
/// by the caller with the `<svg>`).
fn svg_legend(s: &mut String, plot: &Plot) {
    let lx = WIDTH - RIGHT + 16.0;
    let mut ly = TOP + 10.0;
    let _ = writeln!(s, r#"<g class="legend">"#);
    for (k, series) in plot.series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{colour}" stroke-width="1.6"/><circle cx="{}" cy="{ly}" r="4.5" fill="{colour}"/><text x="{}" y="{}">{}</text>"#,
            lx + 24.0,
            lx + 12.0,
            lx + 32.0,
            ly + 4.0,
            xml_escape(&series.label)
        );
        ly += 20.0;
    }
    ly += 6.0;
    let _ = writeln!(
        s,
        r#"<circle cx="{}" cy="{ly}" r="4.5" fill="black"/><text x="{}" y="{}">Pareto front</text>"#,
        lx + 12.0,
        lx + 32.0,
        ly + 4.0
    );
    ly += 20.0;
    let _ = writeln!(
        s,
        r#"<circle cx="{}" cy="{ly}" r="3.2" fill="white" stroke="black"/><text x="{}" y="{}">dominated</text>"#,
        lx + 12.0,
        lx + 32.0,
        ly + 4.0
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f64, y: f64, front: bool) -> PlotPoint {
        PlotPoint {
            x,
            y,
            name: "a<b&c".into(),
            front,
            tag: Some("fast".into()),
        }
    }

    #[test]
    fn axes_cover_the_data_in_whole_decades() {
        let a = LogAxis::covering([0.003, 0.5].into_iter(), 0.0, 100.0);
        assert_eq!((a.lo, a.hi), (-3, 0));
        let b = LogAxis::covering([10.0, 10.0].into_iter(), 0.0, 100.0);
        assert_eq!((b.lo, b.hi), (1, 2));
        assert!((a.pixel(0.001) - 0.0).abs() < 1e-9 && (a.pixel(1.0) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn labels_and_escaping() {
        assert_eq!(decade_label(0), "1");
        assert_eq!(decade_label(3), "1000");
        assert_eq!(decade_label(-2), "0.01");
        assert_eq!(decade_label(-6), "1e-6");
        assert_eq!(xml_escape("a<b&\"c\">"), "a&lt;b&amp;&quot;c&quot;&gt;");
    }

    #[test]
    fn svg_has_one_circle_per_drawable_point_and_escapes_names() {
        let plot = Plot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    label: "clean".into(),
                    points: vec![point(1.0, 0.1, true), point(2.0, 0.2, false)],
                },
                Series {
                    label: "noisy".into(),
                    points: vec![point(3.0, 0.0, false), point(5.0, 0.05, true)],
                },
            ],
        };
        let svg = render_svg(&plot);
        assert_eq!(drawable_points(&plot), 3);
        assert_eq!(svg.matches(r#"<circle class="pt"#).count(), 3);
        assert_eq!(svg.matches(r#"<circle class="pt front""#).count(), 2);
        assert_eq!(svg.matches("front-line").count(), 2);
        assert!(svg.contains("a&lt;b&amp;c") && !svg.contains("a<b&c"));
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }
}
