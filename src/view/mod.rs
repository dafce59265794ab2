//! `curvbake view`: one self-contained HTML page to tune the curvature lighting of one mesh by
//! eye (three.js and the mesh embedded; it opens from disk, fetches nothing).
//!
//! Pipeline: the mesh welded as the bake welds it ([`crate::lighting::source`]) -> its baked
//! curvature read back through each primitive's bake record (float packs: `custom`,
//! `texcoord:N`; the caller bakes in memory first when [`baked_curvature`] finds none) ->
//! the effects (the materials', or the caller's) and the scale `C = -H * scale` they apply to
//! -> optionally the ray-traced AO per vertex ([`crate::lighting::ao`]) -> the page
//! (`html.rs`, `page.html`), which shades with the shipped GLSL snippet
//! (`shader_snippets/curvature_lighting.glsl`, embedded at build time), verbatim.

mod html;

use crate::bake::record::BakeRecord;
use crate::gltf::pack::{Pack, ValueEncoding};
use crate::gltf::{accessor, array, geometry, Document};
use crate::lighting::ao::ambient_occlusion;
use crate::lighting::source::{mesh_sources, MeshSource};
use crate::lighting::{RayOptions, Surface};
use crate::shading::effects::{lighting_scale, EffectSet, Effects, EXTRAS_KEY};
use crate::{bail, bail_usage, Context, Result};
use serde_json::{json, Value};
use std::str::FromStr;

/// When the page carries the ray-traced AO overlay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AoChoice {
    /// When a material of the mesh was calibrated, traced as its calibration record says
    /// (rays, distance, seed): the AO its ambient attenuation was fitted to.
    #[default]
    Auto,
    /// Always (the calibration record's ray settings when there is one, else the options').
    On,
    /// Never.
    Off,
}

impl FromStr for AoChoice {
    type Err = crate::Error;
    fn from_str(s: &str) -> Result<AoChoice> {
        match s {
            "auto" => Ok(AoChoice::Auto),
            "on" => Ok(AoChoice::On),
            "off" => Ok(AoChoice::Off),
            _ => bail_usage!("--ao must be auto, on or off, got '{s}'"),
        }
    }
}

/// What the page shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewOptions {
    /// Index in `meshes`.
    pub mesh: usize,
    /// Effects to tune; `None`: the materials' own, both effects with default parameters
    /// when none calls for any.
    pub effects: Option<Effects>,
    /// The AO overlay.
    pub ao: AoChoice,
    /// How the AO is traced when no calibration record says.
    pub rays: RayOptions,
    /// The bake's weld tolerance (mesh units).
    pub weld_tolerance: f64,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            mesh: 0,
            effects: None,
            ao: AoChoice::Auto,
            rays: RayOptions::default(),
            weld_tolerance: 0.0,
        }
    }
}

/// The page and what went into it.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// The HTML document.
    pub html: String,
    /// Welded vertices and triangles drawn.
    pub vertices: usize,
    /// Triangles drawn.
    pub triangles: usize,
    /// The effects the page starts from.
    pub effects: Effects,
    /// `C = -H * scale` the page starts from.
    pub scale: f64,
    /// Whether the AO overlay is in the page.
    pub ao: bool,
    /// What the user should know (effects chosen for them, an in-memory bake).
    pub notes: Vec<String>,
}

/// The baked values of one mesh, per vertex of its triangle primitives concatenated as
/// [`mesh_sources`] concatenates them (`None` on a primitive without a bake record: its
/// material called for no effect, so the bake skipped it), and the first primitive's record.
struct Baked {
    h: Vec<Option<f64>>,
    record: BakeRecord,
}

/// True when mesh `mesh` carries curvature the page can read: some triangle primitive has a
/// valid bake record of a float pack whose attribute is there, and none has a record the page
/// cannot read (a colour or 8/16-bit pack). Otherwise the caller bakes in memory first.
/// Errors name the mesh when it does not exist.
pub fn baked_curvature(doc: &Document, mesh: usize) -> Result<bool> {
    Ok(read_baked(doc, mesh)?.is_some())
}

