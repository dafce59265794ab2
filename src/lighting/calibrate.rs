//! Calibration of the curvature lighting model against ray-traced references, per material.
//!
//! For every mesh with a triangle whose material asks to be calibrated: welded surface
//! ([`super::source`]), references traced only for the effects some material there calls for
//! (AO for ambient attenuation; direct + one bounce for the diffuse gain, sharing rays when
//! both are called for), the lighting curvature at every candidate radius
//! ([`super::CURVATURE_RADII`]), then per material the weighted least-squares fits
//! ([`super::fit`]) at each radius. One radius is chosen for the whole asset (the bake writes
//! one curvature attribute, so every calibrated material must agree on it): the one with the
//! lowest mean of `(rms / constant_rms)^2` over the fitted (material, effect) pairs.
//!
//! Weights: each welded vertex counts with a third of the area of its incident triangles of
//! that material (so a vertex on a material seam counts for both, each with its own share);
//! the gain's weight is also multiplied by the square of the vertex's direct light, so the error
//! weighs as it shows in the diffuse term (`G_D * max(n . l, 0)`).

use super::check::{shading_check, CheckPoint, ShadingCheck};
use super::fit::{fit_ambient, fit_gain, weighted_rms, AmbientFit, GainFit};
use super::inscatter::{direct_light, gain, inscattering, sky_with_bounce, LightMoments};
use super::rig::Rig;
use super::sampling::LIGHT_COUNT;
use super::source::{mesh_sources, MeshSource};
use super::{ao::ambient_occlusion, curvature_options, model_curvature, RayOptions, Surface};
use crate::curvature::{Normalize, Options};
use crate::gltf::Document;
use crate::mesh::cross;
use crate::shading::effects::{
    AmbientAttenuation, DiffuseGain, Effect, EffectSet, Effects, EXTRAS_KEY,
};
use crate::shading::model::{ambient_attenuation, diffuse_gain};
use crate::{bail, Context, Result};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::time::Instant;

/// A material to calibrate and the effects to fit for it (their parameters are ignored).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    /// Index in `materials`.
    pub material: usize,
    /// The effects to fit.
    pub effects: Effects,
}

/// Calibration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateOptions {
    /// How the references are traced.
    pub rays: RayOptions,
    /// Candidate curvature radii, fractions of the diagonal (non-empty, each in (0, 1]).
    pub radii: Vec<f64>,
    /// The bake's weld tolerance (mesh units).
    pub weld_tolerance: f64,
    /// The light rig the references are traced under and the shading check judges.
    pub rig: Rig,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            rays: RayOptions::default(),
            radii: super::CURVATURE_RADII.to_vec(),
            weld_tolerance: 0.0,
            rig: Rig::default(),
        }
    }
}

/// The effects `--effects auto` fits under `rig`: both, or ambient attenuation alone under a
/// rig without directional lights (the diffuse gain multiplies a light that is not there).
pub fn auto_effects(rig: Rig) -> Effects {
    Effects {
        ambient_attenuation: Some(AmbientAttenuation::DEFAULT),
        diffuse_gain: rig.has_lights().then_some(DiffuseGain::DEFAULT),
    }
}

/// How well one effect fits: weighted RMS of the fit, of the best constant (and that
/// constant), and of the default parameters on the default bake's curvature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectFit {
    /// Weighted RMS of the fitted parameters against the reference.
    pub rms: f64,
    /// RMS of the parameters as written (the image-fitted `k` or `alpha`, see
    /// [`super::check`]) against the same reference; equal to `rms` for an ambient-only
    /// calibration; `None` when the effect is not turned on.
    pub written_rms: Option<f64>,
    /// Weighted RMS of the best constant (no curvature dependence).
    pub constant_rms: f64,
    /// That best constant.
    pub constant: f64,
    /// Weighted RMS of the default parameters on the default bake's curvature.
    pub default_rms: f64,
}

/// Fit RMS of each effect at one candidate radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusScore {
    /// Curvature radius, a fraction of the diagonal.
    pub radius: f64,
    /// Ambient fit RMS at this radius (when fitted).
    pub ambient_rms: Option<f64>,
    /// Gain fit RMS at this radius (when fitted).
    pub gain_rms: Option<f64>,
}

