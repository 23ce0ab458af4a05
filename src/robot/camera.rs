//! The eye-in-hand camera: pinhole intrinsics (OpenCV convention: x right, y down, z forward).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::settings::Problems;

/// Pinhole intrinsics of the colour stream (a platform's or a mission's `camera:`, a
/// `--camera` file, the report's `robot.camera`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Intrinsics {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Focal length x, px.
    pub fx: f64,
    /// Focal length y, px.
    pub fy: f64,
    /// Principal point x, px.
    pub cx: f64,
    /// Principal point y, px.
    pub cy: f64,
}

impl Intrinsics {
    /// Every value that cannot work: a zero size, a focal length that is not positive, a
    /// principal point that is not finite.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.positive("width", f64::from(self.width), "image width");
        p.positive("height", f64::from(self.height), "image height");
        p.positive("fx", self.fx, "fx");
        p.positive("fy", self.fy, "fy");
        p.finite("cx", self.cx, "cx");
        p.finite("cy", self.cy, "cy");
        p
    }
}

impl Default for Intrinsics {
    /// The D435i colour stream at 640 × 480.
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 615.0,
            fy: 615.0,
            cx: 320.0,
            cy: 240.0,
        }
    }
}

impl Intrinsics {
    /// Projects a point in the camera frame to pixels; `None` behind the camera.
    pub fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        (p.z > 1e-9).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// Whether a pixel position lies inside the image.
    pub fn contains(&self, u: f64, v: f64) -> bool {
        self.contains_within(u, v, 0.0)
    }

    /// Whether a pixel position lies inside the image, at least `margin` px from its border.
    pub fn contains_within(&self, u: f64, v: f64, margin: f64) -> bool {
        (margin..f64::from(self.width) - margin).contains(&u)
            && (margin..f64::from(self.height) - margin).contains(&v)
    }

    /// How far `(u, v)` lies outside the image shrunk by `margin` px, px (0 inside).
    pub fn outside_by(&self, u: f64, v: f64, margin: f64) -> f64 {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let du = (margin - u).max(u - (w - margin)).max(0.0);
        let dv = (margin - v).max(v - (h - margin)).max(0.0);
        du.max(dv)
    }

    /// The ray through a pixel, in the camera frame, with z = 1.
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        Vector3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0)
    }
}
