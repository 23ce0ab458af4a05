//! Refinement of candidates by sequential second-order cone programming with Clarabel.
//!
//! At a candidate the camera centre and optical axis are linearized with the geometric
//! Jacobian; the lateral bound becomes a second-order cone, the axis and standoff bounds linear
//! constraints, joint limits and a trust region boxes ([`socp`]). *Quality* mode minimizes the
//! Gauss–Newton model of J_quality; *robust* mode maximizes the smallest normalized slack of the
//! observation constraints, so execution error does not push a view out of `C_obs`. A step is
//! accepted only if the true nonlinear cost improves — lexicographic `(J_hard, J_quality)` in
//! quality mode, `(J_hard, −min slack)` in robust mode; otherwise the trust region is halved.
//! Refinement never makes a candidate worse.

mod sequential;
mod socp;

pub use crate::settings::{RefineMode, RefineSettings};
pub use sequential::{Refined, Refinement, refine, refine_all};
pub use socp::{StepStatus, step};
