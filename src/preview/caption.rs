//! The preview's caption: what a reader needs to tell what the figure shows — the mesh and
//! views, the rig and how its reference was traced, each material's effects with their
//! parameters, and the RMS of both model images against the reference. One paragraph per
//! line of meaning; [`super::figure::compose`] wraps them to the figure's width.

use super::figure::{ratio_text, Shot};
use super::render::{self, MaterialShading};
use super::PreviewOptions;

/// Everything the caption states.
pub struct Caption<'a> {
    /// Index in `meshes`.
    pub mesh: usize,
    /// The mesh's name, if it has one.
    pub mesh_name: Option<&'a str>,
    /// The preview's settings (views, light, rig, rays).
    pub options: &'a PreviewOptions,
    /// Where the effects came from (`from the file`, `calibrated now`, ...).
    pub source: &'a str,
    /// How each material is shaded.
    pub materials: &'a [MaterialShading],
    /// Each material's label (`material 0 'body'`), as `materials`.
    pub names: &'a [String],
    /// Each material's calibrated curvature radius (fraction of the diagonal); `None`: the
    /// default bake's curvature.
    pub radii: &'a [Option<f64>],
    /// The views drawn.
    pub shots: &'a [Shot],
}

/// `x` to three significant digits (no exponent), a true minus sign.
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let d = (2.0 - x.abs().log10().floor()).clamp(0.0, 12.0) as usize;
    let s = format!("{x:.d$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    s.replacen('-', "\u{2212}", 1)
}

/// One material's effects and parameters: `diffuse gain α 0.0176, μ −22.4, σ 415; ...`.
fn effects_text(m: &MaterialShading) -> String {
    let mut parts = Vec::new();
    if let Some(g) = m.effects.diffuse_gain {
        parts.push(format!(
            "diffuse gain α {}, μ {}, σ {}",
            number(g.alpha),
            number(g.mu),
            number(g.sigma)
        ));
    }
    if let Some(a) = m.effects.ambient_attenuation {
        parts.push(format!(
            "ambient attenuation λ {}, γ {}, k {}",
            number(a.lambda),
            number(a.gamma),
            number(m.k)
        ));
    }
    if parts.is_empty() {
        "no effect (curvature lighting = standard)".into()
    } else {
        parts.join("; ")
    }
}

/// The caption's paragraphs.
pub fn lines(c: &Caption) -> Vec<String> {
    let o = c.options;
    let mesh = match c.mesh_name {
        Some(n) => format!("mesh {} '{n}'", c.mesh),
        None => format!("mesh {}", c.mesh),
    };
    let views = match o.views {
        1 => format!("view azimuth {}°, elevation {}°", o.azimuth, o.elevation),
        n => format!(
            "{n} views from azimuth {}° every {}°, elevation {}°",
            o.azimuth,
            number(360.0 / n as f64),
            o.elevation
        ),
    };
    let light = match o.light {
        Some(l) => format!("key light towards ({}, {}, {})", l[0], l[1], l[2]),
        None => "key light at the upper left of each view".into(),
    };
    let spec = o.rig.spec();
    // A rig without directional lights has no key to place.
    let head = if o.rig.has_lights() {
        format!("{mesh} · {views} · {light}")
    } else {
        format!("{mesh} · {views}")
    };
    let mut out = vec![
        head,
        format!(
            "rig {}: {} · reference ray-traced, {} rays per vertex, AO distance {} × diagonal, albedo {}",
            spec.name,
            spec.summary,
            o.rays.rays,
            number(o.rays.ao_distance),
            number(o.rays.albedo)
        ),
    ];
    for (i, m) in c.materials.iter().enumerate() {
        let curvature = match c.radii.get(i).copied().flatten() {
            Some(r) => format!("C at radius {} × diagonal", number(r)),
            None => "C of the default bake".into(),
        };
        out.push(format!(
            "effects {}, {}: {} · {curvature}",
            c.source,
            c.names.get(i).map_or("?", String::as_str),
            effects_text(m)
        ));
    }
    let lit: usize = c.shots.iter().map(|s| s.view.lit_pixels).sum();
    let (rs, rm) = render::rms(
        lit,
        c.shots.iter().map(|s| s.view.se_standard).sum(),
        c.shots.iter().map(|s| s.view.se_modulated).sum(),
    );
    out.push(format!(
        "RMS against the reference over {lit} lit pixels (display values 0–1): standard {rs:.4}, curvature lighting {rm:.4} ({})",
        ratio_text(rs, rm)
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_keep_three_significant_digits() {
        assert_eq!(number(0.017_64), "0.0176");
        assert_eq!(number(-22.3797), "\u{2212}22.4");
        assert_eq!(number(415.2174), "415");
        assert_eq!(number(0.8), "0.8");
        assert_eq!(number(105_945.9), "105946");
        assert_eq!(number(0.0), "0");
    }
}
