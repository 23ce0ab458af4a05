//! The summary table printed at the end of a run.

use std::fmt::Write;

use super::perception::PerceptionRecord;
use super::types::{LookDecision, Report};

/// The table: one line per target, then the totals.
pub fn summary_table(report: &Report) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<14} {:<20} {:>4} {:>7} {:>7} {:>7} {:>6} {:>8}",
        "target", "outcome", "rank", "axis°", "lat mm", "d mm", "V %", "time ms"
    );
    for t in &report.targets {
        let rank = t
            .executed
            .as_ref()
            .map_or("-".to_owned(), |e| e.rank.to_string());
        let (axis, lat, d, v) = t.verification.as_ref().map_or(
            (
                "-".to_owned(),
                "-".to_owned(),
                "-".to_owned(),
                "-".to_owned(),
            ),
            |v| {
                (
                    format!("{:.2}", v.axis_error_rad.to_degrees()),
                    format!("{:.2}", v.lateral_error_m * 1e3),
                    format!("{:.1}", v.axial_distance_m * 1e3),
                    format!("{:.1}", v.visibility * 100.0),
                )
            },
        );
        let _ = writeln!(
            out,
            "{:<14} {:<20} {:>4} {:>7} {:>7} {:>7} {:>6} {:>8.1}",
            t.id,
            t.outcome.name(),
            rank,
            axis,
            lat,
            d,
            v,
            t.timings_s.total * 1e3
        );
        if let Some(reason) = &t.reason {
            let _ = writeln!(out, "{:<14} ↳ {reason}", "");
        }
    }
    out.push_str(&perception_lines(report));
    out.push_str(&reading_lines(report));
    let _ = writeln!(
        out,
        "{}/{} verified in {:.2} s",
        report.summary.succeeded, report.summary.targets, report.summary.wall_s
    );
    out
}

/// "1.0 mm 0.8°": a perception record's error against the truth, when the truth is known.
fn error_of(p: &PerceptionRecord) -> Option<String> {
    Some(format!(
        "{:.1} mm {:.1}°",
        p.centre_error_m? * 1e3,
        p.axis_error_rad?.to_degrees()
    ))
}

/// Perception error against the truth (simulation), per perceived target: at the survey, then
/// at the second look and what it decided.
fn perception_lines(report: &Report) -> String {
    let mut out = String::new();
    for t in &report.targets {
        let Some(first) = t.perception.as_ref().and_then(error_of) else {
            continue;
        };
        if out.is_empty() {
            out.push_str("perception error vs truth (centre, axis):\n");
        }
        let second = t.second_look.as_ref().map_or(String::new(), |s| {
            let decision = match s.decision {
                LookDecision::Stayed => "stayed",
                LookDecision::Moved => "moved",
                LookDecision::KeptFirst => "kept the first estimate",
                LookDecision::StayedUnsolved => "stayed (re-solve failed)",
            };
            let error = error_of(&s.perception).unwrap_or_else(|| "failed".to_owned());
            format!(" → second look {error}, {decision}")
        });
        let _ = writeln!(
            out,
            "  {:<12} {} {first}{second}",
            t.id,
            t.perception.as_ref().map_or("", |p| p.posture.as_str())
        );
    }
    out
}

/// What each target's bottom read, e.g. `pipe_3  success  read 3 mm ↑ 2 mm ← (1 mm
/// unreadable)`: with a truth, the chart's optotypes in order (✗ after a wrong reading).
fn reading_lines(report: &Report) -> String {
    let mut out = String::new();
    for t in &report.targets {
        let Some(reading) = &t.reading else {
            continue;
        };
        if out.is_empty() {
            out.push_str("chart at the bottom (gap: direction; with a truth, its optotypes):\n");
        }
        let _ = writeln!(
            out,
            "  {:<12} {:<12} {}",
            t.id,
            t.outcome.name(),
            reading.summary()
        );
    }
    out
}
