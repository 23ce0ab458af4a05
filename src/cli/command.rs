//! `cylrun` runs one command; every failure becomes its exit code in one place.

use clap::Parser;

use super::args::{Cli, Command, PiperCommand};
use super::{Exit, Failure};
use super::{
    agent, agents, bench, bench_fleet, bench_perception, bench_reading, driver, perceive, read,
    render, run, schema, self_collision, solve, validate,
};

/// Parses the command line and runs the command.
pub fn main() -> Exit {
    match command(Cli::parse()) {
        Ok(exit) => exit,
        Err(failure) => {
            failure.print();
            failure.exit_code()
        }
    }
}

/// Runs one command.
fn command(cli: Cli) -> Result<Exit, Failure> {
    match (cli.command, cli.spec) {
        (
            Some(Command::Validate {
                files,
                message_format,
            }),
            _,
        ) => validate::run(&files, message_format),
        (Some(Command::Schema { out, check }), _) => schema::run(&out, check),
        (Some(Command::Solve { spec, target, json }), _) => {
            solve::run(&spec, target.as_deref(), json)
        }
        (
            Some(Command::SelfCollision {
                urdf,
                base,
                tip,
                samples,
                seed,
                out,
            }),
            _,
        ) => self_collision::run(&urdf, &base, &tip, samples, seed, out.as_deref()),
        (None, Some(spec)) => run::run(
            &spec,
            cli.out.as_deref(),
            &crate::dispatch::DispatchOverrides {
                connect: cli.connect,
                zenoh_config: cli.zenoh_config,
            },
        ),
        (Some(Command::Agent(args)), _) => agent::run(&args),
        (Some(Command::Agents(args)), _) => agents::run(&args),
        (Some(Command::Piper(PiperCommand::Status(args))), _) => driver::status(&args),
        (Some(Command::Piper(PiperCommand::Bench(args))), _) => driver::bench(&args),
        (Some(Command::BenchFleet(args)), _) => bench_fleet::run(&args),
        (Some(Command::Perceive(args)), _) => perceive::run(&args),
        (Some(Command::Read(args)), _) => read::run(&args),
        (Some(Command::BenchPerception(args)), _) => bench_perception::run(&args),
        (Some(Command::BenchReading(args)), _) => bench_reading::run(&args),
        (Some(Command::Render(args)), _) => render::run(&args),
        (Some(Command::Bench(args)), _) => bench::run(&args),
        (None, None) => Err(Failure::Input(
            "give a mission to run, e.g. `cylrun specs/astm_bottom.yaml`, or see `cylrun --help`"
                .to_owned(),
        )),
    }
}
