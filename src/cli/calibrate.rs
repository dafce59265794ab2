//! `curvbake calibrate IN -o profile.json`: the flags -> a [`CalibrateJob`], one call to
//! [`job::calibrate_file`] (which writes a profile that `curvbake bake --profile` accepts),
//! the timings printed on stderr.

use super::out::eline;
use curvbake::job::{self, CalibrateJob};
use curvbake::lighting::calibrate::{self, CalibrateOptions};
use curvbake::lighting::rig::Rig;
use curvbake::lighting::RayOptions;
use curvbake::memory::Limit;
use curvbake::shading::effects::Effects;
use curvbake::{bail_usage, Context, Result};
use std::path::PathBuf;
use std::time::Instant;

/// An effects list naming at least one effect (`--effects` of `calibrate` and `preview`).
pub fn parse_effect_list(list: &str) -> Result<Effects> {
    let e = Effects::from_list(list).context("--effects")?;
    if e.is_empty() {
        bail_usage!("--effects '{list}' names no effect");
    }
    Ok(e)
}

/// Ray-tracing flags shared by `calibrate` and `preview`.
#[derive(clap::Args, Debug, Clone)]
pub struct RayArgs {
    /// Directions per vertex (stratified, cosine-weighted).
    #[arg(long, default_value_t = curvbake::lighting::DEFAULT_RAYS)]
    pub rays: usize,
    /// AO distance, a fraction of the bounding-box diagonal.
    #[arg(long, default_value_t = curvbake::lighting::DEFAULT_AO_DISTANCE)]
    pub ao_distance: f64,
    /// Albedo of the one-bounce reference (Lambertian).
    #[arg(long, default_value_t = curvbake::lighting::DEFAULT_ALBEDO)]
    pub albedo: f64,
    /// Seed of the per-vertex sample streams.
    #[arg(long, default_value_t = curvbake::lighting::DEFAULT_SEED)]
    pub seed: u64,
    /// Light rig the references are traced under and the shading check judges: sun-sky
    /// (ambient 0.25 x AO + one light 0.55), overcast (sky 0.8 x (visibility + its bounce)),
    /// studio (key 0.6 + fill 0.25 over ambient 0.1).
    #[arg(long, default_value = "sun-sky", value_name = "RIG")]
    pub rig: Rig,
}

impl RayArgs {
    /// The ray options the flags stand for, validated.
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
    /// Effects to fit: diffuse-gain, ambient-attenuation (comma separated; default both, or
    /// ambient-attenuation alone under a rig without directional light).
    #[arg(long, value_name = "LIST", value_parser = parse_effect_list)]
    pub effects: Option<Effects>,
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
    /// Memory the calibration may use, e.g. 8G (default: the machine's available memory; also
    /// CURVBAKE_MAX_MEMORY). A calibration estimated to need more is refused before it allocates.
    #[arg(long, value_name = "SIZE", value_parser = curvbake::memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `curvbake calibrate`: one [`job::calibrate_file`] call, then its summary on stderr.
pub fn run(a: CalibrateArgs) -> Result<()> {
    let start = Instant::now();
    let mut options = CalibrateOptions {
        rays: a.rays.options()?,
        weld_tolerance: a.weld_tolerance,
        rig: a.rays.rig,
        ..CalibrateOptions::default()
    };
    if !a.radii.is_empty() {
        options.radii = a.radii.clone();
    }
    let out = job::calibrate_file(&CalibrateJob {
        input: a.input.clone(),
        output: a.output.clone(),
        effects: a
            .effects
            .unwrap_or_else(|| calibrate::auto_effects(a.rays.rig)),
        materials: a.materials.clone(),
        options,
        allow_external_uris: a.allow_external_uris,
        max_memory: a.max_memory.map(|bytes| Limit {
            bytes,
            source: "--max-memory".into(),
        }),
    })?;
    if !a.quiet {
        print_summary(&out, &a, start.elapsed().as_secs_f64());
    }
    Ok(())
}

fn print_summary(out: &calibrate::Outcome, a: &CalibrateArgs, secs: f64) {
    let t = &out.timings;
    eline!(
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
            eline!(
                "  {label}: ambient k = {:.4}, lambda = {:.5}, gamma = {:.4}; RMS vs {} {:.4} (best constant {:.4}, {:.2}x; default parameters {:.4})",
                m.ambient_scale.unwrap_or(1.0), p.lambda, p.gamma,
                if m.rig.spec().ambient.bounce { "sky visibility + bounce" } else { "AO" }, f.rms, f.constant_rms, f.rms / f.constant_rms.max(1e-300), f.default_rms
            );
        }
        if let (Some(f), Some(p)) = (m.gain, m.effects.diffuse_gain) {
            eline!(
                "  {label}: diffuse alpha = {:.4}, mu = {:.4}, sigma = {:.4}; RMS vs gain {:.4} (best constant {:.4}, {:.2}x; default parameters {:.4})",
                p.alpha, p.mu, p.sigma, f.rms, f.constant_rms, f.rms / f.constant_rms.max(1e-300), f.default_rms
            );
        }
    }
}
