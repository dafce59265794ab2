//! Bounds-checked accessor decoding: strided views, sparse substitution, normalized and
//! KHR_mesh_quantization integer components, all decoded by component type here (not by the
//! `gltf` crate's reader, which misreads quantized positions).
//!
//! Invariant: every byte range is checked against its bufferView and buffer before any read,
//! and no allocation is made whose size is not backed by data already in memory (accessors
//! without a bufferView are capped by `safety::MAX_UNBACKED_ELEMENTS`).

use super::fields::{usize_field, usize_field_or};
use super::{safety, Document};
use crate::par::first_where;
use crate::{bail, Context, Result};
use rayon::prelude::*;
use serde_json::Value;

/// glTF `componentType` of signed 8-bit integers.
pub const BYTE: u32 = 5120;
/// glTF `componentType` of unsigned 8-bit integers.
pub const UNSIGNED_BYTE: u32 = 5121;
/// glTF `componentType` of signed 16-bit integers.
pub const SHORT: u32 = 5122;
/// glTF `componentType` of unsigned 16-bit integers.
pub const UNSIGNED_SHORT: u32 = 5123;
/// glTF `componentType` of unsigned 32-bit integers.
pub const UNSIGNED_INT: u32 = 5125;
/// glTF `componentType` of 32-bit floats.
pub const FLOAT: u32 = 5126;

/// An accessor's declared layout (from its JSON, validated).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// glTF `componentType` (one of the constants above).
    pub component_type: u32,
    /// Integer components map to [0, 1] / [-1, 1] (`normalized: true`).
    pub normalized: bool,
    /// Number of elements.
    pub count: usize,
    /// Components per element (SCALAR 1 ... MAT4 16).
    pub components: usize,
    /// Rows per matrix column (equals `components` for non-matrix types).
    pub rows: usize,
    /// The accessor `type` string.
    pub kind: String,
}

/// A decoded accessor: `count * components` values, element-major, as f64.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// The accessor's layout.
    pub layout: Layout,
    /// `count * components` values, element-major.
    pub values: Vec<f64>,
}

impl Decoded {
    /// Element `i` as a slice of `components` values.
    pub fn element(&self, i: usize) -> &[f64] {
        let c = self.layout.components;
        &self.values[i * c..(i + 1) * c]
    }
}

/// Bytes of one component of `component_type`.
pub fn component_size(component_type: u32) -> Result<usize> {
    Ok(match component_type {
        BYTE | UNSIGNED_BYTE => 1,
        SHORT | UNSIGNED_SHORT => 2,
        UNSIGNED_INT | FLOAT => 4,
        other => bail!("unknown componentType {other}"),
    })
}

/// Short name of a component type for tables ("f32", "u16", ...).
pub fn component_name(component_type: u32) -> &'static str {
    match component_type {
        BYTE => "i8",
        UNSIGNED_BYTE => "u8",
        SHORT => "i16",
        UNSIGNED_SHORT => "u16",
        UNSIGNED_INT => "u32",
        FLOAT => "f32",
        _ => "?",
    }
}

/// (components, rows per column) of an accessor `type`.
pub fn type_shape(kind: &str) -> Result<(usize, usize)> {
    Ok(match kind {
        "SCALAR" => (1, 1),
        "VEC2" => (2, 2),
        "VEC3" => (3, 3),
        "VEC4" => (4, 4),
        "MAT2" => (4, 2),
        "MAT3" => (9, 3),
        "MAT4" => (16, 4),
        other => bail!("unknown accessor type '{other}'"),
    })
}

/// Reads and validates the layout of accessor `index` (errors name the accessor).
pub fn layout(doc: &Document, index: usize) -> Result<Layout> {
    layout_inner(doc, index).with_context(|| format!("accessor {index}"))
}

