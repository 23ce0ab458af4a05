//! `cylrun schema`: write (or check) the JSON Schemas in `schemas/`.

use std::path::Path;

use super::{Exit, Failure};
use crate::dispatch::{
    AgentInfo, CaptureRequest, CaptureResult, ExecutionResult, JointState, Plan, PlanStatus,
    StatusRequest,
};
use crate::dsl::{MissionSpec, PlatformSpec, schema_of};
use crate::report::{FleetReport, Report};

/// Every published schema: file name and document.
pub fn schemas() -> Vec<(&'static str, serde_json::Value)> {
    vec![
        ("mission.schema.json", schema_of::<MissionSpec>()),
        ("platform.schema.json", schema_of::<PlatformSpec>()),
        ("report.schema.json", schema_of::<Report>()),
        ("fleet_report.schema.json", schema_of::<FleetReport>()),
        ("plan.schema.json", schema_of::<Plan>()),
        (
            "execution_result.schema.json",
            schema_of::<ExecutionResult>(),
        ),
        ("joint_state.schema.json", schema_of::<JointState>()),
        ("capture_request.schema.json", schema_of::<CaptureRequest>()),
        ("capture_result.schema.json", schema_of::<CaptureResult>()),
        ("status_request.schema.json", schema_of::<StatusRequest>()),
        ("plan_status.schema.json", schema_of::<PlanStatus>()),
        ("agent_info.schema.json", schema_of::<AgentInfo>()),
    ]
}

/// The text a schema file holds.
pub fn render(schema: &serde_json::Value) -> String {
    let mut text = serde_json::to_string_pretty(schema).unwrap_or_default();
    text.push('\n');
    text
}

/// Writes the schemas to `out`, or with `check` compares them and reports drift.
pub fn run(out: &Path, check: bool) -> Result<Exit, Failure> {
    let mut drift = Vec::new();
    for (name, schema) in schemas() {
        let path = out.join(name);
        let text = render(&schema);
        if check {
            if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
                drift.push(path.display().to_string());
            }
            continue;
        }
        std::fs::create_dir_all(out)
            .and_then(|()| std::fs::write(&path, text))
            .map_err(|e| Failure::write(&path, e))?;
        println!("wrote {}", path.display());
    }
    if drift.is_empty() {
        if check {
            println!("schemas in {} are up to date", out.display());
        }
        Ok(Exit::Success)
    } else {
        eprintln!(
            "cylrun: schemas differ from the types: {}\nrun `cylrun schema --out {}` and commit the result",
            drift.join(", "),
            out.display()
        );
        Ok(Exit::TargetFailed)
    }
}
