//! The per-target pipeline of the main job: source → search → refine → plan → execute →
//! verify, and the pieces `cylrun solve` uses on their own.

mod run;
mod solve;
mod source;
mod world;

pub use run::{
    Event, PlanAttempts, RunError, RunOptions, new_run_id, plan_candidates, plan_message,
    platform_info, run_mission,
};
pub use solve::{CandidateReport, RefinementReport, Solution, Solved, solve_target};
pub use source::{PerceptionRecord, Resolved, from_capture, from_files};
pub use world::{mission_scene, mission_world, tube_obstacle};
