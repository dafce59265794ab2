//! Curvature maps in texture space: a surface's curvature rasterised into its UV layout.
//!
//! Triangles in UV space -> [`raster`] (which triangle owns each sub-sample, bands in
//! parallel) -> [`supersample`] (each texel's value from the triangles covering it, sampled
//! through a [`SurfaceValue`]: the mesh's own vertex values, or a high-poly source) ->
//! [`pad`] (gutter dilation) -> [`encode`] (8/16-bit, signed or concave/convex, PNG), each
//! over plain arrays; the glTF ends are [`surface`] (a document's UV triangles per material)
//! and [`embed`] (image, sampler, texture and record into the document).
//!
//! Seams need nothing special: the bake gives every vertex split by UV the value of its
//! welded vertex, so the two sides of a seam interpolate the same surface values, and the
//! dilation carries each side's edge values into its gutter.

pub mod embed;
pub mod encode;
pub mod pad;
pub mod raster;
pub mod source;
pub mod supersample;
pub mod surface;

pub use encode::{Channels, Depth, RangeChoice};

use crate::{bail_usage, Result};
use supersample::Pattern;

/// Largest map side accepted (texels); 8192^2 f64 texels are 512 MiB of working memory.
pub const MAX_SIZE: usize = 8192;

/// The curvature at a point of a triangle of the UV mesh, given its barycentric weights;
/// `None` when the surface has no value there (a high-poly source that nothing maps to).
pub trait SurfaceValue: Sync {
    /// The value at `bary` of `triangle`: corner weights summing to 1, each >= -1 (a texel
    /// centre just past an edge is sampled on the triangle's plane extended).
    fn value(&self, triangle: u32, bary: [f64; 3]) -> Option<f64>;
}

/// Values per vertex, interpolated linearly over each triangle (the mesh's own bake).
pub struct VertexValues<'a> {
    /// Corner indices per triangle.
    pub triangles: &'a [[u32; 3]],
    /// One value per vertex.
    pub values: &'a [f64],
}

impl SurfaceValue for VertexValues<'_> {
    fn value(&self, triangle: u32, bary: [f64; 3]) -> Option<f64> {
        let t = self.triangles[triangle as usize];
        Some((0..3).map(|k| bary[k] * self.values[t[k] as usize]).sum())
    }
}

/// How a map is rasterised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapOptions {
    /// Width and height in texels.
    pub size: usize,
    /// Sub-samples per texel side (n x n per texel).
    pub samples: u32,
    /// Gutter rings to dilate; `None`: [`pad::default_padding`].
    pub padding: Option<usize>,
}

impl Default for MapOptions {
    fn default() -> Self {
        MapOptions {
            size: 2048,
            samples: 4,
            padding: None,
        }
    }
}

impl MapOptions {
    /// Refuses a size outside 1..=[`MAX_SIZE`] or a sample count outside 1..=8 (usage errors).
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_SIZE).contains(&self.size) {
            bail_usage!("--size must be 1 to {MAX_SIZE} texels, got {}", self.size);
        }
        Pattern::grid(self.samples)?;
        Ok(())
    }

    /// The padding in force.
    pub fn padding(&self) -> usize {
        self.padding
            .unwrap_or_else(|| pad::default_padding(self.size))
    }
}

/// What the rasterisation found, in texels unless named otherwise (the report's counts).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MapCounts {
    /// Texels with every sub-sample covered.
    pub full: usize,
    /// Texels with some but not all sub-samples covered (edges, anti-aliased).
    pub partial: usize,
    /// Texels outside every triangle filled by the gutter dilation.
    pub padded: usize,
    /// Texels outside every triangle and beyond the padding (value 0: flat).
    pub empty: usize,
    /// Everything [`raster`] counted (triangles, overlapping texels).
    pub raster: raster::RasterCounts,
}

/// A rasterised map: one value per texel, row-major, row 0 at v = 0 (glTF's UV origin is the
/// image's top-left corner).
#[derive(Debug, Clone, PartialEq)]
pub struct CurvatureMap {
    /// Texels per side.
    pub size: usize,
    /// Values (finite; empty texels 0).
    pub values: Vec<f64>,
    /// Whether a triangle covered the texel (before padding).
    pub covered: Vec<bool>,
    /// What was found.
    pub counts: MapCounts,
}

