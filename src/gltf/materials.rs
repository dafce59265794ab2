//! Writing effects into materials' `extras.curvature_lighting` (other extras keys kept). The
//! effect model lives in [`crate::shading::effects`]; reading which effects each material
//! calls for is [`crate::shading::scene::material_effects`].

use crate::lighting::calibrate::calibrated_radius;
use crate::shading::effects::{Effects, EXTRAS_KEY};
use crate::{bail, Context, Result};
use serde_json::{Map, Value};

/// Resolves `--material` selectors (an index, or an exact name) to material indices.
///
/// Every selector must match at least one material; a name matching several selects all of
/// them. No selector selects every material (an asset without materials is then an error,
/// since a primitive without a material cannot carry extras: [`add_default`] first gives
/// those primitives one).
pub fn select(json: &Value, selectors: &[String]) -> Result<Vec<usize>> {
    let mats = super::array(json, "materials");
    if selectors.is_empty() {
        if mats.is_empty() {
            bail!("the asset has no materials to set effects on");
        }
        return Ok((0..mats.len()).collect());
    }
    let mut out = Vec::new();
    for s in selectors {
        let found: Vec<usize> = match s.parse::<usize>() {
            Ok(i) if i < mats.len() => vec![i],
            Ok(i) => bail!("--material {i}: the asset has {} materials", mats.len()),
            Err(_) => mats
                .iter()
                .enumerate()
                .filter(|(_, m)| m.get("name").and_then(Value::as_str) == Some(s.as_str()))
                .map(|(i, _)| i)
                .collect(),
        };
        if found.is_empty() {
            bail!("--material '{s}': no material has that name");
        }
        out.extend(found);
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Name of the material [`add_default`] adds.
pub const ADDED_MATERIAL_NAME: &str = "curvbake default material";

/// Gives every triangle primitive without a material one added material, the glTF default
/// material made explicit (no properties: white, metallic 1, roughness 1; the look is
/// unchanged), so effects have a material to live on, as the OBJ import's shared default.
/// Returns its index, or `None` when every such primitive has a material (nothing is added).
/// The material's `extras.curvbake_added` says why it is there.
pub fn add_default(json: &mut Value) -> Result<Option<usize>> {
    let unassigned = |p: &Value| {
        p.get("material").is_none()
            && p.get("mode").map_or(Some(true), |m| {
                m.as_u64().map(super::geometry::is_triangle_mode)
            }) == Some(true)
    };
    let any = super::array(json, "meshes")
        .iter()
        .any(|m| super::array(m, "primitives").iter().any(unassigned));
    if !any {
        return Ok(None);
    }
    let Some(root) = json.as_object_mut() else {
        bail!("the glTF JSON is not an object");
    };
    let mats = root
        .entry("materials")
        .or_insert_with(|| Value::Array(Vec::new()));
    let Some(mats) = mats.as_array_mut() else {
        bail!("'materials' is not an array");
    };
    let index = mats.len();
    mats.push(serde_json::json!({
        "name": ADDED_MATERIAL_NAME,
        "extras": {"curvbake_added": "added by curvbake for the primitives that had no material (the glTF default material, made explicit), so they can carry curvature_lighting"}
    }));
    for mesh in root
        .get_mut("meshes")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        let prims = mesh.get_mut("primitives").and_then(Value::as_array_mut);
        for p in prims.into_iter().flatten() {
            if unassigned(p) {
                if let Some(p) = p.as_object_mut() {
                    p.insert("material".into(), Value::from(index));
                }
            }
        }
    }
    Ok(Some(index))
}

/// Sets `extras.curvature_lighting` of material `index` to `effects` (replacing that key only).
///
/// A material whose `extras` exists but is not an object cannot take the key: error.
pub fn set_effects(json: &mut Value, index: usize, effects: &Effects) -> Result<()> {
    set_lighting(json, index, effects.to_json())
}

/// Sets `extras.curvature_lighting` of material `index` to `value` (an object already
/// validated by [`Effects::from_json`]), replacing that key only.
pub fn set_lighting(json: &mut Value, index: usize, value: Value) -> Result<()> {
    let Some(mat) = json
        .get_mut("materials")
        .and_then(|m| m.get_mut(index))
        .and_then(Value::as_object_mut)
    else {
        bail!("material {index} does not exist or is not an object")
    };
    let extras = mat
        .entry("extras")
        .or_insert_with(|| Value::Object(Map::new()));
    let Some(extras) = extras.as_object_mut() else {
        bail!("material {index}: 'extras' is not an object, cannot add '{EXTRAS_KEY}'")
    };
    extras.insert(EXTRAS_KEY.into(), value);
    Ok(())
}

/// Applies a profile file: either `{"materials": {"NAME_OR_INDEX": {effects...}, ...}}` or a
/// bare effects object (`{"diffuse_gain": {...}, ...}`) applied to `selectors` (all materials
/// when empty). Returns the materials changed.
pub fn apply_profile(
    json: &mut Value,
    profile: &Value,
    selectors: &[String],
) -> Result<Vec<usize>> {
    let mut changed = Vec::new();
    match profile.get("materials") {
        Some(Value::Object(map)) => {
            for (sel, eff) in map {
                let e =
                    Effects::from_json(eff).with_context(|| format!("profile material '{sel}'"))?;
                calibrated_radius(eff).with_context(|| format!("profile material '{sel}'"))?;
                for i in select(json, std::slice::from_ref(sel))? {
                    set_lighting(json, i, e.to_json_from(eff))?;
                    changed.push(i);
                }
            }
        }
        Some(_) => bail!("profile 'materials' must be an object of material name/index -> effects"),
        None => {
            let e = Effects::from_json(profile).context("profile")?;
            calibrated_radius(profile).context("profile")?;
            for i in select(json, selectors)? {
                set_lighting(json, i, e.to_json_from(profile))?;
                changed.push(i);
            }
        }
    }
    changed.sort_unstable();
    changed.dedup();
    Ok(changed)
}
