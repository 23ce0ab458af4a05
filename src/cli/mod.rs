//! The command line: clap definitions and one function per command. `main.rs` only calls
//! [`main`]; every command returns an [`Exit`] code.

mod agent;
mod agents;
mod args;
mod bench;
mod bench_fleet;
mod bench_perception;
mod bench_reading;
mod command;
mod driver;
mod exit;
mod failure;
mod perceive;
mod progress;
mod read;
mod render;
mod run;
mod schema;
mod segmented;
mod self_collision;
mod solve;
mod validate;

pub use args::{Cli, Command};
pub use command::main;
pub use exit::{Exit, MessageFormat};
pub use failure::Failure;
