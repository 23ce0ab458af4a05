//! The main job: per target (source → search → refine → plan → execute → verify) → report.
//! The end state of each target is the start of the next. Every target ends in an outcome; the
//! report is rewritten after each one.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use crate::collision::{CollisionWorld, MatrixError};
use crate::dispatch::{DispatchFailure, Executor, PlatformInfo, check_joint_state, now_unix_s};
use crate::mission::Mission;
use crate::platform::Obstacle;
use crate::report::{
    Outcome, PoseReport, REPORT_SCHEMA_VERSION, Report, RobotReport, SceneObject, SpecRef,
    StartSource, Summary, WriteError, summarize, write_report,
};
use crate::settings::PlannerSettings;

use super::source::ImageFolder;
use super::world::{mission_scene, mission_world};

/// Progress of a run, for a display.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// Moving to the survey posture.
    Survey,
    /// Moving to a capture posture and capturing.
    Capture(String),
    /// A target started (index, count, id).
    TargetStarted(usize, usize, String),
    /// A stage of the current target started.
    Stage(&'static str),
    /// A target ended.
    TargetDone(String, Outcome),
    /// The report as just rewritten (after every target, and at the end).
    Reported(Box<Report>),
}

/// How a mission runs: where plans go, where the report goes, who hears about progress.
pub struct RunOptions<'a> {
    /// The report directory (`report.json`, `report.html`, `captures/`), rewritten after every
    /// target; `None` writes nothing and only returns the report.
    pub out: Option<PathBuf>,
    /// Where plans and capture requests go (a Zenoh link to an agent, or an agent in-process).
    pub executor: &'a mut dyn Executor,
    /// Progress callback.
    pub progress: &'a mut dyn FnMut(Event),
    /// Identifies the run (plan ids start with it); [`new_run_id`] makes one.
    pub run_id: String,
}

/// What the platform agent needs to know, from the mission.
pub fn platform_info(mission: &Mission) -> PlatformInfo {
    PlatformInfo::of(&mission.platform, &mission.robot.chain)
}

/// A run id: the start time and process id, in hex (unique per run, not reproducible).
pub fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!(
        "{:x}{:04x}",
        nanos & 0xffff_ffff_ffff,
        std::process::id() & 0xffff
    )
}

/// A run failure before any target, or a report that cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The robot's self-collision matrix could not be read.
    #[error(transparent)]
    Setup(#[from] MatrixError),
    /// The report could not be written.
    #[error("cannot write the report: {0}")]
    Report(#[from] WriteError),
}

/// The state of a run: what every stage of every target shares.
pub(super) struct Runner<'a> {
    pub(super) mission: &'a Mission,
    pub(super) world: Arc<CollisionWorld>,
    /// Whether the search needs the world: some target has the clearance term, or the search
    /// is collision-aware.
    pub(super) search_needs_world: bool,
    pub(super) planner: PlannerSettings,
    pub(super) executor: &'a mut dyn Executor,
    pub(super) progress: &'a mut dyn FnMut(Event),
    pub(super) out: Option<PathBuf>,
    pub(super) run_id: String,
    pub(super) report: Report,
    started: Instant,
    pub(super) plans: usize,
}

/// Runs a mission through `options.executor`, writing the report to `options.out` (when set)
/// after every target.
///
/// # Errors
/// [`RunError`] when the run cannot start or the report cannot be written; target failures are
/// outcomes in the report, not errors.
pub fn run_mission(mission: &Mission, options: RunOptions<'_>) -> Result<Report, RunError> {
    let scene = mission_scene(mission);
    let world = mission_world(mission, &scene)?;
    let report = empty_report(mission, &scene, &options.run_id);
    let mut runner = Runner {
        mission,
        search_needs_world: mission.needs_scene_clearance() || mission.search.collision_aware,
        world: Arc::new(world),
        planner: mission.planner.clone(),
        executor: options.executor,
        progress: options.progress,
        out: options.out,
        run_id: options.run_id,
        report,
        started: Instant::now(),
        plans: 0,
    };
    let mut current = runner.start_state();
    if let Some(survey) = &mission.survey {
        (runner.progress)(Event::Survey);
        let motion = runner.move_to("survey", survey, &current, 0);
        if let Some(m) = motion
            .as_ref()
            .filter(|m| !m.achieved_joints_rad.is_empty())
        {
            current = m.achieved_joints_rad.clone();
        }
        runner.report.survey = motion;
    }
    let (resolved, end) = runner.sources(&current);
    current = end;
    for ((index, task), source) in mission.targets.iter().enumerate().zip(resolved) {
        (runner.progress)(Event::TargetStarted(
            index,
            mission.targets.len(),
            task.id.clone(),
        ));
        let (target_report, end) = runner.inspect(task, source, &current);
        (runner.progress)(Event::TargetDone(task.id.clone(), target_report.outcome));
        if let Some(end) = end {
            current = end;
        }
        runner.report.targets.push(target_report);
        runner.write(false)?;
    }
    runner.write(true)?;
    Ok(runner.report)
}

