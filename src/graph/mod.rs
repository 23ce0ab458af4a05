//! The constraint graph (§III-E): compiling a target yields typed terms evaluated from one FK
//! pass of the camera — axis error, lateral offset, standoff bounds and joint bounds (hard,
//! priority 0); motion economy, wrist motion, joint-limit margin, axis, lateral and standoff
//! quality and gaze (soft, priority 1); and optional hard terms a mission adds (scene
//! clearance at the goal, an acuity bound, the bottom inside the image). Evaluation returns `(J_hard, J_quality)` and the
//! per-term values, and allocates nothing.
//!
//! Default weights (the paper gives none; measured on the benchmark set, see README):
//! hard `w_a 1/rad², w_l 25/m², w_s 25/m², w_b 10`; quality `w_m 1, w_w 0.5, w_j 1` with
//! `m̄₀ = 0.1`, `w_a 10/rad², w_l 4000/m², w_s 10/m², w_g 10/rad²`, gaze proxy at the bottom
//! centre.

mod compiled;
mod cost;
mod image;
mod objective;
mod table;
mod terms;

pub use compiled::{ClearanceTerm, Graph, GraphInput, wrap};
pub use cost::Cost;
pub use image::ImageTerm;
pub use objective::Objective;
pub use table::{Priority, TermValue};
pub use terms::{JointTerms, Terms, View};
