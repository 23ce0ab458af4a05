//! The report: `report.json` (the evidence, per DESIGN.md's contract), `report.html` (one
//! self-contained page with pictures) and the summary table on stdout. Reports are written
//! atomically and rewritten after every target, so a failure never loses finished targets.

mod html;
mod summary;
mod svg;
mod types;
mod write;

pub use html::render_html;
pub use summary::summary_table;
pub use types::{
    CandidateEntry, CavityReport, LookDecision, MotionReport, Outcome, PlanningRecord, PoseReport,
    REPORT_SCHEMA_VERSION, Report, RobotReport, SceneObject, SecondLook, SpecRef, StageTimings,
    Summary, TargetBase, TargetReport,
};
pub use write::{write_atomic, write_report};
