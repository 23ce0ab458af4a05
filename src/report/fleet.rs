//! The report of a mission that spans platforms: `report.json` with a section per platform (each
//! that platform's whole [`Report`]), an index page, and per platform a folder with its own
//! `report.json`, `report.html` and images.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::summary::summary_table;
use super::svg::escape;
use super::types::{Outcome, REPORT_SCHEMA_VERSION, Report, SpecRef, Summary};
use super::write::{WriteError, json_bytes, write_atomic, write_report};

/// The report of a mission that spans platforms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FleetReport {
    /// Report format version (1).
    pub schema_version: u32,
    /// cylrun version that wrote it.
    pub cylrun_version: String,
    /// Mission name.
    pub mission: String,
    /// Mission description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The spec file and its SHA-256.
    pub spec: SpecRef,
    /// Identifies this run; each section's `run_id` is this one and the platform's name.
    pub run_id: String,
    /// When the run started, s since the Unix epoch.
    pub started_unix_s: f64,
    /// False while any platform is still running (the report is rewritten after each target).
    pub complete: bool,
    /// One section per platform, in the spec's order.
    pub platforms: Vec<PlatformSection>,
    /// Counts over every platform's targets; `wall_s` is the whole run's.
    pub summary: Summary,
}

/// One platform's part of a [`FleetReport`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlatformSection {
    /// Platform name.
    pub platform: String,
    /// The folder, relative to the report's, with this platform's own `report.json`,
    /// `report.html` and images.
    pub folder: String,
    /// How plans reached this platform, or why they could not.
    pub dispatch: String,
    /// The platform's report, as the report of a one-platform mission.
    pub report: Report,
}

impl FleetReport {
    /// The report of run `run_id` over `sections`, the mission's header taken from the first.
    pub fn new(run_id: &str, sections: Vec<PlatformSection>) -> Self {
        let first = sections.first().map(|s| &s.report);
        let header = |get: fn(&Report) -> String| first.map(get).unwrap_or_default();
        let mut report = Self {
            schema_version: REPORT_SCHEMA_VERSION,
            cylrun_version: env!("CARGO_PKG_VERSION").to_owned(),
            mission: header(|r| r.mission.clone()),
            description: first.and_then(|r| r.description.clone()),
            spec: first.map_or(
                SpecRef {
                    path: String::new(),
                    sha256: String::new(),
                },
                |r| r.spec.clone(),
            ),
            run_id: run_id.to_owned(),
            started_unix_s: first.map_or(0.0, |r| r.started_unix_s),
            complete: false,
            platforms: sections,
            summary: Summary::default(),
        };
        report.summarize(0.0);
        report
    }

    /// Recounts the summary over every section; complete when every section is.
    pub fn summarize(&mut self, wall_s: f64) {
        let mut s = Summary {
            wall_s,
            ..Summary::default()
        };
        for section in &self.platforms {
            let r = &section.report.summary;
            s.targets += r.targets;
            s.finished += r.finished;
            s.succeeded += r.succeeded;
            for (outcome, n) in &r.outcomes {
                *s.outcomes.entry(*outcome).or_default() += n;
            }
        }
        self.complete = self.platforms.iter().all(|p| p.report.complete);
        self.summary = s;
    }

    /// Every target's outcome, over all platforms.
    pub fn outcomes(&self) -> Vec<Outcome> {
        self.platforms
            .iter()
            .flat_map(|p| p.report.targets.iter().map(|t| t.outcome))
            .collect()
    }
}

/// The summary tables, one per platform, each under its platform's name.
pub fn fleet_summary_table(report: &FleetReport) -> String {
    let mut out = String::new();
    for section in &report.platforms {
        let s = &section.report.summary;
        let _ = writeln!(
            out,
            "{} ({}/{} verified)",
            section.platform, s.succeeded, s.targets
        );
        out.push_str(&summary_table(&section.report));
    }
    out
}

/// Writes `report.json` and the index page `report.html` into `dir` (each platform's section
/// writes its own folder as it goes; [`write_section`]).
///
/// # Errors
/// The first file that could not be written.
pub fn write_fleet_report(dir: &Path, report: &FleetReport) -> Result<(), WriteError> {
    let json_path = dir.join("report.json");
    let json = json_bytes(&json_path, report)?;
    for (path, bytes) in [
        (json_path, json),
        (dir.join("report.html"), fleet_page(report).into_bytes()),
    ] {
        write_atomic(&path, &bytes).map_err(|source| WriteError { path, source })?;
    }
    Ok(())
}

/// Writes a section's own report into its folder under `dir`.
///
/// # Errors
/// The first file that could not be written.
pub fn write_section(dir: &Path, section: &PlatformSection) -> Result<(), WriteError> {
    write_report(&dir.join(&section.folder), &section.report)
}

/// The index page: the mission, and per platform its counts and a link to its page.
fn fleet_page(report: &FleetReport) -> String {
    let mut rows = String::new();
    for section in &report.platforms {
        let s = &section.report.summary;
        let _ = write!(
            rows,
            "<tr><td><a href=\"{folder}/report.html\">{platform}</a></td><td>{done}/{n}</td>\
             <td>{ok}</td><td>{state}</td><td>{dispatch}</td></tr>",
            folder = escape(&section.folder),
            platform = escape(&section.platform),
            done = s.finished,
            n = s.targets,
            ok = s.succeeded,
            state = if section.report.complete {
                "complete"
            } else {
                "running"
            },
            dispatch = escape(&section.dispatch),
        );
    }
    let s = &report.summary;
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>{mission}: cylrun report</title>\
         <style>body{{font-family:sans-serif;margin:2em}}td,th{{padding:.2em 1em;text-align:left}}</style>\
         </head><body><h1>{mission}</h1><p>{description}</p>\
         <p>{ok} of {n} targets verified on {platforms} platforms{running}; run <code>{run}</code>.</p>\
         <table><tr><th>platform</th><th>finished</th><th>verified</th><th>state</th><th>dispatch</th></tr>{rows}</table>\
         </body></html>\n",
        mission = escape(&report.mission),
        description = escape(report.description.as_deref().unwrap_or("")),
        ok = s.succeeded,
        n = s.targets,
        platforms = report.platforms.len(),
        running = if report.complete { "" } else { " (running)" },
        run = escape(&report.run_id),
    )
}
