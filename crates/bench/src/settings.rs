//! The estimator settings the benchmark sweeps, built from the curvature core's options.

use curvbake::curvature::{
    CotanOptions, Degree, Estimator, Method, Neighborhood, Normalize, Options, Preset, QuadricFit,
    QuadricOptions, Smoothing,
};

/// One named combination of estimator options.
#[derive(Debug, Clone)]
pub struct Setting {
    /// Stable identifier used in CSV/JSON and in exported file names (`[a-z0-9-]`).
    pub id: String,
    pub options: Options,
}

/// Which part of the grid to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// Everything: presets, quadric grid, cotan, smoothing variants.
    Full,
    /// Presets, quadric degree-2 2-ring, cotan, and both with 20 smoothing steps: for very
    /// large meshes.
    Large,
    /// A handful, for tests and CI.
    Quick,
}

/// The metric-ball radii swept, as multiples of the mean edge length.
pub const RADII_EDGES: [f64; 3] = [1.5, 2.5, 3.5];
/// Smoothing iteration counts swept on top of quadric 2-ring and cotan.
pub const SMOOTHING_ITERATIONS: [u32; 4] = [2, 5, 10, 20];
/// Step size of the smoothing variants (the core's documented default range is (0, 1]).
pub const SMOOTHING_STEP: f64 = 0.5;

/// The settings of `scope`, in a fixed order (presets first).
///
/// Every setting writes raw values (`Normalize::None`) so errors compare with the analytic H.
pub fn settings(scope: Scope) -> Vec<Setting> {
    let mut out: Vec<Setting> = Preset::ALL
        .into_iter()
        .map(|p| {
            let name = p.name();
            Setting {
                id: format!("preset-{name}"),
                options: raw(Options::from_preset(p)),
            }
        })
        .collect();
    let two_ring = quadric(Degree::Two, rings(2), false);
    let cotan = Options {
        method: Method::Cotan(CotanOptions {
            fallback: QuadricFit::FAST,
            smoothing: Smoothing::OFF,
        }),
        ..two_ring
    };
    out.push(setting(two_ring));
    out.push(setting(cotan));
    match scope {
        // The settings on the noisy-mesh Pareto front at 10k and 100k: cheap, so kept at 1M.
        Scope::Large => {
            out.push(setting(smoothed(two_ring, 20, false)));
            out.push(setting(smoothed(cotan, 20, false)));
        }
        Scope::Quick => {
            out.push(setting(quadric(Degree::Three, rings(3), true)));
            out.push(setting(smoothed(two_ring, 5, false)));
        }
        Scope::Full => {
            for degree in [Degree::Two, Degree::Three] {
                let mut hoods: Vec<Neighborhood> = (1..=4).map(rings).collect();
                hoods.extend(RADII_EDGES.iter().map(|&r| Neighborhood::RadiusEdges(r)));
                for hood in hoods {
                    for gaussian in [false, true] {
                        let o = quadric(degree, hood, gaussian);
                        if o != two_ring {
                            out.push(setting(o));
                        }
                    }
                }
            }
            for base in [two_ring, cotan] {
                for n in SMOOTHING_ITERATIONS {
                    out.push(setting(smoothed(base, n, false)));
                }
                out.push(setting(smoothed(base, 5, true)));
            }
            out.extend(oracle_extension().into_iter().map(setting));
        }
    }
    out
}

/// The part of the grid added for the auto preset's oracle: quartic jets on rings and balls,
/// and 5-40 smoothing steps on larger rings and balls (degree 2, and degree 4 on a ball), so
/// the best setting of the grid is a fair reference on noisy, irregular and anisotropic
/// meshes.
fn oracle_extension() -> Vec<Options> {
    let mut out = Vec::new();
    let hoods4 = [
        rings(2),
        rings(3),
        Neighborhood::RadiusEdges(2.5),
        Neighborhood::RadiusEdges(3.5),
        Neighborhood::RadiusEdges(5.0),
    ];
    out.extend(hoods4.iter().map(|&h| quadric(Degree::Four, h, false)));
    let bases = [
        quadric(Degree::Two, rings(3), false),
        quadric(Degree::Two, rings(4), false),
        quadric(Degree::Two, Neighborhood::RadiusEdges(3.5), false),
        quadric(Degree::Two, Neighborhood::RadiusEdges(5.0), false),
        quadric(Degree::Four, Neighborhood::RadiusEdges(3.5), false),
    ];
    for b in bases {
        for n in [5, 10, 20, 40] {
            out.push(smoothed(b, n, false));
        }
    }
    out.push(smoothed(quadric(Degree::Two, rings(2), false), 40, false));
    out
}

