//! `report.json`: the evidence of a mission (the README's report contract, and more). Everything
//! needed to recompute the verification is here: the URDF path, `tip_from_camera`, the target
//! in the base frame, the thresholds, the measured joints.

use serde::{Deserialize, Serialize};

use super::candidate::CandidateReport;
use super::perception::PerceptionRecord;
use super::planning::PlanningRecord;
use super::pose::PoseReport;
use crate::dispatch::{ExecutionStatus, TrackingStats};
use crate::observe::Constraints;
use crate::plan::TimedWaypoint;
use crate::platform::Geometry;
use crate::robot::Intrinsics;
use crate::search::SearchStats;
use crate::verify::Verification;

/// Version of this report format.
pub const REPORT_SCHEMA_VERSION: u32 = 1;

/// A mission report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Report {
    /// Report format version (1).
    pub schema_version: u32,
    /// cylrun version that wrote it.
    pub cylrun_version: String,
    /// Mission name.
    pub mission: String,
    /// Mission description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The spec file and its SHA-256.
    pub spec: SpecRef,
    /// Platform name.
    pub platform: String,
    /// Identifies this run (plan ids start with it); differs between runs.
    pub run_id: String,
    /// When the run started, s since the Unix epoch.
    pub started_unix_s: f64,
    /// False while the mission is still running (the report is rewritten after each target).
    pub complete: bool,
    /// The robot as used.
    pub robot: RobotReport,
    /// Pose of the robot base in the world frame.
    pub world_from_base: PoseReport,
    /// q0, rad: where the run started from (see `start_source`).
    pub start_joints_rad: Vec<f64>,
    /// Where q0 came from: the platform's measured state, or the spec's `start` when the
    /// platform could not tell (then `start_note` says why).
    #[serde(default)]
    pub start_source: StartSource,
    /// Why the run started from the spec's `start`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_note: Option<String>,
    /// The motion to the survey posture, when the mission has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survey: Option<MotionReport>,
    /// Motions to capture postures, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub captures: Vec<MotionReport>,
    /// Every obstacle the planner checked, in the robot base frame.
    pub scene: Vec<SceneObject>,
    /// One entry per target, in mission order.
    pub targets: Vec<TargetReport>,
    /// Counts and total time.
    pub summary: Summary,
}

/// The spec a report came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SpecRef {
    /// Path as given.
    pub path: String,
    /// SHA-256 of its bytes, hex.
    pub sha256: String,
}

/// The robot as used.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RobotReport {
    /// URDF path.
    pub urdf: String,
    /// Chain base link.
    pub base_link: String,
    /// Chain tip link.
    pub tip_link: String,
    /// Camera optical frame in the tip link frame.
    pub tip_from_camera: PoseReport,
    /// Joint names in the order of every joint vector of the report.
    pub joint_names: Vec<String>,
    /// Camera intrinsics.
    pub camera: Intrinsics,
}

/// An obstacle in the robot base frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SceneObject {
    /// Name.
    pub name: String,
    /// Shape and size.
    #[serde(flatten)]
    pub geometry: Geometry,
    /// Pose in the base frame.
    pub base_from_shape: PoseReport,
}

/// How a target ended. Ordered by name, as the report's `summary.outcomes` lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Verified: the measured state is in C_obs and V ≥ V_min.
    Success,
    /// The search found no state satisfying the hard constraints.
    NoFeasibleView,
    /// No candidate could be planned to.
    PlanningFailed,
    /// The plan did not reach the platform or no answer came back.
    DispatchFailed,
    /// The platform refused or failed the plan.
    ExecutionFailed,
    /// Executed, but the measured state fails the inspection criteria.
    VerificationFailed,
    /// Perception found no opening in the image (an extension of the contract's outcomes).
    PerceptionFailed,
    /// Verified, but the chart's ring of `observation.read.gap` was not read (confidently;
    /// with a truth, correctly).
    ReadFailed,
}

impl Outcome {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Success => "success",
            Self::NoFeasibleView => "no_feasible_view",
            Self::PlanningFailed => "planning_failed",
            Self::DispatchFailed => "dispatch_failed",
            Self::ExecutionFailed => "execution_failed",
            Self::VerificationFailed => "verification_failed",
            Self::PerceptionFailed => "perception_failed",
            Self::ReadFailed => "read_failed",
        }
    }
}

impl Ord for Outcome {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.name().cmp(other.name())
    }
}

impl PartialOrd for Outcome {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// A cavity's dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CavityReport {
    /// r_in, m.
    pub inner_radius_m: f64,
    /// Outer radius, m.
    pub outer_radius_m: f64,
    /// L, m.
    pub length_m: f64,
}

/// Where a run's start state came from.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum StartSource {
    /// The platform's measured joint state, read before the first motion.
    #[default]
    Platform,
    /// The spec's `start` posture.
    Spec,
}

/// The target in the base frame after the camera-side consistency check.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TargetBase {
    /// p_o, m.
    pub opening_m: [f64; 3],
    /// a: unit axis from the opening into the cavity.
    pub axis: [f64; 3],
}

impl TargetBase {
    /// The opening and axis of `target`.
    pub fn of(target: &crate::observe::Target) -> Self {
        Self {
            opening_m: target.opening.into(),
            axis: target.axis.into_inner().into(),
        }
    }
}

/// A candidate with its planning record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CandidateEntry {
    /// The candidate.
    #[serde(flatten)]
    pub candidate: CandidateReport,
    /// Its planning.
    pub planning: PlanningRecord,
}

