//! The runner side: how the main job hands a plan to a platform.

use super::agent::AgentCore;
use super::capture::{CaptureRequest, CaptureResult};
use super::messages::{ExecutionResult, Plan};

/// A dispatch failure: the plan did not reach the platform, or no answer came back.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct DispatchFailure {
    /// What happened.
    pub message: String,
}

/// Sends plans to a platform and returns its answers.
pub trait Executor {
    /// Executes a plan on the platform.
    ///
    /// # Errors
    /// A [`DispatchFailure`] when the plan did not reach the platform or no answer came back.
    fn execute(&mut self, plan: &Plan) -> Result<ExecutionResult, DispatchFailure>;

    /// Asks the platform for an eye-in-hand image at its current state.
    ///
    /// # Errors
    /// A [`DispatchFailure`] when no answer came back.
    fn capture(&mut self, request: &CaptureRequest) -> Result<CaptureResult, DispatchFailure>;
}

impl Executor for AgentCore {
    fn execute(&mut self, plan: &Plan) -> Result<ExecutionResult, DispatchFailure> {
        Ok(self.handle(plan, &mut |_| {}))
    }

    fn capture(&mut self, request: &CaptureRequest) -> Result<CaptureResult, DispatchFailure> {
        Ok(AgentCore::capture(self, request))
    }
}