/// A plain height-function fit through the vertex (no constant term, no refit, smoothing,
/// clamping or normalisation): with degree 2 on the 2-ring, the seed's, libigl's and MeshLab's
/// estimator.
pub fn quadric(degree: Degree, neighborhood: Neighborhood, gaussian_weights: bool) -> Options {
    raw(Options {
        method: Method::Quadric(QuadricOptions {
            fit: QuadricFit {
                degree,
                neighborhood,
                gaussian_weights,
                ..QuadricFit::FAST
            },
            smoothing: Smoothing {
                step: SMOOTHING_STEP,
                ..Smoothing::OFF
            },
        }),
        clamp_percentile: None,
        ..Options::from_preset(Preset::Fast)
    })
}

/// The `k`-ring (`k >= 1`).
fn rings(k: u32) -> Neighborhood {
    Neighborhood::rings(k).expect("the swept rings are >= 1")
}

fn smoothed(base: Options, iterations: u32, robust: bool) -> Options {
    let smoothing = Smoothing {
        iterations,
        step: SMOOTHING_STEP,
        robust,
    };
    let method = match base.method {
        Method::Quadric(q) => Method::Quadric(QuadricOptions { smoothing, ..q }),
        Method::Cotan(c) => Method::Cotan(CotanOptions { smoothing, ..c }),
        other @ (Method::Auto(_) | Method::Scale(_)) => other, // auto chooses; scale has none
    };
    Options { method, ..base }
}

fn raw(o: Options) -> Options {
    Options {
        normalize: Normalize::None,
        principal: false,
        ..o
    }
}

fn setting(options: Options) -> Setting {
    Setting {
        id: options_id(&options),
        options,
    }
}

/// A stable identifier describing `o`, e.g. `quadric-d2-rings2-gauss-smooth5`.
pub fn options_id(o: &Options) -> String {
    let m = o.method.summary();
    let quadric = m.estimator == Estimator::Quadric;
    let mut id = if m.estimator != Estimator::Cotan {
        format!("{}-d{}-{}", m.estimator, m.fit.degree, m.fit.neighborhood)
    } else {
        m.estimator.to_string()
    };
    if quadric && m.fit.gaussian_weights {
        id.push_str("-gauss");
    }
    if quadric && m.fit.offset {
        id.push_str("-offset");
    }
    if quadric && m.fit.refit {
        id.push_str("-refit");
    }
    if m.smoothing.iterations > 0 {
        let kind = if m.smoothing.robust {
            "robust"
        } else {
            "smooth"
        };
        id.push_str(&format!("-{kind}{}", m.smoothing.iterations));
    }
    if let Some(p) = o.clamp_percentile {
        id.push_str(&format!("-clamp{}", format_number(p)));
    }
    id
}

/// Shortest decimal text of `x` without a trailing `.0`.
fn format_number(x: f64) -> String {
    let s = format!("{x}");
    s.strip_suffix(".0").unwrap_or(&s).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_unique_and_file_safe_in_every_scope() {
        for scope in [Scope::Full, Scope::Large, Scope::Quick] {
            let s = settings(scope);
            let mut ids: Vec<&str> = s.iter().map(|s| s.id.as_str()).collect();
            assert!(ids.iter().all(|id| id
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '.')));
            ids.sort();
            let n = ids.len();
            ids.dedup();
            assert_eq!(ids.len(), n, "{scope:?} has duplicate ids");
            assert!(s.iter().all(|s| s.options.normalize == Normalize::None));
        }
    }

    #[test]
    fn full_grid_covers_every_axis() {
        let s = settings(Scope::Full);
        // 4 presets + 2-ring + cotan + (2 degrees x 7 neighbourhoods x 2 weightings - 1) + 10
        // smoothed + the oracle extension (5 quartics, 5 bases x 4 smoothing, 2-ring x 40).
        assert_eq!(s.len(), 4 + 2 + 27 + 10 + 26);
        let has = |id: &str| s.iter().any(|s| s.id == id);
        assert!(
            has("quadric-d4-edges5") && has("quadric-d2-rings4-smooth40") && has("preset-auto")
        );
        assert!(has("quadric-d2-rings2") && has("quadric-d3-rings4-gauss"));
        assert!(
            has("quadric-d2-edges2.5") && has("cotan-smooth20") && has("quadric-d2-rings2-robust5")
        );
        let large = settings(Scope::Large);
        assert_eq!(large.len(), 8);
        assert!(large
            .iter()
            .all(|l| s.iter().any(|f| f.id == l.id && f.options == l.options)));
    }
}
