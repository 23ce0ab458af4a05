//! One bottom read: rectified, its rings found and each gap read.

use image::{GrayImage, RgbImage};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::flatten::flatten;
use super::gap::read_gap;
use super::rectify::{BottomView, Rectified};
use super::rings::{find_rings, levels};
use crate::observe::{Target, chart_axes};
use crate::robot::{Intrinsics, Iso};
use crate::settings::Direction;

/// The rectified bottom's resolution, m per px (0.1 mm: finer than any camera pixel there).
pub const METRES_PER_PX: f64 = 1e-4;

/// Below this confidence a ring is `unreadable`.
pub const CONFIDENCE_MIN: f64 = 0.5;

/// Below this many camera pixels across the gap a ring is `unreadable`, whatever its
/// confidence; from here up to [`PIXELS_PER_GAP_SURE`] the confidence it needs falls from
/// [`CONFIDENCE_AT_FLOOR`] to [`CONFIDENCE_MIN`]. Chosen on the `tune` split of
/// `bench-reading` (1000 plain and 1000 `--hard` views): every confidently wrong reading was
/// under 1.1 px (by the truth's gap), the last at confidence 0.53.
pub const PIXELS_PER_GAP_MIN: f64 = 1.2;

/// From this many pixels across the gap up, [`CONFIDENCE_MIN`] suffices (the acuity model's
/// readable 2 px).
pub const PIXELS_PER_GAP_SURE: f64 = 2.0;

/// The confidence a ring needs at [`PIXELS_PER_GAP_MIN`].
pub const CONFIDENCE_AT_FLOOR: f64 = 0.6;

/// The confidence a ring `pixels_per_gap` across needs to be read; `None` under the floor.
pub fn confidence_needed(pixels_per_gap: f64) -> Option<f64> {
    let (lo, hi) = (PIXELS_PER_GAP_MIN, PIXELS_PER_GAP_SURE);
    let short = ((hi - pixels_per_gap) / (hi - lo)).clamp(0.0, 1.0);
    (pixels_per_gap >= lo)
        .then_some(CONFIDENCE_MIN + (CONFIDENCE_AT_FLOOR - CONFIDENCE_MIN) * short)
}

/// The smallest outer radius looked for, m (a 0.4 mm gap).
const MIN_OUTER_M: f64 = 1e-3;

/// One optotype as read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct OptotypeReading {
    /// Its centre `[right, up]` on the bottom, m (chart frame).
    pub centre_m: [f64; 2],
    /// Its centre in the camera frame, m.
    pub centre_camera_m: [f64; 3],
    /// Its gap from its size (outer diameter / 5), m.
    pub gap_m: f64,
    /// The gap's direction, rad counter-clockwise from the chart's right.
    pub angle_rad: f64,
    /// That direction in the camera frame (a unit vector in the bottom plane).
    pub direction_camera: [f64; 3],
    /// The nearest of the eight named directions.
    pub direction: Direction,
    /// In [0, 1]: the gap's contrast times its margin over the next brightest arc.
    pub confidence: f64,
    /// Whether the whole ring is visible and the confidence reaches what its size in camera
    /// pixels needs ([`confidence_needed`]: [`CONFIDENCE_MIN`] from 2 px across the gap up).
    pub readable: bool,
    /// Whether part of the ring is hidden (the aperture or the image border).
    pub clipped: bool,
    /// Camera pixels across the gap at the ring's centre, in the worst direction on the
    /// bottom plane (the view's foreshortening).
    pub pixels_per_gap: f64,
}

/// What a reading of one bottom gives.
pub struct BottomReading {
    /// The rectified bottom, grey levels (not visible: black).
    pub rectified: GrayImage,
    /// The optotypes found, largest first.
    pub optotypes: Vec<OptotypeReading>,
    /// The view of the bottom it was read through (for grading and the acuity model).
    pub view: BottomView,
}

/// Why a bottom cannot be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReadError {
    /// The chart's up gives no direction on the bottom.
    #[error("the chart's up is along the cavity's axis")]
    UpAlongAxis,
    /// No ray reaches the bottom.
    #[error("no part of the bottom is visible from this camera pose")]
    NothingVisible,
}

/// Reads the bottom of `target` in `rgb`, taken by a camera `k` at `base_from_camera`;
/// `chart_up` (base frame) projected onto the bottom is the chart's up.
///
/// # Errors
/// [`ReadError`] when the chart frame is undefined or nothing of the bottom is visible.
pub fn read_bottom(
    rgb: &RgbImage,
    k: &Intrinsics,
    base_from_camera: &Iso,
    target: &Target,
    chart_up: &Vector3<f64>,
) -> Result<BottomReading, ReadError> {
    let axes = chart_axes(&target.axis, chart_up).ok_or(ReadError::UpAlongAxis)?;
    let view = BottomView::new(target, axes, base_from_camera, k);
    let decode = k.response.decode_table();
    let linear: Vec<f32> = rgb
        .pixels()
        .map(|p| {
            (decode[p.0[0] as usize] + decode[p.0[1] as usize] + decode[p.0[2] as usize]) / 3.0
        })
        .collect();
    let seen = Rectified::new(&view, &linear, target.inner_radius, METRES_PER_PX);
    let bottom = flatten(&seen);
    let levels = levels(&bottom).ok_or(ReadError::NothingVisible)?;
    let found = find_rings(&bottom, levels, MIN_OUTER_M / METRES_PER_PX);
    let optotypes = found
        .iter()
        .map(|ring| {
            let gap = read_gap(&bottom, ring, levels);
            let (x, y) = bottom.chart_point(ring.centre.0, ring.centre.1);
            let gap_m = 0.4 * ring.outer_px * METRES_PER_PX;
            let (angle, confidence, clipped) = match gap {
                Some(g) => (g.angle, g.confidence, ring.clipped),
                None => (0.0, 0.0, true),
            };
            // A ring whose gap was not read is still reported, unreadable.
            let d = view.direction_camera(angle, base_from_camera);
            let pixels_per_gap = view.pixels_across(x, y, gap_m);
            let centre = base_from_camera
                .inverse_transform_point(&view.point_base(x, y).into())
                .coords;
            OptotypeReading {
                centre_m: [x, y],
                centre_camera_m: centre.into(),
                gap_m,
                angle_rad: angle,
                direction_camera: d.into(),
                direction: Direction::nearest(angle),
                confidence,
                readable: !clipped
                    && confidence_needed(pixels_per_gap).is_some_and(|c| confidence >= c),
                clipped,
                pixels_per_gap,
            }
        })
        .collect();
    let curve = |l: f64| 255.0 * k.response.encode(l / 255.0);
    Ok(BottomReading {
        rectified: seen.image(curve),
        optotypes,
        view,
    })
}
