//! The light rigs a reference is traced under and the model is judged under (`--rig`).
//!
//! A rig is a uniform sky dome (the ambient term: the reference is `intensity x AO`, plus,
//! for a sky-lit scene, the dome's one bounce off the surface) and directional lights given
//! relative to a key light. The shading check ([`super::check`]) and the calibration turn
//! the key over the fixed light set ([`super::sampling::light_directions`]), so a
//! curvature-only model is judged over every orientation of a surface point; the preview
//! puts the key where `--light` says (the fill then turns towards the camera).
//!
//! Intensities are linear, times the base colour. Each rig stays below 1 wherever the
//! model's largest gain (`1 + alpha` up to 1.36) applies, so nothing clips in the preview.
//! [`RigSpec`] serialises to the JSON a page reads (`curvbake view`); its fields are the
//! whole definition.

use super::sampling::{frame, light_directions};
use crate::{bail_usage, Error, Result};
use serde::Serialize;

/// A named rig. The default, `sun-sky`, is the rig every earlier calibration used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Rig {
    /// Ambient 0.25 times AO (no bounce of it) and one directional light 0.55 with its bounce.
    #[default]
    SunSky,
    /// A uniform overcast sky: ambient 0.8 times visibility (AO) plus the sky light's one
    /// bounce; no directional light (the paper's overcast snow).
    Overcast,
    /// A key light 0.6 and a fill 0.25 at 90 degrees from it, with their bounce, over a dim
    /// ambient 0.1 times AO.
    Studio,
}

/// The rig's sky dome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Ambient {
    /// The unoccluded ambient term, times the base colour.
    pub intensity: f64,
    /// Whether the reference adds the dome's light bounced once off the surface (albedo
    /// `--albedo`); without, it is `intensity x AO`.
    pub bounce: bool,
}

/// One directional light of a rig (its one bounce is always part of the reference).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Light {
    /// `key` or `fill`.
    pub role: &'static str,
    /// Irradiance at normal incidence, times the base colour.
    pub intensity: f64,
    /// Angle from the key light, degrees (0 for the key). The check turns it about the key
    /// in a fixed tangent frame; the preview turns it towards the camera.
    pub angle_from_key_degrees: f64,
}

/// The whole definition of a rig, as code and JSON read it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RigSpec {
    /// The `--rig` spelling.
    pub name: &'static str,
    /// One line for people.
    pub summary: &'static str,
    /// The sky dome.
    pub ambient: Ambient,
    /// Directional lights, the key first (none for an overcast sky).
    pub lights: &'static [Light],
}

const SUN_SKY: RigSpec = RigSpec {
    name: "sun-sky",
    summary: "ambient 0.25 x AO plus one directional light 0.55 (shadowed, one bounce)",
    ambient: Ambient {
        intensity: 0.25,
        bounce: false,
    },
    lights: &[Light {
        role: "key",
        intensity: 0.55,
        angle_from_key_degrees: 0.0,
    }],
};

const OVERCAST: RigSpec = RigSpec {
    name: "overcast",
    summary: "uniform overcast sky 0.8 x (visibility + its one bounce), no directional light",
    ambient: Ambient {
        intensity: 0.8,
        bounce: true,
    },
    lights: &[],
};

const STUDIO: RigSpec = RigSpec {
    name: "studio",
    summary:
        "key light 0.6 and fill 0.25 at 90 degrees (shadowed, one bounce) over ambient 0.1 x AO",
    ambient: Ambient {
        intensity: 0.1,
        bounce: false,
    },
    lights: &[
        Light {
            role: "key",
            intensity: 0.6,
            angle_from_key_degrees: 0.0,
        },
        Light {
            role: "fill",
            intensity: 0.25,
            angle_from_key_degrees: 90.0,
        },
    ],
};

/// Directional lights to trace: `directions` in groups of `weights.len()` (one group per
/// image: the key, then the rig's other lights), each light's irradiance `weights[k]` times
/// the key's (the key's weight is 1, so the sums stay in units of the key light).
#[derive(Debug, Clone, PartialEq)]
pub struct LightSet {
    /// Unit directions towards the lights, `group` after `group`.
    pub directions: Vec<[f64; 3]>,
    /// Irradiance of each light of a group relative to the key (`weights[0]` = 1).
    pub weights: Vec<f64>,
}

impl LightSet {
    /// Each direction its own image, unit weight (the sun-sky rig's light set).
    pub fn unit(directions: Vec<[f64; 3]>) -> LightSet {
        LightSet {
            directions,
            weights: vec![1.0],
        }
    }

    /// Lights per image.
    pub fn group(&self) -> usize {
        self.weights.len().max(1)
    }

    /// Number of images (groups).
    pub fn images(&self) -> usize {
        self.directions.len() / self.group()
    }
}

impl Rig {
    /// Every rig, in the order `--help` lists them.
    pub const ALL: [Rig; 3] = [Rig::SunSky, Rig::Overcast, Rig::Studio];

