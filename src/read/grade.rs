//! A reading against the chart the simulation drew: each optotype of the chart matched to the
//! ring read nearest its centre (within half its outer radius, of a gap within a factor 1.5),
//! and judged correct when read confidently within 22.5° of its direction.

use serde::{Deserialize, Serialize};

use super::bottom::{BottomReading, OptotypeReading};
use crate::observe::{Chart, Optotype};
use crate::settings::Direction;

/// What became of one optotype of the chart.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReadStatus {
    /// Read with confidence, in its direction.
    Correct,
    /// Read with confidence, in another direction: the costly case.
    Wrong,
    /// Found, but not read with confidence (or partly hidden).
    Unreadable,
    /// No ring was found there.
    NotFound,
}

/// One optotype of the chart and what the reading made of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GradedOptotype {
    /// Its gap, m.
    pub gap_m: f64,
    /// Its centre `[right, up]`, m.
    pub centre_m: [f64; 2],
    /// Its gap's direction, rad, and the nearest named direction.
    pub angle_rad: f64,
    /// The named direction.
    pub direction: Direction,
    /// What the reading made of it.
    pub status: ReadStatus,
    /// The direction read, when a ring was found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub read: Option<Direction>,
    /// The confidence of that reading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<f64>,
    /// The acuity model at its centre: camera pixels across its gap, in the worst direction.
    pub pixels_per_gap: f64,
    /// The acuity model: whether its whole ring is visible through the aperture and inside
    /// the image.
    pub visible: bool,
}

/// A reading graded against the chart.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ChartGrade {
    /// The chart's optotypes, in its order.
    pub optotypes: Vec<GradedOptotype>,
    /// The smallest gap read correctly, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smallest_correct_gap_m: Option<f64>,
}

/// Grades `reading` against `chart`.
pub fn grade(reading: &BottomReading, chart: &Chart) -> ChartGrade {
    let optotypes: Vec<GradedOptotype> =
        chart.optotypes.iter().map(|o| graded(reading, o)).collect();
    let smallest_correct_gap_m = optotypes
        .iter()
        .filter(|o| o.status == ReadStatus::Correct)
        .map(|o| o.gap_m)
        .min_by(f64::total_cmp);
    ChartGrade {
        optotypes,
        smallest_correct_gap_m,
    }
}

fn graded(reading: &BottomReading, o: &Optotype) -> GradedOptotype {
    let [x, y] = o.centre;
    let distance = |r: &OptotypeReading| (r.centre_m[0] - x).hypot(r.centre_m[1] - y);
    let found = reading
        .optotypes
        .iter()
        .filter(|r| distance(r) < 0.5 * o.outer_radius() && (r.gap_m / o.gap - 1.0).abs() < 0.5)
        .min_by(|a, b| distance(a).total_cmp(&distance(b)));
    let status = match found {
        None => ReadStatus::NotFound,
        Some(r) if !r.readable => ReadStatus::Unreadable,
        Some(r) => {
            let off = (r.angle_rad - o.angle + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            if off.abs() < std::f64::consts::PI / 8.0 {
                ReadStatus::Correct
            } else {
                ReadStatus::Wrong
            }
        }
    };
    let visible = (0..48).all(|i| {
        let t = f64::from(i) * std::f64::consts::TAU / 48.0;
        let r = o.outer_radius();
        reading.view.visible(x + r * t.cos(), y + r * t.sin(), 0.0)
    });
    GradedOptotype {
        gap_m: o.gap,
        centre_m: o.centre,
        angle_rad: o.angle,
        direction: o.direction(),
        status,
        read: found.map(|r| r.direction),
        confidence: found.map(|r| r.confidence),
        pixels_per_gap: reading.view.pixels_across(x, y, o.gap),
        visible,
    }
}