/// The motion that was sent to the platform and what came back.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MotionReport {
    /// Candidate rank executed (0 for a posture move).
    pub rank: usize,
    /// Plan id.
    pub plan_id: String,
    /// The commanded final state, rad.
    pub goal_joints_rad: Vec<f64>,
    /// The measured final state, rad.
    pub achieved_joints_rad: Vec<f64>,
    /// The timed joint path that was sent.
    pub trajectory: Vec<TimedWaypoint>,
    /// Its duration, s.
    pub duration_s: f64,
    /// The platform's answer.
    pub status: ExecutionStatus,
    /// The platform's message, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Tracking statistics.
    pub tracking: TrackingStats,
    /// True when the agent answered with a stored result (a retry).
    #[serde(default)]
    pub replayed: bool,
}

/// Time spent per stage, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StageTimings {
    /// Target source (pose transform or perception).
    pub source: f64,
    /// Search.
    pub search: f64,
    /// Refinement.
    pub refine: f64,
    /// Planning (all candidates tried).
    pub plan: f64,
    /// Dispatch and execution.
    pub execute: f64,
    /// Verification.
    pub verify: f64,
    /// Reading the chart: the capture at the executed state (when one is taken for it) is in
    /// `source`; this is its decoding, rectification and reading.
    #[serde(default)]
    pub read: f64,
    /// The whole target.
    pub total: f64,
}

/// What the second look decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LookDecision {
    /// The first view satisfies the closer estimate with margin (axis and lateral errors within
    /// half their limits): no second move.
    Stayed,
    /// Re-solved against the closer estimate and moved.
    Moved,
    /// Perception failed at the first view: the first estimate stands.
    KeptFirst,
    /// Re-solving or planning for the closer estimate failed: the arm stays at the first view.
    StayedUnsolved,
}

/// Coarse to fine: the first view's capture and what followed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SecondLook {
    /// The survey estimate the first view was solved for (after the search's camera-side
    /// check).
    pub first_target: TargetBase,
    /// The motion to the first view, planned against the first estimate.
    pub approach: MotionReport,
    /// What perception made of the capture at the first view.
    pub perception: PerceptionRecord,
    /// How far the opening estimate moved, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening_shift_m: Option<f64>,
    /// How far the axis estimate turned, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_turn_rad: Option<f64>,
    /// Whether the axis was kept from the first estimate, whose view was more oblique (the
    /// centre always comes from the closer view).
    pub axis_from_first_estimate: bool,
    /// What was done.
    pub decision: LookDecision,
    /// The first view's measured state (`approach`) verified against the closer estimate (the
    /// report's `target_base`): a stay needs success with half the axis and lateral tolerances
    /// to spare; anything else re-solves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub check: Option<crate::verify::Verification>,
    /// Why, when the closer estimate could not be used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// One target's record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TargetReport {
    /// Target id.
    pub id: String,
    /// How it ended.
    pub outcome: Outcome,
    /// Why it did not succeed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Dimensions.
    pub cavity: CavityReport,
    /// The target in the base frame the final view was solved and verified for: given or
    /// perceived, after the search's camera-side check (the closer estimate when a second look
    /// stayed); `verification_perceived` (or `verification` without a truth) is against it.
    pub target_base: TargetBase,
    /// Simulation only: where the target really is, its axis into the cavity; `verification` is
    /// against it as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth_base: Option<TargetBase>,
    /// How the target was perceived, when it was: the most confident of its captures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<PerceptionRecord>,
    /// The captures set aside for `perception` (retry postures: the estimate was not
    /// confident enough), in capture order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub perception_set_aside: Vec<PerceptionRecord>,
    /// Coarse to fine: the capture at the first view and what followed. The search,
    /// candidates and motion fields then hold the final visit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_look: Option<SecondLook>,
    /// The observation constraints applied.
    pub thresholds: Constraints,
    /// The state the target started from, rad.
    pub start_joints_rad: Vec<f64>,
    /// Search counters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchStats>,
    /// Hard terms violated by the best state (no feasible view).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub violated: Vec<String>,
    /// The best infeasible state (no feasible view).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_infeasible: Option<CandidateReport>,
    /// Ranked candidates and what planning made of each.
    pub candidates: Vec<CandidateEntry>,
    /// What was executed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub executed: Option<MotionReport>,
    /// Verification from the measured state (against the truth when the simulation knows it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verification: Option<Verification>,
    /// With a truth: the verification against `target_base` (what the robot believed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verification_perceived: Option<Verification>,
    /// A captured mission: the image the camera took at the executed state (relative to the
    /// report folder): the second look's when the arm stayed there, else one taken after the
    /// final motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_image: Option<String>,
    /// The chart at the bottom as read from the image at the executed state (a camera's
    /// platform; README, "Reading the chart").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reading: Option<super::reading::ReadingRecord>,
    /// Time per stage.
    pub timings_s: StageTimings,
}

/// Counts per outcome and the total time.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Summary {
    /// Targets in the mission.
    pub targets: usize,
    /// Targets reported so far.
    pub finished: usize,
    /// Verified successes.
    pub succeeded: usize,
    /// Outcome → count, by outcome name.
    #[schemars(with = "std::collections::BTreeMap<String, usize>")]
    pub outcomes: std::collections::BTreeMap<Outcome, usize>,
    /// Wall time of the run so far, s.
    pub wall_s: f64,
}
