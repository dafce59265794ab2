//! The preview reads on its own: every panel titled, the false-colour panels over colour
//! bars whose values are the ranges the colours encode, a caption stating the rig, the
//! effects with their parameters and the RMS figures, a default size that fits a laptop
//! screen, and `views` views giving as many times the view panels, each the single-view
//! figure of its azimuth.

mod common;

use common::*;
use curvbake::lighting::rig::Rig;
use curvbake::lighting::RayOptions;
use curvbake::preview::figure::{colour, title, value_text};
use curvbake::preview::image::{diverging, false_colour, Image};
use curvbake::preview::render::{Factor, Panel, BACKGROUND, ERROR_RANGE, PANELS};
use curvbake::preview::text::{self, Label, Role};
use curvbake::preview::{self, caption, EffectsSource, Figure, PreviewOptions};
use serde_json::json;

fn options(effects: EffectsSource, size: usize, rig: Rig, views: usize) -> PreviewOptions {
    PreviewOptions {
        mesh: 0,
        size,
        azimuth: -60.0,
        elevation: 20.0,
        light: None,
        effects,
        rays: RayOptions {
            rays: 16,
            ..RayOptions::default()
        },
        weld_tolerance: 0.0,
        rig,
        views,
    }
}

fn spot_figure(o: &PreviewOptions) -> Figure {
    let mut doc =
        curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    preview::preview(&mut doc, o).unwrap().0
}

/// Both effects with parameters whose values the caption and bars must show.
fn profile() -> EffectsSource {
    EffectsSource::Profile(json!({
        "diffuse_gain": {"alpha": 0.3, "mu": -5.0, "sigma": 40.0},
        "ambient_attenuation": {"lambda": 0.05, "gamma": 0.5}
    }))
}

/// The pixels of `label` in `fig` are its glyphs drawn alone at the same place, in the
/// figure's colour for its role, over the background: compares every pixel the lone
/// rendering inks, and returns how many it inks.
fn drawn(fig: &Figure, label: &Label) -> usize {
    let mut alone = Image::new(fig.image.width, fig.image.height, BACKGROUND);
    text::draw(&mut alone, label, colour(label.role));
    let mut inked = 0;
    for (i, px) in alone.rgb.chunks(3).enumerate() {
        if px != BACKGROUND {
            inked += 1;
            assert_eq!(
                px,
                &fig.image.rgb[i * 3..i * 3 + 3],
                "{:?} at pixel {i}",
                label.text
            );
        }
    }
    inked
}

fn labels(fig: &Figure, role: Role) -> Vec<&Label> {
    fig.labels.iter().filter(|l| l.role == role).collect()
}