fn layout_inner(doc: &Document, index: usize) -> Result<Layout> {
    let acc = accessor_json(doc, index)?;
    let component_type = usize_field(acc, "componentType")? as u32;
    component_size(component_type)?;
    let kind = acc
        .get("type")
        .and_then(Value::as_str)
        .ok_or_else(|| crate::Error::new("'type' is missing"))?
        .to_string();
    let (components, rows) = type_shape(&kind)?;
    let normalized = acc
        .get("normalized")
        .and_then(Value::as_bool)
        .unwrap_or(false);
    if normalized && component_type == UNSIGNED_INT {
        bail!("normalized UNSIGNED_INT components are not allowed by glTF");
    }
    Ok(Layout {
        component_type,
        normalized: normalized && component_type != FLOAT,
        count: usize_field(acc, "count")?,
        components,
        rows,
        kind,
    })
}

fn accessor_json(doc: &Document, index: usize) -> Result<&Value> {
    let all = doc.array("accessors");
    all.get(index)
        .ok_or_else(|| crate::Error::new(format!("does not exist ({} accessors)", all.len())))
}

/// Decodes accessor `index` to f64 (normalized integers mapped per the glTF spec, others
/// converted exactly), applying sparse substitution.
///
/// Requires nothing of the caller; every violation is an error that names the accessor.
/// Cost: O(count * components) time and one allocation of that size, made only after the
/// backing bytes were proven to exist.
pub fn decode(doc: &Document, index: usize) -> Result<Decoded> {
    decode_inner(doc, index).with_context(|| format!("accessor {index}"))
}

fn decode_inner(doc: &Document, index: usize) -> Result<Decoded> {
    let acc = accessor_json(doc, index)?;
    let layout = layout_inner(doc, index)?;
    let csize = component_size(layout.component_type)?;
    let n = layout.count;
    let mut values: Vec<f64>;
    match acc.get("bufferView") {
        Some(_) => {
            let (bytes, offset, stride, elem_size, col_stride) = region(doc, acc, &layout, csize)?;
            values = Vec::with_capacity(n * layout.components);
            let comps = layout.components;
            // Fast paths for the common layouts (float attributes, u16/u32 indices): one
            // element slice per vertex, no per-component dispatch. Same results as the
            // general path below (which handles normalized ints and matrix padding).
            let plain = comps == layout.rows && !layout.normalized;
            match (plain, layout.component_type) {
                (true, FLOAT) => {
                    for i in 0..n {
                        let e = &bytes[offset + i * stride..offset + i * stride + elem_size];
                        values.extend(
                            e.chunks_exact(4)
                                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
                        );
                    }
                }
                (true, UNSIGNED_INT) => {
                    for i in 0..n {
                        let e = &bytes[offset + i * stride..offset + i * stride + elem_size];
                        values.extend(
                            e.chunks_exact(4)
                                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64),
                        );
                    }
                }
                (true, UNSIGNED_SHORT) => {
                    for i in 0..n {
                        let e = &bytes[offset + i * stride..offset + i * stride + elem_size];
                        values.extend(
                            e.chunks_exact(2)
                                .map(|b| u16::from_le_bytes([b[0], b[1]]) as f64),
                        );
                    }
                }
                _ => {
                    for i in 0..n {
                        let e = offset + i * stride;
                        for c in 0..comps {
                            let (col, row) = (c / layout.rows, c % layout.rows);
                            let at = e + col * col_stride + row * csize;
                            values.push(component(
                                &bytes[at..at + csize],
                                layout.component_type,
                                layout.normalized,
                            ));
                        }
                    }
                }
            }
        }
        None => {
            if n > safety::MAX_UNBACKED_ELEMENTS {
                bail!(
                    "count {n} without a bufferView exceeds the limit of {} elements",
                    safety::MAX_UNBACKED_ELEMENTS
                );
            }
            values = vec![0.0; n * layout.components];
        }
    }
    if let Some(sparse) = acc.get("sparse") {
        apply_sparse(doc, sparse, &layout, csize, &mut values).context("sparse")?;
    }
    Ok(Decoded { layout, values })
}

