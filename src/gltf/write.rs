//! [`Document`] -> .glb or .gltf(+.bin) on disk, atomically.
//!
//! Buffer policy (documented in docs/output-format.md): the bake appends to buffer 0, so buffer 0 is the one
//! buffer the writer re-homes; its bytes are written unchanged with the new data after them.
//! - .glb output: buffer 0 becomes the BIN chunk (its `uri`, if any, is removed).
//! - .gltf output: buffer 0 is written to `<stem>.<hash8>.bin` beside the output and its `uri`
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
use crate::files::{self, FileId, Mode, Transaction};
use crate::{bail, Context, Result};
use serde_json::{json, Value};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Output container, chosen by the output path's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Binary glTF (`.glb`): JSON and buffer 0 in one file.
    Glb,
    /// JSON glTF (`.gltf`) with buffer 0 in a separate `.bin`.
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
    referenced_paths(&doc.json, doc.base_dir())
}

/// [`referenced_files`] of a glTF JSON whose relative URIs resolve from `base`.
pub fn referenced_paths(json: &Value, base: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for key in ["buffers", "images"] {
        let list = json.get(key).and_then(Value::as_array);
        for b in list.into_iter().flatten() {
            if let Some(uri) = b.get("uri").and_then(Value::as_str) {
                if let Ok(safety::UriKind::File(p)) = safety::classify_uri(uri, true) {
                    out.push(safety::resolve(base, &p));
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
    let (json, bytes) = finish_parts(doc, format, bin_name)?;
    Ok((json, bytes.map(Cow::into_owned)))
}

/// [`finish`] without copying buffer 0 (borrowed unless data-URI buffers are merged into it).
fn finish_parts<'a>(
    doc: &'a Document,
    format: Format,
    bin_name: &str,
) -> Result<(Value, Option<Cow<'a, [u8]>>)> {
    let mut json = doc.json.clone();
    let has_buffer0 = json
        .get("buffers")
        .and_then(Value::as_array)
        .is_some_and(|b| !b.is_empty());
    if !has_buffer0 {
        return Ok((json, None));
    }
    let bytes: &[u8] = doc
        .buffers
        .first()
        .ok_or_else(|| crate::Error::new("internal: buffer 0 has no bytes"))?;
    let b0 = json["buffers"][0]
        .as_object_mut()
        .ok_or_else(|| crate::Error::new("buffer 0 is not an object"))?;
    b0.insert("byteLength".into(), json!(bytes.len()));
    match format {
        Format::Glb => {
            b0.shift_remove("uri");
            let bytes = merge_data_uri_buffers(doc, &mut json, Cow::Borrowed(bytes))?;
            json["buffers"][0]["byteLength"] = json!(bytes.len());
            Ok((json, Some(bytes)))
        }
        Format::Gltf => {
            b0.insert("uri".into(), json!(uri_escape(bin_name)));
            Ok((json, Some(Cow::Borrowed(bytes))))
        }
    }
}

/// GLB output only: data-URI buffers other than buffer 0 are moved into the BIN chunk (a GLB
/// with data URIs draws a glTF-Validator warning). Each is appended at a 16-byte aligned
/// offset, so every accessor keeps its alignment, its bufferViews are re-pointed to buffer 0
/// with their byteOffset shifted, the buffer entry is removed and later buffer indices are
/// renumbered. Buffers are referenced only by bufferViews (compression extensions, which
/// reference them too, are refused on input).
fn merge_data_uri_buffers<'a>(
    doc: &Document,
    json: &mut Value,
    mut bin: Cow<'a, [u8]>,
) -> Result<Cow<'a, [u8]>> {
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
            let bin = bin.to_mut();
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
/// Cost: serialises the JSON once, streams buffer 0 once (no copy of it in memory), copies
/// referenced relative files when the output folder differs from the input's. Returns notes
/// for the user (URIs that could not be made to resolve from the output folder).
pub fn write(doc: &Document, path: &Path, opts: &WriteOptions) -> Result<Vec<String>> {
    let plan = prepare(doc, path, opts)?;
    let notes = plan.notes.clone();
    plan.commit()?;
    Ok(notes)
}

/// Everything one bake writes, checked but not yet on disk: the output, its `.bin`, copies of
/// referenced files and an optional extra file (the report). [`Plan::commit`] writes them
/// all-or-nothing (see [`files::Transaction`]).
pub struct Plan<'a> {
    format: Format,
    path: PathBuf,
    json: Value,
    /// (.bin path, bytes) for .gltf output.
    bin: Option<(PathBuf, Cow<'a, [u8]>)>,
    /// GLB output: the BIN chunk.
    glb_bin: Option<Cow<'a, [u8]>>,
    /// (source, destination) of referenced files copied beside the output.
    copies: Vec<(PathBuf, PathBuf)>,
    extra: Option<(PathBuf, Vec<u8>)>,
    /// Identity of every destination so far, with what it is (for "same file" errors).
    outputs: Vec<(FileId, String)>,
    protected: Vec<FileId>,
    /// The output replaces the input (an in-place bake).
    replaces_input: bool,
    dir: PathBuf,
    /// Notes for the user (see [`write()`]).
    pub notes: Vec<String>,
}

/// Checks and lays out what writing `doc` to `path` means (no file is written).
///
/// Errors when the output folder is missing, a destination is a file the input uses (unless
/// `overwrite_input`, for the output itself), two destinations are the same file, or a copied
/// file exists with other content.
pub fn prepare<'a>(doc: &'a Document, path: &Path, opts: &WriteOptions) -> Result<Plan<'a>> {
    prepare_inner(doc, path, opts).with_context(|| format!("writing {}", path.display()))
}

