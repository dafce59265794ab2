//! Curvature settings as a caller states them (a preset plus the aspects fixed by hand) ->
//! the [`Options`] they stand for. The one place this resolution lives: the CLI's flags, a
//! library job and a Python call all go through [`resolve`].

use super::{
    Degree, Estimator, Method, Neighborhood, Normalize, Options, Preset, ScaleLength, ScaleOptions,
};
use crate::gltf::pack::Pack;
use crate::{bail_usage, ErrorKind, Result};

/// The curvature aspects a caller fixes on top of a [`Preset`]; `None` keeps the preset's
/// value (with `auto`: lets auto choose it). Each field is one CLI flag.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CurvatureFlags {
    /// `--method`: the estimator.
    pub method: Option<Estimator>,
    /// `--scale`: the scale method at this length (excludes `method`, `neighborhood` and
    /// `smooth`; `degree` applies).
    pub scale: Option<ScaleLength>,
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
/// Errors ([`ErrorKind::Usage`]) name the flag and the value: a degree outside 2..=4,
/// `scale` with `method`, a neighbourhood or `smooth`, or options [`Options::validate`] refuses.
pub fn resolve(preset: Preset, flags: &CurvatureFlags, pack: &Pack) -> Result<Options> {
    let mut o = preset.options();
    if let Some(e) = flags.method {
        o.method = o.method.with_estimator(e);
    }
    let degree = match flags.degree.map(Degree::try_from) {
        None => None,
        Some(Ok(d)) => Some(d),
        Some(Err(_)) => bail_usage!(
            "--degree must be 2 (quadric), 3 (cubic jet) or 4 (quartic jet), got {}",
            flags.degree.unwrap_or_default()
        ),
    };
    if let Some(length) = flags.scale {
        let other = [
            ("--method", flags.method.is_some()),
            (
                flags.neighborhood_flag().unwrap_or(""),
                flags.neighborhood.is_some(),
            ),
            ("--smooth", flags.smooth.is_some()),
        ];
        if let Some((flag, _)) = other.iter().find(|(_, on)| *on) {
            bail_usage!("--scale conflicts with {flag}: the scale sets the estimator, its ball and its weights");
        }
        o.method = Method::Scale(ScaleOptions {
            length,
            degree: degree.unwrap_or_default(),
        });
    }
    o.method = o
        .method
        .with_fixed(flags.neighborhood, degree, flags.smooth);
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
    use crate::curvature::Method;

    #[test]
    fn flags_override_the_preset_and_auto_keeps_choosing_the_rest() {
        let three = Neighborhood::rings(3).unwrap();
        let flags = CurvatureFlags {
            neighborhood: Some(three),
            ..CurvatureFlags::default()
        };
        let o = resolve(Preset::Auto, &flags, &Pack::Custom).unwrap();
        let Method::Auto(auto) = o.method else {
            panic!("auto stays auto: {o:?}")
        };
        assert_eq!(auto.neighborhood, Some(three));
        assert_eq!((auto.degree, auto.smoothing), (None, None));
        assert_eq!(o.method.summary().fit.neighborhood, three);
        let o = resolve(Preset::Balanced, &flags, &Pack::Color1).unwrap();
        let m = o.method.summary();
        assert_eq!((m.fit.neighborhood, m.smoothing.iterations), (three, 15));
        assert_eq!(o.normalize, Normalize::BBox);
        // `--method cotan` keeps the preset's fit for the fallback vertices, and the flags.
        let cotan = CurvatureFlags {
            method: Some(Estimator::Cotan),
            degree: Some(3),
            ..flags
        };
        let o = resolve(Preset::Auto, &cotan, &Pack::Custom).unwrap();
        let Method::Cotan(c) = o.method else {
            panic!("cotan: {o:?}")
        };
        assert_eq!(
            (c.fallback.neighborhood, c.fallback.degree),
            (three, Degree::Three)
        );
        let quadric = CurvatureFlags {
            method: Some(Estimator::Quadric),
            ..CurvatureFlags::default()
        };
        let o = resolve(Preset::Auto, &quadric, &Pack::Custom).unwrap();
        assert!(
            matches!(o.method, Method::Auto(_)),
            "quadric under auto stays auto"
        );
        let none = CurvatureFlags {
            normalize: Some(Normalize::None),
            ..flags
        };
        let o = resolve(Preset::Fast, &none, &Pack::Portable).unwrap();
        assert_eq!(o.normalize, Normalize::None);
    }

    #[test]
    fn scale_sets_the_method_takes_the_degree_and_refuses_the_other_fit_flags() {
        let flags = CurvatureFlags {
            scale: Some(ScaleLength::Diagonal(0.02)),
            degree: Some(4),
            ..CurvatureFlags::default()
        };
        let o = resolve(Preset::Balanced, &flags, &Pack::Custom).unwrap();
        let Method::Scale(s) = o.method else {
            panic!("scale: {o:?}")
        };
        assert_eq!(
            (s.length, s.degree),
            (ScaleLength::Diagonal(0.02), Degree::Four)
        );
        let m = o.method.summary();
        assert_eq!(m.estimator, Estimator::Scale);
        assert_eq!(
            m.smoothing.iterations, 0,
            "the preset's smoothing does not apply"
        );
        assert_eq!(m.fit.neighborhood, Neighborhood::RadiusDiagonal(0.02));
        for (bad, flag) in [
            (
                CurvatureFlags {
                    method: Some(Estimator::Cotan),
                    ..flags
                },
                "--method",
            ),
            (
                CurvatureFlags {
                    neighborhood: Neighborhood::rings(3),
                    ..flags
                },
                "--rings",
            ),
            (
                CurvatureFlags {
                    smooth: Some(2),
                    ..flags
                },
                "--smooth",
            ),
        ] {
            let e = resolve(Preset::Auto, &bad, &Pack::Custom).unwrap_err();
            assert_eq!(e.kind(), ErrorKind::Usage);
            assert!(
                e.to_string().contains("--scale") && e.to_string().contains(flag),
                "{e}"
            );
        }
        let tiny = CurvatureFlags {
            scale: Some(ScaleLength::Units(f64::NAN)),
            ..CurvatureFlags::default()
        };
        assert!(resolve(Preset::Auto, &tiny, &Pack::Custom).is_err());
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
            neighborhood: Some(Neighborhood::Radius(-1.0)),
            ..CurvatureFlags::default()
        };
        let e = resolve(Preset::Fast, &flags, &Pack::Custom).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::Usage);
        assert!(
            Neighborhood::rings(0).is_none(),
            "a 0-ring cannot be stated"
        );
    }
}