/// The bytes behind a bufferView-backed accessor, with every bound checked:
/// (view bytes, byteOffset, stride, element size, matrix column stride). Guarantees that
/// `offset + (count - 1) * stride + element size <= bytes.len()`.
fn region<'a>(
    doc: &'a Document,
    acc: &Value,
    layout: &Layout,
    csize: usize,
) -> Result<(&'a [u8], usize, usize, usize, usize)> {
    let bv = acc
        .get("bufferView")
        .and_then(Value::as_u64)
        .ok_or_else(|| crate::Error::new("'bufferView' must be an integer"))? as usize;
    let offset = usize_field_or(acc, "byteOffset", 0)?;
    let (col_stride, elem_size) = element_size(layout, csize);
    let (bytes, stride) = view_bytes(doc, bv)?;
    let stride = stride.unwrap_or(elem_size);
    if stride < elem_size {
        bail!("bufferView {bv} byteStride {stride} is smaller than the element size {elem_size}");
    }
    let n = layout.count;
    if n > 0 {
        let need = (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(offset))
            .and_then(|x| x.checked_add(elem_size));
        match need {
            Some(need) if need <= bytes.len() => {}
            _ => bail!(
                "count {n} (stride {stride}, byteOffset {offset}) needs more than the {} bytes of bufferView {bv}",
                bytes.len()
            ),
        }
    }
    Ok((bytes, offset, stride, elem_size, col_stride))
}

/// (column stride, element size) in bytes; matrix columns start on 4-byte boundaries.
fn element_size(layout: &Layout, csize: usize) -> (usize, usize) {
    let cols = layout.components / layout.rows;
    if cols == 1 {
        (0, layout.components * csize)
    } else {
        let col = (layout.rows * csize + 3) & !3;
        (col, col * cols)
    }
}

/// The bytes of bufferView `bv` (bounds-checked against its buffer) and its byteStride.
pub fn view_bytes(doc: &Document, bv: usize) -> Result<(&[u8], Option<usize>)> {
    let views = doc.array("bufferViews");
    let view = views.get(bv).ok_or_else(|| {
        crate::Error::new(format!(
            "bufferView {bv} does not exist ({} bufferViews)",
            views.len()
        ))
    })?;
    let buffer = usize_field(view, "buffer").with_context(|| format!("bufferView {bv}"))?;
    let data = doc.buffers.get(buffer).ok_or_else(|| {
        crate::Error::new(format!("bufferView {bv} refers to missing buffer {buffer}"))
    })?;
    let offset =
        usize_field_or(view, "byteOffset", 0).with_context(|| format!("bufferView {bv}"))?;
    let len = usize_field(view, "byteLength").with_context(|| format!("bufferView {bv}"))?;
    match offset.checked_add(len) {
        Some(end) if end <= data.len() => {}
        _ => bail!(
            "bufferView {bv} (byteOffset {offset}, byteLength {len}) exceeds the {} bytes of buffer {buffer}",
            data.len()
        ),
    }
    let stride = match view.get("byteStride") {
        None => None,
        Some(s) => match s.as_u64() {
            Some(s) if (4..=252).contains(&s) && s % 4 == 0 => Some(s as usize),
            _ => bail!("bufferView {bv} byteStride {s} is not a multiple of 4 in 4..=252"),
        },
    };
    Ok((&data[offset..offset + len], stride))
}

fn apply_sparse(
    doc: &Document,
    sparse: &Value,
    layout: &Layout,
    csize: usize,
    values: &mut [f64],
) -> Result<()> {
    let c = layout.components;
    for_each_sparse(doc, sparse, layout, csize, |target, j, v| {
        values[target * c + j] = v
    })
}

