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

/// One bundled real mesh calibrated (`--effects auto`, default rays and radii) and previewed
/// (four views around it, 128 pixels per panel) under one rig.
struct RigRow {
    mesh: &'static str,
    vertices: usize,
    rig: Rig,
    /// The effects written, with their parameters, and the ambient scale `k`.
    effects: curvbake::shading::effects::Effects,
    ambient_scale: Option<f64>,
    /// The AO fit's weighted RMS and the best constant's (against the rig's ambient
    /// reference: AO, or sky visibility plus its bounce).
    ao_fit: (f64, f64),
    /// The shading check: image RMS of the standard model and of the effects written.
    check: (f64, f64),
    /// The preview: image RMS (display values, lit pixels) of the standard and the
    /// curvature-lit images against the rig's reference, and the lit pixels.
    image: (f64, f64),
    lit: usize,
}

/// The bundled real meshes of the rig table.
const RIG_MESHES: [&str; 5] = ["spot", "cow", "fandisk", "suzanne", "teapot"];

fn rig_row(mesh: &'static str, rig: Rig) -> RigRow {
    use curvbake::lighting::calibrate::{self, CalibrateOptions};
    let path = root(&format!("fixtures/real-meshes/{mesh}.obj"));
    let doc = curvbake::load::load_input(&path, false).unwrap();
    let co = CalibrateOptions {
        rig,
        ..CalibrateOptions::default()
    };
    let req = calibrate::requests(&doc.json, &[], calibrate::auto_effects(rig)).unwrap();
    let out = calibrate::calibrate(&doc, &req, &co).unwrap();
    assert_eq!(out.materials.len(), 1, "{mesh}: one material");
    let m = &out.materials[0];
    let a = m
        .ambient
        .expect("auto fits the ambient attenuation under every rig");
    let c = m.check.expect("auto is always checked");
    let mut d = doc.clone();
    let po = PreviewOptions {
        mesh: 0,
        size: 128,
        azimuth: 30.0,
        elevation: 20.0,
        light: None,
        effects: EffectsSource::Profile(calibrate::profile_json(&out, &doc.json)),
        rays: RayOptions::default(),
        weld_tolerance: 0.0,
        rig,
        views: 4,
    };
    let fig = preview::preview(&mut d, &po).unwrap().0;
    RigRow {
        mesh,
        vertices: m.vertices,
        rig,
        effects: m.effects,
        ambient_scale: m.ambient_scale,
        ao_fit: (a.rms, a.constant_rms),
        check: (c.standard, c.rms(m.effects.set())),
        image: (fig.rms_standard, fig.rms_modulated),
        lit: fig.lit_pixels,
    }
}

fn rig_rows() -> Vec<RigRow> {
    let mut rows = Vec::new();
    for mesh in RIG_MESHES {
        for rig in Rig::ALL {
            rows.push(rig_row(mesh, rig));
        }
    }
    rows
}

