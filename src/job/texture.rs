//! `texture_file`: a mesh's curvature rasterised into its UV layout, written into the glTF
//! (image, sampler, texture, the material's record) and optionally as a PNG file.
//!
//! load -> bake in memory (a copy; the output carries the map, not the attribute) -> per
//! material: gather the UV triangles -> rasterise (the mesh's own values, or a high-poly
//! source's) -> pad -> encode -> embed -> write all-or-nothing.

use super::{apply_calibrated_curvature, check_load, guard_inputs, BakeSettings};
use crate::bake::{self, BakeOptions};
use crate::curvature::ScaleLength;
use crate::gltf::pack::Pack;
use crate::gltf::write::{self, WriteOptions};
use crate::gltf::{accessor, Document};
use crate::memory;
use crate::texture::embed::{self, MapRecord};
use crate::texture::source::{Projection, ProjectionCounts, Source};
use crate::texture::surface::{self, UvSurface};
use crate::texture::{self, Channels, Depth, MapCounts, MapOptions, RangeChoice, VertexValues};
use crate::{bail, bail_usage, Context, Result};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The attribute the in-memory bake writes (never reaches the output).
const VALUES_ATTRIBUTE: &str = "_CURVATURE";

/// Working memory of a `--from` source per triangle: the ray and closest-point trees (f32
/// and f64 copies of the corners, nodes, indices) and the triangle soup.
const SOURCE_BYTES_PER_TRIANGLE: u64 = 240;

/// The default cage distance: 2 % of the low-poly's bounding-box diagonal.
pub const DEFAULT_CAGE: ScaleLength = ScaleLength::Diagonal(0.02);

/// How a map is made and stored (everything but the files).
#[derive(Debug, Clone, PartialEq)]
pub struct TextureSettings {
    /// The curvature (preset, flags, weld tolerance, space, OBJ normals, URIs, memory): the
    /// bake's own settings; pack, morph targets, effects and profiles do not apply.
    pub bake: BakeSettings,
    /// Size, supersampling and padding.
    pub map: MapOptions,
    /// The UV set (`TEXCOORD_n`).
    pub uv: u32,
    /// One signed channel or concave/convex.
    pub channels: Channels,
    /// 8 or 16 bits per channel.
    pub depth: Depth,
    /// The range at full scale.
    pub range: RangeChoice,
    /// With a source (`--from`): how far along the low-poly's normal, either way, a texel
    /// looks for the source before taking its closest point (units of the low-poly's mesh, or
    /// a fraction of its bounding-box diagonal).
    pub cage: ScaleLength,
}

impl Default for TextureSettings {
    fn default() -> Self {
        TextureSettings {
            bake: BakeSettings::default(),
            map: MapOptions::default(),
            uv: 0,
            channels: Channels::default(),
            depth: Depth::default(),
            range: RangeChoice::default(),
            cage: DEFAULT_CAGE,
        }
    }
}

impl TextureSettings {
    /// The bake options of the in-memory bake; usage errors name the flag.
    fn options(&self) -> Result<BakeOptions> {
        let b = &self.bake;
        if b.pack != Pack::Custom || b.morph_targets || b.effects.is_some() || b.profile.is_some() {
            bail_usage!("texture: --pack, --morph-targets, --effects and --profile do not apply (the map holds the mean curvature)");
        }
        self.map.validate()?;
        let mut o = b.options()?;
        o.attribute = VALUES_ATTRIBUTE.into();
        Ok(o)
    }
}

/// One map job: `input` -> `output` (.glb or .gltf) with the map embedded, and the PNG at
/// `image` when given.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureJob {
    /// A .gltf, .glb or .obj file with UVs.
    pub input: PathBuf,
    /// The .glb or .gltf to write.
    pub output: PathBuf,
    /// Also write the map as this PNG file (one material only).
    pub image: Option<PathBuf>,
    /// A high-poly source whose curvature the map carries (`--from`), in the input's mesh
    /// space; `None`: the input's own curvature.
    pub from: Option<PathBuf>,
    /// How to make the map.
    pub settings: TextureSettings,
}

