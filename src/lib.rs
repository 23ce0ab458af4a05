//! cylrun: robotic inspection of cylindrical cavities with an eye-in-hand camera.
//!
//! The pipeline (one module per stage, data flowing forward): [`spec`] loads a YAML mission,
//! [`mission`] compiles it against the [`robot`] and [`platform`], [`observe`] is the
//! observation model of the paper (§III-D, §III-F).

pub mod bench;
pub mod cli;
pub mod collision;
pub mod dispatch;
pub mod graph;
pub mod ik;
pub mod mission;
pub mod observe;
pub mod perceive;
pub mod pipeline;
pub mod plan;
pub mod platform;
pub mod refine;
pub mod report;
pub mod robot;
pub mod search;
pub mod sim;
pub mod spec;
pub mod verify;
