//! The simulated platform: a [`crate::dispatch::Driver`] that replays trajectories with seeded tracking error,
//! and the eye-in-hand renderer that answers capture requests, exposing its images as a real
//! camera would.

mod arm;
mod conditions;
mod dataset;
mod exposure;
mod faults;
mod pixels;
mod raycast;
mod render;
mod scene;

pub use arm::{SimCamera, SimulatedArm};
pub use conditions::Conditions;
pub use dataset::{DatasetView, dataset_view, fixture_view, instance_labels};
pub use faults::{Degradation, degrade};
pub use render::{GroundTruth, RenderBox, RenderScene, RenderTube, Rendered};
pub use scene::{platform_scene, render_tube, scene_from_mission};
