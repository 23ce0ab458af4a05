//! `cylrun bench-fleet`: plans per second and dispatch latency of N simulated agents and M
//! runners through one Zenoh router (see [`crate::bench::fleet`]).

use std::path::PathBuf;

use clap::Args;

use super::{Exit, Failure};
use crate::bench::fleet::{FleetResult, FleetSettings, run_fleet};
use crate::dispatch::PlatformInfo;
use crate::mission::load_platform;

/// Arguments of `cylrun bench-fleet`.
#[derive(Debug, Args)]
pub struct BenchFleetArgs {
    /// Simulated agents (1–64), each serving a copy of the platform.
    #[arg(long, default_value_t = 4)]
    pub agents: usize,
    /// Concurrent runners (1–64).
    #[arg(long, default_value_t = 4)]
    pub runners: usize,
    /// Plans each runner sends.
    #[arg(long, default_value_t = 50)]
    pub plans: usize,
    /// A router to go through (default: one started in this process on loopback).
    #[arg(long)]
    pub connect: Option<String>,
    /// Stop agent 0 half-way through the run and start it again.
    #[arg(long)]
    pub restart: bool,
    /// The platform the agents serve.
    #[arg(long, default_value = "robots/platforms/tabletop.yaml")]
    pub platform: PathBuf,
    /// Also write every plan's record to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs the fleet benchmark; exit 0 when it ran (its failures are its measurement).
pub fn run(args: &BenchFleetArgs) -> Result<Exit, Failure> {
    for (flag, value) in [("--agents", args.agents), ("--runners", args.runners)] {
        if !(1..=64).contains(&value) {
            return Err(Failure::Input(format!("{flag} {value}: from 1 to 64")));
        }
    }
    if args.plans == 0 {
        return Err(Failure::Input("--plans 0: nothing to measure".to_owned()));
    }
    let (platform, robot) = load_platform(&args.platform).map_err(Failure::spec)?;
    let Some(start) = robot.start.clone() else {
        return Err(Failure::Input(
            "the platform has no start posture".to_owned(),
        ));
    };
    let info = PlatformInfo::of(&platform, &robot.model.chain);
    let settings = FleetSettings {
        agents: args.agents,
        runners: args.runners,
        plans: args.plans,
        connect: args.connect.clone(),
        restart: args.restart,
    };
    let result = run_fleet(&settings, &info, &start)?;
    if let Some(path) = &args.out {
        let json = serde_json::to_string_pretty(&result).map_err(|e| Failure::write(path, e))?;
        std::fs::write(path, json).map_err(|e| Failure::write(path, e))?;
    }
    if args.json {
        let summary = FleetResult {
            records: Vec::new(),
            ..result
        };
        let json =
            serde_json::to_string_pretty(&summary).map_err(|e| Failure::Input(e.to_string()))?;
        println!("{json}");
    } else {
        println!("{}", header());
        println!("{}", row(&result));
    }
    Ok(Exit::Success)
}

/// The table's header.
pub fn header() -> String {
    "| agents | runners | plans | executed | busy | refused | failed | plans/s | latency median ms | p99 ms |\n|---|---|---|---|---|---|---|---|---|---|".to_owned()
}

/// One row of the table.
pub fn row(r: &FleetResult) -> String {
    format!(
        "| {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.2} | {:.2} |",
        r.agents,
        r.runners,
        r.sent,
        r.succeeded,
        r.busy,
        r.refused,
        r.failed,
        r.plans_per_s,
        r.latency_median_ms,
        r.latency_p99_ms
    )
}
