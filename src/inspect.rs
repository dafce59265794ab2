//! What `curvbake inspect FILE` prints: meshes, primitives and attributes as tables, with the
//! value range of every attribute read from the data itself (not from the accessor's min/max),
//! and the bake record of curvature attributes (verified against the data; stale ones listed
//! apart).

use crate::bake::record::{AutoRecord, BakeRecord, RecordStatus};
use crate::curvature::Neighborhood;
use crate::gltf::{accessor, array, geometry, safety, Document};
use crate::{Context, Result};
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;

fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if x == x.trunc() && a < 1e9 {
        format!("{x}")
    } else if (1e-3..1e6).contains(&a) {
        format!("{x:.6}")
    } else {
        format!("{x:.4e}")
    }
}

fn fmt_vec(v: &[f64]) -> String {
    let s: Vec<String> = v.iter().map(|&x| fmt_num(x)).collect();
    if s.len() == 1 {
        s[0].clone()
    } else {
        format!("[{}]", s.join(", "))
    }
}

/// Longest cell shown; longer ones (names can be any length) are cut and end in an ellipsis.
const MAX_CELL_CHARS: usize = 120;

/// A cell as shown: control characters escaped, cut to [`MAX_CELL_CHARS`] with a trailing `…`.
fn cell_text(cell: &str) -> String {
    let s = crate::error::escape_controls(cell);
    if s.chars().count() <= MAX_CELL_CHARS {
        return s.into_owned();
    }
    let mut t: String = s.chars().take(MAX_CELL_CHARS - 1).collect();
    t.push('…');
    t
}

