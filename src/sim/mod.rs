//! The simulated platform: a [`Driver`] that replays trajectories with seeded tracking error.

mod arm;

pub use arm::{Driver, SimulatedArm, TrackingModel};