/// One material's calibrated effects and how they were obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialCalibration {
    /// Index in `materials`.
    pub material: usize,
    /// The material's `name`, if it has one.
    pub name: Option<String>,
    /// The effects turned on (those of `fitted` that pass the shading check), for
    /// `C = -H * scale` with `H` baked by [`curvature_options`]`(curvature_radius)`.
    pub effects: Effects,
    /// The fitted parameters of every effect requested, and the ambient fit's `k`.
    pub fitted: Effects,
    /// The ambient fit's scale `k` (with ambient attenuation requested).
    pub ambient_k: Option<f64>,
    /// The curvature radius the parameters apply to (fraction of the diagonal).
    pub curvature_radius: f64,
    /// The ambient scale `k` (only with ambient attenuation).
    pub ambient_scale: Option<f64>,
    /// How well the ambient attenuation fits the AO reference.
    pub ambient: Option<EffectFit>,
    /// How well the diffuse gain fits the inscattering reference.
    pub gain: Option<EffectFit>,
    /// The shading check (with the diffuse gain requested): which of the fitted effects
    /// bring the image closer to the reference; `effects` holds only those.
    pub check: Option<ShadingCheck>,
    /// The score of every candidate radius.
    pub radii: Vec<RadiusScore>,
    /// Welded vertices (with positive weight) the fit used.
    pub vertices: usize,
    /// `C = -H * scale` for the baked `H`: 1, or -1 for a mesh wound inside out.
    pub scale: f64,
    /// How the references were traced.
    pub rays: RayOptions,
    /// The rig they were traced under.
    pub rig: Rig,
}

/// Wall time of each stage, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Decoding and welding the meshes.
    pub decode: f64,
    /// Tracing the AO and inscattering references.
    pub trace: f64,
    /// Estimating the curvature at every candidate radius.
    pub curvature: f64,
    /// The fits and the shading check.
    pub fit: f64,
}

/// Everything a calibration produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// One entry per calibrated material.
    pub materials: Vec<MaterialCalibration>,
    /// The radius chosen for the asset (fraction of the diagonal).
    pub curvature_radius: f64,
    /// Wall time per stage.
    pub timings: Timings,
    /// Rays traced: AO / inscattering hemisphere rays, and shadow rays of the direct light.
    pub hemisphere_rays: u64,
    /// Shadow rays of the direct light.
    pub shadow_rays: u64,
    /// The rig the references were traced under.
    pub rig: Rig,
}

/// Per material, its data pooled over meshes.
#[derive(Default)]
struct Pool {
    /// Lighting curvature at each candidate radius, and the default bake's.
    c: Vec<Vec<f64>>,
    c_default: Vec<f64>,
    /// Vertex weight (area share), for every vertex of the pool.
    area: Vec<f64>,
    ao: Vec<f64>,
    w_ao: Vec<f64>,
    g: Vec<f64>,
    w_g: Vec<f64>,
    /// Light-by-light sums (with the diffuse gain).
    moments: Vec<LightMoments>,
    /// The meshes' [`Surface::orientation`] (all must agree).
    orientation: f64,
}

/// Calibrates the requested materials of `doc` (see the module docs). Errors name the mesh
/// and material. Deterministic for any thread count.
pub fn calibrate(doc: &Document, requests: &[Request], o: &CalibrateOptions) -> Result<Outcome> {
    let t = Instant::now();
    let sources = mesh_sources(doc, o.weld_tolerance)?;
    let mut out = calibrate_sources(&sources, requests, o)?;
    for m in &mut out.materials {
        m.name = doc
            .array("materials")
            .get(m.material)
            .and_then(|x| x.get("name"))
            .and_then(Value::as_str)
            .map(str::to_string);
    }
    out.timings.decode =
        t.elapsed().as_secs_f64() - out.timings.trace - out.timings.curvature - out.timings.fit;
    Ok(out)
}

