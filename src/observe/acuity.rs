//! The acuity model (beyond the paper; the reading's condition, README "Reading the chart"): a
//! Landolt C of gap `g` at the bottom's centre is readable from a camera pose when
//! - its gap spans at least `pixels` camera pixels in the worst direction on the bottom plane
//!   (the smallest singular value of the bottom-to-image Jacobian times `g`: the view's
//!   foreshortening counts), and
//! - its whole ring (outer radius 2.5 g) is seen through the aperture (`r_clear` inside the
//!   rim) and inside the image.
//!
//! The search's hard term and the verification use this model; it is evaluated on a fixed
//! ring of points, allocation-free.

use nalgebra::Vector3;

use super::target::{Target, orthonormal_pair};
use crate::robot::Intrinsics;

/// Points on the ring the model checks.
const RING: usize = 16;

/// The model for one target.
#[derive(Clone, Debug)]
pub struct AcuityModel {
    /// The gap, m, and the pixels it must span.
    pub gap: f64,
    /// Pixels across the gap required.
    pub pixels: f64,
    bottom: Vector3<f64>,
    plane: [Vector3<f64>; 2],
    ring: [Vector3<f64>; RING],
    opening: Vector3<f64>,
    axis: Vector3<f64>,
    length: f64,
    aperture: f64,
    k: Intrinsics,
}

/// The model's quantities at one camera pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Acuity {
    /// Camera pixels across the gap at the bottom's centre, in the worst direction.
    pub pixels: f64,
    /// Depth of the bottom's centre along the optical axis, m.
    pub depth: f64,
    /// How far the ring's worst point is from being seen, m: past the aperture where its
    /// ray crosses the opening plane, or outside the image (px × depth / f); 0 when the whole
    /// ring is seen.
    pub ring_outside_m: f64,
}

impl Acuity {
    /// The hard term's violation, m: the depth the camera would have to come closer by for
    /// the gap to span the pixels (`Z (1 − px / px_req)`; `Z − f g / px_req` seen square on),
    /// and how far the ring is from being seen.
    pub fn violation(&self, required: f64) -> (f64, f64) {
        let short = (1.0 - self.pixels / required).max(0.0);
        (self.depth * short, self.ring_outside_m)
    }

    /// Whether the C is readable by the model.
    pub fn readable(&self, required: f64) -> bool {
        self.pixels >= required && self.ring_outside_m <= 0.0
    }
}

impl AcuityModel {
    /// The model for a C of gap `gap` at the bottom of `target`, `pixels` across its gap
    /// required, seen `clearance` inside the rim by camera `k`.
    pub fn new(target: &Target, k: &Intrinsics, gap: f64, pixels: f64, clearance: f64) -> Self {
        let axis = target.axis.into_inner();
        let (u, v) = orthonormal_pair(&axis);
        let bottom = target.bottom();
        let ring = std::array::from_fn(|i| {
            let a = i as f64 / RING as f64 * std::f64::consts::TAU;
            bottom + (u * a.cos() + v * a.sin()) * 2.5 * gap
        });
        Self {
            gap,
            pixels,
            bottom,
            plane: [u, v],
            ring,
            opening: target.opening,
            axis,
            length: target.length,
            aperture: target.inner_radius - clearance,
            k: *k,
        }
    }