#[test]
fn every_panel_is_titled_in_its_title_band_and_every_bar_states_the_range_it_encodes() {
    let fig = spot_figure(&options(profile(), 160, Rig::SunSky, 1));
    assert_eq!(fig.panels.len(), PANELS.len());
    assert_eq!(fig.scales.factor, Factor::Gain);
    for (i, p) in fig.panels.iter().enumerate() {
        assert_eq!(p.panel, PANELS[i]);
        let t = labels(&fig, Role::Title(i));
        assert_eq!(t.len(), 1, "{:?}", p.panel);
        assert_eq!(t[0].text, title(p.panel, Factor::Gain));
        // Inside the title band, above the panel's pixels.
        let (l, w, h) = (
            t[0],
            text::width(&t[0].text, t[0].px),
            text::line_height(t[0].px),
        );
        assert!(l.x >= p.x && l.x + w <= p.x + p.size, "{:?}", p.panel);
        assert!(l.y + p.title_band >= p.y && l.y + h <= p.y, "{:?}", p.panel);
        assert!(drawn(&fig, l) > 30, "{:?}", p.panel);
    }
    let titles: Vec<&str> = fig.panels.iter().map(|p| p.title.as_str()).collect();
    for t in [
        "curvature C",
        "standard",
        "curvature lighting",
        "reference (ray-traced)",
        "diffuse gain G_D",
        "error: standard",
        "error: curvature lighting",
    ] {
        assert!(titles.contains(&t), "{t}: {titles:?}");
    }
    // Colour bars: both end values, drawn, under the panel.
    let bars = [
        (
            Panel::Curvature,
            -fig.scales.curvature,
            fig.scales.curvature,
        ),
        (Panel::Factor, 1.0, 1.3),
        (Panel::ErrorStandard, 0.0, ERROR_RANGE),
        (Panel::ErrorModulated, 0.0, ERROR_RANGE),
        (Panel::Difference, -ERROR_RANGE, ERROR_RANGE),
    ];
    assert_eq!(fig.scales.factor_range, (1.0, 1.3));
    for (panel, lo, hi) in bars {
        let i = PANELS.iter().position(|&p| p == panel).unwrap();
        let p = &fig.panels[i];
        let b = labels(&fig, Role::Bar(i));
        for v in [lo, hi] {
            let want = value_text(v, hi - lo);
            let l = b.iter().find(|l| l.text == want);
            let l = l.unwrap_or_else(|| panic!("{panel:?}: no {want} in {b:?}"));
            assert!(l.y > p.y + p.size && drawn(&fig, l) > 5, "{panel:?} {want}");
        }
    }
    // The values are the colours' range: each error map is |image - reference| / 0.25 in
    // false colour, pixel by pixel; the curvature bar's ends are the map's ends, and at most
    // 5 % of the mesh pixels (plus rounding) saturate it.
    let (std, modu, refr) = (fig.panel_image(1), fig.panel_image(2), fig.panel_image(3));
    let (err_s, err_m, c) = (fig.panel_image(5), fig.panel_image(6), fig.panel_image(0));
    let (mut mesh, mut saturated) = (0, 0);
    for k in 0..std.rgb.len() / 3 {
        let px = |im: &Image| [im.rgb[3 * k], im.rgb[3 * k + 1], im.rgb[3 * k + 2]];
        if px(&std) == BACKGROUND {
            continue;
        }
        mesh += 1;
        let d = |a: [u8; 3], b: [u8; 3]| {
            (0..3)
                .map(|j| (a[j] as f64 - b[j] as f64).abs())
                .sum::<f64>()
                / (3.0 * 255.0)
        };
        assert_eq!(
            px(&err_s),
            false_colour(d(px(&std), px(&refr)) / ERROR_RANGE)
        );
        assert_eq!(
            px(&err_m),
            false_colour(d(px(&modu), px(&refr)) / ERROR_RANGE)
        );
        if px(&c) == diverging(1.0) || px(&c) == diverging(-1.0) {
            saturated += 1;
        }
    }
    assert!(
        mesh > 2000 && saturated * 100 <= 6 * mesh,
        "{saturated} of {mesh}"
    );
}

