//! `curvbake calibrate IN -o profile.json`: fits the lighting model per material against
//! ray-traced references ([`crate::lighting::calibrate`]) and writes a profile that
//! `curvbake bake --profile` accepts. Timings go to stderr, not into the file.

use crate::gltf::write;
use crate::lighting::calibrate::{self, CalibrateOptions};
use crate::lighting::RayOptions;
use crate::shading::effects::Effects;
use crate::{bail, Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// Ray-tracing flags shared by `calibrate` and `preview`.
#[derive(clap::Args, Debug, Clone)]
pub struct RayArgs {
    /// Directions per vertex (stratified, cosine-weighted).
    #[arg(long, default_value_t = crate::lighting::DEFAULT_RAYS)]
    pub rays: usize,
    /// AO distance, a fraction of the bounding-box diagonal.
    #[arg(long, default_value_t = crate::lighting::DEFAULT_AO_DISTANCE)]
    pub ao_distance: f64,
    /// Albedo of the one-bounce reference (Lambertian).
    #[arg(long, default_value_t = crate::lighting::DEFAULT_ALBEDO)]
    pub albedo: f64,
    /// Seed of the per-vertex sample streams.
    #[arg(long, default_value_t = crate::lighting::DEFAULT_SEED)]
    pub seed: u64,
}

impl RayArgs {
    pub fn options(&self) -> Result<RayOptions> {
        let o = RayOptions {
            rays: self.rays,
            ao_distance: self.ao_distance,
            albedo: self.albedo,
            seed: self.seed,
        };
        o.validate()?;
        Ok(o)
    }
}

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake calibrate snow.glb -o snow.profile.json\n  \
  curvbake bake snow.glb -o snow.lit.glb --profile snow.profile.json\n  \
  curvbake calibrate scene.glb -o p.json --material Snow --effects ambient-attenuation --rays 256")]
pub struct CalibrateArgs {
    /// Input .gltf, .glb or .obj.
    pub input: PathBuf,
    /// Output profile (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Effects to fit: diffuse-gain, ambient-attenuation (comma separated; default both).
    #[arg(
        long,
        value_name = "LIST",
        default_value = "diffuse-gain,ambient-attenuation"
    )]
    pub effects: String,
    /// Material (index or exact name) to calibrate; repeatable. Default: all.
    #[arg(long = "material", value_name = "NAME_OR_INDEX")]
    pub materials: Vec<String>,
    /// Candidate curvature radius (fraction of the diagonal); repeatable. Default 0.005,
    /// 0.01, 0.02, 0.04.
    #[arg(long = "radius", value_name = "FRACTION")]
    pub radii: Vec<f64>,
    #[command(flatten)]
    pub rays: RayArgs,
    /// Weld split vertices within this distance (mesh units), as `bake --weld-tolerance`.
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

pub fn run(a: CalibrateArgs) -> Result<()> {
    let start = Instant::now();
    let effects = Effects::from_list(&a.effects).context("--effects")?;
    if effects.is_empty() {
        bail!("--effects '{}' names no effect", a.effects);
    }
    let mut o = CalibrateOptions {
        rays: a.rays.options()?,
        weld_tolerance: a.weld_tolerance,
        ..CalibrateOptions::default()
    };
    if !a.radii.is_empty() {
        o.radii = a.radii.clone();
    }
    let input = a.input.display().to_string();
    let doc = crate::load::load_input(&a.input, a.allow_external_uris)?;
    let req =
        calibrate::requests(&doc.json, &a.materials, effects).with_context(|| input.clone())?;
    let out = calibrate::calibrate(&doc, &req, &o).with_context(|| input.clone())?;
    let mut text = serde_json::to_vec_pretty(&calibrate::profile_json(&out, &doc.json))?;
    text.push(b'\n');
    write::atomic_write(&a.output, text).with_context(|| format!("-o {}", a.output.display()))?;
    if !a.quiet {
        print_summary(&out, &a, start.elapsed().as_secs_f64());
    }
    Ok(())
}

fn print_summary(out: &calibrate::Outcome, a: &CalibrateArgs, secs: f64) {
    let t = &out.timings;
    eprintln!(
        "curvbake: calibrated {} material(s) at curvature radius {} x diagonal, wrote {} in {secs:.2}s \
         (decode {:.2}s, trace {:.2}s, curvature {:.2}s, fit {:.2}s; {} hemisphere + {} shadow rays)",
        out.materials.len(),
        out.curvature_radius,
        a.output.display(),
        t.decode,
        t.trace,
        t.curvature,
        t.fit,
        out.hemisphere_rays,
        out.shadow_rays
    );
    for m in &out.materials {
        let label = m
            .name
            .as_deref()
            .map_or(format!("material {}", m.material), |n| {
                format!("material {} '{n}'", m.material)
            });
        if let (Some(f), Some(p)) = (m.ambient, m.effects.ambient_attenuation) {
            eprintln!(
                "  {label}: ambient k = {:.4}, lambda = {:.5}, gamma = {:.4}; RMS vs AO {:.4} (best constant {:.4}, {:.2}x; default parameters {:.4})",
                m.ambient_scale.unwrap_or(1.0), p.lambda, p.gamma, f.rms, f.constant_rms, f.rms / f.constant_rms.max(1e-300), f.default_rms
            );
        }
        if let (Some(f), Some(p)) = (m.gain, m.effects.diffuse_gain) {
            eprintln!(
                "  {label}: diffuse alpha = {:.4}, mu = {:.4}, sigma = {:.4}; RMS vs gain {:.4} (best constant {:.4}, {:.2}x; default parameters {:.4})",
                p.alpha, p.mu, p.sigma, f.rms, f.constant_rms, f.rms / f.constant_rms.max(1e-300), f.default_rms
            );
        }
    }
}
