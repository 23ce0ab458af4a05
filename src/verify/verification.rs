//! The verification of one joint state against one target (§III-F).

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::observe::{
    AcuityModel, Constraints, Target, aperture_test, bottom_sample, gaze_error,
    observation_geometry, visibility_closed_form, visibility_sampled,
};
use crate::robot::{Chain, Intrinsics, Iso, JointStateError, fk_tip_checked};

/// The verification of one achieved state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Verification {
    /// e_axis at the measured state, rad.
    pub axis_error_rad: f64,
    /// e_lat, m.
    pub lateral_error_m: f64,
    /// d_axial, m.
    pub axial_distance_m: f64,
    /// e_gaze, rad.
    pub gaze_error_rad: f64,
    /// V by sampling the bottom (eq:aperture_test).
    pub visibility: f64,
    /// V in closed form (disk intersection).
    pub visibility_closed_form: f64,
    /// V counting only samples that also fall inside the image (by the constraints' margin).
    pub visibility_in_image: f64,
    /// Whether the state lies in C_obs.
    pub in_region: bool,
    /// In region and V ≥ V_min (and, with an acuity requirement, the acuity model's C
    /// readable).
    pub success: bool,
    /// With an acuity requirement (`observation.acuity`, or the ring `observation.read` asks
    /// for): the acuity model at the measured state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acuity: Option<AcuityCheck>,
    /// Distance of the camera centre from the nominal view's, m (diagnostic).
    pub position_error_m: f64,
    /// Rotation angle between the camera and the nominal view, rad (diagnostic).
    pub angular_error_rad: f64,
}

/// The acuity model (README, "Reading the chart") at one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AcuityCheck {
    /// The gap, m.
    pub gap_m: f64,
    /// Camera pixels across it required.
    pub pixels_required: f64,
    /// Camera pixels across it at the bottom's centre, worst direction on the bottom plane.
    pub pixels: f64,
    /// How far its ring (outer radius 2.5 gaps, at the bottom's centre) is from being wholly
    /// seen through the aperture and inside the image, m.
    pub ring_outside_m: f64,
    /// Both hold.
    pub readable: bool,
}

/// The nominal single view of a target (see the module docs for its roll).
pub fn nominal_view(target: &Target, desired: f64, base_from_world: &Iso) -> Iso {
    let z = target.axis.into_inner();
    let gravity = base_from_world.rotation * -Vector3::z();
    let mut down = gravity - z * z.dot(&gravity);
    if down.norm() < 1e-6 {
        let x = Vector3::x();
        down = x - z * z.dot(&x);
    }
    let y = down.normalize();
    let x = y.cross(&z);
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Iso::from_parts((target.opening - z * desired).into(), rotation)
}

/// The visibility of each of `n` bottom samples from `camera`, and its pixel position (if in
/// front of the camera).
pub fn bottom_samples(
    camera: &Iso,
    target: &Target,
    clearance: f64,
    intrinsics: &Intrinsics,
    n: u32,
) -> Vec<(Option<(f64, f64)>, bool)> {
    let centre = camera.translation.vector;
    let camera_from_base = camera.inverse();
    (0..n)
        .map(|k| {
            let p = bottom_sample(target, k, n);
            let in_camera = camera_from_base.transform_point(&Point3::from(p)).coords;
            (
                intrinsics.project(&in_camera),
                aperture_test(&centre, &p, target, clearance),
            )
        })
        .collect()
}

/// Verifies the state `measured`.
///
/// # Errors
/// A joint vector of the wrong length or with a non-finite value is refused, never zipped
/// short.
pub fn verify(
    chain: &Chain,
    tip_from_camera: &Iso,
    intrinsics: &Intrinsics,
    target: &Target,
    constraints: &Constraints,
    measured: &[f64],
    base_from_world: &Iso,
) -> Result<Verification, JointStateError> {
    let camera = fk_tip_checked(chain, measured)? * tip_from_camera;
    let g = observation_geometry(&camera, target);
    let c = constraints;
    let centre = camera.translation.vector;
    let n = c.visibility_samples;
    let visibility = visibility_sampled(&centre, target, c.clearance_m, n);
    let samples = bottom_samples(&camera, target, c.clearance_m, intrinsics, n);
    let in_image = samples
        .iter()
        .filter(|(px, visible)| {
            *visible && px.is_some_and(|(u, v)| intrinsics.contains_within(u, v, c.image_margin_px))
        })
        .count();
    let visibility_in_image = in_image as f64 / f64::from(n.max(1));
    let in_region = c.contains(&g);
    let nominal = nominal_view(target, c.standoff_desired_m, base_from_world);
    let acuity = c.acuity().map(|(gap, required)| {
        let model = AcuityModel::new(target, intrinsics, gap, required, c.clearance_m);
        let r = camera.rotation.matrix();
        let a = model.at(
            &centre,
            &r.column(0).into_owned(),
            &r.column(2).into_owned(),
        );
        AcuityCheck {
            gap_m: gap,
            pixels_required: required,
            pixels: a.pixels,
            ring_outside_m: a.ring_outside_m,
            readable: a.readable(required),
        }
    });
    Ok(Verification {
        axis_error_rad: g.axis_error,
        lateral_error_m: g.lateral_error,
        axial_distance_m: g.axial_distance,
        gaze_error_rad: gaze_error(&camera, &c.gaze_proxy(target)),
        visibility,
        visibility_closed_form: visibility_closed_form(&centre, target, c.clearance_m),
        visibility_in_image,
        in_region,
        success: in_region
            && c.deciding_visibility(visibility, visibility_in_image) >= c.visibility_min
            && acuity.as_ref().is_none_or(|a| a.readable),
        acuity,
        position_error_m: (centre - nominal.translation.vector).norm(),
        angular_error_rad: (nominal.rotation.inverse() * camera.rotation).angle(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Unit;

    #[test]
    fn the_nominal_view_looks_along_the_axis_with_an_upright_image() {
        let target = Target {
            opening: Vector3::new(0.5, 0.0, 0.2),
            axis: Unit::new_normalize(Vector3::x()),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        };
        let view = nominal_view(&target, 0.2, &Iso::identity());
        assert!((view.translation.vector - Vector3::new(0.3, 0.0, 0.2)).norm() < 1e-12);
        assert!((view.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
        // Image down is world down.
        assert!((view.rotation * Vector3::y() + Vector3::z()).norm() < 1e-12);
        // A vertical axis falls back to base x for image down.
        let down = Target {
            axis: Unit::new_normalize(-Vector3::z()),
            ..target
        };
        let view = nominal_view(&down, 0.2, &Iso::identity());
        assert!((view.rotation * Vector3::y() - Vector3::x()).norm() < 1e-12);
    }
}
