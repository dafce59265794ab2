//! Which lighting effects a material calls for, and their parameters.
//!
//! A material calls for effects through its glTF extras:
//! `"curvature_lighting": {"diffuse_gain": {"alpha", "mu", "sigma"},
//! "ambient_attenuation": {"lambda", "gamma"}}`. Either key may be absent.

use crate::{bail, Result};
use serde_json::{json, Map, Value};

/// The key under a material's `extras` that holds its effects.
pub const EXTRAS_KEY: &str = "curvature_lighting";

/// The key beside the effects that records a curvature map (`curvbake texture`; the schema is
/// in `texture::embed`).
pub const MAP_KEY: &str = "curvature_map";

/// Diffuse gain `G_D(C) = 1 + alpha * exp(-(C + mu)^2 / sigma)`: amplitude `alpha`, peak at
/// `C = -mu`, bell width `sigma > 0` (see `shading::model` for the safe form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffuseGain {
    /// Amplitude: the gain at its peak is `1 + alpha`.
    pub alpha: f64,
    /// Peak position: the gain is largest at `C = -mu`.
    pub mu: f64,
    /// Bell width, `sigma > 0`, in units of C squared.
    pub sigma: f64,
}

/// Ambient attenuation `A_A(C) = 1 - clamp(lambda * C, 0, 1)^(2 * gamma)`: 0 from
/// `C = 1 / lambda` on, exponent `2 * gamma` with `gamma > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmbientAttenuation {
    /// Attenuation slope: full attenuation from `C = 1 / lambda` on.
    pub lambda: f64,
    /// Falloff parameter, `gamma > 0`: attenuation grows as `(lambda * C)^(2 * gamma)`.
    pub gamma: f64,
}

/// One lighting effect of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Effect {
    /// [`DiffuseGain`] (the inscattering term).
    DiffuseGain,
    /// [`AmbientAttenuation`] (the occlusion term).
    AmbientAttenuation,
}

impl Effect {
    /// Every effect, in the order of [`EffectSet`]'s bits.
    pub const ALL: [Effect; 2] = [Effect::DiffuseGain, Effect::AmbientAttenuation];

    /// The key in `curvature_lighting` and in calibration records (`diffuse_gain`).
    pub fn key(self) -> &'static str {
        match self {
            Effect::DiffuseGain => "diffuse_gain",
            Effect::AmbientAttenuation => "ambient_attenuation",
        }
    }

    /// The name in `--effects` lists (`diffuse-gain`).
    pub fn name(self) -> &'static str {
        match self {
            Effect::DiffuseGain => "diffuse-gain",
            Effect::AmbientAttenuation => "ambient-attenuation",
        }
    }

    /// The effect named `name` in an `--effects` list.
    pub fn from_name(name: &str) -> Option<Effect> {
        Effect::ALL.into_iter().find(|e| e.name() == name)
    }
}

/// A set of effects: which ones, not their parameters (see [`Effects`] for those).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct EffectSet(u8);

impl EffectSet {
    /// No effect: the standard model.
    pub const NONE: EffectSet = EffectSet(0);
    /// Diffuse gain alone.
    pub const DIFFUSE_GAIN: EffectSet = EffectSet(1);
    /// Ambient attenuation alone.
    pub const AMBIENT_ATTENUATION: EffectSet = EffectSet(2);
    /// Every effect.
    pub const ALL: EffectSet = EffectSet(3);

    /// The set holding `e` alone.
    pub const fn of(e: Effect) -> EffectSet {
        match e {
            Effect::DiffuseGain => EffectSet::DIFFUSE_GAIN,
            Effect::AmbientAttenuation => EffectSet::AMBIENT_ATTENUATION,
        }
    }

    /// True when `e` is in the set.
    pub fn contains(self, e: Effect) -> bool {
        self.0 & EffectSet::of(e).0 != 0
    }

    /// True when the set holds no effect (the standard model).
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// True when every effect of `self` is in `other`.
    pub fn is_subset(self, other: EffectSet) -> bool {
        self.0 & !other.0 == 0
    }

