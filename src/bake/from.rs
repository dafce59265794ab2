//! `--from SOURCE`: a bake whose values are another file's baked curvature, sampled at the
//! closest point of the source's surface (a hand-made LOD shaded exactly like its LOD0).
//!
//! [`Source::read`] takes a document whose primitives carry verified bake records (see
//! [`super::record`]), decodes each record's attribute back to the baked values (through the
//! pack's encoding) and builds, per source mesh, one [`SurfaceSampler`] over its baked
//! primitives, in the source's bake units (mesh positions times its recorded space scale).
//! The bake then samples it at every welded vertex of the target's paired mesh instead of
//! estimating: target mesh `m` pairs with source mesh `m` when both files have as many
//! meshes, and every target mesh with the source's one baked mesh otherwise.

use super::group::{self, Prim};
use super::record::{BakeRecord, FromRecord, RecordEntry, RecordStatus};
use crate::gltf::pack::{color1_decode, Pack, ValueEncoding};
use crate::gltf::{accessor, Document};
use crate::transfer::SurfaceSampler;
use crate::{bail, Context, Result};

/// A source file's baked values, ready to be sampled.
#[derive(Debug, Clone)]
pub struct Source {
    /// The source's file name, as recorded (`from.file`).
    pub file: String,
    /// Whether the values were baked now (the source had no record) rather than read.
    pub baked_now: bool,
    /// Mesh count of the source document (for the pairing rule).
    mesh_count: usize,
    /// Per source mesh: its baked surface (`None`: nothing of it was baked).
    meshes: Vec<Option<SourceMesh>>,
}

#[derive(Debug, Clone)]
struct SourceMesh {
    /// Samples (H) or (H, k1, k2) per vertex.
    sampler: SurfaceSampler,
    /// The record of the mesh's first baked primitive: the settings its values were baked at.
    record: BakeRecord,
    /// Bounding-box diagonal of the sampled surface (bake units).
    diagonal: f64,
    /// Its index among the source's meshes.
    mesh: usize,
}

/// What one target group gets from the source.
pub(super) struct Sampled {
    /// Values per welded vertex.
    pub mean: Vec<f64>,
    /// (k1, k2) per welded vertex, when asked for and the source has them.
    pub principal: Option<(Vec<f64>, Vec<f64>)>,
    /// The source mesh's record (its settings are the values' settings).
    pub record: BakeRecord,
    /// What the target's record says about the source.
    pub from: FromRecord,
}

impl Source {
    /// The baked values of `doc` (the file `file`), or `None` when no primitive carries a
    /// verified record. Where every baked primitive of a mesh recorded `<attribute>_PRINCIPAL`,
    /// the principal curvatures are read too.
    pub fn read(doc: &Document, file: &str, baked_now: bool) -> Result<Option<Source>> {
        let (_, selected) = super::select(doc, &[], false)?;
        let mut budget = crate::gltf::safety::decode_budget(doc.buffers.iter().map(Vec::len).sum());
        let mesh_count = doc.array("meshes").len();
        let mut meshes = vec![None; mesh_count];
        for (m, slot) in meshes.iter_mut().enumerate() {
            let baked: Vec<(usize, BakeRecord, Vec<RecordEntry>)> = selected
                .iter()
                .enumerate()
                .filter(|(_, p)| p.mesh == m)
                .filter_map(|(i, p)| {
                    let pj = super::prim_json(doc, p.mesh, p.prim);
                    match BakeRecord::check(doc, pj) {
                        RecordStatus::Verified(r, e) => Some((i, *r, e)),
                        _ => None,
                    }
                })
                .collect();
            if baked.is_empty() {
                continue;
            }
            let ctx = || format!("mesh {m}");
            *slot = Some(source_mesh(doc, &selected, &baked, &mut budget).with_context(ctx)?);
        }
        if meshes.iter().all(Option::is_none) {
            return Ok(None);
        }
        Ok(Some(Source {
            file: file.to_string(),
            baked_now,
            mesh_count,
            meshes,
        }))
    }

    /// The record of the first baked source mesh (the settings the values were baked at).
    pub fn first_record(&self) -> &BakeRecord {
        &self
            .meshes
            .iter()
            .flatten()
            .next()
            .expect("read keeps a baked mesh")
            .record
    }

    /// The source mesh target mesh `mesh` (of `target_meshes`) samples.
    fn pair(&self, mesh: usize, target_meshes: usize) -> Result<&SourceMesh> {
        let baked: Vec<usize> = (0..self.meshes.len())
            .filter(|&i| self.meshes[i].is_some())
            .collect();
        let pick = if target_meshes == self.mesh_count {
            mesh
        } else if baked.len() == 1 {
            baked[0]
        } else {
            bail!(
                "--from {}: cannot pair meshes: this file has {target_meshes} and the source {} ({} baked); give both the same meshes, or a source with one baked mesh",
                self.file, self.mesh_count, baked.len()
            );
        };
        match self.meshes[pick].as_ref() {
            Some(s) => Ok(s),
            None => bail!(
                "--from {}: its mesh {pick} has no baked curvature to sample",
                self.file
            ),
        }
    }

