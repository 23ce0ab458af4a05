//! One trial: a strategy on a configuration, through the shared planner, simulated executor
//! and verification the main job uses.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::generate::Configuration;
use super::strategies::{Context, Strategy, propose};
use super::strategies::{Proposal, propose_again};
use super::survey::Survey;
use crate::collision::CollisionWorld;
use crate::collision::Contact;
use crate::dispatch::{AgentCore, ExecutionStatus, Executor, check_execution};
use crate::mission::{Cavity, TargetSource, TargetTask};
use crate::observe::Constraints;
use crate::observe::Target;
use crate::pipeline::{
    PlanningProblem, plan_candidates, plan_message, platform_info, tube_obstacle,
};
use crate::plan::{Checker, PlannedPath};
use crate::report::PlanStatus;
use crate::settings::ExecutionSettings;
use crate::sim::SimulatedArm;
use crate::verify::{Verification, verify};

/// Where a trial stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Verified success.
    Success,
    /// The survey gave no confident estimate (Table I from the image only).
    PerceptionFailed,
    /// The strategy proposed no goal state.
    NoFeasibleView,
    /// Every goal was in collision or had its sight line blocked.
    AllInCollision,
    /// Some goal was free but no path was found to any.
    NoPath,
    /// The path, planned around the estimated tube, runs through the true one (Table I from
    /// the image only): it is not executed.
    Collided,
    /// The platform refused or failed the plan.
    ExecutionRefused,
    /// Executed, but the measured state failed the inspection criteria.
    VerificationFailed,
}

impl Stage {
    /// Every stage, in table order.
    pub const ALL: [Stage; 8] = [
        Stage::Success,
        Stage::PerceptionFailed,
        Stage::NoFeasibleView,
        Stage::AllInCollision,
        Stage::NoPath,
        Stage::Collided,
        Stage::ExecutionRefused,
        Stage::VerificationFailed,
    ];

    /// Whether only a trial on a perceived target can stop here.
    pub fn perceived_only(self) -> bool {
        matches!(self, Self::PerceptionFailed | Self::Collided)
    }

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Success => "success",
            Self::PerceptionFailed => "perception_failed",
            Self::Collided => "collided",
            Self::NoFeasibleView => "no_feasible_view",
            Self::AllInCollision => "all_in_collision",
            Self::NoPath => "no_path",
            Self::ExecutionRefused => "execution_refused",
            Self::VerificationFailed => "verification_failed",
        }
    }
}

/// One row of `bench.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Strategy.
    pub strategy: Strategy,
    /// Configuration id.
    pub configuration: String,
    /// Depth of the configuration, m.
    pub depth_m: Option<f64>,
    /// Tilt of the configuration, rad.
    pub tilt_rad: Option<f64>,
    /// Where it stopped.
    pub stage: Stage,
    /// Goal states proposed.
    pub candidates: usize,
    /// Rank executed.
    pub executed_rank: Option<usize>,
    /// Camera position error against the nominal view, m (executed trials).
    pub position_error_m: Option<f64>,
    /// Camera rotation error against the nominal view, rad.
    pub angular_error_rad: Option<f64>,
    /// Bottom-visible ratio.
    pub visibility: Option<f64>,
    /// e_axis at the measured state, rad.
    pub axis_error_rad: Option<f64>,
    /// e_lat, m.
    pub lateral_error_m: Option<f64>,
    /// d_axial, m.
    pub axial_distance_m: Option<f64>,
    /// The measured joint state the verification used, rad.
    pub achieved_joints_rad: Option<Vec<f64>>,
    /// The target as verified (after the camera-side check): opening and axis, base frame.
    pub target_base: Option<([f64; 3], [f64; 3])>,
    /// What the closest state violates: the hard terms of the best infeasible state
    /// (no feasible view), or the failed criteria at the measured state (verification).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub violated: Vec<String>,
    /// Whether cylrun searched again after every goal failed planning.
    #[serde(default)]
    pub escalated: bool,
    /// What perception made of the survey, when the target was perceived rather than given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survey: Option<Survey>,
    /// Time to propose goal states (search, refinement, IK), s.
    pub viewpoint_s: f64,
    /// Planning time over the goals tried, s.
    pub plan_s: f64,
    /// Execution time, s.
    pub execute_s: f64,
    /// Verification time, s.
    pub verify_s: f64,
    /// The whole trial, s.
    pub total_s: f64,
}

/// The task and target (after the camera-side check at q0) of a configuration.
pub fn trial_target(
    ctx: &Context<'_>,
    cavity: Cavity,
    config: &Configuration,
) -> (TargetTask, Target) {
    let mission = ctx.mission;
    let opening = nalgebra::Vector3::from(config.opening_m);
    let task = TargetTask {
        id: config.id.clone(),
        pointer: String::new(),
        cavity,
        source: TargetSource::Known {
            opening,
            axis: config.unit_axis(),
        },
        constraints: mission.defaults.clone(),
        collide: true,
        truth: None,
        chart: crate::observe::Chart::default(),
        chart_up: nalgebra::Vector3::z(),
    };
    let camera =
        crate::observe::camera_fk(&mission.robot.chain, ctx.q0, &mission.robot.tip_from_camera);
    let target = task
        .target_at(opening, config.unit_axis())
        .facing(&camera.translation.vector);
    (task, target)
}

