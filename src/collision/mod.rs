//! Collision checking on parry3d: the robot's primitive shapes posed by FK, the shipped
//! self-collision matrix, and the static scene (platform, fixture, cavities as capped tubes).
//!
//! Used by the constraint graph (a clearance term at the goal) and by the planner (free
//! states and edges). Queries take the chain frames from FK and allocate nothing.

mod derive;
mod matrix;
mod world;

pub use derive::derive_matrix;
pub use matrix::{DisabledPair, MatrixError, Reason, SelfCollisionMatrix};
pub use world::{CollisionWorld, Contact, obstacle_shape, to_pose};
