//! Beyond the paper: what the cavity's bottom tells a first look. The rim alone leaves two
//! things open that the bottom circle, `length` down the axis, settles: the axis of a
//! near-frontal view, where the rim's tilt is ill-conditioned, and which of the two circle-pose
//! hypotheses of a tilted view is the cavity (they put the bottom in different places).

use nalgebra::Vector3;

use super::bottom::{BottomEdges, best_bottom};
use super::front_end::{hypotheses_agree, near_frontal};
use super::{BottomFit, BottomPrior, Cue, DecidedBy, Estimate, Inputs, luminance, to_gray};
use crate::robot::Intrinsics;
use crate::settings::PerceptionSettings;

/// The bottom's word on `e` at a first look, for a cavity of radius `radius` and depth
/// `length` (m): a near-frontal view's axis ([`frontal_axis`]), or a tilted view's choice of
/// hypothesis ([`hypothesis_by_bottom`]). The fit it used, if any.
pub fn bottom_at_first_look(
    e: &mut Estimate,
    inputs: &Inputs,
    k: &Intrinsics,
    radius: f64,
    length: f64,
    s: &PerceptionSettings,
) -> Option<BottomFit> {
    let frontal = near_frontal(e, s);
    let choosing =
        s.bottom_choice && !hypotheses_agree(e, &s.decision) && length * tilt(e).tan() <= radius;
    if !s.bottom_axis || !(frontal || choosing) {
        return None;
    }
    // The rim's box and a margin: the bottom lies inside the rim.
    let (x0, y0, w, h) = rim_box(e, inputs.rgb.dimensions());
    let rgb = image::imageops::crop_imm(&inputs.rgb, x0, y0, w, h).to_image();
    let gray = to_gray(&luminance(&rgb, k.response));
    // Inside the rim and not outside the body: an occluder's edges are not the bottom's.
    let inside = image::GrayImage::from_fn(w, h, |x, y| {
        let (u, v) = (x + x0, y + y0);
        let on = e.ellipse.contains(f64::from(u), f64::from(v))
            && inputs.body.get_pixel(u, v).0[0] > 127;
        image::Luma([if on { 255 } else { 0 }])
    });
    let look = Look {
        edges: BottomEdges::new(&gray, &inside, (x0, y0), s),
        k,
        radius,
        length,
        s,
    };
    if frontal {
        frontal_axis(e, &look)
    } else {
        hypothesis_by_bottom(e, &look)
    }
}

/// The box (x, y, width, height) of the rim's ellipse grown by [`BOX_MARGIN_PX`], within an
/// image of `size`.
fn rim_box(e: &Estimate, size: (u32, u32)) -> (u32, u32, u32, u32) {
    let reach = 0.5 * e.ellipse.major + BOX_MARGIN_PX;
    let clamp = |c: f64, n: u32| c.clamp(0.0, f64::from(n)) as u32;
    let (x0, y0) = (
        clamp(e.ellipse.u - reach, size.0),
        clamp(e.ellipse.v - reach, size.1),
    );
    let (x1, y1) = (
        clamp((e.ellipse.u + reach).ceil(), size.0),
        clamp((e.ellipse.v + reach).ceil(), size.1),
    );
    (x0, y0, (x1 - x0).max(1), (y1 - y0).max(1))
}

/// How far the crop reaches beyond the rim, px: the edge filters' support, and more.
const BOX_MARGIN_PX: f64 = 12.0;

/// What the bottom fits of one image share.
struct Look<'a> {
    edges: BottomEdges,
    k: &'a Intrinsics,
    radius: f64,
    length: f64,
    s: &'a PerceptionSettings,
}

impl Look<'_> {
    /// The best bottom circle from `centre` and `axis` within `search_deg`, however poorly it
    /// matches (`None` when too little of it is visible).
    fn best(
        &self,
        e: &Estimate,
        centre: [f64; 3],
        axis: [f64; 3],
        search_deg: f64,
    ) -> Option<BottomFit> {
        let prior = BottomPrior {
            rim: e.ellipse,
            centre: Vector3::from(centre),
            axis: Vector3::from(axis),
            radius: self.radius,
            length: self.length,
            search_deg,
        };
        best_bottom(&self.edges, &prior, self.k, self.s)
    }
}