/// [`calibrate`] over already decoded meshes.
pub fn calibrate_sources(
    sources: &[MeshSource],
    requests: &[Request],
    o: &CalibrateOptions,
) -> Result<Outcome> {
    o.rays.validate()?;
    if let Some(r) = requests.iter().find(|r| r.effects.diffuse_gain.is_some()) {
        if !o.rig.has_lights() {
            crate::bail_usage!("material {}: the {} rig has no directional light, so the diffuse gain has nothing to act on; calibrate ambient-attenuation alone (or --effects auto) under it", r.material, o.rig);
        }
    }
    if o.radii.is_empty()
        || o.radii
            .iter()
            .any(|r| !(r.is_finite() && *r > 0.0 && *r <= 1.0))
    {
        bail!(
            "curvature radii must be in (0, 1] (fractions of the bounding-box diagonal), got {:?}",
            o.radii
        );
    }
    let mut timings = Timings::default();
    let mut pools: Vec<Pool> = requests.iter().map(|_| Pool::default()).collect();
    let (mut hemisphere_rays, mut shadow_rays) = (0u64, 0u64);
    for src in sources {
        let stats = pool_mesh(src, requests, o, &mut pools, &mut timings)
            .with_context(|| format!("mesh {}", src.mesh))?;
        hemisphere_rays += stats.0;
        shadow_rays += stats.1;
    }
    let t = Instant::now();
    for (r, p) in requests.iter().zip(&pools) {
        if p.c_default.is_empty() {
            bail!(
                "material {}: no triangle of any mesh uses it, nothing to calibrate",
                r.material
            );
        }
    }
    // Fits at every radius, then the asset's radius.
    let fits: Vec<Vec<(Option<AmbientFit>, Option<GainFit>)>> = requests
        .iter()
        .zip(&pools)
        .map(|(r, p)| {
            (0..o.radii.len())
                .into_par_iter()
                .map(|i| {
                    let a = r
                        .effects
                        .ambient_attenuation
                        .map(|_| fit_ambient(&p.c[i], &p.ao, &p.w_ao));
                    let g = r
                        .effects
                        .diffuse_gain
                        .map(|_| fit_gain(&p.c[i], &p.g, &p.w_g));
                    (a, g)
                })
                .collect()
        })
        .collect();
    let score = |i: usize| {
        let mut terms = Vec::new();
        for f in &fits {
            if let Some(a) = f[i].0.filter(|a| a.constant_rms > 0.0) {
                terms.push((a.rms / a.constant_rms).powi(2));
            }
            if let Some(g) = f[i].1.filter(|g| g.constant_rms > 0.0) {
                terms.push((g.rms / g.constant_rms).powi(2));
            }
        }
        terms.iter().sum::<f64>() / terms.len().max(1) as f64
    };
    let best = (0..o.radii.len())
        .min_by(|&a, &b| score(a).total_cmp(&score(b)))
        .unwrap_or(0);
    let materials = requests
        .iter()
        .zip(&pools)
        .zip(&fits)
        .map(|((r, p), f)| material_result(r, p, f, best, o))
        .collect();
    timings.fit = t.elapsed().as_secs_f64();
    Ok(Outcome {
        materials,
        curvature_radius: o.radii[best],
        timings,
        hemisphere_rays,
        shadow_rays,
        rig: o.rig,
    })
}

