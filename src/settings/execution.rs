//! Settings of the simulated platform: its tracking error model and its segmenter's faults.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::Problems;

/// Tracking error model: measured = commanded + bias + N(0, σ²), per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct ExecutionSettings {
    /// σ per joint (or one value for all), rad.
    pub noise_std: Vec<f64>,
    /// Bias per joint (or one value for all), rad.
    pub bias: Vec<f64>,
    /// Seed of the noise.
    pub rng_seed: u64,
    /// Playback speed: 1 real time, 0 instant.
    pub realtime_factor: f64,
    /// Faults of a real segmenter in the simulated camera's masks, when asked for.
    pub mask_faults: Option<MaskFaults>,
    /// Where the simulated camera's masks come from.
    pub masks: MaskSource,
}

/// What is wrong with a faulty target's masks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MaskFaultKind {
    /// A learned segmenter's faults all at once (bench-perception's `combined`).
    #[default]
    Combined,
    /// The opening mask spills across the rim into the background (bench-perception's `leak`).
    Leak,
    /// The masks are another target's in the same image (the next one in the spec that shows):
    /// perception then sees a sound pipe, the wrong one.
    WrongPipe,
    /// The body mask mirrored through the opening's centre: the body cues point the wrong way.
    FlippedBody,
}

/// Where the simulated camera's masks come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MaskSource {
    /// The renderer's: exact, every target's own.
    #[default]
    Rendered,
    /// The learned segmenter's (`perception.segmenter`) on the rendered image; each pipe it
    /// finds is given to the target whose rendered opening it overlaps most.
    Segmenter,
    /// None: the image alone, as a real camera gives. The runner segments it with
    /// `perception.segmenter` and tells the pipes apart by each target's `expected` opening.
    None,
}

impl MaskSource {
    /// Whether the masks are the renderer's (the default, left out of reports).
    pub fn is_rendered(&self) -> bool {
        *self == Self::Rendered
    }
}

/// A learned segmenter's faults, all at once (bench-perception's `combined` set: masks eroded
/// or dilated by 1–3 px, a leak blob at the rim, holes, an occluder on a quarter of the
/// images), given to chosen targets' masks in the simulated camera's first captures: how a
/// mission copes with masks that are not the renderer's.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MaskFaults {
    /// What the faults are.
    pub kind: MaskFaultKind,
    /// The targets whose masks carry the faults (ids).
    pub targets: Vec<String>,
    /// How many captures, from the first, carry them.
    pub captures: u64,
    /// Seed of the faults; capture `i` uses `seed + i`.
    pub seed: u64,
}

impl Default for ExecutionSettings {
    fn default() -> Self {
        Self {
            noise_std: vec![0.001],
            bias: vec![0.0],
            rng_seed: 1,
            realtime_factor: 0.0,
            mask_faults: None,
            masks: MaskSource::Rendered,
        }
    }
}

impl ExecutionSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        for (name, values) in [("noise_std", &self.noise_std), ("bias", &self.bias)] {
            for (i, v) in values.iter().enumerate() {
                p.finite(format!("{name}/{i}"), *v, name);
            }
        }
        for (i, v) in self.noise_std.iter().enumerate() {
            p.non_negative(format!("noise_std/{i}"), *v, "σ");
        }
        p.non_negative(
            "realtime_factor",
            self.realtime_factor,
            "the realtime factor",
        );
        p
    }

    /// The same model with one value per joint (a single value broadcasts to every joint).
    #[must_use]
    pub fn per_joint(&self, joints: usize) -> Self {
        let spread = |v: &[f64]| match v {
            [one] => vec![*one; joints],
            many => many.to_vec(),
        };
        Self {
            noise_std: spread(&self.noise_std),
            bias: spread(&self.bias),
            ..self.clone()
        }
    }
}
