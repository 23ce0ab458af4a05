//! The eight directions a Landolt C's gap is named by (the chart frame: README, "Reading the
//! chart"), shared by the spec, the renderer, the reading and the report.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The eight gap directions, as seen looking into the cavity with the chart's up at the top.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// 0°.
    Right,
    /// 45°.
    UpRight,
    /// 90°.
    Up,
    /// 135°.
    UpLeft,
    /// 180°.
    Left,
    /// 225°.
    DownLeft,
    /// 270°.
    Down,
    /// 315°.
    DownRight,
}

impl Direction {
    /// Every direction, counter-clockwise from `right`.
    pub const ALL: [Self; 8] = [
        Self::Right,
        Self::UpRight,
        Self::Up,
        Self::UpLeft,
        Self::Left,
        Self::DownLeft,
        Self::Down,
        Self::DownRight,
    ];

    /// The angle from `right`, counter-clockwise, rad.
    pub fn angle(self) -> f64 {
        let k = Self::ALL.iter().position(|d| *d == self).unwrap_or(0);
        k as f64 * std::f64::consts::FRAC_PI_4
    }

    /// The direction nearest an angle (rad, counter-clockwise from `right`).
    pub fn nearest(angle: f64) -> Self {
        let k = (angle / std::f64::consts::FRAC_PI_4).round() as i64;
        Self::ALL[k.rem_euclid(8) as usize]
    }

    /// The arrow a summary prints.
    pub fn arrow(self) -> char {
        ['→', '↗', '↑', '↖', '←', '↙', '↓', '↘']
            [Self::ALL.iter().position(|d| *d == self).unwrap_or(0)]
    }
}