/// Calls `f(element, component, value)` for every sparse substitution, in file order, after
/// checking every index and byte range. Cost: O(sparse count * components).
fn for_each_sparse(
    doc: &Document,
    sparse: &Value,
    layout: &Layout,
    csize: usize,
    mut f: impl FnMut(usize, usize, f64),
) -> Result<()> {
    let s = usize_field(sparse, "count")?;
    if s > layout.count {
        bail!("count {s} exceeds the accessor's count {}", layout.count);
    }
    let ind = sparse
        .get("indices")
        .ok_or_else(|| crate::Error::new("'indices' is missing"))?;
    let val = sparse
        .get("values")
        .ok_or_else(|| crate::Error::new("'values' is missing"))?;
    let ict = usize_field(ind, "componentType").context("indices")? as u32;
    if !matches!(ict, UNSIGNED_BYTE | UNSIGNED_SHORT | UNSIGNED_INT) {
        bail!("indices componentType {ict} is not an unsigned integer type");
    }
    let isize = component_size(ict)?;
    let (ibytes, _) = view_bytes(doc, usize_field(ind, "bufferView").context("indices")?)?;
    let ioff = usize_field_or(ind, "byteOffset", 0).context("indices")?;
    let (vbytes, _) = view_bytes(doc, usize_field(val, "bufferView").context("values")?)?;
    let voff = usize_field_or(val, "byteOffset", 0).context("values")?;
    let (col_stride, elem) = element_size(layout, csize);
    if s.checked_mul(isize)
        .and_then(|x| x.checked_add(ioff))
        .is_none_or(|e| e > ibytes.len())
    {
        bail!(
            "{s} indices need more than the {} bytes of their bufferView",
            ibytes.len()
        );
    }
    if s.checked_mul(elem)
        .and_then(|x| x.checked_add(voff))
        .is_none_or(|e| e > vbytes.len())
    {
        bail!(
            "{s} values need more than the {} bytes of their bufferView",
            vbytes.len()
        );
    }
    let c = layout.components;
    for k in 0..s {
        let at = ioff + k * isize;
        let target = component(&ibytes[at..at + isize], ict, false) as usize;
        if target >= layout.count {
            bail!(
                "index {target} at position {k} is out of range (count {})",
                layout.count
            );
        }
        for j in 0..c {
            let (col, row) = (j / layout.rows, j % layout.rows);
            let at = voff + k * elem + col * col_stride + row * csize;
            f(
                target,
                j,
                component(
                    &vbytes[at..at + csize],
                    layout.component_type,
                    layout.normalized,
                ),
            );
        }
    }
    Ok(())
}

/// Per-component value range of an accessor, as `inspect` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueRange {
    /// The accessor's layout.
    pub layout: Layout,
    /// Per-component minimum and maximum; empty when the accessor has no elements.
    pub min: Vec<f64>,
    /// Per-component maximum (see `min`).
    pub max: Vec<f64>,
    /// Bytes of the file this read (for callers that budget repeated reads of aliased data).
    pub bytes_read: usize,
}

/// The value range of accessor `index` (sparse substitution applied), read from the data.
///
/// Cost is bounded by the bytes actually present: a bufferView-backed accessor is decoded
/// (O(count), which its bytes bound); one without a bufferView (all zeros plus sparse values)
/// costs O(sparse count) and allocates nothing dense, whatever its `count`.
pub fn value_range(doc: &Document, index: usize) -> Result<ValueRange> {
    value_range_inner(doc, index).with_context(|| format!("accessor {index}"))
}

fn value_range_inner(doc: &Document, index: usize) -> Result<ValueRange> {
    let acc = accessor_json(doc, index)?;
    let layout = layout_inner(doc, index)?;
    let c = layout.components;
    let csize = component_size(layout.component_type)?;
    let (mut lo, mut hi) = (vec![f64::INFINITY; c], vec![f64::NEG_INFINITY; c]);
    let mut add = |j: usize, v: f64| {
        lo[j] = lo[j].min(v);
        hi[j] = hi[j].max(v);
    };
    let bytes_read = if acc.get("bufferView").is_some() {
        let d = decode_inner(doc, index)?;
        for e in d.values.chunks_exact(c) {
            for (j, &v) in e.iter().enumerate() {
                add(j, v);
            }
        }
        layout.count * element_size(&layout, csize).1
    } else {
        let mut targets = Vec::new();
        if let Some(sparse) = acc.get("sparse") {
            for_each_sparse(doc, sparse, &layout, csize, |t, j, v| {
                add(j, v);
                if j == 0 {
                    targets.push(t);
                }
            })
            .context("sparse")?;
        }
        targets.sort_unstable();
        targets.dedup();
        if targets.len() < layout.count {
            for j in 0..c {
                add(j, 0.0);
            }
        }
        targets.len() * c * csize
    };
    let empty = layout.count == 0;
    Ok(ValueRange {
        min: if empty { Vec::new() } else { lo },
        max: if empty { Vec::new() } else { hi },
        layout,
        bytes_read,
    })
}

