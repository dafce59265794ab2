//! The shading check: does a fitted effect make the shaded image closer to the ray-traced
//! reference than the standard model? Calibration turns an effect on only when it does
//! ("simulate only the effects a scene calls for"), and says why in the record.
//!
//! The fits ([`super::fit`]) match each factor to its own reference: `k * A_A` to AO,
//! `G_D` to the inscattering gain. An image is their sum, and errors of the two terms can
//! cancel or add: the standard model is too bright in the ambient term (no occlusion) and
//! too dark in the diffuse term (no bounce), and on a bright diffuse surface the bounce
//! fills the very concavities that AO darkens, so an effect that fixes one term alone can
//! make the image worse. The check measures the image error directly, per vertex and image,
//! under the [`Rig`] asked for: its ambient `a` and its lights, the key `l` turned over each
//! of the fixed light directions ([`Rig::orbit`]), over the (vertex, image) pairs the lights
//! reach (the preview's "lit pixels"; every vertex once for a rig without lights), each
//! vertex weighted by its area share:
//!
//! `err_j = a (K - AO) + l ((G - 1) D_j - E_j)`, with `K = k A_A(C)` (or 1 without ambient
//! attenuation), `G = G_D(C)` (or 1), `D_j`, `E_j` the direct and one-bounce light of image
//! `j` in units of the key light, `AO` the ambient reference (with the sky's bounce for a
//! rig whose dome bounces); summed over `j` through the [`LightMoments`] in closed form.
//! Without a traced AO (ambient attenuation not requested) the ambient term is taken as
//! exact (`AO = K = 1`). The gain's
//! amplitude `alpha` is fitted to this error ([`image_alpha`]); `k`, `lambda`, `gamma`,
//! `mu`, `sigma` are the per-term fits'.

use super::inscatter::LightMoments;
use super::rig::Rig;
use crate::shading::effects::{Effect, EffectSet};

/// One vertex's shading factors and references.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckPoint {
    /// Area share.
    pub weight: f64,
    /// The model's ambient factor `k A_A(C)` and the reference AO (both 1 when not traced).
    pub ambient: f64,
    /// The reference AO (1 when not traced).
    pub ao: f64,
    /// The model's diffuse factor `G_D(C)`.
    pub gain: f64,
    /// The vertex's light-by-light direct and indirect sums.
    pub moments: LightMoments,
}

/// Image RMS (linear, in units of the base colour) of the four combinations: standard,
/// ambient attenuation alone, diffuse gain alone, both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadingCheck {
    /// The standard model (no effect).
    pub standard: f64,
    /// Ambient attenuation alone.
    pub ambient: f64,
    /// Diffuse gain alone.
    pub gain: f64,
    /// Both effects.
    pub both: f64,
}

impl ShadingCheck {
    /// The image RMS with the effects of `set` on.
    pub fn rms(&self, set: EffectSet) -> f64 {
        match (
            set.contains(Effect::AmbientAttenuation),
            set.contains(Effect::DiffuseGain),
        ) {
            (false, false) => self.standard,
            (true, false) => self.ambient,
            (false, true) => self.gain,
            (true, true) => self.both,
        }
    }

    /// Which effects to turn on among those `allowed`: the subset with the lowest error; an
    /// effect is kept only when it lowers it (ties go to fewer effects, then to ambient
    /// attenuation alone before the gain alone).
    pub fn choose(&self, allowed: EffectSet) -> EffectSet {
        let mut candidates: Vec<EffectSet> = EffectSet::all_subsets()
            .filter(|s| s.is_subset(allowed))
            .collect();
        candidates.sort_by_key(|s| (s.iter().count(), !s.contains(Effect::AmbientAttenuation)));
        let mut best = (EffectSet::NONE, self.standard);
        for set in candidates {
            if self.rms(set) < best.1 {
                best = (set, self.rms(set));
            }
        }
        best.0
    }
}