/// One material's map, as reported.
#[derive(Debug, Clone, PartialEq)]
pub struct MapReport {
    /// The material holding the map.
    pub material: usize,
    /// The texture written.
    pub texture: usize,
    /// Triangles rasterised.
    pub triangles: usize,
    /// What the rasteriser counted.
    pub counts: MapCounts,
    /// With a source: how the texels found it.
    pub projection: Option<ProjectionCounts>,
    /// |H| at full scale.
    pub range: f64,
    /// Whether it is the asset's robust range.
    pub robust: bool,
    /// Covered texels beyond the range.
    pub clipped: usize,
    /// PNG bytes.
    pub png_bytes: usize,
}

/// What a map job did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TextureReport {
    /// One entry per material with a map.
    pub maps: Vec<MapReport>,
    /// Triangle primitives left out because they lack the UV set.
    pub without_uvs: Vec<(usize, usize)>,
    /// Warnings and notes of the in-memory bake.
    pub notes: Vec<String>,
    /// With a source: the cage distance in force (mesh units).
    pub cage: Option<f64>,
    /// Wall time of the whole job.
    pub seconds: f64,
}

impl TextureReport {
    /// The report as JSON (counts per map).
    pub fn to_json(&self) -> Value {
        let maps: Vec<Value> = self
            .maps
            .iter()
            .map(|m| {
                let c = &m.counts;
                json!({
                    "material": m.material, "texture": m.texture, "triangles": m.triangles,
                    "texels": {"full": c.full, "partial": c.partial, "padded": c.padded,
                               "empty": c.empty, "overlapping": c.raster.overlapping_texels,
                               "clipped": m.clipped},
                    "triangles_mirrored": c.raster.mirrored_triangles,
                    "triangles_degenerate": c.raster.degenerate_triangles,
                    "triangles_outside_unit_square": c.raster.outside_triangles,
                    "range": m.range, "range_from": if m.robust { "robust" } else { "fixed" },
                    "png_bytes": m.png_bytes,
                    "source_samples": m.projection.map(|p| json!({"ray_hits": p.ray_hits,
                        "closest_point": p.closest_point, "missed": p.missed})),
                })
            })
            .collect();
        json!({"maps": maps, "without_uvs": self.without_uvs, "notes": self.notes,
               "cage": self.cage, "seconds": self.seconds})
    }
}

