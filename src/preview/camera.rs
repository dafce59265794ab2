//! The preview's auto-framed perspective camera.

use crate::mesh::{cross, normalized, sub};

/// A pinhole camera looking at the mesh's bounding sphere from azimuth/elevation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position (world units).
    pub eye: [f64; 3],
    /// Unit forward, right and up vectors.
    pub forward: [f64; 3],
    /// See `forward`.
    pub right: [f64; 3],
    /// See `forward`.
    pub up: [f64; 3],
    /// `tan(fov / 2)`.
    pub tan_half: f64,
}

/// Vertical field of view, degrees.
pub const FOV_DEGREES: f64 = 30.0;

impl Camera {
    /// Frames `positions`: looks at the bounding-box centre from the direction given by
    /// `azimuth` (about +Y, 0 = from +Z) and `elevation` (degrees above the XZ plane; glTF is
    /// Y-up), at the distance where the bounding sphere (about the box centre) fills 95 % of
    /// the view. A mesh of one point or none gets a unit sphere.
    pub fn frame(positions: &[[f64; 3]], azimuth: f64, elevation: f64) -> Camera {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let centre: [f64; 3] = if positions.is_empty() {
            [0.0; 3]
        } else {
            std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]))
        };
        let r = positions
            .iter()
            .map(|p| crate::mesh::norm(sub(*p, centre)))
            .fold(0.0f64, f64::max);
        let r = if r > 0.0 && r.is_finite() { r } else { 1.0 };
        let (az, el) = (
            azimuth.to_radians(),
            elevation.clamp(-89.0, 89.0).to_radians(),
        );
        let towards_eye = [el.cos() * az.sin(), el.sin(), el.cos() * az.cos()];
        let tan_half = (FOV_DEGREES.to_radians() * 0.5).tan();
        let dist = r / (0.95 * (FOV_DEGREES.to_radians() * 0.5).sin());
        let eye = std::array::from_fn(|k| centre[k] + dist * towards_eye[k]);
        let forward = towards_eye.map(|x| -x);
        let right = normalized(cross(forward, [0.0, 1.0, 0.0])).unwrap_or([1.0, 0.0, 0.0]);
        let up = cross(right, forward);
        Camera {
            eye,
            forward,
            right,
            up,
            tan_half,
        }
    }

    /// Unit direction of the ray through the centre of pixel `(x, y)` of a `size` x `size`
    /// image (y down).
    pub fn ray(&self, x: usize, y: usize, size: usize) -> [f64; 3] {
        let s = size as f64;
        let u = ((x as f64 + 0.5) / s * 2.0 - 1.0) * self.tan_half;
        let v = (1.0 - (y as f64 + 0.5) / s * 2.0) * self.tan_half;
        let d: [f64; 3] =
            std::array::from_fn(|k| self.forward[k] + u * self.right[k] + v * self.up[k]);
        normalized(d).unwrap_or(self.forward)
    }

    /// A light direction given in view space (right, up, towards the camera) in world space.
    pub fn view_to_world(&self, l: [f64; 3]) -> [f64; 3] {
        let d: [f64; 3] = std::array::from_fn(|k| {
            l[0] * self.right[k] + l[1] * self.up[k] - l[2] * self.forward[k]
        });
        normalized(d).unwrap_or(self.forward.map(|x| -x))
    }
}
