//! The effects a glTF scene's materials call for, for `curvbake shader --scene`.
//!
//! Each material's `extras.curvature_lighting` is read with [`Effects::from_material`]; the
//! snippet holds the union. A material that calls for a subset uses the union snippet with
//! neutral values for the rest (`alpha = 0` makes `G_D` exactly 1, `lambda = 0` makes `A_A`
//! exactly 1), so it shades exactly as the effects it calls for; one that calls for none
//! shades exactly as the standard model.

use super::effects::{AmbientAttenuation, DiffuseGain, Effects};
use crate::{Context, Result};
use serde_json::Value;

/// Parameters that make an effect the identity: `G_D = 1` exactly (alpha 0).
pub const NEUTRAL_DIFFUSE_GAIN: DiffuseGain = DiffuseGain {
    alpha: 0.0,
    mu: 0.0,
    sigma: 1.0,
};
/// Parameters that make an effect the identity: `A_A = 1` exactly (lambda 0).
pub const NEUTRAL_AMBIENT_ATTENUATION: AmbientAttenuation = AmbientAttenuation {
    lambda: 0.0,
    gamma: 1.0,
};

/// One material's name (if any) and the effects it calls for.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialEffects {
    /// Index in `materials`.
    pub index: usize,
    /// The material's `name`, if it has one.
    pub name: Option<String>,
    /// The effects its `extras.curvature_lighting` calls for.
    pub effects: Effects,
}

/// Effects of every material in `json["materials"]`, in order (materials without the key call
/// for none); the one reader of material effects, for the bake's selection and `shader
/// --scene`. A `materials` that is not an array is an error (glTF requires an array; reading
/// it as "no materials" would bake or shade against what the asset asks). Errors name the
/// material index and name and the bad field. Cost: O(number of materials).
pub fn material_effects(json: &Value) -> Result<Vec<MaterialEffects>> {
    let materials = match json.get("materials") {
        None => return Ok(Vec::new()),
        Some(Value::Array(m)) => m,
        Some(_) => crate::bail!("'materials' must be an array"),
    };
    materials
        .iter()
        .enumerate()
        .map(|(index, m)| {
            let name = m.get("name").and_then(Value::as_str).map(str::to_string);
            let effects = Effects::from_material(m).with_context(|| match &name {
                Some(n) => format!("material {index} ('{n}')"),
                None => format!("material {index}"),
            })?;
            Ok(MaterialEffects {
                index,
                name,
                effects,
            })
        })
        .collect()
}

/// Union of the effects of all materials (which effects the scene's snippet must hold).
pub fn union(materials: &[MaterialEffects]) -> Effects {
    materials
        .iter()
        .fold(Effects::default(), |acc, m| acc.union(&m.effects))
}

/// The `CurvLightingParams` values a material uses with a snippet holding `snippet` effects:
/// its own parameters for the effects it calls for, neutral ones for the others. `None` for
/// an effect the snippet does not hold.
pub fn params_for(material: &Effects, snippet: &Effects) -> Effects {
    Effects {
        diffuse_gain: snippet
            .diffuse_gain
            .map(|_| material.diffuse_gain.unwrap_or(NEUTRAL_DIFFUSE_GAIN)),
        ambient_attenuation: snippet.ambient_attenuation.map(|_| {
            material
                .ambient_attenuation
                .unwrap_or(NEUTRAL_AMBIENT_ATTENUATION)
        }),
    }
}

/// Header lines for the snippet: per material, what it calls for and the `CurvLightingParams`
/// to set. Names are escaped to printable ASCII so the comment stays one valid line.
pub fn notes(source: &str, materials: &[MaterialEffects], snippet: &Effects) -> Vec<String> {
    let mut out = vec![format!(
        "Scene {}: {} material(s); per material, the CurvLightingParams to use:",
        escape(source),
        materials.len()
    )];
    for m in materials {
        let label = match &m.name {
            Some(n) => format!("material {} '{}'", m.index, escape(n)),
            None => format!("material {}", m.index),
        };
        let mut calls = Vec::new();
        if m.effects.diffuse_gain.is_some() {
            calls.push("diffuse gain");
        }
        if m.effects.ambient_attenuation.is_some() {
            calls.push("ambient attenuation");
        }
        if calls.is_empty() {
            out.push(format!(
                "  {label}: no curvature effect; standard model{}",
                if snippet.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", fields(&params_for(&m.effects, snippet)))
                }
            ));
        } else {
            out.push(format!(
                "  {label}: {}; {}",
                calls.join(" + "),
                fields(&params_for(&m.effects, snippet))
            ));
        }
    }
    out
}

fn fields(p: &Effects) -> String {
    let mut f = Vec::new();
    if let Some(g) = p.diffuse_gain {
        f.push(format!(
            "alpha = {}, mu = {}, sigma = {}",
            g.alpha, g.mu, g.sigma
        ));
    }
    if let Some(a) = p.ambient_attenuation {
        f.push(format!("lambda = {}, gamma = {}", a.lambda, a.gamma));
    }
    f.join(", ")
}

/// Printable ASCII only: anything else as `\u{..}`.
fn escape(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c == ' ' || c.is_ascii_graphic() {
                c.to_string()
            } else {
                format!("\\u{{{:x}}}", c as u32)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn scene() -> Value {
        json!({"materials": [
            {"name": "snow", "extras": {"curvature_lighting": {
                "diffuse_gain": {"alpha": 0.8, "mu": -1.5, "sigma": 2.0},
                "ambient_attenuation": {"lambda": 0.2, "gamma": 1.5}}}},
            {"name": "rock\nline", "extras": {"curvature_lighting": {
                "diffuse_gain": {"alpha": 0.3, "mu": 0.0, "sigma": 1.0}}, "other": 7}},
            {"pbrMetallicRoughness": {}}
        ]})
    }

    #[test]
    fn union_and_neutral_parameters_per_material() {
        let m = material_effects(&scene()).unwrap();
        assert_eq!(m.len(), 3);
        let u = union(&m);
        assert_eq!(u.diffuse_gain.unwrap().alpha, 0.8);
        assert_eq!(u.ambient_attenuation.unwrap().lambda, 0.2);
        let rock = params_for(&m[1].effects, &u);
        assert_eq!(rock.diffuse_gain.unwrap().alpha, 0.3);
        assert_eq!(rock.ambient_attenuation, Some(NEUTRAL_AMBIENT_ATTENUATION));
        let plain = params_for(&m[2].effects, &u);
        assert_eq!(plain.diffuse_gain, Some(NEUTRAL_DIFFUSE_GAIN));
        let n = notes("a.glb", &m, &u);
        assert_eq!(n.len(), 4);
        assert!(
            n[2].contains("'rock\\u{a}line'") && n[2].contains("lambda = 0"),
            "{}",
            n[2]
        );
        assert!(n.iter().all(|l| !l.contains('\n')));
        assert!(n[3].contains("no curvature effect"));
    }

    #[test]
    fn bad_material_is_named() {
        let bad = json!({"materials": [{}, {"name": "ice", "extras": {"curvature_lighting":
            {"ambient_attenuation": {"lambda": 0.2, "gamma": -1}}}}]});
        let e = material_effects(&bad).unwrap_err().to_string();
        assert!(
            e.starts_with("material 1 ('ice'): ") && e.contains("gamma"),
            "{e}"
        );
        assert!(material_effects(&json!({})).unwrap().is_empty());
        assert!(material_effects(&json!({"materials": 3})).is_err());
    }
}
