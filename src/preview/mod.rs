//! `curvbake preview`: a CPU render of the paper's Figure 3 for one mesh, with the
//! ray-traced reference beside it (see [`render`] for the layout).
//!
//! Pipeline: the mesh welded as the bake welds it ([`crate::lighting::source`]) -> effects per
//! material (from the file, `--profile`, `--effects LIST` with default parameters, or
//! `auto`: calibrated now) -> the curvature each material's parameters apply to (the
//! calibrated radius, or the default bake normalised by the diagonal) -> references traced
//! only for the effects called for (AO; direct + one bounce for the preview's light) ->
//! [`render::render`]. Deterministic bytes for any thread count.

pub mod camera;
pub mod caption;
pub mod figure;
pub mod image;
pub mod render;
pub mod text;

use crate::curvature::{self, Normalize, Options};
use crate::gltf::{materials, Document};
use crate::lighting::calibrate::{self, calibrated_radius, CalibrateOptions, Request};
use crate::lighting::inscatter::{direct_light, inscattering, sky_with_bounce};
use crate::lighting::rig::{LightSet, Rig};
use crate::lighting::source::{base_color, mesh_sources};
use crate::lighting::{ao::ambient_occlusion, curvature_options, RayOptions, Surface};
use crate::shading::effects::{lighting_scale, Effect, EffectSet, Effects, EXTRAS_KEY};
use crate::{bail, Context, Result};
use camera::Camera;
pub use figure::Figure;
use figure::Shot;
use render::{Inputs, MaterialShading};
use serde_json::Value;
use std::time::Instant;

/// Where the preview's effects come from.
#[derive(Debug, Clone, PartialEq)]
pub enum EffectsSource {
    /// The materials' own `extras.curvature_lighting`; `auto` when none calls for any.
    File,
    /// Calibrate every material of the mesh now (both effects).
    Auto,
    /// These effects (default parameters) on every material.
    List(Effects),
    /// A profile (as `bake --profile`).
    Profile(Value),
}

/// Preview settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewOptions {
    /// Index in `meshes`.
    pub mesh: usize,
    /// Pixels per panel side.
    pub size: usize,
    /// View direction (degrees): azimuth about +Y from +Z, elevation.
    pub azimuth: f64,
    /// View elevation above the horizontal plane (degrees).
    pub elevation: f64,
    /// Direction towards the light, world space; `None`: upper left of the view.
    pub light: Option<[f64; 3]>,
    /// Where the effects come from (the file, a list, a profile, or a calibration now).
    pub effects: EffectsSource,
    /// How the reference is traced.
    pub rays: RayOptions,
    /// The bake's weld tolerance (mesh units).
    pub weld_tolerance: f64,
    /// The light rig the figure is lit by (and `auto` calibrates under).
    pub rig: Rig,
    /// Views around the mesh, `1..=MAX_VIEWS`: azimuths `azimuth + 360 i / views`, each
    /// with its own panels (and, without `light`, its own light at the upper left).
    pub views: usize,
}

/// The default pixels per panel side: a one-view figure of about 1070 x 770 pixels with
/// 16-pixel titles, which reads at 100 % on a laptop screen.
pub const DEFAULT_SIZE: usize = 256;

/// Most views one figure holds.
pub const MAX_VIEWS: usize = 12;

/// The default light in view space (right, up, towards the camera).
pub const DEFAULT_LIGHT_VIEW: [f64; 3] = [-0.45, 0.6, 0.65];

/// Stage times, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Calibrating the effects (when asked to).
    pub calibrate: f64,
    /// Estimating the curvature.
    pub curvature: f64,
    /// Tracing the reference at the visible vertices.
    pub trace: f64,
    /// Rendering the panels.
    pub render: f64,
}

