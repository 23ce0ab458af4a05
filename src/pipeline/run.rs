//! The main job: load → compile → per target (source → search → refine → plan → execute →
//! verify) → report. The end state of each target is the start of the next. Every target ends
//! in an outcome; the report is rewritten after each one.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::collision::CollisionWorld;
use crate::dispatch::{
    ExecutionStatus, Executor, PROTOCOL_VERSION, Plan, PlatformInfo, now_unix_s,
};
use crate::mission::{Mission, TargetSource, TargetTask};
use crate::observe::Target;
use crate::plan::{PlanFailure, PlannedPath, PlannerSettings, plan_motion};
use crate::report::{
    CandidateEntry, CavityReport, MotionReport, Outcome, PlanningRecord, PoseReport,
    REPORT_SCHEMA_VERSION, Report, RobotReport, SceneObject, SpecRef, StageTimings, Summary,
    TargetBase, TargetReport, write_report,
};
use crate::verify::verify;

use super::solve::{Solved, solve_target};
use super::world::{mission_scene, mission_world};

/// Progress of a run, for a display.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// Moving to the survey posture.
    Survey,
    /// A target started (index, count, id).
    TargetStarted(usize, usize, String),
    /// A stage of the current target started.
    Stage(&'static str),
    /// A target ended.
    TargetDone(String, Outcome),
}

/// Where the report goes and who hears about progress.
pub struct RunOptions<'a> {
    /// Report directory.
    pub out_dir: &'a Path,
    /// Progress callback.
    pub progress: &'a mut dyn FnMut(Event),
    /// Identifies the run (plan ids start with it).
    pub run_id: String,
}

/// What the platform agent needs to know, from the mission.
pub fn platform_info(mission: &Mission) -> PlatformInfo {
    PlatformInfo::of(&mission.platform, &mission.robot.chain)
}

/// A run id: the start time and process id, in hex (unique per run, not reproducible).
pub fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!(
        "{:x}{:04x}",
        nanos & 0xffff_ffff_ffff,
        std::process::id() & 0xffff
    )
}

/// A run failure before any target: the report directory or the scene could not be set up.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RunError {
    /// The self-collision matrix or another robot file could not be read.
    #[error("{0}")]
    Setup(String),
    /// The report could not be written.
    #[error("cannot write the report: {0}")]
    Report(String),
}

struct Runner<'a> {
    mission: &'a Mission,
    world: Arc<CollisionWorld>,
    /// Whether any target has the clearance term (the search then needs the world).
    clearance: bool,
    planner: PlannerSettings,
    executor: &'a mut dyn Executor,
    options: RunOptions<'a>,
    report: Report,
    started: Instant,
    plans: usize,
}

/// Runs a mission through `executor`, writing the report to `options.out_dir` after every target.
///
/// # Errors
/// [`RunError`] when the run cannot start or the report cannot be written; target failures are
/// outcomes in the report, not errors.
pub fn run_mission<'a>(
    mission: &'a Mission,
    executor: &'a mut dyn Executor,
    options: RunOptions<'a>,
) -> Result<Report, RunError> {
    let scene = mission_scene(mission);
    let world = mission_world(mission, &scene).map_err(RunError::Setup)?;
    let report = empty_report(mission, &scene, &options.run_id);
    let mut runner = Runner {
        mission,
        clearance: mission
            .targets
            .iter()
            .any(|t| t.constraints.scene_clearance_min_m.is_some()),
        world: Arc::new(world),
        planner: PlannerSettings::from(&mission.planner),
        executor,
        options,
        report,
        started: Instant::now(),
        plans: 0,
    };
    let mut current = mission.start.clone();
    if let Some(survey) = &mission.survey {
        (runner.options.progress)(Event::Survey);
        let motion = runner.move_to("survey", survey, &current, 0);
        if let Some(m) = motion
            .as_ref()
            .filter(|m| !m.achieved_joints_rad.is_empty())
        {
            current = m.achieved_joints_rad.clone();
        }
        runner.report.survey = motion;
    }
    for (index, task) in mission.targets.iter().enumerate() {
        (runner.options.progress)(Event::TargetStarted(
            index,
            mission.targets.len(),
            task.id.clone(),
        ));
        let (target_report, end) = runner.inspect(task, &current);
        (runner.options.progress)(Event::TargetDone(task.id.clone(), target_report.outcome));
        if let Some(end) = end {
            current = end;
        }
        runner.report.targets.push(target_report);
        runner.write(false)?;
    }
    runner.write(true)?;
    Ok(runner.report)
}