fn prepare_inner<'a>(doc: &'a Document, path: &Path, opts: &WriteOptions) -> Result<Plan<'a>> {
    let format = Format::from_path(path)?;
    let dir = files::parent_dir(path).to_path_buf();
    if !dir.is_dir() {
        bail!("output folder '{}' does not exist", dir.display());
    }
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| crate::Error::new("output file name is not UTF-8"))?;
    // .gltf: the .bin is named by its content, so a .gltf always names the .bin written with
    // it, even when several bakes write the same output at once.
    let bin_name = match (format, doc.buffers.first()) {
        (Format::Gltf, Some(b)) => format!("{stem}.{:08x}.bin", content_hash(b) as u32),
        _ => String::new(),
    };
    // Faults found here are the input's (e.g. a bufferView of a data-URI buffer the bake did
    // not use): name it.
    let (json, bin_bytes) =
        finish_parts(doc, format, &bin_name).with_context(|| doc.path.display())?;
    let protected: Vec<FileId> = opts
        .protected
        .iter()
        .filter_map(|p| FileId::of(p).ok())
        .collect();
    let replaces_input = FileId::of(path).is_ok_and(|id| protected.contains(&id));
    let mut plan = Plan {
        replaces_input,
        format,
        path: path.to_path_buf(),
        json,
        bin: None,
        glb_bin: None,
        copies: Vec::new(),
        extra: None,
        outputs: Vec::new(),
        protected,
        dir: dir.clone(),
        notes: Vec::new(),
    };
    plan.claim(path, "the output", opts.overwrite_input)?;
    match format {
        Format::Glb => plan.glb_bin = bin_bytes,
        Format::Gltf => {
            if let Some(b) = bin_bytes {
                let bp = dir.join(&bin_name);
                plan.claim(&bp, "the output's .bin", false)?;
                plan.bin = Some((bp, b));
            }
        }
    }
    let (copied, notes) = copies(doc, &plan.json, &dir)?;
    for (src, dst, what) in copied {
        plan.claim(&dst, &what, false)?;
        plan.copies.push((src, dst));
    }
    plan.notes = notes;
    Ok(plan)
}

