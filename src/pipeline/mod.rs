//! The per-target pipeline of the main job: source → search → refine → plan → execute →
//! verify → read, each stage returning a typed value that `report::target_report` turns into the
//! target's record; and the pieces `cylrun solve` and the benchmarks use on their own.

mod captures;
mod fleet;
mod margin;
mod motion;
mod planning;
mod reading;
mod run;
mod second_look;
mod segmented;
mod solve;
mod source;
mod target;
mod visit;
mod world;

pub use fleet::{ConnectFn, Connected, FleetRunOptions, run_missions};
pub use margin::{slack_at_risk, tracking_error};
pub use motion::plan_message;
pub use planning::{PlanAttempts, PlanningProblem, plan_candidates};
pub use run::{Event, RunError, RunOptions, new_run_id, platform_info, run_mission};
pub use solve::{Solution, Solved, solve_excluding, solve_mission, solve_target};
pub use source::{ImageFolder, Resolved, SourceFailure, from_capture, from_files};
pub use world::{mission_scene, mission_world, tube_obstacle};