    /// The effects of the set, in [`Effect::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Effect> {
        Effect::ALL.into_iter().filter(move |&e| self.contains(e))
    }

    /// Every subset of [`EffectSet::ALL`], by increasing bits: none, diffuse gain, ambient
    /// attenuation, both.
    pub fn all_subsets() -> impl Iterator<Item = EffectSet> {
        (0..=EffectSet::ALL.0).map(EffectSet)
    }
}

impl std::ops::BitOr for EffectSet {
    type Output = EffectSet;
    fn bitor(self, other: EffectSet) -> EffectSet {
        EffectSet(self.0 | other.0)
    }
}

impl std::ops::BitOrAssign for EffectSet {
    fn bitor_assign(&mut self, other: EffectSet) {
        self.0 |= other.0;
    }
}

impl FromIterator<Effect> for EffectSet {
    fn from_iter<I: IntoIterator<Item = Effect>>(it: I) -> EffectSet {
        it.into_iter()
            .fold(EffectSet::NONE, |s, e| s | EffectSet::of(e))
    }
}

/// The effects one material (or a whole scene, as a union) calls for.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Effects {
    /// The diffuse gain's parameters, when the material calls for it.
    pub diffuse_gain: Option<DiffuseGain>,
    /// The ambient attenuation's parameters, when the material calls for it.
    pub ambient_attenuation: Option<AmbientAttenuation>,
}

impl DiffuseGain {
    /// Defaults for scale-free curvature (`curvbake bake --normalize bbox`: H times the
    /// bounding-box diagonal; for a raw bake use `curv_from_baked(h, diagonal)`), where a sphere
    /// bakes to H = 2 * sqrt(3) ~ 3.5 (C ~ -3.5): the gain peaks (1.5x) at moderately concave
    /// C = 2 and fades within about |C - 2| < 4, as the paper intends ("inscattering in medium
    /// curvature regions"). A starting point; the paper tunes per model.
    pub const DEFAULT: DiffuseGain = DiffuseGain {
        alpha: 0.5,
        mu: -2.0,
        sigma: 4.0,
    };
}

impl AmbientAttenuation {
    /// Defaults for scale-free curvature: ambient falls as 1 - (C / 10)^2 and is fully occluded
    /// from C = 10 (strongly concave creases) on; convex regions (C < 0) keep all ambient.
    pub const DEFAULT: AmbientAttenuation = AmbientAttenuation {
        lambda: 0.1,
        gamma: 1.0,
    };
}

/// The `scale` of a `curvature_lighting` object (`C = -H * scale` for baked `H`): 1 when
/// absent; must be finite and non-zero (negative for a mesh wound inside out).
pub fn lighting_scale(v: &Value) -> Result<f64> {
    match v.get("scale") {
        None => Ok(1.0),
        Some(x) => match x.as_f64() {
            Some(s) if s.is_finite() && s != 0.0 => Ok(s),
            _ => bail!("'{EXTRAS_KEY}.scale' must be a finite non-zero number, got {x}"),
        },
    }
}

impl Effects {
    /// True when no effect is called for (the material shades as the standard model).
    pub fn is_empty(&self) -> bool {
        self.set().is_empty()
    }

    /// Which effects are called for.
    pub fn set(&self) -> EffectSet {
        let mut s = EffectSet::NONE;
        if self.diffuse_gain.is_some() {
            s |= EffectSet::DIFFUSE_GAIN;
        }
        if self.ambient_attenuation.is_some() {
            s |= EffectSet::AMBIENT_ATTENUATION;
        }
        s
    }

    /// The effects of `set` with default parameters.
    pub fn defaults(set: EffectSet) -> Effects {
        Effects {
            diffuse_gain: set
                .contains(Effect::DiffuseGain)
                .then_some(DiffuseGain::DEFAULT),
            ambient_attenuation: set
                .contains(Effect::AmbientAttenuation)
                .then_some(AmbientAttenuation::DEFAULT),
        }
    }

