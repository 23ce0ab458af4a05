//! The report: `report.json` (the evidence, per the README's report contract), `report.html` (one
//! self-contained page with pictures) and the summary table on stdout. Reports are written
//! atomically and rewritten after every target, so a failure never loses finished targets.

mod build;
mod candidate;
mod evidence;
mod fleet;
mod html;
mod perception;
mod photos;
mod planning;
mod pose;
mod reading;
mod summary;
mod svg;
mod types;
mod write;

pub use build::{summarize, target_report};
pub use candidate::CandidateReport;
pub use evidence::{SourceFailed, TargetEvidence, Verified, Visit, VisitEnd};
pub use fleet::{
    FleetReport, PlatformSection, fleet_summary_table, write_fleet_report, write_section,
};
pub use html::render_html;
pub use perception::{PerceptionRecord, PipeMatch};
pub use planning::{PlanStatus, PlanningRecord};
pub use pose::PoseReport;
pub use reading::ReadingRecord;
pub use summary::summary_table;
pub use types::{
    CandidateEntry, CavityReport, LookDecision, MotionReport, Outcome, REPORT_SCHEMA_VERSION,
    Report, RobotReport, SceneObject, SecondLook, SpecRef, StageTimings, StartSource, Summary,
    TargetBase, TargetReport,
};
pub use write::{WriteError, write_atomic, write_report};
