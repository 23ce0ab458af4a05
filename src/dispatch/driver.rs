//! The driver seam: what moves a platform once the agent has accepted a plan.
//!
//! The agent ([`crate::dispatch::AgentCore`]) stands in front of every driver: it checks each
//! plan ([`crate::dispatch::check_plan`]: protocol, platform, joint names and count, finite
//! values, joint and velocity limits, increasing times, age), runs one plan at a time, executes
//! each plan id once and owns the cancel flag. A driver only ever sees plans that passed those
//! checks. The simulated arm (`crate::sim::SimulatedArm`) is one driver; a real arm plugs in
//! behind the same trait.

use super::capture::Capture;
use super::check::PlatformInfo;
use super::messages::{ExecutionResult, JointState, Plan};

/// Why a driver has no image.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CaptureError {
    /// The platform has no camera (the default of [`Driver::capture`]).
    #[error("this platform has no camera")]
    NoCamera,
    /// A simulated platform was started without a scene to render.
    #[error("this simulated platform has no camera scene")]
    NoScene,
    /// The camera is there but gave no image.
    #[error("the camera gave no image: {reason}")]
    Failed {
        /// What the camera or its driver said.
        reason: String,
    },
}

/// What executes a checked plan on a platform.
///
/// The contract:
/// - [`execute`](Driver::execute) moves the platform along `plan.waypoints` at their times
///   (`t_s` from the start), publishing each measured joint state through `publish` as it goes
///   (the agent forwards them on `<prefix>/<platform>/joint_states`).
/// - It returns when the motion has ended, with the **measured** final joint state in
///   `measured_final_rad` (one finite value per joint, from the platform's own feedback, never
///   the commanded goal), the tracking error statistics, and a status: `succeeded` when the
///   last waypoint was reached, `cancelled` when `cancelled()` turned true (stop at the next
///   control cycle and hold; `stopped_at_waypoint` says where), `failed` on a fault (with the
///   reason in `message`; the platform holds where it stopped).
/// - It never panics on any plan the agent passed, and never commands a joint beyond the
///   limits in [`info`](Driver::info).
/// - [`state`](Driver::state) is the latest measured joint state, valid at any time.
pub trait Driver: Send {
    /// The platform served: name, joint names, limits.
    fn info(&self) -> &PlatformInfo;

    /// What moves the arm, for people and `cylrun agents`: `simulated`, or the real driver's
    /// name.
    fn kind(&self) -> &str;

    /// The measured joint state now, in the order of `info().joint_names`.
    fn state(&self) -> Vec<f64>;

    /// Executes a plan that passed [`crate::dispatch::check_plan`] (see the trait's contract).
    fn execute(
        &mut self,
        plan: &Plan,
        publish: &mut dyn FnMut(JointState),
        cancelled: &dyn Fn() -> bool,
    ) -> ExecutionResult;

    /// An eye-in-hand image at the current state, with each target's masks where the platform
    /// knows them (a simulated camera does; a real one gives the image only).
    ///
    /// # Errors
    /// [`CaptureError`]: by default the platform has no camera.
    fn capture(&mut self) -> Result<Capture, CaptureError> {
        Err(CaptureError::NoCamera)
    }
}
