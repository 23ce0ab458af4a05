//! One target's viewpoint stage: compile the graph, search, refine.

use std::sync::Arc;
use std::time::Instant;

use super::world::{mission_scene, mission_world};
use crate::collision::{CollisionWorld, MatrixError};
use crate::graph::Graph;
use crate::mission::{Mission, TargetTask};
use crate::observe::Target;
use crate::refine::{Refined, Refinement, refine_all};
use crate::report::CandidateReport;
use crate::search::{Candidate, SearchOutcome, SearchSettings, SearchStats, search};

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

/// The viewpoint stage for every target whose pose is known without perception, each from the
/// previous target's best candidate (as the mission would go if every inspection reached it),
/// the first from the survey posture (or the start state).
///
/// # Errors
/// [`MatrixError`] when the scene-clearance term needs the collision world and the robot's
/// self-collision matrix cannot be read. An infeasible target is a [`Solved::NoFeasibleView`].
pub fn solve_mission(mission: &Mission) -> Result<Vec<Solution>, MatrixError> {
    let world = if mission.needs_scene_clearance() {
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
    let settings = &mission.search;
    let mut result = search(&graph, chain, &centers, settings);
    let escalation = settings.escalation_seeds;
    if escalation > 0 && matches!(result.outcome, SearchOutcome::NoFeasibleView { .. }) {
        // The wider search's seeds start with the first one's (one RNG stream, drawn in
        // order), so its best is never worse.
        let wider = SearchSettings {
            global_seeds: settings.global_seeds + escalation,
            ..settings.clone()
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
            &mission.refine,
            settings.distinct_min,
        )),
        SearchOutcome::NoFeasibleView { best, violated } => {
            Solved::NoFeasibleView { best, violated }
        }
    };
    Solution {
        target_id: task.id.clone(),
        graph,
        stats: result.stats,
        outcome,
        search_s,
        refine_s: started.elapsed().as_secs_f64(),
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
            refinement: refinement.cloned(),
        }
    }
}
