//! The report assembled from the stages' typed values.

use super::evidence::{TargetEvidence, Verified, Visit, VisitEnd};
use super::types::{Outcome, Report, StageTimings, TargetBase, TargetReport};

/// One target's record from what the stages produced.
pub fn target_report(e: TargetEvidence) -> TargetReport {
    let timings = timings(&e);
    let mut report = TargetReport {
        id: e.id,
        outcome: Outcome::NoFeasibleView,
        reason: None,
        cavity: e.cavity,
        target_base: e.truth_base.unwrap_or(TargetBase {
            opening_m: [f64::NAN; 3],
            axis: [f64::NAN; 3],
        }),
        truth_base: e.truth_base,
        perception: e.perception,
        perception_set_aside: e.perception_set_aside,
        second_look: e.second_look,
        thresholds: e.thresholds,
        start_joints_rad: e.measured_start_rad,
        search: None,
        violated: Vec::new(),
        best_infeasible: None,
        candidates: Vec::new(),
        executed: None,
        verification: None,
        verification_perceived: None,
        final_image: e.final_image,
        reading: e.reading,
        timings_s: timings,
    };
    if let Some(failed) = e.source_failure {
        report.outcome = failed.outcome;
        report.reason = Some(failed.reason);
        return report;
    }
    let Some(visit) = e.visit else {
        return report;
    };
    report.target_base = visit.target;
    report.start_joints_rad = visit.start_joints_rad;
    report.search = Some(visit.search);
    report.candidates = visit.candidates;
    let reason = visit.end.reason();
    let (outcome, reason) = match (visit.end, e.verified) {
        (VisitEnd::NoFeasibleView { violated, best }, _) => {
            report.violated = violated;
            report.best_infeasible = Some(best);
            (Outcome::NoFeasibleView, reason)
        }
        (VisitEnd::PlanningFailed { .. }, _) => (Outcome::PlanningFailed, reason),
        (VisitEnd::DispatchFailed { .. }, _) => (Outcome::DispatchFailed, reason),
        (VisitEnd::ExecutionFailed { motion, .. }, _) => {
            report.executed = Some(motion);
            (Outcome::ExecutionFailed, reason)
        }
        (VisitEnd::Executed(motion), None) => {
            report.executed = Some(motion);
            (
                Outcome::ExecutionFailed,
                Some("executed, but never verified".to_owned()),
            )
        }
        (VisitEnd::Executed(motion), Some(verified)) => {
            report.executed = Some(motion);
            verdict(&mut report, verified)
        }
    };
    report.outcome = outcome;
    report.reason = reason;
    report
}

/// Success or why not, from the verification.
fn verdict(report: &mut TargetReport, verified: Verified) -> (Outcome, Option<String>) {
    let v = verified.verification;
    let unread = report
        .thresholds
        .read_gap_m
        .map(|gap| match &report.reading {
            Some(r) => r.unmet(gap),
            None => Some("no image was taken at the executed state to read".to_owned()),
        });
    let result = if v.success {
        match unread.flatten() {
            None => (Outcome::Success, None),
            Some(why) => (Outcome::ReadFailed, Some(why)),
        }
    } else if let Some(a) = v.acuity.as_ref().filter(|a| v.in_region && !a.readable) {
        (
            Outcome::VerificationFailed,
            Some(format!(
                "the acuity model: the {} mm gap spans {:.1} px (needs {:.1}), its ring {:.1} mm from wholly seen",
                a.gap_m * 1e3,
                a.pixels,
                a.pixels_required,
                a.ring_outside_m * 1e3
            )),
        )
    } else if v.in_region {
        let c = &report.thresholds;
        let which = match c.visibility_model {
            crate::observe::VisibilityModel::Aperture => "visibility",
            crate::observe::VisibilityModel::InImage => "visibility inside the image",
        };
        (
            Outcome::VerificationFailed,
            Some(format!(
                "{which} {:.1} % is below V_min {:.1} %",
                c.deciding_visibility(v.visibility, v.visibility_in_image) * 100.0,
                c.visibility_min * 100.0
            )),
        )
    } else {
        (
            Outcome::VerificationFailed,
            Some("the measured state is outside the observation region".to_owned()),
        )
    };
    report.target_base = verified.target;
    report.verification = Some(v);
    report.verification_perceived = verified.perceived;
    result
}

/// The time per stage, summed over every visit.
fn timings(e: &TargetEvidence) -> StageTimings {
    let mut t = StageTimings {
        source: e.source_s,
        verify: e.verified.as_ref().map_or(0.0, |v| v.verify_s),
        read: e.reading.as_ref().map_or(0.0, |r| r.read_s),
        total: e.total_s,
        ..StageTimings::default()
    };
    let visits = e.set_aside.iter().chain(e.visit.as_ref());
    for v in visits {
        t.search += v.timings.search;
        t.refine += v.timings.refine;
        t.plan += v.timings.plan;
        t.execute += v.timings.execute;
    }
    t
}

/// Brings the report's `complete` flag and summary up to date with its targets.
pub fn summarize(report: &mut Report, complete: bool, wall_s: f64) {
    report.complete = complete;
    let s = &mut report.summary;
    s.finished = report.targets.len();
    s.succeeded = report
        .targets
        .iter()
        .filter(|t| t.outcome == Outcome::Success)
        .count();
    s.outcomes.clear();
    for t in &report.targets {
        *s.outcomes.entry(t.outcome).or_default() += 1;
    }
    s.wall_s = wall_s;
}

impl Visit {
    /// The measured end state, when the platform answered with one.
    pub fn end_state(&self) -> Option<Vec<f64>> {
        self.end
            .motion()
            .map(|m| m.achieved_joints_rad.clone())
            .filter(|q| !q.is_empty())
    }
}
