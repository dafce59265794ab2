//! Typed access to glTF JSON fields, with errors that name the field (the caller adds the
//! object: "accessor 3", "mesh 0 primitive 1"). The one home for these helpers.

use crate::{bail, Result};
use serde_json::Value;

/// `v[key]` as an array slice, or empty when absent or not an array.
pub fn array<'a>(v: &'a Value, key: &str) -> &'a [Value] {
    v.get(key)
        .and_then(Value::as_array)
        .map(Vec::as_slice)
        .unwrap_or(&[])
}

/// Usize from a JSON integer field, with a clear error when missing or not a non-negative int.
pub fn usize_field(v: &Value, key: &str) -> Result<usize> {
    match v.get(key) {
        Some(x) => x
            .as_u64()
            .filter(|&n| n <= usize::MAX as u64)
            .map(|n| n as usize)
            .ok_or_else(|| {
                crate::Error::new(format!("'{key}' must be a non-negative integer, got {x}"))
            }),
        None => bail!("'{key}' is missing"),
    }
}

/// Like [`usize_field`] but `default` when absent.
pub fn usize_field_or(v: &Value, key: &str, default: usize) -> Result<usize> {
    if v.get(key).is_none() {
        Ok(default)
    } else {
        usize_field(v, key)
    }
}

/// `v[key]` as an index when present; an error when present but not a non-negative integer.
pub fn opt_index(v: &Value, key: &str) -> Result<Option<usize>> {
    match v.get(key) {
        None => Ok(None),
        Some(x) => x
            .as_u64()
            .map(|n| Some(n as usize))
            .ok_or_else(|| crate::Error::new(format!("'{key}' must be an index, got {x}"))),
    }
}