fn material_result(
    r: &Request,
    p: &Pool,
    f: &[(Option<AmbientFit>, Option<GainFit>)],
    best: usize,
    o: &CalibrateOptions,
) -> MaterialCalibration {
    let (a, g) = f[best];
    // Under a rig without lights the image is the ambient term alone: checked too.
    let checked =
        (g.is_some() || !o.rig.has_lights()).then(|| check_material(p, a, g, best, o.rig));
    let check = checked.map(|c| c.0);
    let mut fitted_set = EffectSet::NONE;
    if a.is_some() {
        fitted_set |= EffectSet::AMBIENT_ATTENUATION;
    }
    if g.is_some() {
        fitted_set |= EffectSet::DIFFUSE_GAIN;
    }
    let on = check.map_or(fitted_set, |c| c.choose(fitted_set));
    let (use_a, use_g) = (
        on.contains(Effect::AmbientAttenuation),
        on.contains(Effect::DiffuseGain),
    );
    // The gain's amplitude of the combination turned on is fitted to the image (the
    // check's rig); everything else, `k` included, is the per-term fits'.
    let alpha_img = checked.map_or(g.map_or(0.0, |g| g.alpha), |(_, al)| {
        if use_a {
            al[1]
        } else {
            al[0]
        }
    });
    let fitted = Effects {
        ambient_attenuation: a.map(|a| AmbientAttenuation {
            lambda: a.lambda,
            gamma: a.gamma,
        }),
        diffuse_gain: g.map(|g| DiffuseGain {
            alpha: g.alpha,
            mu: g.mu,
            sigma: g.sigma,
        }),
    };
    let d_aa = AmbientAttenuation::DEFAULT;
    let d_gd = DiffuseGain::DEFAULT;
    let ambient = a.map(|a| EffectFit {
        written_rms: use_a.then_some(a.rms),
        rms: a.rms,
        constant_rms: a.constant_rms,
        constant: a.constant,
        default_rms: weighted_rms(
            &p.c_default
                .iter()
                .map(|&c| ambient_attenuation(c, d_aa.lambda, d_aa.gamma))
                .collect::<Vec<_>>(),
            &p.ao,
            &p.w_ao,
        ),
    });
    let gain_fit = g.map(|g| EffectFit {
        written_rms: use_g.then(|| {
            weighted_rms(
                &p.c[best]
                    .iter()
                    .map(|&c| diffuse_gain(c, alpha_img, g.mu, g.sigma))
                    .collect::<Vec<_>>(),
                &p.g,
                &p.w_g,
            )
        }),
        rms: g.rms,
        constant_rms: g.constant_rms,
        constant: g.constant,
        default_rms: weighted_rms(
            &p.c_default
                .iter()
                .map(|&c| diffuse_gain(c, d_gd.alpha, d_gd.mu, d_gd.sigma))
                .collect::<Vec<_>>(),
            &p.g,
            &p.w_g,
        ),
    });
    MaterialCalibration {
        material: r.material,
        name: None,
        effects: Effects {
            ambient_attenuation: fitted.ambient_attenuation.filter(|_| use_a),
            diffuse_gain: fitted.diffuse_gain.filter(|_| use_g).map(|d| DiffuseGain {
                alpha: alpha_img,
                ..d
            }),
        },
        fitted,
        ambient_k: a.map(|a| a.k),
        curvature_radius: o.radii[best],
        ambient_scale: a.filter(|_| use_a).map(|a| a.k),
        check,
        ambient,
        gain: gain_fit,
        radii: o
            .radii
            .iter()
            .zip(f)
            .map(|(&radius, (a, g))| RadiusScore {
                radius,
                ambient_rms: a.map(|a| a.rms),
                gain_rms: g.map(|g| g.rms),
            })
            .collect(),
        vertices: p.c_default.len(),
        scale: p.orientation,
        rays: o.rays,
        rig: o.rig,
    }
}

/// The [`ShadingCheck`] under `rig` of a material with a gain fit and/or an ambient fit at
/// radius index `best`, with the image-fitted alpha of the gain alone and of both.
fn check_material(
    p: &Pool,
    a: Option<AmbientFit>,
    g: Option<GainFit>,
    best: usize,
    rig: Rig,
) -> (ShadingCheck, [f64; 2]) {
    let points: Vec<CheckPoint> = (0..p.area.len())
        .map(|i| {
            let c = p.c[best][i];
            let (ambient, ao) = match a {
                Some(a) => (a.k * ambient_attenuation(c, a.lambda, a.gamma), p.ao[i]),
                None => (1.0, 1.0),
            };
            CheckPoint {
                weight: p.area[i],
                ambient,
                ao,
                gain: g.map_or(1.0, |g| diffuse_gain(c, 1.0, g.mu, g.sigma)),
                // A rig without lights: each vertex is one pixel of the ambient term.
                moments: p.moments.get(i).copied().unwrap_or(LightMoments {
                    lights: 1.0,
                    ..LightMoments::default()
                }),
            }
        })
        .collect();
    shading_check(&points, rig)
}

