//! Pose inverse kinematics for the baselines: damped least squares with Levenberg–Marquardt
//! damping, joint limits by projection, and seeded random restarts within a budget — in the
//! spirit of TRAC-IK's KDL solver with restarts.
//!
//! Input: the chain, a frame fixed to its last link, a goal pose of that frame, a first seed.
//! Output: joint values reaching the pose within tolerance, or the best attempt.

mod pose;

pub use pose::{IkResult, IkSettings, solve_pose};
