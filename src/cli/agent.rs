//! `cylrun agent`: serve one platform over Zenoh until stopped.

use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;

use super::agents::SessionArgs;
use super::driver::{CanArgs, DriverKind, piper_driver};
use super::{Exit, Failure};
use crate::dispatch::{AgentCore, AgentServer, Driver, Endpoints, PlatformInfo, open};
use crate::mission::load_platform;
use crate::platform::DriverChoice;
use crate::settings::ExecutionSettings;
use crate::sim::SimulatedArm;

/// Arguments of `cylrun agent`.
#[derive(Debug, Args)]
pub struct AgentArgs {
    /// The platform file to serve.
    #[arg(long)]
    pub platform: PathBuf,
    /// Endpoint to listen on (repeatable); default `tcp/127.0.0.1:7447` without `--connect`.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Where the session connects, its configuration and key prefix.
    #[command(flatten)]
    pub session: SessionArgs,
    /// Playback speed of the simulated arm: 1 real time, 0 instant; with `--can emulator` the
    /// emulated arm's clock (wall seconds per arm second, at least 0.05).
    #[arg(long, default_value_t = 1.0)]
    pub realtime: f64,
    /// σ of the simulated tracking error per joint, rad.
    #[arg(long, default_value_t = 0.001)]
    pub noise_std: f64,
    /// Seed of the tracking error.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Plans older than this are refused, s (default: the platform file's `agent` section, else 30).
    #[arg(long)]
    pub max_plan_age: Option<f64>,
    /// Plans that last longer than this are refused, s (default: the platform file, else 300).
    #[arg(long)]
    pub max_plan_duration: Option<f64>,
    /// Plans with more waypoints than this are refused (default: the platform file, else 100 000).
    #[arg(long)]
    pub max_waypoints: Option<usize>,
    /// Plans created further in the future than this (clock skew) are refused, s (default: the
    /// platform file, else 2).
    #[arg(long)]
    pub max_clock_skew: Option<f64>,
    /// Requests larger than this are refused unread, bytes (default: the platform file, else
    /// 16 MiB).
    #[arg(long)]
    pub max_payload_bytes: Option<usize>,
    /// What moves the arm: `simulated`, or `piper`: the AgileX Piper over CAN (`--can`)
    /// (default: the platform file's `driver` section, else `simulated`).
    #[arg(long, value_enum)]
    pub driver: Option<DriverKind>,
    /// The Piper's bus.
    #[command(flatten)]
    pub can: CanArgs,
    /// Simulate the eye-in-hand camera with this mission's true scene (answers `capture`); of
    /// a mission that spans platforms, the part on this agent's platform.
    #[arg(long)]
    pub camera_scene: Option<PathBuf>,
}

/// Refuses bounds from the command line that no plan could meet or that are not numbers.
fn check_bounds(info: &PlatformInfo) -> Result<(), Failure> {
    let seconds = [
        ("--max-plan-age", info.max_plan_age_s, false),
        ("--max-plan-duration", info.max_plan_duration_s, false),
        ("--max-clock-skew", info.max_clock_skew_s, true),
    ];
    for (flag, value, zero_ok) in seconds {
        if !value.is_finite() || value < 0.0 || (value == 0.0 && !zero_ok) {
            return Err(Failure::Input(format!(
                "{flag} {value}: a finite number of seconds above zero is needed"
            )));
        }
    }
    for (flag, value) in [
        ("--max-waypoints", info.max_waypoints),
        ("--max-payload-bytes", info.max_payload_bytes),
    ] {
        if value == 0 {
            return Err(Failure::Input(format!("{flag} 0 refuses every plan")));
        }
    }
    Ok(())
}

/// Serves until the process is stopped.
pub fn run(args: &AgentArgs) -> Result<Exit, Failure> {
    let (platform, robot) = load_platform(&args.platform).map_err(Failure::spec)?;
    let Some(start) = robot.start.clone() else {
        return Err(Failure::Input(
            "the platform has no start posture".to_owned(),
        ));
    };
    let dof = robot.model.chain.dof();
    let file = PlatformInfo::of(&platform, &robot.model.chain);
    let info = PlatformInfo {
        max_plan_age_s: args.max_plan_age.unwrap_or(file.max_plan_age_s),
        max_plan_duration_s: args.max_plan_duration.unwrap_or(file.max_plan_duration_s),
        max_waypoints: args.max_waypoints.unwrap_or(file.max_waypoints),
        max_clock_skew_s: args.max_clock_skew.unwrap_or(file.max_clock_skew_s),
        max_payload_bytes: args.max_payload_bytes.unwrap_or(file.max_payload_bytes),
        ..file
    };
    check_bounds(&info)?;
    let model = ExecutionSettings {
        noise_std: vec![args.noise_std; dof],
        bias: vec![0.0; dof],
        rng_seed: args.seed,
        realtime_factor: args.realtime,
        mask_faults: None,
        masks: crate::settings::MaskSource::Rendered,
    };
    let mut camera = None;
    if let Some(spec) = &args.camera_scene {
        let set = crate::mission::load_missions(spec).map_err(Failure::spec)?;
        // A mission that spans platforms: the part on this agent's platform.
        let mine = set
            .missions
            .iter()
            .find(|m| !set.spans_platforms || m.platform.name == platform.name);
        let Some(m) = mine else {
            return Err(Failure::Input(format!(
                "--camera-scene {}: no part of the mission is on platform `{}`",
                spec.display(),
                platform.name
            )));
        };
        camera = Some(crate::sim::SimCamera::for_mission(m));
    }
    let file_can = match &platform.driver {
        DriverChoice::Piper { can } => Some(can.clone()),
        DriverChoice::Simulated => None,
    };
    let kind = args.driver.unwrap_or(if file_can.is_some() {
        DriverKind::Piper
    } else {
        DriverKind::Simulated
    });
    let driver: Box<dyn Driver> = match kind {
        DriverKind::Piper => {
            let can = CanArgs {
                can: args.can.can.clone().or(file_can),
                ..args.can.clone()
            };
            piper_driver(&can, info, &start, args.realtime, camera)?
        }
        DriverKind::Simulated => {
            let arm = SimulatedArm::new(info, start, model);
            Box::new(match camera {
                Some(c) => arm.with_camera(c),
                None => arm,
            })
        }
    };
    let core = Arc::new(AgentCore::new(driver));
    let listen = if args.listen.is_empty()
        && args.session.connect.is_empty()
        && args.session.zenoh_config.is_none()
    {
        vec!["tcp/127.0.0.1:7447".to_owned()]
    } else {
        args.listen.clone()
    };
    let endpoints = Endpoints {
        listen: listen.clone(),
        connect: args.session.connect.clone(),
        config_file: args.session.zenoh_config.clone(),
    };
    let server =
        open(&endpoints).and_then(|s| AgentServer::start(s, core, &args.session.key_prefix))?;
    println!(
        "agent ready: platform `{}` · {} · keys {}/… (execute, capture, state, status, info, joint_states, cancel, agent)",
        platform.name,
        if listen.is_empty() {
            format!("connecting to {}", args.session.connect.join(", "))
        } else {
            format!("listening on {}", listen.join(", "))
        },
        server.keys().execute().trim_end_matches("/execute"),
    );
    loop {
        std::thread::park();
    }
}
