//! What `curvbake inspect FILE` prints: meshes, primitives and attributes as tables, with the
//! value range of every attribute read from the data itself (not from the accessor's min/max),
//! and the bake record of curvature attributes (verified against the data; stale ones listed
//! apart).

use crate::bake::record::{BakeRecord, RecordStatus};
use crate::gltf::{accessor, array, geometry, Document};
use crate::{Context, Result};
use serde_json::Value;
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

/// Lays out rows as left-aligned columns separated by two spaces.
fn table(out: &mut String, rows: &[Vec<String>]) {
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
    for r in rows {
        let mut line = String::new();
        for (c, cell) in r.iter().enumerate() {
            if c + 1 == r.len() {
                line.push_str(cell);
            } else {
                let _ = write!(line, "{cell:<w$}  ", w = widths[c]);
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
        "{} ({:?}, generator: {gen})",
        doc.path.display(),
        doc.kind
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
            let _ = writeln!(out, "{key}: {}", e.join(", "));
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
    let mut stale = Vec::new();
    let mut decoded = crate::bake::record::DecodeCache::new();
    for (m, mesh) in array(j, "meshes").iter().enumerate() {
        let name = mesh.get("name").and_then(Value::as_str).unwrap_or("");
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            prim_rows.push(primitive_row(doc, m, p, name, pj));
            for (sem, acc) in attributes(pj) {
                attr_rows.push(attribute_row(doc, m, p, sem, acc)?);
            }
            match BakeRecord::check_cached(doc, pj, &mut decoded) {
                RecordStatus::Absent => {}
                RecordStatus::Verified(r, _) => records.push(record_row(m, p, &r)),
                RecordStatus::Stale(why) => stale.push(format!("mesh {m} prim {p}: {why}")),
            }
        }
    }
    out.push_str("\nprimitives\n");
    table(&mut out, &prim_rows);
    out.push_str("\nattributes (ranges read from the data)\n");
    table(&mut out, &attr_rows);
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
    if !stale.is_empty() {
        out.push_str("\nstale curvature records (extras.curvbake does not match the data; ignored, a re-bake replaces them)\n");
        for line in stale {
            out.push_str(&line);
            out.push('\n');
        }
    }
    Ok(out)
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

/// mesh, prim, attribute, accessor, type, component, count, min, max (read from the data).
fn attribute_row(doc: &Document, m: usize, p: usize, sem: String, acc: u64) -> Result<Vec<String>> {
    let d = accessor::decode(doc, acc as usize)
        .with_context(|| format!("mesh {m} primitive {p} {sem}"))?;
    let c = d.layout.components;
    let mut lo = vec![f64::INFINITY; c];
    let mut hi = vec![f64::NEG_INFINITY; c];
    for e in d.values.chunks_exact(c) {
        for k in 0..c {
            lo[k] = lo[k].min(e[k]);
            hi[k] = hi[k].max(e[k]);
        }
    }
    let (lo, hi) = if d.layout.count == 0 {
        ("-".into(), "-".into())
    } else {
        (fmt_vec(&lo), fmt_vec(&hi))
    };
    let norm = if d.layout.normalized { " norm" } else { "" };
    Ok(vec![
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
    ])
}

/// mesh, prim, attribute, pack, method, preset, normalization, factor, range.
fn record_row(m: usize, p: usize, r: &BakeRecord) -> Vec<String> {
    vec![
        m.to_string(),
        p.to_string(),
        r.attribute.clone(),
        r.pack.clone(),
        r.method.clone(),
        r.preset.clone(),
        r.normalization.mode.clone(),
        // As JSON writes it (`1.0`, not `1`).
        Value::from(r.normalization.factor).to_string(),
        format!("[{}, {}]", fmt_num(r.range.min), fmt_num(r.range.max)),
    ]
}
