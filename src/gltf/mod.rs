//! glTF reading and lossless writing (JSON edited, binary data kept byte-identical).
//!
//! # The in-memory model: [`Document`]
//!
//! ```text
//! pub struct Document {
//!     pub json: serde_json::Value,   // the glTF JSON, key order preserved (preserve_order)
//!     pub buffers: Vec<Vec<u8>>,     // bytes of json["buffers"][i], same index, len >= byteLength
//!     pub path: PathBuf,             // the file it came from (errors, relative URIs)
//!     pub kind: SourceKind,          // Gltf | Glb | Obj
//! }
//! ```
//!
//! Every reader produces a `Document`: [`read::load`] for .gltf/.glb, `crate::obj` for .obj
//! (which builds the JSON itself and puts all its data in one buffer without a `uri`, exactly
//! like a GLB's BIN chunk; its `byteLength` must equal `buffers[0].len()`, as the readers
//! guarantee by truncating to `byteLength`). The bake edits `json` and appends to `buffers[0]`; the writer
//! ([`mod@write`]) serialises it as .gltf + .bin or .glb. Nothing here knows about curvature.
//!
//! Module map: `safety` (URI policy, refused extensions, size limits), [`meshopt`]
//! (EXT/KHR_meshopt_compression decoded into plain bufferViews), [`datauri`] (base64
//! data URIs), [`glb`] (the binary container: parse and write), [`read`] (file -> Document), [`accessor`]
//! (bounds-checked accessor decoding, sparse, normalized, quantized), `geometry` (primitive
//! modes -> triangle lists), [`nodes`] (node transforms, instance scales), `append`
//! (new accessors/bufferViews into buffer 0), [`pack`] (attribute packing modes),
//! [`materials`] (effects written into material extras), [`mod@write`] (serialise, atomic write).

pub mod accessor;
pub(crate) mod append;
pub mod datauri;
pub mod fields;
pub(crate) mod geometry;
pub mod glb;
pub mod materials;
pub mod meshopt;
pub mod nodes;
pub mod pack;
pub(crate) mod prune;
pub mod read;
pub mod refs;
pub(crate) mod safety;
pub mod write;

pub use fields::array;

use crate::Result;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Where a [`Document`] came from. Decides nothing about the output format (the output
/// path's extension does); used for messages and for where buffer 0's bytes live.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SourceKind {
    /// A .gltf JSON file (buffers external files or data URIs).
    Gltf,
    /// A .glb binary container (buffer 0 may be the BIN chunk).
    Glb,
    /// Converted from Wavefront OBJ in memory (buffer 0 holds all data, no `uri`).
    Obj,
}

/// An in-memory glTF asset: JSON plus the bytes of every buffer. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Document {
    /// The glTF JSON with key order preserved.
    pub json: Value,
    /// `buffers[i]` holds the bytes of `json["buffers"][i]`; at least `byteLength` long.
    pub buffers: Vec<Vec<u8>>,
    /// The file this document was read from (for error messages and relative URIs).
    pub path: PathBuf,
    /// What the document was read from (`.gltf`, `.glb` or `.obj`).
    pub kind: SourceKind,
}

impl Document {
    /// The folder relative URIs resolve against.
    pub fn base_dir(&self) -> &Path {
        match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        }
    }

    /// `json[key]` as an array slice, or empty when absent.
    pub fn array(&self, key: &str) -> &[Value] {
        array(&self.json, key)
    }
}

/// Reads only the JSON of a .gltf or .glb file (no buffers loaded, no URIs touched).
///
/// For callers that need materials or other JSON-only data (e.g. `shader --scene`).
/// Errors name the file; a GLB container is validated as in [`read::load`].
pub fn read_json(path: &Path) -> Result<Value> {
    read::read_json(path)
}