fn empty_report(mission: &Mission, scene: &[crate::platform::Obstacle], run_id: &str) -> Report {
    let chain = &mission.robot.chain;
    Report {
        schema_version: REPORT_SCHEMA_VERSION,
        cylrun_version: env!("CARGO_PKG_VERSION").to_owned(),
        mission: mission.name.clone(),
        description: mission.description.clone(),
        spec: SpecRef {
            path: mission.spec_path.display().to_string(),
            sha256: mission.spec_sha256.clone(),
        },
        platform: mission.platform.name.clone(),
        run_id: run_id.to_owned(),
        started_unix_s: now_unix_s(),
        complete: false,
        robot: RobotReport {
            urdf: mission.robot.urdf.display().to_string(),
            base_link: chain.base_link.clone(),
            tip_link: chain.tip_link.clone(),
            tip_from_camera: PoseReport::from(&mission.robot.tip_from_camera),
            joint_names: chain.joint_names(),
            camera: mission.robot.intrinsics,
        },
        world_from_base: PoseReport::from(&mission.platform.world_from_base),
        start_joints_rad: mission.start.clone(),
        survey: None,
        scene: scene
            .iter()
            .map(|o| SceneObject {
                name: o.name.clone(),
                geometry: o.geometry.clone(),
                base_from_shape: PoseReport::from(&o.base_from_shape),
            })
            .collect(),
        targets: Vec::new(),
        summary: Summary {
            targets: mission.targets.len(),
            ..Summary::default()
        },
    }
}

fn record(result: &Result<PlannedPath, PlanFailure>, seconds: f64) -> PlanningRecord {
    match result {
        Ok(path) => PlanningRecord {
            status: "planned".to_owned(),
            failure: None,
            reason: None,
            straight: path.straight,
            iterations: path.rrt.iterations,
            nodes: path.rrt.nodes,
            checks: path.checks,
            waypoints: path.waypoints.len(),
            planning_s: seconds,
        },
        Err(failure) => PlanningRecord {
            status: match failure {
                PlanFailure::StartInCollision { .. } => "start_in_collision",
                PlanFailure::GoalInCollision { .. } => "goal_in_collision",
                PlanFailure::SightBlocked { .. } => "sight_blocked",
                PlanFailure::NoPath { .. } => "no_path",
                PlanFailure::Timeout { .. } => "timeout",
            }
            .to_owned(),
            reason: Some(failure.to_string()),
            failure: Some(failure.clone()),
            straight: false,
            iterations: 0,
            nodes: 0,
            checks: 0,
            waypoints: 0,
            planning_s: seconds,
        },
    }
}

fn not_tried() -> PlanningRecord {
    PlanningRecord {
        status: "not_tried".to_owned(),
        failure: None,
        reason: None,
        straight: false,
        iterations: 0,
        nodes: 0,
        checks: 0,
        waypoints: 0,
        planning_s: 0.0,
    }
}

