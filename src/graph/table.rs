//! The terms of a state as a table: value, bound, weighted cost, margin — for reports and
//! `cylrun solve`.

use serde::{Deserialize, Serialize};

use super::compiled::Graph;
use super::terms::Terms;

/// Priority of a term: hard (0) before quality (1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// Priority 0: part of J_hard.
    Hard,
    /// Priority 1: part of J_quality.
    Quality,
}

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TermValue {
    /// Term name.
    pub name: String,
    /// Hard or quality.
    pub priority: Priority,
    /// Its value (SI: rad, m, or dimensionless).
    pub value: f64,
    /// Lower bound of a hard term.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper bound of a hard term.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Its weighted contribution to its cost.
    pub cost: f64,
    /// Distance inside the bounds of a hard term (negative when violated).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

fn hard(
    name: &'static str,
    value: f64,
    min: Option<f64>,
    max: Option<f64>,
    weight: f64,
) -> TermValue {
    let margin = match (min, max) {
        (Some(lo), Some(hi)) => (value - lo).min(hi - value),
        (Some(lo), None) => value - lo,
        (None, Some(hi)) => hi - value,
        (None, None) => 0.0,
    };
    let v = (-margin).max(0.0);
    TermValue {
        name: name.to_owned(),
        priority: Priority::Hard,
        value,
        min,
        max,
        cost: weight * v * v,
        margin: Some(margin),
    }
}

fn soft(name: &'static str, value: f64, cost: f64) -> TermValue {
    TermValue {
        name: name.to_owned(),
        priority: Priority::Quality,
        value,
        min: None,
        max: None,
        cost,
        margin: None,
    }
}

impl Graph {
    /// Every term at `terms`, hard ones first.
    pub fn table(&self, terms: &Terms) -> Vec<TermValue> {
        let c = &self.constraints;
        let h = &self.hard;
        let w = &self.quality;
        let mut rows = vec![
            hard(
                "axis_error",
                terms.axis_error,
                None,
                Some(c.axis_max_rad),
                h.axis,
            ),
            hard(
                "lateral_error",
                terms.lateral_error,
                None,
                Some(c.lateral_max_m),
                h.lateral,
            ),
            hard(
                "axial_distance",
                terms.axial_distance,
                Some(c.standoff_min_m),
                Some(c.standoff_max_m),
                h.standoff,
            ),
            TermValue {
                cost: h.bounds * terms.bound,
                ..hard("joint_bounds", terms.bound, None, Some(0.0), 0.0)
            },
        ];
        if let (Some(d), Some(term)) = (terms.clearance, self.clearance_term()) {
            rows.push(hard(
                "scene_clearance",
                d,
                Some(term.min),
                None,
                h.clearance,
            ));
        }
        if let Some(depth) = terms.collision {
            rows.push(hard("collision", depth, None, Some(0.0), h.collision));
        }
        if let (Some(px), Some((_, required))) = (terms.gap_pixels, c.acuity()) {
            rows.push(hard("gap_pixels", px, Some(required), None, h.acuity));
        }
        if let Some(ring) = terms.acuity_ring {
            rows.push(hard("acuity_ring", ring, None, Some(0.0), h.acuity));
        }
        if let Some(v) = terms.image_outside {
            rows.push(hard("bottom_in_image", v, None, Some(0.0), h.in_image));
        }
        let standoff = terms.axial_distance - c.standoff_desired_m;
        rows.extend([
            soft("motion", terms.motion, w.motion * terms.motion),
            soft("wrist_motion", terms.wrist, w.wrist * terms.wrist),
            soft("joint_limit_margin", terms.limit, w.limit * terms.limit),
            soft(
                "axis_quality",
                terms.axis_error,
                w.axis * terms.axis_error.powi(2),
            ),
            soft(
                "lateral_quality",
                terms.lateral_error,
                w.lateral * terms.lateral_error.powi(2),
            ),
            soft("standoff_quality", standoff, w.standoff * standoff.powi(2)),
            soft("gaze", terms.gaze_error, w.gaze * terms.gaze_error.powi(2)),
        ]);
        rows
    }

    /// Names of the hard terms violated at `terms`.
    pub fn violated_terms(&self, terms: &Terms) -> Vec<String> {
        self.table(terms)
            .into_iter()
            .filter(|r| r.priority == Priority::Hard && r.cost > 0.0)
            .map(|r| r.name)
            .collect()
    }
}
