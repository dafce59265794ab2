//! `curvbake inspect FILE`: meshes, primitives and attributes as tables, with the value range
//! of every attribute read from the data itself (not from the accessor's min/max), and the
//! bake record of curvature attributes.

use crate::bake::RECORD_KEY;
use crate::gltf::{accessor, array, geometry, safety, Document};
use crate::{Context, Result};
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// A .gltf, .glb or .obj file.
    pub file: PathBuf,
    /// Read URIs outside the file's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
}

pub fn run(a: InspectArgs) -> Result<()> {
    let doc = super::bake::load_input(&a.file, a.allow_external_uris)?;
    let text = render(&doc).with_context(|| a.file.display())?;
    print!("{text}");
    Ok(())
}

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

    let mut prim_rows = vec![[
        "mesh", "prim", "name", "mode", "material", "vertices", "indices", "targets",
    ]
    .map(String::from)
    .to_vec()];
    let mut attr_rows = vec![[
        "mesh",
        "prim",
        "attribute",
        "accessor",
        "type",
        "component",
        "count",
        "min",
        "max",
    ]
    .map(String::from)
    .to_vec()];
    let mut records = Vec::new();
    // Each accessor is read once however many attributes name it, and all reads together
    // are capped like the bake's decoding (aliased accessors cannot amplify the work).
    let mut ranges: HashMap<u64, accessor::ValueRange> = HashMap::new();
    let budget = safety::decode_budget(bytes);
    let mut spent = 0usize;
    for (m, mesh) in array(j, "meshes").iter().enumerate() {
        let name = mesh
            .get("name")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        for (p, pj) in array(mesh, "primitives").iter().enumerate() {
            let mode = pj
                .get("mode")
                .and_then(Value::as_u64)
                .unwrap_or(geometry::TRIANGLES);
            let attrs = pj.get("attributes").and_then(Value::as_object);
            let vcount = attrs
                .and_then(|a| a.get("POSITION"))
                .and_then(Value::as_u64)
                .and_then(|a| accessor::layout(doc, a as usize).ok())
                .map_or("-".into(), |l| l.count.to_string());
            let icount = pj
                .get("indices")
                .and_then(Value::as_u64)
                .and_then(|a| accessor::layout(doc, a as usize).ok())
                .map_or("-".into(), |l| l.count.to_string());
            let mat = pj.get("material").map_or("-".into(), |v| v.to_string());
            prim_rows.push(vec![
                m.to_string(),
                p.to_string(),
                name.clone(),
                geometry::mode_name(mode).into(),
                mat,
                vcount,
                icount,
                array(pj, "targets").len().to_string(),
            ]);
            let mut list: Vec<(String, u64)> = Vec::new();
            if let Some(a) = attrs {
                list.extend(
                    a.iter()
                        .filter_map(|(k, v)| v.as_u64().map(|i| (k.clone(), i))),
                );
            }
            for (t, tj) in array(pj, "targets").iter().enumerate() {
                if let Some(o) = tj.as_object() {
                    list.extend(
                        o.iter().filter_map(|(k, v)| {
                            v.as_u64().map(|i| (format!("target {t} {k}"), i))
                        }),
                    );
                }
            }
            for (sem, acc) in list {
                let ctx = || format!("mesh {m} primitive {p} {sem}");
                if let std::collections::hash_map::Entry::Vacant(slot) = ranges.entry(acc) {
                    let r = accessor::value_range(doc, acc as usize).with_context(ctx)?;
                    spent = spent.saturating_add(r.bytes_read);
                    if spent > budget {
                        return Err(crate::Error::new(format!(
                            "reading accessor {acc} would exceed the {budget}-byte budget for an asset with {bytes} bytes of buffers \
                             (accessors alias the same data implausibly often); refusing"
                        )))
                        .with_context(ctx);
                    }
                    slot.insert(r);
                }
                let d = &ranges[&acc];
                let (lo, hi) = if d.layout.count == 0 {
                    ("-".into(), "-".into())
                } else {
                    (fmt_vec(&d.min), fmt_vec(&d.max))
                };
                let norm = if d.layout.normalized { " norm" } else { "" };
                attr_rows.push(vec![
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
                ]);
            }
            if let Some(rec) = pj.get("extras").and_then(|e| e.get(RECORD_KEY)) {
                records.push((m, p, rec.clone()));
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
        let mut rows = vec![[
            "mesh",
            "prim",
            "attribute",
            "pack",
            "method",
            "preset",
            "normalization",
            "factor",
            "range",
        ]
        .map(String::from)
        .to_vec()];
        for (m, p, r) in records {
            let s = |v: &Value| {
                v.as_str()
                    .map(str::to_string)
                    .unwrap_or_else(|| v.to_string())
            };
            let range = r.get("range").map_or("-".into(), |x| {
                format!(
                    "[{}, {}]",
                    fmt_num(x["min"].as_f64().unwrap_or(f64::NAN)),
                    fmt_num(x["max"].as_f64().unwrap_or(f64::NAN))
                )
            });
            rows.push(vec![
                m.to_string(),
                p.to_string(),
                s(&r["attribute"]),
                s(&r["pack"]),
                s(&r["method"]),
                s(&r["preset"]),
                s(&r["normalization"]["mode"]),
                s(&r["normalization"]["factor"]),
                range,
            ]);
        }
        table(&mut out, &rows);
    }
    Ok(out)
}