    /// The rig's definition.
    pub fn spec(self) -> &'static RigSpec {
        match self {
            Rig::SunSky => &SUN_SKY,
            Rig::Overcast => &OVERCAST,
            Rig::Studio => &STUDIO,
        }
    }

    /// The ambient intensity.
    pub fn ambient(self) -> f64 {
        self.spec().ambient.intensity
    }

    /// The key light's intensity (0 without directional lights).
    pub fn key(self) -> f64 {
        self.spec().lights.first().map_or(0.0, |l| l.intensity)
    }

    /// Whether the rig has a directional light (only then has the diffuse gain anything to
    /// act on).
    pub fn has_lights(self) -> bool {
        !self.spec().lights.is_empty()
    }

    /// The lights of one image with the key towards `key` (unit), the others turned from
    /// it by their angle in the plane of `key` and the unit `towards` (orthogonal to `key`).
    fn group_around(self, key: [f64; 3], towards: [f64; 3], out: &mut Vec<[f64; 3]>) {
        for l in self.spec().lights {
            let (s, c) = l.angle_from_key_degrees.to_radians().sin_cos();
            if l.angle_from_key_degrees == 0.0 {
                out.push(key);
            } else {
                out.push(std::array::from_fn(|k| c * key[k] + s * towards[k]));
            }
        }
    }

    fn weights(self) -> Vec<f64> {
        let key = self.key();
        self.spec()
            .lights
            .iter()
            .map(|l| if key > 0.0 { l.intensity / key } else { 0.0 })
            .collect()
    }

    /// The check's and the calibration's lights: the key from each of the fixed light
    /// directions, the other lights turned about it in the tangent frame of
    /// [`frame`]`(key)`. Empty without directional lights.
    pub fn orbit(self) -> LightSet {
        let mut directions = Vec::new();
        if self.has_lights() {
            for key in light_directions() {
                self.group_around(key, frame(key).0, &mut directions);
            }
        }
        LightSet {
            directions,
            weights: self.weights(),
        }
    }

    /// The preview's lights: the key towards `key` (unit), the others turned towards
    /// `eye` (unit, towards the camera; any perpendicular when it is parallel to the key).
    pub fn around(self, key: [f64; 3], eye: [f64; 3]) -> LightSet {
        let d = crate::mesh::dot(key, eye);
        let towards = crate::mesh::normalized(std::array::from_fn(|k| eye[k] - d * key[k]))
            .unwrap_or_else(|| frame(key).0);
        let mut directions = Vec::new();
        if self.has_lights() {
            self.group_around(key, towards, &mut directions);
        }
        LightSet {
            directions,
            weights: self.weights(),
        }
    }

    /// The rig as JSON ([`RigSpec`]'s fields).
    pub fn to_json(self) -> serde_json::Value {
        serde_json::to_value(self.spec()).expect("a RigSpec always serialises")
    }

    /// Every rig as a JSON array (what a page lists).
    pub fn all_json() -> serde_json::Value {
        serde_json::Value::Array(Rig::ALL.iter().map(|r| r.to_json()).collect())
    }
}

impl std::fmt::Display for Rig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.spec().name)
    }
}

impl std::str::FromStr for Rig {
    type Err = Error;
    fn from_str(s: &str) -> Result<Rig> {
        match Rig::ALL.into_iter().find(|r| r.spec().name == s.trim()) {
            Some(r) => Ok(r),
            None => bail_usage!("--rig '{s}': expected sun-sky, overcast or studio"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigs_parse_serialise_and_place_their_lights() {
        for r in Rig::ALL {
            assert_eq!(r.to_string().parse::<Rig>().unwrap(), r);
            let j = r.to_json();
            assert_eq!(j["name"], r.spec().name);
            assert_eq!(j["lights"].as_array().unwrap().len(), r.spec().lights.len());
            // Nothing clips: the dome plus every light at the largest gain stays below 1.
            let max_light: f64 = {
                let l: Vec<f64> = r.spec().lights.iter().map(|l| l.intensity).collect();
                // Two lights at 90 degrees: at most the norm of their intensities at once.
                l.iter().map(|x| x * x).sum::<f64>().sqrt()
            };
            assert!(r.ambient() + 1.36 * max_light <= 1.0, "{r}");
        }
        assert!("noon".parse::<Rig>().is_err());
        assert_eq!(Rig::default(), Rig::SunSky);
        assert_eq!(Rig::all_json().as_array().unwrap().len(), 3);
        // The sun-sky orbit is the fixed light set itself, unit weights.
        let o = Rig::SunSky.orbit();
        assert_eq!(o, LightSet::unit(light_directions()));
        assert_eq!(o.images(), light_directions().len());
        assert!(Rig::Overcast.orbit().directions.is_empty());
        // The studio fill is 90 degrees from its key in every image, at 0.25 / 0.6.
        let s = Rig::Studio.orbit();
        assert_eq!((s.group(), s.images()), (2, light_directions().len()));
        assert!((s.weights[1] - 0.25 / 0.6).abs() < 1e-15);
        for g in s.directions.chunks(2) {
            assert!(crate::mesh::dot(g[0], g[1]).abs() < 1e-12);
            assert!((crate::mesh::norm(g[1]) - 1.0).abs() < 1e-12);
        }
        // In the preview the fill turns towards the camera.
        let (key, eye) = ([1.0, 0.0, 0.0], [0.6, 0.8, 0.0]);
        let p = Rig::Studio.around(key, eye);
        assert_eq!(p.directions[0], key);
        assert!((p.directions[1][1] - 1.0).abs() < 1e-12, "{p:?}");
    }
}
