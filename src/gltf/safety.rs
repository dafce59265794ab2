//! What curvbake refuses to read: escaping or network URIs, compressed geometry, and sizes that
//! no data backs. Everything here runs before any byte of a buffer is read.

use crate::{bail, Result};
use serde_json::Value;
use std::path::{Component, Path, PathBuf};

/// Extensions whose geometry curvbake cannot decode; inputs using them are refused (meshopt
/// is decoded by [`super::meshopt`]; no well-kept Rust Draco decoder exists).
pub const COMPRESSION_EXTENSIONS: [&str; 1] = ["KHR_draco_mesh_compression"];

/// The command the refusal names: glTF-Transform decodes Draco and writes plain accessors
/// (checked with @gltf-transform/cli 4.5.1).
pub const DECOMPRESS_COMMAND: &str = "npx @gltf-transform/cli copy INPUT.glb PLAIN.glb";

/// Most elements an accessor without a bufferView (all zeros, maybe sparse) may claim. Such an
/// accessor has no data to check its count against, so the count is capped instead.
pub const MAX_UNBACKED_ELEMENTS: usize = 1 << 24;

/// Largest input file read (the GLB format's own 4 GiB limit; a .gltf's JSON or an OBJ above
/// it is refused before anything is allocated).
pub const MAX_INPUT_BYTES: u64 = 1 << 32;

/// Decoded bytes any asset may use however small it is (the floor of [`decode_budget`]).
pub const MIN_DECODE_BUDGET: usize = 16 << 20;

/// How many decoded bytes reading an asset with `buffer_bytes` bytes of buffers may cost in
/// total: 16x its bytes (a valid asset decodes each accessor once, at most ~12x its stored
/// size: u8 strip indices -> [u32; 3]) plus [`MIN_DECODE_BUDGET`]. Accessors may alias the
/// same bytes, so "every count is backed by data" alone bounds neither memory nor time; this
/// cap does, for the bake and for `inspect`.
pub fn decode_budget(buffer_bytes: usize) -> usize {
    buffer_bytes
        .saturating_mul(16)
        .saturating_add(MIN_DECODE_BUDGET)
}

/// How a `uri` is to be resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum UriKind {
    /// `data:` URI; decoded in memory.
    Data,
    /// A local file path (percent-decoded), relative to the asset's folder or absolute.
    File(PathBuf),
}

/// Refuses documents that use Draco geometry compression anywhere.
///
/// Checks `extensionsUsed`, `extensionsRequired` and the `extensions` of every primitive and
/// bufferView, so a file that forgets to declare the extension is refused too.
pub fn refuse_compression(json: &Value) -> Result<()> {
    let mut found: Option<&str> = None;
    for key in ["extensionsUsed", "extensionsRequired"] {
        for e in super::array(json, key) {
            if let Some(name) = e.as_str() {
                if COMPRESSION_EXTENSIONS.contains(&name) {
                    found = Some(name);
                }
            }
        }
    }
    let mut objects: Vec<&Value> = super::array(json, "bufferViews").iter().collect();
    for mesh in super::array(json, "meshes") {
        objects.extend(super::array(mesh, "primitives"));
    }
    for o in objects {
        if let Some(ext) = o.get("extensions").and_then(Value::as_object) {
            for name in COMPRESSION_EXTENSIONS {
                if ext.contains_key(name) {
                    found = Some(name);
                }
            }
        }
    }
    if let Some(name) = found {
        bail!(
            "uses {name}: Draco geometry is not decoded by curvbake; decompress first with \
             `{DECOMPRESS_COMMAND}` (or re-export without mesh compression) and bake PLAIN.glb"
        );
    }
    Ok(())
}

