//! The `execution:` section: the simulated platform's tracking error and segmenter faults.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::{ExecutionSettings, MaskFaultKind, MaskSource};

use crate::dsl::units::Angle;

/// The simulated platform's tracking error: measured = commanded + bias + N(0, σ²) per joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ExecutionSpec {
    /// σ of the Gaussian tracking error, per joint or one for all.
    pub noise_std: Vec<Angle>,
    /// Constant bias per joint (or one for all).
    pub bias: Vec<Angle>,
    /// Seed of the noise generator.
    pub rng_seed: u64,
    /// Playback speed of the simulated platform: 1 is real time, 0 replays instantly.
    pub realtime_factor: f64,
    /// A real segmenter's faults in the simulated camera's masks (none by default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mask_faults: Option<MaskFaultsSpec>,
    /// Where the simulated camera's masks come from: `rendered` (default, the renderer's) or
    /// `segmenter` (the learned segmenter of `perception.segmenter`, on the rendered image).
    #[serde(skip_serializing_if = "MaskSource::is_rendered")]
    pub masks: MaskSource,
}

/// A learned segmenter's faults, all at once (bench-perception's `combined` set: masks eroded
/// or dilated by 1–3 px, a leak blob at the rim, 3–6 holes, an occluder on a quarter of the
/// images), in the named targets' masks of the simulated camera's first captures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MaskFaultsSpec {
    /// What the faults are: `combined` (default), `leak`, `wrong_pipe` or `flipped_body`.
    #[serde(default)]
    pub kind: MaskFaultKind,
    /// The targets whose masks carry the faults (ids).
    pub targets: Vec<String>,
    /// How many captures, from the first, carry them (the survey capture is the first).
    #[serde(default = "one")]
    pub captures: u64,
    /// Seed of the faults; capture `i` uses `seed + i`.
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

impl Default for ExecutionSpec {
    fn default() -> Self {
        let e = ExecutionSettings::default();
        Self {
            noise_std: e.noise_std.into_iter().map(Angle).collect(),
            bias: e.bias.into_iter().map(Angle).collect(),
            rng_seed: e.rng_seed,
            realtime_factor: e.realtime_factor,
            mask_faults: None,
            masks: MaskSource::Rendered,
        }
    }
}
