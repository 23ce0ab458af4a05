//! The `execution:` section: the simulated platform's tracking error.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::ExecutionSettings;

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
}

impl Default for ExecutionSpec {
    fn default() -> Self {
        let e = ExecutionSettings::default();
        Self {
            noise_std: e.noise_std.into_iter().map(Angle).collect(),
            bias: e.bias.into_iter().map(Angle).collect(),
            rng_seed: e.rng_seed,
            realtime_factor: e.realtime_factor,
        }
    }
}