/// Traces and estimates one mesh and appends each requested material's vertices to its pool.
/// Returns (hemisphere rays, shadow rays) traced.
fn pool_mesh(
    src: &MeshSource,
    requests: &[Request],
    o: &CalibrateOptions,
    pools: &mut [Pool],
    timings: &mut Timings,
) -> Result<(u64, u64)> {
    let mesh = &src.welded.mesh;
    let nv = mesh.positions.len();
    // Per request: vertex weights (a third of the incident area of that material's triangles).
    let mut weights: Vec<Option<Vec<f64>>> = vec![None; requests.len()];
    for (t, mat) in mesh.triangles.iter().zip(&src.triangle_material) {
        for (ri, r) in requests.iter().enumerate() {
            if *mat != Some(r.material) {
                continue;
            }
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let n = cross(crate::mesh::sub(b, a), crate::mesh::sub(c, a));
            let area = 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            let w = weights[ri].get_or_insert_with(|| vec![0.0; nv]);
            for v in t {
                w[*v as usize] += area / 3.0;
            }
        }
    }
    if weights.iter().all(Option::is_none) {
        return Ok((0, 0));
    }
    let clock = Instant::now();
    let surface = Surface::new(mesh.clone())?;
    let mask = |want: Effect| -> Vec<bool> {
        let mut m = vec![false; nv];
        for (r, w) in requests.iter().zip(&weights) {
            if let (true, Some(w)) = (r.effects.set().contains(want), w) {
                m.iter_mut().zip(w).for_each(|(m, &w)| *m |= w > 0.0);
            }
        }
        m
    };
    let m_ao = mask(Effect::AmbientAttenuation);
    let m_g = mask(Effect::DiffuseGain);
    let (any_ao, any_g) = (m_ao.iter().any(|&x| x), m_g.iter().any(|&x| x));
    let count = |m: &[bool]| m.iter().filter(|&&x| x).count() as u64;
    let rays = o.rays.rays as u64;
    let (mut ao, mut g, mut wg, mut moments) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut hemi, mut shadow) = (0, 0);
    if any_g {
        let lights = o.rig.orbit();
        let direct = direct_light(&surface, &lights);
        shadow = nv as u64 * lights.directions.len() as u64;
        let both: Vec<bool> = m_ao.iter().zip(&m_g).map(|(a, b)| *a || *b).collect();
        let ins = inscattering(
            &surface,
            &o.rays,
            if any_ao { &both } else { &m_g },
            &direct,
            any_ao,
            true,
        );
        hemi = rays * count(if any_ao { &both } else { &m_g });
        (g, wg) = gain(&ins.moments);
        ao = ins.ao;
        moments = ins.moments;
    } else if any_ao && o.rig.spec().ambient.bounce {
        // The sky's bounce reads the AO at every hit point: all vertices, then the bounce.
        let all = ambient_occlusion(&surface, &o.rays, &[]);
        ao = sky_with_bounce(&surface, &o.rays, &m_ao, &all);
        hemi = rays * (nv as u64 + count(&m_ao));
    } else if any_ao {
        ao = ambient_occlusion(&surface, &o.rays, &m_ao);
        hemi = rays * count(&m_ao);
    }
    timings.trace += clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    let mut cs = Vec::with_capacity(o.radii.len());
    for &r in &o.radii {
        cs.push(model_curvature(mesh, &curvature_options(r)).context("lighting curvature")?);
    }
    let c_default = model_curvature(
        mesh,
        &Options {
            normalize: Normalize::BBox,
            ..Options::default()
        },
    )
    .context("default curvature")?;
    timings.curvature += clock.elapsed().as_secs_f64();
    // Inside-out winding: the estimator's sign follows the winding; the model's C must be
    // positive in concave regions of the shape, so flip (and record scale -1).
    let flip = |c: &[f64]| -> Vec<f64> { c.iter().map(|&x| x * surface.orientation).collect() };
    let cs: Vec<Vec<f64>> = cs.iter().map(|c| flip(c)).collect();
    let c_default = flip(&c_default);

    for ((r, w), pool) in requests.iter().zip(&weights).zip(pools.iter_mut()) {
        let Some(w) = w else { continue };
        if pool.c.is_empty() {
            pool.c = vec![Vec::new(); o.radii.len()];
            pool.orientation = surface.orientation;
        } else if pool.orientation != surface.orientation {
            bail!("material {} is used by meshes wound both ways (one inside out): its curvature cannot share one sign; fix the winding", r.material);
        }
        for v in (0..nv).filter(|&v| w[v] > 0.0 && surface.normals[v] != [0.0; 3]) {
            for (i, c) in cs.iter().enumerate() {
                pool.c[i].push(c[v]);
            }
            pool.c_default.push(c_default[v]);
            pool.area.push(w[v]);
            if r.effects.ambient_attenuation.is_some() {
                pool.ao.push(ao[v]);
                pool.w_ao.push(w[v]);
            }
            if r.effects.diffuse_gain.is_some() {
                pool.g.push(g[v]);
                pool.w_g.push(w[v] * wg[v]);
                pool.moments.push(moments[v]);
            }
        }
    }
    Ok((hemi, shadow))
}

