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
    /// What the platform's agent accepts (the platform file's `agent` section).
    pub agent: AgentLimits,
    /// What moves the arm behind the platform's agent (the platform file's `driver` section).
    pub driver: DriverChoice,
}

/// What moves the arm behind a platform's agent.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum DriverChoice {
    /// cylrun's simulated arm.
    #[default]
    Simulated,
    /// The AgileX Piper over CAN.
    Piper {
        /// The SocketCAN interface, or `emulator`.
        can: String,
    },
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

/// The bounds a platform's agent puts on every plan and request (the platform file's `agent`
/// section; `cylrun agent` flags override them).
#[derive(Clone, Debug, PartialEq)]
pub struct AgentLimits {
    /// Plans older than this are refused, s.
    pub max_plan_age_s: f64,
    /// Plans created further in the future than this (by the agent's clock) are refused, s.
    pub max_clock_skew_s: f64,
    /// Plans that last longer than this are refused, s.
    pub max_plan_duration_s: f64,
    /// Plans with more waypoints than this are refused.
    pub max_waypoints: usize,
    /// Requests larger than this are refused before they are parsed, bytes.
    pub max_payload_bytes: usize,
}

impl Default for AgentLimits {
    /// 30 s age, 2 s skew, 5 min duration, 100 000 waypoints (a 5-minute plan sampled at
    /// 200 Hz has 60 000), 16 MiB.
    fn default() -> Self {
        Self {
            max_plan_age_s: 30.0,
            max_clock_skew_s: 2.0,
            max_plan_duration_s: 300.0,
            max_waypoints: 100_000,
            max_payload_bytes: 16 << 20,
        }
    }
}
