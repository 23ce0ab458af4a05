//! `cylrun SPEC`: the main job, with a progress display and the summary table.

use std::path::{Path, PathBuf};

use super::{Exit, Failure};
use crate::dispatch::{DispatchOverrides, connect};
use crate::mission::load_mission;
use crate::pipeline::{Event, RunOptions, new_run_id, run_mission};
use crate::report::summary_table;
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
        (None, Event::Stage(_)) => {}
    }
}

/// Runs the mission at `spec`, writing the report to `out` (default `reports/<mission>/`).
pub fn run(
    spec: &Path,
    out: Option<&Path>,
    overrides: &DispatchOverrides,
) -> Result<Exit, Failure> {
    let mission = load_mission(spec).map_err(Failure::spec)?;
    let out_dir: PathBuf = out.map_or_else(
        || Path::new("reports").join(&mission.name),
        Path::to_path_buf,
    );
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
    println!(
        "report: {} and {}",
        out_dir.join("report.json").display(),
        out_dir.join("report.html").display()
    );
    Ok(Exit::of_report(&report))
}
