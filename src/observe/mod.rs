//! The observation model (§III-D, §III-F): the target in the base frame, the camera pose from
//! joint values, the observation geometry and region `C_obs`, the gaze preference, and the
//! bottom-visible ratio, sampled and in closed form.
//!
//! Inputs: a camera pose (from FK) and a [`Target`]; outputs: plain numbers. Pure functions.

mod acuity;
mod chart;
mod geometry;
mod target;
mod visibility;

pub use acuity::{Acuity, AcuityModel};
pub use chart::{Chart, Optotype, chart_axes};
pub use geometry::{
    Constraints, ObservationGeometry, READ_PIXELS, VisibilityModel, gaze_error, gaze_error_of,
    observation_geometry, observation_geometry_of,
};
pub use target::{Target, camera_fk, optical_axis, orthonormal_pair, target_transform};
pub use visibility::{
    aperture_test, bottom_sample, disk_intersection_area, disk_sample, visibility_closed_form,
    visibility_sampled,
};
