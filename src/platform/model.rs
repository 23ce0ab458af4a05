//! A platform as the pipeline uses it: its name, where the arm's base stands, the static scene
//! and the motion limits.

use super::scene::Obstacle;
use crate::robot::Iso;

/// A compiled platform.
#[derive(Clone, Debug)]
pub struct Platform {
    /// Platform name; plans carry it.
    pub name: String,
    /// One line for people.
    pub description: Option<String>,
    /// Pose of the robot base in the world frame.
    pub world_from_base: Iso,
    /// Static obstacles (platform and mission fixture), in the base frame.
    pub scene: Vec<Obstacle>,
    /// Effective joint limits for timing and checking plans.
    pub limits: MotionLimits,
}

/// Per-joint velocity and acceleration limits of the platform. Agents refuse plans beyond them;
/// the planner times trajectories within `scaling` of them.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionLimits {
    /// rad/s, one per joint.
    pub velocity_rad_s: Vec<f64>,
    /// rad/s², one per joint.
    pub acceleration_rad_s2: Vec<f64>,
    /// Fraction of the limits planned trajectories use, in (0, 1].
    pub scaling: f64,
}