/// What the rig table's targets say of `rows`, one line per target: (target, measured,
/// met).
fn rig_targets(rows: &[RigRow]) -> Vec<(String, String, bool)> {
    use curvbake::shading::effects::Effect;
    let ratio = |x: (f64, f64)| x.1 / x.0;
    let fit = |r: &RigRow| r.ao_fit.0 / r.ao_fit.1;
    let overcast: Vec<&RigRow> = rows.iter().filter(|r| r.rig == Rig::Overcast).collect();
    let list = |f: &dyn Fn(&RigRow) -> String, of: &[&RigRow]| -> String {
        of.iter()
            .map(|r| format!("{} {}", r.mesh, f(r)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let due: Vec<&RigRow> = overcast
        .iter()
        .copied()
        .filter(|r| fit(r) <= 0.85)
        .collect();
    let strong: Vec<&RigRow> = overcast.iter().copied().filter(|r| fit(r) <= 0.8).collect();
    let all: Vec<&RigRow> = rows.iter().collect();
    vec![
        (
            "under `overcast`, ambient attenuation on wherever the AO fit is <= 0.85x".into(),
            format!(
                "fit <= 0.85x on {}; on: {}",
                list(&|r| format!("{:.2}x", fit(r)), &due),
                list(
                    &|r| (if r.effects.set().contains(Effect::AmbientAttenuation) {
                        "yes"
                    } else {
                        "no"
                    })
                    .into(),
                    &due
                )
            ),
            due.iter()
                .all(|r| r.effects.set().contains(Effect::AmbientAttenuation)),
        ),
        (
            "under `overcast`, the curvature-lit image closer to the reference on every mesh"
                .into(),
            list(&|r| format!("{:.2}x", ratio(r.image)), &overcast),
            overcast.iter().all(|r| r.image.1 < r.image.0),
        ),
        (
            "under `overcast`, <= 0.9x where the AO fit is <= 0.8x".into(),
            list(&|r| format!("{:.2}x", ratio(r.image)), &strong),
            strong.iter().all(|r| r.image.1 <= 0.9 * r.image.0),
        ),
        (
            "under every rig, the check never writes an effect that makes its image worse".into(),
            format!(
                "largest check ratio {:.3}x",
                all.iter().map(|r| ratio(r.check)).fold(0.0, f64::max)
            ),
            all.iter().all(|r| r.check.1 <= r.check.0),
        ),
    ]
}

/// Under `--rig overcast` the sky's light is the ambient term (sky times visibility, plus its
/// bounce): `--effects auto` turns the ambient attenuation on wherever the AO fit is good, and
/// the curvature-lit image is closer to the reference; under every rig the check never writes
/// an effect that makes its image worse. The numbers are bench/results/rigs.md's.
#[test]
fn under_overcast_the_ambient_attenuation_is_on_and_closer_and_no_rig_makes_an_image_worse() {
    let rows = rig_rows();
    for (target, measured, met) in rig_targets(&rows) {
        assert!(met, "{target}: {measured}");
    }
}

/// Writes bench/results/rigs.md (or prints it without `CURVBAKE_RIGS_MD`):
/// `CURVBAKE_RIGS_MD=bench/results/rigs.md cargo test --release --test preview -- --ignored rig_table`.
#[test]
#[ignore]
fn rig_table() {
    let t = std::time::Instant::now();
    let rows = rig_rows();
    let secs = t.elapsed().as_secs_f64();
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let date = std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%d %H:%M UTC"])
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    let mut md = String::new();
    md += "# Lighting rigs: what `--effects auto` turns on, and the images against each rig's reference\n\n";
    md += &format!(
        "- Machine: {cpu} ({cores} logical cores, {} {})\n",
        std::env::consts::OS,
        std::env::consts::ARCH
    );
    md += &format!("- Date: {date} (all rows in {secs:.0} s)\n");
    md += "- Command: `CURVBAKE_RIGS_MD=bench/results/rigs.md cargo test --release --test preview -- --ignored rig_table` (the test `under_overcast_the_ambient_attenuation_is_on_and_closer_and_no_rig_makes_an_image_worse` asserts the targets on the same rows)\n\n";
    md += "Per bundled real mesh (`fixtures/real-meshes`) and rig: `curvbake calibrate MESH --rig RIG` \
(`--effects auto`: both effects under a rig with a directional light, ambient attenuation alone \
under `overcast`; 128 rays per vertex, AO distance 0.05, albedo 0.8, radii 0.005-0.04 x diagonal, those the mesh resolves), \
then `curvbake preview MESH --profile PROFILE --rig RIG --views 4 --size 128 --view 30,20` \
(four views 90 degrees apart). AO fit: weighted RMS of `k * A_A(C)` against the rig's ambient \
reference (AO; under `overcast` sky visibility plus its one bounce) over the best constant's. \
Check: the shading check's image RMS (linear, the rig's lit pairs over the 32 light \
directions) of the standard model and of the effects written. Image: the preview's RMS over lit \
pixels of display values against the ray-traced reference of the rig, standard / curvature \
lighting.\n\n";
    md += "| mesh (welded vertices) | rig | turned on | AO fit / best constant | ratio | check RMS: standard / written | image RMS: standard / curvature lighting | ratio | lit pixels |\n";
    md += "| --- | --- | --- | --- | ---: | --- | --- | ---: | ---: |\n";
    for r in &rows {
        let mut on = Vec::new();
        if let Some(a) = r.effects.ambient_attenuation {
            on.push(format!(
                "A_A (λ {:.3}, γ {:.3}, k {:.3})",
                a.lambda,
                a.gamma,
                r.ambient_scale.unwrap_or(1.0)
            ));
        }
        if let Some(g) = r.effects.diffuse_gain {
            on.push(format!(
                "G_D (α {:.3}, μ {:.2}, σ {:.2})",
                g.alpha, g.mu, g.sigma
            ));
        }
        let on = if on.is_empty() {
            "none".to_string()
        } else {
            on.join(" + ")
        };
        md += &format!(
            "| {} ({}) | {} | {on} | {:.4} / {:.4} | {:.2}x | {:.4} / {:.4} | {:.4} / {:.4} | {:.2}x | {} |\n",
            r.mesh,
            r.vertices,
            r.rig,
            r.ao_fit.0,
            r.ao_fit.1,
            r.ao_fit.0 / r.ao_fit.1,
            r.check.0,
            r.check.1,
            r.image.0,
            r.image.1,
            r.image.1 / r.image.0,
            r.lit
        );
    }
    md += "\n## Targets\n\n| target | measured | verdict |\n| --- | --- | --- |\n";
    for (target, measured, met) in rig_targets(&rows) {
        md += &format!(
            "| {target} | {measured} | {} |\n",
            if met { "met" } else { "**missed**" }
        );
    }
    let worst = rows
        .iter()
        .max_by(|a, b| (a.image.1 / a.image.0).total_cmp(&(b.image.1 / b.image.0)))
        .expect("rows");
    md += &format!(
        "\nNot a target, measured: the preview's curvature-lit image against the standard's over \
all rows, at most {:.3}x ({} under `{}`). The preview counts a pixel as lit when some light \
reaches it and none that faces it is shadowed (the model images have no shadows; the check \
judges the model with the reference's shadowed direct light), so under `studio` a pixel in the \
key's shadow but lit by the fill is not counted.\n",
        worst.image.1 / worst.image.0,
        worst.mesh,
        worst.rig
    );
    match std::env::var_os("CURVBAKE_RIGS_MD") {
        Some(p) => std::fs::write(&p, &md).unwrap(),
        None => print!("{md}"),
    }
}
