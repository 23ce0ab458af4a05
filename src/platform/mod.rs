//! The platform the arm stands on (tabletop, Unitree A2): base placement in the world, the
//! static scene in the base frame, and the motion limits plans must respect.

mod model;
mod scene;

pub use model::{AgentLimits, DriverChoice, MotionLimits, Platform};
pub use scene::{Geometry, Obstacle};
