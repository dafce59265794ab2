//! Verifying a record against the document's data: the bake found by its attribute names,
//! each entry's accessor checked for the layout and value range the record's pack predicts.

use super::{BakeRecord, RecordState};
use crate::gltf::accessor::{self, FLOAT};
use crate::gltf::pack::{stored_range, Encoding, Pack};
use crate::gltf::Document;
use serde_json::Value;

/// One attribute entry a record names, found through its name (never through the recorded
/// index alone) and verified against the data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordEntry {
    /// `None`: `attributes`; `Some(t)`: `targets[t]`.
    pub target: Option<usize>,
    pub name: String,
    pub accessor: usize,
    /// Float components per element (1 SCALAR, 2 VEC2, 3/4 colour).
    pub components: usize,
}

/// A primitive's record checked against its data.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordStatus {
    /// No record.
    Absent,
    /// A record that no longer describes the data (why): ignored, and reported.
    Stale(String),
    /// The record and the entries of it that the data confirms (the main attribute first).
    Verified(Box<BakeRecord>, Vec<RecordEntry>),
}

impl BakeRecord {
    /// Checks primitive `pj`'s record against the document's data. The bake is identified by
    /// its attribute name: `attributes[record.attribute]` must be a float accessor of the pack
    /// mode's type with POSITION's count, whose values (decoded, in the packed channel) span
    /// exactly the recorded range; the principal and morph-delta entries are found by name too
    /// and kept when their type and count match. The recorded accessor indices are never used:
    /// tools that rewrite a glTF renumber accessors. Cost: one decode per entry.
    pub fn check(doc: &Document, pj: &Value) -> RecordStatus {
        BakeRecord::check_cached(doc, pj, &mut DecodeCache::new())
    }

    /// [`BakeRecord::check`] reusing the decodes of earlier checks (`cache`).
    pub fn check_cached(doc: &Document, pj: &Value, cache: &mut DecodeCache) -> RecordStatus {
        let rec = match BakeRecord::read(pj) {
            RecordState::Absent => return RecordStatus::Absent,
            RecordState::Invalid(why) => {
                return RecordStatus::Stale(format!("not a curvbake record ({why})"))
            }
            RecordState::Present(r) => *r,
        };
        match rec.verify(doc, pj, cache) {
            Ok(entries) => RecordStatus::Verified(Box::new(rec), entries),
            Err(why) => RecordStatus::Stale(why),
        }
    }

    fn verify(
        &self,
        doc: &Document,
        pj: &Value,
        cache: &mut DecodeCache,
    ) -> Result<Vec<RecordEntry>, String> {
        let pack: Pack = self
            .pack
            .parse()
            .map_err(|_| format!("unknown pack '{}'", self.pack))?;
        if pack.semantic(&self.attribute) != self.attribute
            || (pack == Pack::Custom
                && crate::gltf::pack::check_custom_name(&self.attribute).is_err())
        {
            return Err(format!(
                "pack {} cannot write {}",
                self.pack, self.attribute
            ));
        }
        let n = attribute_index(pj, None, "POSITION")
            .and_then(|a| accessor::layout(doc, a).ok())
            .map(|l| l.count)
            .ok_or("POSITION is missing or unreadable")?;
        let main = attribute_index(pj, None, &self.attribute)
            .ok_or_else(|| format!("{} is missing", self.attribute))?;
        // What the packed channel must span, as stored.
        let layout = pack.layout();
        let (comps, channel) = (layout.components, layout.channel);
        let enc = self.encoding.as_ref().map(|e| Encoding {
            scale: e.scale,
            offset: e.offset,
        });
        let expect = stored_range(&layout, (self.range.min, self.range.max), enc)
            .ok_or("a colour record without its encoding")?;
        let (components, lo, hi) = float_data(doc, cache, (main, n), comps, channel)
            .map_err(|why| format!("{} (accessor {main}) {why}", self.attribute))?;
        if (lo, hi) != expect {
            return Err(format!(
                "{} (accessor {main}) holds [{lo}, {hi}] where the record says [{}, {}]",
                self.attribute, expect.0, expect.1
            ));
        }
        let mut out = vec![RecordEntry {
            target: None,
            name: self.attribute.clone(),
            accessor: main,
            components,
        }];
        let mut extra = |target: Option<usize>, name: &str, comps: &[usize]| {
            if let Some(a) = attribute_index(pj, target, name) {
                if let Ok((components, _, _)) = float_data(doc, cache, (a, n), comps, 0) {
                    out.push(RecordEntry {
                        target,
                        name: name.to_string(),
                        accessor: a,
                        components,
                    });
                }
            }
        };
        // The principal attribute is always `<custom name>_PRINCIPAL`: never a standard one.
        if let Some(p) = self.principal.as_ref().filter(|p| {
            p.attribute.ends_with("_PRINCIPAL")
                && crate::gltf::pack::check_custom_name(&p.attribute).is_ok()
        }) {
            extra(None, &p.attribute, &[2]);
        }
        // `portable`'s COLOR_1 beside the float values.
        if let Some(c) = self
            .companion
            .as_ref()
            .filter(|c| Some(c.attribute.as_str()) == layout.companion)
        {
            extra(None, &c.attribute, &[3]);
        }
        for m in self.morph_targets.iter().flatten() {
            extra(Some(m.target), &self.attribute, &comps[..1]);
        }
        // The white COLOR_0 beside COLOR_1: ours only while it is the recorded, all-white one.
        if let Some(c) = self.neutral_color_0.filter(|_| layout.scale_free) {
            let white = attribute_index(pj, None, "COLOR_0") == Some(c)
                && float_data(doc, cache, (c, n), &[3], 0)
                    .is_ok_and(|(_, lo, hi)| (lo, hi) == (1.0, 1.0));
            if white {
                out.push(RecordEntry {
                    target: None,
                    name: "COLOR_0".into(),
                    accessor: c,
                    components: 3,
                });
            }
        }
        Ok(out)
    }
}

