//! Dispatch: the wire messages between the runner and a platform agent, and the checks an agent
//! makes on every plan before it moves anything.

mod agent;
mod check;
mod messages;
mod runner;

pub use agent::AgentCore;
pub use check::{PlatformInfo, Refusal, check_plan};
pub use messages::{
    ExecutionResult, ExecutionStatus, JointState, PROTOCOL_VERSION, Plan, TrackingStats, now_unix_s,
};
pub use runner::{DispatchFailure, Executor};
