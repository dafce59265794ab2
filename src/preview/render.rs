//! The preview's pixels: one camera ray per pixel through the BVH, shaded every way the
//! figure shows ([`PANELS`]) with the f64 model ([`crate::shading::model`]): the paper's
//! Figure 3 (curvature, standard, curvature-modulated) plus the ray-traced reference, the
//! model's factor and the error maps. [`super::figure`] lays the panels out and labels them.
//!
//! Lighting: the [`Rig`]'s, `ambient = rig ambient * base`, each light's `diffuse = its
//! intensity * base`, no specular; with the ambient scale `k` of a calibration folded into
//! the ambient colour. The model's image sums `shade` over the lights (the ambient term
//! once).

use super::camera::Camera;
use super::image::{byte, diverging, false_colour, srgb, Image};
use crate::lighting::bvh::Hit;
use crate::lighting::rig::{LightSet, Rig};
use crate::lighting::Surface;
use crate::shading::effects::{Effect, EffectSet, Effects};
use crate::shading::model::{ambient_attenuation, curv_from_baked, diffuse_gain, shade, standard};
use rayon::prelude::*;

/// Background (display value).
pub const BACKGROUND: [u8; 3] = [38, 38, 42];
/// Rows per parallel work item (fixed: results do not depend on the thread count).
const ROWS: usize = 8;

/// How one material shades.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaterialShading {
    /// Linear base colour.
    pub base: [f64; 3],
    /// The effects the material's curvature lighting applies.
    pub effects: Effects,
    /// The effects whose physics the reference simulates for this material: occlusion (AO)
    /// for ambient attenuation, the bounce for the diffuse gain.
    pub reference: EffectSet,
    /// Ambient scale `k` (1 without a calibration).
    pub k: f64,
    /// Which curvature field (`Inputs::fields`) and the `scale` of `C = -H * scale`.
    pub field: usize,
    /// See `field`.
    pub scale: f64,
}

/// Everything the renderer reads.
pub struct Inputs<'a> {
    /// The mesh, its normals and its hierarchy.
    pub surface: &'a Surface,
    /// Per triangle, an index into `materials`.
    pub triangle_material: &'a [usize],
    /// How each material is shaded.
    pub materials: &'a [MaterialShading],
    /// Baked-style curvature `H` per vertex, one field per curvature option set.
    pub fields: &'a [Vec<f64>],
    /// Reference ambient per vertex, in units of the unoccluded dome: AO, plus the sky's
    /// bounce under a rig whose dome bounces (materials with ambient attenuation).
    pub ao: &'a [f64],
    /// Reference one-bounce irradiance per vertex of all `lights`, in units of the key
    /// (materials with diffuse gain).
    pub indirect: &'a [f64],
    /// The rig.
    pub rig: Rig,
    /// Its lights: unit directions (the key first) and intensities relative to the key.
    pub lights: &'a LightSet,
}

const MISS: Px = Px {
    hit: false,
    lit: false,
    c: 0.0,
    gd: 1.0,
    aa: 1.0,
    std: BACKGROUND,
    modu: BACKGROUND,
    refr: BACKGROUND,
};

#[derive(Clone, Copy)]
struct Px {
    hit: bool,
    lit: bool,
    c: f64,
    gd: f64,
    aa: f64,
    std: [u8; 3],
    modu: [u8; 3],
    refr: [u8; 3],
}

fn display(c: [f64; 3]) -> [u8; 3] {
    c.map(|x| byte(srgb(x)))
}

fn interp(v: &[f64], t: [u32; 3], b: [f64; 3]) -> f64 {
    b[0] * v[t[0] as usize] + b[1] * v[t[1] as usize] + b[2] * v[t[2] as usize]
}

