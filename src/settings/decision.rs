//! How strongly each cue decides what the rim leaves open (`perception.decision`): the strength
//! of the cue that chose an estimate's axis bounds its confidence, so a weak cue never decides
//! with full confidence.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::Problems;

/// How strongly each cue decides (`perception.decision`), with defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "DecisionSpec")]
pub struct DecisionSettings {
    /// A scoring cue's (side lines', body's) choice between the two circle-pose hypotheses has
    /// strength 0 at this relative score margin (winner − loser over winner) …
    pub margin_weak: f64,
    /// … and strength 1 at this one (linear between; ½ at 0.3 by default, where gross errors
    /// began on `cylrun bench-perception --seed 1`).
    pub margin_strong: f64,
    /// The body cue (eq:body_cues) has strength 0 when the body's centroid lies within this
    /// many rim diameters of the rim's centre (it barely reaches past the end face, and mask
    /// noise sets its direction) …
    pub reach_weak: f64,
    /// … and its full strength beyond this. Chosen on `bench-perception --split tune --masks
    /// segmenter --seed 3`: below 0.2, 2 of 6 body-decided views were gross errors (one
    /// confident); above, 8 of 161, none confident.
    pub reach_strong: f64,
    /// The mask cues (side lines, body) have strength 0 when this fraction of the body
    /// mask's outline, past the end face, lies on an edge of the image
    /// (`perceive::outline_support`) …
    pub outline_weak: f64,
    /// … and their full strength above this. Chosen on `bench-perception --split tune --seed
    /// 1 --n 200`: with the renderer's masks 177 of 178 views were at 0.9 or more; with the
    /// body mask mirrored through the opening (`--degradation flipped_body`) 173 of 179 were
    /// below 0.1 and none above 0.5. The segmenter's masks were at 0.3–1.0 on those views but
    /// at 0.25–0.4 on pipes of `specs/astm_bottom_segmented.yaml`, whose bodies meet the rail
    /// without an edge, and a mirrored body mask in that rail at 0.18
    /// (`tests/it/gate.rs`): a ramp from 0.2 to 0.5 lost a pipe of that mission, 0.05–0.25
    /// acted on the mirrored mask.
    pub outline_strong: f64,
    /// The strength of the rim's own axis in a near-frontal view (ρ above
    /// `near_frontal_ratio`) that no bottom circle corrected: the rim leaves the tilt
    /// ill-conditioned there (dτ = dρ / sin τ). Chosen on `bench-perception --split tune`,
    /// where such views at tilts under 3° were 5.5–12.7° off in axis: below `confidence_min`.
    pub near_frontal_rim: f64,
    /// A view is also near-frontal when its rim's major and minor axes differ by less than
    /// this, px: a tilt the ellipse cannot resolve (a pixel or two of fitting error at a
    /// rim 50 px across is a ρ of 0.96, a tilt of 16°).
    pub unresolved_tilt_px: f64,
    /// Hypotheses whose axes are closer than this are one answer, whichever is chosen, deg …
    pub same_axis_deg: f64,
    /// … when their centres are also closer than this, m.
    pub same_centre_m: f64,
    /// How far each hypothesis's bottom circle is searched from its axis at a first look, deg:
    /// enough for the rim's own error (a degree or two on a sound fit), far less than the two
    /// hypotheses are apart (about twice the tilt).
    pub bottom_choice_search_deg: f64,
    /// How many times better (chamfer, px) one hypothesis's bottom must match than the
    /// other's to choose it.
    pub bottom_choice_ratio: f64,
}

impl Default for DecisionSettings {
    fn default() -> Self {
        Self {
            margin_weak: 0.15,
            margin_strong: 0.45,
            reach_weak: 0.1,
            reach_strong: 0.2,
            outline_weak: 0.1,
            outline_strong: 0.3,
            near_frontal_rim: 0.3,
            unresolved_tilt_px: 3.0,
            same_axis_deg: 5.0,
            same_centre_m: 0.005,
            bottom_choice_search_deg: 3.0,
            bottom_choice_ratio: 2.0,
        }
    }
}

impl DecisionSettings {
    /// The strength of a scoring cue's choice with relative score margin `margin`.
    pub fn margin_strength(&self, margin: f64) -> f64 {
        ((margin - self.margin_weak) / (self.margin_strong - self.margin_weak)).clamp(0.0, 1.0)
    }

    /// The strength of the body cue whose centroid is `reach` rim diameters from the rim's
    /// centre.
    pub fn reach_strength(&self, reach: f64) -> f64 {
        ((reach - self.reach_weak) / (self.reach_strong - self.reach_weak)).clamp(0.0, 1.0)
    }

    /// The strength of the mask cues when `support` of the body mask's outline lies on an
    /// image edge.
    pub fn outline_strength(&self, support: f64) -> f64 {
        ((support - self.outline_weak) / (self.outline_strong - self.outline_weak)).clamp(0.0, 1.0)
    }

    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut out = Problems::default();
        let mut need = |ok: bool, field: &'static str, what: &str| {
            out.require(ok, "perception.decision", field, what)
        };
        let fraction = |v: f64| (0.0..=1.0).contains(&v);
        need(
            fraction(self.margin_weak),
            "margin_weak",
            "a margin in [0, 1]",
        );
        need(
            fraction(self.margin_strong) && self.margin_strong > self.margin_weak,
            "margin_strong",
            "a margin in [0, 1] above margin_weak",
        );
        need(
            self.reach_weak.is_finite() && self.reach_weak >= 0.0,
            "reach_weak",
            "a distance not negative",
        );
        need(
            self.reach_strong.is_finite() && self.reach_strong > self.reach_weak,
            "reach_strong",
            "a distance above reach_weak",
        );
        need(
            fraction(self.outline_weak),
            "outline_weak",
            "a fraction in [0, 1]",
        );
        need(
            fraction(self.outline_strong) && self.outline_strong > self.outline_weak,
            "outline_strong",
            "a fraction in [0, 1] above outline_weak",
        );
        need(
            fraction(self.near_frontal_rim),
            "near_frontal_rim",
            "a strength in [0, 1]",
        );
        need(
            self.unresolved_tilt_px.is_finite() && self.unresolved_tilt_px >= 0.0,
            "unresolved_tilt_px",
            "a length not negative",
        );
        need(
            (0.0..=90.0).contains(&self.same_axis_deg),
            "same_axis_deg",
            "an angle in [0, 90] degrees",
        );
        need(
            self.same_centre_m.is_finite() && self.same_centre_m >= 0.0,
            "same_centre_m",
            "a distance not negative",
        );
        need(
            (0.1..=30.0).contains(&self.bottom_choice_search_deg),
            "bottom_choice_search_deg",
            "an angle in [0.1, 30] degrees",
        );
        need(
            self.bottom_choice_ratio.is_finite() && self.bottom_choice_ratio >= 1.0,
            "bottom_choice_ratio",
            "a ratio of at least 1",
        );
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_a_reversed_ramp_is_refused() {
        assert!(DecisionSettings::default().validate().into_vec().is_empty());
        let reversed = DecisionSettings {
            margin_strong: 0.1,
            ..DecisionSettings::default()
        };
        let problems = reversed.validate().into_vec();
        assert_eq!(problems.len(), 1);
        assert_eq!(problems[0].field, "margin_strong");
        let s = DecisionSettings::default();
        assert!((s.margin_strength(0.3) - 0.5).abs() < 1e-12);
        assert_eq!(s.margin_strength(0.0), 0.0);
        assert_eq!(s.margin_strength(0.9), 1.0);
    }
}
