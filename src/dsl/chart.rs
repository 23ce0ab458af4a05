//! The chart at a cavity's bottom as a spec gives it: Landolt-C optotypes, and what reading
//! it requires.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::units::Length;
use crate::settings::Direction;

/// The optotypes on a cavity's bottom, in the chart frame (README, "The chart frame").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChartSpec {
    /// The Landolt C's: outer diameter 5 × gap, stroke = gap.
    pub landolt: Vec<OptotypeSpec>,
    /// Where optotypes without a `centre` go (default `row`).
    #[serde(default)]
    pub layout: Layout,
}

/// One Landolt C.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OptotypeSpec {
    /// The gap (and stroke) width.
    pub gap: Length,
    /// Where the gap opens.
    pub orientation: Direction,
    /// Its centre on the bottom, `[right, up]` from the bottom's centre (default: by `layout`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre: Option<[Length; 2]>,
}

/// How optotypes without a centre are placed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// Side by side, left to right in the order given, centred on the bottom, an edge-to-edge
    /// spacing of the larger neighbour's gap (at least 2 mm).
    #[default]
    Row,
    /// All centred on the bottom's centre (nested rings: each gap at least 5/3 of the next).
    Concentric,
}

/// What reading a target's bottom requires for success.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReadSpec {
    /// The ring of this gap must be read with confidence (and, with a truth, correctly).
    pub gap: Length,
}
