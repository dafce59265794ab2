//! Curvature settings as a caller states them (a preset plus the aspects fixed by hand) ->
//! the [`Options`] they stand for. The one place this resolution lives: the CLI's flags, a
//! library job and a Python call all go through [`resolve`].

use super::{Method, Neighborhood, Normalize, Options, Preset};
use crate::gltf::pack::Pack;
use crate::{bail_usage, ErrorKind, Result};

/// The curvature aspects a caller fixes on top of a [`Preset`]; `None` keeps the preset's
/// value (with `auto`: lets auto choose it). Each field is one CLI flag.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CurvatureFlags {
    /// `--method`: the estimator.
    pub method: Option<Method>,
    /// `--rings`, `--radius` or `--radius-edges`: the fit's neighbourhood.
    pub neighborhood: Option<Neighborhood>,
    /// `--degree`: the fit's polynomial degree, 2, 3 or 4.
    pub degree: Option<u8>,
    /// `--smooth`: iterations of field smoothing.
    pub smooth: Option<u32>,
    /// `--normalize`: how values are scaled (default: the preset's, or `bbox` for a
    /// scale-free pack).
    pub normalize: Option<Normalize>,
    /// `--principal`: also bake k1, k2.
    pub principal: bool,
}

impl CurvatureFlags {
    /// The flag that fixes the neighbourhood, as the CLI spells it (for messages).
    pub fn neighborhood_flag(&self) -> Option<&'static str> {
        self.neighborhood.map(|n| match n {
            Neighborhood::Rings(_) => "--rings",
            Neighborhood::Radius(_) => "--radius",
            Neighborhood::RadiusEdges(_) => "--radius-edges",
            Neighborhood::RadiusDiagonal(_) => "--radius-diagonal",
        })
    }
}

/// The options `preset` plus `flags` stand for, for a bake written with `pack`: the preset
/// first, then each given flag (with `auto`, a flag fixes its aspect and auto chooses the
/// rest), then the scale-free packs' default normalisation (`bbox`) when none was given.
///
/// Errors ([`ErrorKind::Usage`]) name the flag and the value: a degree outside 2..=4, or
/// options [`Options::validate`] refuses.
pub fn resolve(preset: Preset, flags: &CurvatureFlags, pack: &Pack) -> Result<Options> {
    let mut o = preset.options();
    if let Some(m) = flags.method {
        o.method = m;
    }
    if let Some(d) = flags.degree {
        if !(2..=4).contains(&d) {
            bail_usage!("--degree must be 2 (quadric), 3 (cubic jet) or 4 (quartic jet), got {d}");
        }
    }
    let hood = flags.neighborhood;
    match o.auto.as_mut() {
        Some(auto) => {
            auto.neighborhood = hood.or(auto.neighborhood);
            auto.degree = flags.degree.or(auto.degree);
            auto.smoothing = flags.smooth.or(auto.smoothing);
        }
        None => {
            o.neighborhood = hood.unwrap_or(o.neighborhood);
            o.degree = flags.degree.unwrap_or(o.degree);
            o.smoothing.iterations = flags.smooth.unwrap_or(o.smoothing.iterations);
        }
    }
    // Auto's overridden aspects are also the options' own fields, so the record shows them.
    if let Some(auto) = o.auto {
        o.neighborhood = auto.neighborhood.unwrap_or(o.neighborhood);
        o.degree = auto.degree.unwrap_or(o.degree);
        o.smoothing.iterations = auto.smoothing.unwrap_or(o.smoothing.iterations);
    }
    if let Some(n) = flags.normalize {
        o.normalize = n;
    }
    o.principal = flags.principal;
    if pack.scale_free() && flags.normalize.is_none() {
        o.normalize = Normalize::BBox; // the scale-free modes' default
    }
    o.validate().map_err(|e| e.into_kind(ErrorKind::Usage))?;
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_override_the_preset_and_auto_keeps_choosing_the_rest() {
        let flags = CurvatureFlags {
            neighborhood: Some(Neighborhood::Rings(3)),
            ..CurvatureFlags::default()
        };
        let o = resolve(Preset::Auto, &flags, &Pack::Custom).unwrap();
        let auto = o.auto.unwrap();
        assert_eq!(auto.neighborhood, Some(Neighborhood::Rings(3)));
        assert_eq!((auto.degree, auto.smoothing), (None, None));
        assert_eq!(o.neighborhood, Neighborhood::Rings(3));
        let o = resolve(Preset::Balanced, &flags, &Pack::Color1).unwrap();
        assert_eq!(o.neighborhood, Neighborhood::Rings(3));
        assert_eq!(o.smoothing.iterations, 15);
        assert_eq!(o.normalize, Normalize::BBox);
        let none = CurvatureFlags {
            normalize: Some(Normalize::None),
            ..flags
        };
        let o = resolve(Preset::Fast, &none, &Pack::Portable).unwrap();
        assert_eq!(o.normalize, Normalize::None);
    }

    #[test]
    fn bad_values_are_usage_errors_naming_the_flag() {
        let flags = CurvatureFlags {
            degree: Some(5),
            ..CurvatureFlags::default()
        };
        let e = resolve(Preset::Fast, &flags, &Pack::Custom).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Usage);
        assert!(e.to_string().starts_with("--degree") && e.to_string().contains('5'));
        let flags = CurvatureFlags {
            neighborhood: Some(Neighborhood::Rings(0)),
            ..CurvatureFlags::default()
        };
        let e = resolve(Preset::Fast, &flags, &Pack::Custom).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Usage);
    }
}