#[test]
fn the_caption_states_rig_effects_parameters_and_rms_and_reads_at_the_default_size() {
    let o = options(profile(), preview::DEFAULT_SIZE, Rig::Overcast, 1);
    let fig = spot_figure(&o);
    let caption: Vec<&Label> = labels(&fig, Role::Caption);
    let all: String = caption
        .iter()
        .map(|l| l.text.as_str())
        .collect::<Vec<_>>()
        .join(" ");
    for want in [
        "rig overcast:".to_string(),
        "effects from --profile".into(),
        format!("α {}", caption::number(0.3)),
        format!("σ {}", caption::number(40.0)),
        format!("λ {}", caption::number(0.05)),
        format!("standard {:.4}", fig.rms_standard),
        format!("curvature lighting {:.4}", fig.rms_modulated),
        format!("{} lit pixels", fig.lit_pixels),
    ] {
        assert!(all.contains(&want), "{want}: {all}");
    }
    // Glyph layout: the rig's name sits where the line's layout puts it, and its pixels are
    // the name's glyphs (drawn alone at that offset).
    let line = caption
        .iter()
        .find(|l| l.text.contains("rig overcast"))
        .unwrap();
    let prefix = &line.text[..line.text.find("overcast").unwrap()];
    let name = Label {
        text: "overcast".into(),
        x: line.x + text::width(prefix, line.px),
        ..(*line).clone()
    };
    assert!(drawn(&fig, &name) > 40);
    assert!(drawn(&fig, line) > 200);
    // Under the reference: the rig's name.
    let note = labels(&fig, Role::Note(3));
    assert_eq!(note[0].text, "rig overcast");
    // Laptop screen: the whole figure within 1280 x 800, titles of at least 14 pixels, the
    // caption and values at least 12.
    assert!(
        fig.image.width <= 1280 && fig.image.height <= 800,
        "{}x{}",
        fig.image.width,
        fig.image.height
    );
    assert!(fig.labels.iter().all(|l| match l.role {
        Role::Title(_) => l.px >= 14.0,
        Role::Caption => l.px >= 12.0,
        _ => l.px >= 10.0,
    }));
    // Overcast has no directional light and only the ambient attenuation's factor to show.
    let mut only_ambient = o.clone();
    only_ambient.size = 64;
    only_ambient.effects =
        EffectsSource::Profile(json!({"ambient_attenuation": {"lambda": 0.05, "gamma": 0.5}}));
    let f = spot_figure(&only_ambient);
    assert_eq!(f.scales.factor, Factor::Ambient);
    assert_eq!(f.panels[4].title, "ambient factor k·A_A");
    let (lo, hi) = f.scales.factor_range;
    assert!(lo < 1.0 && hi == 1.0, "{lo} {hi}");
}

#[test]
fn views_give_as_many_times_the_view_panels_each_the_figure_of_its_azimuth() {
    let one = |az: f64| {
        let mut o = options(profile(), 64, Rig::Studio, 1);
        o.azimuth = az;
        spot_figure(&o)
    };
    let four = spot_figure(&options(profile(), 64, Rig::Studio, 4));
    assert_eq!(four.panels.len(), 4 * PANELS.len());
    let mut lit = 0;
    for v in 0..4 {
        let single = one(-60.0 + 90.0 * v as f64);
        lit += single.lit_pixels;
        // The view's heading, and its shaded panels and error maps equal the single view's
        // (the curvature and factor bars are common to the figure's views).
        let h = labels(&four, Role::View(v));
        assert!(h.len() == 1 && drawn(&four, h[0]) > 30);
        for (k, &panel) in PANELS.iter().enumerate() {
            let i = v * PANELS.len() + k;
            assert_eq!(four.panels[i].view, v);
            assert_eq!(four.panels[i].panel, panel);
            if !matches!(panel, Panel::Curvature | Panel::Factor) {
                assert_eq!(
                    four.panel_image(i),
                    single.panel_image(k),
                    "view {v} {panel:?}"
                );
            }
        }
    }
    assert_eq!(four.lit_pixels, lit);
    // Panels never overlap one another.
    for (i, a) in four.panels.iter().enumerate() {
        for b in &four.panels[i + 1..] {
            let apart = a.x + a.size <= b.x
                || b.x + b.size <= a.x
                || a.y + a.size + a.title_band <= b.y
                || b.y + b.size + b.title_band <= a.y;
            assert!(apart, "{a:?} {b:?}");
        }
    }
    let mut bad = options(profile(), 64, Rig::Studio, 0);
    let mut doc =
        curvbake::load::load_input(&root("fixtures/real-meshes/spot.obj"), false).unwrap();
    let e = preview::preview(&mut doc, &bad).unwrap_err().to_string();
    assert!(e.contains("--views must be in 1..=12"), "{e}");
    bad.views = 13;
    assert!(preview::preview(&mut doc, &bad).is_err());
}
