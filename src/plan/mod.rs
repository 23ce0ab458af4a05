//! Collision-aware motion planning: a straight joint-space segment if it is free, else seeded
//! RRT-Connect; shortcut smoothing; trapezoidal time parameterization within the platform's
//! limits. Edge checks step so that no robot point moves more than the resolution.
//!
//! Input: the collision world, start and goal states, [`PlannerSettings`]. Output: a
//! [`PlannedPath`] (waypoints and timed samples) or a [`PlanFailure`] with its reason. Runs are
//! reproducible: every random draw comes from the spec's planner seed.

mod edge;
mod motion;
mod rrt;
mod shortcut;
mod timing;

pub use crate::settings::PlannerSettings;
pub use edge::Checker;
pub use motion::{PlanFailure, PlannedPath, plan_motion};
pub use rrt::{RrtFailure, RrtSettings, RrtStats, rrt_connect};
pub use shortcut::shortcut;
pub use timing::{TimedWaypoint, time_path};