impl MaterialCalibration {
    /// The material's `extras.curvature_lighting` object: the fitted effects, `scale` 1 and
    /// the `calibration` record (units stated in it).
    pub fn to_json(&self) -> Value {
        let mut v = self.effects.to_json();
        let fit = |f: &EffectFit| {
            let mut j = json!({"rms": f.rms});
            if let Some(w) = f.written_rms {
                j["rms_as_written"] = json!(w);
            }
            j["constant_rms"] = json!(f.constant_rms);
            j["constant"] = json!(f.constant);
            j["default_parameters_rms"] = json!(f.default_rms);
            j
        };
        let mut cal = json!({
            "generator": concat!("curvbake ", env!("CARGO_PKG_VERSION")),
            "curvature": "C = -H * scale, H = the baked _CURVATURE: mean curvature times the mesh's bounding-box diagonal (normalization bbox) from a degree-2 quadric fit over a metric ball of curvature_radius (no smoothing)",
            "units": "curvature_radius and ao_distance are fractions of the mesh's bounding-box diagonal; rms are weighted by vertex area (the gain's also by the sum over lights of the vertex's direct light squared: the diffuse term's error light by light)",
            "curvature_radius": self.curvature_radius,
        });
        if let Some(k) = self.ambient_scale {
            cal["ambient_scale"] = json!(k);
            cal["ambient_scale_note"] = json!("multiply the ambient colour you pass to the snippet by ambient_scale: the model fitted to AO is ambient_scale * A_A(C)");
        }
        cal["ao_distance"] = json!(self.rays.ao_distance);
        cal["rays_per_vertex"] = json!(self.rays.rays);
        if self.rig != Rig::SunSky {
            cal["rig"] = self.rig.to_json();
        }
        if self.gain.is_some() || self.rig.spec().ambient.bounce {
            cal["albedo"] = json!(self.rays.albedo);
        }
        if self.gain.is_some() {
            cal["light_directions"] = json!(LIGHT_COUNT);
        }
        cal["seed"] = json!(self.rays.seed);
        cal["vertices"] = json!(self.vertices);
        if let Some(a) = &self.ambient {
            cal["ambient_attenuation"] = fit(a);
        }
        if let Some(g) = &self.gain {
            cal["diffuse_gain"] = fit(g);
        }
        if let Some(c) = &self.check {
            cal["shading_check"] = self.check_json(c);
        }
        cal["radii"] = Value::Array(
            self.radii
                .iter()
                .map(|r| {
                    let mut x = json!({"radius": r.radius});
                    if let Some(a) = r.ambient_rms {
                        x["ambient_attenuation_rms"] = json!(a);
                    }
                    if let Some(g) = r.gain_rms {
                        x["diffuse_gain_rms"] = json!(g);
                    }
                    x
                })
                .collect(),
        );
        if self.scale < 0.0 {
            cal["orientation"] = json!("the mesh is wound inside out (its normals point inwards), so the baked H is negative on convex regions; scale is -1 so that C is positive in concave regions of the shape");
        }
        v["scale"] = json!(self.scale);
        v["calibration"] = cal;
        v
    }
}

impl MaterialCalibration {
    /// The shading check's rig in words.
    fn rig_text(&self) -> String {
        let spec = self.rig.spec();
        match self.rig {
            Rig::SunSky => format!("ambient {} + one directional light {} at a time from each of the {LIGHT_COUNT} light directions (linear, times the base colour), as the preview shades", self.rig.ambient(), self.rig.key()),
            Rig::Overcast => format!("{}: {} (linear, times the base colour), as the preview shades", spec.name, spec.summary),
            Rig::Studio => format!("{}: {}, the key from each of the {LIGHT_COUNT} light directions in turn (linear, times the base colour), as the preview shades", spec.name, spec.summary),
        }
    }