    /// These effects restricted to `set` (parameters kept).
    pub fn only(&self, set: EffectSet) -> Effects {
        Effects {
            diffuse_gain: self
                .diffuse_gain
                .filter(|_| set.contains(Effect::DiffuseGain)),
            ambient_attenuation: self
                .ambient_attenuation
                .filter(|_| set.contains(Effect::AmbientAttenuation)),
        }
    }

    /// Effects named in a comma list (`diffuse-gain,ambient-attenuation`), with default
    /// parameters. `none` (alone) or an empty list means no effect. Names are case-sensitive.
    pub fn from_list(list: &str) -> Result<Effects> {
        let mut set = EffectSet::NONE;
        let names: Vec<&str> = list
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        if names == ["none"] {
            return Ok(Effects::default());
        }
        for name in names {
            match Effect::from_name(name) {
                Some(e) => set |= EffectSet::of(e),
                None => {
                    bail!("unknown effect '{name}' (expected diffuse-gain, ambient-attenuation or none alone)")
                }
            }
        }
        Ok(Effects::defaults(set))
    }

    /// Reads `extras.curvature_lighting` of a glTF material object; no key means no effects.
    pub fn from_material(material: &Value) -> Result<Effects> {
        match material.get("extras").and_then(|x| x.get(EXTRAS_KEY)) {
            None => Ok(Effects::default()),
            Some(v) => Effects::from_json(v),
        }
    }

    /// Parses the `curvature_lighting` object itself (also the format of a profile file).
    pub fn from_json(v: &Value) -> Result<Effects> {
        let Some(obj) = v.as_object() else {
            bail!("'{EXTRAS_KEY}' must be an object")
        };
        let num = |o: &Map<String, Value>, effect: &str, key: &str| -> Result<f64> {
            match o.get(key).and_then(Value::as_f64) {
                Some(x) if x.is_finite() => Ok(x),
                _ => bail!("'{EXTRAS_KEY}.{effect}.{key}' must be a finite number"),
            }
        };
        let mut e = Effects::default();
        for (k, val) in obj {
            // Beside the effects: the scale baked values need (`C = -H * scale`) and the
            // calibration record (`curvbake calibrate`); validated, not part of `Effects`.
            if k == "scale" {
                lighting_scale(v)?;
                continue;
            }
            if k == "calibration" || k == MAP_KEY {
                if !val.is_object() {
                    bail!("'{EXTRAS_KEY}.{k}' must be an object");
                }
                continue;
            }
            let Some(o) = val.as_object() else {
                bail!("'{EXTRAS_KEY}.{k}' must be an object")
            };
            match k.as_str() {
                "diffuse_gain" => {
                    let g = DiffuseGain {
                        alpha: num(o, k, "alpha")?,
                        mu: num(o, k, "mu")?,
                        sigma: num(o, k, "sigma")?,
                    };
                    if g.sigma <= 0.0 {
                        bail!("'{EXTRAS_KEY}.diffuse_gain.sigma' must be > 0, got {}", g.sigma);
                    }
                    e.diffuse_gain = Some(g);
                }
                "ambient_attenuation" => {
                    let a = AmbientAttenuation { lambda: num(o, k, "lambda")?, gamma: num(o, k, "gamma")? };
                    if a.gamma <= 0.0 {
                        bail!("'{EXTRAS_KEY}.ambient_attenuation.gamma' must be > 0, got {}", a.gamma);
                    }
                    e.ambient_attenuation = Some(a);
                }
                other => bail!("unknown effect '{EXTRAS_KEY}.{other}' (expected diffuse_gain or ambient_attenuation)"),
            }
        }
        Ok(e)
    }

    /// The `curvature_lighting` JSON object for these effects, keeping the `scale` and
    /// `calibration` keys of `source` (a `curvature_lighting` object these effects came
    /// from), so a calibrated profile reaches the material whole.
    pub fn to_json_from(&self, source: &Value) -> Value {
        let mut v = self.to_json();
        for key in ["scale", "calibration", MAP_KEY] {
            if let Some(x) = source.get(key) {
                v[key] = x.clone();
            }
        }
        v
    }