/// Reads the baked `H` of `mesh` ([`Baked`]); `None` when no primitive has a record or one
/// has a record the page cannot read.
fn read_baked(doc: &Document, mesh: usize) -> Result<Option<Baked>> {
    let meshes = doc.array("meshes");
    let Some(m) = meshes.get(mesh) else {
        bail_usage!("--mesh {mesh}: the asset has {} meshes", meshes.len());
    };
    let mut h = Vec::new();
    let mut first: Option<BakeRecord> = None;
    let mut seen: Vec<usize> = Vec::new();
    for (p, pj) in array(m, "primitives").iter().enumerate() {
        let mode = pj
            .get("mode")
            .and_then(Value::as_u64)
            .unwrap_or(geometry::TRIANGLES);
        let Some(pos) = pj["attributes"].get("POSITION").and_then(Value::as_u64) else {
            continue;
        };
        if !geometry::is_triangle_mode(mode) || seen.contains(&(pos as usize)) {
            continue;
        }
        seen.push(pos as usize);
        let ctx = || format!("mesh {mesh} primitive {p}");
        let count = accessor::layout(doc, pos as usize).with_context(ctx)?.count;
        let Some(record) = BakeRecord::read_valid(pj) else {
            h.extend(std::iter::repeat_n(None, count));
            continue;
        };
        let Some(values) = read_values(doc, pj, &record, count).with_context(ctx)? else {
            return Ok(None);
        };
        if let Some(f) = &first {
            if f.normalization.mode != record.normalization.mode {
                bail!(
                    "{}: baked with normalization '{}', primitives before it with '{}' \
                     (bake the mesh again with one setting)",
                    ctx(),
                    record.normalization.mode,
                    f.normalization.mode
                );
            }
        }
        h.extend(values.into_iter().map(Some));
        first.get_or_insert(record);
    }
    Ok(first.map(|record| Baked { h, record }))
}

/// One primitive's baked values (`count` of them, all finite), `None` when its record's pack
/// is not a float pack or its attribute is missing.
fn read_values(
    doc: &Document,
    pj: &Value,
    record: &BakeRecord,
    count: usize,
) -> Result<Option<Vec<f64>>> {
    let Ok(pack) = Pack::from_str(&record.pack) else {
        return Ok(None);
    };
    let layout = pack.layout();
    let Some(acc) = pj["attributes"]
        .get(&record.attribute)
        .and_then(Value::as_u64)
    else {
        return Ok(None);
    };
    if layout.encoding != ValueEncoding::Float {
        return Ok(None);
    }
    let d = accessor::decode(doc, acc as usize).with_context(|| format!("accessor {acc}"))?;
    if d.layout.count != count || d.layout.components <= layout.channel {
        bail!(
            "{} (accessor {acc}) holds {} values for {count} vertices",
            record.attribute,
            d.layout.count
        );
    }
    let values: Vec<f64> = (0..count).map(|i| d.element(i)[layout.channel]).collect();
    if let Some(i) = values.iter().position(|x| !x.is_finite()) {
        bail!(
            "{} (accessor {acc}) vertex {i}: baked value {} is not finite",
            record.attribute,
            values[i]
        );
    }
    Ok(Some(values))
}

/// The scale the record's values need for parameters tuned on scale-free curvature (the
/// three.js example's rule): 1 for `bbox` / `length=L`; a raw bake times the mesh's diagonal
/// (mesh units) and, baked in world units, the recorded world scale.
fn record_scale(r: &BakeRecord, diagonal: f64) -> f64 {
    if r.normalization.mode != "none" {
        return 1.0;
    }
    let world = r
        .space
        .as_ref()
        .filter(|s| s.mode == "world" && s.scale.is_finite() && s.scale > 0.0)
        .map_or(1.0, |s| s.scale);
    diagonal * world
}

/// What the page draws: the triangles whose three vertices carry a baked value, over the
/// welded vertices they use (renumbered in order of first use).
struct Shown {
    /// Welded vertex of each drawn vertex.
    order: Vec<usize>,
    /// Drawn vertices, per welded vertex (the AO's mask).
    mask: Vec<bool>,
    /// Drawn triangles, in drawn-vertex indices.
    triangles: Vec<[u32; 3]>,
    /// Material of each drawn triangle.
    materials: Vec<Option<usize>>,
    /// Baked `H` per drawn vertex.
    h: Vec<f64>,
    /// Triangles not drawn.
    dropped: usize,
}