/// Classifies a URI and, for a file, checks that it stays inside the asset's folder.
///
/// Allowed without `allow_external`: `data:` URIs and relative paths with no `..` component.
/// With `allow_external`, absolute paths and `..` are accepted too. Network URIs (any other
/// scheme: `http:`, `https:`, `file:` ...) are always refused: nothing is ever fetched.
/// Returns the percent-decoded relative (or absolute) path for files.
pub fn classify_uri(uri: &str, allow_external: bool) -> Result<UriKind> {
    if uri.starts_with("data:") {
        return Ok(UriKind::Data);
    }
    if let Some(scheme) = uri_scheme(uri) {
        bail!("URI '{uri}' has scheme '{scheme}:'; only relative file paths and data: URIs are read (nothing is fetched)");
    }
    let decoded = percent_decode(uri)?;
    if decoded.contains('\0') {
        bail!("URI '{uri}' contains a NUL byte");
    }
    let path = PathBuf::from(&decoded);
    let drive = decoded.len() >= 2
        && decoded.as_bytes()[0].is_ascii_alphabetic()
        && decoded.as_bytes()[1] == b':';
    let absolute =
        path.is_absolute() || drive || decoded.starts_with('/') || decoded.starts_with('\\');
    let parent = path.components().any(|c| matches!(c, Component::ParentDir))
        || decoded.split(['/', '\\']).any(|c| c == "..");
    if (absolute || parent) && !allow_external {
        bail!(
            "URI '{uri}' points outside the asset's folder; pass --allow-external-uris to read it"
        );
    }
    Ok(UriKind::File(path))
}

/// Resolves a file URI path against the asset folder.
pub fn resolve(base_dir: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        base_dir.join(path)
    }
}

/// The scheme of `uri` if it has one (RFC 3986: ALPHA *( ALPHA / DIGIT / "+" / "-" / "." ) ":").
/// A single letter followed by `:` is treated as a Windows drive, i.e. an absolute path.
fn uri_scheme(uri: &str) -> Option<&str> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    if !first.is_ascii_alphabetic()
        || !chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
    {
        return None;
    }
    if scheme.len() == 1 {
        return None;
    }
    Some(scheme)
}

/// Decodes `%XX` escapes (glTF URIs are RFC 3986 encoded). Invalid escapes or non-UTF-8
/// results are errors rather than guesses.
pub fn percent_decode(s: &str) -> Result<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = |c: u8| (c as char).to_digit(16);
            match (
                b.get(i + 1).copied().and_then(hex),
                b.get(i + 2).copied().and_then(hex),
            ) {
                (Some(h), Some(l)) => out.push((h * 16 + l) as u8),
                _ => bail!("URI '{s}' has an invalid %-escape"),
            }
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| crate::Error::new(format!("URI '{s}' is not UTF-8")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn uris_are_contained_unless_allowed() {
        assert_eq!(
            classify_uri("data:application/octet-stream;base64,AA==", false).unwrap(),
            UriKind::Data
        );
        assert_eq!(
            classify_uri("sub/a%20b.bin", false).unwrap(),
            UriKind::File(PathBuf::from("sub/a b.bin"))
        );
        for bad in [
            "../x.bin",
            "/etc/passwd",
            "a/../../x.bin",
            "%2e%2e/x.bin",
            "C:\\x.bin",
            "\\\\host\\x",
        ] {
            let e = classify_uri(bad, false).unwrap_err().to_string();
            assert!(e.contains("--allow-external-uris"), "{bad}: {e}");
            assert!(classify_uri(bad, true).is_ok(), "{bad}");
        }
        for net in [
            "http://example.com/x.bin",
            "https://a/b",
            "file:///etc/passwd",
        ] {
            assert!(classify_uri(net, true)
                .unwrap_err()
                .to_string()
                .contains("nothing is fetched"));
        }
        assert!(percent_decode("%zz").is_err());
    }

    #[test]
    fn compression_is_refused_even_when_undeclared() {
        let declared = json!({"extensionsUsed": ["KHR_draco_mesh_compression"]});
        assert!(refuse_compression(&declared)
            .unwrap_err()
            .to_string()
            .contains("KHR_draco_mesh_compression"));
        let hidden = json!({"meshes": [{"primitives": [{"extensions": {"KHR_draco_mesh_compression": {}}}]}]});
        assert!(refuse_compression(&hidden)
            .unwrap_err()
            .to_string()
            .contains(DECOMPRESS_COMMAND));
        let meshopt = json!({"extensionsUsed": ["EXT_meshopt_compression"]});
        assert!(
            refuse_compression(&meshopt).is_ok(),
            "meshopt is decoded, not refused"
        );
        assert!(refuse_compression(&json!({"extensionsUsed": ["KHR_mesh_quantization"]})).is_ok());
    }
}
