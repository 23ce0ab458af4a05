//! One target's viewpoint stage: compile the graph, search, refine.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::collision::CollisionWorld;
use crate::graph::{Cost, Graph, TermValue};
use crate::mission::{Mission, TargetTask};
use crate::observe::Target;
use crate::refine::{RefineSettings, Refined, Refinement, refine_all};
use crate::search::{Candidate, SearchOutcome, SearchSettings, SearchStats, search};

/// What the viewpoint stage produced for one target.
#[derive(Clone)]
pub struct Solution {
    /// The compiled graph (target after the camera-side check).
    pub graph: Graph,
    /// Search counters.
    pub stats: SearchStats,
    /// Ranked refined candidates, or the no-feasible-view outcome.
    pub outcome: Solved,
    /// Search wall time, s.
    pub search_s: f64,
    /// Refinement wall time, s.
    pub refine_s: f64,
}

/// Candidates or none.
#[derive(Clone, Debug)]
pub enum Solved {
    /// Ranked candidates, best first.
    Candidates(Vec<Refined>),
    /// No feasible view: the best state and the violated hard terms.
    NoFeasibleView {
        /// The lexicographically best state.
        best: Candidate,
        /// Violated hard terms.
        violated: Vec<String>,
    },
}

/// Solves one target from the current state `q_current`.
pub fn solve_target(
    mission: &Mission,
    task: &TargetTask,
    target: Target,
    q_current: &[f64],
    world: Option<Arc<CollisionWorld>>,
) -> Solution {
    let chain = &mission.robot.chain;
    let graph = Graph::for_task(mission, task, target, q_current, world);
    let started = Instant::now();
    let mut centers = vec![q_current.to_vec()];
    centers.extend(mission.seed_around.iter().cloned());
    let settings = SearchSettings::from(&mission.solver);
    let mut result = search(&graph, chain, &centers, &settings);
    let escalation = mission.solver.escalation_seeds as usize;
    if escalation > 0 && matches!(result.outcome, SearchOutcome::NoFeasibleView { .. }) {
        // The wider search's seeds start with the first one's (one RNG stream, drawn in
        // order), so its best is never worse.
        let wider = SearchSettings {
            global_seeds: settings.global_seeds + escalation,
            ..settings
        };
        let first = result.stats;
        result = search(&graph, chain, &centers, &wider);
        result.stats.evaluations += first.evaluations;
        result.stats.updates += first.updates;
        result.stats.elapsed_s += first.elapsed_s;
        result.stats.escalated = true;
    }
    let search_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let outcome = match result.outcome {
        SearchOutcome::Feasible(candidates) => Solved::Candidates(refine_all(
            &graph,
            chain,
            &candidates,
            &RefineSettings::from(&mission.solver.refine),
            mission.solver.distinct_min,
        )),
        SearchOutcome::NoFeasibleView { best, violated } => {
            Solved::NoFeasibleView { best, violated }
        }
    };
    Solution {
        graph,
        stats: result.stats,
        outcome,
        search_s,
        refine_s: started.elapsed().as_secs_f64(),
    }
}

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
    /// Refinement record (absent when not refined).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refinement: Option<RefinementReport>,
}

/// What refinement did to a candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RefinementReport {
    /// Costs before.
    pub before: Cost,
    /// Costs after.
    pub after: Cost,
    /// Smallest slack before.
    pub min_slack_before: f64,
    /// Smallest slack after.
    pub min_slack_after: f64,
    /// SOCP solves.
    pub solves: u32,
    /// Steps accepted.
    pub accepted: u32,
    /// Status of the last solve.
    pub last_status: crate::refine::StepStatus,
}

impl From<&Refinement> for RefinementReport {
    fn from(r: &Refinement) -> Self {
        Self {
            before: r.before,
            after: r.after,
            min_slack_before: r.min_slack_before,
            min_slack_after: r.min_slack_after,
            solves: r.solves,
            accepted: r.accepted,
            last_status: r.last_status,
        }
    }
}

impl Solution {
    /// The candidates as reported, best first (empty for no feasible view).
    pub fn candidate_reports(&self) -> Vec<CandidateReport> {
        match &self.outcome {
            Solved::Candidates(list) => list
                .iter()
                .enumerate()
                .map(|(i, r)| self.report(i + 1, &r.candidate, r.refinement.as_ref()))
                .collect(),
            Solved::NoFeasibleView { .. } => Vec::new(),
        }
    }

    /// One candidate as reported.
    pub fn report(
        &self,
        rank: usize,
        c: &Candidate,
        refinement: Option<&Refinement>,
    ) -> CandidateReport {
        CandidateReport {
            rank,
            joints_rad: c.q.clone(),
            hard_cost: c.cost.hard,
            quality_cost: c.cost.quality,
            min_slack: self.graph.min_slack(&c.terms),
            terms: self.graph.table(&c.terms),
            seed: c.seed,
            refinement: refinement.map(RefinementReport::from),
        }
    }
}