/// Why a configuration is not physically valid (issue #14): its tube, outer wall included,
/// intersects a platform obstacle (a tube through the table), or the arm at q0.
pub fn invalid_reason(
    ctx: &Context<'_>,
    base_world: &CollisionWorld,
    cavity: Cavity,
    config: &Configuration,
) -> Option<String> {
    let (_, target) = trial_target(ctx, cavity, config);
    let tube = tube_obstacle(&config.id, &target);
    if let Some(obstacle) = base_world.obstacle_hits(&tube) {
        return Some(format!("the tube intersects {obstacle}"));
    }
    let mut world = base_world.clone();
    world.add_obstacle(&tube);
    let chain = &ctx.mission.robot.chain;
    let mut frames = vec![crate::robot::Iso::identity(); chain.dof() + 1];
    match world.contact(chain, ctx.q0, &mut frames) {
        Some(Contact::Obstacle { link, obstacle }) if obstacle == config.id => {
            Some(format!("the tube intersects {link} at the start posture"))
        }
        _ => None,
    }
}

/// Runs `strategy` on `config`; `base_world` is the platform scene without the target.
///
/// The first goal that plans is executed and verified. The oracle goes on to the next goal
/// until one verifies; cylrun, when no goal plans, searches again once with the escalation
/// seeds, the failed goals excluded (issue #14).
///
/// With a `survey` the target is the perceived one: the search, the collision world and the
/// planner see the estimate, a path is executed only if it also clears the true tube, and the
/// measured state is verified against the truth. Without a confident estimate nothing runs.
pub fn run_trial(
    ctx: &Context<'_>,
    base_world: &CollisionWorld,
    cavity: Cavity,
    (config, survey): (&Configuration, Option<&Survey>),
    strategy: Strategy,
    seed: u64,
) -> TrialRecord {
    let started = Instant::now();
    let mission = ctx.mission;
    let believed = survey.map_or_else(|| Some(config.clone()), |s| s.believed(config));
    let Some(believed) = believed else {
        let mut record = TrialRecord::new(strategy, config, &Proposal::default(), 0.0);
        record.stage = Stage::PerceptionFailed;
        record.survey = survey.cloned();
        return record;
    };
    let (task, target) = trial_target(ctx, cavity, &believed);
    let (_, truth) = trial_target(ctx, cavity, config);
    let mut world = base_world.clone();
    world.add_obstacle(&tube_obstacle(&config.id, &target));
    let world = Arc::new(world);
    // The true tube, where it differs from the one planned around.
    let true_world = survey.map(|_| {
        let mut w = base_world.clone();
        w.add_obstacle(&tube_obstacle(&config.id, &truth));
        w
    });
    let proposal = propose(strategy, ctx, &task, &target, &world, seed);
    let mut record = TrialRecord::new(strategy, config, &proposal, started.elapsed().as_secs_f64());
    record.survey = survey.cloned();
    let mut goals = proposal.goals;
    let problem = PlanningProblem {
        mission,
        world: &world,
        planner: &mission.planner,
        current: ctx.q0,
        target: &target,
        target_id: &config.id,
    };
    let mut offset = 0;
    while offset < goals.len() {
        let plan_started = Instant::now();
        let attempts = plan_candidates(&problem, &goals[offset..]);
        record.plan_s += plan_started.elapsed().as_secs_f64();
        let Some((rank, path)) = attempts.chosen else {
            if record.executed_rank.is_none() {
                let free = attempts
                    .records
                    .iter()
                    .any(|r| matches!(r.status, PlanStatus::NoPath | PlanStatus::Timeout));
                record.stage = if free {
                    Stage::NoPath
                } else {
                    Stage::AllInCollision
                };
            }
            let escalate = strategy == Strategy::Cylrun
                && !record.escalated
                && mission.search.escalation_seeds > 0;
            if !escalate {
                break;
            }
            // The stage stays the first round's if the wider search finds nothing new.
            let again = Instant::now();
            record.escalated = true;
            goals = propose_again(ctx, &task, &target, &world, &goals);
            record.viewpoint_s += again.elapsed().as_secs_f64();
            record.candidates += goals.len();
            offset = 0;
            continue;
        };
        let rank = offset + rank;
        if let Some(w) = &true_world
            && !path_clears(ctx, w, &path)
        {
            record.stage = Stage::Collided;
            if strategy != Strategy::Oracle {
                break;
            }
            offset = rank;
            continue;
        }
        let execute_started = Instant::now();
        let measured = execute(ctx, config, strategy, seed, &path);
        record.execute_s += execute_started.elapsed().as_secs_f64();
        record.executed_rank = Some(rank);
        let Some(measured) = measured else {
            record.stage = Stage::ExecutionRefused;
            break;
        };
        let verify_started = Instant::now();
        record.verify(ctx, &task, &truth, measured);
        record.verify_s += verify_started.elapsed().as_secs_f64();
        if record.stage == Stage::Success || strategy != Strategy::Oracle {
            break;
        }
        offset = rank;
    }
    record.total_s = started.elapsed().as_secs_f64();
    record
}

