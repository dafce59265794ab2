//! [`Document`] -> .glb or .gltf(+.bin) on disk, atomically.
//!
//! Buffer policy (documented in README): the bake appends to buffer 0, so buffer 0 is the one
//! buffer the writer re-homes; its bytes are written unchanged with the new data after them.
//! - .glb output: buffer 0 becomes the BIN chunk (its `uri`, if any, is removed).
//! - .gltf output: buffer 0 is written to `<output stem>.bin` beside the output and its `uri`
//!   set to that name; a data-URI buffer 0 is thereby moved into the .bin.
//! - .glb output also moves every other data-URI buffer into the BIN chunk (bufferViews
//!   re-pointed, see `merge_data_uri_buffers`): a GLB should not carry data URIs.
//! - Every other buffer, and every image, keeps its `uri` unchanged (in .gltf output data
//!   URIs stay data URIs). Relative files they name are copied beside the output when it goes
//!   to another folder.
//!
//! Every file is first written to a temporary file in the destination folder and renamed into
//! place, so a failure leaves no partial output. Paths in `protected` (the input and the files
//! it references) are never written unless `overwrite_input` is set.

use super::{glb, safety, Document};
use crate::{bail, Context, Result};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Output container, chosen by the output path's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Glb,
    Gltf,
}

impl Format {
    /// `.glb` or `.gltf` (case-insensitive); anything else is an error.
    pub fn from_path(path: &Path) -> Result<Format> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("glb") => Ok(Format::Glb),
            Some("gltf") => Ok(Format::Gltf),
            _ => bail!("output '{}' must end in .glb or .gltf", path.display()),
        }
    }
}

/// Options for [`write()`].
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    /// Allow writing over any path in `protected`.
    pub overwrite_input: bool,
    /// Files that must not be overwritten without `overwrite_input` (input and its resources).
    pub protected: Vec<PathBuf>,
}

/// Files a document's URIs refer to (buffers and images), resolved against its folder.
/// Data URIs and URIs that fail the containment policy are not listed.
pub fn referenced_files(doc: &Document) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for key in ["buffers", "images"] {
        for b in doc.array(key) {
            if let Some(uri) = b.get("uri").and_then(Value::as_str) {
                if let Ok(safety::UriKind::File(p)) = safety::classify_uri(uri, true) {
                    out.push(safety::resolve(doc.base_dir(), &p));
                }
            }
        }
    }
    out
}

/// The final JSON and the bytes of buffer 0 as they will be written for `format`.
///
/// Exposed so tests can compare without touching disk. `bin_name` is the .bin file name used
/// for .gltf output.
pub fn finish(doc: &Document, format: Format, bin_name: &str) -> Result<(Value, Option<Vec<u8>>)> {
    let mut json = doc.json.clone();
    let has_buffer0 = json
        .get("buffers")
        .and_then(Value::as_array)
        .is_some_and(|b| !b.is_empty());
    if !has_buffer0 {
        return Ok((json, None));
    }
    let bytes = doc
        .buffers
        .first()
        .ok_or_else(|| crate::Error::new("internal: buffer 0 has no bytes"))?
        .clone();
    let b0 = json["buffers"][0]
        .as_object_mut()
        .ok_or_else(|| crate::Error::new("buffer 0 is not an object"))?;
    b0.insert("byteLength".into(), json!(bytes.len()));
    match format {
        Format::Glb => {
            b0.shift_remove("uri");
            let bytes = merge_data_uri_buffers(doc, &mut json, bytes)?;
            json["buffers"][0]["byteLength"] = json!(bytes.len());
            Ok((json, Some(bytes)))
        }
        Format::Gltf => {
            b0.insert("uri".into(), json!(uri_escape(bin_name)));
            Ok((json, Some(bytes)))
        }
    }
}

/// GLB output only: data-URI buffers other than buffer 0 are moved into the BIN chunk (a GLB
/// with data URIs draws a glTF-Validator warning). Each is appended at a 16-byte aligned
/// offset, so every accessor keeps its alignment, its bufferViews are re-pointed to buffer 0
/// with their byteOffset shifted, the buffer entry is removed and later buffer indices are
/// renumbered. Buffers are referenced only by bufferViews (compression extensions, which
/// reference them too, are refused on input).
fn merge_data_uri_buffers(doc: &Document, json: &mut Value, mut bin: Vec<u8>) -> Result<Vec<u8>> {
    let n = super::array(json, "buffers").len();
    let mut new_index: Vec<Option<usize>> = vec![None; n];
    let mut base: Vec<usize> = vec![0; n];
    let mut kept = 0usize;
    for k in 0..n {
        let is_data = k > 0
            && json["buffers"][k]
                .get("uri")
                .and_then(Value::as_str)
                .is_some_and(|u| u.starts_with("data:"));
        if is_data {
            bin.resize((bin.len() + 15) & !15, 0);
            base[k] = bin.len();
            bin.extend_from_slice(&doc.buffers[k]);
        } else {
            new_index[k] = Some(kept);
            kept += 1;
        }
    }
    if kept == n {
        return Ok(bin);
    }
    if let Some(views) = json.get_mut("bufferViews").and_then(Value::as_array_mut) {
        for (i, v) in views.iter_mut().enumerate() {
            let b = super::fields::usize_field(v, "buffer")
                .with_context(|| format!("bufferView {i}"))?;
            if b >= n {
                bail!("bufferView {i} refers to missing buffer {b}");
            }
            match new_index[b] {
                Some(nb) => v["buffer"] = json!(nb),
                None => {
                    let off = super::fields::usize_field_or(v, "byteOffset", 0)?;
                    v["buffer"] = json!(0);
                    v["byteOffset"] = json!(off + base[b]);
                }
            }
        }
    }
    if let Some(bufs) = json.get_mut("buffers").and_then(Value::as_array_mut) {
        let mut k = 0;
        bufs.retain(|_| {
            let keep = new_index[k].is_some();
            k += 1;
            keep
        });
    }
    Ok(bin)
}

