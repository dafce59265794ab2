//! .gltf / .glb file -> [`Document`]: JSON parsed with key order kept, every buffer loaded
//! after its URI passed `safety` and its length was checked against `byteLength`.

use super::fields::usize_field;
use super::{datauri, glb, safety, Document, SourceKind};
use crate::files;
use crate::{bail, Context, Result};
use serde_json::Value;
use std::path::Path;

/// What the reader may touch.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// Accept absolute and `..` URIs (network URIs are refused regardless).
    pub allow_external_uris: bool,
}

/// Loads a .gltf or .glb (detected by content, not extension) with all its buffers.
///
/// Image URIs are checked by the same policy but not read. Meshopt-compressed views are
/// decoded ([`super::meshopt`]); Draco is refused.
/// Errors are prefixed with the file path. Cost: reads the file and every buffer once.
pub fn load(path: &Path, opts: ReadOptions) -> Result<Document> {
    load_inner(path, opts).with_context(|| path.display())
}

fn load_inner(path: &Path, opts: ReadOptions) -> Result<Document> {
    let bytes = files::read_regular(path, safety::MAX_INPUT_BYTES).context("cannot read file")?;
    let (json, bin, kind) = split(&bytes)?;
    // The BIN chunk's place in the file: buffer 0 then takes over the file's allocation
    // instead of copying it (a GLB's memory is its size once, not twice).
    let bin_range = bin.map(|b| {
        let start = b.as_ptr() as usize - bytes.as_ptr() as usize;
        start..start + b.len()
    });
    let mut file_bytes = Some(bytes);
    safety::refuse_compression(&json)?;
    if let Some(what) = super::refs::dangling_accessor_ref(&json) {
        bail!("{what}");
    }
    if json
        .get("asset")
        .and_then(|a| a.get("version"))
        .and_then(Value::as_str)
        != Some("2.0")
    {
        bail!("not a glTF 2.0 asset (asset.version must be \"2.0\")");
    }
    let mut doc = Document {
        json,
        buffers: Vec::new(),
        path: path.to_path_buf(),
        kind,
    };
    let base = doc.base_dir().to_path_buf();
    let mut buffers = Vec::new();
    for (i, b) in doc.array("buffers").iter().enumerate() {
        // A meshopt fallback buffer has no bytes of its own: its views are decoded below.
        if super::meshopt::is_fallback(b) {
            buffers.push(Vec::new());
            continue;
        }
        let data = match (i, b.get("uri"), &bin_range) {
            (0, None, Some(r)) => {
                let len = usize_field(b, "byteLength").context("buffer 0")?;
                if r.len() < len {
                    bail!(
                        "buffer 0: byteLength {len} exceeds the GLB BIN chunk's {} bytes",
                        r.len()
                    );
                }
                let mut v = file_bytes.take().expect("buffer 0 is loaded once");
                v.truncate(r.start + len);
                v.drain(..r.start);
                v
            }
            _ => load_buffer(&base, b, opts).with_context(|| format!("buffer {i}"))?,
        };
        buffers.push(data);
    }
    for (i, img) in doc.array("images").iter().enumerate() {
        if let Some(uri) = img.get("uri").and_then(Value::as_str) {
            let ctx = || format!("image {i}");
            if let safety::UriKind::File(rel) =
                safety::classify_uri(uri, opts.allow_external_uris).with_context(ctx)?
            {
                // Not read, but copied beside a .gltf output: it must be a contained,
                // regular file when it exists.
                let file = files::contained(&base, &rel, opts.allow_external_uris)
                    .with_context(|| format!("image {i} (URI '{uri}')"))?;
                if file.exists() {
                    files::open_regular(&file)
                        .with_context(|| format!("image {i} (URI '{uri}')"))?;
                }
            }
        }
    }
    doc.buffers = buffers;
    super::meshopt::decompress(&mut doc)?;
    Ok(doc)
}

/// JSON only, for callers that need no buffers. Errors are prefixed with the file path.
pub fn read_json(path: &Path) -> Result<Value> {
    (|| -> Result<Value> {
        let bytes =
            files::read_regular(path, safety::MAX_INPUT_BYTES).context("cannot read file")?;
        Ok(split(&bytes)?.0)
    })()
    .with_context(|| path.display())
}

/// Parses the JSON (from a GLB's JSON chunk or the whole file) and returns the BIN chunk.
fn split(bytes: &[u8]) -> Result<(Value, Option<&[u8]>, SourceKind)> {
    let (text, bin, kind) = if glb::is_glb(bytes) {
        let g = glb::parse(bytes)?;
        (g.json, g.bin, SourceKind::Glb)
    } else {
        (bytes, None, SourceKind::Gltf)
    };
    // Tolerate what real exporters write although the spec says otherwise: a UTF-8 BOM, and
    // a GLB JSON chunk padded with NUL bytes instead of spaces.
    let text = text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text);
    let end = text.iter().rposition(|&c| c != 0).map_or(0, |e| e + 1);
    let json: Value = serde_json::from_slice(&text[..end]).context("glTF JSON does not parse")?;
    if !json.is_object() {
        bail!("glTF JSON is not an object");
    }
    Ok((json, bin, kind))
}

/// A buffer with a `uri` (buffer 0 of a GLB without one is the BIN chunk, taken by the caller).
fn load_buffer(base: &Path, b: &Value, opts: ReadOptions) -> Result<Vec<u8>> {
    let len = usize_field(b, "byteLength")?;
    let data: Vec<u8> = match b.get("uri") {
        None => bail!("has no uri and is not the GLB BIN chunk"),
        Some(Value::String(uri)) => match safety::classify_uri(uri, opts.allow_external_uris)? {
            safety::UriKind::Data => {
                let mut d = datauri::decode(uri)?;
                if d.len() < len {
                    bail!(
                        "byteLength {len} exceeds the {} bytes of its data URI",
                        d.len()
                    );
                }
                d.truncate(len);
                d
            }
            safety::UriKind::File(rel) => {
                let ctx = || format!("URI '{uri}'");
                let file =
                    files::contained(base, &rel, opts.allow_external_uris).with_context(ctx)?;
                let (f, size) = files::open_regular(&file).with_context(ctx)?;
                if size < len as u64 {
                    bail!("byteLength {len} exceeds the {size} bytes of '{uri}'");
                }
                // Read exactly byteLength bytes: the file size already bounds the allocation.
                files::read_exact_len(f, len as u64, &file).with_context(ctx)?
            }
        },
        Some(other) => bail!("uri must be a string, got {other}"),
    };
    Ok(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_and_nul_padding_are_tolerated() {
        let (j, bin, kind) = split(b"\xEF\xBB\xBF{\"asset\": {\"version\": \"2.0\"}}").unwrap();
        assert_eq!(
            (j["asset"]["version"].as_str(), bin, kind),
            (Some("2.0"), None, SourceKind::Gltf)
        );
        let mut g = glb::write(b"{\"asset\":{\"version\":\"2.0\"}}", None).unwrap();
        // Replace the space padding by NULs, as some exporters do.
        let n = g.len();
        for b in &mut g[n - 3..] {
            if *b == b' ' {
                *b = 0;
            }
        }
        assert!(split(&g).is_ok());
        assert!(split(b"{\"a\": 1} x").is_err());
    }
}
