//! Planning a ranked list of candidates: the first one whose sight line is clear, whose goal
//! is free and that has a path within budget is the one executed.

use std::time::Instant;

use crate::collision::CollisionWorld;
use crate::mission::Mission;
use crate::observe::Target;
use crate::plan::{PlanFailure, PlannedPath, plan_motion};
use crate::report::PlanningRecord;
use crate::settings::PlannerSettings;

/// What planning made of a ranked list of goals.
pub struct PlanAttempts {
    /// One record per goal, in rank order (`not_tried` after the first that planned).
    pub records: Vec<PlanningRecord>,
    /// The first goal that planned: its 1-based rank and the path.
    pub chosen: Option<(usize, PlannedPath)>,
}

impl PlanAttempts {
    /// Why nothing planned: every candidate's reason, counted
    /// (`goal in collision: link6 hits rail ×3; no path`).
    pub fn failure_reason(&self) -> String {
        let mut counts: Vec<(&str, usize)> = Vec::new();
        for r in self.records.iter().filter_map(|r| r.reason.as_deref()) {
            match counts.iter_mut().find(|(x, _)| *x == r) {
                Some((_, n)) => *n += 1,
                None => counts.push((r, 1)),
            }
        }
        let listed: Vec<String> = counts
            .iter()
            .map(|(r, n)| {
                if *n > 1 {
                    format!("{r} ×{n}")
                } else {
                    (*r).to_owned()
                }
            })
            .collect();
        format!("no candidate could be planned to ({})", listed.join("; "))
    }
}

/// The inputs every planning attempt of one target shares.
pub struct PlanningProblem<'a> {
    /// The mission (chain, limits, camera mount).
    pub mission: &'a Mission,
    /// The collision world.
    pub world: &'a CollisionWorld,
    /// Planner settings.
    pub planner: &'a PlannerSettings,
    /// The start state.
    pub current: &'a [f64],
    /// The target (the sight line runs to its opening).
    pub target: &'a Target,
    /// Its id (its own tube does not block its sight line).
    pub target_id: &'a str,
}

/// Tries `goals` in rank order: a goal whose sight line to the opening is blocked, or that is
/// in collision, or that has no path within budget, is recorded with its reason and the next
/// is tried.
pub fn plan_candidates(problem: &PlanningProblem<'_>, goals: &[Vec<f64>]) -> PlanAttempts {
    let mission = problem.mission;
    let chain = &mission.robot.chain;
    let limits = &mission.platform.limits;
    let mut records = Vec::with_capacity(goals.len());
    let mut chosen = None;
    for (i, goal) in goals.iter().enumerate() {
        if chosen.is_some() {
            records.push(PlanningRecord::not_tried());
            continue;
        }
        let t = Instant::now();
        let result = match sight_line(problem, goal) {
            Some(obstacle) => Err(PlanFailure::SightBlocked { obstacle }),
            None => plan_motion(
                chain,
                problem.world,
                limits,
                problem.current,
                goal,
                problem.planner,
                i as u64 + 1,
            ),
        };
        records.push(PlanningRecord::of(&result, t.elapsed().as_secs_f64()));
        if let Ok(path) = result {
            chosen = Some((i + 1, path));
        }
    }
    PlanAttempts { records, chosen }
}

/// The obstacle between the camera at `q` and the target's opening, if any: the central sight
/// line (a 5 mm capsule, stopping 1 cm short of the opening) must be clear.
fn sight_line(problem: &PlanningProblem<'_>, q: &[f64]) -> Option<String> {
    let robot = &problem.mission.robot;
    let camera = crate::observe::camera_fk(&robot.chain, q, &robot.tip_from_camera);
    let target = problem.target;
    let end = target.opening - target.axis.into_inner() * 0.01;
    problem
        .world
        .sight_blocked(&camera.translation.vector, &end, 0.005, problem.target_id)
}
