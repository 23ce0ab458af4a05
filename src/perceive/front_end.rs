//! The front end of §III-C end to end: rim, ellipse, the two circle poses, the selection.

use serde::{Deserialize, Serialize};

use super::{
    Ellipse, EllipseGeometry, Evidence, Failure, Inputs, Luminance, MIN_RIM_EDGES, Pose, binary,
    body, body_cues, conic_hypotheses, ellipse_geometry, find_rim, fit_ellipse, hypotheses,
    image_axis, luminance, outline_support, side_lines, to_gray,
};
use crate::robot::Intrinsics;
use crate::settings::{DecisionSettings, PerceptionSettings, PoseModel};

/// A cue that settles what the rim leaves open: which of the two circle-pose hypotheses is the
/// cavity (eq:disambiguation) and, seen near-frontally, its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Cue {
    /// The side-generator lines of the tube (eq:side_score), when their quality passed Q_min.
    SideLines,
    /// The body cues (eq:body_cues).
    Body,
    /// The rim alone: its two hypotheses are one answer (`decision.same_axis_deg`,
    /// `decision.same_centre_m`), or near-frontally its tilt is unresolved ([`near_frontal`]).
    Rim,
    /// The bottom circle `length` down the axis (beyond the paper: `perceive::first_look`).
    Bottom,
}

impl std::fmt::Display for Cue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::SideLines => "side_lines",
            Self::Body => "body",
            Self::Rim => "rim",
            Self::Bottom => "bottom",
        })
    }
}

/// The cue that decided an estimate's axis, and how strongly: the strength bounds the
/// estimate's confidence ([`Evidence::hypothesis_choice`]), so a weak cue never decides with
/// full confidence.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DecidedBy {
    /// The cue.
    pub cue: Cue,
    /// Its strength in [0, 1] (see [`Cue`]'s variants for how each is measured).
    pub strength: f64,
}

/// One scored hypothesis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Scored {
    /// The hypothesis.
    pub pose: Pose,
    /// g_s, the image direction of its axis.
    pub image_axis: (f64, f64),
    /// q_axis.
    pub q_axis: f64,
    /// q_body.
    pub q_body: f64,
    /// q_center.
    pub q_center: f64,
    /// S_rgb.
    pub s_rgb: f64,
    /// S_side, when the line pair passed its gates.
    pub s_side: Option<f64>,
    /// S_dis (eq:disambiguation).
    pub score: f64,
}

/// The estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Estimate {
    /// The rim ellipse.
    pub ellipse: Ellipse,
    /// Its score in [0, 1].
    pub ellipse_score: f64,
    /// eq:ellipse_geometry.
    pub geometry: EllipseGeometry,
    /// Both hypotheses.
    pub hypotheses: [Scored; 2],
    /// Index of the selected one.
    pub chosen: usize,
    /// Which cue scored the hypotheses (eq:disambiguation): `side_lines` or `body`.
    pub cue: Cue,
    /// The cue that decided the axis in the end, with its strength: the hypotheses' scoring
    /// cue, the rim when its hypotheses agree, or the bottom circle.
    pub decided_by: DecidedBy,
    /// Q_side of the line pair (0 without one).
    pub side_quality: f64,
    /// Confidence in [0, 1]: the weakest term of the rim's evidence and of the hypothesis
    /// choice (each a ramp through ½ at the value below which the benchmark saw gross errors),
    /// halved when the mask boundary stood in for the rim's edges. The naive baseline's: its
    /// hypotheses' score margin, halved for a near-frontal view.
    pub confidence: f64,
    /// What to keep in mind.
    pub warnings: Vec<String>,
    /// What the rim ellipse rests on (none for the naive baseline, which fits the mask).
    pub evidence: Option<Evidence>,
    /// p_o^C of the selected hypothesis, m.
    pub opening_camera_m: [f64; 3],
    /// a^C of the selected hypothesis (into the cavity).
    pub axis_camera: [f64; 3],
}

fn touches_border(e: &Ellipse, w: u32, h: u32, margin: f64) -> bool {
    (0..72).any(|k| {
        let (x, y) = e.point(std::f64::consts::TAU * f64::from(k) / 72.0);
        x < margin
            || y < margin
            || x > f64::from(w) - 1.0 - margin
            || y > f64::from(h) - 1.0 - margin
    })
}

/// What is looked for: an opening of diameter `d` (m) in `inputs` (whose image's linear
/// luminance is `luminance`), seen through `k`, its wall's outer/inner diameter ratio
/// `outer_over_inner`.
#[derive(Clone, Copy)]
struct Sought<'a> {
    inputs: &'a Inputs,
    luminance: &'a Luminance,
    k: &'a Intrinsics,
    d: f64,
    outer_over_inner: f64,
}

