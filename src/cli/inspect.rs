//! `curvbake inspect FILE`: meshes, primitives and attributes as tables, with the value range
//! of every attribute read from the data itself (not from the accessor's min/max), and the
//! bake record of curvature attributes.

use crate::bake::RECORD_KEY;
use crate::gltf::{accessor, array, geometry, Document};
use crate::{Context, Result};
use serde_json::Value;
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
