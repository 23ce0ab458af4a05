//! Spec types shared by missions and platform files: poses, the robot section, the camera,
//! scene obstacles.

use std::collections::BTreeMap;
use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::units::{Angle, Length};
use crate::robot::Intrinsics;

/// A rigid transform: a translation and a rotation given either as roll-pitch-yaw (URDF
/// convention, fixed axes X then Y then Z) or as a unit quaternion. Neither means identity.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Translation `[x, y, z]`.
    #[serde(default)]
    pub xyz: [Length; 3],
    /// Rotation as roll, pitch, yaw about the fixed X, Y, Z axes (URDF `rpy`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpy: Option<[Angle; 3]>,
    /// Rotation as a quaternion `[x, y, z, w]`; normalized at load. Exclusive with `rpy`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat_xyzw: Option<[f64; 4]>,
}

/// A named joint posture or an explicit joint vector (one value per joint, in chain order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum PostureRef {
    /// The name of a posture declared under `robot.postures`.
    Named(String),
    /// Joint values in chain order.
    Joints(Vec<Angle>),
}

/// The robot arm: its URDF, the chain to search over, the camera on its tip, its postures.
///
/// In a platform file this describes the arm as mounted; in a mission every field is optional
/// and overrides the platform's value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// URDF file, relative to the file that names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<PathBuf>,
    /// Self-collision matrix (pairs of links never checked), relative to the file that names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub self_collision: Option<PathBuf>,
    /// Root link of the kinematic chain: the robot base frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// Tip link of the chain; the camera is mounted on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// Camera optical frame in the tip link frame (z along the optical axis, x right, y down).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_from_camera: Option<PoseSpec>,
    /// Camera intrinsics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<Intrinsics>,
    /// Named joint postures (joint values in chain order), e.g. `stowed`, `observe`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub postures: BTreeMap<String, Vec<Angle>>,
    /// The start posture q0 of the mission: a posture name or a joint vector.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<PostureRef>,
}

/// A primitive collision shape, in the style of URDF's `<geometry>`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum GeometrySpec {
    /// An axis-aligned box centred at the shape origin.
    Box {
        /// Full edge lengths `[x, y, z]`.
        size: [Length; 3],
    },
    /// A solid cylinder centred at the shape origin, axis along local z.
    Cylinder {
        /// Radius.
        radius: Length,
        /// Length along local z.
        length: Length,
    },
    /// A capsule centred at the shape origin, axis along local z (`length` between the cap centres).
    Capsule {
        /// Radius.
        radius: Length,
        /// Distance between the two cap centres, along local z.
        length: Length,
    },
    /// A sphere centred at the shape origin.
    Sphere {
        /// Radius.
        radius: Length,
    },
}

/// A static obstacle of the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name, unique in the scene (reports refer to it).
    pub name: String,
    /// Pose of the shape in the world frame.
    #[serde(default)]
    pub pose: PoseSpec,
    /// The shape.
    pub geometry: GeometrySpec,
}