/// Scores both hypotheses and selects one (eq:body_cues, eq:side_score, eq:disambiguation).
fn decide(
    ellipse: Ellipse,
    ellipse_score: f64,
    sought: Sought<'_>,
    s: &PerceptionSettings,
) -> Result<Estimate, Failure> {
    let Sought {
        inputs,
        luminance,
        k,
        d,
        outer_over_inner,
    } = sought;
    let geometry = ellipse_geometry(&ellipse, k, d);
    let mut warnings = Vec::new();
    let paper = || {
        hypotheses(
            &ellipse,
            &geometry,
            k,
            s.center_kc,
            s.center_kmax,
            s.axis_from_viewing_ray,
        )
    };
    let poses = match s.pose {
        PoseModel::Paper => paper(),
        PoseModel::Conic => conic_hypotheses(&ellipse, k, d).unwrap_or_else(|| {
            warnings.push(
                "the rim's conic is degenerate: the paper's approximate pose was used".to_owned(),
            );
            paper()
        }),
    };
    let body_mask = binary(&inputs.body);
    let b = body(&body_mask).ok_or_else(|| Failure::Input("the body mask is empty".to_owned()))?;
    let side = side_lines(&body_mask, &ellipse, &b, outer_over_inner, s);
    let side_quality = side.map_or(0.0, |x| x.1);
    let use_side = side_quality >= s.side_quality_min;
    let scored = poses.map(|pose| {
        let g = image_axis(&pose, k);
        let (q_axis, q_body, q_center) = body_cues(&b, pose.center_px, g, ellipse.minor);
        let s_rgb = s.w_body * q_body + s.w_center * q_center + s.w_axis * q_axis;
        let s_side = side.map(|(dir, _, _)| {
            s.gamma_line * (1.0 + g.0 * dir.0 + g.1 * dir.1) / 2.0 + s.gamma_body * q_body
        });
        let score = match (use_side, s_side) {
            (true, Some(v)) => v,
            _ => s_rgb,
        };
        Scored {
            pose,
            image_axis: g,
            q_axis,
            q_body,
            q_center,
            s_rgb,
            s_side,
            score,
        }
    });
    let chosen = usize::from(scored[1].score > scored[0].score);
    let (hi, lo) = (scored[chosen].score, scored[1 - chosen].score);
    let margin = ((hi - lo) / hi.abs().max(1e-9)).clamp(0.0, 1.0);
    // How far the body reaches past the rim: its centroid's offset from the rim's centre, in
    // rim diameters.
    let reach = (b.center.0 - ellipse.u).hypot(b.center.1 - ellipse.v) / ellipse.major.max(1.0);
    // How much of the body mask's outline the image bears out: both cues read the mask.
    let gray = to_gray(luminance);
    let outline = outline_support(&gray, &body_mask, &ellipse, outer_over_inner, s)
        .map_or(1.0, |support| s.decision.outline_strength(support));
    let mut confidence = ellipse_score * (0.5 + 0.5 * margin);
    if geometry.ratio > s.near_frontal_ratio {
        warnings.push(format!(
            "near-frontal view (ρ = {:.3} > {:.3}): the minor axis direction, hence the axis sign, is unreliable",
            geometry.ratio, s.near_frontal_ratio
        ));
        confidence *= 0.5;
    }
    let best = scored[chosen].pose;
    let cue = if use_side && side.is_some() {
        Cue::SideLines
    } else {
        Cue::Body
    };
    Ok(Estimate {
        ellipse,
        ellipse_score,
        geometry,
        hypotheses: scored,
        chosen,
        cue,
        decided_by: DecidedBy {
            cue,
            strength: match cue {
                Cue::Body => s.decision.reach_strength(reach).min(outline),
                _ => outline,
            }
            .min(s.decision.margin_strength(margin)),
        },
        side_quality,
        confidence,
        warnings,
        evidence: None,
        opening_camera_m: best.opening_camera_m,
        axis_camera: best.axis_camera,
    })
}

/// Whether the view is near-frontal: ρ above `near_frontal_ratio`, or the rim's axes closer
/// than `decision.unresolved_tilt_px` (a tilt the ellipse cannot resolve).
pub(super) fn near_frontal(e: &Estimate, s: &PerceptionSettings) -> bool {
    e.geometry.ratio > s.near_frontal_ratio
        || e.ellipse.major - e.ellipse.minor < s.decision.unresolved_tilt_px
}

