//! The simulated platform: a [`crate::dispatch::Driver`] that replays trajectories with seeded tracking error,
//! and the eye-in-hand renderer that answers capture requests.

mod arm;
mod render;
mod scene;

pub use arm::{SimCamera, SimulatedArm};
pub use render::{GroundTruth, RenderBox, RenderScene, RenderTube, Rendered};
pub use scene::scene_from_mission;
