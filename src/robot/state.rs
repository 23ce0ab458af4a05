//! A joint vector from outside (a platform's reply, a report): checked before any forward
//! kinematics sees it, so a short vector is refused instead of zipped short.

use super::chain::{Chain, Iso};
use super::fk::fk_tip;

/// Why a joint vector is not a state of the chain.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JointStateError {
    /// Not one value per joint.
    #[error("{got} joint values for a chain of {expected} joints")]
    Length {
        /// The chain's joint count.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// NaN or infinite.
    #[error("joint `{joint}` is {value} (not a finite number)")]
    NonFinite {
        /// Joint name.
        joint: String,
        /// The value.
        value: f64,
    },
    /// Beyond a limit by more than the tolerance.
    #[error("joint `{joint}` at {value:.4} rad is outside its limits [{lower:.4}, {upper:.4}]")]
    BeyondLimit {
        /// Joint name.
        joint: String,
        /// The value.
        value: f64,
        /// Lower limit, rad.
        lower: f64,
        /// Upper limit, rad.
        upper: f64,
    },
}

impl Chain {
    /// Checks that `q` has one finite value per joint, each within its limits widened by
    /// `tolerance` rad (a measured state may sit a hair beyond a limit).
    ///
    /// # Errors
    /// The first problem found, naming the joint.
    pub fn check_state(&self, q: &[f64], tolerance: f64) -> Result<(), JointStateError> {
        if q.len() != self.dof() {
            return Err(JointStateError::Length {
                expected: self.dof(),
                got: q.len(),
            });
        }
        for (joint, &value) in self.joints.iter().zip(q) {
            if !value.is_finite() {
                return Err(JointStateError::NonFinite {
                    joint: joint.name.clone(),
                    value,
                });
            }
            if value < joint.lower - tolerance || value > joint.upper + tolerance {
                return Err(JointStateError::BeyondLimit {
                    joint: joint.name.clone(),
                    value,
                    lower: joint.lower,
                    upper: joint.upper,
                });
            }
        }
        Ok(())
    }
}

/// [`fk_tip`] for a joint vector from outside: refuses one of the wrong length or with a
/// non-finite value (limits are not checked: verification may look at any state).
///
/// # Errors
/// [`JointStateError::Length`] or [`JointStateError::NonFinite`].
pub fn fk_tip_checked(chain: &Chain, q: &[f64]) -> Result<Iso, JointStateError> {
    chain.check_state(q, f64::INFINITY)?;
    Ok(fk_tip(chain, q))
}
