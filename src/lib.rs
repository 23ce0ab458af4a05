//! cylrun: robotic inspection of cylindrical cavities with an eye-in-hand camera.
//!
//! The pipeline, one module per stage, data flowing forward (the README's pipeline table):
//! [`dsl`] loads a YAML mission, [`mission`] compiles it against the [`robot`] and [`platform`]
//! into typed [`settings`] for every stage, [`perceive`] finds the openings in images,
//! [`observe`] is the observation model of the paper (§III-D, §III-F), [`graph`], [`search`] and
//! [`refine`] find the views, [`plan`] the motion, [`dispatch`] sends it to a platform's agent
//! (the simulated arm of [`sim`] or a real driver behind [`dispatch::Driver`]), [`verify`]
//! checks the measured state, [`read`] reads the chart at the bottom and [`report`] writes the evidence; [`pipeline`] runs the stages
//! per target.
//!
//! # Embedding cylrun
//!
//! Load a mission, solve its views, and run it against the simulated arm in this process
//! (reached over a real Zenoh session on loopback, as a remote robot would be), keeping the
//! report in memory:
//!
//! ```
//! use cylrun::dispatch::{DispatchOverrides, connect};
//! use cylrun::report::Outcome;
//! use cylrun::sim::SimulatedArm;
//! use cylrun::{RunOptions, load_mission, new_run_id, run_mission, solve_mission};
//!
//! let mission = load_mission("specs/astm_bottom_given.yaml".as_ref()).expect("a valid mission");
//!
//! // The viewpoint stage alone: ranked candidates per target.
//! let solutions = solve_mission(&mission).expect("the robot files load");
//! assert_eq!(solutions.len(), mission.targets.len());
//!
//! // The whole mission: plan, dispatch, verify from the measured state.
//! let embedded = || Box::new(SimulatedArm::for_mission(&mission)) as _;
//! let mut link = connect(&mission.dispatch, &mission.platform.name, &DispatchOverrides::default(), embedded)
//!     .expect("the embedded agent starts");
//! let report = run_mission(
//!     &mission,
//!     RunOptions {
//!         out: None, // keep the report in memory; Some(dir) writes report.json and report.html
//!         executor: &mut link.executor,
//!         progress: &mut |_event| {},
//!         run_id: new_run_id(),
//!     },
//! )
//! .expect("the run starts");
//! assert!(report.targets.iter().all(|t| t.outcome == Outcome::Success));
//! ```

pub mod bench;
pub mod cli;
pub mod collision;
pub mod dispatch;
pub mod dsl;
pub mod graph;
pub mod ik;
pub mod mission;
pub mod observe;
pub mod perceive;
pub mod pipeline;
pub mod piper;
pub mod plan;
pub mod platform;
pub mod read;
pub mod refine;
pub mod report;
pub mod robot;
pub mod search;
pub mod segment;
pub mod settings;
pub mod sim;
pub mod verify;

pub use mission::{Mission, MissionSet, load_mission, load_missions};
pub use pipeline::{
    FleetRunOptions, RunOptions, new_run_id, run_mission, run_missions, solve_mission,
};