impl Runner<'_> {
    /// The state the run starts from: the platform's measured one (the arm may be anywhere,
    /// e.g. where the last mission left it), else the spec's `start`, recorded either way.
    fn start_state(&mut self) -> Vec<f64> {
        let chain = &self.mission.robot.chain;
        let measured = self.executor.state().and_then(|s| {
            check_joint_state(&s, chain)
                .map(|()| s.position_rad)
                .map_err(|e| DispatchFailure {
                    message: format!("the platform's state is unusable: {e}"),
                })
        });
        let (q, source, note) = match measured {
            Ok(q) => (q, StartSource::Platform, None),
            Err(why) => (
                self.mission.start.clone(),
                StartSource::Spec,
                Some(format!("{why}; started from the spec's `start`")),
            ),
        };
        self.report.start_joints_rad = q.clone();
        self.report.start_source = source;
        self.report.start_note = note;
        q
    }
}

pub(super) fn empty_report(mission: &Mission, scene: &[Obstacle], run_id: &str) -> Report {
    let chain = &mission.robot.chain;
    Report {
        schema_version: REPORT_SCHEMA_VERSION,
        cylrun_version: env!("CARGO_PKG_VERSION").to_owned(),
        mission: mission.name.clone(),
        description: mission.description.clone(),
        spec: SpecRef {
            path: mission.spec_path.display().to_string(),
            sha256: mission.spec_sha256.clone(),
        },
        platform: mission.platform.name.clone(),
        run_id: run_id.to_owned(),
        started_unix_s: now_unix_s(),
        complete: false,
        robot: RobotReport {
            urdf: mission.robot.urdf.display().to_string(),
            base_link: chain.base_link.clone(),
            tip_link: chain.tip_link.clone(),
            tip_from_camera: PoseReport::from(&mission.robot.tip_from_camera),
            joint_names: chain.joint_names(),
            camera: mission.robot.intrinsics,
        },
        world_from_base: PoseReport::from(&mission.platform.world_from_base),
        start_joints_rad: mission.start.clone(),
        start_source: StartSource::Spec,
        start_note: None,
        survey: None,
        captures: Vec::new(),
        scene: scene
            .iter()
            .map(|o| SceneObject {
                name: o.name.clone(),
                geometry: o.geometry.clone(),
                base_from_shape: PoseReport::from(&o.base_from_shape),
            })
            .collect(),
        targets: Vec::new(),
        summary: Summary {
            targets: mission.targets.len(),
            ..Summary::default()
        },
    }
}

impl Runner<'_> {
    /// Where the images of `label` go: `<kind>/<label>/` in the report folder (`captures`
    /// for a capture, `inputs` for files a spec names).
    pub(super) fn image_folder(&self, kind: &str, label: &str) -> ImageFolder {
        ImageFolder {
            relative: PathBuf::from(kind).join(label),
            report: self.out.clone(),
        }
    }

    fn write(&mut self, complete: bool) -> Result<(), RunError> {
        summarize(
            &mut self.report,
            complete,
            self.started.elapsed().as_secs_f64(),
        );
        if let Some(out) = &self.out {
            write_report(out, &self.report)?;
        }
        (self.progress)(Event::Reported(Box::new(self.report.clone())));
        Ok(())
    }
}
