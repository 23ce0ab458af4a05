//! The values one evaluation produces: the camera view, the per-joint sums, and every term of
//! the hard and quality costs (eq:hard_cost, eq:quality_cost).

use nalgebra::Vector3;
use serde::Serialize;

use crate::observe::optical_axis;
use crate::robot::Iso;

/// The values of every term at one state (all SI; a term a mission did not add is `None`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Terms {
    /// e_axis, rad.
    pub axis_error: f64,
    /// e_lat, m.
    pub lateral_error: f64,
    /// d_axial, m.
    pub axial_distance: f64,
    /// e_gaze, rad.
    pub gaze_error: f64,
    /// E_bound (eq:bound_cost).
    pub bound: f64,
    /// E_motion.
    pub motion: f64,
    /// E_wrist.
    pub wrist: f64,
    /// E_limit (eq:limit_margin).
    pub limit: f64,
    /// Distance from the robot to the nearest scene obstacle, m (clearance term only).
    pub clearance: Option<f64>,
    /// Summed penetration depth of the goal state's collisions, m (`solver.collision_aware`
    /// only; 0 when free).
    pub collision: Option<f64>,
    /// Depth of the bottom centre along the optical axis, m (acuity term only).
    pub bottom_depth: Option<f64>,
    /// The acuity model: camera pixels across the gap at the bottom's centre, worst direction
    /// (acuity term only).
    pub gap_pixels: Option<f64>,
    /// The acuity model: how far the C's ring is from being wholly seen, m (acuity term only).
    pub acuity_ring: Option<f64>,
    /// How far the bottom circle reaches outside the image, rad of view angle
    /// (`visibility_model: in_image` only).
    pub image_outside: Option<f64>,
}

/// The per-joint terms of a state: E_bound, E_motion, E_wrist and E_limit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointTerms {
    /// E_bound (eq:bound_cost).
    pub bound: f64,
    /// E_motion.
    pub motion: f64,
    /// E_wrist.
    pub wrist: f64,
    /// E_limit (eq:limit_margin).
    pub limit: f64,
}

impl std::ops::Add for JointTerms {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            bound: self.bound + o.bound,
            motion: self.motion + o.motion,
            wrist: self.wrist + o.wrist,
            limit: self.limit + o.limit,
        }
    }
}

impl std::ops::Sub for JointTerms {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            bound: self.bound - o.bound,
            motion: self.motion - o.motion,
            wrist: self.wrist - o.wrist,
            limit: self.limit - o.limit,
        }
    }
}

/// The camera's centre, unit optical axis and image x axis in the base frame: what the
/// observation terms (and a full-pose objective) need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// p_c.
    pub position: Vector3<f64>,
    /// z_c.
    pub axis: Vector3<f64>,
    /// x_c (image right).
    pub right: Vector3<f64>,
}

impl View {
    /// The view of a camera pose.
    pub fn of(camera: &Iso) -> Self {
        Self {
            position: camera.translation.vector,
            axis: optical_axis(camera),
            right: camera.rotation.matrix().column(0).into_owned(),
        }
    }
}

impl Terms {
    /// Terms of a state that could not be evaluated.
    pub fn unknown() -> Self {
        Self {
            axis_error: f64::NAN,
            lateral_error: f64::NAN,
            axial_distance: f64::NAN,
            gaze_error: f64::NAN,
            bound: f64::NAN,
            motion: f64::NAN,
            wrist: f64::NAN,
            limit: f64::NAN,
            clearance: None,
            collision: None,
            bottom_depth: None,
            gap_pixels: None,
            acuity_ring: None,
            image_outside: None,
        }
    }
}