impl Runner<'_> {
    fn plan_message(&mut self, target_id: &str, path: &PlannedPath) -> Plan {
        self.plans += 1;
        let id = format!("{}-{:02}-{target_id}", self.options.run_id, self.plans);
        plan_message(self.mission, id, target_id, path)
    }

    /// Sends a plan and turns the answer into a motion record, or the dispatch failure.
    fn dispatch(&mut self, rank: usize, plan: &Plan) -> Result<MotionReport, String> {
        let result = self.executor.execute(plan).map_err(|f| f.message)?;
        Ok(MotionReport {
            rank,
            plan_id: plan.plan_id.clone(),
            goal_joints_rad: plan.expected_final_rad.clone(),
            achieved_joints_rad: result.measured_final_rad.clone(),
            trajectory: plan.waypoints.clone(),
            duration_s: plan.duration_s(),
            status: result.status,
            message: result.message.clone(),
            tracking: result.tracking,
            replayed: result.replayed,
        })
    }

    /// Plans and executes a move to a posture (the survey); `None` when it could not be planned
    /// or dispatched (recorded as a motion with an empty achieved state).
    fn move_to(
        &mut self,
        name: &str,
        goal: &[f64],
        measured: &[f64],
        attempt: u64,
    ) -> Option<MotionReport> {
        let chain = &self.mission.robot.chain;
        let mut current = measured.to_vec();
        chain.clamp(&mut current);
        let current = current.as_slice();
        let limits = &self.mission.platform.limits;
        let path = plan_motion(
            chain,
            &self.world,
            limits,
            current,
            goal,
            &self.planner,
            attempt,
        )
        .ok()?;
        let plan = self.plan_message(name, &path);
        match self.dispatch(0, &plan) {
            Ok(m) => Some(m),
            Err(message) => Some(MotionReport {
                rank: 0,
                plan_id: plan.plan_id.clone(),
                goal_joints_rad: goal.to_vec(),
                achieved_joints_rad: Vec::new(),
                trajectory: plan.waypoints,
                duration_s: 0.0,
                status: ExecutionStatus::Failed,
                message: Some(message),
                tracking: Default::default(),
                replayed: false,
            }),
        }
    }

    /// One target, start to end. Returns its record and the measured end state.
    fn inspect(&mut self, task: &TargetTask, measured: &[f64]) -> (TargetReport, Option<Vec<f64>>) {
        let started = Instant::now();
        // A measured state may sit a hair beyond a limit (tracking noise at a limit): plans start
        // from it clamped into the limits, which agents accept as the arm's state.
        let mut start = measured.to_vec();
        self.mission.robot.chain.clamp(&mut start);
        let current = start.as_slice();
        let mut timings = StageTimings::default();
        (self.options.progress)(Event::Stage("source"));
        let TargetSource::Known { opening, axis } = &task.source;
        let target = task.target_at(*opening, *axis);
        timings.source = started.elapsed().as_secs_f64();

        (self.options.progress)(Event::Stage("search"));
        let world = self.clearance.then(|| self.world.clone());
        let solution = solve_target(self.mission, task, target, current, world);
        timings.search = solution.search_s;
        timings.refine = solution.refine_s;
        let graph_target = solution.graph.target.clone();
        let mut report = TargetReport {
            id: task.id.clone(),
            outcome: Outcome::NoFeasibleView,
            reason: None,
            cavity: CavityReport {
                inner_radius_m: task.cavity.inner_radius,
                outer_radius_m: task.cavity.outer_radius,
                length_m: task.cavity.length,
            },
            target_base: TargetBase {
                opening_m: graph_target.opening.into(),
                axis: graph_target.axis.into_inner().into(),
            },
            thresholds: task.constraints.clone(),
            start_joints_rad: current.to_vec(),
            search: Some(solution.stats.clone()),
            violated: Vec::new(),
            best_infeasible: None,
            candidates: Vec::new(),
            executed: None,
            verification: None,
            timings_s: timings,
        };
        let candidates = match &solution.outcome {
            Solved::NoFeasibleView { best, violated } => {
                report.violated = violated.clone();
                report.reason = Some(format!(
                    "no feasible view: the best state violates {}",
                    violated.join(", ")
                ));
                report.best_infeasible = Some(solution.report(0, best, None));
                report.timings_s.total = started.elapsed().as_secs_f64();
                return (report, None);
            }
            Solved::Candidates(list) => list.clone(),
        };

        (self.options.progress)(Event::Stage("plan"));
        let plan_started = Instant::now();
        let chain = &self.mission.robot.chain;
        let goals: Vec<Vec<f64>> = candidates.iter().map(|r| r.candidate.q.clone()).collect();
        let attempts = plan_candidates(
            self.mission,
            &self.world,
            &self.planner,
            current,
            &goals,
            &graph_target,
            &task.id,
        );
        for ((i, refined), planning) in candidates.iter().enumerate().zip(attempts.records) {
            let entry = solution.report(i + 1, &refined.candidate, refined.refinement.as_ref());
            report.candidates.push(CandidateEntry {
                candidate: entry,
                planning,
            });
        }
        let chosen = attempts.chosen;
        report.timings_s.plan = plan_started.elapsed().as_secs_f64();
        let Some((rank, path)) = chosen else {
            report.outcome = Outcome::PlanningFailed;
            let reasons: Vec<String> = report
                .candidates
                .iter()
                .filter_map(|c| c.planning.reason.clone())
                .collect();
            report.reason = Some(format!(
                "no candidate could be planned to ({})",
                summarize(&reasons)
            ));
            report.timings_s.total = started.elapsed().as_secs_f64();
            return (report, None);
        };

        (self.options.progress)(Event::Stage("execute"));
        let execute_started = Instant::now();
        let plan = self.plan_message(&task.id, &path);
        let motion = self.dispatch(rank, &plan);
        report.timings_s.execute = execute_started.elapsed().as_secs_f64();
        let motion = match motion {
            Ok(m) => m,
            Err(message) => {
                report.outcome = Outcome::DispatchFailed;
                report.reason = Some(message);
                report.timings_s.total = started.elapsed().as_secs_f64();
                return (report, None);
            }
        };
        let end =
            (!motion.achieved_joints_rad.is_empty()).then(|| motion.achieved_joints_rad.clone());
        if motion.status != ExecutionStatus::Succeeded {
            report.outcome = Outcome::ExecutionFailed;
            report.reason = Some(format!(
                "platform answered {:?}: {}",
                motion.status,
                motion.message.clone().unwrap_or_default()
            ));
            report.executed = Some(motion);
            report.timings_s.total = started.elapsed().as_secs_f64();
            return (report, end);
        }

        (self.options.progress)(Event::Stage("verify"));
        let verify_started = Instant::now();
        let verification = verify(
            chain,
            &self.mission.robot.tip_from_camera,
            &self.mission.robot.intrinsics,
            &graph_target,
            &task.constraints,
            &motion.achieved_joints_rad,
            &self.mission.platform.world_from_base.inverse(),
        );
        report.timings_s.verify = verify_started.elapsed().as_secs_f64();
        report.outcome = if verification.success {
            Outcome::Success
        } else {
            report.reason = Some(if verification.in_region {
                format!(
                    "visibility {:.1} % is below V_min {:.1} %",
                    verification.visibility * 100.0,
                    task.constraints.visibility_min * 100.0
                )
            } else {
                "the measured state is outside the observation region".to_owned()
            });
            Outcome::VerificationFailed
        };
        report.verification = Some(verification);
        report.executed = Some(motion);
        report.timings_s.total = started.elapsed().as_secs_f64();
        (report, end)
    }

    /// The obstacle between the camera at `q` and the target's opening, if any: the central
    /// sight line (a 5 mm capsule, stopping 1 cm short of the opening) must be clear.
    fn write(&mut self, complete: bool) -> Result<(), RunError> {
        let r = &mut self.report;
        r.complete = complete;
        r.summary.finished = r.targets.len();
        r.summary.succeeded = r
            .targets
            .iter()
            .filter(|t| t.outcome == Outcome::Success)
            .count();
        r.summary.outcomes.clear();
        for t in &r.targets {
            *r.summary
                .outcomes
                .entry(t.outcome.name().to_owned())
                .or_default() += 1;
        }
        r.summary.wall_s = self.started.elapsed().as_secs_f64();
        write_report(self.options.out_dir, &self.report)
            .map_err(|e| RunError::Report(e.to_string()))
    }
}

