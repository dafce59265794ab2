//! Statements -> models: the runs of faces that share an object/group name and a material,
//! split where tobj split them (an `o`/`g` after faces, a `usemtl` naming another material after
//! faces), with material libraries read where `mtllib` stands and every face index checked
//! against the elements defined when its model ends (tobj's rule: a face may name a `v` defined
//! later in the same model).

use super::mtl::Libraries;
use super::parse::{text_of_line, Counts, EventKind, Parsed, MISSING};
use crate::{Error, Result};
use std::ops::Range;
use std::path::Path;

/// One run of faces with one name and material.
#[derive(Debug, Clone)]
pub(super) struct Model {
    pub name: String,
    /// Index into [`Libraries::materials`]; None: no (known) material.
    pub material: Option<usize>,
    pub faces: Range<usize>,
    pub corners: Range<usize>,
    /// Whether texcoords, normals and colours existed when the model ended (else faces get
    /// none of them, whatever their corners say).
    pub has_texcoords: bool,
    pub has_normals: bool,
    pub has_colors: bool,
}

/// A face index out of range, in tobj's order of checks per corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutOfBounds {
    Vertex,
    Color,
    Texcoord,
    Normal,
}

/// Splits the parsed faces into models, reading material libraries relative to `base`.
/// Errors: the first bad line, or the first model with a face index out of range.
pub(super) fn split(
    p: &mut Parsed,
    libs: &mut Libraries,
    base: &Path,
    bytes: &[u8],
) -> Result<Vec<Model>> {
    let mut models = Vec::new();
    let mut name = "unnamed_object".to_owned();
    let mut material: Option<usize> = None;
    // First face and corner of the model being read; the corner of face `face_cursor`.
    let (mut face0, mut corner0) = (0usize, 0usize);
    let (mut face_cursor, mut corner_cursor) = (0usize, 0usize);
    let events = std::mem::take(&mut p.events);
    for e in &events {
        while face_cursor < e.face {
            corner_cursor += p.faces[face_cursor].arity as usize;
            face_cursor += 1;
        }
        let pending = e.face > face0;
        let pop = match &e.kind {
            EventKind::Name(_) => pending,
            EventKind::Usemtl(m) => pending && libs.by_name.get(m).copied() != material,
            EventKind::Mtllib(_) | EventKind::Smooth(_) => false,
        };
        if pop {
            let model = Model {
                name: name.clone(),
                material,
                faces: face0..e.face,
                corners: corner0..corner_cursor,
                has_texcoords: e.counts[1] > 0,
                has_normals: e.counts[2] > 0,
                has_colors: e.counts[3] > 0,
            };
            check(p, &model, e.counts, bytes, e.line)?;
            models.push(model);
            (face0, corner0) = (e.face, corner_cursor);
        }
        match &e.kind {
            EventKind::Name(n) => name = n.clone(),
            EventKind::Usemtl(m) => material = libs.by_name.get(m).copied(),
            EventKind::Mtllib(path) => libs.load(base, path),
            EventKind::Smooth(_) => {}
        }
    }
    if let Some((line, e)) = p.error {
        let text = line_text(bytes, line);
        return Err(Error::new(format!("line {line}: {e}: '{text}'")));
    }
    let counts = p.counts();
    let model = Model {
        name,
        material,
        faces: face0..p.faces.len(),
        corners: corner0..p.corners.len(),
        has_texcoords: counts[1] > 0,
        has_normals: counts[2] > 0,
        has_colors: counts[3] > 0,
    };
    check(p, &model, counts, bytes, p.last_line)?;
    models.push(model);
    Ok(models)
}

