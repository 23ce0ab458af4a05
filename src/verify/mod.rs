//! Post-execution verification (§III-F): everything recomputed from the *measured* joint state —
//! e_axis, e_lat, d_axial (eq:observation_geometry), the region test
//! (eq:observation_constraints), the bottom-visible ratio sampled (eq:ray_intersection,
//! eq:aperture_test) and in closed form, success = in region and V ≥ V_min (and, with an acuity requirement, the acuity model's C
//! readable: `observe::AcuityModel`) — plus diagnostics
//! against the nominal single view.
//!
//! The nominal view puts the camera on the axis at `d_desired` looking along `a`, with its
//! image y axis (down) along gravity projected onto the image plane (so the image is upright);
//! when the axis is vertical, along the base x axis instead. Its position and angular errors
//! are diagnostics only: the inspection admits many valid views.

mod verification;

pub use verification::{AcuityCheck, Verification, bottom_samples, nominal_view, verify};
