//! One visit: search and refine toward a target from the measured state, plan the ranked
//! candidates, execute the first that plans.

use std::time::Instant;

use crate::dispatch::ExecutionStatus;
use crate::mission::TargetTask;
use crate::observe::Target;
use crate::report::{CandidateEntry, StageTimings, TargetBase, Visit, VisitEnd};

use super::planning::PlanAttempts;
use super::planning::{PlanningProblem, plan_candidates};
use super::run::{Event, Runner};
use super::solve::{Solution, Solved, solve_excluding, solve_target};

impl Runner<'_> {
    /// Search, refine, plan and execute toward `target` from `measured`.
    pub(super) fn visit(&mut self, task: &TargetTask, target: Target, measured: &[f64]) -> Visit {
        // A measured state may sit a hair beyond a limit (tracking noise at a limit): plans start
        // from it clamped into the limits, which agents accept as the arm's state.
        let mut start = measured.to_vec();
        self.mission.robot.chain.clamp(&mut start);
        (self.progress)(Event::Stage("search"));
        let world = self.search_needs_world.then(|| self.world.clone());
        let solution = solve_target(self.mission, task, target, &start, world);
        let graph_target = solution.graph.target.clone();
        let mut visit = Visit {
            start_joints_rad: start,
            target: TargetBase::of(&graph_target),
            search: solution.stats.clone(),
            candidates: Vec::new(),
            end: VisitEnd::PlanningFailed {
                reason: String::new(),
            },
            timings: StageTimings {
                search: solution.search_s,
                refine: solution.refine_s,
                ..StageTimings::default()
            },
        };
        let candidates = match &solution.outcome {
            Solved::NoFeasibleView { best, violated } => {
                visit.end = VisitEnd::NoFeasibleView {
                    violated: violated.clone(),
                    best: solution.report(0, best, None),
                };
                return visit;
            }
            Solved::Candidates(list) => list,
        };

        (self.progress)(Event::Stage("plan"));
        let plan_started = Instant::now();
        let goals: Vec<Vec<f64>> = candidates.iter().map(|r| r.candidate.q.clone()).collect();
        let start_joints = visit.start_joints_rad.clone();
        let problem = PlanningProblem {
            mission: self.mission,
            world: &self.world,
            planner: &self.planner,
            current: &start_joints,
            target: &graph_target,
            target_id: &task.id,
        };
        let mut attempts = plan_candidates(&problem, &goals);
        record_candidates(&mut visit, &solution, &attempts, 0);
        let mut chosen = attempts.chosen.take();
        if chosen.is_none() && self.mission.search.escalation_seeds > 0 {
            // Every candidate failed planning: search again, wider, without them (issue #14).
            let reason = attempts.failure_reason();
            (self.progress)(Event::Stage("search"));
            let search_started = Instant::now();
            let world = self.search_needs_world.then(|| self.world.clone());
            let again = solve_excluding(
                self.mission,
                task,
                graph_target.clone(),
                &start_joints,
                world,
                &goals,
            );
            visit.timings.search += search_started.elapsed().as_secs_f64();
            visit.search = again.stats.clone();
            if let Solved::Candidates(more) = &again.outcome {
                (self.progress)(Event::Stage("plan"));
                let goals: Vec<Vec<f64>> = more.iter().map(|r| r.candidate.q.clone()).collect();
                let mut retry = plan_candidates(&problem, &goals);
                let offset = visit.candidates.len();
                record_candidates(&mut visit, &again, &retry, offset);
                chosen = retry
                    .chosen
                    .take()
                    .map(|(rank, path)| (offset + rank, path));
                attempts = retry;
            }
            if chosen.is_none() {
                visit.timings.plan = plan_started.elapsed().as_secs_f64();
                visit.end = VisitEnd::PlanningFailed {
                    reason: format!(
                        "{reason}; a wider search without them found {}",
                        match &again.outcome {
                            Solved::Candidates(_) => attempts.failure_reason(),
                            Solved::NoFeasibleView { .. } => "no other view".to_owned(),
                        }
                    ),
                };
                return visit;
            }
        }
        visit.timings.plan = plan_started.elapsed().as_secs_f64();
        let Some((rank, path)) = chosen.as_ref() else {
            visit.end = VisitEnd::PlanningFailed {
                reason: attempts.failure_reason(),
            };
            return visit;
        };

        (self.progress)(Event::Stage("execute"));
        let execute_started = Instant::now();
        let plan = self.next_plan(&task.id, path);
        let motion = self.dispatch(*rank, &plan);
        visit.timings.execute = execute_started.elapsed().as_secs_f64();
        visit.end = match motion {
            Err(failure) => VisitEnd::DispatchFailed {
                reason: failure.message,
            },
            Ok(motion) if motion.status != ExecutionStatus::Succeeded => {
                VisitEnd::ExecutionFailed {
                    reason: format!(
                        "platform answered {:?}: {}",
                        motion.status,
                        motion.message.clone().unwrap_or_default()
                    ),
                    motion,
                }
            }
            Ok(motion) => VisitEnd::Executed(motion),
        };
        visit
    }
}

/// Appends each candidate of `solution` with what planning made of it, ranks after `offset`.
fn record_candidates(
    visit: &mut Visit,
    solution: &Solution,
    attempts: &PlanAttempts,
    offset: usize,
) {
    let Solved::Candidates(list) = &solution.outcome else {
        return;
    };
    for ((i, refined), planning) in list.iter().enumerate().zip(&attempts.records) {
        let mut candidate = solution.report(i + 1, &refined.candidate, refined.refinement.as_ref());
        candidate.rank = offset + i + 1;
        visit.candidates.push(CandidateEntry {
            candidate,
            planning: planning.clone(),
        });
    }
}