impl Plan<'_> {
    /// Records `dst` as a destination: it must not be a file already written by this plan,
    /// nor (unless `may_replace_input`) a file the input uses.
    fn claim(&mut self, dst: &Path, what: &str, may_replace_input: bool) -> Result<()> {
        let id = FileId::of(dst)?;
        if let Some((_, other)) = self.outputs.iter().find(|(o, _)| *o == id) {
            bail!(
                "{what} '{}' is the same file as {other}; refusing",
                dst.display()
            );
        }
        if self.protected.contains(&id) && !may_replace_input {
            if what == "the output" {
                bail!(
                    "would overwrite the input file '{}'; pass --overwrite-input to allow it",
                    dst.display()
                );
            }
            bail!(
                "{what} '{}' is the input or a file it references; refusing to overwrite it",
                dst.display()
            );
        }
        self.outputs
            .push((id, format!("{what} '{}'", dst.display())));
        Ok(())
    }

    /// Adds one more file (e.g. the report) to be written with the output, all-or-nothing.
    /// It may not be the input, a file the input references, or any file this plan writes.
    pub fn add_file(&mut self, path: &Path, what: &str, data: Vec<u8>) -> Result<()> {
        let dir = files::parent_dir(path);
        if !dir.is_dir() {
            bail!("folder '{}' does not exist", dir.display());
        }
        if path.is_dir() {
            bail!("'{}' is a directory", path.display());
        }
        self.claim(path, what, false)?;
        self.extra = Some((path.to_path_buf(), data));
        Ok(())
    }

    /// Writes everything: copies, the .bin, the extra file, the output last. On failure
    /// nothing new is left (see [`files::Transaction::commit`]).
    pub fn commit(self) -> Result<()> {
        let ctx = format!("writing {}", self.path.display());
        self.commit_inner().context(ctx)
    }

    fn commit_inner(self) -> Result<()> {
        let mut tx = Transaction::new();
        for (src, dst) in &self.copies {
            tx.create_dir_in(&self.dir, files::parent_dir(dst))?;
            tx.stage_copy(dst, Mode::NewOrIdentical, src)?;
        }
        if let Some((bp, bytes)) = &self.bin {
            tx.stage_bytes(bp, Mode::NewOrIdentical, bytes)?;
        }
        if let Some((p, data)) = &self.extra {
            tx.stage_bytes(p, Mode::Replace, data)?;
        }
        match self.format {
            Format::Glb => {
                let text = serde_json::to_vec(&self.json)?;
                let bin = self.glb_bin.as_deref();
                tx.stage(&self.path, Mode::Replace, |w| glb::write_to(w, &text, bin))?;
            }
            Format::Gltf => {
                let mut text = serde_json::to_vec_pretty(&self.json)?;
                text.push(b'\n');
                tx.stage_bytes(&self.path, Mode::Replace, &text)?;
            }
        }
        // Bakes into one folder commit in turn, so the .gltf each one replaced (and whose bin
        // it may remove) is exactly the one it read back.
        let _lock = (self.format == Format::Gltf).then(|| files::lock_folder(&self.dir));
        let replaced = tx.commit_keeping_replaced()?;
        if self.format == Format::Gltf {
            if let Some((_, old)) = replaced.iter().find(|(d, _)| *d == self.path) {
                self.remove_superseded_bins(old);
            }
        }
        Ok(())
    }

    /// Once a `.gltf` output has replaced an earlier one (`old`: the replaced file), removes
    /// the `.bin` files that one referenced and this one does not: only a name this tool gives
    /// (`<stem>.<8 hex>.bin` beside the output), only a regular file, never one the input uses
    /// (unless the input was the replaced file), and never one another `.gltf` in the folder
    /// mentions. Best effort: a bin that cannot be checked or removed is left.
    fn remove_superseded_bins(&self, old: &Path) {
        let Some(stem) = self.path.file_stem().and_then(|s| s.to_str()) else {
            return;
        };
        let new_bin = self.bin.as_ref().map(|(p, _)| p.as_path());
        let Ok(old_json) = files::read_regular(old, MAX_SCANNED_GLTF)
            .map_err(drop)
            .and_then(|b| serde_json::from_slice::<Value>(&b).map_err(drop))
        else {
            return;
        };
        for b in super::array(&old_json, "buffers") {
            let Some(uri) = b.get("uri").and_then(Value::as_str) else {
                continue;
            };
            if !is_our_bin_name(stem, uri) {
                continue;
            }
            let bin = self.dir.join(uri);
            let regular = std::fs::symlink_metadata(&bin).is_ok_and(|m| m.file_type().is_file());
            if !regular || Some(bin.as_path()) == new_bin {
                continue;
            }
            let protected = FileId::of(&bin).is_ok_and(|id| self.protected.contains(&id));
            if (protected && !self.replaces_input) || self.mentioned_elsewhere(uri) {
                continue;
            }
            let _ = std::fs::remove_file(&bin);
        }
    }

    /// True when a `.gltf` in the output folder other than the output mentions `name` (or
    /// cannot be read to tell).
    fn mentioned_elsewhere(&self, name: &str) -> bool {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return true;
        };
        let needle = name.as_bytes();
        for e in entries {
            let Ok(e) = e else { return true };
            let p = e.path();
            let gltf = p
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| x.eq_ignore_ascii_case("gltf"));
            if !gltf || p == self.path {
                continue;
            }
            match files::read_regular(&p, MAX_SCANNED_GLTF) {
                Ok(bytes) if !bytes.windows(needle.len()).any(|w| w == needle) => {}
                _ => return true,
            }
        }
        false
    }
}

