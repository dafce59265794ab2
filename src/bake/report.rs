//! What a bake did, per primitive: counts, fallbacks, value percentiles and stage timings;
//! [`Report::to_json`] is the `--report` file.

use crate::curvature::{Fallback, Quality};
use crate::gltf::nodes;
use serde_json::{json, Map, Value};

/// Summary statistics of baked values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// 1st percentile (nearest rank).
    pub p1: f64,
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
}

impl Stats {
    /// Nearest-rank percentiles of `v` (empty -> all zero), in the total order of f64.
    /// Selection, not a sort: each rank (ascending) is selected within what lies above the
    /// previous one; the k-th element of a total order is one value, so this equals indexing
    /// the sorted copy. Cost: O(n) expected, one copy of `v`.
    pub fn of(v: &[f64]) -> Stats {
        if v.is_empty() {
            return Stats::default();
        }
        let mut s = v.to_vec();
        let last = s.len() - 1;
        let rank = |q: f64| (((q / 100.0) * last as f64).round() as usize).min(last);
        let ranks = [
            0,
            rank(1.0),
            rank(5.0),
            rank(50.0),
            rank(95.0),
            rank(99.0),
            last,
        ];
        let mut at = [0.0f64; 7];
        let mut lo = 0;
        for (k, &r) in ranks.iter().enumerate() {
            // Ranks ascend, so rank r lies in s[lo..] once everything below lo is settled.
            let (_, x, _) = s[lo..].select_nth_unstable_by(r - lo, f64::total_cmp);
            at[k] = *x;
            lo = r;
        }
        Stats {
            min: at[0],
            max: at[6],
            p1: at[1],
            p5: at[2],
            p50: at[3],
            p95: at[4],
            p99: at[5],
        }
    }
    fn to_json(self) -> Value {
        json!({"min": self.min, "max": self.max, "p1": self.p1, "p5": self.p5, "p50": self.p50, "p95": self.p95, "p99": self.p99})
    }
}

/// Seconds spent per stage (for the group a primitive was baked in).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Reading the group's accessors into f64 arrays.
    pub decode: f64,
    /// Welding by position (and the spatial renumbering, when it ran).
    pub weld: f64,
    /// The curvature estimate on the welded mesh.
    pub estimate: f64,
    /// Morph-target curvature deltas.
    pub morph: f64,
    /// Encoding the values and appending the accessors.
    pub write: f64,
}

/// What happened to one primitive.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimitiveReport {
    /// Index of the mesh in `meshes`.
    pub mesh: usize,
    /// Index of the primitive in the mesh.
    pub primitive: usize,
    /// The mesh's `name`, if it has one.
    pub mesh_name: Option<String>,
    /// `None` when baked, else why it was skipped.
    pub skipped: Option<String>,
    /// Index of the group (primitives welded together); shared by its members.
    pub group: Option<usize>,
    /// Vertex count of this primitive (its POSITION accessor's count).
    pub vertices: usize,
    /// Welded vertex count of the whole group.
    pub welded_vertices: usize,
    /// (fallback kind, count) over this primitive's vertices; only non-zero kinds.
    pub fallbacks: Vec<(String, usize)>,
    /// Statistics of the values baked for this primitive.
    pub stats: Stats,
    /// Seconds per stage of the primitive's group.
    pub timings: Timings,
    /// The accessor the values were written to (`None` when skipped).
    pub accessor: Option<usize>,
    /// `--preset auto`: what it measured and chose (the record's `auto`).
    pub auto: Option<super::record::AutoRecord>,
    /// The scale method's length scale (the record's `scale`).
    pub scale: Option<super::record::ScaleRecord>,
    /// The group's welded vertices were renumbered in a spatial order for the estimate
    /// (`mesh::order`): `"vertex_order": "spatial"` in the JSON, else `"input"`.
    pub reordered: bool,
}

/// The bake report (`--report FILE.json` writes [`Report::to_json`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// One entry per primitive of the document, in mesh then primitive order.
    pub primitives: Vec<PrimitiveReport>,
    /// Nodes that scale a mesh non-uniformly (its curvature is then baked in mesh units).
    pub non_uniform_instances: Vec<nodes::NonUniformInstance>,
    /// True when some material called for effects, so only those primitives were baked.
    pub effects_filter: bool,
    /// Things worth knowing that need no action (printed as notes).
    pub notes: Vec<String>,
    /// Things the user must know (e.g. a mesh baked in mesh units because its instances
    /// disagree on its scale); printed as warnings even without -v.
    pub warnings: Vec<String>,
    /// Per group: the factor the values were multiplied by (`--normalize`).
    pub normalization_factor: Vec<f64>,
}