/// Whether every edge of `path` is free in `world`, at the planner's resolution.
fn path_clears(ctx: &Context<'_>, world: &CollisionWorld, path: &PlannedPath) -> bool {
    let chain = &ctx.mission.robot.chain;
    let mut checker = Checker::new(chain, world, ctx.mission.planner.resolution);
    path.waypoints.iter().all(|q| checker.free(q))
        && path
            .waypoints
            .windows(2)
            .all(|e| checker.edge_free(&e[0], &e[1]))
}

/// Executes `path` on a fresh simulated arm at q0: the checked measured final state, or
/// `None` when the platform refused or failed it.
fn execute(
    ctx: &Context<'_>,
    config: &Configuration,
    strategy: Strategy,
    seed: u64,
    path: &PlannedPath,
) -> Option<Vec<f64>> {
    let mission = ctx.mission;
    let model = ExecutionSettings {
        rng_seed: seed,
        ..mission.execution.clone()
    };
    let mut agent = AgentCore::new(Box::new(SimulatedArm::new(
        platform_info(mission),
        ctx.q0.to_vec(),
        model,
    )));
    let plan = plan_message(
        mission,
        format!("{}-{}", config.id, strategy.name()),
        &config.id,
        path,
    );
    match agent.execute(&plan) {
        Ok(r)
            if r.status == ExecutionStatus::Succeeded
                && check_execution(&plan, &r, &mission.robot.chain).is_ok() =>
        {
            Some(r.measured_final_rad)
        }
        _ => None,
    }
}

impl TrialRecord {
    /// A record of a trial whose viewpoint stage took `viewpoint_s`, before planning.
    fn new(
        strategy: Strategy,
        config: &Configuration,
        proposal: &Proposal,
        viewpoint_s: f64,
    ) -> Self {
        Self {
            strategy,
            configuration: config.id.clone(),
            depth_m: config.depth_m,
            tilt_rad: config.tilt_rad,
            stage: Stage::NoFeasibleView,
            candidates: proposal.goals.len(),
            executed_rank: None,
            position_error_m: None,
            angular_error_rad: None,
            visibility: None,
            axis_error_rad: None,
            lateral_error_m: None,
            axial_distance_m: None,
            achieved_joints_rad: None,
            target_base: None,
            violated: proposal.violated.clone(),
            escalated: false,
            survey: None,
            viewpoint_s,
            plan_s: 0.0,
            execute_s: 0.0,
            verify_s: 0.0,
            total_s: 0.0,
        }
    }

    /// Verifies the measured state and records the result.
    fn verify(
        &mut self,
        ctx: &Context<'_>,
        task: &TargetTask,
        target: &Target,
        measured: Vec<f64>,
    ) {
        let robot = &ctx.mission.robot;
        let verified = verify(
            &robot.chain,
            &robot.tip_from_camera,
            &robot.intrinsics,
            target,
            &task.constraints,
            &measured,
            &ctx.base_from_world,
        );
        // A checked reply's state has one finite value per joint: this never refuses.
        let Ok(v) = verified else {
            self.stage = Stage::ExecutionRefused;
            return;
        };
        self.target_base = Some((target.opening.into(), target.axis.into_inner().into()));
        self.stage = if v.success {
            Stage::Success
        } else {
            Stage::VerificationFailed
        };
        self.violated = failed_criteria(&v, &task.constraints);
        self.position_error_m = Some(v.position_error_m);
        self.angular_error_rad = Some(v.angular_error_rad);
        self.visibility = Some(v.visibility);
        self.axis_error_rad = Some(v.axis_error_rad);
        self.lateral_error_m = Some(v.lateral_error_m);
        self.axial_distance_m = Some(v.axial_distance_m);
        self.achieved_joints_rad = Some(measured);
    }
}

/// The criteria a verification failed: `axis`, `lateral`, `standoff`, `visibility`.
fn failed_criteria(v: &Verification, c: &Constraints) -> Vec<String> {
    let visibility = c.deciding_visibility(v.visibility, v.visibility_in_image);
    [
        ("axis", v.axis_error_rad > c.axis_max_rad),
        ("lateral", v.lateral_error_m > c.lateral_max_m),
        (
            "standoff",
            !(c.standoff_min_m..=c.standoff_max_m).contains(&v.axial_distance_m),
        ),
        ("visibility", visibility < c.visibility_min),
    ]
    .into_iter()
    .filter(|(_, failed)| *failed)
    .map(|(name, _)| name.to_owned())
    .collect()
}

/// The platform scene of a benchmark as a collision world (targets are added per trial).
///
/// # Errors
/// A message when the robot's self-collision matrix cannot be read.
pub fn base_world(
    mission: &crate::mission::Mission,
) -> Result<Arc<CollisionWorld>, crate::collision::MatrixError> {
    crate::pipeline::mission_world(mission, &mission.platform.scene).map(Arc::new)
}
