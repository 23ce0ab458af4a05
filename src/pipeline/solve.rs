//! One target's viewpoint stage: compile the graph, search, refine.

use std::sync::Arc;
use std::time::Instant;

use super::margin::{prefer_margin, slack_at_risk, tracking_error};
use super::world::{mission_scene, mission_world};
use crate::collision::{CollisionWorld, MatrixError};
use crate::graph::Graph;
use crate::mission::{Mission, TargetTask};
use crate::observe::Target;
use crate::refine::{Refined, Refinement, refine_all};
use crate::report::CandidateReport;
use crate::search::{
    Candidate, Escalation, EscalationReason, SearchOutcome, SearchSettings, SearchStats, search,
    search_excluding,
};

/// What the viewpoint stage produced for one target.
#[derive(Clone)]
pub struct Solution {
    /// The target's id.
    pub target_id: String,
    /// The compiled graph (target after the camera-side check).
    pub graph: Graph,
    /// Search counters.
    pub stats: SearchStats,
    /// Ranked refined candidates, or the no-feasible-view outcome.
    pub outcome: Solved,
    /// Per candidate (in rank order), the normalized observation slack the platform's tracking
    /// error can eat ([`slack_at_risk`]).
    pub slack_at_risk: Vec<f64>,
    /// Search wall time, s.
    pub search_s: f64,
    /// Refinement wall time, s.
    pub refine_s: f64,
}

/// Candidates or none.
// One value per target, moved a handful of times: boxing the larger variant buys nothing.
#[allow(clippy::large_enum_variant)]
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

/// The viewpoint stage for every target whose pose is known without perception, each from the
/// previous target's best candidate (as the mission would go if every inspection reached it),
/// the first from the survey posture (or the start state).
///
/// # Errors
/// [`MatrixError`] when the scene-clearance term needs the collision world and the robot's
/// self-collision matrix cannot be read. An infeasible target is a [`Solved::NoFeasibleView`].
pub fn solve_mission(mission: &Mission) -> Result<Vec<Solution>, MatrixError> {
    let world = if mission.needs_scene_clearance() || mission.search.collision_aware {
        Some(Arc::new(mission_world(mission, &mission_scene(mission))?))
    } else {
        None
    };
    let mut current = mission
        .survey
        .clone()
        .unwrap_or_else(|| mission.start.clone());
    let mut solutions = Vec::new();
    for task in &mission.targets {
        let Some(target) = task.known_target() else {
            continue;
        };
        let solution = solve_target(mission, task, target, &current, world.clone());
        if let Solved::Candidates(list) = &solution.outcome
            && let Some(first) = list.first()
        {
            current = first.candidate.q.clone();
        }
        solutions.push(solution);
    }
    Ok(solutions)
}

/// Solves one target from the current state `q_current`; when no seed is feasible, a wider
/// search runs (`solver.escalation_seeds`, reason `no_feasible_view`).
pub fn solve_target(
    mission: &Mission,
    task: &TargetTask,
    target: Target,
    q_current: &[f64],
    world: Option<Arc<CollisionWorld>>,
) -> Solution {
    solve_excluding(mission, task, target, q_current, world, &[])
}

/// How many times more seeds each escalation round has than the one before.
pub const ESCALATION_GROWTH: usize = 8;

/// [`solve_target`] with the states in `failed` excluded. With some excluded (every candidate
/// of a first search failed planning, issue #14) the escalation seeds run at once (reason
/// `planning_failed`) and no candidate within `distinct_min` of a failed state is kept.
pub fn solve_excluding(
    mission: &Mission,
    task: &TargetTask,
    target: Target,
    q_current: &[f64],
    world: Option<Arc<CollisionWorld>>,
    failed: &[Vec<f64>],
) -> Solution {
    let chain = &mission.robot.chain;
    let graph = Graph::for_task(mission, task, target, q_current, world);
    let started = Instant::now();
    let mut centers = vec![q_current.to_vec()];
    centers.extend(mission.seed_around.iter().cloned());
    let settings = &mission.search;
    let escalation = settings.escalation_seeds;
    // The wider search's seeds start with the first one's (one RNG stream, drawn in order),
    // so its best is never worse.
    let wider = SearchSettings {
        global_seeds: settings.global_seeds + escalation,
        ..settings.clone()
    };
    let mut result = if failed.is_empty() {
        search(&graph, chain, &centers, settings)
    } else {
        let mut result = search_excluding(&graph, chain, &centers, &wider, failed);
        result.stats.escalated = true;
        result.stats.escalation = Some(Escalation {
            reason: EscalationReason::PlanningFailed,
            extra_global_seeds: escalation,
            excluded_states: failed.len(),
            rounds: 1,
        });
        result
    };
    // Each round has ESCALATION_GROWTH times the seeds of the one before.
    let (mut extra, mut rounds) = (escalation, 0);
    while failed.is_empty()
        && extra > 0
        && rounds < settings.escalation_rounds
        && matches!(result.outcome, SearchOutcome::NoFeasibleView { .. })
    {
        let before = result.stats;
        let wider = SearchSettings {
            global_seeds: settings.global_seeds + extra,
            ..settings.clone()
        };
        result = search(&graph, chain, &centers, &wider);
        rounds += 1;
        result.stats.evaluations += before.evaluations;
        result.stats.updates += before.updates;
        result.stats.elapsed_s += before.elapsed_s;
        result.stats.escalated = true;
        result.stats.escalation = Some(Escalation {
            reason: EscalationReason::NoFeasibleView,
            extra_global_seeds: extra,
            excluded_states: 0,
            rounds,
        });
        extra *= ESCALATION_GROWTH;
    }
    let error = tracking_error(&mission.execution);
    let refined = |candidates: &[Candidate]| {
        let list = refine_all(
            &graph,
            chain,
            candidates,
            &mission.refine,
            settings.distinct_min,
        );
        let at_risk: Vec<f64> = list
            .iter()
            .map(|r| slack_at_risk(&graph, chain, &r.candidate.q, &error))
            .collect();
        (list, at_risk)
    };
    let search_s = started.elapsed().as_secs_f64();
    let refine_started = Instant::now();
    let outcome = match result.outcome {
        SearchOutcome::Feasible(candidates) => {
            let (mut list, mut at_risk) = refined(&candidates);
            if settings.prefer_margin {
                prefer_margin(
                    &graph,
                    chain,
                    &mission.refine,
                    &error,
                    &mut list,
                    &mut at_risk,
                );
            }
            (Solved::Candidates(list), at_risk)
        }
        SearchOutcome::NoFeasibleView { best, violated } => {
            (Solved::NoFeasibleView { best, violated }, Vec::new())
        }
    };
    let (outcome, at_risk) = outcome;
    Solution {
        target_id: task.id.clone(),
        graph,
        stats: result.stats,
        outcome,
        slack_at_risk: at_risk,
        search_s,
        refine_s: refine_started.elapsed().as_secs_f64(),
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
            kept: c.kept,
            slack_at_risk: rank
                .checked_sub(1)
                .and_then(|i| self.slack_at_risk.get(i))
                .copied(),
            refinement: refinement.cloned(),
        }
    }
}