/// `attributes[name]` (or `targets[t][name]`) of primitive `pj` as an index.
pub(super) fn attribute_index(pj: &Value, target: Option<usize>, name: &str) -> Option<usize> {
    let obj = match target {
        None => pj.get("attributes"),
        Some(t) => pj.get("targets").and_then(|ts| ts.get(t)),
    };
    obj?.get(name)?.as_u64().map(|a| a as usize)
}

/// Per accessor: (components, (min, max) of each component) once decoded, or why it is not
/// a float accessor curvbake could have written. Primitives sharing an accessor decode it once.
pub type DecodeCache = std::collections::HashMap<usize, Result<(usize, Vec<(f64, f64)>), String>>;

/// Checks accessor `a` is what curvbake writes (float, not normalized, not sparse, `n`
/// elements of one of `comps` components) and returns (components, min, max of `channel`).
/// The layout is checked before anything is decoded, so the decode is bounded by `n`.
fn float_data(
    doc: &Document,
    cache: &mut DecodeCache,
    (a, n): (usize, usize),
    comps: &[usize],
    channel: usize,
) -> Result<(usize, f64, f64), String> {
    let j = doc.array("accessors").get(a).ok_or("does not exist")?;
    if j.get("sparse").is_some() {
        return Err("is sparse".into());
    }
    let l = accessor::layout(doc, a).map_err(|e| format!("cannot be read: {e}"))?;
    if l.component_type != FLOAT || l.normalized {
        return Err(format!(
            "is {}{}, not float",
            accessor::component_name(l.component_type),
            if l.normalized { " normalized" } else { "" }
        ));
    }
    if !comps.contains(&l.components) || l.count != n {
        let kinds: Vec<&str> = comps
            .iter()
            .map(|&c| ["", "SCALAR", "VEC2", "VEC3", "VEC4"][c.min(4)])
            .collect();
        return Err(format!(
            "is {} x {}, not {} x {n} (POSITION's count)",
            l.kind,
            l.count,
            kinds.join(" or ")
        ));
    }
    let ranges = cache
        .entry(a)
        .or_insert_with(|| {
            let d = accessor::decode(doc, a).map_err(|e| format!("cannot be decoded: {e}"))?;
            let c = d.layout.components;
            let mut r = vec![(f64::INFINITY, f64::NEG_INFINITY); c];
            for e in d.values.chunks_exact(c) {
                for (k, &v) in e.iter().enumerate() {
                    r[k] = (r[k].0.min(v), r[k].1.max(v));
                }
            }
            Ok((c, r))
        })
        .clone()?;
    let (lo, hi) = ranges
        .1
        .get(channel)
        .copied()
        .ok_or("has no such channel")?;
    Ok((ranges.0, lo, hi))
}
