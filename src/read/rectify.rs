//! The bottom, rectified: a metric top-down image of the bottom disk in the chart frame, from
//! the plane-to-image homography `H = K [R r, R u, R p_b + t]` of the camera pose and the
//! cavity (`r`, `u`: the chart frame's right and up; `p_b`: the bottom's centre), with the
//! points a ray reaches through the aperture and inside the image marked visible.

use image::{GrayImage, Luma};
use nalgebra::{Matrix2, Matrix3, Point3, Vector3};
use rayon::prelude::*;

use crate::observe::Target;
use crate::robot::{Intrinsics, Iso};

/// The bottom seen from a camera: where each chart point images, and whether a ray reaches it.
pub struct BottomView {
    /// Chart `(x, y, 1)` to homogeneous pixels.
    homography: Matrix3<f64>,
    /// The camera centre, the opening centre and the axis, base frame.
    camera: Vector3<f64>,
    opening: Vector3<f64>,
    axis: Vector3<f64>,
    /// The chart frame's origin (the bottom's centre), right and up, base frame.
    bottom: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    inner_radius: f64,
    length: f64,
    k: Intrinsics,
}

impl BottomView {
    /// The bottom of `target` from a camera at `base_from_camera`, the chart frame's axes
    /// `(right, up)` in the base frame.
    pub fn new(
        target: &Target,
        (right, up): (Vector3<f64>, Vector3<f64>),
        base_from_camera: &Iso,
        k: &Intrinsics,
    ) -> Self {
        let camera_from_base = base_from_camera.inverse();
        let rot = camera_from_base.rotation;
        let bottom = target.bottom();
        let origin = camera_from_base
            .transform_point(&Point3::from(bottom))
            .coords;
        let intrinsic = Matrix3::new(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
        Self {
            homography: intrinsic * Matrix3::from_columns(&[rot * right, rot * up, origin]),
            camera: base_from_camera.translation.vector,
            opening: target.opening,
            axis: target.axis.into_inner(),
            bottom,
            right,
            up,
            inner_radius: target.inner_radius,
            length: target.length,
            k: *k,
        }
    }

    /// The pixel chart point `(x, y)` (m) images to; `None` behind the camera.
    pub fn pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let p = self.homography * Vector3::new(x, y, 1.0);
        (p.z > 1e-9).then(|| (p.x / p.z, p.y / p.z))
    }

    /// d(u, v)/d(x, y) at chart point `(x, y)`, px/m.
    pub fn jacobian(&self, x: f64, y: f64) -> Matrix2<f64> {
        let h = &self.homography;
        let p = h * Vector3::new(x, y, 1.0);
        let w2 = p.z * p.z;
        Matrix2::new(
            (h[(0, 0)] * p.z - p.x * h[(2, 0)]) / w2,
            (h[(0, 1)] * p.z - p.x * h[(2, 1)]) / w2,
            (h[(1, 0)] * p.z - p.y * h[(2, 0)]) / w2,
            (h[(1, 1)] * p.z - p.y * h[(2, 1)]) / w2,
        )
    }

    /// The fewest pixels a length `l` (m) on the bottom spans at chart point `(x, y)`, over
    /// its directions in the bottom plane (the view's foreshortening there).
    pub fn pixels_across(&self, x: f64, y: f64, l: f64) -> f64 {
        let j = self.jacobian(x, y);
        let s = (j.transpose() * j).symmetric_eigenvalues();
        s.min().max(0.0).sqrt() * l
    }

    /// Whether a ray from the camera reaches chart point `(x, y)` through the aperture
    /// (`clearance` m inside the rim) and images inside the image.
    pub fn visible(&self, x: f64, y: f64, clearance: f64) -> bool {
        let point = self.point_base(x, y);
        let along_camera = (self.camera - self.opening).dot(&self.axis);
        if along_camera >= 0.0 {
            return false;
        }
        let t = -along_camera / (self.length - along_camera);
        let q = self.camera + (point - self.camera) * t - self.opening;
        let radial = q - self.axis * q.dot(&self.axis);
        radial.norm() <= self.inner_radius - clearance
            && self.pixel(x, y).is_some_and(|(u, v)| {
                self.k.contains_within(u, v, 0.5)
                    && u <= f64::from(self.k.width) - 1.5
                    && v <= f64::from(self.k.height) - 1.5
            })
    }

    /// Chart point `(x, y)` (m) in the base frame.
    pub fn point_base(&self, x: f64, y: f64) -> Vector3<f64> {
        self.bottom + self.right * x + self.up * y
    }