fn pixel(inp: &Inputs, cam: &Camera, x: usize, y: usize, size: usize) -> Px {
    let miss = MISS;
    let s = inp.surface;
    let d = cam.ray(x, y, size);
    let Some(h) = camera_hit(s, cam, x, y, size) else {
        return miss;
    };
    let t = s.triangles[h.triangle as usize];
    let b = [1.0 - h.u as f64 - h.v as f64, h.u as f64, h.v as f64];
    let mut n: [f64; 3] =
        std::array::from_fn(|k| (0..3).map(|i| b[i] * s.normals[t[i] as usize][k]).sum());
    let len = crate::mesh::norm(n);
    if len.is_nan() || len <= 0.0 {
        return miss;
    }
    n = n.map(|v| v / len);
    // Two-sided: an inside seen through an opening is shaded from the side it is seen.
    if crate::mesh::dot(n, d) > 0.0 {
        n = n.map(|v| -v);
    }
    let m = &inp.materials[inp.triangle_material[h.triangle as usize]];
    let c = curv_from_baked(interp(&inp.fields[m.field], t, b), m.scale);
    let p: [f64; 3] = std::array::from_fn(|k| cam.eye[k] + h.t as f64 * d[k]);
    let org: [f64; 3] = std::array::from_fn(|k| p[k] + s.ray_offset() * n[k]);
    let amb = m.base.map(|v| v * inp.rig.ambient());
    // The ambient term once (with the first light, or none), then each light's diffuse.
    let (mut std, mut modu) = ([0.0; 3], [0.0; 3]);
    // Lit: some light reaches the point and none that faces it is shadowed (the model has no
    // shadows, so only there is its light the reference's).
    let (mut direct, mut visible, mut shadowed) = (0.0, !inp.rig.has_lights(), false);
    let add = |acc: &mut [f64; 3], x: [f64; 3]| (0..3).for_each(|k| acc[k] += x[k]);
    // A rig without lights: the ambient term with a light of intensity 0.
    let dark = [([0.0, 1.0, 0.0], 0.0)];
    let lights: Vec<([f64; 3], f64)> = match inp.lights.directions.is_empty() {
        true => dark.to_vec(),
        false => inp
            .lights
            .directions
            .iter()
            .copied()
            .zip(inp.lights.weights.iter().copied())
            .collect(),
    };
    for (i, &(l, w)) in lights.iter().enumerate() {
        let (a, k) = if i == 0 { (amb, m.k) } else { ([0.0; 3], 1.0) };
        let dif = m.base.map(|v| v * inp.rig.key() * w);
        add(&mut std, standard(n, l, a, dif, [0.0; 3]));
        add(
            &mut modu,
            shade(c, n, l, a.map(|v| v * k), dif, [0.0; 3], &m.effects),
        );
        let ndl = crate::mesh::dot(n, l).max(0.0);
        if ndl > 0.0 && w > 0.0 {
            if s.bvh
                .occluded(s.bvh.local(org), l.map(|v| v as f32), 0.0, f32::INFINITY)
            {
                shadowed = true;
            } else {
                visible = true;
                direct += w * ndl;
            }
        }
    }
    let ao = if m.reference.contains(Effect::AmbientAttenuation) {
        interp(inp.ao, t, b)
    } else {
        1.0
    };
    let bounce = if m.reference.contains(Effect::DiffuseGain) {
        interp(inp.indirect, t, b)
    } else {
        0.0
    };
    let key = inp.rig.key();
    let refr: [f64; 3] = std::array::from_fn(|k| amb[k] * ao + m.base[k] * key * (direct + bounce));
    let gd = m
        .effects
        .diffuse_gain
        .map_or(1.0, |g| diffuse_gain(c, g.alpha, g.mu, g.sigma));
    let aa = m
        .effects
        .ambient_attenuation
        .map_or(1.0, |a| m.k * ambient_attenuation(c, a.lambda, a.gamma));
    Px {
        hit: true,
        lit: visible && !shadowed,
        c,
        gd,
        aa,
        std: display(std),
        modu: display(modu),
        refr: display(refr),
    }
}

/// The camera ray of pixel `(x, y)`'s nearest hit (the one query every pixel starts with).
fn camera_hit(s: &Surface, cam: &Camera, x: usize, y: usize, size: usize) -> Option<Hit> {
    let d32 = cam.ray(x, y, size).map(|v| v as f32);
    s.bvh.closest(s.bvh.local(cam.eye), d32, 0.0, f32::INFINITY)
}

/// Which vertices the figure reads: the corners of every triangle a camera ray hits at
/// `size` pixels per panel (the same rays as [`render`]), so the references need tracing
/// only there (about the half of a closed mesh that faces the camera); the pixels are the
/// same as with every vertex traced. Deterministic. Cost: `size^2` camera rays.
pub fn visible_vertices(s: &Surface, cam: &Camera, size: usize) -> Vec<bool> {
    let mut hit = vec![u32::MAX; size * size];
    hit.par_chunks_mut(ROWS * size)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (i, t) in chunk.iter_mut().enumerate() {
                let k = c * ROWS * size + i;
                if let Some(h) = camera_hit(s, cam, k % size, k / size, size) {
                    *t = h.triangle;
                }
            }
        });
    let mut mask = vec![false; s.positions.len()];
    for t in hit.into_iter().filter(|&t| t != u32::MAX) {
        for v in s.triangles[t as usize] {
            mask[v as usize] = true;
        }
    }
    mask
}