impl Shown {
    /// `h`: per concatenated primitive vertex ([`Baked`]). A welded vertex takes the value of
    /// the last primitive vertex welded into it that has one.
    fn new(src: &MeshSource, s: &Surface, h: &[Option<f64>]) -> Shown {
        let n = s.mesh.positions.len();
        let mut hw: Vec<Option<f64>> = vec![None; n];
        for (i, &w) in src.welded.remap.iter().enumerate() {
            if let Some(x) = h[i] {
                hw[w as usize] = Some(x);
            }
        }
        let mut index = vec![u32::MAX; n];
        let mut shown = Shown {
            order: Vec::new(),
            mask: vec![false; n],
            triangles: Vec::new(),
            materials: Vec::new(),
            h: Vec::new(),
            dropped: 0,
        };
        for (t, m) in s.mesh.triangles.iter().zip(&src.triangle_material) {
            if t.iter().any(|&v| hw[v as usize].is_none()) {
                shown.dropped += 1;
                continue;
            }
            let tri = t.map(|v| {
                let v = v as usize;
                if index[v] == u32::MAX {
                    index[v] = shown.order.len() as u32;
                    shown.order.push(v);
                    shown.mask[v] = true;
                    shown.h.push(hw[v].unwrap_or(0.0));
                }
                index[v]
            });
            shown.triangles.push(tri);
            shown.materials.push(*m);
        }
        shown
    }

    /// The drawn vertices' entries of a per-welded-vertex array.
    fn select(&self, per_vertex: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.order.iter().map(|&v| per_vertex[v]).collect()
    }
}

/// The `curvature_lighting` objects of the materials the drawn triangles use, in order of
/// first use (`None`: the default material, or a material without the key).
fn lighting_of(
    doc: &Document,
    triangle_material: &[Option<usize>],
) -> Vec<(Option<usize>, Option<Value>)> {
    let mut used: Vec<(Option<usize>, Option<Value>)> = Vec::new();
    for m in triangle_material {
        if used.iter().all(|(u, _)| u != m) {
            let lj = m
                .and_then(|i| doc.json.get("materials")?.get(i))
                .and_then(|x| x.get("extras")?.get(EXTRAS_KEY))
                .cloned();
            used.push((*m, lj));
        }
    }
    used
}

/// Builds the page for `o.mesh` of `doc`, whose curvature must be baked already
/// ([`baked_curvature`]); `notes` are shown on the page and returned. `title` names the input.
pub fn page(doc: &Document, o: &ViewOptions, title: &str, mut notes: Vec<String>) -> Result<Page> {
    o.rays.validate()?;
    let ctx = format!("mesh {}", o.mesh);
    let Some(baked) = read_baked(doc, o.mesh)? else {
        bail!("{ctx}: no baked curvature the page can read (bake it first)");
    };
    let Some(src) = mesh_sources(doc, o.weld_tolerance)?
        .into_iter()
        .find(|s| s.mesh == o.mesh)
    else {
        bail!("{ctx}: no triangles to show");
    };
    if baked.h.len() != src.welded.remap.len() {
        bail!(
            "{ctx}: {} baked values for {} vertices",
            baked.h.len(),
            src.welded.remap.len()
        );
    }
    let surface = Surface::new(src.welded.mesh.clone()).with_context(|| ctx.clone())?;
    let shown = Shown::new(&src, &surface, &baked.h);
    if shown.dropped > 0 {
        notes.push(format!(
            "{} of {} triangles of {ctx} are not shown: their primitives carry no baked \
             curvature (their material calls for no effect, so the bake skipped them)",
            shown.dropped,
            src.triangle_material.len()
        ));
    }
    let used = lighting_of(doc, &shown.materials);
    let start = start_from(&used, o, &ctx, &mut notes)?;
    let (effects, calibration) = (start.effects, start.calibration);
    let scale = start
        .scale
        .unwrap_or_else(|| record_scale(&baked.record, surface.diagonal));
    let ao = trace_ao(&surface, o, calibration.as_ref(), &shown.mask)?
        .map(|a| shown.order.iter().map(|&v| a[v]).collect::<Vec<f64>>());
    let n = shown.order.len();
    let materials: Vec<usize> = used.iter().filter_map(|(i, _)| *i).collect();
    let data = json!({
        "title": title,
        "mesh": o.mesh,
        "name": src.name,
        "vertices": n,
        "triangles": shown.triangles.len(),
        "effects": effects.to_json(),
        "defaults": Effects::defaults(EffectSet::ALL).to_json(),
        "scale": scale,
        "normalization": baked.record.normalization.mode,
        "materials": materials,
        "calibration": calibration,
        "albedo": crate::lighting::DEFAULT_ALBEDO,
        "rigs": crate::lighting::rig::Rig::all_json(),
        "notes": notes,
    });
    let html = html::render(&html::Inputs {
        data,
        positions: &shown.select(&surface.mesh.positions),
        normals: &shown.select(&surface.normals),
        triangles: &shown.triangles,
        h: &shown.h,
        ao: ao.as_deref(),
    })?;
    Ok(Page {
        html,
        vertices: n,
        triangles: shown.triangles.len(),
        effects,
        scale,
        ao: ao.is_some(),
        notes,
    })
}

