//! Stage settings: what `mission::compile` hands each pipeline stage, in SI units.
//!
//! Each is a plain struct whose `Default` is the paper's value (§IV-A) or cylrun's documented
//! default, with a `validate()` beside it that lists every [`Problem`] (Clarabel's settings
//! style). The YAML DSL (`crate::dsl`) takes its defaults from here, so each value is written
//! once; only `mission` and `cli` see the DSL types.

mod bench;
mod decision;
mod direction;
mod dispatch;
mod execution;
mod perception;
mod planner;
mod problem;
mod refine;
mod search;
mod segmenter;
mod visibility;
mod weights;

pub use bench::{BenchCavity, BenchSettings};
pub use decision::DecisionSettings;
pub use direction::Direction;
pub use dispatch::{DispatchMode, DispatchSettings};
pub use execution::{ExecutionSettings, MaskFaultKind, MaskFaults, MaskSource};
pub use perception::{PerceptionSettings, PoseModel};
pub use planner::PlannerSettings;
pub use problem::{Problem, ProblemKind, Problems};
pub use refine::{RefineMode, RefineSettings};
pub use search::SearchSettings;
pub use segmenter::{ModelSettings, OutputLayout, Resize, SegmenterSettings};
pub use visibility::VisibilityModel;
pub use weights::{HardWeights, QualityWeights, Weights};
