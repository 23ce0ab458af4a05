//! The summary table printed at the end of a run.

use std::fmt::Write;

use super::types::Report;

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
    let _ = writeln!(
        out,
        "{}/{} verified in {:.2} s",
        report.summary.succeeded, report.summary.targets, report.summary.wall_s
    );
    out
}
