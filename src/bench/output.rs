//! The benchmark's outputs: `bench.md` (Table I and the rest, also printed), `bench.json`,
//! `bench.csv` (one row per strategy × configuration), `bench.html` (with SVG plots of success
//! against depth and tilt).

use std::fmt::Write;
use std::path::Path;

use serde::Serialize;

use super::aggregate::{Row, success_by_bin};
use super::ceiling::{Gap, Unsolved};
use super::generate::TargetsFile;
use super::run::BenchRun;
use super::run::InvalidConfiguration;
use super::strategies::Strategy;
use super::survey::SurveyMasks;
use super::trial::{Stage, TrialRecord};
use crate::report::write_atomic;

/// The median viewpoint-stage time cylrun's row is held to, ms (issue #14).
pub const VIEWPOINT_BUDGET_MS: f64 = 3.0;

/// Depth bin edges, m.
pub const DEPTH_EDGES: [f64; 3] = [0.5, 0.6, 0.7];
/// Tilt bin edges, deg.
pub const TILT_EDGES_DEG: [f64; 5] = [10.0, 20.0, 30.0, 40.0, 50.0];

/// Everything `bench.json` holds.
#[derive(Serialize)]
pub struct BenchOutput<'a> {
    /// cylrun version.
    pub cylrun_version: &'static str,
    /// The spec.
    pub spec: String,
    /// The spec's SHA-256.
    pub spec_sha256: String,
    /// Where configurations came from.
    pub configurations_from: String,
    /// q0, rad.
    pub q0: &'a [f64],
    /// Number of configurations.
    pub configurations: usize,
    /// Worker threads.
    pub jobs: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// The bench seeds run (several with `--repeat`; ids are then prefixed `s<seed>/`).
    pub seeds: &'a [u64],
    /// Where the survey's masks came from, when the targets were perceived (`--perception`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub perception: Option<SurveyMasks>,
    /// One row per strategy.
    pub rows: &'a [Row],
    /// One record per strategy × configuration.
    pub trials: &'a [TrialRecord],
    /// Configurations of a targets file that are not physically valid (`invalid_configuration`).
    pub invalid_configurations: &'a [InvalidConfiguration],
    /// Generated draws rejected as physically invalid.
    pub rejected_draws: usize,
    /// The configurations run, as a targets file (`targets.json`: `--targets` replays them).
    #[serde(skip)]
    pub targets: TargetsFile,
    /// Each method against the collision-aware oracle.
    pub gaps: &'a [Gap],
    /// Configurations no method solves, and why.
    pub unsolved: &'a [Unsolved],
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_owned(), |x| format!("{x:.digits$}"))
}

/// Table I and the breakdowns, as Markdown.
pub fn markdown(rows: &[Row], records: &[TrialRecord], n: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| Method | Pos. (mm) | Ang. (deg) | Visible (%) | Success (/{n}) | 95 % CI (%) | Executed |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let [lo, hi] = r.success_ci_pct;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {lo:.0}–{hi:.0} | {} |",
            r.label,
            opt(r.position_error_mm, 1),
            opt(r.angular_error_deg, 2),
            opt(r.visibility_pct, 2),
            r.successes,
            r.executed
        );
    }
    if rows.iter().any(|r| r.label == Strategy::Oracle.label()) {
        let _ = writeln!(
            out,
            "\nThe collision-aware oracle is a sampled estimate of the ceiling (cylrun's objective with thousands of seeds over the whole joint range, every distinct feasible collision-free state tried in turn through planning, execution and verification): at least that many configurations admit a view that executes and verifies; it bounds no method."
        );
    }
    let _ = writeln!(out, "\nWhere the trials stopped:\n");
    // The perceived-only stages show when the targets were perceived.
    let perceived = records.iter().any(|r| r.survey.is_some());
    let names: Vec<&str> = (Stage::ALL.iter())
        .filter(|s| perceived || !s.perceived_only())
        .map(|s| s.name())
        .collect();
    let _ = writeln!(out, "| Method | {} |", names.join(" | "));
    let _ = writeln!(out, "|---|{}", "---:|".repeat(names.len()));
    for r in rows {
        let counts: Vec<String> = names
            .iter()
            .map(|s| r.stages.get(*s).copied().unwrap_or(0).to_string())
            .collect();
        let _ = writeln!(out, "| {} | {} |", r.label, counts.join(" | "));
    }
    let _ = writeln!(out, "\nRuntime per trial, ms (median / p90 / max):\n");
    let _ = writeln!(out, "| Method | viewpoints | planning | whole trial |");
    let _ = writeln!(out, "|---|---:|---:|---:|");
    for r in rows {
        let s =
            |x: &super::aggregate::Spread| format!("{:.2} / {:.2} / {:.2}", x.median, x.p90, x.max);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.label,
            s(&r.viewpoint_ms),
            s(&r.plan_ms),
            s(&r.total_ms)
        );
    }
    if let Some(r) = rows.iter().find(|r| r.strategy == Strategy::Cylrun) {
        let within = if r.viewpoint_ms.median <= VIEWPOINT_BUDGET_MS {
            "within"
        } else {
            "over"
        };
        let _ = writeln!(
            out,
            "\ncylrun's viewpoint stage: median {:.2} ms per target, {within} the {VIEWPOINT_BUDGET_MS} ms budget (per-target latency is `--jobs 1`: each search then has every core).",
            r.viewpoint_ms.median
        );
    }
    let has_bins = records.iter().any(|r| r.depth_m.is_some());
    if has_bins {
        let _ = writeln!(
            out,
            "\nSuccess by depth (m) and by tilt (deg), successes/trials:\n"
        );
        let depth_labels = ["0.40–0.50", "0.50–0.60", "0.60–0.70"];
        let tilt_labels = ["0–10", "10–20", "20–30", "30–40", "40–50"];
        let _ = writeln!(
            out,
            "| Method | {} | {} |",
            depth_labels.join(" | "),
            tilt_labels.join(" | ")
        );
        let _ = writeln!(
            out,
            "|---|{}",
            "---:|".repeat(depth_labels.len() + tilt_labels.len())
        );
        for r in rows {
            let depth = success_by_bin(records, r.strategy, |t| t.depth_m, &DEPTH_EDGES);
            let tilt = success_by_bin(
                records,
                r.strategy,
                |t| t.tilt_rad.map(f64::to_degrees),
                &TILT_EDGES_DEG,
            );
            let cells: Vec<String> = depth
                .iter()
                .chain(&tilt)
                .map(|(s, n)| format!("{s}/{n}"))
                .collect();
            let _ = writeln!(out, "| {} | {} |", r.label, cells.join(" | "));
        }
    }
    out
}