    /// The source's values at the closest source point of each of `positions` (target mesh
    /// `mesh` of `target_meshes`, welded, in bake units).
    pub(super) fn sample(
        &self,
        mesh: usize,
        target_meshes: usize,
        positions: &[[f64; 3]],
        principal: bool,
    ) -> Result<Sampled> {
        let s = self.pair(mesh, target_meshes)?;
        let out = s.sampler.sample_all(positions)?;
        let ch = s.sampler.channels();
        let column =
            |c: usize| -> Vec<f64> { out.values.iter().skip(c).step_by(ch).copied().collect() };
        let max_distance = out.max_distance();
        Ok(Sampled {
            mean: column(0),
            principal: (principal && ch == 3).then(|| (column(1), column(2))),
            record: s.record.clone(),
            from: FromRecord {
                file: self.file.clone(),
                mesh: s.mesh,
                values: if self.baked_now { "baked" } else { "recorded" }.into(),
                max_distance,
                max_distance_fraction: if s.diagonal > 0.0 {
                    max_distance / s.diagonal
                } else {
                    0.0
                },
            },
        })
    }
}

/// One source mesh's surface and values: its baked primitives' geometry (decoded as a bake
/// decodes a group), scaled by the recorded space, with each primitive's values decoded from
/// its verified entries (`baked[k] = (selection index, record, entries)`).
fn source_mesh(
    doc: &Document,
    selected: &[Prim],
    baked: &[(usize, BakeRecord, Vec<RecordEntry>)],
    budget: &mut usize,
) -> Result<SourceMesh> {
    let members: Vec<usize> = baked.iter().map(|b| b.0).collect();
    let gg = group::group_geometry(doc, selected, &members, budget)?;
    let principal_of = |r: &BakeRecord, e: &[RecordEntry]| {
        let name = &r.principal.as_ref()?.attribute;
        e.iter()
            .find(|x| x.target.is_none() && &x.name == name)
            .cloned()
    };
    let principal = baked.iter().all(|(_, r, e)| principal_of(r, e).is_some());
    let ch = if principal { 3 } else { 1 };
    let mut values = vec![0.0; gg.vertices * ch];
    for (i, r, e) in baked {
        let p = &selected[*i];
        let c = || format!("primitive {}", p.prim);
        let (_, lo, hi) = gg.span(p.position);
        let mean = baked_values(doc, r, &e[0]).with_context(c)?;
        let k = match principal_of(r, e).filter(|_| principal) {
            Some(pe) => accessor::decode(doc, pe.accessor).with_context(c)?.values,
            None => Vec::new(),
        };
        if mean.len() != hi - lo || (principal && k.len() != 2 * (hi - lo)) {
            bail!(
                "primitive {}: its curvature has {} values for {} vertices",
                p.prim,
                mean.len(),
                hi - lo
            );
        }
        for (v, h) in (lo..hi).zip(mean) {
            values[v * ch] = h;
        }
        if principal {
            for (j, v) in (lo..hi).enumerate() {
                values[v * ch + 1] = k[2 * j];
                values[v * ch + 2] = k[2 * j + 1];
            }
        }
    }
    let record = baked[0].1.clone();
    let scale = record.space.as_ref().map_or(1.0, |s| s.scale);
    let positions: Vec<[f64; 3]> = gg.positions.iter().map(|p| p.map(|x| x * scale)).collect();
    let diagonal = crate::mesh::bbox_diagonal(&positions);
    let sampler = SurfaceSampler::new(&positions, &gg.triangles, values, ch)?;
    Ok(SourceMesh {
        sampler,
        record,
        diagonal,
        mesh: selected[baked[0].0].mesh,
    })
}

/// The baked values H of a verified record's main entry, decoded through its pack.
fn baked_values(doc: &Document, r: &BakeRecord, main: &RecordEntry) -> Result<Vec<f64>> {
    let pack: Pack = r.pack.parse()?;
    let layout = pack.layout();
    let d = accessor::decode(doc, main.accessor)?;
    let c = d.layout.components;
    let rows = d.values.chunks_exact(c);
    Ok(match layout.encoding {
        ValueEncoding::Float => rows.map(|e| e[layout.channel]).collect(),
        ValueEncoding::ColorChannel => {
            let Some(enc) = r.encoding.as_ref() else {
                bail!("a colour record without its encoding");
            };
            rows.map(|e| e[layout.channel] * enc.scale + enc.offset)
                .collect()
        }
        ValueEncoding::FixedCode => rows.map(|e| color1_decode(e[0], e[1])).collect(),
    })
}