/// Checks a model's corners against the counts at its end and gives corners without a
/// texcoord/normal tobj's stand-in (the previous corner's, or the first element), so that faces
/// whose corners all name one read what tobj read.
fn check(p: &mut Parsed, m: &Model, counts: Counts, bytes: &[u8], line: usize) -> Result<()> {
    let [nv, nt, nn, nc] = counts;
    let (mut last_t, mut last_n) = (None, None);
    let mut fail = None;
    for c in &mut p.corners[m.corners.clone()] {
        let v = c[0] as usize;
        if v >= nv {
            fail = Some(OutOfBounds::Vertex);
        } else if nc > 0 && v * 3 + 2 >= nc {
            fail = Some(OutOfBounds::Color);
        } else if nt > 0 && c[1] != MISSING && c[1] as usize >= nt {
            fail = Some(OutOfBounds::Texcoord);
        } else if nn > 0 && c[2] != MISSING && c[2] as usize >= nn {
            fail = Some(OutOfBounds::Normal);
        }
        if fail.is_some() {
            break;
        }
        if nt > 0 {
            if c[1] == MISSING {
                c[1] = last_t.unwrap_or(0);
            }
            last_t = Some(c[1]);
        }
        if nn > 0 {
            if c[2] == MISSING {
                c[2] = last_n.unwrap_or(0);
            }
            last_n = Some(c[2]);
        }
    }
    match fail {
        None => Ok(()),
        // tobj keeps one colour list for all `v` lines; it runs short when only some have one.
        Some(OutOfBounds::Color) => Err(Error::new(
            "some 'v' lines carry vertex colours (v x y z r g b) and others do not; \
             give every vertex a colour or none (colours form one list over all vertices)",
        )),
        Some(kind) => match find_bad_face_index(bytes) {
            Some((line, msg)) => Err(Error::new(format!("line {line}: {msg}"))),
            None => {
                let what = match kind {
                    OutOfBounds::Vertex => "vertex",
                    OutOfBounds::Texcoord => "texcoord",
                    _ => "normal",
                };
                Err(Error::new(format!(
                    "face {what} index out of bounds (in the object ending at line {line})"
                )))
            }
        },
    }
}

/// The text of a 1-based line, trimmed and shortened for messages.
pub(super) fn line_text(bytes: &[u8], line: usize) -> String {
    let s = text_of_line(bytes, line);
    let s = s.trim();
    if s.chars().count() > 80 {
        format!("{}...", s.chars().take(80).collect::<String>())
    } else {
        s.to_owned()
    }
}

/// Scans face/line/point statements for the first index that refers to no element (0, beyond
/// the elements defined so far, or a negative index reaching before the first). Diagnostic only.
fn find_bad_face_index(bytes: &[u8]) -> Option<(usize, String)> {
    let text = String::from_utf8_lossy(bytes);
    let mut counts = [0usize; 3]; // v, vt, vn
    const KINDS: [&str; 3] = ["position ('v')", "texcoord ('vt')", "normal ('vn')"];
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") | Some("l") | Some("p") => {
                for word in words {
                    for (slot, idx) in word.split('/').enumerate().take(3) {
                        if idx.is_empty() {
                            continue;
                        }
                        let Ok(x) = idx.parse::<i64>() else { continue };
                        let n = counts[slot] as i64;
                        let ok = (x > 0 && x <= n) || (x < 0 && -x <= n);
                        if !ok {
                            let msg = format!(
                                "face corner '{word}' refers to {} {x}, but {n} are defined before this line{}",
                                KINDS[slot],
                                if x == 0 { " (OBJ indices start at 1)" } else { "" }
                            );
                            return Some((k + 1, msg));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// Fails, naming the line, when any position, normal, texcoord or colour used by a face is NaN
/// or infinite ("nan", "inf" and f32 overflow such as 1e39 parse without complaint).
pub(super) fn check_finite(p: &Parsed, models: &[Model], bytes: &[u8]) -> Result<()> {
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    if finite(&p.positions) && finite(&p.normals) && finite(&p.texcoords) && finite(&p.colors) {
        return Ok(());
    }
    let used_bad = models.iter().any(|m| {
        p.corners[m.corners.clone()].iter().any(|c| {
            let (v, t, n) = (c[0] as usize, c[1] as usize, c[2] as usize);
            !finite(&p.positions[3 * v..3 * v + 3])
                || (m.has_colors && !finite(&p.colors[3 * v..3 * v + 3]))
                || (m.has_texcoords && !finite(&p.texcoords[2 * t..2 * t + 2]))
                || (m.has_normals && !finite(&p.normals[3 * n..3 * n + 3]))
        })
    });
    if !used_bad {
        return Ok(());
    }
    let text = String::from_utf8_lossy(bytes);
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let (kind, n) = match words.next() {
            // x y z, then w or r g b.
            Some("v") => ("position or colour", 6),
            Some("vn") => ("normal", 3),
            Some("vt") => ("texcoord", 2),
            _ => continue,
        };
        if words
            .take(n)
            .any(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite()))
        {
            crate::bail!(
                "line {}: non-finite {kind} (NaN, infinite or beyond f32 range): '{}'",
                k + 1,
                line_text(bytes, k + 1)
            );
        }
    }
    crate::bail!("a non-finite position, normal or texcoord is used by a face")
}
