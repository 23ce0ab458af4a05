//! The per-target pipeline of the main job: source → search → refine → plan → execute →
//! verify, and the pieces `cylrun solve` uses on their own.

mod solve;
mod world;

pub use solve::{CandidateReport, RefinementReport, Solution, Solved, solve_target};
pub use world::{mission_scene, mission_world, tube_obstacle};
