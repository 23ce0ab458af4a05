//! The platform file (`robots/platforms/*.yaml`): where the arm stands, what is around it,
//! how fast it may move.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::common::{ObstacleSpec, PoseSpec, RobotSpec};

/// A platform: the arm, its placement in the world, the static scene and the motion limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlatformSpec {
    /// Platform name; plans carry it and agents refuse plans for another platform.
    pub name: String,
    /// One line for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The arm as mounted on this platform. Paths are relative to the platform file.
    pub robot: RobotSpec,
    /// Pose of the robot base frame in the world frame.
    #[serde(default)]
    pub world_from_base: PoseSpec,
    /// Joint velocity and acceleration limits used to time trajectories and checked by agents.
    #[serde(default)]
    pub limits: LimitsSpec,
    /// Static obstacles, in the world frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scene: Vec<ObstacleSpec>,
    /// What the platform's agent accepts; `cylrun agent` flags override each bound.
    #[serde(default)]
    pub agent: AgentLimitsSpec,
    /// What moves the arm when `cylrun agent` serves this platform (default: the simulated
    /// arm); the `--driver` and `--can` flags override it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver: Option<DriverSpec>,
}

/// The driver behind the platform's agent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DriverSpec {
    /// cylrun's simulated arm.
    Simulated,
    /// The AgileX Piper over CAN.
    Piper {
        /// The SocketCAN interface (`can0`), or `emulator`.
        can: String,
    },
}

/// The bounds the agent puts on plans and requests; each defaults as documented.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AgentLimitsSpec {
    /// Plans older than this are refused, s (default 30).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_plan_age_s: Option<f64>,
    /// Plans created further in the future than this are refused, s (default 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_clock_skew_s: Option<f64>,
    /// Plans that last longer than this are refused, s (default 300).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_plan_duration_s: Option<f64>,
    /// Plans with more waypoints than this are refused (default 100 000).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1))]
    pub max_waypoints: Option<usize>,
    /// Requests larger than this are refused unread, bytes (default 16 MiB).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 1))]
    pub max_payload_bytes: Option<usize>,
}

/// Per-joint motion limits, in chain order. Velocity defaults to the URDF's limits.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Maximum joint speed in rad/s, one per joint (default: the URDF `velocity` limits).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_rad_s: Option<Vec<f64>>,
    /// Maximum joint acceleration in rad/s², one per joint (default: 2 rad/s² each).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_rad_s2: Option<Vec<f64>>,
    /// Fraction of the limits a planned trajectory may use (0, 1]; default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<f64>,
}
