//! The settings sections of a mission (`solver:`, `planner:`, `execution:`, `dispatch:`,
//! `bench:`), with units as the YAML writes them. Their defaults come from [`crate::settings`];
//! `perception:` and the weights are plain numbers and use the settings types as they are.

mod bench;
mod dispatch;
mod execution;
mod planner;
mod solver;

pub use bench::{BenchSpec, CavityDims};
pub use dispatch::DispatchSpec;
pub use execution::{ExecutionSpec, MaskFaultsSpec};
pub use planner::PlannerSpec;
pub use solver::{RefineSpec, SolverSpec};
