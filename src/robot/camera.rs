//! The eye-in-hand camera: pinhole intrinsics (OpenCV convention: x right, y down, z forward).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::settings::{ProblemKind, Problems};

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
    /// How the camera turns linear intensity into grey levels; perception decodes with it
    /// before it locates edges, and the simulated camera encodes with it.
    #[serde(default)]
    pub response: Response,
    /// How the simulated camera forms an image (a real camera ignores it).
    #[serde(default)]
    pub sensor: Sensor,
}

/// A camera's response curve: grey level `v` (0–255) of linear intensity `l` (0–1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Response {
    /// The sRGB curve (IEC 61966-2-1), what colour cameras such as the D435i deliver.
    #[default]
    Srgb,
    /// Grey levels proportional to intensity (a raw or linearized stream).
    Linear,
    /// A power law `v = 255 l^(1/γ)`, given as `{ gamma: 2.2 }`.
    Gamma(f64),
}

impl Response {
    /// Linear intensity (0–1) of a grey level (0–1).
    pub fn decode(self, v: f64) -> f64 {
        let v = v.clamp(0.0, 1.0);
        match self {
            Self::Srgb if v <= 0.04045 => v / 12.92,
            Self::Srgb => ((v + 0.055) / 1.055).powf(2.4),
            Self::Linear => v,
            Self::Gamma(g) => v.powf(g),
        }
    }

    /// Grey level (0–1) of a linear intensity (0–1): the inverse of [`Response::decode`].
    pub fn encode(self, l: f64) -> f64 {
        let l = l.clamp(0.0, 1.0);
        match self {
            Self::Srgb if l <= 0.0031308 => l * 12.92,
            Self::Srgb => 1.055 * l.powf(1.0 / 2.4) - 0.055,
            Self::Linear => l,
            Self::Gamma(g) => l.powf(1.0 / g),
        }
    }

    /// The decoding table of 8-bit grey levels: linear intensity on the same 0–255 scale.
    pub fn decode_table(self) -> [f32; 256] {
        std::array::from_fn(|v| (255.0 * self.decode(v as f64 / 255.0)) as f32)
    }
}

/// The image formation of the simulated camera: what turns its ray-traced radiance into what a
/// real sensor would deliver.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Sensor {
    /// Rays per pixel along each side (n × n rays integrate a pixel; at least 2).
    pub supersampling: u32,
    /// σ of the optics' Gaussian blur, px (0: none), applied to linear intensity.
    pub blur_px: f64,
    /// σ of the sensor noise in grey levels, added after the response curve.
    pub noise: f64,
}

impl Default for Sensor {
    /// A D435i-like colour stream: 3 × 3 rays per pixel, blur σ 0.6 px, noise σ 3 grey levels.
    fn default() -> Self {
        Self {
            supersampling: 3,
            blur_px: 0.6,
            noise: 3.0,
        }
    }
}

/// The largest response exponent accepted.
const MAX_GAMMA: f64 = 5.0;
/// The largest supersampling accepted (rays per pixel side).
pub const MAX_SUPERSAMPLING: u32 = 8;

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
        if let Response::Gamma(g) = self.response
            && !(g.is_finite() && (1.0 / MAX_GAMMA..=MAX_GAMMA).contains(&g))
        {
            p.push(
                ProblemKind::OutOfRange,
                "response/gamma",
                format!("the response exponent {g} is not a camera's"),
                format!("a number in [{}, {MAX_GAMMA}], e.g. 2.2", 1.0 / MAX_GAMMA),
            );
        }
        if !(2..=MAX_SUPERSAMPLING).contains(&self.sensor.supersampling) {
            p.push(
                ProblemKind::OutOfRange,
                "sensor/supersampling",
                format!(
                    "{} rays per pixel side cannot anti-alias an edge",
                    self.sensor.supersampling
                ),
                format!("an integer in [2, {MAX_SUPERSAMPLING}]"),
            );
        }
        p.non_negative("sensor/blur_px", self.sensor.blur_px, "the optical blur");
        p.non_negative("sensor/noise", self.sensor.noise, "the sensor noise");
        p
    }

    /// Whether two cameras deliver the same images to perception: the same pinhole and the
    /// same response (the simulated camera's sensor model aside).
    pub fn same_stream(&self, other: &Self) -> bool {
        Self {
            sensor: Sensor::default(),
            ..*self
        } == Self {
            sensor: Sensor::default(),
            ..*other
        }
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
            response: Response::Srgb,
            sensor: Sensor::default(),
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