impl Report {
    /// How many primitives were baked (not skipped).
    pub fn baked(&self) -> usize {
        self.primitives
            .iter()
            .filter(|p| p.skipped.is_none())
            .count()
    }

    /// The report as JSON (schema: `docs/output-format.md`, "Report").
    pub fn to_json(&self) -> Value {
        let prims: Vec<Value> = self
            .primitives
            .iter()
            .map(|p| {
                let mut m = Map::new();
                m.insert("mesh".into(), json!(p.mesh));
                m.insert("primitive".into(), json!(p.primitive));
                m.insert("mesh_name".into(), json!(p.mesh_name));
                match &p.skipped {
                    Some(r) => {
                        m.insert("status".into(), json!("skipped"));
                        m.insert("reason".into(), json!(r));
                    }
                    None => {
                        m.insert("status".into(), json!("baked"));
                        m.insert("group".into(), json!(p.group));
                        m.insert("accessor".into(), json!(p.accessor));
                        m.insert("vertices".into(), json!(p.vertices));
                        m.insert("welded_vertices".into(), json!(p.welded_vertices));
                        m.insert(
                            "vertex_order".into(),
                            json!(if p.reordered { "spatial" } else { "input" }),
                        );
                        let fb: Map<String, Value> = p.fallbacks.iter().map(|(k, n)| (k.clone(), json!(n))).collect();
                        m.insert("fallbacks".into(), Value::Object(fb));
                        m.insert("values".into(), p.stats.to_json());
                        if let Some(a) = &p.auto {
                            m.insert("auto".into(), serde_json::to_value(a).expect("finite"));
                        }
                        if let Some(s) = &p.scale {
                            m.insert("scale".into(), serde_json::to_value(s).expect("finite"));
                        }
                        let t = p.timings;
                        m.insert(
                            "seconds".into(),
                            json!({"decode": t.decode, "weld": t.weld, "estimate": t.estimate, "morph": t.morph, "write": t.write}),
                        );
                    }
                }
                Value::Object(m)
            })
            .collect();
        json!({
            "baked": self.baked(),
            "skipped": self.primitives.len() - self.baked(),
            "effects_filter": self.effects_filter,
            "primitives": prims,
            "non_uniform_scale": self.non_uniform_instances.iter().map(|n| json!({"node": n.node, "mesh": n.mesh, "scale": n.scale})).collect::<Vec<_>>(),
            "notes": self.notes,
            "warnings": self.warnings,
        })
    }
}

fn fallback_name(f: Fallback) -> &'static str {
    match f {
        Fallback::None => "none",
        Fallback::TooFewPoints => "too_few_points",
        Fallback::Degenerate => "degenerate",
        Fallback::Isolated => "isolated",
        Fallback::Boundary => "boundary",
    }
}

/// (fallback kind, count) over the vertices whose welded indices are `remap`, non-zero kinds
/// only, sorted by name.
pub(super) fn fallback_counts(quality: &[Quality], remap: &[u32]) -> Vec<(String, usize)> {
    let mut fb: Vec<(String, usize)> = Vec::new();
    for &w in remap {
        let f = quality[w as usize].fallback;
        if f != Fallback::None {
            let name = fallback_name(f);
            match fb.iter_mut().find(|(k, _)| k == name) {
                Some((_, n)) => *n += 1,
                None => fb.push((name.to_string(), 1)),
            }
        }
    }
    fb.sort();
    fb
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sorting definition `Stats::of` replaced: the reference for its values.
    fn sorted_stats(v: &[f64]) -> [f64; 7] {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let p =
            |q: f64| s[(((q / 100.0) * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)];
        [
            s[0],
            p(1.0),
            p(5.0),
            p(50.0),
            p(95.0),
            p(99.0),
            s[s.len() - 1],
        ]
    }

    #[test]
    fn selected_percentiles_equal_the_sorted_ones_bit_for_bit() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for n in [1usize, 2, 3, 7, 100, 101, 1000, 12_345] {
            let v: Vec<f64> = (0..n)
                .map(|i| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    match i % 5 {
                        0 => -0.0,
                        1 => 0.0,
                        2 => (x % 17) as f64, // many ties
                        _ => (x as f64 / u64::MAX as f64) * 2.0 - 1.0,
                    }
                })
                .collect();
            let s = Stats::of(&v);
            let got = [s.min, s.p1, s.p5, s.p50, s.p95, s.p99, s.max];
            let want = sorted_stats(&v);
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "n {n}");
        }
    }
}
