//! How much of the cavity bottom the camera sees through the aperture.
//!
//! Sampled, as the paper writes it (eq:ray_intersection, eq:aperture_test), and in closed form:
//! for a straight cylinder the visible part of the bottom is the bottom disk intersected with
//! the central projection, from the camera centre, of the aperture disk of radius
//! `r_in − r_clear`; both are disks in the bottom plane, so `V` is a circle–circle
//! intersection area over `π r_in²`.

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::target::{Target, orthonormal_pair};

/// The golden angle, for the sunflower pattern.
const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// The `k`-th of `n` deterministic, area-uniform sample points on the unit disk
/// (Vogel's sunflower pattern), as `(x, y)`.
pub fn disk_sample(k: u32, n: u32) -> (f64, f64) {
    let r = ((f64::from(k) + 0.5) / f64::from(n)).sqrt();
    let theta = f64::from(k) * GOLDEN_ANGLE;
    (r * theta.cos(), r * theta.sin())
}

/// The `k`-th bottom sample point `p_k` of the target, in the base frame.
pub fn bottom_sample(target: &Target, k: u32, n: u32) -> Vector3<f64> {
    let (u, v) = orthonormal_pair(&target.axis);
    let (x, y) = disk_sample(k, n);
    target.bottom() + (u * x + v * y) * target.inner_radius
}

/// Implements eq:ray_intersection and eq:aperture_test for one bottom point: the ray from the
/// camera centre to `p` meets the opening plane at `x = p_c + λ (p − p_c)`, and `p` is visible
/// when `0 < λ < 1` and `‖(I − aaᵀ)(x − p_o)‖ ≤ r_in − r_clear`.
#[inline]
pub fn aperture_test(
    camera: &Vector3<f64>,
    point: &Vector3<f64>,
    target: &Target,
    clearance: f64,
) -> bool {
    let a = target.axis.into_inner();
    let denominator = a.dot(&(point - camera));
    if denominator.abs() <= f64::EPSILON {
        return false;
    }
    let lambda = a.dot(&(target.opening - camera)) / denominator;
    if !(lambda > 0.0 && lambda < 1.0) {
        return false;
    }
    let x = camera + (point - camera) * lambda;
    let radial = (x - target.opening) - a * a.dot(&(x - target.opening));
    radial.norm() <= target.inner_radius - clearance
}

/// The bottom-visible ratio `V = N_visible / N_total` over `n` sunflower samples.
pub fn visibility_sampled(camera: &Vector3<f64>, target: &Target, clearance: f64, n: u32) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let visible = (0..n)
        .filter(|&k| aperture_test(camera, &bottom_sample(target, k, n), target, clearance))
        .count();
    visible as f64 / f64::from(n)
}

/// Area of the intersection of two disks with radii `r1`, `r2` whose centres are `d` apart.
pub fn disk_intersection_area(r1: f64, r2: f64, d: f64) -> f64 {
    if r1 <= 0.0 || r2 <= 0.0 {
        return 0.0;
    }
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return PI * r * r;
    }
    let alpha = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
        .clamp(-1.0, 1.0)
        .acos();
    let beta = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
        .clamp(-1.0, 1.0)
        .acos();
    r1 * r1 * (alpha - alpha.sin() * alpha.cos()) + r2 * r2 * (beta - beta.sin() * beta.cos())
}

