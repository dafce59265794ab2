//! `curvbake preview IN -o fig.png`: the paper's Figure 3 (plus the ray-traced reference and
//! a difference strip) rendered on the CPU ([`crate::preview`]); prints how close the
//! standard and the modulated images are to the reference.

use crate::gltf::write;
use crate::preview::{self, EffectsSource, PreviewOptions};
use crate::shading::effects::Effects;
use crate::{bail, Context, Result};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake preview spot.obj -o spot.png                       # calibrates, then renders\n  \
  curvbake preview lit.glb -o lit.png --view 120,30 --size 512  # the file's own effects\n  \
  curvbake preview a.glb -o a.png --profile a.profile.json --light 0,1,0\n\n\
Panels: G_D (false colour) | standard | curvature-modulated | ray-traced reference;\n\
strip: G_D scale | |standard - reference| x4 | |modulated - reference| x4 | modulated - standard x4.")]
pub struct PreviewArgs {
    /// Input .gltf, .glb or .obj.
    pub input: PathBuf,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mesh index to render.
    #[arg(long, default_value_t = 0)]
    pub mesh: usize,
    /// Pixels per panel side (the image is 4 x 2 panels).
    #[arg(long, default_value_t = 256)]
    pub size: usize,
    /// View direction AZIMUTH,ELEVATION in degrees (azimuth about +Y from +Z).
    #[arg(
        long,
        default_value = "30,20",
        value_name = "AZ,EL",
        allow_hyphen_values = true
    )]
    pub view: String,
    /// Direction towards the light X,Y,Z (world space). Default: upper left of the view.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub light: Option<String>,
    /// Effects: auto (calibrate now), or a list with default parameters. Default: the
    /// materials' own effects, auto when they call for none.
    #[arg(long, value_name = "LIST", conflicts_with = "profile")]
    pub effects: Option<String>,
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
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

fn numbers<const N: usize>(s: &str, flag: &str) -> Result<[f64; N]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            crate::Error::new(format!(
                "{flag} '{s}': expected {N} comma-separated numbers"
            ))
        })?;
    if v.len() != N || !v.iter().all(|x| x.is_finite()) {
        bail!("{flag} '{s}': expected {N} comma-separated finite numbers");
    }
    Ok(std::array::from_fn(|i| v[i]))
}

pub fn run(a: PreviewArgs) -> Result<()> {
    let [azimuth, elevation] = numbers::<2>(&a.view, "--view")?;
    let light = a
        .light
        .as_deref()
        .map(|l| numbers::<3>(l, "--light"))
        .transpose()?;
    let effects = match (&a.effects, &a.profile) {
        (_, Some(p)) => {
            let text = std::fs::read(p).with_context(|| format!("--profile {}", p.display()))?;
            EffectsSource::Profile(
                serde_json::from_slice(&text)
                    .with_context(|| format!("--profile {}", p.display()))?,
            )
        }
        (Some(l), None) if l.trim() == "auto" => EffectsSource::Auto,
        (Some(l), None) => EffectsSource::List(Effects::from_list(l).context("--effects")?),
        (None, None) => EffectsSource::File,
    };
    let o = PreviewOptions {
        mesh: a.mesh,
        size: a.size,
        azimuth,
        elevation,
        light,
        effects,
        rays: a.rays.options()?,
        weld_tolerance: a.weld_tolerance,
    };
    let input = a.input.display().to_string();
    let mut doc = crate::load::load_input(&a.input, a.allow_external_uris)?;
    let (fig, t) = preview::preview(&mut doc, &o).with_context(|| input.clone())?;
    write::atomic_write(&a.output, fig.image.png()?)
        .with_context(|| format!("-o {}", a.output.display()))?;
    if !a.quiet {
        eprintln!(
            "curvbake: wrote {} ({}x{}); RMS vs the ray-traced reference over {} lit pixels: standard {:.4}, modulated {:.4} ({}); calibrate {:.2}s, curvature {:.2}s, trace {:.2}s, render {:.2}s",
            a.output.display(), fig.image.width, fig.image.height, fig.lit_pixels, fig.rms_standard, fig.rms_modulated,
            fig.ratio_text(), t.calibrate, t.curvature, t.trace, t.render
        );
    }
    Ok(())
}
