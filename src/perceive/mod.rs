//! RGB perception of a cylindrical opening (§III-C): from an eye-in-hand image with the
//! body and opening masks of any segmenter to the opening centre `p_o^C` and the inward axis
//! `a^C` in the camera frame.
//!
//! Steps, as in the paper: the rim band (eq:rim_band); Canny edges in it, on the image decoded
//! to linear intensity through the camera's response curve ([`edges`]); arcs and
//! arc-supported ellipse hypotheses, ranked, the best inlier set refitted by direct least
//! squares ([`rim`]); eq:ellipse_geometry; two bounded centre corrections and their 3-D
//! hypotheses (eq:center_candidates_2d, eq:center_candidates_3d, eq:axis_candidates, [`pose`]);
//! body cues, side-generator lines and the selection (eq:body_cues, eq:side_score,
//! eq:disambiguation, [`body`]). Every gate and weight is a [`PerceptionSettings`] setting.
//! Failures are reported reasons, never panics.

mod body;
mod bottom;
mod edges;
mod ellipse;
mod estimate;
mod evidence;
mod failure;
mod first_look;
mod front_end;
mod input;
mod leak;
mod lip;
mod mask;
mod overlay;
mod pair;
mod pose;
mod rim;
mod rings;
mod score;

pub use body::{Body, Line, body, body_cues, outline_support, side_lines};
pub use bottom::{BottomFit, BottomPrior, axis_from_bottom};
pub use edges::{Luminance, luminance, subpixel, to_gray};
pub use ellipse::{Conic, Ellipse, fit_ellipse};
pub use estimate::{Cavity, Perceived, estimate};
pub use evidence::{Evidence, LEAK_FRACTION, MASK_DISAGREES_IOU, PARTIAL_RIM};
pub use failure::Failure;
pub use first_look::bottom_at_first_look;
pub use front_end::{Cue, DecidedBy, Estimate, Scored, perceive, perceive_naive};
pub use input::Inputs;
pub use mask::{binary, fill_holes, refine_mask, rim_band};
pub use overlay::{band_overlay, estimate_overlay};
pub use pose::{
    EllipseGeometry, Pose, conic_hypotheses, ellipse_geometry, hypotheses, image_axis,
    minor_direction,
};
pub use rim::{MIN_RIM_EDGES, Rim, find_rim};
