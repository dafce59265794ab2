//! The light rigs the tuning page offers, as the JSON the page reads: an ambient (sky)
//! intensity and directional lights placed relative to the page's light-direction sliders.
//!
//! One function, [`presets`], so the page follows the library's rigs from one place.

use crate::lighting::{RIG_AMBIENT, RIG_LIGHT};
use serde_json::{json, Value};

/// The rigs, first the default: each `{"name", "about", "ambient", "lights": [{"intensity",
/// "azimuth", "elevation"}]}`, intensities linear (times the albedo), light angles in degrees
/// added to the page's key-light azimuth / elevation (the key light has 0, 0).
///
/// - `sun-sky`: the shading check's rig (ambient [`RIG_AMBIENT`] plus one directional light
///   [`RIG_LIGHT`]), the calibration's default;
/// - `overcast`: a uniform sky dome and no sun: the ambient term is all the light, so the
///   ambient attenuation (the sky's visibility) is what shows;
/// - `studio`: a key light, a fill from the other side and a little ambient.
pub fn presets() -> Value {
    json!([
        {
            "name": "sun-sky",
            "about": "ambient sky plus one sun (the shading check's rig)",
            "ambient": RIG_AMBIENT,
            "lights": [{"intensity": RIG_LIGHT, "azimuth": 0.0, "elevation": 0.0}],
        },
        {
            "name": "overcast",
            "about": "uniform sky dome, no sun: the ambient term is all the light",
            "ambient": 0.9,
            "lights": [],
        },
        {
            "name": "studio",
            "about": "key light, fill light from the other side, a little ambient",
            "ambient": 0.1,
            "lights": [
                {"intensity": 0.6, "azimuth": 0.0, "elevation": 0.0},
                {"intensity": 0.25, "azimuth": 150.0, "elevation": -30.0},
            ],
        },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rig_is_named_once_and_its_intensities_stay_below_one() {
        let rigs = presets();
        let rigs = rigs.as_array().unwrap();
        let mut names: Vec<&str> = rigs.iter().map(|r| r["name"].as_str().unwrap()).collect();
        assert_eq!(names[0], "sun-sky");
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), rigs.len());
        for r in rigs {
            // Albedo 1 and every light facing the surface: nothing clips before the gain.
            let sum = r["ambient"].as_f64().unwrap()
                + r["lights"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|l| l["intensity"].as_f64().unwrap())
                    .sum::<f64>();
            assert!(sum > 0.0 && sum <= 1.0, "{}: {sum}", r["name"]);
        }
    }
}
