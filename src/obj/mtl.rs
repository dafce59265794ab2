//! MTL material libraries: read only inside the OBJ's folder, and only what becomes glTF
//! (`newmtl` name, `Kd`, `d`).
//!
//! A malformed statement (e.g. `Kd 1`, `d x`) is skipped with a warning naming the file and
//! line, and the rest of the library is used: viewers and DCC importers read such files, and
//! one bad colour should not cost every material its name. The other statements tobj checked
//! (`Ka`, `Ks`, `Ke`, `Ns`, `Ni`, `illum`, texture maps) are validated the same way, so a
//! library reads the same as before wherever it was well-formed.

use std::collections::HashMap;
use std::path::{Component, Path};

/// One material as the glTF writer needs it.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Material {
    pub name: String,
    pub diffuse: Option<[f32; 3]>,
    pub dissolve: Option<f32>,
}

/// Largest material library read (MTL files are small text; a bigger one is not read).
const MAX_MTL_BYTES: u64 = 64 << 20;

/// Every library named by `mtllib`, merged in file order (a later name wins, as in tobj).
#[derive(Debug, Default)]
pub(super) struct Libraries {
    pub materials: Vec<Material>,
    pub by_name: HashMap<String, usize>,
    /// What could not be read, one line each.
    pub warnings: Vec<String>,
}

impl Libraries {
    /// Reads the library `mtl` (as written after `mtllib`) relative to `base`, the OBJ's folder.
    /// A library outside the folder, unreadable or not a regular file is not read (a warning).
    pub fn load(&mut self, base: &Path, mtl: &str) {
        let mtl_path = Path::new(mtl);
        let inside = mtl_path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
        if !inside {
            self.warnings.push(format!(
                "material library '{mtl}' is outside the OBJ's folder: not read"
            ));
            return;
        }
        // A regular file whose real path is inside the folder (no FIFO, no symlink out).
        let bytes = crate::files::contained(base, mtl_path, false)
            .and_then(|p| crate::files::read_regular(&p, MAX_MTL_BYTES));
        let bytes = match bytes {
            Ok(b) => b,
            Err(e) => {
                self.warnings.push(format!(
                    "material library '{mtl}' not read ({e}): default material used"
                ));
                return;
            }
        };
        let (materials, skipped) = parse_mtl(&bytes);
        for (line, what) in skipped {
            self.warnings.push(format!(
                "material library '{mtl}' line {line}: {what}: line skipped"
            ));
        }
        let offset = self.materials.len();
        // Within one library the last material of a name wins, as across libraries.
        for (i, m) in materials.iter().enumerate() {
            self.by_name.insert(m.name.clone(), offset + i);
        }
        self.materials.extend(materials);
    }
}

/// Parses MTL text: the materials in order, and the malformed statements skipped (line, what).
pub(super) fn parse_mtl(bytes: &[u8]) -> (Vec<Material>, Vec<(usize, String)>) {
    let text = String::from_utf8_lossy(bytes);
    let mut materials = Vec::new();
    let mut skipped = Vec::new();
    let mut current: Option<Material> = None;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        let mut words = line.split_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        let problem = match keyword {
            "newmtl" => {
                materials.extend(current.take());
                let name = line[6..].trim();
                if name.is_empty() {
                    // Statements up to the next `newmtl` belong to no material.
                    current = None;
                    Some("'newmtl' without a name".to_owned())
                } else {
                    current = Some(Material {
                        name: name.to_owned(),
                        ..Material::default()
                    });
                    None
                }
            }
            "Kd" | "Ka" | "Ks" | "Ke" => match three_numbers(words) {
                Ok(rgb) => {
                    if let (Some(m), "Kd") = (current.as_mut(), keyword) {
                        m.diffuse = Some(rgb);
                    }
                    None
                }
                Err(e) => Some(format!("'{keyword}' {e}")),
            },
            "d" | "Ns" | "Ni" => match words.next().map(str::parse::<f32>) {
                Some(Ok(x)) => {
                    if let (Some(m), "d") = (current.as_mut(), keyword) {
                        m.dissolve = Some(x);
                    }
                    None
                }
                _ => Some(format!("'{keyword}' needs a number")),
            },
            "illum" => match words.next().map(str::parse::<u8>) {
                Some(Ok(_)) => None,
                _ => Some("'illum' needs a model number (0-255)".to_owned()),
            },
            "map_Ka" | "map_Kd" | "map_Ks" | "map_Bump" | "map_bump" | "map_Ns" | "map_ns"
            | "map_NS" | "bump" | "map_d" => words
                .next()
                .is_none()
                .then(|| format!("'{keyword}' needs a file name")),
            _ => None,
        };
        if let Some(what) = problem {
            skipped.push((k + 1, what));
        }
    }
    materials.extend(current);
    (materials, skipped)
}

/// The first three words as numbers (more are ignored).
fn three_numbers<'a>(mut words: impl Iterator<Item = &'a str>) -> Result<[f32; 3], String> {
    let mut rgb = [0.0f32; 3];
    for (k, c) in rgb.iter_mut().enumerate() {
        match words.next().map(str::parse::<f32>) {
            Some(Ok(x)) => *c = x,
            Some(Err(_)) => return Err(format!("component {} is not a number", k + 1)),
            None => return Err(format!("needs 3 numbers, has {k}")),
        }
    }
    Ok(rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_colour_lines_are_skipped_and_the_rest_is_read() {
        let text = b"newmtl red\nKd 1\nd 0.5\nnewmtl blue\nKd 0 0 1\nKs 1 x 0\nKa\n";
        let (m, skipped) = parse_mtl(text);
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].name, "red");
        assert_eq!(m[0].diffuse, None);
        assert_eq!(m[0].dissolve, Some(0.5));
        assert_eq!(m[1].diffuse, Some([0.0, 0.0, 1.0]));
        let lines: Vec<usize> = skipped.iter().map(|s| s.0).collect();
        assert_eq!(lines, [2, 6, 7], "{skipped:?}");
        assert!(
            skipped[0].1.contains("needs 3 numbers, has 1"),
            "{skipped:?}"
        );
    }

    #[test]
    fn latin1_names_are_read_lossily() {
        let (m, skipped) = parse_mtl(b"newmtl caf\xe9\nKd 1 1 1\n# \xff\n");
        assert!(skipped.is_empty());
        assert_eq!(m[0].name, "caf\u{fffd}");
    }
}
