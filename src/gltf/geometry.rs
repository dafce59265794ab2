//! Primitive topology -> triangle list, for the three triangle modes of glTF.

use crate::par::first_where;
use crate::{bail, Result};
use rayon::prelude::*;

pub const POINTS: u64 = 0;
pub const LINES: u64 = 1;
pub const LINE_LOOP: u64 = 2;
pub const LINE_STRIP: u64 = 3;
pub const TRIANGLES: u64 = 4;
pub const TRIANGLE_STRIP: u64 = 5;
pub const TRIANGLE_FAN: u64 = 6;

/// Name of a primitive mode for reports and tables.
pub fn mode_name(mode: u64) -> &'static str {
    match mode {
        POINTS => "POINTS",
        LINES => "LINES",
        LINE_LOOP => "LINE_LOOP",
        LINE_STRIP => "LINE_STRIP",
        TRIANGLES => "TRIANGLES",
        TRIANGLE_STRIP => "TRIANGLE_STRIP",
        TRIANGLE_FAN => "TRIANGLE_FAN",
        _ => "unknown",
    }
}

/// True for TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN.
pub fn is_triangle_mode(mode: u64) -> bool {
    matches!(mode, TRIANGLES | TRIANGLE_STRIP | TRIANGLE_FAN)
}

/// Expands a triangle-mode primitive to triangles (glTF 2.0 section 3.7.2.1 formulas).
///
/// `indices` is the index accessor's data or `None` for non-indexed drawing (vertices
/// `0..vertex_count` in order). Every index must be `< vertex_count`; the error gives the
/// first offender's position. A trailing incomplete triangle (count not a multiple of 3 in
/// TRIANGLES mode) is ignored, as renderers do. Strip/fan orientation alternation follows the
/// spec, so winding matches what an engine draws. Cost: O(index count).
pub fn triangles(mode: u64, indices: Option<&[u32]>, vertex_count: usize) -> Result<Vec<[u32; 3]>> {
    if !is_triangle_mode(mode) {
        bail!("mode {} ({mode}) is not a triangle mode", mode_name(mode));
    }
    if vertex_count > u32::MAX as usize {
        bail!("{vertex_count} vertices exceed the u32 index range");
    }
    let seq: Vec<u32>;
    let v: &[u32] = match indices {
        Some(ix) => {
            if let Some(pos) = first_where(ix, |&i| i as usize >= vertex_count) {
                bail!(
                    "index {} at position {pos} is out of range ({vertex_count} vertices)",
                    ix[pos]
                );
            }
            ix
        }
        None => {
            seq = (0..vertex_count as u32).collect();
            &seq
        }
    };
    let n = v.len();
    let mut out = Vec::new();
    match mode {
        TRIANGLES => {
            out = v
                .par_chunks_exact(3)
                .with_min_len(1 << 14)
                .map(|t| [t[0], t[1], t[2]])
                .collect();
        }
        TRIANGLE_STRIP => {
            for i in 0..n.saturating_sub(2) {
                let odd = i % 2;
                out.push([v[i], v[i + 1 + odd], v[i + 2 - odd]]);
            }
        }
        _ => {
            for i in 0..n.saturating_sub(2) {
                out.push([v[i + 1], v[i + 2], v[0]]);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_follow_the_spec_winding() {
        let strip = triangles(TRIANGLE_STRIP, None, 5).unwrap();
        assert_eq!(strip, vec![[0, 1, 2], [1, 3, 2], [2, 3, 4]]);
        let fan = triangles(TRIANGLE_FAN, Some(&[7, 1, 2, 3]), 8).unwrap();
        assert_eq!(fan, vec![[1, 2, 7], [2, 3, 7]]);
        assert_eq!(
            triangles(TRIANGLES, Some(&[0, 1, 2, 0]), 3).unwrap(),
            vec![[0, 1, 2]]
        );
        let e = triangles(TRIANGLES, Some(&[0, 1, 9]), 3)
            .unwrap_err()
            .to_string();
        assert!(e.contains("index 9 at position 2"), "{e}");
        assert!(triangles(LINES, None, 2).is_err());
    }
}