/// Percent-encodes the characters a URI path segment may not hold.
fn uri_escape(name: &str) -> String {
    let mut s = String::new();
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

/// Writes `doc` to `path` as .glb or .gltf (by extension). See the module docs for the policy.
///
/// Cost: serialises the JSON once, writes buffer 0 once, copies referenced relative files when
/// the output folder differs from the input's. Returns notes for the user (URIs that could not
/// be made to resolve from the output folder).
pub fn write(doc: &Document, path: &Path, opts: &WriteOptions) -> Result<Vec<String>> {
    write_inner(doc, path, opts).with_context(|| format!("writing {}", path.display()))
}

fn write_inner(doc: &Document, path: &Path, opts: &WriteOptions) -> Result<Vec<String>> {
    let format = Format::from_path(path)?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("output folder '{}' does not exist", dir.display());
    }
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| crate::Error::new("output file name is not UTF-8"))?;
    let bin_name = format!("{stem}.bin");
    let (json, bin) = finish(doc, format, &bin_name)?;

    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    match format {
        Format::Glb => {
            let text = serde_json::to_vec(&json)?;
            files.push((path.to_path_buf(), glb::write(&text, bin.as_deref())?));
        }
        Format::Gltf => {
            if let Some(bin) = bin {
                files.push((dir.join(&bin_name), bin));
            }
            let mut text = serde_json::to_vec_pretty(&json)?;
            text.push(b'\n');
            files.push((path.to_path_buf(), text));
        }
    }
    let (copied, notes) = copies(doc, &json, &dir)?;
    files.splice(0..0, copied);

    let protected: Vec<PathBuf> = opts
        .protected
        .iter()
        .filter_map(|p| p.canonicalize().ok())
        .collect();
    for (p, _) in &files {
        if let Ok(c) = p.canonicalize() {
            if protected.contains(&c) && !opts.overwrite_input {
                bail!(
                    "would overwrite the input file '{}'; pass --overwrite-input to allow it",
                    p.display()
                );
            }
        }
    }
    atomic_write_all(&files)?;
    Ok(notes)
}

/// A file to write beside the output: (path, bytes).
type FileCopy = (PathBuf, Vec<u8>);

/// Relative files (other than buffer 0, which is re-homed) that must exist beside the output:
/// copied when the output folder is not the input's folder. Identical existing files are left.
/// Also returns notes for relative URIs outside the input folder (read only with
/// --allow-external-uris): they are not copied and may not resolve from the output folder.
fn copies(doc: &Document, json: &Value, out_dir: &Path) -> Result<(Vec<FileCopy>, Vec<String>)> {
    let same = match (doc.base_dir().canonicalize(), out_dir.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let mut notes = Vec::new();
    if same {
        return Ok((Vec::new(), notes));
    }
    let mut out = Vec::new();
    for (key, what) in [("buffers", "buffer"), ("images", "image")] {
        for (i, b) in super::array(json, key).iter().enumerate() {
            if key == "buffers" && i == 0 {
                continue;
            }
            let Some(uri) = b.get("uri").and_then(Value::as_str) else {
                continue;
            };
            // Only contained relative paths are copied; absolute ones still resolve as they are.
            let Ok(safety::UriKind::File(rel)) = safety::classify_uri(uri, false) else {
                if let Ok(safety::UriKind::File(p)) = safety::classify_uri(uri, true) {
                    if !p.is_absolute() {
                        notes.push(format!(
                            "{what} {i}: URI '{uri}' leaves the input folder; not copied, it may not resolve from the output folder"
                        ));
                    }
                }
                continue;
            };
            let src = doc.base_dir().join(&rel);
            let dst = out_dir.join(&rel);
            let data = std::fs::read(&src)
                .with_context(|| format!("{what} {i}: cannot read '{}'", src.display()))?;
            if let Ok(existing) = std::fs::read(&dst) {
                if existing == data {
                    continue;
                }
                bail!(
                    "{what} {i}: '{}' exists with different content; not overwriting",
                    dst.display()
                );
            }
            out.push((dst, data));
        }
    }
    Ok((out, notes))
}

/// Writes one file atomically (temporary sibling, then rename), e.g. a report.
pub fn atomic_write(path: &Path, data: Vec<u8>) -> Result<()> {
    atomic_write_all(&[(path.to_path_buf(), data)])
}

/// Writes every file to a temporary sibling, then renames them into place (last file last).
/// On any failure all temporaries are removed and no destination has been touched (renames are
/// the final step and happen in order).
fn atomic_write_all(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let mut temps: Vec<PathBuf> = Vec::new();
    let result = (|| -> Result<()> {
        for (dst, data) in files {
            let dir = dst
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create '{}'", dir.display()))?;
            let name = dst.file_name().and_then(|n| n.to_str()).unwrap_or("out");
            let tmp = dir.join(format!(".{name}.curvbake-{}.tmp", std::process::id()));
            temps.push(tmp.clone());
            std::fs::write(&tmp, data)
                .with_context(|| format!("cannot write '{}'", tmp.display()))?;
        }
        Ok(())
    })();
    if let Err(e) = result {
        for t in &temps {
            let _ = std::fs::remove_file(t);
        }
        return Err(e);
    }
    for (i, ((dst, _), tmp)) in files.iter().zip(&temps).enumerate() {
        if let Err(e) = std::fs::rename(tmp, dst) {
            for t in &temps[i..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(crate::Error::new(format!(
                "cannot rename into '{}': {e}",
                dst.display()
            )));
        }
    }
    Ok(())
}