/// Where the page starts: the effects, the scale (`None`: the record's) and the calibration
/// record, from the materials the mesh uses, or `o.effects`.
struct Start {
    effects: Effects,
    scale: Option<f64>,
    calibration: Option<Value>,
}

/// [`Start`] from the materials' `curvature_lighting` (the effects any of them calls for, the
/// first's parameters, scale and calibration); adds to `notes` what the user should know: the
/// defaults chosen for them, materials that differ (an exported profile gives every one the
/// page's values), a calibration's ambient scale (which the page leaves to the engine).
fn start_from(
    used: &[(Option<usize>, Option<Value>)],
    o: &ViewOptions,
    ctx: &str,
    notes: &mut Vec<String>,
) -> Result<Start> {
    let name = |i: &Option<usize>| i.map_or("default".into(), |i| i.to_string());
    let mut effects = Effects::default();
    let mut scale = None;
    let mut calibration: Option<Value> = None;
    for (i, lj) in used {
        let Some(v) = lj else { continue };
        let label = || format!("{ctx}: material {}", name(i));
        effects = effects.union(&Effects::from_json(v).with_context(label)?);
        scale.get_or_insert(lighting_scale(v).with_context(label)?);
        if calibration.is_none() {
            calibration = v.get("calibration").cloned();
        }
    }
    if used.windows(2).any(|w| w[0].1 != w[1].1) {
        let list: Vec<String> = used.iter().map(|(i, _)| name(i)).collect();
        notes.push(format!(
            "the materials of {ctx} ({}) differ in their curvature lighting: the page starts \
             from the first parameters found, and an exported profile gives every one of them \
             the page's",
            list.join(", ")
        ));
    }
    if let Some(e) = &o.effects {
        effects = *e;
    } else if effects.is_empty() {
        effects = Effects::defaults(EffectSet::ALL);
        notes.push(format!(
            "no material of {ctx} calls for an effect: both effects, default parameters"
        ));
    }
    if effects.is_empty() {
        bail_usage!("--effects names no effect to tune");
    }
    let k = calibration
        .as_ref()
        .and_then(|c| c.get("ambient_scale")?.as_f64());
    if let (Some(k), Some(_)) = (k, effects.ambient_attenuation) {
        notes.push(format!(
            "the calibration fitted ambient_scale x A_A to the AO with ambient_scale {k:.4}: \
             multiply the ambient colour by it in the engine (the page shows A_A alone)"
        ));
    }
    Ok(Start {
        effects,
        scale,
        calibration,
    })
}

/// The AO overlay's values per welded vertex, if the page gets one ([`AoChoice`]).
fn trace_ao(
    s: &Surface,
    o: &ViewOptions,
    calibration: Option<&Value>,
    mask: &[bool],
) -> Result<Option<Vec<f64>>> {
    let on = match o.ao {
        AoChoice::Off => false,
        AoChoice::On => true,
        AoChoice::Auto => calibration.is_some(),
    };
    if !on {
        return Ok(None);
    }
    let mut rays = o.rays;
    if let Some(c) = calibration {
        let num = |k: &str| c.get(k).and_then(Value::as_f64);
        if let Some(d) = num("ao_distance") {
            rays.ao_distance = d;
        }
        if let Some(r) = c.get("rays_per_vertex").and_then(Value::as_u64) {
            rays.rays = r as usize;
        }
        if let Some(seed) = c.get("seed").and_then(Value::as_u64) {
            rays.seed = seed;
        }
        rays.validate()
            .context("the calibration record's ray settings")?;
    }
    Ok(Some(ambient_occlusion(s, &rays, mask)))
}
