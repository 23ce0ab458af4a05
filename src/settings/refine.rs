//! Settings of the sequential SOCP refinement (Clarabel).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::Problems;

/// The refinement objective.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RefineMode {
    /// Minimize the quadratic model of J_quality inside the linearized C_obs.
    #[default]
    Quality,
    /// Maximize the smallest normalized slack of the hard constraints.
    Robust,
}

/// Refinement settings in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct RefineSettings {
    /// Refine at all.
    pub enabled: bool,
    /// Objective.
    pub mode: RefineMode,
    /// SOCP solves per candidate at most.
    pub max_iterations: u32,
    /// Initial trust region, rad per joint.
    pub trust_region: f64,
    /// How many of the best candidates are refined.
    pub candidates: usize,
}

impl Default for RefineSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            mode: RefineMode::Quality,
            max_iterations: 3,
            trust_region: 0.1,
            candidates: 4,
        }
    }
}

impl RefineSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.positive("trust_region", self.trust_region, "the trust region");
        p
    }
}
