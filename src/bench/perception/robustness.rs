//! How perception fails: per degradation set the error's tail (median, p90, p99, max), the
//! gross errors (centre > 20 mm or axis > 10°) and those among them the estimate was confident
//! about; and the reliability of the confidence — the error per confidence bin.

use serde::{Deserialize, Serialize};

use super::{Degradation, Method, Record};

/// A centre error beyond this is gross, m.
pub const GROSS_CENTRE_M: f64 = 0.020;
/// An axis error beyond this is gross, deg.
pub const GROSS_AXIS_DEG: f64 = 10.0;

/// Whether a record's estimate is grossly wrong.
pub fn gross(r: &Record) -> bool {
    r.centre_error_m.is_some_and(|c| c > GROSS_CENTRE_M)
        || r.axis_error_rad
            .is_some_and(|a| a.to_degrees() > GROSS_AXIS_DEG)
}

/// One degradation set's tail.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tail {
    /// The method.
    pub method: Method,
    /// The degradation.
    pub degradation: Degradation,
    /// Views.
    pub views: usize,
    /// Views without an estimate.
    pub failures: usize,
    /// Centre error median, p90, p99 and max, mm.
    pub centre_mm: [f64; 4],
    /// Gross errors.
    pub gross: usize,
    /// Gross errors with a confidence of at least the threshold.
    pub confident_gross: usize,
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn centre_mm(records: &[&Record]) -> Vec<f64> {
    let mut v: Vec<f64> = records
        .iter()
        .filter_map(|r| r.centre_error_m)
        .map(|c| c * 1e3)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The tails of the cylrun methods, per degradation present.
pub fn tails(records: &[Record], confidence_min: f64) -> Vec<Tail> {
    let mut out = Vec::new();
    for method in [Method::Cylrun, Method::CylrunUndecoded] {
        for degradation in Degradation::ALL {
            let group: Vec<&Record> = records
                .iter()
                .filter(|r| r.method == method && r.degradation == degradation)
                .collect();
            if group.is_empty() {
                continue;
            }
            let c = centre_mm(&group);
            let bad: Vec<&&Record> = group.iter().filter(|r| gross(r)).collect();
            out.push(Tail {
                method,
                degradation,
                views: group.len(),
                failures: group.iter().filter(|r| r.failure.is_some()).count(),
                centre_mm: [0.5, 0.9, 0.99, 1.0].map(|q| quantile(&c, q)),
                gross: bad.len(),
                confident_gross: bad
                    .iter()
                    .filter(|r| r.confidence.is_some_and(|k| k >= confidence_min))
                    .count(),
            });
        }
    }
    out
}

/// Confidence bins of the reliability table: [lo, hi).
pub const BINS: [(f64, f64); 5] = [(0.0, 0.2), (0.2, 0.4), (0.4, 0.6), (0.6, 0.8), (0.8, 1.01)];

/// One confidence bin of cylrun's estimates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    /// The bin, [lo, hi).
    pub confidence: (f64, f64),
    /// Estimates in it.
    pub views: usize,
    /// Centre error median, p90 and max, mm.
    pub centre_mm: [f64; 3],
    /// Gross errors among them.
    pub gross: usize,
}

/// The reliability of cylrun's confidence over every view.
pub fn reliability(records: &[Record]) -> Vec<Bin> {
    BINS.iter()
        .map(|&(lo, hi)| {
            let group: Vec<&Record> = records
                .iter()
                .filter(|r| r.method == Method::Cylrun)
                .filter(|r| r.confidence.is_some_and(|k| k >= lo && k < hi))
                .collect();
            let c = centre_mm(&group);
            Bin {
                confidence: (lo, hi),
                views: group.len(),
                centre_mm: [0.5, 0.9, 1.0].map(|q| quantile(&c, q)),
                gross: group.iter().filter(|r| gross(r)).count(),
            }
        })
        .collect()
}

/// Both tables as Markdown.
pub fn markdown(records: &[Record], confidence_min: f64) -> String {
    let mut out = format!(
        "Tails: a gross error is a centre error > {:.0} mm or an axis error > {GROSS_AXIS_DEG:.0}°; a confident one has a confidence ≥ {confidence_min}.\n\n| method | degradation | views | failed | centre median / p90 / p99 / max (mm) | gross | confident gross |\n|---|---|---:|---:|---:|---:|---:|\n",
        GROSS_CENTRE_M * 1e3
    );
    for t in tails(records, confidence_min) {
        let [m, p90, p99, max] = t.centre_mm;
        out.push_str(&format!(
            "| {} | {} | {} | {} | {m:.1} / {p90:.1} / {p99:.1} / {max:.1} | {} | {} |\n",
            t.method.name(),
            t.degradation.name(),
            t.views,
            t.failures,
            t.gross,
            t.confident_gross
        ));
    }
    out.push_str("\nReliability of cylrun's confidence (every view):\n\n| confidence | views | centre median / p90 / max (mm) | gross |\n|---|---:|---:|---:|\n");
    for b in reliability(records) {
        let [m, p90, max] = b.centre_mm;
        let errors = if b.views == 0 {
            "–".to_owned()
        } else {
            format!("{m:.1} / {p90:.1} / {max:.1}")
        };
        out.push_str(&format!(
            "| {:.1}–{:.1} | {} | {errors} | {} |\n",
            b.confidence.0,
            b.confidence.1.min(1.0),
            b.views,
            b.gross
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(centre_mm: Option<f64>, axis_deg: f64, confidence: f64) -> Record {
        Record {
            view: 0,
            method: Method::Cylrun,
            tilt_deg: 20.0,
            depth_m: 0.5,
            degradation: Degradation::Combined,
            failure: centre_mm.is_none().then(|| "no ellipse".to_owned()),
            centre_error_m: centre_mm.map(|c| c * 1e-3),
            along_ray_error_m: centre_mm.map(|c| c * 1e-3),
            axis_error_rad: centre_mm.map(|_| axis_deg.to_radians()),
            sign_correct: centre_mm.map(|_| true),
            confidence: centre_mm.map(|_| confidence),
            evidence: None,
            decided_by: None,
            runtime_s: 0.0,
        }
    }

    #[test]
    fn gross_errors_are_counted_and_the_confident_ones_among_them() {
        let records = vec![
            record(Some(1.0), 1.0, 0.9),    // fine
            record(Some(25.0), 1.0, 0.9),   // gross centre, confident
            record(Some(2.0), 12.0, 0.3),   // gross axis, not confident
            record(Some(120.0), 30.0, 0.5), // gross, confident at the threshold
            record(None, 0.0, 0.0),         // failed: not an error
        ];
        let t = &tails(&records, 0.5)[0];
        assert_eq!(
            (t.views, t.failures, t.gross, t.confident_gross),
            (5, 1, 3, 2)
        );
        assert_eq!(t.centre_mm[3], 120.0, "the max");
        let bins = reliability(&records);
        let high = bins.iter().find(|b| b.confidence.0 == 0.8).expect("a bin");
        assert_eq!((high.views, high.gross), (2, 1));
        assert_eq!(bins.iter().map(|b| b.views).sum::<usize>(), 4);
    }
}
