//! A viewpoint candidate as the report records it: rank, joints, costs, every term, and what
//! refinement did to it.

use serde::{Deserialize, Serialize};

use crate::graph::TermValue;
use crate::refine::Refinement;
use crate::search::Kept;

/// A candidate as reported: rank, joints, costs, terms, refinement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CandidateReport {
    /// 1-based rank after refinement.
    pub rank: usize,
    /// Joint values, rad.
    pub joints_rad: Vec<f64>,
    /// J_hard.
    pub hard_cost: f64,
    /// J_quality.
    pub quality_cost: f64,
    /// Smallest normalized observation slack (1 at the centre of C_obs, 0 on its boundary).
    pub min_slack: f64,
    /// Every term with its bounds and margin.
    pub terms: Vec<TermValue>,
    /// The seed the candidate came from.
    pub seed: usize,
    /// Why it was kept among the distinct candidates: the nearest one kept before it, in joint
    /// space and camera pose (absent for the best, and for a best infeasible state).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept: Option<Kept>,
    /// The normalized slack the platform's tracking error (3σ noise plus bias, linearized) can
    /// eat at this state; with `solver.prefer_margin`, candidates whose `min_slack` covers it
    /// rank first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slack_at_risk: Option<f64>,
    /// Refinement record (absent when not refined).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refinement: Option<Refinement>,
}