/// One view's pixels, shaded every way the figure shows them.
#[derive(Clone)]
pub struct View {
    /// Pixels per panel side.
    pub size: usize,
    px: Vec<Px>,
    /// Pixels of the mesh the rig's lights reach directly: some light with n . l > 0, and none
    /// of those shadowed (the model images have no shadows); every mesh pixel under a rig
    /// without directional lights.
    pub lit_pixels: usize,
    /// Sum over lit pixels and channels of the squared display-value error of the standard
    /// image against the reference.
    pub se_standard: f64,
    /// The same for the curvature-lit image.
    pub se_modulated: f64,
}

impl View {
    /// RMS over lit pixels of display values in [0, 1] (sRGB, all channels): the standard
    /// image's and the curvature-lit image's against the reference.
    pub fn rms(&self) -> (f64, f64) {
        rms(self.lit_pixels, self.se_standard, self.se_modulated)
    }
}

/// RMS over `lit` pixels (three channels each) from sums of squared errors; 0 without pixels.
pub fn rms(lit: usize, se_standard: f64, se_modulated: f64) -> (f64, f64) {
    let r = |se: f64| {
        if lit > 0 {
            (se / (3 * lit) as f64).sqrt()
        } else {
            0.0
        }
    };
    (r(se_standard), r(se_modulated))
}

/// Casts the rays of one view at `size` pixels per panel and shades each pixel. Deterministic
/// for any thread count. Cost: `size^2` camera rays and up to `size^2` shadow rays per light.
pub fn render(inp: &Inputs, cam: &Camera, size: usize) -> View {
    let mut px = vec![MISS; size * size];
    px.par_chunks_mut(ROWS * size)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (i, o) in chunk.iter_mut().enumerate() {
                let k = c * ROWS * size + i;
                *o = pixel(inp, cam, k % size, k / size, size);
            }
        });
    let (mut lit, mut se_std, mut se_mod) = (0usize, 0.0, 0.0);
    for p in px.iter().filter(|p| p.hit && p.lit) {
        lit += 1;
        for k in 0..3 {
            let (r, s, m) = (
                p.refr[k] as f64 / 255.0,
                p.std[k] as f64 / 255.0,
                p.modu[k] as f64 / 255.0,
            );
            se_std += (s - r) * (s - r);
            se_mod += (m - r) * (m - r);
        }
    }
    View {
        size,
        px,
        lit_pixels: lit,
        se_standard: se_std,
        se_modulated: se_mod,
    }
}

/// Panels of one view, in the order [`View::paint`] returns them.
pub const PANELS: [Panel; 8] = [
    Panel::Curvature,
    Panel::Standard,
    Panel::Modulated,
    Panel::Reference,
    Panel::Factor,
    Panel::ErrorStandard,
    Panel::ErrorModulated,
    Panel::Difference,
];

/// What one panel of a view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Panel {
    /// `C` in a diverging colour map (blue convex, red concave), symmetric about 0.
    Curvature,
    /// The standard model: ambient + diffuse.
    Standard,
    /// The curvature lighting model (the material's effects).
    Modulated,
    /// The ray-traced reference under the rig.
    Reference,
    /// The model's factor in false colour: `G_D` where a material has the diffuse gain,
    /// else `k * A_A`.
    Factor,
    /// `|standard - reference|` (display values) in false colour, 0 to [`ERROR_RANGE`].
    ErrorStandard,
    /// `|curvature lighting - reference|`, as [`Panel::ErrorStandard`].
    ErrorModulated,
    /// `curvature lighting - standard`, signed, -[`ERROR_RANGE`] to +[`ERROR_RANGE`].
    Difference,
}

/// The error maps' full scale, display values (the maps show differences times 4).
pub const ERROR_RANGE: f64 = 0.25;

/// Which model factor the [`Panel::Factor`] shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Factor {
    /// The diffuse gain `G_D(C)`.
    Gain,
    /// The ambient factor `k * A_A(C)`.
    Ambient,
}

