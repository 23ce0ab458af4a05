//! Reading (a stage after verification): from the image captured at the executed view, the
//! bottom disk rectified into a metric top-down image in the chart frame ([`rectify`]), its
//! Landolt C's located ([`rings`]) and each gap's direction read from the angular profile
//! along the ring ([`gap`]), with a confidence; with a truth, each of the chart's optotypes
//! graded ([`grade`]).
//!
//! Inputs: an RGB image, its camera's intrinsics and pose, the cavity (base frame), the chart
//! frame's reference direction. Output: a [`BottomReading`].

mod bottom;
mod flatten;
mod gap;
mod grade;
mod rectify;
mod rings;

pub use bottom::{
    BottomReading, CONFIDENCE_MIN, METRES_PER_PX, OptotypeReading, ReadError, read_bottom,
};
pub use grade::{ChartGrade, GradedOptotype, ReadStatus, grade};
pub use rectify::{BottomView, Rectified};
