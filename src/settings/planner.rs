//! Settings of collision checking and motion planning.

use super::problem::Problems;

/// Planner settings in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// Padding added around every robot shape, m.
    pub padding: f64,
    /// Edge-check resolution: no robot point moves more than this between checks, m.
    pub resolution: f64,
    /// Largest joint-space step of one RRT-Connect extension, rad.
    pub step: f64,
    /// RRT iterations at most, per candidate (the reproducible budget).
    pub max_iterations: u32,
    /// Wall-clock budget per plan, s (a safety net).
    pub time_budget_s: f64,
    /// Shortcut attempts when smoothing a path.
    pub shortcut_attempts: u32,
    /// Seed of the planner's random number generator.
    pub rng_seed: u64,
    /// Time between samples of the timed trajectory, s.
    pub sample_period_s: f64,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        Self {
            padding: 0.005,
            resolution: 0.005,
            step: 0.3,
            max_iterations: 4000,
            time_budget_s: 10.0,
            shortcut_attempts: 100,
            rng_seed: 1,
            sample_period_s: 0.05,
        }
    }
}

impl PlannerSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.non_negative("padding", self.padding, "the padding");
        p.positive("resolution", self.resolution, "the resolution");
        p.positive("step", self.step, "the RRT step");
        p.positive(
            "max_iterations",
            f64::from(self.max_iterations),
            "max_iterations",
        );
        p.positive("time_budget_s", self.time_budget_s, "the time budget");
        p.positive("sample_period_s", self.sample_period_s, "the sample period");
        p
    }
}
