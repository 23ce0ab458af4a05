//! The main job: load → compile → per target (source → search → refine → plan → execute →
//! verify) → report. The end state of each target is the start of the next. Every target ends
//! in an outcome; the report is rewritten after each one.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use crate::collision::CollisionWorld;
use crate::dispatch::{
    CaptureRequest, CaptureResult, CaptureStatus, ExecutionStatus, Executor, PROTOCOL_VERSION,
    Plan, PlatformInfo, now_unix_s,
};
use crate::mission::{Mission, TargetSource, TargetTask};
use crate::observe::Target;
use crate::plan::{PlanFailure, PlannedPath, PlannerSettings, plan_motion};
use crate::report::{
    CandidateEntry, CavityReport, LookDecision, MotionReport, Outcome, PlanningRecord, PoseReport,
    REPORT_SCHEMA_VERSION, Report, RobotReport, SceneObject, SecondLook, SpecRef, StageTimings,
    Summary, TargetBase, TargetReport, write_report,
};
use crate::verify::verify;

use super::solve::{Solved, solve_target};
use super::source::{PerceptionRecord, Resolved, from_capture, from_files};
use super::world::{mission_scene, mission_world, tube_obstacle};

/// Progress of a run, for a display.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// Moving to the survey posture.
    Survey,
    /// Moving to a capture posture and capturing.
    Capture(String),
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
    let (resolved, end) = runner.sources(&current);
    current = end;
    for ((index, task), source) in mission.targets.iter().enumerate().zip(resolved) {
        (runner.options.progress)(Event::TargetStarted(
            index,
            mission.targets.len(),
            task.id.clone(),
        ));
        let (target_report, end) = runner.inspect(task, source, &current);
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
        captures: Vec::new(),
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

    /// Resolves every target's source up front: moves to each capture posture once and
    /// captures there, perceives every image, and adds perceived tubes to the collision world.
    /// Returns the targets (or why not) and the arm's state after the captures.
    fn sources(&mut self, start: &[f64]) -> (Vec<(Resolved, f64)>, Vec<f64>) {
        let mut current = start.to_vec();
        let mut captures: Vec<(String, Option<crate::dispatch::CaptureResult>, String)> =
            Vec::new();
        for task in &self.mission.targets {
            let TargetSource::Capture { posture, q, .. } = &task.source else {
                continue;
            };
            if captures.iter().any(|(p, _, _)| p == posture) {
                continue;
            }
            (self.options.progress)(Event::Capture(posture.clone()));
            let motion = self.move_to(&format!("capture-{posture}"), q, &current, 0);
            let reached = motion
                .as_ref()
                .is_some_and(|m| m.status == ExecutionStatus::Succeeded);
            if let Some(m) = motion
                .as_ref()
                .filter(|m| !m.achieved_joints_rad.is_empty())
            {
                current = m.achieved_joints_rad.clone();
            }
            let result = if reached {
                self.capture(posture)
            } else {
                Err(format!(
                    "the capture posture `{posture}` could not be reached"
                ))
            };
            if let Some(m) = motion {
                self.report.captures.push(m);
            }
            let (capture, why) = match result {
                Ok(c) => (Some(c), String::new()),
                Err(why) => (None, why),
            };
            captures.push((posture.clone(), capture, why));
        }
        let mut out = Vec::new();
        for task in &self.mission.targets {
            let started = Instant::now();
            let resolved: Resolved = match &task.source {
                TargetSource::Known { opening, axis } => {
                    Resolved::given(task.target_at(*opening, *axis))
                }
                TargetSource::Files {
                    image,
                    body_mask,
                    rim_mask,
                    posture,
                    q,
                } => from_files(self.mission, task, [image, body_mask, rim_mask], posture, q),
                TargetSource::Capture { posture, .. } => {
                    match captures.iter().find(|(p, _, _)| p == posture) {
                        Some((_, Some(capture), _)) => {
                            let dir = self.options.out_dir.join("captures").join(posture);
                            from_capture(self.mission, task, capture, posture, &dir, None)
                        }
                        Some((_, None, why)) => Resolved::failed(why.clone()),
                        None => Resolved::failed("no capture".to_owned()),
                    }
                }
            };
            if let (Ok(target), Some(_), true) = (&resolved.target, &resolved.record, task.collide)
            {
                Arc::make_mut(&mut self.world).add_obstacle(&tube_obstacle(&task.id, target));
            }
            out.push((resolved, started.elapsed().as_secs_f64()));
        }
        (out, current)
    }

    /// Asks the platform for an image at its current state.
    fn capture(&mut self, label: &str) -> Result<CaptureResult, String> {
        let request = CaptureRequest {
            protocol: PROTOCOL_VERSION,
            request_id: format!("{}-capture-{label}", self.options.run_id),
        };
        match self.executor.capture(&request) {
            Ok(c) if c.status == CaptureStatus::Captured => Ok(c),
            Ok(c) => Err(format!(
                "the platform did not capture: {}",
                c.message.unwrap_or_default()
            )),
            Err(f) => Err(f.message),
        }
    }

    /// One target, start to end. Returns its record and the measured end state.
    fn inspect(
        &mut self,
        task: &TargetTask,
        source: (Resolved, f64),
        measured: &[f64],
    ) -> (TargetReport, Option<Vec<f64>>) {
        let started = Instant::now();
        let (resolved, source_s) = source;
        let truth_base = task.truth.map(|(o, a)| TargetBase {
            opening_m: o.into(),
            axis: a.into_inner().into(),
        });
        let Resolved {
            target,
            record: perception,
        } = resolved;
        let mut report = TargetReport {
            id: task.id.clone(),
            outcome: Outcome::NoFeasibleView,
            reason: None,
            cavity: CavityReport {
                inner_radius_m: task.cavity.inner_radius,
                outer_radius_m: task.cavity.outer_radius,
                length_m: task.cavity.length,
            },
            target_base: truth_base.unwrap_or(TargetBase {
                opening_m: [f64::NAN; 3],
                axis: [f64::NAN; 3],
            }),
            truth_base,
            perception,
            second_look: None,
            thresholds: task.constraints.clone(),
            start_joints_rad: measured.to_vec(),
            search: None,
            violated: Vec::new(),
            best_infeasible: None,
            candidates: Vec::new(),
            executed: None,
            verification: None,
            verification_perceived: None,
            timings_s: StageTimings {
                source: source_s,
                ..StageTimings::default()
            },
        };
        let finish = |mut report: TargetReport, end: Option<Vec<f64>>| {
            report.timings_s.total = started.elapsed().as_secs_f64() + source_s;
            (report, end)
        };
        let target = match target {
            Ok(t) => t,
            Err(reason) => {
                report.outcome = Outcome::PerceptionFailed;
                report.reason = Some(reason);
                return finish(report, None);
            }
        };
        let mut motion = match self.visit(task, target.clone(), measured, &mut report) {
            Ok(m) => m,
            Err(end) => return finish(report, end),
        };
        let mut target = target;
        if matches!(
            task.source,
            TargetSource::Capture {
                second_look: true,
                ..
            }
        ) {
            let (look, closer) = self.second_look(task, &target, motion, &mut report);
            motion = look.approach.clone();
            if let Some((t, m)) = closer {
                target = t;
                motion = m;
            }
            report.second_look = Some(look);
            if report.outcome == Outcome::DispatchFailed
                || report.outcome == Outcome::ExecutionFailed
            {
                let end = report
                    .executed
                    .as_ref()
                    .map(|m| m.achieved_joints_rad.clone())
                    .filter(|q| !q.is_empty());
                return finish(report, end);
            }
        }
        let end = Some(motion.achieved_joints_rad.clone());
        self.verify(task, &target, motion, &mut report);
        finish(report, end)
    }

    /// Search, refine, plan and execute toward `target` from `current`, filling `report`.
    /// Returns the succeeded motion, or the measured end state (if any) with the outcome set.
    fn visit(
        &mut self,
        task: &TargetTask,
        target: Target,
        measured: &[f64],
        report: &mut TargetReport,
    ) -> Result<MotionReport, Option<Vec<f64>>> {
        // A measured state may sit a hair beyond a limit (tracking noise at a limit): plans start
        // from it clamped into the limits, which agents accept as the arm's state.
        let mut start = measured.to_vec();
        self.mission.robot.chain.clamp(&mut start);
        let current = start.as_slice();
        (self.options.progress)(Event::Stage("search"));
        let world = self.clearance.then(|| self.world.clone());
        let solution = solve_target(self.mission, task, target, current, world);
        report.timings_s.search += solution.search_s;
        report.timings_s.refine += solution.refine_s;
        let graph_target = solution.graph.target.clone();
        report.target_base = TargetBase {
            opening_m: graph_target.opening.into(),
            axis: graph_target.axis.into_inner().into(),
        };
        report.start_joints_rad = current.to_vec();
        report.search = Some(solution.stats.clone());
        report.candidates.clear();
        let candidates = match &solution.outcome {
            Solved::NoFeasibleView { best, violated } => {
                report.outcome = Outcome::NoFeasibleView;
                report.violated = violated.clone();
                report.reason = Some(format!(
                    "no feasible view: the best state violates {}",
                    violated.join(", ")
                ));
                report.best_infeasible = Some(solution.report(0, best, None));
                return Err(None);
            }
            Solved::Candidates(list) => list.clone(),
        };

        (self.options.progress)(Event::Stage("plan"));
        let plan_started = Instant::now();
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
            let candidate = solution.report(i + 1, &refined.candidate, refined.refinement.as_ref());
            report.candidates.push(CandidateEntry {
                candidate,
                planning,
            });
        }
        report.timings_s.plan += plan_started.elapsed().as_secs_f64();
        let Some((rank, path)) = attempts.chosen else {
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
            return Err(None);
        };

        (self.options.progress)(Event::Stage("execute"));
        let execute_started = Instant::now();
        let plan = self.plan_message(&task.id, &path);
        let motion = self.dispatch(rank, &plan);
        report.timings_s.execute += execute_started.elapsed().as_secs_f64();
        let motion = match motion {
            Ok(m) => m,
            Err(message) => {
                report.outcome = Outcome::DispatchFailed;
                report.reason = Some(message);
                return Err(None);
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
            return Err(end);
        }
        Ok(motion)
    }

    /// Coarse to fine: captures at the first view, perceives the opening from close, and
    /// re-solves and moves when the first view does not satisfy the closer estimate. Returns
    /// the record and, when the closer estimate was used, it with the motion that ends the visit.
    fn second_look(
        &mut self,
        task: &TargetTask,
        first: &Target,
        approach: MotionReport,
        report: &mut TargetReport,
    ) -> (SecondLook, Option<(Target, MotionReport)>) {
        (self.options.progress)(Event::Stage("second look"));
        let source_started = Instant::now();
        let q = approach.achieved_joints_rad.clone();
        let label = format!("view-{}", task.id);
        let dir = self.options.out_dir.join("captures").join(&label);
        let resolved = match self.capture(&label) {
            Ok(capture) => from_capture(
                self.mission,
                task,
                &capture,
                "first view",
                &dir,
                Some(first),
            ),
            Err(why) => Resolved::failed(why),
        };
        report.timings_s.source += source_started.elapsed().as_secs_f64();
        let first_target = TargetBase {
            opening_m: first.opening.into(),
            axis: first.axis.into_inner().into(),
        };
        let bare = || {
            let camera = crate::observe::camera_fk(
                &self.mission.robot.chain,
                &q,
                &self.mission.robot.tip_from_camera,
            );
            PerceptionRecord::new("capture", "first view", &q, &camera, Default::default())
        };
        let (closer, perception) = (resolved.target, resolved.record.unwrap_or_else(bare));
        let mut look = SecondLook {
            first_target,
            approach,
            perception,
            opening_shift_m: None,
            axis_turn_rad: None,
            axis_from_first_estimate: false,
            decision: LookDecision::KeptFirst,
            note: None,
        };
        let closer = match closer {
            Ok(t) => t,
            Err(why) => {
                look.note = Some(why);
                return (look, None);
            }
        };
        // The closer view fixes the centre (its error grows with depth²); the axis comes from
        // the more oblique view (an ellipse near a circle leaves the tilt ill-conditioned, and
        // the first view looks along the axis by design).
        let oblique = |r: Option<&PerceptionRecord>| {
            r.and_then(PerceptionRecord::obliquity_rad).unwrap_or(0.0)
        };
        look.axis_from_first_estimate = look.perception.bottom.is_none()
            && oblique(report.perception.as_ref()) > oblique(Some(&look.perception));
        let closer = if look.axis_from_first_estimate {
            task.target_at(closer.opening, first.axis)
        } else {
            closer
        };
        look.opening_shift_m = Some((closer.opening - first.opening).norm());
        look.axis_turn_rad = Some(closer.axis.angle(&first.axis));
        if task.collide {
            let world = Arc::make_mut(&mut self.world);
            world.remove_obstacle(&task.id);
            world.add_obstacle(&tube_obstacle(&task.id, &closer));
        }
        // Stay only with margin: a view at the edge of the region for the closer estimate is
        // re-solved toward its centre.
        let here = self.check(task, &closer, &q);
        let c = &task.constraints;
        if here.success
            && here.axis_error_rad <= 0.5 * c.axis_max_rad
            && here.lateral_error_m <= 0.5 * c.lateral_max_m
        {
            look.decision = LookDecision::Stayed;
            let motion = look.approach.clone();
            return (look, Some((closer, motion)));
        }
        let saved = report.clone();
        match self.visit(task, closer.clone(), &q, report) {
            Ok(motion) => {
                look.decision = LookDecision::Moved;
                (look, Some((closer, motion)))
            }
            Err(_)
                if matches!(
                    report.outcome,
                    Outcome::DispatchFailed | Outcome::ExecutionFailed
                ) =>
            {
                look.decision = LookDecision::Moved;
                look.note = report.reason.clone();
                (look, None)
            }
            Err(_) => {
                // The arm still sits at the first view: verify it there against the closer estimate.
                look.decision = LookDecision::StayedUnsolved;
                look.note = report.reason.clone();
                let timings = report.timings_s;
                *report = saved;
                report.timings_s = timings;
                let motion = look.approach.clone();
                (look, Some((closer, motion)))
            }
        }
    }

    /// The verification at joint values `q` against `target`.
    fn check(&self, task: &TargetTask, target: &Target, q: &[f64]) -> crate::verify::Verification {
        verify(
            &self.mission.robot.chain,
            &self.mission.robot.tip_from_camera,
            &self.mission.robot.intrinsics,
            target,
            &task.constraints,
            q,
            &self.mission.platform.world_from_base.inverse(),
        )
    }

    /// Verifies the measured end state of `motion` and sets the outcome: against the truth when
    /// the simulation knows it (axis sign as the robot saw it), else against `target`.
    fn verify(
        &mut self,
        task: &TargetTask,
        target: &Target,
        motion: MotionReport,
        report: &mut TargetReport,
    ) {
        (self.options.progress)(Event::Stage("verify"));
        let verify_started = Instant::now();
        let q = &motion.achieved_joints_rad;
        let truth = task
            .truth
            .and_then(|_| task.true_target())
            .map(|t| t.facing(&self.camera_at(q)));
        let verification = self.check(task, truth.as_ref().unwrap_or(target), q);
        if truth.is_some() {
            report.verification_perceived = Some(self.check(task, target, q));
        }
        report.timings_s.verify = verify_started.elapsed().as_secs_f64();
        report.reason = None;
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
    }

    /// The camera's position at joint values `q`.
    fn camera_at(&self, q: &[f64]) -> nalgebra::Vector3<f64> {
        crate::observe::camera_fk(
            &self.mission.robot.chain,
            q,
            &self.mission.robot.tip_from_camera,
        )
        .translation
        .vector
    }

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
