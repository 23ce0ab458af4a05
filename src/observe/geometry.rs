//! The observation geometry of a camera pose against a target (eq:observation_geometry), the
//! region `C_obs` (eq:observation_constraints) and the gaze preference (eq:gaze_error).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::target::{Target, optical_axis};
use crate::robot::Iso;
pub use crate::settings::VisibilityModel;

/// Camera pixels across a gap the acuity model calls enough to read it (`cylrun
/// bench-reading`: 99.7 % of the C's with 2 px and more across the gap read correctly).
pub const READ_PIXELS: f64 = 2.0;

/// The observation constraints and visibility settings of one target, SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Constraints {
    /// θ_max, rad.
    pub axis_max_rad: f64,
    /// e_lat,max, m.
    pub lateral_max_m: f64,
    /// d_min, m.
    pub standoff_min_m: f64,
    /// d_desired, m.
    pub standoff_desired_m: f64,
    /// d_max, m.
    pub standoff_max_m: f64,
    /// r_clear, m.
    pub clearance_m: f64,
    /// V_min.
    pub visibility_min: f64,
    /// α of the gaze proxy.
    pub gaze_alpha: f64,
    /// d_proxy of the gaze proxy, m.
    pub gaze_offset_m: f64,
    /// Number of bottom samples of the sampled visibility.
    pub visibility_samples: u32,
    /// Optional hard bound: smallest robot-to-scene distance at the goal, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scene_clearance_min_m: Option<f64>,
    /// Optional hard bound: largest camera-to-bottom depth for the acuity requirement, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bottom_depth_max_m: Option<f64>,
    /// Optional hard bound (`observation.acuity`): the gap, m, and the camera pixels it must
    /// span by the acuity model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acuity_gap_m: Option<f64>,
    /// Pixels across `acuity_gap_m` required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acuity_pixels: Option<f64>,
    /// Optional outcome: the bottom's chart must be read down to this gap, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub read_gap_m: Option<f64>,
    /// Which V decides success against V_min.
    #[serde(default)]
    pub visibility_model: VisibilityModel,
    /// With `in_image`: how far inside the image border a bottom point must project, px.
    #[serde(default)]
    pub image_margin_px: f64,
}

impl Default for Constraints {
    /// The paper's thresholds (§IV-A).
    fn default() -> Self {
        Self {
            axis_max_rad: 0.15,
            lateral_max_m: 0.005,
            standoff_min_m: 0.08,
            standoff_desired_m: 0.20,
            standoff_max_m: 0.38,
            clearance_m: 0.002,
            visibility_min: 0.85,
            gaze_alpha: 1.0,
            gaze_offset_m: 0.0,
            visibility_samples: 256,
            scene_clearance_min_m: None,
            bottom_depth_max_m: None,
            acuity_gap_m: None,
            acuity_pixels: None,
            read_gap_m: None,
            visibility_model: VisibilityModel::Aperture,
            image_margin_px: 0.0,
        }
    }
}

/// e_axis, d_axial and e_lat of one camera pose (eq:observation_geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservationGeometry {
    /// e_axis: angle between the optical axis and the cavity axis, rad.
    pub axis_error: f64,
    /// d_axial: distance of the camera in front of the opening plane, m.
    pub axial_distance: f64,
    /// e_lat: distance of the camera from the cavity centreline, m.
    pub lateral_error: f64,
}

/// Implements eq:observation_geometry:
/// `e_axis = acos(clip(z_cᵀa))`, `d_axial = (p_c − p_o)ᵀ(−a)`, `e_lat = ‖p_c − p_o − d_axial(−a)‖`.
#[inline]
pub fn observation_geometry(camera: &Iso, target: &Target) -> ObservationGeometry {
    observation_geometry_of(&camera.translation.vector, &optical_axis(camera), target)
}

/// eq:observation_geometry from the camera centre `p` and unit optical axis `z`.
#[inline]
pub fn observation_geometry_of(
    p: &Vector3<f64>,
    z: &Vector3<f64>,
    target: &Target,
) -> ObservationGeometry {
    let a = target.axis.into_inner();
    let offset = p - target.opening;
    let axial_distance = -offset.dot(&a);
    ObservationGeometry {
        axis_error: z.dot(&a).clamp(-1.0, 1.0).acos(),
        axial_distance,
        lateral_error: (offset + a * axial_distance).norm(),
    }
}

impl Constraints {
    /// The acuity requirement in effect, `(gap m, pixels)`: `acuity`'s, else the ring
    /// `observation.read` asks for at [`READ_PIXELS`].
    pub fn acuity(&self) -> Option<(f64, f64)> {
        match (self.acuity_gap_m, self.acuity_pixels, self.read_gap_m) {
            (Some(g), Some(px), _) => Some((g, px)),
            (_, _, Some(g)) => Some((g, READ_PIXELS)),
            _ => None,
        }
    }

    /// The V that decides success under [`Self::visibility_model`], of the aperture-only V and
    /// the in-image V.
    pub fn deciding_visibility(&self, aperture: f64, in_image: f64) -> f64 {
        match self.visibility_model {
            VisibilityModel::Aperture => aperture,
            VisibilityModel::InImage => in_image,
        }
    }

    /// Implements eq:observation_constraints: whether the geometry lies in `C_obs`.
    pub fn contains(&self, g: &ObservationGeometry) -> bool {
        g.axis_error <= self.axis_max_rad
            && g.lateral_error <= self.lateral_max_m
            && (self.standoff_min_m..=self.standoff_max_m).contains(&g.axial_distance)
    }

