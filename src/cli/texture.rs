//! `curvbake texture INPUT -o OUTPUT`: the flags -> a [`TextureJob`], one call to
//! [`job::texture_file`], the printed summary.

use curvbake::bake::space::SpaceMode;
use curvbake::curvature::flags::CurvatureFlags;
use curvbake::curvature::{Estimator, Neighborhood, Normalize, Preset, ScaleLength};
use curvbake::job::{self, BakeSettings, TextureJob, TextureReport, TextureSettings};
use curvbake::memory::{self, Limit};
use curvbake::texture::{Channels, Depth, MapOptions, RangeChoice};
use curvbake::Result;
use std::num::NonZeroU32;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
  curvbake texture model.glb -o model.curv.glb --size 2048\n  \
  curvbake texture low.glb -o low.curv.glb --image curvature.png --bits 8 --channels concave-convex")]
pub struct TextureArgs {
    /// Input .gltf, .glb or .obj with UVs.
    pub input: PathBuf,
    /// Output .glb or .gltf: the input plus the map (image, sampler, texture, material record).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the map as this PNG file.
    #[arg(long, value_name = "FILE.png")]
    pub image: Option<PathBuf>,
    /// Bake the curvature of this high-poly source (.gltf, .glb, .obj; same mesh space as the
    /// input) into the input's UVs instead of the input's own.
    #[arg(long, value_name = "HIGH")]
    pub from: Option<PathBuf>,
    /// With --from: how far along the input's normal, either way, a texel looks for the source
    /// before taking its closest point: a length (mesh units) or a diagonal fraction (`0.02d`).
    #[arg(long, value_name = "LEN", value_parser = parse_cage, requires = "from")]
    pub cage: Option<ScaleLength>,
    /// Map width and height in texels.
    #[arg(long, default_value_t = 2048, value_name = "PX")]
    pub size: usize,
    /// Supersampling: an N x N grid of samples per texel (1 to 8).
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub samples: u32,
    /// Gutter rings dilated around each UV chart (default: size / 64, at least 2).
    #[arg(long, value_name = "PX")]
    pub padding: Option<usize>,
    /// The UV set to rasterise into (TEXCOORD_N).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub uv: u32,
    /// signed (one channel: 0.5 + 0.5 H / range) or concave-convex (red: concave, green: convex).
    #[arg(long, default_value = "signed")]
    pub channels: Channels,
    /// Bits per channel: 8 or 16.
    #[arg(long, default_value_t = 16)]
    pub bits: u32,
    /// |H| at full scale: `robust` (the 99th percentile of the map's |H|) or a number shared by
    /// a set of assets; recorded either way.
    #[arg(long, default_value = "robust", value_name = "robust|H")]
    pub range: RangeChoice,
    /// Curvature: starting option set (auto, fast, balanced, accurate), as for `bake`.
    #[arg(long, default_value = "auto")]
    pub preset: Preset,
    /// Curvature: estimator (quadric or cotan).
    #[arg(long)]
    pub method: Option<Estimator>,
    /// Curvature at one length scale: LEN in the units of --space, or `Xd` (of the diagonal).
    #[arg(long, value_name = "LEN", conflicts_with_all = ["method", "rings", "smooth"])]
    pub scale: Option<ScaleLength>,
    /// Curvature: a neighbourhood of K edge rings.
    #[arg(long)]
    pub rings: Option<NonZeroU32>,
    /// Curvature: fit degree 2, 3 or 4.
    #[arg(long)]
    pub degree: Option<u8>,
    /// Curvature: iterations of field smoothing.
    #[arg(long)]
    pub smooth: Option<u32>,
    /// Curvature: none, bbox or length=L (as for `bake`).
    #[arg(long)]
    pub normalize: Option<Normalize>,
    /// Weld split vertices within this distance (mesh units; 0 = exact).
    #[arg(long, default_value_t = 0.0)]
    pub weld_tolerance: f64,
    /// Units the curvature is computed in: world or mesh.
    #[arg(long, default_value = "world", value_name = "world|mesh")]
    pub space: SpaceMode,
    /// Read URIs outside the input's folder (absolute, `..`); network URIs are never fetched.
    #[arg(long)]
    pub allow_external_uris: bool,
    /// Allow the output to replace the input file (or files it references).
    #[arg(long)]
    pub overwrite_input: bool,
    /// Memory the job may use, e.g. 8G (default: the machine's available memory).
    #[arg(long, value_name = "SIZE", value_parser = memory::parse_size)]
    pub max_memory: Option<u64>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

impl TextureArgs {
    /// The job the flags stand for.
    pub fn job(&self) -> Result<TextureJob> {
        let bake = BakeSettings {
            preset: self.preset,
            curvature: CurvatureFlags {
                method: self.method,
                scale: self.scale,
                neighborhood: self.rings.map(Neighborhood::Rings),
                degree: self.degree,
                smooth: self.smooth,
                normalize: self.normalize,
                principal: false,
            },
            weld_tolerance: self.weld_tolerance,
            space: self.space,
            allow_external_uris: self.allow_external_uris,
            overwrite_input: self.overwrite_input,
            max_memory: self.max_memory.map(|bytes| Limit {
                bytes,
                source: "--max-memory".into(),
            }),
            ..BakeSettings::default()
        };
        Ok(TextureJob {
            input: self.input.clone(),
            output: self.output.clone(),
            image: self.image.clone(),
            from: self.from.clone(),
            settings: TextureSettings {
                bake,
                map: MapOptions {
                    size: self.size,
                    samples: self.samples,
                    padding: self.padding,
                },
                uv: self.uv,
                channels: self.channels,
                depth: Depth::from_bits(self.bits)?,
                range: self.range,
                cage: self.cage.unwrap_or(job::DEFAULT_CAGE),
            },
        })
    }
}

/// `--cage`: a length or a diagonal fraction, as `--scale` spells them.
fn parse_cage(s: &str) -> std::result::Result<ScaleLength, String> {
    let cage = s.parse::<ScaleLength>().ok();
    cage.filter(|c| *c != ScaleLength::Auto).ok_or_else(|| {
        format!("--cage must be a length > 0 (e.g. 0.05) or a fraction of the bounding-box diagonal (e.g. 0.02d), got '{s}'")
    })
}

/// Runs the job and prints one line per map.
pub fn run(a: TextureArgs) -> Result<()> {
    let report = job::texture_file(&a.job()?)?;
    if !a.quiet {
        super::out::stdout(summary(&a, &report).as_bytes());
    }
    Ok(())
}

/// The printed summary: per map its coverage, padding, overlaps and range.
fn summary(a: &TextureArgs, r: &TextureReport) -> String {
    let mut s = String::new();
    for n in &r.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    if !r.without_uvs.is_empty() {
        s.push_str(&format!(
            "note: {} triangle primitive(s) without TEXCOORD_{} left out\n",
            r.without_uvs.len(),
            a.uv
        ));
    }
    for m in &r.maps {
        let c = &m.counts;
        let total = (a.size * a.size) as f64;
        s.push_str(&format!(
            "material {}: {}x{} map, {:.1}% covered ({} full, {} partial texels), {} padded, {} empty; {} overlapping texels, {} mirrored triangles; range {} ({}), {} clipped\n",
            m.material,
            a.size,
            a.size,
            100.0 * (c.full + c.partial) as f64 / total,
            c.full,
            c.partial,
            c.padded,
            c.empty,
            c.raster.overlapping_texels,
            c.raster.mirrored_triangles,
            m.range,
            if m.robust { "robust" } else { "fixed" },
            m.clipped,
        ));
        if let (Some(p), Some(cage)) = (&m.projection, r.cage) {
            s.push_str(&format!(
                "  from the source: {} texel samples along the normal within {cage:.4}, {} at the closest point, {} without a value\n",
                p.ray_hits, p.closest_point, p.missed
            ));
        }
    }
    s.push_str(&format!(
        "wrote {} in {:.2} s\n",
        a.output.display(),
        r.seconds
    ));
    s
}