/// Whether the two circle-pose hypotheses are one answer (within `decision.same_axis_deg` and
/// `decision.same_centre_m`), as on a near-frontal view.
pub(super) fn hypotheses_agree(e: &Estimate, s: &DecisionSettings) -> bool {
    let [a, b] = e.hypotheses.map(|h| h.pose);
    let (axis_a, axis_b) = (
        nalgebra::Vector3::from(a.axis_camera),
        nalgebra::Vector3::from(b.axis_camera),
    );
    let angle = axis_a.angle(&axis_b).to_degrees();
    let apart = (nalgebra::Vector3::from(a.opening_camera_m)
        - nalgebra::Vector3::from(b.opening_camera_m))
    .norm();
    angle.min(180.0 - angle) < s.same_axis_deg && apart < s.same_centre_m
}

/// What decided the rim's estimate. In a near-frontal view ([`near_frontal`]) the rim, whose
/// tilt is ill-conditioned there, as strong as `decision.near_frontal_rim` (the bottom circle
/// may take over: `first_look`); else the rim when its two hypotheses agree; else the cue that
/// scored them ([`decide`]): the weakest of its relative score margin
/// ([`DecisionSettings::margin_strength`]) and how well the image bears the body mask's
/// outline out ([`DecisionSettings::outline_strength`]), for the body also how far it reaches
/// past the rim ([`DecisionSettings::reach_strength`]).
fn decided_by(e: &Estimate, s: &PerceptionSettings) -> DecidedBy {
    if near_frontal(e, s) {
        DecidedBy {
            cue: Cue::Rim,
            strength: s.decision.near_frontal_rim,
        }
    } else if hypotheses_agree(e, &s.decision) {
        DecidedBy {
            cue: Cue::Rim,
            strength: 1.0,
        }
    } else {
        e.decided_by
    }
}

/// Estimates the opening of diameter `d` (m; `outer_over_inner` is the wall's outer/inner
/// diameter ratio, for the side-line gates).
///
/// # Errors
/// A [`Failure`] with the reason.
pub fn perceive(
    inputs: &Inputs,
    k: &Intrinsics,
    d: f64,
    outer_over_inner: f64,
    s: &PerceptionSettings,
) -> Result<Estimate, Failure> {
    inputs.check()?;
    let image = luminance(&inputs.rgb, k.response);
    let rim = find_rim(&image, &inputs.opening, &inputs.body, s, outer_over_inner)
        .ok_or(Failure::NoEllipse)?;
    if rim.score < s.min_score {
        return Err(Failure::NoEllipse);
    }
    let (w, h) = inputs.rgb.dimensions();
    if touches_border(&rim.ellipse, w, h, s.border_margin_px) {
        return Err(Failure::AtBorder);
    }
    let sought = Sought {
        inputs,
        luminance: &image,
        k,
        d,
        outer_over_inner,
    };
    let mut estimate = decide(rim.ellipse, rim.score, sought, s)?;
    let mut evidence = rim.evidence;
    estimate.decided_by = decided_by(&estimate, s);
    evidence.hypothesis_choice = estimate.decided_by.strength;
    evidence.from_mask_boundary = rim.from_mask_boundary;
    estimate.confidence = evidence.confidence();
    if rim.from_mask_boundary {
        estimate.warnings.push(format!(
            "fewer than {MIN_RIM_EDGES} rim edge points (a blurred image?): the ellipse was fitted to the opening mask's boundary, which a segmenter's error moves"
        ));
    }
    estimate.warnings.extend(evidence.warnings());
    estimate.evidence = Some(evidence);
    Ok(estimate)
}

/// The naive baseline: a direct ellipse fit to the whole opening-mask contour, the ellipse
/// centre taken as the opening centre (no correction), the sign from the body centre alone.
///
/// # Errors
/// A [`Failure`] with the reason.
pub fn perceive_naive(inputs: &Inputs, k: &Intrinsics, d: f64) -> Result<Estimate, Failure> {
    inputs.check()?;
    let mask = binary(&inputs.opening);
    let inner = imageproc::morphology::erode(&mask, imageproc::distance_transform::Norm::LInf, 1);
    let contour: Vec<(f64, f64)> = mask
        .enumerate_pixels()
        .filter(|(x, y, p)| p.0[0] > 0 && inner.get_pixel(*x, *y).0[0] == 0)
        .map(|(x, y, _)| (f64::from(x), f64::from(y)))
        .collect();
    let (ellipse, _) = fit_ellipse(&contour).ok_or(Failure::NoEllipse)?;
    let naive = PerceptionSettings {
        pose: PoseModel::Paper,
        center_kc: 0.0,
        axis_from_viewing_ray: false,
        w_body: 1.0,
        w_center: 0.0,
        w_axis: 0.0,
        side_quality_min: f64::INFINITY,
        ..PerceptionSettings::default()
    };
    let sought = Sought {
        inputs,
        luminance: &luminance(&inputs.rgb, k.response),
        k,
        d,
        outer_over_inner: 1.0,
    };
    decide(ellipse, 1.0, sought, &naive)
}