/// Sum over the images of `err_j^2` for one vertex, with ambient factor `k_a` and gain `g`.
fn squared_error(p: &CheckPoint, k_a: f64, g: f64, rig: Rig) -> f64 {
    let (ambient, light) = (rig.ambient(), rig.key());
    let m = &p.moments;
    let a = ambient * (k_a - p.ao);
    let b = g - 1.0;
    let diffuse = b * b * m.dd - 2.0 * b * m.de + m.ee;
    m.lights * a * a + 2.0 * a * light * (b * m.d - m.e) + light * light * diffuse
}

/// Image RMS of `points` with ambient factor `ambient(p)` and gain `gain(p)`:
/// `sqrt(sum_v w_v sum_j err_j^2 / sum_v w_v n_v)` (0 when no light reaches any point).
fn rms(
    points: &[CheckPoint],
    rig: Rig,
    ambient: impl Fn(&CheckPoint) -> f64,
    gain: impl Fn(&CheckPoint) -> f64,
) -> f64 {
    let (mut se, mut n) = (0.0, 0.0);
    for p in points {
        n += p.weight * p.moments.lights;
        se += p.weight * squared_error(p, ambient(p), gain(p), rig);
    }
    if n > 0.0 {
        (se.max(0.0) / n).sqrt()
    } else {
        0.0
    }
}

/// The [`ShadingCheck`] of `points` (`ambient` = `k A_A(C)` as fitted to AO, `gain` =
/// `G_D(C)` at alpha 1) with the gain's amplitude of each combination fitted to the image
/// ([`image_alpha`]), and those amplitudes: `[gain alone, both]`, under `rig`. Cost:
/// O(points).
pub fn shading_check(points: &[CheckPoint], rig: Rig) -> (ShadingCheck, [f64; 2]) {
    let alpha = [
        image_alpha(points, false, rig),
        image_alpha(points, true, rig),
    ];
    let with = |alpha: f64, ambient: bool| {
        rms(
            points,
            rig,
            move |p| if ambient { p.ambient } else { 1.0 },
            move |p| 1.0 + alpha * (p.gain - 1.0),
        )
    };
    let check = ShadingCheck {
        standard: with(0.0, false),
        ambient: with(0.0, true),
        gain: with(alpha[0], false),
        both: with(alpha[1], true),
    };
    (check, alpha)
}

