//! A mission that spans platforms: each platform's mission runs in its own thread against its
//! own executor (its targets in order, its state chained from one to the next, as
//! [`run_mission`] does), and one report with a section per platform is rewritten after every
//! target of any of them. A platform that cannot be reached, or is lost, fails its own targets
//! and no other's.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Instant;

use crate::dispatch::{DispatchFailure, Executor, Unreachable};
use crate::mission::{Mission, MissionSet};
use crate::report::{FleetReport, PlatformSection, Report, write_fleet_report};

use super::run::{Event, RunError, RunOptions, empty_report, run_mission};
use super::world::mission_scene;

/// A platform's executor, and a line for people saying how dispatch goes.
pub struct Connected {
    /// The executor (moved into the platform's thread).
    pub executor: Box<dyn Executor + Send>,
    /// How plans reach the platform.
    pub description: String,
}

/// Connects one platform's mission to its platform; called in that platform's thread, so the
/// platforms connect concurrently.
pub type ConnectFn<'a> = dyn Fn(&Mission) -> Result<Connected, DispatchFailure> + Sync + 'a;

/// How a mission that spans platforms runs.
pub struct FleetRunOptions<'a> {
    /// The report directory: `report.json` and `report.html` (the index), and one folder per
    /// platform with its own report and images; `None` writes nothing.
    pub out: Option<PathBuf>,
    /// Reaches each platform; an error fails that platform's targets only.
    pub connect: &'a ConnectFn<'a>,
    /// Progress of every platform, with the platform's name.
    pub progress: &'a mut dyn FnMut(&str, Event),
    /// Identifies the run; each platform's run id (which its plan ids start with) is this one
    /// and the platform's name.
    pub run_id: String,
}

/// A platform's run id: the run's and the platform's name, so plan ids differ between platforms
/// whose targets share ids.
fn section_run_id(run_id: &str, mission: &Mission) -> String {
    format!("{run_id}-{}", mission.platform.name)
}

/// What a platform's thread tells the run.
enum Message {
    Dispatch(String),
    Progress(Event),
    Done(Box<Result<Report, RunError>>),
}

/// Runs every mission of `set` concurrently, one per platform, and writes one report.
///
/// # Errors
/// [`RunError`] when a report cannot be written (the other platforms still finish, and the
/// report keeps what they did); target failures are outcomes in the report.
pub fn run_missions(
    set: &MissionSet,
    options: FleetRunOptions<'_>,
) -> Result<FleetReport, RunError> {
    let started = Instant::now();
    let sections = set
        .missions
        .iter()
        .map(|m| PlatformSection {
            platform: m.platform.name.clone(),
            folder: m.platform.name.clone(),
            dispatch: "connecting".to_owned(),
            report: empty_report(m, &mission_scene(m), &section_run_id(&options.run_id, m)),
        })
        .collect();
    let mut fleet = FleetReport::new(&options.run_id, sections);
    let out = options.out;
    let write = |fleet: &mut FleetReport| -> Result<(), RunError> {
        fleet.summarize(started.elapsed().as_secs_f64());
        match &out {
            Some(dir) => Ok(write_fleet_report(dir, fleet)?),
            None => Ok(()),
        }
    };
    write(&mut fleet)?;
    let mut failed: Option<RunError> = None;
    let (sender, receiver) = mpsc::channel::<(usize, Message)>();
    std::thread::scope(|scope| {
        for (index, mission) in set.missions.iter().enumerate() {
            let sender = sender.clone();
            let section_out = out.as_ref().map(|o| o.join(&mission.platform.name));
            let connect = options.connect;
            let run_id = section_run_id(&options.run_id, mission);
            scope.spawn(move || {
                let send = |message| sender.send((index, message)).is_ok();
                let (mut executor, description) = match connect(mission) {
                    Ok(c) => (c.executor, c.description),
                    Err(why) => {
                        let line = format!("unreachable: {why}");
                        (
                            Box::new(Unreachable { why }) as Box<dyn Executor + Send>,
                            line,
                        )
                    }
                };
                send(Message::Dispatch(description));
                let mut progress = |event| {
                    send(Message::Progress(event));
                };
                let run = RunOptions {
                    out: section_out,
                    executor: &mut *executor,
                    progress: &mut progress,
                    run_id,
                };
                send(Message::Done(Box::new(run_mission(mission, run))));
            });
        }
        drop(sender);
        for (index, message) in receiver {
            let section = &mut fleet.platforms[index];
            match message {
                Message::Dispatch(line) => section.dispatch = line,
                Message::Progress(Event::Reported(report)) => section.report = *report,
                Message::Progress(event) => (options.progress)(&section.platform, event),
                Message::Done(done) => match *done {
                    Ok(report) => section.report = report,
                    Err(e) => {
                        failed.get_or_insert(e);
                    }
                },
            }
            if let Err(e) = write(&mut fleet) {
                failed.get_or_insert(e);
            }
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(fleet),
    }
}