    /// The `curvature_lighting` JSON object for these effects.
    pub fn to_json(&self) -> Value {
        let mut m = Map::new();
        if let Some(g) = self.diffuse_gain {
            m.insert(
                "diffuse_gain".into(),
                json!({"alpha": g.alpha, "mu": g.mu, "sigma": g.sigma}),
            );
        }
        if let Some(a) = self.ambient_attenuation {
            m.insert(
                "ambient_attenuation".into(),
                json!({"lambda": a.lambda, "gamma": a.gamma}),
            );
        }
        Value::Object(m)
    }

    /// Every subset of the effects with default parameters: none, diffuse gain only, ambient
    /// attenuation only, both (in that order). For emitting or checking every snippet variant.
    pub fn all_subsets() -> Vec<Effects> {
        EffectSet::all_subsets().map(Effects::defaults).collect()
    }

    /// Union of two effect sets (which effects any of them calls for); `self` wins on parameters.
    pub fn union(&self, other: &Effects) -> Effects {
        Effects {
            diffuse_gain: self.diffuse_gain.or(other.diffuse_gain),
            ambient_attenuation: self.ambient_attenuation.or(other.ambient_attenuation),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_through_json_and_rejects_bad_values() {
        let e = Effects::from_list("diffuse-gain,ambient-attenuation").unwrap();
        assert_eq!(Effects::from_json(&e.to_json()).unwrap(), e);
        let bad = json!({"diffuse_gain": {"alpha": 1.0, "mu": 0.0, "sigma": 0.0}});
        assert!(Effects::from_json(&bad)
            .unwrap_err()
            .to_string()
            .contains("sigma"));
        assert!(Effects::from_list("glow").is_err());
        assert!(Effects::from_list("none").unwrap().is_empty());
        assert!(Effects::from_list("none,diffuse-gain").is_err());
        let g = Effects::from_list(" diffuse-gain ").unwrap();
        assert_eq!(g.diffuse_gain, Some(DiffuseGain::DEFAULT));
        assert_eq!(g.ambient_attenuation, None);
        let bad = json!({"ambient_attenuation": {"lambda": 0.1, "gamma": 0.0}});
        assert!(Effects::from_json(&bad)
            .unwrap_err()
            .to_string()
            .contains("gamma"));
        let missing = json!({"ambient_attenuation": {"lambda": 0.1}});
        assert!(Effects::from_json(&missing)
            .unwrap_err()
            .to_string()
            .contains("gamma"));
        // Other extras keys are not touched by reading, and unknown effect names are refused.
        assert!(Effects::from_json(&json!({"glow": {}})).is_err());
        let m = json!({"name": "snow", "extras": {"other": 1}});
        assert!(Effects::from_material(&m).unwrap().is_empty());
    }

    #[test]
    fn effect_sets_cover_every_subset_once_and_agree_with_effects() {
        let subsets: Vec<EffectSet> = EffectSet::all_subsets().collect();
        assert_eq!(subsets.len(), 1 << Effect::ALL.len());
        for (i, a) in subsets.iter().enumerate() {
            assert!(subsets[i + 1..].iter().all(|b| b != a), "{a:?} twice");
            assert!(a.is_subset(EffectSet::ALL) && EffectSet::NONE.is_subset(*a));
            assert_eq!(Effects::defaults(*a).set(), *a);
            assert_eq!(a.iter().collect::<EffectSet>(), *a);
            assert_eq!(Effects::defaults(EffectSet::ALL).only(*a).set(), *a);
            for b in &subsets {
                assert_eq!((*a | *b).is_subset(*b), a.is_subset(*b));
            }
        }
        for e in Effect::ALL {
            assert_eq!(Effect::from_name(e.name()), Some(e));
            assert_eq!(
                Effects::from_list(e.name()).unwrap().set(),
                EffectSet::of(e)
            );
        }
        let all: Vec<Effect> = EffectSet::ALL.iter().collect();
        assert_eq!(all, Effect::ALL);
    }
}