/// Lays out rows as left-aligned columns separated by two spaces (cells via [`cell_text`]).
fn table(out: &mut String, rows: &[Vec<String>]) {
    let rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.iter().map(|c| cell_text(c)).collect())
        .collect();
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in &rows {
        let mut line = String::new();
        for (c, cell) in r.iter().enumerate() {
            line.push_str(cell);
            if c + 1 < r.len() {
                // Padded by hand: format!'s width is limited to u16.
                let pad = widths[c] - cell.chars().count() + 2;
                line.extend(std::iter::repeat_n(' ', pad));
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
}

/// The inspect tables as text. Errors name the mesh/primitive/accessor that failed to decode.
pub fn render(doc: &Document) -> Result<String> {
    let j = &doc.json;
    let mut out = String::new();
    let gen = j
        .get("asset")
        .and_then(|a| a.get("generator"))
        .and_then(Value::as_str)
        .unwrap_or("-");
    let _ = writeln!(
        out,
        "{} ({:?}, generator: {})",
        cell_text(&doc.path.display().to_string()),
        doc.kind,
        cell_text(gen)
    );
    let count = |k: &str| array(j, k).len();
    let bytes: usize = doc.buffers.iter().map(Vec::len).sum();
    let _ = writeln!(
        out,
        "scenes {}  nodes {}  meshes {}  materials {}  accessors {}  bufferViews {}  buffers {} ({bytes} bytes)",
        count("scenes"), count("nodes"), count("meshes"), count("materials"), count("accessors"), count("bufferViews"), count("buffers")
    );
    for key in ["extensionsUsed", "extensionsRequired"] {
        let e: Vec<&str> = array(j, key).iter().filter_map(Value::as_str).collect();
        if !e.is_empty() {
            let _ = writeln!(out, "{key}: {}", cell_text(&e.join(", ")));
        }
    }

    let mut prim_rows = vec![header(&[
        "mesh", "prim", "name", "mode", "material", "vertices", "indices", "targets",
    ])];
    let mut attr_rows = vec![header(&[
        "mesh",
        "prim",
        "attribute",
        "accessor",
        "type",
        "component",
        "count",
        "min",
        "max",
    ])];
    let mut records = Vec::new();
    let mut autos = Vec::new();
    let mut ranges = Ranges::new(bytes);
    let mut stale = Vec::new();
    let mut decoded = crate::bake::record::DecodeCache::new();
    for (m, mesh) in array(j, "meshes").iter().enumerate() {
        let name = mesh.get("name").and_then(Value::as_str).unwrap_or("");
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            prim_rows.push(primitive_row(doc, m, p, name, pj));
            for (sem, acc) in attributes(pj) {
                let ctx = || format!("mesh {m} primitive {p} {sem}");
                let d = ranges.get(doc, acc).with_context(ctx)?;
                attr_rows.push(attribute_row(m, p, sem, acc, d));
            }
            match BakeRecord::check_cached(doc, pj, &mut decoded) {
                RecordStatus::Absent => {}
                RecordStatus::Verified(r, _) => {
                    records.push(record_row(m, p, &r));
                    if let Some(a) = &r.auto {
                        autos.push(auto_row(m, p, a));
                    }
                }
                RecordStatus::Stale(why) => stale.push(format!("mesh {m} prim {p}: {why}")),
            }
        }
    }
    out.push_str("\nprimitives\n");
    table(&mut out, &prim_rows);
    out.push_str("\nattributes (ranges read from the data)\n");
    table(&mut out, &attr_rows);
    let long = |rows: &[Vec<String>]| {
        rows.iter()
            .flatten()
            .any(|c| c.chars().count() > MAX_CELL_CHARS)
    };
    if long(&prim_rows) || long(&attr_rows) {
        let _ = writeln!(
            out,
            "(cells longer than {MAX_CELL_CHARS} characters are shortened, ending in …)"
        );
    }
    if !records.is_empty() {
        out.push_str("\ncurvature bakes (extras.curvbake)\n");
        let mut rows = vec![header(&[
            "mesh",
            "prim",
            "attribute",
            "pack",
            "method",
            "preset",
            "normalization",
            "factor",
            "range",
        ])];
        rows.extend(records);
        table(&mut out, &rows);
    }
    if !autos.is_empty() {
        out.push_str("\nauto preset: measured and chosen (extras.curvbake.auto)\n");
        let mut rows = vec![header(&[
            "mesh",
            "prim",
            "noise (edges)",
            "quartic noise",
            "class (coarse share)",
            "anisotropy",
            "degree",
            "neighbourhood",
            "smoothing",
            "quartic roughness",
            "overridden",
        ])];
        rows.extend(autos);
        table(&mut out, &rows);
    }
    if !stale.is_empty() {
        out.push_str("\nstale curvature records (extras.curvbake does not match the data; ignored, a re-bake replaces them)\n");
        for line in stale {
            out.push_str(&line);
            out.push('\n');
        }
    }
    Ok(out)
}

/// One row of the auto table: what `--preset auto` measured and chose.
fn auto_row(m: usize, p: usize, a: &AutoRecord) -> Vec<String> {
    let hood = match a.neighborhood {
        Some(Neighborhood::Rings(k)) => format!("{k} rings"),
        Some(Neighborhood::Radius(r)) => format!("ball {}", fmt_num(r)),
        Some(Neighborhood::RadiusEdges(x)) => format!("ball {} edges", fmt_num(x)),
        Some(Neighborhood::RadiusDiagonal(x)) => format!("ball {} x diagonal", fmt_num(x)),
        None => "-".into(),
    };
    let list = if a.overridden.is_empty() {
        "-".to_string()
    } else {
        a.overridden.join(",")
    };
    vec![
        m.to_string(),
        p.to_string(),
        fmt_num(a.noise),
        fmt_num(a.quartic_noise),
        format!(
            "{} ({})",
            match (a.coarse, a.clean) {
                (true, _) => "coarse",
                (false, true) => "clean",
                (false, false) => "noisy",
            },
            fmt_num(a.coarse_share)
        ),
        fmt_num(a.anisotropy),
        a.degree.to_string(),
        hood,
        format!("{} steps", a.smoothing),
        if a.roughness > 0.0 {
            fmt_num(a.roughness)
        } else {
            "-".into()
        },
        list,
    ]
}

fn header(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

/// mesh, prim, name, mode, material, vertices, indices, targets.
fn primitive_row(doc: &Document, m: usize, p: usize, name: &str, pj: &Value) -> Vec<String> {
    let mode = pj
        .get("mode")
        .and_then(Value::as_u64)
        .unwrap_or(geometry::TRIANGLES);
    let count_of = |acc: Option<&Value>| {
        acc.and_then(Value::as_u64)
            .and_then(|a| accessor::layout(doc, a as usize).ok())
            .map_or("-".into(), |l| l.count.to_string())
    };
    let attrs = pj.get("attributes").and_then(Value::as_object);
    vec![
        m.to_string(),
        p.to_string(),
        name.to_string(),
        geometry::mode_name(mode).into(),
        pj.get("material").map_or("-".into(), |v| v.to_string()),
        count_of(attrs.and_then(|a| a.get("POSITION"))),
        count_of(pj.get("indices")),
        array(pj, "targets").len().to_string(),
    ]
}

/// (name, accessor) of every attribute and morph-target attribute (`target T NAME`).
fn attributes(pj: &Value) -> Vec<(String, u64)> {
    let mut list: Vec<(String, u64)> = Vec::new();
    if let Some(a) = pj.get("attributes").and_then(Value::as_object) {
        list.extend(
            a.iter()
                .filter_map(|(k, v)| v.as_u64().map(|i| (k.clone(), i))),
        );
    }
    for (t, tj) in array(pj, "targets").iter().enumerate() {
        if let Some(o) = tj.as_object() {
            list.extend(
                o.iter()
                    .filter_map(|(k, v)| v.as_u64().map(|i| (format!("target {t} {k}"), i))),
            );
        }
    }
    list
}

/// Value ranges read so far: each accessor is read once however many attributes name it, and
/// all reads together are capped like the bake's decoding ([`safety::decode_budget`]), so
/// aliased accessors cannot amplify the work past the bytes present.
struct Ranges {
    read: HashMap<u64, accessor::ValueRange>,
    budget: usize,
    spent: usize,
    bytes: usize,
}

impl Ranges {
    fn new(bytes: usize) -> Ranges {
        Ranges {
            read: HashMap::new(),
            budget: safety::decode_budget(bytes),
            spent: 0,
            bytes,
        }
    }

    fn get(&mut self, doc: &Document, acc: u64) -> Result<&accessor::ValueRange> {
        if let std::collections::hash_map::Entry::Vacant(slot) = self.read.entry(acc) {
            let r = accessor::value_range(doc, acc as usize)?;
            self.spent = self.spent.saturating_add(r.bytes_read);
            if self.spent > self.budget {
                crate::bail!(
                    "reading accessor {acc} would exceed the {}-byte budget for an asset with {} bytes of buffers \
                     (accessors alias the same data implausibly often); refusing",
                    self.budget,
                    self.bytes
                );
            }
            slot.insert(r);
        }
        Ok(&self.read[&acc])
    }
}

/// mesh, prim, attribute, accessor, type, component, count, min, max (read from the data).
fn attribute_row(
    m: usize,
    p: usize,
    sem: String,
    acc: u64,
    d: &accessor::ValueRange,
) -> Vec<String> {
    let (lo, hi) = if d.layout.count == 0 {
        ("-".into(), "-".into())
    } else {
        (fmt_vec(&d.min), fmt_vec(&d.max))
    };
    let norm = if d.layout.normalized { " norm" } else { "" };
    vec![
        m.to_string(),
        p.to_string(),
        sem,
        acc.to_string(),
        d.layout.kind.clone(),
        format!(
            "{}{norm}",
            accessor::component_name(d.layout.component_type)
        ),
        d.layout.count.to_string(),
        lo,
        hi,
    ]
}

/// mesh, prim, attribute, pack, method, preset, normalization, factor, range.
fn record_row(m: usize, p: usize, r: &BakeRecord) -> Vec<String> {
    vec![
        m.to_string(),
        p.to_string(),
        r.attribute.clone(),
        r.pack.clone(),
        match &r.scale {
            // The scale method with its length: `scale 0.0123 (0.01d)`, the fraction as the
            // record writes it.
            Some(s) => format!(
                "{}{} {} ({}d)",
                r.method,
                if s.auto { " auto" } else { "" },
                fmt_num(s.length),
                Value::from(s.diagonal_fraction)
            ),
            None => r.method.clone(),
        },
        match &r.from {
            // `--from`: the values (and their settings) are that file's.
            Some(f) => format!("{} (from {} mesh {})", r.preset, f.file, f.mesh),
            None => r.preset.clone(),
        },
        r.normalization.mode.clone(),
        // As JSON writes it (`1.0`, not `1`).
        Value::from(r.normalization.factor).to_string(),
        format!("[{}, {}]", fmt_num(r.range.min), fmt_num(r.range.max)),
    ]
}
