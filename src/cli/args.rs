//! The command line: clap definitions of `cylrun` and its subcommands.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use super::MessageFormat;
use super::{
    agent, agents, bench, bench_fleet, bench_perception, bench_reading, driver, perceive, read,
    render,
};

/// cylrun: inspect the bottom of cylindrical cavities with an eye-in-hand camera.
///
/// `cylrun SPEC` runs a mission; the subcommands validate, solve, plan and serve.
#[derive(Debug, Parser)]
#[command(name = "cylrun", version, about, long_about = None, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// The mission to run (the main job).
    pub spec: Option<PathBuf>,
    /// Report directory of the main job (default `reports/<mission>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Send plans to a `cylrun agent` at this Zenoh endpoint (repeatable), overriding the spec.
    #[arg(long)]
    pub connect: Vec<String>,
    /// Zenoh configuration file (JSON5) for the runner's session: authentication, TLS.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// The command.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// `cylrun piper …`.
#[derive(Debug, Subcommand)]
pub enum PiperCommand {
    /// Print the arm's firmware version, control mode, status, error flags, motors and joints.
    Status(driver::StatusArgs),
    /// The driver against the firmware emulator: streaming rate, tracking error, latency.
    Bench(driver::BenchArgs),
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check missions and platform files against the schema and the semantic rules.
    Validate {
        /// Files to check (missions or platform files).
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output format of errors.
        #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
        message_format: MessageFormat,
    },
    /// Find and refine the ranked viewpoint candidates of each target (no planning).
    Solve {
        /// The mission.
        spec: PathBuf,
        /// Only this target.
        #[arg(long)]
        target: Option<String>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Write the JSON Schemas of the mission, platform and wire formats.
    Schema {
        /// Folder to write them to.
        #[arg(long, default_value = "schemas")]
        out: PathBuf,
        /// Compare with the files in the folder instead of writing; exit 1 on drift.
        #[arg(long)]
        check: bool,
    },
    /// Compare viewpoint strategies on target configurations (the paper's Table I).
    Bench(bench::BenchArgs),
    /// Measure perception against ground truth on rendered views with degraded masks.
    BenchPerception(bench_perception::BenchPerceptionArgs),
    /// Read the chart at the bottom of rendered views against the truth, per gap size and
    /// pixels across the gap.
    BenchReading(bench_reading::BenchReadingArgs),
    /// Measure dispatch through one router: N simulated agents, M runners, plans per second.
    BenchFleet(bench_fleet::BenchFleetArgs),
    /// Render the simulated camera's view of a target at a posture (image, masks, truth), or
    /// a labelled training set for the segmenter (`--dataset N`).
    Render(render::RenderArgs),
    /// Estimate an opening's centre and axis from an image and its body and rim masks.
    Perceive(perceive::PerceiveArgs),
    /// Perceive an opening in one image, rectify its bottom and read the Landolt C's there.
    Read(read::ReadArgs),
    /// Serve one platform over Zenoh: check and execute plans on the simulated arm or a Piper.
    Agent(agent::AgentArgs),
    /// The AgileX Piper over CAN: diagnostics.
    #[command(subcommand)]
    Piper(PiperCommand),
    /// List the platforms whose agents are alive: driver, protocol, busy or idle.
    Agents(agents::AgentsArgs),
    /// Derive a robot's self-collision matrix by sampling (like MoveIt's setup assistant).
    SelfCollision {
        /// The URDF.
        #[arg(long, default_value = "robots/piper/piper.urdf")]
        urdf: PathBuf,
        /// Base link of the chain.
        #[arg(long, default_value = "base_link")]
        base: String,
        /// Tip link of the chain.
        #[arg(long, default_value = "link6")]
        tip: String,
        /// Configurations to sample.
        #[arg(long, default_value_t = 20000)]
        samples: u32,
        /// Seed of the sampler.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file (stdout when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