/// Largest `.gltf` read when looking for references to a superseded bin (a larger one is
/// taken to reference it, so the bin is kept).
const MAX_SCANNED_GLTF: u64 = 256 << 20;

/// True for `<stem>.<8 lowercase hex digits>.bin`, the name [`prepare`] gives a `.gltf`'s bin.
fn is_our_bin_name(stem: &str, uri: &str) -> bool {
    uri.strip_prefix(stem)
        .and_then(|r| r.strip_prefix('.'))
        .and_then(|r| r.strip_suffix(".bin"))
        .is_some_and(|h| h.len() == 8 && h.bytes().all(|c| matches!(c, b'0'..=b'9' | b'a'..=b'f')))
}

/// A 64-bit FNV-1a hash over 8-byte words (not cryptographic): names a .bin by its content.
/// Fixed here, so the name is the same across runs, machines and compiler versions.
pub fn content_hash(data: &[u8]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ data.len() as u64;
    let mut words = data.chunks_exact(8);
    for w in &mut words {
        let x = u64::from_le_bytes([w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]]);
        h = (h ^ x).wrapping_mul(PRIME);
        h ^= h >> 29;
    }
    for &b in words.remainder() {
        h = (h ^ b as u64).wrapping_mul(PRIME);
    }
    h ^ (h >> 32)
}

/// Relative files (other than buffer 0, which is re-homed) that must exist beside the output:
/// (source, destination, what) to copy when the output folder is not the input's folder.
/// Identical existing files are left. Also returns notes for relative URIs outside the input
/// folder (read only with --allow-external-uris): they are not copied and may not resolve
/// from the output folder. A source that is not a regular file, or that resolves outside the
/// input's folder, is an error naming the input, the object and the URI.
type Copies = (Vec<(PathBuf, PathBuf, String)>, Vec<String>);
fn copies(doc: &Document, json: &Value, out_dir: &Path) -> Result<Copies> {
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
            let ctx = || format!("{}: {what} {i} (URI '{uri}')", doc.path.display());
            let src = files::contained(doc.base_dir(), &rel, false).with_context(ctx)?;
            files::open_regular(&src).with_context(ctx)?;
            let dst = out_dir.join(&rel);
            if dst.exists() && !files::same_content(&src, &dst).with_context(ctx)? {
                bail!(
                    "{what} {i}: '{}' exists with different content; not overwriting",
                    dst.display()
                );
            }
            out.push((src, dst, format!("{what} {i} (URI '{uri}')")));
        }
    }
    Ok((out, notes))
}

/// Writes one file atomically and exclusively (temporary sibling, then rename), e.g. a report.
pub fn atomic_write(path: &Path, data: Vec<u8>) -> Result<()> {
    let mut tx = Transaction::new();
    tx.stage_bytes(path, Mode::Replace, &data)?;
    tx.commit()
}
