//! The held-out protocol of `bench-perception` and `bench-reading`: two disjoint sets of views,
//! fixed here before any setting was chosen on them. Settings are chosen on `tune`; the README's
//! tables and the confidence's reliability are measured on `heldout`.

use rand::RngExt;
use serde::{Deserialize, Serialize};

/// A set of benchmark views.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Where settings are chosen.
    Tune,
    /// Where results are reported: other seeds, another backdrop and light.
    Heldout,
}

/// The split's seeds: `seed` offset into a stream of its own (no seed below 2³² is shared
/// between the splits or with a run without a split).
const STREAM: [u64; 2] = [0x7475_6e65_0000_0000, 0x6865_6c64_0000_0000];

impl Split {
    /// The seed of the split's view generator for the user's `seed`.
    pub fn seed(self, seed: u64) -> u64 {
        STREAM[self as usize].wrapping_add(seed)
    }

    /// The backdrop's grey level drawn from `u` ∈ [0, 1): `tune` 0.45–0.65 (about the
    /// unsplit views' 0.57), `heldout` 0.25–0.45 or 0.66–0.85.
    pub fn backdrop_grey(self, u: f64) -> f64 {
        match self {
            Self::Tune => 0.45 + 0.2 * u,
            Self::Heldout if u < 0.5 => 0.25 + 0.4 * u,
            Self::Heldout => 0.66 + 0.38 * (u - 0.5),
        }
    }

    /// The room light's sideways component from `u` ∈ [0, 1): `tune` from the left
    /// (−0.5–0), `heldout` from the right (0–0.5).
    pub fn light_x(self, u: f64) -> f64 {
        match self {
            Self::Tune => -0.5 * u,
            Self::Heldout => 0.5 * u,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tune => "tune",
            Self::Heldout => "heldout",
        }
    }
}

/// A view's backdrop colour and room light's sideways component, drawn from `rng`: in
/// `split`'s scenes, or without one the unsplit views' mid grey and light from either side.
pub fn backdrop_and_light(split: Option<Split>, rng: &mut impl RngExt) -> ([f64; 3], f64) {
    match split {
        None => ([0.55, 0.57, 0.6], rng.random_range(-0.5..=0.5)),
        Some(split) => {
            let grey = split.backdrop_grey(rng.random());
            (
                [grey - 0.02, grey, grey + 0.03],
                split.light_x(rng.random()),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_splits_share_no_seed_and_no_backdrop() {
        for s in [0, 1, 7, u64::from(u32::MAX)] {
            assert_ne!(Split::Tune.seed(s), Split::Heldout.seed(s));
            assert!(Split::Tune.seed(s) > u64::from(u32::MAX));
        }
        for k in 0..100 {
            let u = f64::from(k) / 100.0;
            let (t, h) = (
                Split::Tune.backdrop_grey(u),
                Split::Heldout.backdrop_grey(u),
            );
            assert!((0.45..0.65).contains(&t), "{t}");
            assert!(!(0.45..=0.65).contains(&h), "{h}");
            assert!(Split::Tune.light_x(u) <= 0.0 && Split::Heldout.light_x(u) >= 0.0);
        }
    }
}
