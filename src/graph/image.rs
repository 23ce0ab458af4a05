//! The optional hard term of `visibility_model: in_image` (beyond the paper): the whole bottom
//! circle projects inside the image by the margin. A disk's image is convex, so its boundary
//! inside the image puts every bottom point there, and V inside the image equals the aperture
//! V. Evaluated on a fixed ring of points: allocation-free.

use nalgebra::Vector3;

use super::terms::View;
use crate::observe::Target;
use crate::robot::Intrinsics;

/// Points on the bottom circle the term projects.
const RING: usize = 16;

/// How far outside a point behind the camera counts, px.
const BEHIND_PX: f64 = 1e4;

/// The bottom circle and the image it must stay in.
#[derive(Clone, Debug)]
pub struct ImageTerm {
    ring: [Vector3<f64>; RING],
    k: Intrinsics,
    margin: f64,
}

impl ImageTerm {
    /// The term for `target`'s bottom in an image of `k`, `margin` px inside its border.
    pub fn new(target: &Target, k: &Intrinsics, margin: f64) -> Self {
        let (u, v) = crate::observe::orthonormal_pair(&target.axis.into_inner());
        let centre = target.bottom();
        let ring = std::array::from_fn(|i| {
            let a = i as f64 / RING as f64 * std::f64::consts::TAU;
            centre + (u * a.cos() + v * a.sin()) * target.inner_radius
        });
        Self {
            ring,
            k: *k,
            margin,
        }
    }

    /// How far the bottom circle reaches outside the image (shrunk by the margin) from `view`,
    /// in radians of view angle (px / f_x); 0 when it is inside.
    #[inline]
    pub fn outside(&self, view: &View) -> f64 {
        let down = view.axis.cross(&view.right);
        let k = &self.k;
        let mut worst = 0.0f64;
        for p in &self.ring {
            let d = p - view.position;
            let z = d.dot(&view.axis);
            let px = if z <= 1e-6 {
                BEHIND_PX
            } else {
                let u = k.fx * d.dot(&view.right) / z + k.cx;
                let v = k.fy * d.dot(&down) / z + k.cy;
                k.outside_by(u, v, self.margin)
            };
            worst = worst.max(px);
        }
        worst / k.fx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    #[test]
    fn the_bottom_straight_ahead_is_inside_and_off_to_the_side_is_not() {
        let target = Target {
            opening: Vector3::new(0.0, 0.0, 0.2),
            axis: Unit::new_normalize(Vector3::z()),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        };
        let k = Intrinsics::default();
        let term = ImageTerm::new(&target, &k, 10.0);
        let ahead = View {
            position: Vector3::zeros(),
            axis: Vector3::z(),
            right: Vector3::x(),
        };
        assert_eq!(term.outside(&ahead), 0.0);
        // Looking 45° away: the bottom leaves the image.
        let away = View {
            axis: Vector3::new(1.0, 0.0, 1.0).normalize(),
            right: Vector3::new(1.0, 0.0, -1.0).normalize(),
            ..ahead
        };
        assert!(term.outside(&away) > 0.1, "{}", term.outside(&away));
        // Behind the camera: far outside.
        let behind = View {
            axis: -Vector3::z(),
            right: -Vector3::x(),
            ..ahead
        };
        assert!(term.outside(&behind) > 1.0);
    }
}