/// A near-frontal view (ρ above `near_frontal_ratio`): seen within a few degrees of its axis,
/// the rim leaves the tilt ill-conditioned (dτ = dρ / sin τ) and its axis can be 10–13° off;
/// the bottom circle is shifted against the rim by about f L tan φ / Z pixels
/// ([`axis_from_bottom`]). The fit searches within `bottom_search_frontal_deg` of the rim's
/// axis, among the edges inside the rim's ellipse (not the opening mask, which a segmenter's
/// error moves) and the body mask (not an occluder's). When the two circle-pose hypotheses
/// differ, the search runs from each, and the bottom must tell them apart: its two fits agree
/// (within `decision.same_axis_deg`), or one matches `decision.bottom_choice_ratio` times
/// better (a fit found only near the wrong hypothesis's axis is no verdict: a body mask
/// that chose it shapes the bottom's search region too). On a match the estimate's axis
/// becomes the bottom's; otherwise the estimate is left as it is.
fn frontal_axis(e: &mut Estimate, look: &Look<'_>) -> Option<BottomFit> {
    let max = look.s.bottom_max_chamfer_px;
    let from = |pose: &super::Pose| {
        look.best(
            e,
            pose.opening_camera_m,
            pose.axis_camera,
            look.s.bottom_search_frontal_deg,
        )
    };
    let chosen = from(&e.hypotheses[e.chosen].pose);
    let (winner, fit) = if hypotheses_agree(e, &look.s.decision) || !look.s.bottom_choice {
        (e.chosen, chosen.filter(|fit| fit.chamfer_px <= max)?)
    } else {
        let other = from(&e.hypotheses[1 - e.chosen].pose);
        let fits = [chosen, other];
        let same = match fits {
            [Some(a), Some(b)] => {
                let angle = Vector3::from(a.axis_camera).angle(&Vector3::from(b.axis_camera));
                angle.to_degrees() < look.s.decision.same_axis_deg
            }
            _ => false,
        };
        // Index 0 is the chosen hypothesis's search, 1 the other's.
        let better = if same {
            Some(usize::from(
                fits[1].map(|f| f.chamfer_px) < fits[0].map(|f| f.chamfer_px),
            ))
        } else {
            bottom_verdict(fits, max, look.s.decision.bottom_choice_ratio)
        }?;
        let fit = fits[better].filter(|fit| fit.chamfer_px <= max)?;
        // Both searches found the one bottom: the hypothesis nearer its axis is the cavity.
        let off = |h: usize| {
            Vector3::from(e.hypotheses[h].pose.axis_camera).angle(&Vector3::from(fit.axis_camera))
        };
        let winner = match (same, better) {
            (true, _) => usize::from(off(1) < off(0)),
            (false, 0) => e.chosen,
            (false, _) => 1 - e.chosen,
        };
        (winner, fit)
    };
    if winner != e.chosen {
        e.warnings.push(format!(
            "the bottom circle matches the other circle-pose hypothesis ({:.2} px): it was chosen over the body cues' choice",
            fit.chamfer_px
        ));
        e.chosen = winner;
        e.opening_camera_m = e.hypotheses[winner].pose.opening_camera_m;
    }
    e.axis_camera = fit.axis_camera;
    e.decided_by = DecidedBy {
        cue: Cue::Bottom,
        strength: 1.0,
    };
    if let Some(evidence) = e.evidence.as_mut() {
        evidence.hypothesis_choice = e.decided_by.strength;
        e.confidence = evidence.confidence();
    }
    e.warnings.retain(|w| !w.starts_with("near-frontal view"));
    e.warnings.push(format!(
        "near-frontal view (ρ = {:.3}): the axis is the bottom circle's, {:.1}° from the rim's",
        e.geometry.ratio,
        fit.correction_rad.to_degrees()
    ));
    Some(fit)
}