    /// The `shading_check` object: the rig, the image RMS of each combination, and for each
    /// fitted effect whether it is on (with its parameters and the reason when it is not).
    fn check_json(&self, c: &ShadingCheck) -> Value {
        let mut j = json!({
            "rig": self.rig_text(),
            "pixels": if self.rig.has_lights() {
                "the (vertex, light) pairs the light reaches directly, weighted by vertex area: the preview's lit pixels"
            } else {
                "every vertex once, weighted by vertex area: the preview's pixels of the mesh"
            },
            "standard_rms": c.standard,
        });
        let fitted = self.fitted.to_json();
        let mut on = Vec::new();
        // Ambient attenuation first: the record's key order.
        for effect in [Effect::AmbientAttenuation, Effect::DiffuseGain] {
            let (key, rms) = (effect.key(), c.rms(EffectSet::of(effect)));
            let enabled = self.effects.set().contains(effect);
            let Some(mut params) = fitted.get(key).cloned() else {
                continue;
            };
            if key == "ambient_attenuation" {
                if let Some(k) = self.ambient_k {
                    params["ambient_scale"] = json!(k);
                }
            }
            j[format!("{key}_alone_rms")] = json!(rms);
            if enabled {
                on.push(key);
            } else {
                j[format!("{key}_off")] = json!({"parameters": params,
                    "reason": format!("not turned on: with it the shaded image is not closer to the ray-traced reference than without (image RMS over the rig's lit pairs, see the other fields); the fitted parameters are kept here for reference")});
            }
        }
        if self.fitted.ambient_attenuation.is_some() {
            j["both_rms"] = json!(c.both);
        }
        j["enabled"] = json!(on);
        j
    }
}

/// The curvature radius a `curvature_lighting` object was calibrated at: `None` without a
/// calibration record (or one without a radius); an error when the radius is not a number in
/// (0, 1] (a fraction of the diagonal, as [`CalibrateOptions::radii`]), since the calibrated
/// parameters would then be written over a curvature they were not fitted to.
pub fn calibrated_radius(lighting: &Value) -> Result<Option<f64>> {
    let Some(r) = lighting
        .get("calibration")
        .and_then(|c| c.get("curvature_radius"))
    else {
        return Ok(None);
    };
    match r.as_f64() {
        Some(x) if x > 0.0 && x <= 1.0 => Ok(Some(x)),
        _ => bail!(
            "'{EXTRAS_KEY}.calibration.curvature_radius' must be a number in (0, 1] (a fraction of the bounding-box diagonal), got {r}"
        ),
    }
}

/// One request per selected material (`selectors` as `--material`: indices or exact names,
/// all materials when empty), each fitting `effects`.
pub fn requests(json: &Value, selectors: &[String], effects: Effects) -> Result<Vec<Request>> {
    if effects.is_empty() {
        bail!("no effect to calibrate");
    }
    Ok(crate::gltf::materials::select(json, selectors)?
        .into_iter()
        .map(|material| Request { material, effects })
        .collect())
}

/// The profile file `curvbake calibrate` writes and `--profile` reads:
/// `{"generator", "curvature_radius", "materials": {NAME_OR_INDEX: curvature_lighting}}`, keyed
/// by the material's name when it is unique (and not a number), else its index; `rig` after
/// the radius when not the default. No timings,
/// so the bytes depend on the input and options alone.
pub fn profile_json(out: &Outcome, json: &Value) -> Value {
    let mats = crate::gltf::array(json, "materials");
    let mut m = serde_json::Map::new();
    for c in &out.materials {
        let unique = |n: &str| {
            mats.iter()
                .filter(|x| x.get("name").and_then(Value::as_str) == Some(n))
                .count()
                == 1
                && n.parse::<usize>().is_err()
        };
        let key = match &c.name {
            Some(n) if unique(n) => n.clone(),
            _ => c.material.to_string(),
        };
        m.insert(key, c.to_json());
    }
    let mut p = json!({
        "generator": concat!("curvbake ", env!("CARGO_PKG_VERSION")),
        "curvature_radius": out.curvature_radius,
    });
    // The default rig is left unstated, so earlier profiles stay byte-identical.
    if out.rig != Rig::SunSky {
        p["rig"] = json!(out.rig.to_string());
    }
    p["materials"] = Value::Object(m);
    p
}
