//! The task representation `M = {p_o, a, L, r_in}` and its frames (eq:target_transform,
//! eq:camera_fk, the camera-side consistency check).

use nalgebra::{Point3, Unit, Vector3};

use crate::robot::{Chain, Iso, fk_tip};

/// A cylindrical cavity in the robot base frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// p_o: centre of the opening.
    pub opening: Vector3<f64>,
    /// a: unit axis from the opening into the cavity.
    pub axis: Unit<Vector3<f64>>,
    /// L: depth from the opening to the bottom.
    pub length: f64,
    /// r_in: inner radius (the aperture).
    pub inner_radius: f64,
    /// Outer radius of the wall.
    pub outer_radius: f64,
}

impl Target {
    /// p_b = p_o + L a: the centre of the bottom.
    pub fn bottom(&self) -> Vector3<f64> {
        self.opening + self.axis.into_inner() * self.length
    }

    /// The camera-side consistency check: reverses `a` when the camera centre is on the cavity
    /// side of the opening plane, so that the camera lies outside the opening.
    #[must_use]
    pub fn facing(mut self, camera_position: &Vector3<f64>) -> Self {
        if (camera_position - self.opening).dot(&self.axis) > 0.0 {
            self.axis = -self.axis;
        }
        self
    }

    /// A frame on the target: origin at the opening, z along the axis (x, y arbitrary but fixed).
    pub fn frame(&self) -> Iso {
        let z = self.axis.into_inner();
        let (x, y) = orthonormal_pair(&z);
        let rotation =
            nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
        Iso::from_parts(self.opening.into(), rotation)
    }
}

/// Two unit vectors completing `z` (unit) to a right-handed orthonormal basis, chosen
/// deterministically (Frisvad / Duff et al. 2017).
pub fn orthonormal_pair(z: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = 1.0_f64.copysign(z.z);
    let a = -1.0 / (sign + z.z);
    let b = z.x * z.y * a;
    let x = Vector3::new(1.0 + sign * z.x * z.x * a, sign * b, -sign * z.x);
    let y = Vector3::new(b, sign + z.y * z.y * a, -z.y);
    (x, y)
}

/// Implements eq:target_transform: `p^B = R p^C + t`, `a^B = R a^C` for a camera pose `base_from_camera`.
pub fn target_transform(
    base_from_camera: &Iso,
    opening_camera: &Vector3<f64>,
    axis_camera: &Unit<Vector3<f64>>,
) -> (Vector3<f64>, Unit<Vector3<f64>>) {
    let opening = base_from_camera.transform_point(&Point3::from(*opening_camera));
    let axis = Unit::new_unchecked(base_from_camera.rotation * axis_camera.into_inner());
    (opening.coords, axis)
}

/// Implements eq:camera_fk: `ᴮT_C(q) = ᴮT_E(q) ᴱT_C`.
pub fn camera_fk(chain: &Chain, q: &[f64], tip_from_camera: &Iso) -> Iso {
    fk_tip(chain, q) * tip_from_camera
}

/// The optical axis `z_c = R_c [0, 0, 1]ᵀ` of a camera pose.
#[inline]
pub fn optical_axis(camera: &Iso) -> Vector3<f64> {
    camera.rotation.matrix().column(2).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3};

    #[test]
    fn target_transform_maps_camera_measurements_into_the_base() {
        // Camera 0.3 m up, looking along base +x (optical z = base x, image x = base −y).
        let rotation = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
            -Vector3::y(),
            -Vector3::z(),
            Vector3::x(),
        ]));
        let base_from_camera = Iso::from_parts(Translation3::new(0.1, 0.0, 0.3), rotation);
        let (p, a) = target_transform(
            &base_from_camera,
            &Vector3::new(0.0, 0.0, 0.4),
            &Unit::new_normalize(Vector3::z()),
        );
        assert!((p - Vector3::new(0.5, 0.0, 0.3)).norm() < 1e-12);
        assert!((a.into_inner() - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn camera_fk_composes_the_tip_pose_with_the_mount() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/robots/piper/piper.urdf"
        ))
        .unwrap_or_default();
        let chain = crate::robot::chain_from_str(&text, "base_link", "link6").expect("piper");
        let mount = Iso::translation(0.0, 0.0, 0.1);
        let q = [0.1, 1.0, -0.8, 0.2, 0.3, -0.4];
        let camera = camera_fk(&chain, &q, &mount);
        let tip = fk_tip(&chain, &q);
        // 10 cm along the flange's approach axis.
        let expected = tip.translation.vector + tip.rotation * Vector3::new(0.0, 0.0, 0.1);
        assert!((camera.translation.vector - expected).norm() < 1e-12);
        assert!((optical_axis(&camera) - tip.rotation * Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn camera_side_consistency_check_reverses_an_axis_pointing_at_the_camera() {
        let t = Target {
            opening: Vector3::new(0.5, 0.0, 0.2),
            axis: Unit::new_normalize(Vector3::new(-1.0, 0.0, 0.0)),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        };
        let camera = Vector3::new(0.2, 0.0, 0.2);
        let fixed = t.clone().facing(&camera);
        assert!((fixed.axis.into_inner() - Vector3::x()).norm() < 1e-12);
        assert!((fixed.bottom() - Vector3::new(0.555, 0.0, 0.2)).norm() < 1e-12);
        // Already consistent: unchanged.
        assert_eq!(fixed.clone().facing(&camera), fixed);
    }

    #[test]
    fn orthonormal_pair_completes_a_right_handed_basis() {
        for z in [
            Vector3::z(),
            -Vector3::z(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (x, y) = orthonormal_pair(&z);
            assert!(x.dot(&y).abs() < 1e-12 && x.dot(&z).abs() < 1e-12 && y.dot(&z).abs() < 1e-12);
            assert!((x.cross(&y) - z).norm() < 1e-12);
        }
    }
}
