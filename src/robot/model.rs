//! The robot as a mission uses it: the chain, the camera on its tip, its named postures.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::camera::Intrinsics;
use super::chain::{Chain, Iso};

/// The arm with its eye-in-hand camera.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// The URDF the chain was loaded from (as resolved).
    pub urdf: PathBuf,
    /// The kinematic chain.
    pub chain: Chain,
    /// ᴱT_C: the camera optical frame in the tip link frame.
    pub tip_from_camera: Iso,
    /// The camera optical frame in the last joint's child frame (`last_from_tip · tip_from_camera`).
    pub last_from_camera: Iso,
    /// Camera intrinsics.
    pub intrinsics: Intrinsics,
    /// Named postures, joint values in chain order.
    pub postures: BTreeMap<String, Vec<f64>>,
    /// The self-collision matrix file, if the robot ships one.
    pub self_collision: Option<PathBuf>,
}

impl RobotModel {
    /// A named posture.
    pub fn posture(&self, name: &str) -> Option<&[f64]> {
        self.postures.get(name).map(Vec::as_slice)
    }
}