/// The amplitude `alpha` of `G_D` that minimises the check's image error, the shape fixed
/// (`points[i].gain` is `G_D(C)` at alpha 1, so `gain - 1` is the bell), with the ambient
/// factor `points[i].ambient` (`k A_A(C)`, as fitted to AO) when `with_ambient`, else 1.
/// Closed form (the error is quadratic in alpha); 0 when no light reaches a bell.
///
/// Why alpha and not the gain's own fit: the image error adds the two terms' errors, so the
/// best amplitude depends on what the ambient term leaves; `k`, `lambda`, `gamma` stay
/// the AO fit's, so `k A_A` keeps its guarantee against AO.
pub fn image_alpha(points: &[CheckPoint], with_ambient: bool, rig: Rig) -> f64 {
    let (a, l) = (rig.ambient(), rig.key());
    let (mut mm, mut y) = (0.0, 0.0);
    for p in points {
        let (w, m) = (p.weight, &p.moments);
        let k_a = if with_ambient { p.ambient } else { 1.0 };
        let b = p.gain - 1.0;
        // Residual per light: a (K - AO) + l (alpha b D_j - E_j).
        let amb = a * (k_a - p.ao);
        mm += w * l * l * b * b * m.dd;
        y += w * l * b * (l * m.de - amb * m.d);
    }
    let alpha = y / mm;
    if mm > 0.0 && alpha.is_finite() {
        alpha
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(d: &[f64], e: &[f64]) -> LightMoments {
        let mut m = LightMoments {
            lights: d.len() as f64,
            ..LightMoments::default()
        };
        for (&d, &e) in d.iter().zip(e) {
            m.d += d;
            m.dd += d * d;
            m.e += e;
            m.de += d * e;
            m.ee += e * e;
        }
        m
    }

    #[test]
    fn closed_form_equals_the_sum_over_lights_and_choice_keeps_only_what_helps() {
        let (d, e) = ([0.9, 0.4, 0.1], [0.02, 0.05, 0.04]);
        let p = CheckPoint {
            weight: 2.0,
            ambient: 0.93,
            ao: 0.9,
            gain: 1.07,
            moments: point(&d, &e),
        };
        let direct: f64 = d
            .iter()
            .zip(&e)
            .map(|(&d, &e)| {
                let err = 0.25 * (0.93 - 0.9) + 0.55 * (0.07 * d - e);
                err * err
            })
            .sum();
        assert!((squared_error(&p, 0.93, 1.07, Rig::SunSky) - direct).abs() < 1e-15);
        assert!(
            (rms(&[p], Rig::SunSky, |p| p.ambient, |p| p.gain) - (direct / 3.0).sqrt()).abs()
                < 1e-15
        );
        // Errors of the two terms cancel in the standard model here (too bright ambient,
        // missing bounce): the image error sees it, the separate fits cannot.
        let cancel = CheckPoint {
            ambient: 0.9,
            ao: 0.9,
            gain: 1.0,
            moments: point(&[0.5], &[0.1 * 0.25 / 0.55]),
            weight: 1.0,
        };
        assert!(rms(&[cancel], Rig::SunSky, |_| 1.0, |_| 1.0) < 1e-15);
        assert!(rms(&[cancel], Rig::SunSky, |p| p.ambient, |_| 1.0) > 0.02);
        let c = ShadingCheck {
            standard: 1.0,
            ambient: 0.5,
            gain: 0.9,
            both: 0.6,
        };
        let (a, g) = (EffectSet::AMBIENT_ATTENUATION, EffectSet::DIFFUSE_GAIN);
        assert_eq!(c.choose(EffectSet::ALL), a);
        assert_eq!(c.choose(g), g);
        assert_eq!(c.choose(EffectSet::NONE), EffectSet::NONE);
        let worse = ShadingCheck { standard: 0.4, ..c };
        assert_eq!(worse.choose(EffectSet::ALL), EffectSet::NONE);
        // Ties go to fewer effects, then to ambient attenuation alone.
        let tie = ShadingCheck {
            ambient: 0.5,
            gain: 0.5,
            both: 0.5,
            ..c
        };
        assert_eq!(tie.choose(EffectSet::ALL), a);
        assert_eq!(shading_check(&[], Rig::SunSky).0.standard, 0.0);
    }

    #[test]
    fn image_alpha_recovers_the_amplitude_of_a_reference_the_model_generates() {
        // Reference built from the model with alpha = 0.3 and the ambient exact: AO := K and
        // E_j := alpha * bell * D_j, so the image error at that amplitude is 0.
        let alpha = 0.3;
        let mut rng = crate::mesh::shapes::Rng::new(4);
        let points: Vec<CheckPoint> = (0..500)
            .map(|_| {
                let (k_aa, bell) = (0.6 + 0.4 * rng.uniform(), rng.uniform());
                let d: Vec<f64> = (0..8).map(|_| rng.uniform()).collect();
                let e: Vec<f64> = d.iter().map(|d| alpha * bell * d).collect();
                CheckPoint {
                    weight: 0.5 + rng.uniform(),
                    ambient: k_aa,
                    ao: k_aa,
                    gain: 1.0 + bell,
                    moments: point(&d, &e),
                }
            })
            .collect();
        let (c, a) = shading_check(&points, Rig::SunSky);
        assert!((a[1] - alpha).abs() < 1e-9, "{a:?}");
        assert!(c.both < 1e-9 && c.standard > 0.01, "{c:?}");
        assert!(c.both <= c.ambient && c.both <= c.gain);
        assert_eq!(c.choose(EffectSet::ALL), EffectSet::ALL);
        // Without the ambient factor the missing occlusion (AO < 1) is what alpha must
        // balance: a smaller amplitude, and a larger error than with both.
        assert!(a[0] < alpha && c.gain > c.both, "{a:?} {c:?}");
    }
}
