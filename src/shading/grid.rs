//! Batch evaluation of the f64 [`model`] at given inputs, as JSON: the reference
//! values external checks of a snippet port (e.g. the GPU tests in tests/python) compare with,
//! so that no second copy of the model exists. `curvbake shader --eval-grid FILE.json`.
//!
//! Input: an object with any of these keys, each an array of rows of finite numbers:
//! - `"diffuse_gain"`: `[c, alpha, mu, sigma]`
//! - `"ambient_attenuation"`: `[c, lambda, gamma]`
//! - `"from_baked"`: `[h, scale]`
//! - `"shade"`: `[c, n.xyz, l.xyz, ambient.rgb, diffuse.rgb, specular.rgb, alpha, mu, sigma,
//!   lambda, gamma]` (21 numbers; both effects)
//! - `"standard"`: `[n.xyz, l.xyz, ambient.rgb, diffuse.rgb, specular.rgb]` (15 numbers)
//! - `"map_decode"`: `[r, g, k0, k1, k2]` (a curvature map texel's red and green, the map's
//!   coefficients: [`model::map_decode`])
//!
//! Output: the same keys, each an array with one result per row (a number, or `[r, g, b]`).

use super::effects::{AmbientAttenuation, DiffuseGain, Effects};
use super::model;
use crate::{bail, Result};
use serde_json::{Map, Value};

/// Evaluates every row of `input` (format in the module docs). Errors name the key, the row
/// and what is wrong; unknown keys are errors. Cost: O(rows).
pub fn evaluate(input: &Value) -> Result<Value> {
    let Some(obj) = input.as_object() else {
        bail!("the grid must be a JSON object of arrays of rows");
    };
    let mut out = Map::new();
    for (key, rows) in obj {
        let arity = match key.as_str() {
            "diffuse_gain" => 4,
            "ambient_attenuation" => 3,
            "from_baked" => 2,
            "shade" => 21,
            "standard" => 15,
            "map_decode" => 5,
            other => bail!(
                "unknown grid key '{other}' (expected diffuse_gain, ambient_attenuation, \
                 from_baked, shade, standard or map_decode)"
            ),
        };
        let Some(rows) = rows.as_array() else {
            bail!("'{key}' must be an array of rows");
        };
        let mut results = Vec::with_capacity(rows.len());
        for (i, row) in rows.iter().enumerate() {
            let r = numbers(row, arity).map_err(|e| e.context(format!("'{key}' row {i}")))?;
            results.push(match key.as_str() {
                "diffuse_gain" => Value::from(model::diffuse_gain(r[0], r[1], r[2], r[3])),
                "ambient_attenuation" => Value::from(model::ambient_attenuation(r[0], r[1], r[2])),
                "from_baked" => Value::from(model::curv_from_baked(r[0], r[1])),
                "map_decode" => Value::from(model::map_decode([r[0], r[1]], [r[2], r[3], r[4]])),
                "shade" => {
                    let effects = Effects {
                        diffuse_gain: Some(DiffuseGain {
                            alpha: r[16],
                            mu: r[17],
                            sigma: r[18],
                        }),
                        ambient_attenuation: Some(AmbientAttenuation {
                            lambda: r[19],
                            gamma: r[20],
                        }),
                    };
                    let v = |at: usize| [r[at], r[at + 1], r[at + 2]];
                    rgb(model::shade(r[0], v(1), v(4), v(7), v(10), v(13), &effects))
                }
                _ => {
                    let v = |at: usize| [r[at], r[at + 1], r[at + 2]];
                    rgb(model::standard(v(0), v(3), v(6), v(9), v(12)))
                }
            });
        }
        out.insert(key.clone(), Value::Array(results));
    }
    Ok(Value::Object(out))
}

fn rgb(c: [f64; 3]) -> Value {
    Value::Array(c.iter().map(|&x| Value::from(x)).collect())
}

/// The row as exactly `arity` finite numbers.
fn numbers(row: &Value, arity: usize) -> Result<Vec<f64>> {
    let Some(items) = row.as_array() else {
        bail!("must be an array of {arity} numbers");
    };
    if items.len() != arity {
        bail!("has {} numbers, expected {arity}", items.len());
    }
    items
        .iter()
        .enumerate()
        .map(|(j, x)| match x.as_f64() {
            Some(v) if v.is_finite() => Ok(v),
            _ => bail!("item {j} is not a finite number: {x}"),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn evaluates_each_row_with_the_model() {
        let out = evaluate(&json!({
            "diffuse_gain": [[2.0, 0.75, -2.0, 4.0], [0.0, 0.5, -2.0, 4.0]],
            "ambient_attenuation": [[5.0, 0.1, 1.0]],
            "from_baked": [[0.5, 2.0]],
            "map_decode": [[0.75, 0.0, 4.0, 0.0, -2.0], [0.25, 0.5, -2.0, 2.0, 0.0]],
            "standard": [[0, 0, 1, 0, 0, 1, 0.1, 0.1, 0.1, 0.5, 0.5, 0.5, 0, 0, 0]],
        }))
        .unwrap();
        assert_eq!(out["diffuse_gain"][0], json!(1.75));
        assert_eq!(
            out["diffuse_gain"][1],
            json!(model::diffuse_gain(0.0, 0.5, -2.0, 4.0))
        );
        assert_eq!(out["ambient_attenuation"][0], json!(0.75));
        assert_eq!(out["from_baked"][0], json!(-1.0));
        assert_eq!(out["map_decode"], json!([1.0, 0.5]));
        assert_eq!(out["standard"][0], json!([0.6, 0.6, 0.6]));
    }

    #[test]
    fn bad_rows_are_named() {
        let e = evaluate(&json!({"from_baked": [[1.0, 2.0], [1.0]]})).unwrap_err();
        assert_eq!(
            e.to_string(),
            "'from_baked' row 1: has 1 numbers, expected 2"
        );
        let e = evaluate(&json!({"from_baked": [[1.0, "x"]]})).unwrap_err();
        assert!(e.to_string().contains("item 1 is not a finite number"));
        assert!(evaluate(&json!({"glow": []})).is_err());
        assert!(evaluate(&json!([1])).is_err());
    }
}
