//! The light rigs the tuning page offers, as the JSON the page reads.
//!
//! Each rig is a uniform sky dome (the ambient term) and directional lights given relative to
//! a key light: `{"name", "summary", "ambient": {"intensity", "bounce"}, "lights": [{"role",
//! "intensity", "angle_from_key_degrees"}]}`, intensities linear (times the albedo). The page
//! puts the key where its light-direction sliders say and turns every other light from the key
//! towards the camera by its angle (as the preview places a rig). `bounce` says whether a
//! ray-traced reference adds the dome's one bounce; the page's model has no bounce term.
//!
//! One function, [`presets`], so the page follows one list of rigs.

use crate::lighting::{RIG_AMBIENT, RIG_LIGHT};
use serde_json::{json, Value};

/// The rigs, first the default:
///
/// - `sun-sky`: the shading check's rig (ambient [`RIG_AMBIENT`] plus one directional light
///   [`RIG_LIGHT`]);
/// - `overcast`: a uniform sky dome 0.8 and no sun: the ambient term is all the light, so the
///   ambient attenuation (the sky's visibility) is what shows;
/// - `studio`: a key light 0.6, a fill 0.25 at 90 degrees from it, a dim ambient 0.1.
pub fn presets() -> Value {
    json!([
        {
            "name": "sun-sky",
            "summary": "ambient sky plus one directional light (the shading check's rig)",
            "ambient": {"intensity": RIG_AMBIENT, "bounce": false},
            "lights": [{"role": "key", "intensity": RIG_LIGHT, "angle_from_key_degrees": 0.0}],
        },
        {
            "name": "overcast",
            "summary": "uniform overcast sky, no directional light: the ambient term is all the light",
            "ambient": {"intensity": 0.8, "bounce": true},
            "lights": [],
        },
        {
            "name": "studio",
            "summary": "key light and a fill at 90 degrees from it over a dim ambient",
            "ambient": {"intensity": 0.1, "bounce": false},
            "lights": [
                {"role": "key", "intensity": 0.6, "angle_from_key_degrees": 0.0},
                {"role": "fill", "intensity": 0.25, "angle_from_key_degrees": 90.0},
            ],
        },
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rig_is_named_once_and_nothing_clips_at_the_largest_gain() {
        let rigs = presets();
        let rigs = rigs.as_array().unwrap();
        let mut names: Vec<&str> = rigs.iter().map(|r| r["name"].as_str().unwrap()).collect();
        assert_eq!(names[0], "sun-sky");
        names.sort_unstable();
        assert_eq!(names, ["overcast", "studio", "sun-sky"]);
        for r in rigs {
            let lights = r["lights"].as_array().unwrap();
            if let Some(key) = lights.first() {
                assert_eq!(key["role"], "key");
                assert_eq!(key["angle_from_key_degrees"], 0.0);
            }
            // Albedo 1, the default largest gain 1 + alpha = 1.36, lights at 90 degrees from
            // the key: at most the norm of their intensities reaches one point at once.
            let norm = lights
                .iter()
                .map(|l| l["intensity"].as_f64().unwrap().powi(2))
                .sum::<f64>()
                .sqrt();
            let ambient = r["ambient"]["intensity"].as_f64().unwrap();
            assert!(
                ambient > 0.0 && ambient + 1.36 * norm <= 1.0,
                "{}",
                r["name"]
            );
        }
    }
}
