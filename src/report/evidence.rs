//! What the stages produced for one target, as typed values: the pipeline fills these in stage
//! by stage and [`crate::report::target_report`] turns them into a [`TargetReport`]
//! (`crate::report::TargetReport`), so no stage edits a report in place.

use super::candidate::CandidateReport;
use super::perception::PerceptionRecord;
use super::types::{CandidateEntry, MotionReport, SecondLook, StageTimings, TargetBase};
use crate::observe::Constraints;
use crate::search::SearchStats;
use crate::verify::Verification;

/// Search, refinement, planning and dispatch toward one target from one start state.
#[derive(Clone, Debug, PartialEq)]
pub struct Visit {
    /// The start state the search and the planner used (the measured state, clamped into the
    /// joint limits).
    pub start_joints_rad: Vec<f64>,
    /// The target the search used: after the camera-side consistency check.
    pub target: TargetBase,
    /// Search counters.
    pub search: SearchStats,
    /// Every candidate with its planning record, in rank order.
    pub candidates: Vec<CandidateEntry>,
    /// How the visit ended.
    pub end: VisitEnd,
    /// Time spent in search, refinement, planning and dispatch (the other fields are zero).
    pub timings: StageTimings,
}

/// How a visit ended.
#[derive(Clone, Debug, PartialEq)]
pub enum VisitEnd {
    /// No seed reached the observation region.
    NoFeasibleView {
        /// The hard terms the best state violates.
        violated: Vec<String>,
        /// The lexicographically best state.
        best: CandidateReport,
    },
    /// No candidate could be planned to.
    PlanningFailed {
        /// Every candidate's reason, counted.
        reason: String,
    },
    /// The plan did not reach the platform, or no answer came back.
    DispatchFailed {
        /// What happened.
        reason: String,
    },
    /// The platform answered, but did not complete the motion.
    ExecutionFailed {
        /// The platform's answer.
        reason: String,
        /// What was sent and what came back.
        motion: MotionReport,
    },
    /// The platform completed the motion.
    Executed(MotionReport),
}

impl VisitEnd {
    /// Why the visit did not reach a view, in words (`None` when it did).
    pub fn reason(&self) -> Option<String> {
        match self {
            Self::NoFeasibleView { violated, .. } => Some(format!(
                "no feasible view: the best state violates {}",
                violated.join(", ")
            )),
            Self::PlanningFailed { reason }
            | Self::DispatchFailed { reason }
            | Self::ExecutionFailed { reason, .. } => Some(reason.clone()),
            Self::Executed(_) => None,
        }
    }

    /// The motion that ended the visit, when the platform answered.
    pub fn motion(&self) -> Option<&MotionReport> {
        match self {
            Self::ExecutionFailed { motion, .. } | Self::Executed(motion) => Some(motion),
            Self::NoFeasibleView { .. }
            | Self::PlanningFailed { .. }
            | Self::DispatchFailed { .. } => None,
        }
    }
}

/// The verification of an executed view.
#[derive(Clone, Debug, PartialEq)]
pub struct Verified {
    /// The target the view was solved and verified for: the search's (after its camera-side
    /// check), or the closer estimate a second look stayed with. The report's `target_base`.
    pub target: TargetBase,
    /// Against the truth as given when the simulation knows it, else against `target`.
    pub verification: Verification,
    /// Against `target`, when `verification` is against the truth.
    pub perceived: Option<Verification>,
    /// Time spent, s.
    pub verify_s: f64,
}

/// Why a target has no source, and the outcome that makes it.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceFailed {
    /// `perception_failed`, or `dispatch_failed` when the capture never reached the platform.
    pub outcome: super::types::Outcome,
    /// What happened.
    pub reason: String,
}

/// Everything the pipeline learned about one target.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetEvidence {
    /// The target's id.
    pub id: String,
    /// r_in, outer radius, L.
    pub cavity: super::types::CavityReport,
    /// The truth of a simulation.
    pub truth_base: Option<TargetBase>,
    /// The observation constraints.
    pub thresholds: Constraints,
    /// The measured state the target started from.
    pub measured_start_rad: Vec<f64>,
    /// What perception made of the survey image (the most confident of the captures).
    pub perception: Option<PerceptionRecord>,
    /// Earlier captures' records, set aside for a more confident one.
    pub perception_set_aside: Vec<PerceptionRecord>,
    /// Why there is no target to visit: perception failed, or the image never came (a
    /// dispatch failure).
    pub source_failure: Option<SourceFailed>,
    /// The visit the report shows: the last one that counts.
    pub visit: Option<Visit>,
    /// Visits made and then set aside (a second look that could not solve from close): their
    /// time still counts.
    pub set_aside: Vec<Visit>,
    /// The coarse-to-fine second look.
    pub second_look: Option<SecondLook>,
    /// The verification of the shown visit's motion.
    pub verified: Option<Verified>,
    /// The image taken at the executed state, relative to the report folder.
    pub final_image: Option<String>,
    /// The chart read from the image at the executed state.
    pub reading: Option<super::reading::ReadingRecord>,
    /// Time spent perceiving (survey and second look), s.
    pub source_s: f64,
    /// Time the whole target took, s.
    pub total_s: f64,
}
