//! The one perception chain every command runs — missions, `cylrun perceive`, `cylrun read`,
//! `bench-perception` and `bench-reading` — so that the same image gives the same estimate
//! whichever asks: the rim front end of §III-C ([`perceive`]), then what the bottom circle says.
//! With a prior axis (a second look) the bottom fit gives the axis ([`axis_from_bottom`]);
//! at a first look it gives a near-frontal view's axis or a tilted view's choice between the
//! two circle poses ([`bottom_at_first_look`]).

use nalgebra::Vector3;

use super::{
    BottomFit, BottomPrior, Cue, DecidedBy, Estimate, Failure, Inputs, axis_from_bottom,
    bottom_at_first_look, luminance, perceive, to_gray,
};
use crate::robot::Intrinsics;
use crate::settings::PerceptionSettings;

/// What perception knows of the cavity it looks into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cavity {
    /// The opening's radius, m.
    pub inner_radius_m: f64,
    /// The tube's outer radius, m (the end face's outer edge).
    pub outer_radius_m: f64,
    /// The depth from the opening to the bottom, m; `None` when it is not known, and then the
    /// bottom circle is not looked for.
    pub length_m: Option<f64>,
}

/// An estimate and the bottom fit that shaped it, if any.
#[derive(Clone, Debug)]
pub struct Perceived {
    /// The estimate (camera frame).
    pub estimate: Estimate,
    /// The bottom circle the axis or the choice of hypothesis came from.
    pub bottom: Option<BottomFit>,
}

/// Perceives the cavity in `inputs`: the rim front end, then the bottom step. `prior_axis` is
/// the axis (camera frame) of an earlier estimate, for a second look.
///
/// # Errors
/// [`Failure`] when the rim gives no estimate (its confidence is left to the caller, who
/// compares it with `perception.confidence_min`).
pub fn estimate(
    inputs: &Inputs,
    k: &Intrinsics,
    cavity: &Cavity,
    prior_axis: Option<Vector3<f64>>,
    s: &PerceptionSettings,
) -> Result<Perceived, Failure> {
    let (r, outer) = (cavity.inner_radius_m, cavity.outer_radius_m);
    let mut e = perceive(inputs, k, 2.0 * r, outer / r, s)?;
    let bottom = match (cavity.length_m, prior_axis.filter(|_| s.bottom_axis)) {
        (None, _) => None,
        (Some(length), Some(axis)) => {
            let prior = BottomPrior {
                rim: e.ellipse,
                centre: Vector3::from(e.opening_camera_m),
                axis,
                radius: r,
                length,
                search_deg: s.bottom_search_deg,
            };
            let gray = to_gray(&luminance(&inputs.rgb, k.response));
            let fit = axis_from_bottom(&gray, &inputs.opening, &prior, k, s);
            match &fit {
                Some(fit) => {
                    e.axis_camera = fit.axis_camera;
                    e.decided_by = DecidedBy {
                        cue: Cue::Bottom,
                        strength: 1.0,
                    };
                    // The axis is the bottom's, not one of the rim's two hypotheses.
                    if let Some(evidence) = &e.evidence {
                        e.confidence = evidence.rim_confidence();
                    }
                }
                None => e
                    .warnings
                    .push("no bottom circle matched the edges: the axis is the rim's".to_owned()),
            }
            fit
        }
        (Some(length), None) => bottom_at_first_look(&mut e, inputs, k, r, length, s),
    };
    if e.decided_by.strength < s.confidence_min {
        e.warnings.push(format!(
            "the {} cue decided the axis weakly (strength {:.2})",
            e.decided_by.cue, e.decided_by.strength
        ));
    }
    Ok(Perceived {
        estimate: e,
        bottom,
    })
}
