//! One trial: a strategy on a configuration, through the shared planner, simulated executor
//! and verification the main job uses.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::generate::Configuration;
use super::strategies::{Context, Strategy, propose};
use crate::collision::CollisionWorld;
use crate::dispatch::{AgentCore, ExecutionStatus, Executor, check_execution};
use crate::mission::{Cavity, TargetSource, TargetTask};
use crate::pipeline::{
    PlanningProblem, plan_candidates, plan_message, platform_info, tube_obstacle,
};
use crate::report::PlanStatus;
use crate::settings::ExecutionSettings;
use crate::sim::SimulatedArm;
use crate::verify::verify;

/// Where a trial stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Verified success.
    Success,
    /// The strategy proposed no goal state.
    NoFeasibleView,
    /// Every goal was in collision or had its sight line blocked.
    AllInCollision,
    /// Some goal was free but no path was found to any.
    NoPath,
    /// The platform refused or failed the plan.
    ExecutionRefused,
    /// Executed, but the measured state failed the inspection criteria.
    VerificationFailed,
}

impl Stage {
    /// Every stage, in table order.
    pub const ALL: [Stage; 6] = [
        Stage::Success,
        Stage::NoFeasibleView,
        Stage::AllInCollision,
        Stage::NoPath,
        Stage::ExecutionRefused,
        Stage::VerificationFailed,
    ];

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Success => "success",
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

/// Runs `strategy` on `config`; `base_world` is the platform scene without the target.
pub fn run_trial(
    ctx: &Context<'_>,
    base_world: &CollisionWorld,
    cavity: Cavity,
    config: &Configuration,
    strategy: Strategy,
    seed: u64,
) -> TrialRecord {
    let started = Instant::now();
    let mission = ctx.mission;
    let task = TargetTask {
        id: config.id.clone(),
        pointer: String::new(),
        cavity,
        source: TargetSource::Known {
            opening: nalgebra::Vector3::from(config.opening_m),
            axis: config.unit_axis(),
        },
        constraints: mission.defaults.clone(),
        collide: true,
        truth: None,
    };
    let camera =
        crate::observe::camera_fk(&mission.robot.chain, ctx.q0, &mission.robot.tip_from_camera);
    let target = task
        .target_at(
            nalgebra::Vector3::from(config.opening_m),
            config.unit_axis(),
        )
        .facing(&camera.translation.vector);
    let proposal = propose(strategy, ctx, &task, &target, seed);
    let viewpoint_s = started.elapsed().as_secs_f64();
    let mut record = TrialRecord {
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
        viewpoint_s,
        plan_s: 0.0,
        execute_s: 0.0,
        verify_s: 0.0,
        total_s: 0.0,
    };
    if proposal.goals.is_empty() {
        record.total_s = started.elapsed().as_secs_f64();
        return record;
    }
    let mut world = base_world.clone();
    world.add_obstacle(&tube_obstacle(&config.id, &target));
    let plan_started = Instant::now();
    let problem = PlanningProblem {
        mission,
        world: &world,
        planner: &mission.planner,
        current: ctx.q0,
        target: &target,
        target_id: &config.id,
    };
    let attempts = plan_candidates(&problem, &proposal.goals);
    record.plan_s = plan_started.elapsed().as_secs_f64();
    let Some((rank, path)) = attempts.chosen else {
        let free = attempts
            .records
            .iter()
            .any(|r| matches!(r.status, PlanStatus::NoPath | PlanStatus::Timeout));
        record.stage = if free {
            Stage::NoPath
        } else {
            Stage::AllInCollision
        };
        record.total_s = started.elapsed().as_secs_f64();
        return record;
    };
    let execute_started = Instant::now();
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
        &path,
    );
    let result = agent.execute(&plan);
    record.execute_s = execute_started.elapsed().as_secs_f64();
    record.executed_rank = Some(rank);
    let measured = match result {
        Ok(r)
            if r.status == ExecutionStatus::Succeeded
                && check_execution(&plan, &r, &mission.robot.chain).is_ok() =>
        {
            r.measured_final_rad
        }
        _ => {
            record.stage = Stage::ExecutionRefused;
            record.total_s = started.elapsed().as_secs_f64();
            return record;
        }
    };
    let verify_started = Instant::now();
    let verified = verify(
        &mission.robot.chain,
        &mission.robot.tip_from_camera,
        &mission.robot.intrinsics,
        &target,
        &task.constraints,
        &measured,
        &ctx.base_from_world,
    );
    // A checked reply's state has one finite value per joint: this never refuses.
    let Ok(v) = verified else {
        record.stage = Stage::ExecutionRefused;
        record.total_s = started.elapsed().as_secs_f64();
        return record;
    };
    record.target_base = Some((target.opening.into(), target.axis.into_inner().into()));
    record.verify_s = verify_started.elapsed().as_secs_f64();
    record.stage = if v.success {
        Stage::Success
    } else {
        Stage::VerificationFailed
    };
    record.position_error_m = Some(v.position_error_m);
    record.angular_error_rad = Some(v.angular_error_rad);
    record.visibility = Some(v.visibility);
    record.axis_error_rad = Some(v.axis_error_rad);
    record.lateral_error_m = Some(v.lateral_error_m);
    record.axial_distance_m = Some(v.axial_distance_m);
    record.achieved_joints_rad = Some(measured);
    record.total_s = started.elapsed().as_secs_f64();
    record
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
