//! The perception benchmark's tables: per method and tilt bucket, per method and degradation,
//! and the headline: clean masks at tilt ≥ 15°.

use serde::{Deserialize, Serialize};

use super::{Degradation, Method, PerceptionRun, Record};
use crate::robot::Response;

/// Tilt buckets, deg: [lo, hi).
pub const TILTS: [(f64, f64); 3] = [(0.0, 15.0), (15.0, 30.0), (30.0, 50.1)];

/// One line of a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The method.
    pub method: Method,
    /// The group: a tilt bucket (`15–30°`) or a degradation.
    pub group: String,
    /// Views in the group.
    pub views: usize,
    /// Views without an estimate.
    pub failures: usize,
    /// Median and 90th percentile of the centre error, mm.
    pub centre_mm: (f64, f64),
    /// Median of the signed centre error along the viewing ray (positive: too far), mm.
    pub along_ray_mm: f64,
    /// Median and 90th percentile of the axis error, deg.
    pub axis_deg: (f64, f64),
    /// Estimates with the right sign, %.
    pub sign_pct: f64,
    /// Median runtime per image, ms.
    pub runtime_ms: f64,
}

fn quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let i = ((values.len() - 1) as f64 * q).round() as usize;
    values[i]
}

fn row(method: Method, group: String, records: &[&Record]) -> Row {
    let ok: Vec<&&Record> = records.iter().filter(|r| r.failure.is_none()).collect();
    let mut centre: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.centre_error_m)
        .map(|v| v * 1e3)
        .collect();
    let mut axis: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.axis_error_rad)
        .map(f64::to_degrees)
        .collect();
    let mut along: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.along_ray_error_m)
        .map(|v| v * 1e3)
        .collect();
    let mut runtime: Vec<f64> = records.iter().map(|r| r.runtime_s * 1e3).collect();
    let signs = ok.iter().filter(|r| r.sign_correct == Some(true)).count();
    Row {
        method,
        group,
        views: records.len(),
        failures: records.len() - ok.len(),
        centre_mm: (quantile(&mut centre, 0.5), quantile(&mut centre, 0.9)),
        along_ray_mm: quantile(&mut along, 0.5),
        axis_deg: (quantile(&mut axis, 0.5), quantile(&mut axis, 0.9)),
        sign_pct: if ok.is_empty() {
            f64::NAN
        } else {
            100.0 * signs as f64 / ok.len() as f64
        },
        runtime_ms: quantile(&mut runtime, 0.5),
    }
}

/// The tilt at and above which the headline is taken, deg.
pub const HEADLINE_TILT_DEG: f64 = 15.0;

/// The headline: per method, the clean views at tilt ≥ 15° (none without clean views).
pub fn headline(records: &[Record]) -> Vec<Row> {
    let clean =
        |r: &&Record| r.degradation == Degradation::Clean && r.tilt_deg >= HEADLINE_TILT_DEG;
    if !records.iter().any(|r| clean(&r)) {
        return Vec::new();
    }
    Method::ALL
        .iter()
        .map(|&method| {
            let group: Vec<&Record> = records
                .iter()
                .filter(|r| r.method == method)
                .filter(clean)
                .collect();
            row(method, format!("clean, ≥ {HEADLINE_TILT_DEG:.0}°"), &group)
        })
        .collect()
}

/// The rows: every method by tilt bucket then overall, then by degradation.
pub fn rows(records: &[Record]) -> (Vec<Row>, Vec<Row>) {
    let mut by_tilt = Vec::new();
    let mut by_degradation = Vec::new();
    for method in Method::ALL {
        let mine: Vec<&Record> = records.iter().filter(|r| r.method == method).collect();
        for (lo, hi) in TILTS {
            let group: Vec<&Record> = mine
                .iter()
                .copied()
                .filter(|r| r.tilt_deg >= lo && r.tilt_deg < hi)
                .collect();
            by_tilt.push(row(method, format!("{lo:.0}–{:.0}°", hi.floor()), &group));
        }
        by_tilt.push(row(method, "all".to_owned(), &mine));
        for d in Degradation::ALL {
            let group: Vec<&Record> = mine
                .iter()
                .copied()
                .filter(|r| r.degradation == d)
                .collect();
            if !group.is_empty() {
                by_degradation.push(row(method, d.name().to_owned(), &group));
            }
        }
    }
    (by_tilt, by_degradation)
}

fn table(rows: &[Row], what: &str) -> String {
    let mut out = format!(
        "| method | {what} | views | failed | centre median / p90 (mm) | along ray, median (mm) | axis median / p90 (°) | sign ok (%) | ms / image |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.1} / {:.1} | {:+.2} | {:.2} / {:.2} | {:.0} | {:.1} |\n",
            r.method.name(),
            r.group,
            r.views,
            r.failures,
            r.centre_mm.0,
            r.centre_mm.1,
            r.along_ray_mm,
            r.axis_deg.0,
            r.axis_deg.1,
            r.sign_pct,
            r.runtime_ms
        ));
    }
    out
}

/// The camera's image formation in words.
pub fn camera_line(run: &PerceptionRun<'_>) -> String {
    let s = run.camera.sensor;
    let response = match run.camera.response {
        Response::Srgb => "sRGB".to_owned(),
        Response::Linear => "linear".to_owned(),
        Response::Gamma(g) => format!("gamma {g}"),
    };
    format!(
        "{n} × {n} rays per pixel, optical blur σ {:.2} px, {response} response, noise σ {:.1} grey levels",
        s.blur_px,
        s.noise,
        n = s.supersampling
    )
}

/// The tables as Markdown: the headline (when there are clean views), by tilt, by degradation.
pub fn markdown(records: &[Record], run: &PerceptionRun<'_>) -> String {
    let (by_tilt, by_degradation) = rows(records);
    let names: Vec<&str> = by_degradation
        .iter()
        .filter(|r| r.method == Method::Cylrun)
        .map(|r| r.group.as_str())
        .collect();
    let top = headline(records);
    let headline = if top.is_empty() {
        String::new()
    } else {
        format!(
            "Clean masks at tilt ≥ {HEADLINE_TILT_DEG:.0}° (the opening's centre along the viewing ray: positive = estimated too far):\n\n{}\n",
            table(&top, "set")
        )
    };
    format!(
        "Perception on {} rendered views (seed {}{}): depth 0.40–0.70 m, tilt 0–50° off the viewing ray; camera: {}; degradations in turn: {}.\n\n{headline}{}\n{}\n{}",
        run.n,
        run.seed,
        run.split
            .map_or_else(String::new, |s| format!(", split {}", s.name())),
        camera_line(run),
        names.join(", "),
        table(&by_tilt, "tilt"),
        table(&by_degradation, "degradation"),
        super::robustness::markdown(records, run.confidence_min)
    )
}