/// Rasterises `surface` over the UV triangles (`uvs` per vertex, `triangles` of vertex
/// indices) into a `size` x `size` map, supersampled and padded as `opts` says.
/// Deterministic for any thread count. Cost: O(texels x samples + triangle bounding boxes x
/// samples), one [`SurfaceValue::value`] call per texel and covering triangle.
pub fn rasterize(
    uvs: &[[f64; 2]],
    triangles: &[[u32; 3]],
    surface: &dyn SurfaceValue,
    opts: &MapOptions,
) -> Result<CurvatureMap> {
    opts.validate()?;
    let size = opts.size;
    let pattern = Pattern::grid(opts.samples)?;
    let prep = raster::prepare(uvs, triangles, size, size);
    let n = pattern.count();
    let (bands, overlapping) = raster::for_each_band(&prep, &pattern, |band, owners| {
        let y0 = band * raster::BAND_ROWS;
        let rows = owners.len() / (n * size);
        let mut out = Vec::with_capacity(rows * size);
        for r in 0..rows {
            for x in 0..size {
                let i = (r * size + x) * n;
                let t = supersample::resolve_texel(
                    &owners[i..i + n],
                    x,
                    y0 + r,
                    &pattern,
                    &prep,
                    surface,
                );
                out.push(t);
            }
        }
        out
    });
    let mut counts = MapCounts {
        raster: prep.counts,
        ..MapCounts::default()
    };
    counts.raster.overlapping_texels = overlapping;
    let texels: Vec<supersample::TexelValue> = bands.concat();
    let mut values: Vec<f64> = texels.iter().map(|t| t.value).collect();
    let covered: Vec<bool> = texels.iter().map(|t| t.covered > 0).collect();
    for t in &texels {
        match t.covered as usize {
            0 => {}
            c if c == n => counts.full += 1,
            _ => counts.partial += 1,
        }
    }
    let mut filled = covered.clone();
    counts.padded = pad::dilate(&mut values, &mut filled, size, size, opts.padding());
    counts.empty = filled.iter().filter(|&&f| !f).count();
    Ok(CurvatureMap {
        size,
        values,
        covered,
        counts,
    })
}

/// A map encoded as an image.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedMap {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// The channel layout.
    pub channels: Channels,
    /// Bits per channel.
    pub depth: Depth,
    /// The |H| at full scale (recorded).
    pub range: f64,
    /// Whether the range was the asset's robust range (`false`: fixed by the caller).
    pub robust: bool,
    /// Covered texels whose |H| exceeded the range (stored at full scale).
    pub clipped: usize,
}

impl CurvatureMap {
    /// Encodes the map: the range (fixed, or the robust range of the covered texels), the
    /// codes and the PNG bytes. Cost: O(texels).
    pub fn encode(
        &self,
        channels: Channels,
        depth: Depth,
        range: RangeChoice,
    ) -> Result<EncodedMap> {
        let covered: Vec<f64> = self
            .values
            .iter()
            .zip(&self.covered)
            .filter(|(_, &c)| c)
            .map(|(&v, _)| v)
            .collect();
        let r = encode::choose_range(range, &covered);
        let codes = encode::encode(&self.values, channels, depth, r);
        let clipped = covered.iter().filter(|v| v.abs() > r).count();
        Ok(EncodedMap {
            png: encode::png(&codes, self.size, self.size, channels, depth)?,
            channels,
            depth,
            range: r,
            robust: matches!(range, RangeChoice::Robust),
            clipped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_field_is_reproduced_inside_and_padded_outside() {
        // A square chart in [0.25, 0.75]^2 carrying H = u (linear: exact at every texel).
        let uvs = [[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]];
        let tris = [[0, 1, 2], [0, 2, 3]];
        let values = [0.25, 0.75, 0.75, 0.25];
        let surface = VertexValues {
            triangles: &tris,
            values: &values,
        };
        let opts = MapOptions {
            size: 64,
            samples: 4,
            padding: Some(4),
        };
        let map = rasterize(&uvs, &tris, &surface, &opts).unwrap();
        assert_eq!(map.counts.full, 32 * 32);
        assert_eq!(map.counts.partial, 0);
        assert_eq!(map.counts.padded, 40 * 40 - 32 * 32);
        assert_eq!(map.counts.empty, 64 * 64 - 40 * 40);
        for y in 16..48 {
            for x in 16..48 {
                let want = (x as f64 + 0.5) / 64.0;
                assert!((map.values[y * 64 + x] - want).abs() < 1e-12);
            }
        }
        // The gutter continues the edge column's value outwards.
        assert!((map.values[30 * 64 + 13] - 16.5 / 64.0).abs() < 1e-12);
        assert_eq!(map.values[0], 0.0);
    }

    #[test]
    fn the_same_map_on_any_thread_count() {
        let uvs: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                let a = i as f64 * 0.7;
                [
                    0.5 + 0.45 * a.cos() * (i as f64 / 40.0),
                    0.5 + 0.45 * a.sin() * (i as f64 / 40.0),
                ]
            })
            .collect();
        let tris: Vec<[u32; 3]> = (0..38).map(|i| [i, i + 1, i + 2]).collect();
        let values: Vec<f64> = (0..40).map(|i| (i as f64).sin()).collect();
        let surface = VertexValues {
            triangles: &tris,
            values: &values,
        };
        let opts = MapOptions {
            size: 100,
            samples: 3,
            padding: None,
        };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| rasterize(&uvs, &tris, &surface, &opts).unwrap())
        };
        let a = run(1);
        assert_eq!(a, run(3));
        assert!(
            a.counts.raster.overlapping_texels > 0,
            "the spiral overlaps itself"
        );
        assert!(a.values.iter().all(|v| v.is_finite()));
    }
}