/// Successes per seed of a repeated run, with the pooled rate's Wilson 95 % interval; empty
/// for one seed.
pub fn per_seed(run: &BenchRun, strategies: &[Strategy]) -> String {
    if run.seeds.len() < 2 {
        return String::new();
    }
    let mut out =
        String::from("\nSuccesses per bench seed (configurations valid at that seed):\n\n");
    let heads: Vec<String> = run.seeds.iter().map(|s| format!("seed {s}")).collect();
    let _ = writeln!(
        out,
        "| Method | {} | pooled | 95 % CI (%) |",
        heads.join(" | ")
    );
    let _ = writeln!(out, "|---|{}---:|---:|", "---:|".repeat(heads.len()));
    for row in run.rows.iter().filter(|r| strategies.contains(&r.strategy)) {
        let cells: Vec<String> = (run.seeds.iter())
            .map(|seed| {
                let prefix = format!("s{seed}/");
                let mine = (run.records.iter())
                    .filter(|r| r.strategy == row.strategy && r.configuration.starts_with(&prefix));
                let (k, n) = mine.fold((0, 0), |(k, n), r| {
                    (k + usize::from(r.stage == Stage::Success), n + 1)
                });
                format!("{k}/{n}")
            })
            .collect();
        let [lo, hi] = row.success_ci_pct;
        let _ = writeln!(
            out,
            "| {} | {} | {}/{} | {lo:.1}–{hi:.1} |",
            row.label,
            cells.join(" | "),
            row.successes,
            row.trials
        );
    }
    out
}

/// One CSV row per trial.
pub fn csv(records: &[TrialRecord]) -> String {
    let mut out = String::from(
        "strategy,configuration,depth_m,tilt_rad,stage,candidates,executed_rank,position_error_m,angular_error_rad,visibility,axis_error_rad,lateral_error_m,axial_distance_m,viewpoint_s,plan_s,execute_s,verify_s,total_s\n",
    );
    let f = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for r in records {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.strategy.name(),
            r.configuration,
            f(r.depth_m),
            f(r.tilt_rad),
            r.stage.name(),
            r.candidates,
            r.executed_rank.map_or(String::new(), |k| k.to_string()),
            f(r.position_error_m),
            f(r.angular_error_rad),
            f(r.visibility),
            f(r.axis_error_rad),
            f(r.lateral_error_m),
            f(r.axial_distance_m),
            r.viewpoint_s,
            r.plan_s,
            r.execute_s,
            r.verify_s,
            r.total_s
        );
    }
    out
}

const COLOURS: [&str; 6] = [
    "#9aa0a6", "#d97706", "#7c3aed", "#1a5fb4", "#2a8a3e", "#111",
];