/// The closed-form bottom-visible ratio: the aperture disk projected from the camera centre
/// onto the bottom plane is a disk of radius `s (r_in − r_clear)` centred at
/// `p_c + s (p_o − p_c)` with `s = (d + L)/d`, `d` the camera's distance to the opening plane;
/// `V` is its intersection with the bottom disk over `π r_in²`. Zero when the camera is not in
/// front of the opening.
pub fn visibility_closed_form(camera: &Vector3<f64>, target: &Target, clearance: f64) -> f64 {
    let a = target.axis.into_inner();
    let d = a.dot(&(target.opening - camera));
    let aperture = target.inner_radius - clearance;
    if d <= 0.0 || aperture <= 0.0 {
        return 0.0;
    }
    let s = (d + target.length) / d;
    let centre = camera + (target.opening - camera) * s;
    let offset = centre - target.bottom();
    let lateral = (offset - a * a.dot(&offset)).norm();
    let r = target.inner_radius;
    disk_intersection_area(s * aperture, r, lateral) / (PI * r * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;
    use proptest::prelude::*;

    fn target() -> Target {
        Target {
            opening: Vector3::new(0.4, 0.0, 0.1),
            axis: Unit::new_normalize(Vector3::new(1.0, 0.0, 0.0)),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        }
    }

    #[test]
    fn aperture_test_accepts_on_axis_rays_and_rejects_rays_outside_rim() {
        let t = target();
        let camera = Vector3::new(0.2, 0.0, 0.1);
        assert!(aperture_test(&camera, &t.bottom(), &t, 0.002));
        // A bottom point near the rim, seen from far off-axis, is hidden by the wall.
        let off = Vector3::new(0.3, 0.15, 0.1);
        let edge = t.bottom() + Vector3::new(0.0, -0.024, 0.0);
        assert!(!aperture_test(&off, &edge, &t, 0.002));
    }

    #[test]
    fn aperture_test_rejects_cameras_behind_the_opening() {
        let t = target();
        let inside = Vector3::new(0.42, 0.0, 0.1);
        assert!(!aperture_test(&inside, &t.bottom(), &t, 0.0));
        let behind = Vector3::new(0.6, 0.0, 0.1);
        assert!(!aperture_test(&behind, &t.bottom(), &t, 0.0));
    }

    #[test]
    fn ray_intersection_lambda_is_opening_over_bottom_depth() {
        // On the axis, λ = d / (d + L): 0.2 / 0.255 < 1, so the centre is visible.
        let t = target();
        let camera = Vector3::new(0.2, 0.0, 0.1);
        let full = visibility_sampled(&camera, &t, 0.0, 512);
        assert!((full - 1.0).abs() < 1e-12);
    }

    #[test]
    fn closed_form_is_full_on_axis_and_zero_behind() {
        let t = target();
        let on_axis = visibility_closed_form(&Vector3::new(0.2, 0.0, 0.1), &t, 0.002);
        // On the axis the projected aperture (radius s·23 mm) covers the 25 mm bottom disk.
        let s: f64 = (0.2 + 0.055) / 0.2;
        assert!(s * 0.023 >= 0.025);
        assert!((on_axis - 1.0).abs() < 1e-12);
        assert_eq!(
            visibility_closed_form(&Vector3::new(0.5, 0.0, 0.1), &t, 0.002),
            0.0
        );
    }

    #[test]
    fn disk_intersection_area_limits() {
        assert!((disk_intersection_area(1.0, 1.0, 0.0) - PI).abs() < 1e-12);
        assert_eq!(disk_intersection_area(1.0, 1.0, 2.0), 0.0);
        // Two unit disks at distance 1: 2π/3 − √3/2.
        let lens = 2.0 * PI / 3.0 - 3f64.sqrt() / 2.0;
        assert!((disk_intersection_area(1.0, 1.0, 1.0) - lens).abs() < 1e-12);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]
        #[test]
        fn sampled_and_closed_form_visibility_agree(
            standoff in 0.06f64..0.45,
            lateral in 0.0f64..0.06,
            azimuth in 0.0f64..std::f64::consts::TAU,
            clearance in 0.0f64..0.005,
        ) {
            let t = target();
            let (u, v) = orthonormal_pair(&t.axis);
            let camera = t.opening - t.axis.into_inner() * standoff
                + (u * azimuth.cos() + v * azimuth.sin()) * lateral;
            let n = 4096;
            let sampled = visibility_sampled(&camera, &t, clearance, n);
            let closed = visibility_closed_form(&camera, &t, clearance);
            // A sunflower pattern of n points integrates a disk-shaped region to O(1/√n).
            prop_assert!((sampled - closed).abs() < 0.03, "sampled {sampled} closed {closed}");
        }
    }
}