/// A tilted view whose two circle-pose hypotheses differ: each puts the bottom circle
/// somewhere else, so each is matched within `decision.bottom_choice_search_deg` of its own
/// axis. When one matches (within `bottom_max_chamfer_px`) `decision.bottom_choice_ratio`
/// times better than the other,
/// the bottom has chosen. Agreeing with the body cues, the choice is safe (1). Disagreeing,
/// the bottom's hypothesis is taken, and the choice's safety is what the cues' was not
/// (1 − theirs): a bottom that overturns a sure cue leaves the estimate unconfident, one that
/// overturns an undecided cue is trusted. When neither matches, or both alike, the cues'
/// choice stands.
///
/// Tried only while the bottom is shifted by at most its radius against the opening (L tan τ ≤ r,
/// τ the tilt off the viewing ray, the same for both hypotheses): beyond, a thin crescent of
/// it shows, and the inner wall's shadow line matched the other hypothesis's bottom better
/// (on the benchmark's views at 26–29° of tilt, L = 2.2 r).
fn hypothesis_by_bottom(e: &mut Estimate, look: &Look<'_>) -> Option<BottomFit> {
    let [a, b] = e.hypotheses.map(|h| {
        look.best(
            e,
            h.pose.opening_camera_m,
            h.pose.axis_camera,
            look.s.decision.bottom_choice_search_deg,
        )
    });
    let winner = bottom_verdict(
        [a, b],
        look.s.bottom_max_chamfer_px,
        look.s.decision.bottom_choice_ratio,
    )?;
    let fit = [a, b][winner]?;
    let evidence = e.evidence.as_mut()?;
    evidence.hypothesis_choice =
        choice_after_bottom(winner == e.chosen, evidence.hypothesis_choice);
    e.decided_by = DecidedBy {
        cue: Cue::Bottom,
        strength: evidence.hypothesis_choice,
    };
    if winner != e.chosen {
        e.warnings.push(format!(
            "the bottom circle matches the other circle-pose hypothesis ({:.2} px against {:.2}): it was chosen over the body cues' choice",
            fit.chamfer_px,
            [a, b][e.chosen].map_or(f64::NAN, |f| f.chamfer_px)
        ));
        e.chosen = winner;
        e.opening_camera_m = e.hypotheses[winner].pose.opening_camera_m;
    }
    // The bottom's axis, refined within a few degrees of the hypothesis's: on the clean
    // views it took the axis p90 from 2.4° to 0.9°.
    e.axis_camera = fit.axis_camera;
    e.confidence = evidence.confidence();
    Some(fit)
}

/// Which hypothesis's bottom match settles the choice: the one within `max_chamfer_px`
/// `ratio` times better than the other; none when either is unseen or they match alike.
fn bottom_verdict(fits: [Option<BottomFit>; 2], max_chamfer_px: f64, ratio: f64) -> Option<usize> {
    let [a, b] = fits.map(|f| f.map(|f| f.chamfer_px));
    let (a, b) = (a?, b?);
    let decisive = |win: f64, lose: f64| win <= max_chamfer_px && win * ratio <= lose;
    if decisive(a, b) {
        Some(0)
    } else if decisive(b, a) {
        Some(1)
    } else {
        None
    }
}

/// The choice's safety once the bottom has spoken: 1 when it agrees with the body cues, else
/// what the cues' safety `cues` was not.
fn choice_after_bottom(agrees: bool, cues: f64) -> f64 {
    if agrees { 1.0 } else { 1.0 - cues }
}

/// The angle between the chosen axis and the viewing ray to the opening, rad.
fn tilt(e: &Estimate) -> f64 {
    Vector3::from(e.axis_camera).angle(&Vector3::from(e.opening_camera_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matched(chamfer_px: f64) -> Option<BottomFit> {
        Some(BottomFit {
            axis_camera: [0.0, 0.0, 1.0],
            centre_px: (0.0, 0.0),
            chamfer_px,
            visible_fraction: 0.5,
            correction_rad: 0.0,
        })
    }

    #[test]
    fn the_bottom_decides_only_on_a_clear_match() {
        assert_eq!(
            bottom_verdict([matched(0.3), matched(1.2)], 1.0, 2.0),
            Some(0)
        );
        assert_eq!(
            bottom_verdict([matched(2.0), matched(0.9)], 1.0, 2.0),
            Some(1)
        );
        // Alike, too poor, or one unseen: no verdict.
        assert_eq!(bottom_verdict([matched(0.5), matched(0.8)], 1.0, 2.0), None);
        assert_eq!(bottom_verdict([matched(1.2), matched(3.0)], 1.0, 2.0), None);
        assert_eq!(bottom_verdict([matched(0.2), None], 1.0, 2.0), None);
    }

    #[test]
    fn a_bottom_that_overturns_a_sure_cue_leaves_the_choice_unsafe() {
        assert_eq!(choice_after_bottom(true, 0.2), 1.0);
        assert_eq!(choice_after_bottom(false, 1.0), 0.0);
        assert_eq!(choice_after_bottom(false, 0.1), 0.9);
    }
}