/// The value ranges of the false-colour panels, common to every view of a figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// `C` from `-curvature` (convex) to `+curvature` (concave): the 95th percentile of `|C|`
    /// over the mesh pixels, rounded up to two significant digits (1 when that is 0).
    pub curvature: f64,
    /// What the factor panel shows.
    pub factor: Factor,
    /// Its range, low to high.
    pub factor_range: (f64, f64),
}

/// `x > 0` rounded up to two significant digits.
fn round_up_2(x: f64) -> f64 {
    let e = 10f64.powf(x.log10().floor() - 1.0);
    (x / e).ceil() * e
}

/// The scales of `views` (of one figure) for `materials`.
pub fn scales(views: &[View], materials: &[MaterialShading]) -> Scales {
    let mut c: Vec<f64> = views
        .iter()
        .flat_map(|v| v.px.iter().filter(|p| p.hit).map(|p| p.c.abs()))
        .filter(|x| x.is_finite())
        .collect();
    c.sort_by(f64::total_cmp);
    let p95 = c.get((c.len() * 95 / 100).min(c.len().saturating_sub(1)));
    let curvature = match p95 {
        Some(&x) if x > 0.0 => round_up_2(x),
        _ => 1.0,
    };
    let gain = materials.iter().any(|m| m.effects.diffuse_gain.is_some());
    let ambient = materials
        .iter()
        .any(|m| m.effects.ambient_attenuation.is_some());
    let factor = if ambient && !gain {
        Factor::Ambient
    } else {
        Factor::Gain
    };
    let (mut lo, mut hi) = (1.0f64, 1.0f64);
    match factor {
        // 1 to the largest (or smallest) 1 + alpha over the materials.
        Factor::Gain => {
            for g in materials.iter().filter_map(|m| m.effects.diffuse_gain) {
                lo = lo.min(1.0 + g.alpha);
                hi = hi.max(1.0 + g.alpha);
            }
        }
        Factor::Ambient => {
            for p in views.iter().flat_map(|v| v.px.iter().filter(|p| p.hit)) {
                lo = lo.min(p.aa);
                hi = hi.max(p.aa);
            }
        }
    }
    if hi - lo <= 1e-12 {
        hi = lo + 1.0;
    }
    Scales {
        curvature,
        factor,
        factor_range: (lo, hi),
    }
}

/// Mean absolute difference of two display colours, in [0, 1].
fn diff(a: [u8; 3], b: [u8; 3]) -> f64 {
    (0..3)
        .map(|k| (a[k] as f64 - b[k] as f64).abs())
        .sum::<f64>()
        / (3.0 * 255.0)
}

impl View {
    /// The colour of `panel` at a mesh pixel `p`.
    fn colour(p: &Px, panel: Panel, sc: &Scales) -> [u8; 3] {
        let (lo, hi) = sc.factor_range;
        match panel {
            Panel::Curvature => diverging(p.c / sc.curvature),
            Panel::Standard => p.std,
            Panel::Modulated => p.modu,
            Panel::Reference => p.refr,
            Panel::Factor => {
                let v = match sc.factor {
                    Factor::Gain => p.gd,
                    Factor::Ambient => p.aa,
                };
                false_colour((v - lo) / (hi - lo))
            }
            Panel::ErrorStandard => false_colour(diff(p.std, p.refr) / ERROR_RANGE),
            Panel::ErrorModulated => false_colour(diff(p.modu, p.refr) / ERROR_RANGE),
            Panel::Difference => {
                let signed = (0..3)
                    .map(|k| p.modu[k] as f64 - p.std[k] as f64)
                    .sum::<f64>()
                    / (3.0 * 255.0);
                false_colour(0.5 + 0.5 * signed / ERROR_RANGE)
            }
        }
    }

    /// The panel images ([`PANELS`] order), `size` x `size` each, background where the mesh
    /// is not.
    pub fn paint(&self, sc: &Scales) -> Vec<Image> {
        PANELS
            .iter()
            .map(|&panel| {
                let mut img = Image::new(self.size, self.size, BACKGROUND);
                for (i, p) in self.px.iter().enumerate().filter(|(_, p)| p.hit) {
                    img.set(i % self.size, i / self.size, View::colour(p, panel, sc));
                }
                img
            })
            .collect()
    }
}