    /// The chart frame's direction at angle `angle` (rad from right) in the camera frame.
    pub fn direction_camera(&self, angle: f64, base_from_camera: &Iso) -> Vector3<f64> {
        let v = self.right * angle.cos() + self.up * angle.sin();
        base_from_camera.inverse().rotation * v
    }
}

/// A rectified bottom: linear intensity per rectified pixel, `None` where no ray reaches.
pub struct Rectified {
    /// Side, px.
    pub size: usize,
    /// Metres per rectified pixel.
    pub metres_per_px: f64,
    /// Row-major intensities (row 0 at the top: the chart's up).
    pub intensity: Vec<Option<f32>>,
}

impl Rectified {
    /// Samples `linear` (row-major linear intensities of the camera image) over the bottom disk
    /// of radius `radius` (m) at `metres_per_px`.
    pub fn new(view: &BottomView, linear: &[f32], radius: f64, metres_per_px: f64) -> Self {
        let size = (2.0 * radius / metres_per_px).ceil() as usize;
        let (w, h) = (view.k.width as usize, view.k.height as usize);
        let sample = |u: f64, v: f64| {
            let (x0, y0) = (u.floor() as usize, v.floor() as usize);
            let (fx, fy) = ((u - x0 as f64) as f32, (v - y0 as f64) as f32);
            let at = |x: usize, y: usize| linear[y.min(h - 1) * w + x.min(w - 1)];
            let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1, y0) * fx;
            let bottom = at(x0, y0 + 1) * (1.0 - fx) + at(x0 + 1, y0 + 1) * fx;
            top * (1.0 - fy) + bottom * fy
        };
        let mut intensity = vec![None; size * size];
        intensity
            .par_chunks_mut(size)
            .enumerate()
            .for_each(|(row, out)| {
                for (col, out) in out.iter_mut().enumerate() {
                    let (x, y) = Self::chart_point_of(col, row, size, metres_per_px);
                    if x.hypot(y) <= radius && view.visible(x, y, 0.0) {
                        *out = view.pixel(x, y).map(|(u, v)| sample(u, v));
                    }
                }
            });
        Self {
            size,
            metres_per_px,
            intensity,
        }
    }

    /// The chart point (m) at the centre of rectified pixel `(col, row)`.
    fn chart_point_of(col: usize, row: usize, size: usize, s: f64) -> (f64, f64) {
        let half = size as f64 / 2.0;
        ((col as f64 + 0.5 - half) * s, (half - row as f64 - 0.5) * s)
    }

    /// The chart point (m) at the centre of rectified pixel `(col, row)`.
    pub fn chart_point(&self, col: f64, row: f64) -> (f64, f64) {
        let half = self.size as f64 / 2.0;
        (
            (col + 0.5 - half) * self.metres_per_px,
            (half - row - 0.5) * self.metres_per_px,
        )
    }

    /// The rectified position `(col, row)` of chart point `(x, y)` (m).
    pub fn position(&self, x: f64, y: f64) -> (f64, f64) {
        let half = self.size as f64 / 2.0;
        (
            x / self.metres_per_px + half - 0.5,
            half - y / self.metres_per_px - 0.5,
        )
    }

    /// The intensity at rectified position `(col, row)`, bilinear; `None` where any of the four
    /// neighbours is not visible.
    pub fn at(&self, col: f64, row: f64) -> Option<f32> {
        if col < 0.0 || row < 0.0 {
            return None;
        }
        let (c0, r0) = (col.floor() as usize, row.floor() as usize);
        if c0 + 1 >= self.size || r0 + 1 >= self.size {
            return None;
        }
        let (fc, fr) = ((col - c0 as f64) as f32, (row - r0 as f64) as f32);
        let v = |c: usize, r: usize| self.intensity[r * self.size + c];
        let top = v(c0, r0)? * (1.0 - fc) + v(c0 + 1, r0)? * fc;
        let bottom = v(c0, r0 + 1)? * (1.0 - fc) + v(c0 + 1, r0 + 1)? * fc;
        Some(top * (1.0 - fr) + bottom * fr)
    }

    /// The rectified bottom as an 8-bit image (`curve` encodes linear intensity to grey
    /// levels; not visible: black).
    pub fn image(&self, curve: impl Fn(f64) -> f64) -> GrayImage {
        GrayImage::from_fn(self.size as u32, self.size as u32, |c, r| {
            let v = self.intensity[r as usize * self.size + c as usize];
            Luma([v.map_or(0, |l| curve(f64::from(l)).round().clamp(0.0, 255.0) as u8)])
        })
    }
}
