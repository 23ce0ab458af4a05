//! The robot: URDF → flat chain, forward kinematics and the geometric Jacobian, collision
//! bodies, the eye-in-hand camera.
//!
//! Input: a URDF path with base and tip links. Output: a [`Chain`] of revolute joints with
//! parent indices; FK and Jacobians are pure functions over it that allocate nothing.

mod camera;
mod chain;
mod fk;
mod model;
mod state;
mod urdf;

pub use camera::{Intrinsics, MAX_SUPERSAMPLING, Response, Sensor};
pub use chain::{Body, Chain, Iso, Joint, Shape};
pub use fk::{FkCache, fk_frames, fk_tip, jacobian, joint_local};
pub use model::RobotModel;
pub use state::{JointStateError, fk_tip_checked};
pub use urdf::{UrdfError, chain_from_str, iso_from_pose, load_chain};
