//! The simulated platform: a [`Driver`] that replays trajectories with seeded tracking error,
//! and the eye-in-hand renderer that answers capture requests.

mod arm;
mod render;
mod scene;

pub use arm::{Driver, SimCamera, SimulatedArm, TrackingModel};
pub use render::{GroundTruth, RenderBox, RenderScene, RenderTube, Rendered};
pub use scene::scene_from_mission;
