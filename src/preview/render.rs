//! The preview's pixels: one camera ray per pixel through the BVH, shaded four ways with the
//! f64 model ([`crate::shading::model`]), laid out as the paper's Figure 3 plus the
//! ray-traced reference and a difference strip.
//!
//! Layout (panels of `size` x `size`): top row `G_D` in false colour, standard ambient and
//! diffuse, curvature-modulated, ray-traced reference (ambient x AO, direct with shadows and
//! one bounce); bottom strip: the `G_D` colour scale, `|standard - reference| x 4`,
//! `|modulated - reference| x 4`, `(modulated - standard) x 4` (signed: green = 0).
//!
//! Lighting: the [`Rig`]'s, `ambient = rig ambient * base`, each light's `diffuse = its
//! intensity * base`, no specular; with the ambient scale `k` of a calibration folded into
//! the ambient colour. The model's image sums `shade` over the lights (the ambient term
//! once).

use super::camera::Camera;
use super::image::{byte, false_colour, srgb, Image};
use crate::lighting::bvh::Hit;
use crate::lighting::rig::{LightSet, Rig};
use crate::lighting::Surface;
use crate::shading::effects::{Effect, EffectSet, Effects};
use crate::shading::model::{curv_from_baked, diffuse_gain, shade, standard};
use rayon::prelude::*;

/// Background (display value).
const BACKGROUND: [u8; 3] = [38, 38, 42];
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

/// The rendered figure and how close each model image is to the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The whole figure.
    pub image: Image,
    /// Pixels of the mesh that the light reaches directly (n . l > 0, not shadowed).
    pub lit_pixels: usize,
    /// RMS over lit pixels of display values in [0, 1] (sRGB, all channels).
    pub rms_standard: f64,
    /// The same for the curvature-modulated image.
    pub rms_modulated: f64,
}

impl Figure {
    /// The modulated image's error against the standard's, for the summary line: a ratio when
    /// the standard's error is at least one 8-bit step (1/255); below that the ratio measures
    /// only rounding (it reaches 10^300 when the standard matches the reference exactly).
    pub fn ratio_text(&self) -> String {
        const STEP: f64 = 1.0 / 255.0;
        if self.rms_standard >= STEP {
            format!("{:.2}x", self.rms_modulated / self.rms_standard)
        } else {
            "standard within one 8-bit step of the reference".into()
        }
    }
}

#[derive(Clone, Copy)]
struct Px {
    hit: bool,
    lit: bool,
    gd: f64,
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
    let miss = Px {
        hit: false,
        lit: false,
        gd: 1.0,
        std: BACKGROUND,
        modu: BACKGROUND,
        refr: BACKGROUND,
    };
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
    let (mut direct, mut visible) = (0.0, !inp.rig.has_lights());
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
        let lit = ndl > 0.0
            && w > 0.0
            && !s
                .bvh
                .occluded(s.bvh.local(org), l.map(|v| v as f32), 0.0, f32::INFINITY);
        if lit {
            visible = true;
            direct += w * ndl;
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
    Px {
        hit: true,
        lit: visible,
        gd,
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

/// Renders the figure at `size` pixels per panel. Deterministic for any thread count.
/// Cost: `size^2` camera rays and up to `size^2` shadow rays.
pub fn render(inp: &Inputs, cam: &Camera, size: usize) -> Figure {
    let mut px = vec![
        Px {
            hit: false,
            lit: false,
            gd: 1.0,
            std: BACKGROUND,
            modu: BACKGROUND,
            refr: BACKGROUND
        };
        size * size
    ];
    px.par_chunks_mut(ROWS * size)
        .enumerate()
        .for_each(|(c, chunk)| {
            for (i, o) in chunk.iter_mut().enumerate() {
                let k = c * ROWS * size + i;
                *o = pixel(inp, cam, k % size, k / size, size);
            }
        });
    // G_D colour range: 1 to the largest (or smallest) 1 + alpha over the materials.
    let (mut lo, mut hi) = (1.0f64, 1.0f64);
    for m in inp.materials {
        if let Some(g) = m.effects.diffuse_gain {
            lo = lo.min(1.0 + g.alpha);
            hi = hi.max(1.0 + g.alpha);
        }
    }
    if hi - lo <= 1e-12 {
        hi = lo + 1.0;
    }
    let mut img = Image::new(4 * size, 2 * size, BACKGROUND);
    let (mut lit, mut se_std, mut se_mod) = (0usize, 0.0, 0.0);
    let diff = |a: [u8; 3], b: [u8; 3]| -> f64 {
        (0..3)
            .map(|k| (a[k] as f64 - b[k] as f64).abs())
            .sum::<f64>()
            / (3.0 * 255.0)
    };
    for y in 0..size {
        // Colour scale of the G_D panel: top = hi, bottom = lo.
        let legend = false_colour(1.0 - y as f64 / (size.max(2) - 1) as f64);
        for x in 0..size / 8 {
            img.set(size / 2 - size / 16 + x, size + y, legend);
        }
        for x in 0..size {
            let p = &px[y * size + x];
            if !p.hit {
                continue;
            }
            img.set(x, y, false_colour((p.gd - lo) / (hi - lo)));
            img.set(size + x, y, p.std);
            img.set(2 * size + x, y, p.modu);
            img.set(3 * size + x, y, p.refr);
            img.set(size + x, size + y, false_colour(4.0 * diff(p.std, p.refr)));
            img.set(
                2 * size + x,
                size + y,
                false_colour(4.0 * diff(p.modu, p.refr)),
            );
            let signed = (0..3)
                .map(|k| p.modu[k] as f64 - p.std[k] as f64)
                .sum::<f64>()
                / (3.0 * 255.0);
            img.set(3 * size + x, size + y, false_colour(0.5 + 2.0 * signed));
            if p.lit {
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
        }
    }
    let rms = |se: f64| {
        if lit > 0 {
            (se / (3 * lit) as f64).sqrt()
        } else {
            0.0
        }
    };
    Figure {
        image: img,
        lit_pixels: lit,
        rms_standard: rms(se_std),
        rms_modulated: rms(se_mod),
    }
}
