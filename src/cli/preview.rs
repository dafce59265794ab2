//! `curvbake preview IN -o fig.png`: the flags -> a [`PreviewJob`], one call to
//! [`job::preview_file`] (the paper's Figure 3 plus the ray-traced reference and a difference
//! strip, rendered on the CPU); prints how close the standard and the modulated images are to
//! the reference.

use super::out::eline;
use curvbake::job::{self, PreviewJob};
use curvbake::memory::Limit;
use curvbake::preview::{EffectsSource, PreviewOptions};
use curvbake::{bail_usage, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake preview spot.obj -o spot.png                       # calibrates, then renders\n  \
  curvbake preview lit.glb -o lit.png --view 120,30 --size 512  # the file's own effects\n  \
  curvbake preview a.glb -o a.png --profile a.profile.json --light 0,1,0\n\n\
Panels (each titled, false colours over a colour bar with values and units):\n\
curvature C | standard | curvature lighting | ray-traced reference;\n\
G_D (or k A_A) | error: standard | error: curvature lighting | curvature lighting - standard;\n\
a caption states the rig, the effects and parameters, and the RMS figures.")]
pub struct PreviewArgs {
    /// Input .gltf, .glb or .obj.
    pub input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mesh index to render.
    #[arg(long, default_value_t = 0)]
    pub mesh: usize,
    /// Pixels per panel side (each view is 4 x 2 titled panels; 256 gives a figure of about
    /// 1070 x 740 pixels).
    #[arg(long, default_value_t = curvbake::preview::DEFAULT_SIZE)]
    pub size: usize,
    /// Views around the mesh (1 to 12): azimuths AZ + 360 i / N, each with its own panels.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub views: usize,
    /// View direction AZIMUTH,ELEVATION in degrees (azimuth about +Y from +Z).
    #[arg(
        long,
        default_value = "30,20",
        value_name = "AZ,EL",
        allow_hyphen_values = true,
        value_parser = numbers::<2>
    )]
    pub view: [f64; 2],
    /// Direction towards the light X,Y,Z (world space). Default: upper left of the view.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = numbers::<3>)]
    pub light: Option<[f64; 3]>,
    /// Effects: auto (calibrate now), or a list with default parameters. Default: the
    /// materials' own effects, auto when they call for none.
    #[arg(long, value_name = "LIST", conflicts_with = "profile", value_parser = parse_effects)]
    pub effects: Option<EffectsSource>,
    /// A profile of effects (as `bake --profile`, e.g. from `curvbake calibrate`).
    #[arg(long, value_name = "FILE.json")]
    pub profile: Option<PathBuf>,
    #[command(flatten)]
    pub rays: super::calibrate::RayArgs,
    /// Weld split vertices within this distance (mesh units), as `bake --weld-tolerance`.
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Memory the preview may use, e.g. 8G (default: the machine's available memory; also
    /// CURVBAKE_MAX_MEMORY). A preview estimated to need more is refused before it allocates.
    #[arg(long, value_name = "SIZE", value_parser = curvbake::memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `N` comma-separated finite numbers (`--view`, `--light`).
fn numbers<const N: usize>(s: &str) -> Result<[f64; N]> {
    let v: Option<Vec<f64>> = s.split(',').map(|x| x.trim().parse::<f64>().ok()).collect();
    match v {
        Some(v) if v.len() == N && v.iter().all(|x| x.is_finite()) => {
            Ok(std::array::from_fn(|i| v[i]))
        }
        _ => bail_usage!("expected {N} comma-separated finite numbers"),
    }
}

/// `--effects`: `auto` (calibrate now) or a list with default parameters.
fn parse_effects(list: &str) -> Result<EffectsSource> {
    if list.trim() == "auto" {
        return Ok(EffectsSource::Auto);
    }
    let e = curvbake::shading::effects::Effects::from_list(list);
    Ok(EffectsSource::List(curvbake::Context::context(
        e,
        "--effects",
    )?))
}

/// `curvbake preview`: one [`job::preview_file`] call, then its errors against the
/// reference on stderr.
pub fn run(a: PreviewArgs) -> Result<()> {
    let [azimuth, elevation] = a.view;
    let effects = match (&a.effects, &a.profile) {
        (_, Some(p)) => EffectsSource::Profile(job::read_profile(p)?),
        (Some(e), None) => e.clone(),
        (None, None) => EffectsSource::File,
    };
    let options = PreviewOptions {
        mesh: a.mesh,
        size: a.size,
        azimuth,
        elevation,
        light: a.light,
        effects,
        rays: a.rays.options()?,
        weld_tolerance: a.weld_tolerance,
        rig: a.rays.rig,
        views: a.views,
    };
    let (fig, t) = job::preview_file(&PreviewJob {
        input: a.input.clone(),
        output: a.output.clone(),
        options,
        allow_external_uris: a.allow_external_uris,
        max_memory: a.max_memory.map(|bytes| Limit {
            bytes,
            source: "--max-memory".into(),
        }),
    })?;
    if !a.quiet {
        eline!(
            "curvbake: wrote {} ({}x{}); RMS vs the ray-traced reference over {} lit pixels: standard {:.4}, modulated {:.4} ({}); calibrate {:.2}s, curvature {:.2}s, trace {:.2}s, render {:.2}s",
            a.output.display(), fig.image.width, fig.image.height, fig.lit_pixels, fig.rms_standard, fig.rms_modulated,
            fig.ratio_text(), t.calibrate, t.curvature, t.trace, t.render
        );
    }
    Ok(())
}