/// Renders the figure for `o.mesh` of `doc` (whose materials are edited in place when effects
/// come from `--effects`/`--profile`/`auto`). Errors name the mesh and material.
pub fn preview(doc: &mut Document, o: &PreviewOptions) -> Result<(Figure, Timings)> {
    if !(16..=8192).contains(&o.size) {
        bail!(
            "--size must be in 16..=8192 pixels per panel, got {}",
            o.size
        );
    }
    if !(1..=MAX_VIEWS).contains(&o.views) {
        bail!("--views must be in 1..={MAX_VIEWS}, got {}", o.views);
    }
    o.rays.validate()?;
    let mut tm = Timings::default();
    // Primitives without a material get the bake's added one (the look is the same).
    materials::add_default(&mut doc.json)?;
    let sources = mesh_sources(doc, o.weld_tolerance)?;
    let Some(src) = sources.into_iter().find(|s| s.mesh == o.mesh) else {
        bail!(
            "mesh {}: no such mesh with triangles ({} meshes)",
            o.mesh,
            doc.array("meshes").len()
        );
    };
    let ctx = format!("mesh {}", o.mesh);
    // Materials of this mesh, in order of first use.
    let mut used: Vec<Option<usize>> = Vec::new();
    for m in &src.triangle_material {
        if !used.contains(m) {
            used.push(*m);
        }
    }
    let clock = Instant::now();
    let source = resolve_effects(doc, o, &src, &used).with_context(|| ctx.clone())?;
    tm.calibrate = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    let surface = Surface::new(src.welded.mesh.clone()).with_context(|| ctx.clone())?;
    let shaded = shade_materials(doc, &surface, &used, &ctx)?;
    let (fields, shading, radii) = (shaded.fields, shaded.materials, shaded.radii);
    tm.curvature = clock.elapsed().as_secs_f64();
    let tri_mat: Vec<usize> = src
        .triangle_material
        .iter()
        .map(|m| used.iter().position(|u| u == m).expect("collected above"))
        .collect();

    let mut shots = Vec::with_capacity(o.views);
    let mut sky_ao = None;
    for v in 0..o.views {
        let azimuth = o.azimuth + 360.0 * v as f64 / o.views as f64;
        let cam = Camera::frame(&surface.positions, azimuth, o.elevation);
        let light = match o.light {
            Some(l) => crate::mesh::normalized(l)
                .ok_or_else(|| crate::Error::new("--light must be a non-zero direction"))?,
            None => cam.view_to_world(DEFAULT_LIGHT_VIEW),
        };
        let clock = Instant::now();
        let any_ao = shading
            .iter()
            .any(|m| m.reference.contains(Effect::AmbientAttenuation));
        let any_g = shading
            .iter()
            .any(|m| m.reference.contains(Effect::DiffuseGain));
        // Only the vertices of triangles in view are read (same pixels as tracing them all).
        let seen = if any_g || any_ao {
            render::visible_vertices(&surface, &cam, o.size)
        } else {
            Vec::new()
        };
        let lights = o.rig.around(light, cam.forward.map(|x| -x));
        let (ao, indirect) = references(&surface, o, &seen, &lights, (any_ao, any_g), &mut sky_ao);
        tm.trace += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let view = render::render(
            &Inputs {
                surface: &surface,
                triangle_material: &tri_mat,
                materials: &shading,
                fields: &fields,
                ao: &ao,
                indirect: &indirect,
                rig: o.rig,
                lights: &lights,
            },
            &cam,
            o.size,
        );
        tm.render += clock.elapsed().as_secs_f64();
        shots.push(Shot {
            view,
            azimuth,
            elevation: o.elevation,
        });
    }
    let clock = Instant::now();
    let views: Vec<render::View> = shots.iter().map(|s| s.view.clone()).collect();
    let scales = render::scales(&views, &shading);
    let names: Vec<String> = used.iter().map(|m| material_label(doc, *m)).collect();
    let lines = caption::lines(&caption::Caption {
        mesh: o.mesh,
        mesh_name: src.name.as_deref(),
        options: o,
        source,
        materials: &shading,
        names: &names,
        radii: &radii,
        shots: &shots,
    });
    let fig = figure::compose(&shots, scales, &lines, o.rig.spec().name);
    tm.render += clock.elapsed().as_secs_f64();
    Ok((fig, tm))
}

/// How the materials of a preview shade, and the curvature fields they read.
struct Shaded {
    /// Curvature `H` per vertex, one field per distinct calibrated radius (or the default).
    fields: Vec<Vec<f64>>,
    /// Per material of `used`.
    materials: Vec<MaterialShading>,
    /// Per material, its calibrated radius (`None`: the default bake's curvature).
    radii: Vec<Option<f64>>,
}

/// The shading of each material in `used` (effects, ambient scale, base colour, which
/// curvature field), estimating each distinct curvature once. Errors name `ctx` and the
/// material.
fn shade_materials(
    doc: &Document,
    surface: &Surface,
    used: &[Option<usize>],
    ctx: &str,
) -> Result<Shaded> {
    let mut fields: Vec<Vec<f64>> = Vec::new();
    let mut keys: Vec<Option<f64>> = Vec::new(); // calibrated radius, or None = default bake
    let mut shading = Vec::new();
    let mut radii = Vec::new();
    for m in used {
        let lj = m
            .and_then(|i| doc.json.get("materials")?.get(i))
            .and_then(|x| x.get("extras")?.get(EXTRAS_KEY))
            .cloned();
        let label = || {
            m.map_or("the default material".to_string(), |i| {
                format!("material {i}")
            })
        };
        let effects = match &lj {
            Some(v) => Effects::from_json(v).with_context(|| format!("{ctx}: {}", label()))?,
            None => Effects::default(),
        };
        let radius = match &lj {
            Some(v) => calibrated_radius(v).with_context(|| format!("{ctx}: {}", label()))?,
            None => None,
        };
        let field = match keys.iter().position(|k| *k == radius) {
            Some(f) => f,
            None => {
                let opts = match radius {
                    Some(r) => curvature_options(r),
                    None => Options {
                        normalize: Normalize::BBox,
                        ..Options::default()
                    },
                };
                fields.push(
                    curvature::estimate(&surface.mesh, &opts, curvature::Inputs::default())
                        .with_context(|| ctx.to_string())?
                        .curvature
                        .mean,
                );
                keys.push(radius);
                fields.len() - 1
            }
        };
        let k = lj
            .as_ref()
            .and_then(|v| v.get("calibration")?.get("ambient_scale")?.as_f64())
            .filter(|k| k.is_finite())
            .unwrap_or(1.0);
        // The reference simulates what the material calls for, and what its calibration
        // measured (an effect the shading check left off is still shown against it).
        let measured: EffectSet = Effect::ALL
            .into_iter()
            .filter(|e| {
                lj.as_ref()
                    .and_then(|v| v.get("calibration")?.get(e.key()))
                    .is_some()
            })
            .collect();
        radii.push(radius);
        shading.push(MaterialShading {
            base: base_color(&doc.json, *m),
            reference: effects.set() | measured,
            effects,
            k,
            field,
            scale: lj.as_ref().map_or(Ok(1.0), lighting_scale)?,
        });
    }
    Ok(Shaded {
        fields,
        materials: shading,
        radii,
    })
}

