//! `cylrun SPEC`: the main job, with a progress display and the summary table.

use std::path::{Path, PathBuf};

use super::{Exit, Failure};
use crate::dispatch::{DispatchFailure, DispatchOverrides, connect};
use crate::mission::{Mission, MissionSet, load_missions};
use crate::pipeline::{
    Connected, Event, FleetRunOptions, RunOptions, new_run_id, run_mission, run_missions,
};
use crate::report::{fleet_summary_table, summary_table};
use crate::sim::SimulatedArm;

/// A progress display: a bar on a terminal, plain lines otherwise.
fn progress(targets: usize) -> impl FnMut(Event) {
    let bar = super::progress::bar(targets as u64, "{spinner} [{pos}/{len}] {msg}");
    let mut current = String::new();
    move |event| match (&bar, event) {
        (Some(bar), Event::Survey) => bar.set_message("moving to the survey posture"),
        (Some(bar), Event::Capture(p)) => bar.set_message(format!("capturing at `{p}`")),
        (Some(bar), Event::TargetStarted(_, _, id)) => {
            current = id;
            bar.set_message(current.clone());
        }
        (Some(bar), Event::Stage(stage)) => bar.set_message(format!("{current}: {stage}")),
        (Some(bar), Event::TargetDone(id, outcome)) => {
            bar.inc(1);
            bar.println(format!("{id}: {}", outcome.name()));
            if bar.position() == bar.length().unwrap_or(0) {
                bar.finish_and_clear();
            }
        }
        (None, Event::Survey) => eprintln!("moving to the survey posture"),
        (None, Event::Capture(p)) => eprintln!("capturing at `{p}`"),
        (None, Event::TargetStarted(i, n, id)) => eprintln!("[{}/{n}] {id}", i + 1),
        (None, Event::TargetDone(id, outcome)) => eprintln!("[done] {id}: {}", outcome.name()),
        (None, Event::Stage(_)) | (_, Event::Reported(_)) => {}
    }
}

/// Runs the mission at `spec`, writing the report to `out` (default `reports/<mission>/`).
pub fn run(
    spec: &Path,
    out: Option<&Path>,
    overrides: &DispatchOverrides,
) -> Result<Exit, Failure> {
    let mut set = load_missions(spec).map_err(Failure::spec)?;
    let out_dir: PathBuf =
        out.map_or_else(|| Path::new("reports").join(&set.name), Path::to_path_buf);
    if set.spans_platforms {
        return run_fleet(&set, out_dir, overrides);
    }
    let mission = set.missions.remove(0);
    let embedded = || Box::new(SimulatedArm::for_mission(&mission)) as _;
    let platform = &mission.platform.name;
    let mut link = connect(&mission.dispatch, platform, overrides, embedded)?;
    eprintln!("{}", link.description);
    let mut display = progress(mission.targets.len());
    let options = RunOptions {
        out: Some(out_dir.clone()),
        executor: &mut link.executor,
        progress: &mut display,
        run_id: new_run_id(),
    };
    let report = run_mission(&mission, options)?;
    print!("{}", summary_table(&report));
    print_paths(&out_dir);
    Ok(Exit::of_outcomes(report.targets.iter().map(|t| t.outcome)))
}

/// Runs a mission that spans platforms: every platform at once, one report.
fn run_fleet(
    set: &MissionSet,
    out_dir: PathBuf,
    overrides: &DispatchOverrides,
) -> Result<Exit, Failure> {
    let reach = |m: &Mission| -> Result<Connected, DispatchFailure> {
        let embedded = || Box::new(SimulatedArm::for_mission(m)) as _;
        let link = connect(&m.dispatch, &m.platform.name, overrides, embedded).map_err(|e| {
            DispatchFailure {
                message: e.to_string(),
            }
        })?;
        eprintln!("{}: {}", m.platform.name, link.description);
        Ok(Connected {
            description: link.description.clone(),
            executor: Box::new(link),
        })
    };
    let targets = set.missions.iter().map(|m| m.targets.len()).sum();
    let mut display = progress(targets);
    let mut labelled = |platform: &str, event: Event| {
        display(match event {
            Event::TargetStarted(i, n, id) => {
                Event::TargetStarted(i, n, format!("{platform}/{id}"))
            }
            Event::TargetDone(id, outcome) => {
                Event::TargetDone(format!("{platform}/{id}"), outcome)
            }
            Event::Capture(posture) => Event::Capture(format!("{platform}/{posture}")),
            other => other,
        });
    };
    let options = FleetRunOptions {
        out: Some(out_dir.clone()),
        connect: &reach,
        progress: &mut labelled,
        run_id: new_run_id(),
    };
    let report = run_missions(set, options)?;
    for section in &report.platforms {
        if section.dispatch.starts_with("unreachable") {
            eprintln!("{}: {}", section.platform, section.dispatch);
        }
    }
    print!("{}", fleet_summary_table(&report));
    print_paths(&out_dir);
    Ok(Exit::of_outcomes(report.outcomes()))
}

fn print_paths(out_dir: &Path) {
    println!(
        "report: {} and {}",
        out_dir.join("report.json").display(),
        out_dir.join("report.html").display()
    );
}
