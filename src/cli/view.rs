//! `curvbake view IN -o page.html`: the flags -> a [`ViewJob`], one call to
//! [`job::view_file`] (a self-contained HTML page to tune the curvature lighting by eye).

use super::out::eline;
use curvbake::job::{self, ViewJob};
use curvbake::memory::Limit;
use curvbake::shading::effects::Effects;
use curvbake::view::{AoChoice, ViewOptions};
use curvbake::Result;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake view lit.glb -o lit.html                  # the materials' effects (or both, defaults)\n  \
  curvbake view spot.obj -o spot.html --ao on        # bakes in memory; with the ray-traced AO\n  \
  curvbake view a.glb -o a.html --effects ambient-attenuation --mesh 2\n\n\
The page opens from disk (no server, no network): standard and curvature lighting split by a\n\
slider, a slider per parameter, the histogram of C with G_D and A_A, and \"export profile\",\n\
which saves the JSON that `curvbake bake --profile` reads.")]
pub struct ViewArgs {
    /// Input .gltf, .glb or .obj (not baked: baked in memory with `bake`'s defaults).
    pub input: PathBuf,
    /// Output HTML page.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Mesh index to show.
    #[arg(long, default_value_t = 0)]
    pub mesh: usize,
    /// Effects to tune (comma list, default parameters). Default: the materials' own, both
    /// effects when none calls for any.
    #[arg(long, value_name = "LIST", value_parser = parse_effects)]
    pub effects: Option<Effects>,
    /// The ray-traced AO overlay: auto (when a material was calibrated, traced as its
    /// calibration record says), on or off.
    #[arg(long, value_name = "WHEN", default_value = "auto", value_parser = clap::value_parser!(AoChoice))]
    pub ao: AoChoice,
    #[command(flatten)]
    pub rays: super::calibrate::RayArgs,
    /// Weld split vertices within this distance (mesh units), as `bake --weld-tolerance`.
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Memory it may use, e.g. 8G (default: the machine's available memory; also
    /// CURVBAKE_MAX_MEMORY).
    #[arg(long, value_name = "SIZE", value_parser = curvbake::memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `--effects`: a list with default parameters.
fn parse_effects(list: &str) -> Result<Effects> {
    curvbake::Context::context(Effects::from_list(list), "--effects")
}

/// `curvbake view`: one [`job::view_file`] call, then what the page holds on stderr.
pub fn run(a: ViewArgs) -> Result<()> {
    let page = job::view_file(&ViewJob {
        input: a.input.clone(),
        output: a.output.clone(),
        options: ViewOptions {
            mesh: a.mesh,
            effects: a.effects,
            ao: a.ao,
            rays: a.rays.options()?,
            weld_tolerance: a.weld_tolerance,
        },
        allow_external_uris: a.allow_external_uris,
        max_memory: a.max_memory.map(|bytes| Limit {
            bytes,
            source: "--max-memory".into(),
        }),
    })?;
    if !a.quiet {
        for n in &page.notes {
            eline!("curvbake: note: {n}");
        }
        eline!(
            "curvbake: wrote {} ({} bytes): {} vertices, {} triangles, effects {}, scale {:.6}{}",
            a.output.display(),
            page.html.len(),
            page.vertices,
            page.triangles,
            page.effects.to_json(),
            page.scale,
            if page.ao {
                ", ray-traced AO overlay"
            } else {
                ""
            }
        );
    }
    Ok(())
}