/// `material 2 'name'`, or `the default material` for primitives without one.
fn material_label(doc: &Document, m: Option<usize>) -> String {
    match m {
        None => "the default material".into(),
        Some(i) => match doc.json["materials"][i]["name"].as_str() {
            Some(n) => format!("material {i} '{n}'"),
            None => format!("material {i}"),
        },
    }
}

/// The references at the vertices `seen`: the ambient one (AO, with the sky's bounce under a
/// rig whose dome bounces) with `any_ao`, and the lights' bounce with `any_g` (zeros under a
/// rig without lights). `sky_ao` keeps the AO of every vertex (what the sky's bounce reads)
/// from one view to the next.
fn references(
    surface: &Surface,
    o: &PreviewOptions,
    seen: &[bool],
    lights: &LightSet,
    (any_ao, any_g): (bool, bool),
    sky_ao: &mut Option<Vec<f64>>,
) -> (Vec<f64>, Vec<f64>) {
    let sky = o.rig.spec().ambient.bounce;
    let (mut ao, indirect) = if any_g && o.rig.has_lights() {
        // The bounce reads the direct light at every hit point: all vertices.
        let direct = direct_light(surface, lights);
        let ins = inscattering(surface, &o.rays, seen, &direct, any_ao && !sky, false);
        (ins.ao, ins.indirect)
    } else if any_ao && !sky {
        (ambient_occlusion(surface, &o.rays, seen), Vec::new())
    } else {
        (Vec::new(), vec![0.0; surface.vertex_count()])
    };
    if any_ao && sky {
        // The sky's bounce reads the AO at every hit point: all vertices, traced once.
        let all = sky_ao.get_or_insert_with(|| ambient_occlusion(surface, &o.rays, &[]));
        ao = sky_with_bounce(surface, &o.rays, seen, all);
    }
    (ao, indirect)
}

/// Writes the effects `o.effects` asks for into the materials of `used`; returns where they
/// came from, for the caption.
fn resolve_effects(
    doc: &mut Document,
    o: &PreviewOptions,
    src: &crate::lighting::source::MeshSource,
    used: &[Option<usize>],
) -> Result<&'static str> {
    let mats: Vec<usize> = used.iter().flatten().copied().collect();
    // A material calls for effects, or was calibrated (possibly with every effect left off
    // by the shading check: then the standard model is the calibrated answer).
    let calls = |doc: &Document| {
        mats.iter().any(|&i| {
            let m = &doc.json["materials"][i];
            Effects::from_material(m).is_ok_and(|e| !e.is_empty())
                || m.get("extras")
                    .and_then(|x| x.get(EXTRAS_KEY))
                    .is_some_and(|l| calibrated_radius(l).is_ok_and(|r| r.is_some()))
        })
    };
    match &o.effects {
        EffectsSource::File if calls(doc) => Ok("from the file"),
        EffectsSource::File | EffectsSource::Auto => {
            if mats.is_empty() {
                bail!("the mesh's primitives have no material to calibrate");
            }
            let both = calibrate::auto_effects(o.rig);
            let req: Vec<Request> = mats
                .iter()
                .map(|&material| Request {
                    material,
                    effects: both,
                })
                .collect();
            let co = CalibrateOptions {
                rays: o.rays,
                weld_tolerance: o.weld_tolerance,
                rig: o.rig,
                ..CalibrateOptions::default()
            };
            let out = calibrate::calibrate_sources(std::slice::from_ref(src), &req, &co)?;
            for m in out.materials {
                materials::set_lighting(&mut doc.json, m.material, m.to_json())?;
            }
            Ok("calibrated now")
        }
        EffectsSource::List(e) => {
            for &i in &mats {
                materials::set_effects(&mut doc.json, i, e)?;
            }
            Ok("with default parameters")
        }
        EffectsSource::Profile(p) => {
            materials::apply_profile(&mut doc.json, p, &[]).context("--profile")?;
            Ok("from --profile")
        }
    }
}