/// Makes the curvature map of `job.input` and writes `job.output` (and `job.image`).
///
/// Usage errors come before any file is read; an input without the UV set is refused with
/// how to add one; nothing is written on error. Cost: the bake (of the input, or of the
/// `--from` source), then per material O(texels x samples^2) plus one surface query per
/// covered texel and triangle.
pub fn texture_file(job: &TextureJob) -> Result<TextureReport> {
    let start = Instant::now();
    let s = &job.settings;
    let mut opts = s.options()?;
    write::Format::from_path(&job.output)?;
    let (input, output) = (job.input.as_path(), job.output.as_path());
    let file = input.display().to_string();
    let limit = s.bake.limit()?;
    let texels = (s.map.size * s.map.size) as u64;
    let mut doc = load_checked(input, s, &limit, texels * 24, 0)?;
    let mut guard = guard_inputs(&doc, input);
    let high = match &job.from {
        Some(h) => {
            let hdoc = load_checked(h, s, &limit, 0, SOURCE_BYTES_PER_TRIANGLE)?;
            guard.protect(h, "the --from source");
            for p in write::referenced_files(&hdoc) {
                guard.protect(&p, "a file the --from source references");
            }
            Some((h.as_path(), hdoc))
        }
        None => None,
    };
    if !guard.is_protected(output) {
        guard.claim(output, "-o")?;
    }
    if let Some(img) = &job.image {
        guard.claim(img, "--image")?;
    }
    let prims = surface::triangle_primitives(&doc, s.uv);
    let with_uvs: Vec<(usize, usize)> = prims.iter().filter(|p| p.1).map(|p| p.0).collect();
    if with_uvs.is_empty() {
        bail!("{file}: no triangle primitive has TEXCOORD_{} (UVs): unwrap the mesh first (e.g. Blender's Smart UV Project, or xatlas) or choose another UV set with --uv N", s.uv);
    }
    apply_calibrated_curvature(&doc, &s.bake.curvature, &mut opts).with_context(|| file.clone())?;
    embed::explicit_materials(&mut doc, &with_uvs)?;
    let (surfaces, values, bake_report) = match high {
        None => {
            let (surfaces, r) =
                own_values(&doc, &with_uvs, s, &opts).with_context(|| file.clone())?;
            (surfaces, None, r)
        }
        Some((path, hdoc)) => {
            let surfaces =
                surface::gather(&doc, &with_uvs, s.uv, None).with_context(|| file.clone())?;
            let (source, r) =
                source_values(hdoc, &opts).with_context(|| format!("--from {}", path.display()))?;
            (surfaces, Some(source), r)
        }
    };
    if surfaces.len() > 1 && job.image.is_some() {
        bail_usage!(
            "--image writes one map, but {file} has {} materials with UVs",
            surfaces.len()
        );
    }
    let record = MapRecord {
        texcoord: s.uv,
        size: s.map.size,
        normalize: opts.curvature.normalize.to_string(),
        normalization_factor: bake_report
            .normalization_factor
            .first()
            .copied()
            .unwrap_or(1.0),
        from_source: values.is_some(),
    };
    let mut report = TextureReport {
        without_uvs: prims.iter().filter(|p| !p.1).map(|p| p.0).collect(),
        notes: bake_report
            .warnings
            .iter()
            .chain(&bake_report.notes)
            .cloned()
            .collect(),
        ..TextureReport::default()
    };
    // A cage of `auto` (no length of its own) is the default cage.
    let cage = values.as_ref().and_then(|_| {
        let d = diagonal(&surfaces);
        s.cage.resolve(d).or(DEFAULT_CAGE.resolve(d))
    });
    let mut image_bytes = None;
    for sfc in &surfaces {
        let (map_report, png) = one_map(&mut doc, sfc, s, &record, values.as_ref().zip(cage))
            .with_context(|| format!("{file}: material {}", sfc.material))?;
        report.maps.push(map_report);
        image_bytes = Some(png);
    }
    report.cage = cage;
    write_outputs(
        &doc,
        input,
        output,
        job.image.as_deref(),
        image_bytes,
        s.bake.overwrite_input,
    )?;
    report.seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// Loads `path` after the memory checks (the load, then the bake plus `extra` bytes and
/// `per_triangle` bytes per triangle).
fn load_checked(
    path: &Path,
    s: &TextureSettings,
    limit: &Option<crate::memory::Limit>,
    extra: u64,
    per_triangle: u64,
) -> Result<Document> {
    check_load(path, limit)?;
    let doc = crate::load::load_input_with(path, s.bake.allow_external_uris, s.bake.obj_normals)?;
    let held: usize = doc.buffers.iter().map(Vec::len).sum();
    let need = memory::bake_need(&doc, false, false)
        .saturating_add(2 * held as u64)
        .saturating_add(extra)
        .saturating_add(surface::triangle_count(&doc).saturating_mul(per_triangle));
    memory::check(need, limit, "the map").with_context(|| path.display().to_string())?;
    Ok(doc)
}

/// The input's own bake: its UV surfaces with the values per vertex, and the bake's report.
fn own_values(
    doc: &Document,
    prims: &[(usize, usize)],
    s: &TextureSettings,
    opts: &BakeOptions,
) -> Result<(Vec<UvSurface>, bake::Report)> {
    let mut baked = doc.clone();
    let r = bake::bake(&mut baked, opts, &mut |_, _| {})?;
    let values = |m, p| baked_values(&baked, m, p);
    Ok((surface::gather(doc, prims, s.uv, Some(&values))?, r))
}

/// The `--from` source's bake as a [`Source`]: every baked triangle primitive's triangles in
/// mesh space, with its values, and the bake's report.
fn source_values(mut doc: Document, opts: &BakeOptions) -> Result<(Source, bake::Report)> {
    let r = bake::bake(&mut doc, opts, &mut |_, _| {})?;
    let prims: Vec<(usize, usize)> = surface::triangle_primitives(&doc, 0)
        .into_iter()
        .map(|p| p.0)
        .collect();
    let values = |m, p| baked_values(&doc, m, p);
    let soup = surface::soup(&doc, &prims, &values)?;
    if soup.triangles.is_empty() {
        bail!("no triangle primitive to sample");
    }
    let source = Source::new(&soup.positions, soup.triangles, soup.values)?;
    Ok((source, r))
}

/// The bounding-box diagonal of every surface's positions (mesh units).
fn diagonal(surfaces: &[UvSurface]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in surfaces.iter().flat_map(|s| &s.positions) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let d = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    if d.is_finite() {
        d
    } else {
        0.0
    }
}

/// Rasterises, encodes and embeds the map of one material (its own values, or `source`
/// within the cage distance); returns its report and PNG.
fn one_map(
    doc: &mut Document,
    sfc: &UvSurface,
    s: &TextureSettings,
    record: &MapRecord,
    source: Option<(&Source, f64)>,
) -> Result<(MapReport, Vec<u8>)> {
    let (map, projection) = match source {
        None => {
            let values = VertexValues {
                triangles: &sfc.triangles,
                values: &sfc.values,
            };
            (
                texture::rasterize(&sfc.uvs, &sfc.triangles, &values, &s.map)?,
                None,
            )
        }
        Some((src, cage)) => {
            let proj = Projection::new(src, sfc, cage)?;
            let map = texture::rasterize(&sfc.uvs, &sfc.triangles, &proj, &s.map)?;
            (map, Some(proj.counts()))
        }
    };
    let enc = map.encode(s.channels, s.depth, s.range)?;
    let texture = embed::embed(doc, &enc, sfc.material, record)?;
    let r = MapReport {
        material: sfc.material,
        texture,
        triangles: sfc.triangles.len(),
        counts: map.counts,
        projection,
        range: enc.range,
        robust: enc.robust,
        clipped: enc.clipped,
        png_bytes: enc.png.len(),
    };
    Ok((r, enc.png))
}

/// The in-memory bake's values of primitive (`m`, `p`), `None` if it was not baked.
fn baked_values(baked: &Document, m: usize, p: usize) -> Result<Option<Vec<f64>>> {
    let attrs = &baked.json["meshes"][m]["primitives"][p]["attributes"];
    let Some(acc) = attrs.get(VALUES_ATTRIBUTE).and_then(Value::as_u64) else {
        return Ok(None);
    };
    let d = accessor::decode(baked, acc as usize)?;
    Ok(Some(d.values))
}

/// Writes the document (and the PNG), all-or-nothing.
fn write_outputs(
    doc: &Document,
    input: &Path,
    output: &Path,
    image: Option<&Path>,
    png: Option<Vec<u8>>,
    overwrite_input: bool,
) -> Result<()> {
    let mut protected = vec![input.to_path_buf()];
    protected.extend(write::referenced_files(doc));
    let mut plan = write::prepare(
        doc,
        output,
        &WriteOptions {
            overwrite_input,
            protected,
        },
    )?;
    if let (Some(path), Some(bytes)) = (image, png) {
        plan.add_file(path, "--image", bytes)
            .with_context(|| format!("--image {}", path.display()))?;
    }
    plan.commit()
}