/// A line plot of success rate per bin, one line per strategy.
fn plot(
    records: &[TrialRecord],
    rows: &[Row],
    title: &str,
    labels: &[&str],
    value: &dyn Fn(&TrialRecord) -> Option<f64>,
    edges: &[f64],
) -> String {
    let (w, h, left, bottom) = (460.0, 240.0, 40.0, 30.0);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\"><text x=\"{left}\" y=\"14\" font-size=\"12\">{title}</text>"
    );
    let x = |i: usize| left + (i as f64 + 0.5) * (w - left - 10.0) / labels.len() as f64;
    let y = |rate: f64| (h - bottom) - rate * (h - bottom - 24.0);
    for k in 0..=4 {
        let r = f64::from(k) / 4.0;
        let yr = y(r);
        let _ = write!(
            svg,
            "<line x1=\"{left}\" x2=\"{}\" y1=\"{yr:.1}\" y2=\"{yr:.1}\" stroke=\"#eee\"/><text x=\"4\" y=\"{:.1}\" font-size=\"10\">{:.0}%</text>",
            w - 10.0,
            yr + 3.0,
            r * 100.0
        );
    }
    for (i, l) in labels.iter().enumerate() {
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\" text-anchor=\"middle\">{l}</text>",
            x(i),
            h - 10.0
        );
    }
    for (k, r) in rows.iter().enumerate() {
        let bins = success_by_bin(records, r.strategy, value, edges);
        let points: Vec<String> = bins
            .iter()
            .enumerate()
            .filter(|(_, (_, n))| *n > 0)
            .map(|(i, (s, n))| format!("{:.1},{:.1}", x(i), y(*s as f64 / *n as f64)))
            .collect();
        let colour = COLOURS[k % COLOURS.len()];
        let _ = write!(
            svg,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"/>",
            points.join(" ")
        );
    }
    svg.push_str("</svg>");
    svg
}

/// The HTML page: the tables and two plots.
pub fn html(markdown_text: &str, rows: &[Row], records: &[TrialRecord]) -> String {
    let mut legend = String::new();
    for (k, r) in rows.iter().enumerate() {
        let _ = write!(
            legend,
            "<span style=\"color:{}\">■</span> {} &nbsp; ",
            COLOURS[k % COLOURS.len()],
            r.label
        );
    }
    let depth = plot(
        records,
        rows,
        "success vs depth (m)",
        &["0.40–0.50", "0.50–0.60", "0.60–0.70"],
        &|t| t.depth_m,
        &DEPTH_EDGES,
    );
    let tilt = plot(
        records,
        rows,
        "success vs tilt (deg)",
        &["0–10", "10–20", "20–30", "30–40", "40–50"],
        &|t| t.tilt_rad.map(f64::to_degrees),
        &TILT_EDGES_DEG,
    );
    let tables: String = markdown_text
        .split("\n\n")
        .map(|block| {
            let lines: Vec<&str> = block
                .lines()
                .filter(|l| l.starts_with('|') && !l.starts_with("|---"))
                .collect();
            if lines.is_empty() {
                return format!("<p>{}</p>", block.trim());
            }
            let mut t = String::from("<table>");
            for (i, l) in lines.iter().enumerate() {
                let tag = if i == 0 { "th" } else { "td" };
                let cells: String = l
                    .trim_matches('|')
                    .split('|')
                    .map(|c| format!("<{tag}>{}</{tag}>", c.trim()))
                    .collect();
                let _ = write!(t, "<tr>{cells}</tr>");
            }
            t.push_str("</table>");
            t
        })
        .collect();
    format!(
        "<!doctype html><html lang=en><meta charset=utf-8><title>cylrun bench</title><style>body{{font:14px system-ui,sans-serif;margin:2em auto;max-width:1000px}}td,th{{padding:.2em .6em;border-bottom:1px solid #eee;text-align:right}}td:first-child,th:first-child{{text-align:left}}table{{border-collapse:collapse;margin:.5em 0 1.5em}}</style><body><h1>Viewpoint strategies</h1>{tables}<p>{legend}</p>{depth}{tilt}</body></html>\n"
    )
}

/// Writes the four files and `targets.json` into `dir`.
///
/// # Errors
/// The first I/O error.
pub fn write_all(dir: &Path, output: &BenchOutput<'_>, markdown_text: &str) -> std::io::Result<()> {
    write_atomic(&dir.join("bench.md"), markdown_text.as_bytes())?;
    let json = serde_json::to_vec_pretty(output).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("bench.json"), &json)?;
    write_atomic(&dir.join("bench.csv"), csv(output.trials).as_bytes())?;
    let targets = serde_json::to_vec_pretty(&output.targets).map_err(std::io::Error::other)?;
    write_atomic(&dir.join("targets.json"), &targets)?;
    write_atomic(
        &dir.join("bench.html"),
        html(markdown_text, output.rows, output.trials).as_bytes(),
    )
}
