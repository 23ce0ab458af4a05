//! `cylrun bench`: the paper's Table I — viewpoint strategies compared on the same target
//! configurations, start state, planner, executor and verification (§IV-B), with what the
//! paper left out: executed counts, stage-wise failures, runtimes, success by depth and tilt,
//! and a collision-aware oracle.
//!
//! Input: a mission spec with a `bench` section (and optionally a targets file). Output: rows,
//! records, and the files of [`output`]. Trials run in parallel; each draws from its own seed,
//! derived from the spec's, so results do not depend on the number of threads.

mod aggregate;
pub mod ceiling;
mod error;
pub mod fleet;
mod generate;
mod interval;
pub mod output;
pub mod perception;
pub mod piper;
pub mod reading;
mod run;
mod split;
mod strategies;
mod survey;
mod trial;

pub use aggregate::{Row, Spread, aggregate, success_by_bin};
pub use error::{BenchError, pool};
pub use generate::{Configuration, Generated, TargetsFile, generate, read_targets};
pub use interval::wilson_95;
pub use run::{BenchPlan, BenchRun, InvalidConfiguration, run_bench, run_repeated};
pub use split::{Split, backdrop_and_light};
pub use strategies::{
    Context, Proposal, SingleView, Strategy, UnknownStrategy, propose, propose_again,
};
pub use survey::{Survey, SurveyMasks, Surveyor, survey, surveys_markdown};
pub use trial::{Stage, TrialRecord, base_world, invalid_reason, run_trial, trial_target};
