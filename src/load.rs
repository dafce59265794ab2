//! Load: any supported input file (.gltf, .glb, .obj) -> an in-memory [`Document`], the first
//! stage of the pipeline. glTF/GLB go through [`crate::gltf::read`], OBJ through [`crate::obj`].

use crate::gltf::read::{self, ReadOptions};
use crate::gltf::Document;
use crate::obj::ObjNormals;
use crate::{bail, Error, Result};
use std::path::Path;
use std::str::FromStr;

/// `auto` (normals generated, default crease angle) or `none` (`--obj-normals`); the crease
/// angle is a separate setting of [`ObjNormals::Auto`].
impl FromStr for ObjNormals {
    type Err = Error;
    fn from_str(s: &str) -> Result<ObjNormals> {
        match s {
            "auto" => Ok(ObjNormals::default()),
            "none" => Ok(ObjNormals::None),
            _ => crate::bail_usage!("--obj-normals must be auto or none, got '{s}'"),
        }
    }
}

/// Loads .gltf/.glb/.obj by extension (.obj) or content (glTF/GLB).
///
/// `allow_external_uris` lets glTF buffers and images outside the input's folder be read
/// (network URIs never are). Errors name the file.
pub fn load_input(path: &Path, allow_external_uris: bool) -> Result<Document> {
    load_input_with(path, allow_external_uris, ObjNormals::default())
}

/// [`load_input`] with the OBJ normal generation chosen (`--obj-normals`).
pub fn load_input_with(
    path: &Path,
    allow_external_uris: bool,
    obj_normals: ObjNormals,
) -> Result<Document> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => crate::obj::load_obj_with(path, obj_normals).map(|(d, _)| d),
        Some("gltf") | Some("glb") => read::load(
            path,
            ReadOptions {
                allow_external_uris,
            },
        ),
        _ => bail!("{}: input must be .gltf, .glb or .obj", path.display()),
    }
}
