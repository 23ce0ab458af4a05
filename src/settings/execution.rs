//! Settings of the simulated platform's execution: its tracking error model.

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
}

impl Default for ExecutionSettings {
    fn default() -> Self {
        Self {
            noise_std: vec![0.001],
            bias: vec![0.0],
            rng_seed: 1,
            realtime_factor: 0.0,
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