    /// Normalized slacks of the three observation constraints, each 1 at the best value and
    /// 0 on the boundary (negative outside): axis `(cos e − cos θ_max)/(1 − cos θ_max)`,
    /// lateral `1 − e_lat/e_max`, standoff `1 − |d − d_mid| / (half range)`.
    pub fn slacks(&self, g: &ObservationGeometry) -> [f64; 3] {
        let cos_max = self.axis_max_rad.cos();
        let half = (self.standoff_max_m - self.standoff_min_m) / 2.0;
        let mid = (self.standoff_max_m + self.standoff_min_m) / 2.0;
        [
            (g.axis_error.cos() - cos_max) / (1.0 - cos_max),
            1.0 - g.lateral_error / self.lateral_max_m,
            1.0 - (g.axial_distance - mid).abs() / half,
        ]
    }

    /// The boresight point `p_proxy = p_o + (α L + d_proxy) a` of eq:gaze_error.
    pub fn gaze_proxy(&self, target: &Target) -> Vector3<f64> {
        target.opening
            + target.axis.into_inner() * (self.gaze_alpha * target.length + self.gaze_offset_m)
    }
}

/// Implements eq:gaze_error: the angle between the optical axis and the ray to `proxy`.
#[inline]
pub fn gaze_error(camera: &Iso, proxy: &Vector3<f64>) -> f64 {
    gaze_error_of(&camera.translation.vector, &optical_axis(camera), proxy)
}

/// eq:gaze_error from the camera centre `p` and unit optical axis `z`.
#[inline]
pub fn gaze_error_of(p: &Vector3<f64>, z: &Vector3<f64>, proxy: &Vector3<f64>) -> f64 {
    let ray = proxy - p;
    let norm = ray.norm();
    if norm <= f64::EPSILON {
        return 0.0;
    }
    (z.dot(&ray) / norm).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3, Unit};

    fn target() -> Target {
        Target {
            opening: Vector3::new(0.5, 0.0, 0.2),
            axis: Unit::new_normalize(Vector3::new(1.0, 0.0, 0.0)),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        }
    }

    /// A camera at `position` whose optical axis (+z) points along `dir`.
    fn camera(position: Vector3<f64>, dir: Vector3<f64>) -> Iso {
        let rotation =
            Rotation3::rotation_between(&Vector3::z(), &dir).unwrap_or_else(Rotation3::identity);
        Iso::from_parts(Translation3::from(position), rotation)
    }

    #[test]
    fn observation_geometry_of_an_on_axis_camera() {
        let g = observation_geometry(
            &camera(Vector3::new(0.3, 0.0, 0.2), Vector3::x()),
            &target(),
        );
        assert!(g.axis_error.abs() < 1e-12);
        assert!((g.axial_distance - 0.2).abs() < 1e-12);
        assert!(g.lateral_error.abs() < 1e-12);
    }

    #[test]
    fn observation_geometry_splits_offsets_into_axial_and_lateral() {
        // 3 mm up, 4 mm sideways, 15 cm back, tilted 0.1 rad.
        let dir = Vector3::new(0.1f64.cos(), 0.1f64.sin(), 0.0);
        let g = observation_geometry(&camera(Vector3::new(0.35, 0.004, 0.203), dir), &target());
        assert!((g.axis_error - 0.1).abs() < 1e-12);
        assert!((g.axial_distance - 0.15).abs() < 1e-12);
        assert!((g.lateral_error - 0.005).abs() < 1e-12);
    }

    #[test]
    fn observation_constraints_bound_each_term() {
        let c = Constraints::default();
        let inside = ObservationGeometry {
            axis_error: 0.1,
            axial_distance: 0.2,
            lateral_error: 0.004,
        };
        assert!(c.contains(&inside));
        for outside in [
            ObservationGeometry {
                axis_error: 0.16,
                ..inside
            },
            ObservationGeometry {
                lateral_error: 0.006,
                ..inside
            },
            ObservationGeometry {
                axial_distance: 0.07,
                ..inside
            },
            ObservationGeometry {
                axial_distance: 0.39,
                ..inside
            },
        ] {
            assert!(!c.contains(&outside), "{outside:?}");
        }
        // Slacks are 1 at the best value and 0 on the boundary.
        let best = ObservationGeometry {
            axis_error: 0.0,
            axial_distance: 0.23,
            lateral_error: 0.0,
        };
        assert!(c.slacks(&best).iter().all(|s| (s - 1.0).abs() < 1e-12));
        let edge = ObservationGeometry {
            axis_error: 0.15,
            axial_distance: 0.38,
            lateral_error: 0.005,
        };
        assert!(c.slacks(&edge).iter().all(|s| s.abs() < 1e-12));
    }

    #[test]
    fn gaze_error_is_the_angle_to_the_boresight_point() {
        let c = Constraints::default();
        let t = target();
        let proxy = c.gaze_proxy(&t);
        assert!(
            (proxy - t.bottom()).norm() < 1e-12,
            "α = 1 puts the proxy at the bottom centre"
        );
        // Looking along the axis from 1 cm off it: the proxy is atan(0.01 / 0.255) off the optical axis.
        let cam = camera(Vector3::new(0.3, 0.01, 0.2), Vector3::x());
        let expected = (0.01f64 / 0.255).atan();
        assert!((gaze_error(&cam, &proxy) - expected).abs() < 1e-12);
    }
}