/// One little-endian component as f64; normalized integers per glTF 2.0 section 3.11.
fn component(b: &[u8], ct: u32, normalized: bool) -> f64 {
    match ct {
        BYTE => {
            let v = b[0] as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        UNSIGNED_BYTE => {
            let v = b[0] as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        SHORT => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        UNSIGNED_SHORT => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        UNSIGNED_INT => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// Decodes an index accessor (unsigned integer SCALAR) to u32.
pub fn decode_indices(doc: &Document, index: usize) -> Result<Vec<u32>> {
    let l = layout(doc, index)?;
    let acc = accessor_json(doc, index)?;
    let plain = acc.get("sparse").is_none() && acc.get("bufferView").is_some();
    if plain && l.kind == "SCALAR" && !l.normalized {
        // Direct integer read (no f64 round trip): the common case, 6M indices per 1M vertices.
        let csize = component_size(l.component_type)?;
        let (bytes, offset, stride, _, _) =
            region(doc, acc, &l, csize).with_context(|| format!("accessor {index}"))?;
        let at = |i: usize| offset + i * stride;
        // Parallel, in order (an indexed collect writes each element in place).
        let all = || (0..l.count).into_par_iter().with_min_len(1 << 14);
        let out: Option<Vec<u32>> = match l.component_type {
            UNSIGNED_BYTE => Some(all().map(|i| bytes[at(i)] as u32).collect()),
            UNSIGNED_SHORT => Some(
                all()
                    .map(|i| u16::from_le_bytes([bytes[at(i)], bytes[at(i) + 1]]) as u32)
                    .collect(),
            ),
            UNSIGNED_INT => Some(
                all()
                    .map(|i| {
                        let b = &bytes[at(i)..at(i) + 4];
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
                    })
                    .collect(),
            ),
            _ => None,
        };
        if let Some(v) = out {
            return Ok(v);
        }
    }
    let d = decode(doc, index)?;
    let l = &d.layout;
    if l.components != 1
        || !matches!(
            l.component_type,
            UNSIGNED_BYTE | UNSIGNED_SHORT | UNSIGNED_INT
        )
        || l.normalized
    {
        bail!(
            "accessor {index}: indices must be unnormalized unsigned integer SCALAR, got {} {}",
            component_name(l.component_type),
            l.kind
        );
    }
    Ok(d.values.iter().map(|&v| v as u32).collect())
}

/// Decodes a VEC3 position-like accessor to `[f64; 3]`, refusing NaN and infinity.
///
/// `what` names the attribute in errors ("POSITION", "target 2 POSITION").
pub fn decode_vec3(doc: &Document, index: usize, what: &str) -> Result<Vec<[f64; 3]>> {
    if let Some(out) = plain_f32_vec3(doc, index) {
        if let Some(i) = first_where(&out, |p| !p.iter().all(|x| x.is_finite())) {
            let p = out[i];
            bail!(
                "accessor {index} ({what}): element {i} is not finite ({}, {}, {})",
                p[0],
                p[1],
                p[2]
            );
        }
        return Ok(out);
    }
    let d = decode(doc, index)?;
    if d.layout.kind != "VEC3" {
        bail!(
            "accessor {index} ({what}) must be VEC3, got {}",
            d.layout.kind
        );
    }
    let mut out = Vec::with_capacity(d.layout.count);
    for (i, p) in d.values.chunks_exact(3).enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            bail!(
                "accessor {index} ({what}): element {i} is not finite ({}, {}, {})",
                p[0],
                p[1],
                p[2]
            );
        }
        out.push([p[0], p[1], p[2]]);
    }
    Ok(out)
}

/// The common POSITION layout (f32 VEC3 in a bufferView, not sparse) decoded straight into
/// `[f64; 3]`, in parallel, without the f64 staging vector of [`decode`]: the same values
/// (`f32 as f64` is exact). `None` for any other layout and for any error, which the general
/// path then reports exactly as it would have. Cost: O(count), one allocation of the output.
fn plain_f32_vec3(doc: &Document, index: usize) -> Option<Vec<[f64; 3]>> {
    let acc = accessor_json(doc, index).ok()?;
    let l = layout_inner(doc, index).ok()?;
    let plain = l.kind == "VEC3" && l.component_type == FLOAT && acc.get("sparse").is_none();
    if !plain || acc.get("bufferView").is_none() {
        return None;
    }
    let (bytes, offset, stride, _, _) = region(doc, acc, &l, 4).ok()?;
    let f = |b: &[u8], k: usize| f32::from_le_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]) as f64;
    Some(
        (0..l.count)
            .into_par_iter()
            .with_min_len(1 << 14)
            .map(|i| {
                let e = &bytes[offset + i * stride..offset + i * stride + 12];
                [f(e, 0), f(e, 4), f(e, 8)]
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf::SourceKind;
    use serde_json::json;

    fn doc(json: Value, bin: Vec<u8>) -> Document {
        Document {
            json,
            buffers: vec![bin],
            path: "test.glb".into(),
            kind: SourceKind::Glb,
        }
    }

    #[test]
    fn normalized_integers_follow_the_spec_and_clamp_minus_one() {
        // i8 -128 and -127 both decode to -1; u8 255 -> 1; i16 -32768 -> -1; u16 65535 -> 1.
        let bin = vec![0x80, 0x81, 0x7f, 0xff, 0x00, 0x80, 0xff, 0xff];
        let d = doc(
            json!({"bufferViews": [{"buffer": 0, "byteLength": 8}], "accessors": [
                {"bufferView": 0, "componentType": BYTE, "normalized": true, "count": 3, "type": "SCALAR"},
                {"bufferView": 0, "byteOffset": 3, "componentType": UNSIGNED_BYTE, "normalized": true, "count": 1, "type": "SCALAR"},
                {"bufferView": 0, "byteOffset": 4, "componentType": SHORT, "normalized": true, "count": 1, "type": "SCALAR"},
                {"bufferView": 0, "byteOffset": 6, "componentType": UNSIGNED_SHORT, "normalized": true, "count": 1, "type": "SCALAR"},
                {"bufferView": 0, "byteOffset": 6, "componentType": UNSIGNED_SHORT, "count": 1, "type": "SCALAR"}
            ]}),
            bin,
        );
        assert_eq!(decode(&d, 0).unwrap().values, vec![-1.0, -1.0, 1.0]);
        assert_eq!(decode(&d, 1).unwrap().values, vec![1.0]);
        assert_eq!(decode(&d, 2).unwrap().values, vec![-1.0]);
        assert_eq!(decode(&d, 3).unwrap().values, vec![1.0]);
        assert_eq!(decode(&d, 4).unwrap().values, vec![65535.0]);
    }

    #[test]
    fn matrix_columns_are_padded_to_four_bytes() {
        // MAT2 of u8: each 2-byte column starts on a 4-byte boundary (element size 8).
        let bin = vec![1, 2, 0, 0, 3, 4, 0, 0, 5, 6, 0, 0, 7, 8, 0, 0];
        let d = doc(
            json!({"bufferViews": [{"buffer": 0, "byteLength": 16}], "accessors": [
                {"bufferView": 0, "componentType": UNSIGNED_BYTE, "count": 2, "type": "MAT2"}
            ]}),
            bin,
        );
        assert_eq!(
            decode(&d, 0).unwrap().values,
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]
        );
    }

    #[test]
    fn counts_beyond_the_view_and_overflowing_offsets_are_errors() {
        let d = doc(
            json!({"bufferViews": [{"buffer": 0, "byteLength": 12}], "accessors": [
                {"bufferView": 0, "componentType": FLOAT, "count": 2, "type": "VEC3"},
                {"bufferView": 0, "byteOffset": u64::MAX, "componentType": FLOAT, "count": 1, "type": "VEC3"},
                {"bufferView": 0, "componentType": FLOAT, "count": u64::MAX, "type": "VEC3"}
            ]}),
            vec![0; 12],
        );
        for a in 0..3 {
            let e = decode(&d, a).unwrap_err().to_string();
            assert!(
                e.contains(&format!("accessor {a}")) && e.contains("bufferView 0"),
                "{e}"
            );
        }
        assert!(decode(&d, 7)
            .unwrap_err()
            .to_string()
            .contains("does not exist"));
    }
}
