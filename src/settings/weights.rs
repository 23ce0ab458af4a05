//! Weights of the hard cost (eq:hard_cost) and the quality cost (eq:quality_cost). The paper
//! gives none; these are measured defaults (README, "The pipeline"). Plain numbers, so the DSL
//! takes this type as it is.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::Problems;

/// Weights of the hard cost (eq:hard_cost) and the quality cost (eq:quality_cost).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "WeightsSpec")]
pub struct Weights {
    /// Hard-cost weights (priority 0).
    pub hard: HardWeights,
    /// Quality-cost weights (priority 1).
    pub quality: QualityWeights,
}

/// Weights of eq:hard_cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "HardWeightsSpec")]
pub struct HardWeights {
    /// w_a^h on `[e_axis − θ_max]_+²`, 1/rad².
    pub axis: f64,
    /// w_l^h on `[e_lat − e_lat,max]_+²`, 1/m².
    pub lateral: f64,
    /// w_s^h on the standoff violations, 1/m².
    pub standoff: f64,
    /// w_b^h on E_bound (eq:bound_cost).
    pub bounds: f64,
    /// Weight of the optional clearance term `[c_min − c]_+²`, 1/m².
    pub clearance: f64,
    /// Weight of the optional acuity term `[Z_b − Z_max]_+²`, 1/m².
    pub acuity: f64,
    /// Weight of the optional in-image term (`visibility_model: in_image`) on the squared view
    /// angle by which the bottom circle leaves the image, 1/rad².
    pub in_image: f64,
    /// Weight of the collision term (`solver.collision_aware`) on the squared summed
    /// penetration depth of the goal state, 1/m².
    pub collision: f64,
}

impl Default for HardWeights {
    fn default() -> Self {
        Self {
            axis: 1.0,
            lateral: 25.0,
            standoff: 25.0,
            bounds: 10.0,
            clearance: 25.0,
            acuity: 25.0,
            in_image: 1.0,
            collision: 100.0,
        }
    }
}

/// Weights of eq:quality_cost and the margin m̄₀ of eq:limit_margin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "QualityWeightsSpec")]
pub struct QualityWeights {
    /// w_m on E_motion.
    pub motion: f64,
    /// w_w on E_wrist.
    pub wrist: f64,
    /// w_j on E_limit.
    pub limit: f64,
    /// m̄₀: normalized joint-limit margin below which E_limit grows.
    pub limit_margin: f64,
    /// w_a^q on e_axis², 1/rad².
    pub axis: f64,
    /// w_l^q on e_lat², 1/m².
    pub lateral: f64,
    /// w_s^q on (d_axial − d_desired)², 1/m².
    pub standoff: f64,
    /// w_g on e_gaze², 1/rad².
    pub gaze: f64,
}

impl Default for QualityWeights {
    fn default() -> Self {
        Self {
            motion: 1.0,
            wrist: 0.5,
            limit: 1.0,
            limit_margin: 0.1,
            axis: 10.0,
            lateral: 4000.0,
            standoff: 10.0,
            gaze: 10.0,
        }
    }
}

impl Weights {
    /// Every weight that cannot work (each must be finite and not negative).
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        let h = &self.hard;
        for (name, v) in [
            ("axis", h.axis),
            ("lateral", h.lateral),
            ("standoff", h.standoff),
            ("bounds", h.bounds),
            ("clearance", h.clearance),
            ("acuity", h.acuity),
            ("in_image", h.in_image),
            ("collision", h.collision),
        ] {
            p.non_negative(format!("hard/{name}"), v, "a weight");
        }
        let q = &self.quality;
        for (name, v) in [
            ("motion", q.motion),
            ("wrist", q.wrist),
            ("limit", q.limit),
            ("limit_margin", q.limit_margin),
            ("axis", q.axis),
            ("lateral", q.lateral),
            ("standoff", q.standoff),
            ("gaze", q.gaze),
        ] {
            p.non_negative(format!("quality/{name}"), v, "a weight");
        }
        p
    }
}