/// The obstacle between the camera at `q` and the target's opening, if any: the central sight
/// line (a 5 mm capsule, stopping 1 cm short of the opening) must be clear.
fn sight_line(
    mission: &Mission,
    world: &CollisionWorld,
    target_id: &str,
    q: &[f64],
    target: &Target,
) -> Option<String> {
    let camera = crate::observe::camera_fk(&mission.robot.chain, q, &mission.robot.tip_from_camera);
    let end = target.opening - target.axis.into_inner() * 0.01;
    world.sight_blocked(&camera.translation.vector, &end, 0.005, target_id)
}

/// What planning made of a ranked list of goals.
pub struct PlanAttempts {
    /// One record per goal, in rank order (`not_tried` after the first that planned).
    pub records: Vec<PlanningRecord>,
    /// The first goal that planned: its 1-based rank and the path.
    pub chosen: Option<(usize, PlannedPath)>,
}

/// Tries `goals` in rank order from `current`: a goal whose sight line to the opening is
/// blocked, or that is in collision, or that has no path within budget, is recorded with its
/// reason and the next is tried.
pub fn plan_candidates(
    mission: &Mission,
    world: &CollisionWorld,
    planner: &PlannerSettings,
    current: &[f64],
    goals: &[Vec<f64>],
    target: &Target,
    target_id: &str,
) -> PlanAttempts {
    let chain = &mission.robot.chain;
    let limits = &mission.platform.limits;
    let mut records = Vec::with_capacity(goals.len());
    let mut chosen = None;
    for (i, goal) in goals.iter().enumerate() {
        if chosen.is_some() {
            records.push(not_tried());
            continue;
        }
        let t = Instant::now();
        let result = match sight_line(mission, world, target_id, goal, target) {
            Some(obstacle) => Err(PlanFailure::SightBlocked { obstacle }),
            None => plan_motion(chain, world, limits, current, goal, planner, i as u64 + 1),
        };
        records.push(record(&result, t.elapsed().as_secs_f64()));
        if let Ok(path) = result {
            chosen = Some((i + 1, path));
        }
    }
    PlanAttempts { records, chosen }
}

/// A plan message for a timed path.
pub fn plan_message(
    mission: &Mission,
    plan_id: String,
    target_id: &str,
    path: &PlannedPath,
) -> Plan {
    let last = path
        .trajectory
        .last()
        .map(|w| w.joints_rad.clone())
        .unwrap_or_default();
    Plan {
        protocol: PROTOCOL_VERSION,
        plan_id,
        mission: mission.name.clone(),
        target_id: target_id.to_owned(),
        platform: mission.platform.name.clone(),
        joint_names: mission.robot.chain.joint_names(),
        created_unix_s: now_unix_s(),
        waypoints: path.trajectory.clone(),
        expected_final_rad: last,
    }
}

/// Counts repeated reasons: `goal in collision: link6 hits rail ×3, no path ×1`.
fn summarize(reasons: &[String]) -> String {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for r in reasons {
        match counts.iter_mut().find(|(x, _)| x == r) {
            Some((_, n)) => *n += 1,
            None => counts.push((r.clone(), 1)),
        }
    }
    counts
        .iter()
        .map(|(r, n)| {
            if *n > 1 {
                format!("{r} ×{n}")
            } else {
                r.clone()
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}