    /// The model at a camera at `position` with image right `right` and optical axis `axis`
    /// (unit, base frame).
    #[inline]
    pub fn at(&self, position: &Vector3<f64>, right: &Vector3<f64>, axis: &Vector3<f64>) -> Acuity {
        let down = axis.cross(right);
        let k = &self.k;
        let d = self.bottom - position;
        let (x, y, z) = (d.dot(right), d.dot(&down), d.dot(axis));
        if z <= 1e-6 {
            return Acuity {
                pixels: 0.0,
                depth: z.max(0.0),
                ring_outside_m: self.length,
            };
        }
        // d(u, v)/d(plane coordinates): the projection's Jacobian on the plane's basis.
        let column = |e: &Vector3<f64>| {
            let (ex, ey, ez) = (e.dot(right), e.dot(&down), e.dot(axis));
            [
                k.fx * (ex * z - x * ez) / (z * z),
                k.fy * (ey * z - y * ez) / (z * z),
            ]
        };
        let [a, c] = column(&self.plane[0]);
        let [b, e] = column(&self.plane[1]);
        let frobenius = a * a + b * b + c * c + e * e;
        let det = a * e - b * c;
        let smallest =
            (frobenius - (frobenius * frobenius - 4.0 * det * det).max(0.0).sqrt()) / 2.0;
        let along_camera = (position - self.opening).dot(&self.axis);
        let mut outside = 0.0f64;
        for q in &self.ring {
            if along_camera >= 0.0 {
                outside = self.length;
                break;
            }
            let t = -along_camera / (self.length - along_camera);
            let crossing = position + (q - position) * t - self.opening;
            let radial = (crossing - self.axis * crossing.dot(&self.axis)).norm();
            outside = outside.max(radial - self.aperture);
            let dq = q - position;
            let zq = dq.dot(axis);
            if zq <= 1e-6 {
                outside = outside.max(self.length);
                continue;
            }
            let u = k.fx * dq.dot(right) / zq + k.cx;
            let v = k.fy * dq.dot(&down) / zq + k.cy;
            outside = outside.max(k.outside_by(u, v, 0.0) * zq / k.fx);
        }
        Acuity {
            pixels: smallest.max(0.0).sqrt() * self.gap,
            depth: z,
            ring_outside_m: outside.max(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    fn target() -> Target {
        Target {
            opening: Vector3::new(0.0, 0.0, 0.2),
            axis: Unit::new_normalize(Vector3::z()),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        }
    }

    #[test]
    fn square_on_the_gap_spans_f_g_over_z_and_obliquity_shrinks_it_by_the_cosine() {
        let k = Intrinsics::default();
        let model = AcuityModel::new(&target(), &k, 0.002, 4.0, 0.002);
        let ahead = model.at(&Vector3::zeros(), &Vector3::x(), &Vector3::z());
        assert!(
            (ahead.pixels - 615.0 * 0.002 / 0.255).abs() < 1e-9,
            "{ahead:?}"
        );
        assert_eq!(ahead.ring_outside_m, 0.0);
        assert!(ahead.readable(4.0) && !ahead.readable(5.0));
        let (short, _) = ahead.violation(5.0);
        assert!(
            (short - (0.255 - 615.0 * 0.002 / 5.0)).abs() < 1e-9,
            "Z − f g / px seen square on"
        );
        // Turned 20° about x, the camera still looks at the bottom's centre: the bottom plane
        // is seen at 20°, and the worst direction shrinks by about cos 20°.
        let tilt = 20f64.to_radians();
        let p = Vector3::new(0.0, 0.255 * tilt.sin(), 0.255 - 0.255 * tilt.cos());
        let axis = (model.bottom - p).normalize();
        let oblique = model.at(&p, &Vector3::x(), &axis);
        let ratio = oblique.pixels / ahead.pixels;
        assert!((ratio - tilt.cos()).abs() < 0.02, "{ratio}");
    }

    #[test]
    fn a_ring_behind_the_rim_or_outside_the_image_is_not_seen() {
        let k = Intrinsics::default();
        // A 6 mm gap's ring (outer radius 15 mm) from 40 mm off the centreline and 50 mm in
        // front of the opening, looking straight ahead: the rim hides its far side.
        let model = AcuityModel::new(&target(), &k, 0.006, 2.0, 0.002);
        let off = model.at(&Vector3::new(0.04, 0.0, 0.15), &Vector3::x(), &Vector3::z());
        assert!(off.ring_outside_m > 0.0, "{off:?}");
        let centred = model.at(&Vector3::zeros(), &Vector3::x(), &Vector3::z());
        assert_eq!(centred.ring_outside_m, 0.0);
        // Looking away: the ring is outside the image.
        let away = Vector3::new(0.6, 0.0, 0.8);
        let aside = model.at(
            &Vector3::zeros(),
            &Vector3::y().cross(&away).normalize(),
            &away,
        );
        assert!(aside.ring_outside_m > 0.0);
    }
}
