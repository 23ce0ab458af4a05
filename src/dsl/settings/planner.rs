//! The `planner:` section: collision checking and motion planning.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::PlannerSettings;

use crate::dsl::units::{Angle, Length};

/// Collision checking and motion planning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerSpec {
    /// Padding added around every robot shape.
    pub padding: Length,
    /// Edge checks step so that no point of the robot moves more than this between checks.
    pub resolution: Length,
    /// Largest joint-space step of one RRT-Connect extension.
    pub step: Angle,
    /// Largest number of RRT-Connect iterations per candidate.
    pub max_iterations: u32,
    /// Wall-clock budget per candidate, in seconds: a safety net (the iteration budget is the
    /// reproducible limit; a plan that hits this is reported as a timeout).
    pub time_budget_s: f64,
    /// Shortcut attempts when smoothing a path.
    pub shortcut_attempts: u32,
    /// Seed of the planner's random number generator.
    pub rng_seed: u64,
    /// Time between samples of the timed trajectory, in seconds.
    pub sample_period_s: f64,
}

impl Default for PlannerSpec {
    fn default() -> Self {
        let p = PlannerSettings::default();
        Self {
            padding: Length(p.padding),
            resolution: Length(p.resolution),
            step: Angle(p.step),
            max_iterations: p.max_iterations,
            time_budget_s: p.time_budget_s,
            shortcut_attempts: p.shortcut_attempts,
            rng_seed: p.rng_seed,
            sample_period_s: p.sample_period_s,
        }
    }
}
