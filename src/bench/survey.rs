//! Table I from the image (issue #38; the paper's limitations ask for it): each
//! configuration's survey is rendered from the start posture by the missions' simulated
//! camera, perceived through the one entry point ([`crate::perceive::estimate`]) from the
//! renderer's masks or the segmenter's, and every strategy then searches, plans and executes
//! on the estimate while verification judges the measured state against the truth.

use std::sync::Arc;

use nalgebra::{Unit, Vector3};
use serde::{Deserialize, Serialize};

use super::generate::Configuration;
use super::strategies::Context;
use crate::observe::{Chart, Target, camera_fk, target_transform};
use crate::perceive::{Cavity, DecidedBy, Failure, Inputs, estimate};
use crate::segment::{Segmenter, largest_opening};
use crate::sim::{SimCamera, platform_scene, render_tube};

/// Where the survey's masks come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum SurveyMasks {
    /// The renderer's: exact, so what fails is the geometry.
    Rendered,
    /// The learned segmenter's, from the image alone: the pipe with the largest opening, as
    /// `cylrun perceive` chooses with nothing to say where the target is.
    Segmenter,
}

/// How a benchmark perceives its targets: the masks, and the segmenter when they are its.
#[derive(Clone, Debug)]
pub struct Surveyor {
    /// Where the masks come from.
    pub masks: SurveyMasks,
    /// The segmenter (`SurveyMasks::Segmenter` only).
    pub segmenter: Option<Arc<Segmenter>>,
}

/// What perception made of one configuration's survey.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Survey {
    /// Where the masks came from.
    pub masks: SurveyMasks,
    /// Pipes the segmenter found in the image (segmenter masks only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pipes: Option<usize>,
    /// The estimate's confidence, when perception made one.
    pub confidence: Option<f64>,
    /// The cue that chose the circle pose, and its strength.
    pub decided_by: Option<DecidedBy>,
    /// Estimated opening against the true one, m (whether or not confident).
    pub centre_error_m: Option<f64>,
    /// Estimated axis against the true one, rad.
    pub axis_error_rad: Option<f64>,
    /// The estimated opening and axis, base frame: where the trials search.
    pub believed: Option<([f64; 3], [f64; 3])>,
    /// Why no target came of the survey (perception's failure, or a confidence below
    /// `perception.confidence_min`); `None` when the trials ran on the estimate.
    pub failure: Option<Failure>,
}

impl Survey {
    fn failed(masks: SurveyMasks, failure: Failure) -> Self {
        Self {
            masks,
            pipes: None,
            confidence: None,
            decided_by: None,
            centre_error_m: None,
            axis_error_rad: None,
            believed: None,
            failure: Some(failure),
        }
    }

    /// `truth` as perceived: the configuration the trials search on, `None` when perception
    /// gave no confident target.
    pub fn believed(&self, truth: &Configuration) -> Option<Configuration> {
        let (opening_m, axis) = self.believed.filter(|_| self.failure.is_none())?;
        Some(Configuration {
            opening_m,
            axis,
            ..truth.clone()
        })
    }

    /// Whether a confident estimate is grossly wrong: the centre more than 20 mm or the axis
    /// more than 10° off (the definition).
    pub fn gross(&self) -> bool {
        self.failure.is_none()
            && (self.centre_error_m.is_some_and(|e| e > 0.02)
                || self.axis_error_rad.is_some_and(|e| e > 10f64.to_radians()))
    }
}

/// Renders the survey of `config`, whose true target is `truth`, from q0 (the platform's
/// boxes and the one tube, noise from `seed`) and perceives it with the mission's perception
/// settings, as a mission's first look does (no prior).
pub fn survey(
    ctx: &Context<'_>,
    (config, truth): (&Configuration, &Target),
    surveyor: &Surveyor,
    seed: u64,
) -> Survey {
    let mission = ctx.mission;
    let robot = &mission.robot;
    let tubes = render_tube(&config.id, truth, &Chart::default(), &Vector3::z())
        .or_else(|| render_tube(&config.id, truth, &Chart::default(), &Vector3::x()))
        .into_iter()
        .collect();
    let mut camera = SimCamera {
        scene: platform_scene(mission, tubes, seed),
        chain: robot.chain.clone(),
        tip_from_camera: robot.tip_from_camera,
        intrinsics: robot.intrinsics,
        captures: 0,
        faults: None,
        segmenter: None,
        image_only: false,
    };
    let capture = camera.capture(ctx.q0);
    let masks = surveyor.masks;
    let (inputs, pipes) = match (masks, &surveyor.segmenter) {
        (SurveyMasks::Rendered, _) => {
            let Some((_, body, opening)) = capture.masks.into_iter().next() else {
                return Survey::failed(masks, Failure::RimMaskEmpty);
            };
            let inputs = Inputs {
                rgb: capture.rgb,
                body,
                opening,
            };
            (inputs, None)
        }
        (SurveyMasks::Segmenter, None) => {
            let why = "Table I from the segmenter's masks needs a segmenter".to_owned();
            return Survey::failed(masks, Failure::Input(why));
        }
        (SurveyMasks::Segmenter, Some(segmenter)) => {
            let found = match segmenter.segment(&capture.rgb) {
                Ok(found) => found,
                Err(e) => return Survey::failed(masks, Failure::Input(e.to_string())),
            };
            let Some(pipe) = largest_opening(&found) else {
                let why = "the segmenter found no pipe in the survey".to_owned();
                return Survey {
                    pipes: Some(0),
                    ..Survey::failed(masks, Failure::Input(why))
                };
            };
            let inputs = Inputs {
                body: pipe.body.clone(),
                opening: pipe.opening.clone(),
                rgb: capture.rgb,
            };
            (inputs, Some(found.len()))
        }
    };
    let shape = Cavity {
        inner_radius_m: truth.inner_radius,
        outer_radius_m: truth.outer_radius,
        length_m: Some(truth.length),
    };
    let s = &mission.perception;
    let perceived = inputs
        .check()
        .and_then(|()| estimate(&inputs, &robot.intrinsics, &shape, None, s));
    let e = match perceived {
        Ok(p) => p.estimate,
        Err(failure) => {
            return Survey {
                pipes,
                ..Survey::failed(masks, failure)
            };
        }
    };
    let pose = camera_fk(&robot.chain, ctx.q0, &robot.tip_from_camera);
    let axis = Unit::new_normalize(Vector3::from(e.axis_camera));
    let (opening, axis) = target_transform(&pose, &Vector3::from(e.opening_camera_m), &axis);
    let failure = (e.confidence < s.confidence_min).then(|| Failure::LowConfidence {
        confidence: e.confidence,
        min: s.confidence_min,
        warnings: e.warnings.clone(),
    });
    Survey {
        masks,
        pipes,
        confidence: Some(e.confidence),
        decided_by: Some(e.decided_by),
        centre_error_m: Some((truth.opening - opening).norm()),
        axis_error_rad: Some(truth.axis.angle(&axis)),
        believed: Some((opening.into(), axis.into_inner().into())),
        failure,
    }
}

/// The surveys of a run as Markdown: how many gave a target, why the others did not, how far
/// the estimates were from the truth, and the gross errors among the confident ones.
pub fn surveys_markdown(surveys: &[&Survey]) -> String {
    let n = surveys.len();
    let confident: Vec<&&Survey> = surveys.iter().filter(|s| s.failure.is_none()).collect();
    let gross = confident.iter().filter(|s| s.gross()).count();
    let [lo, hi] = super::interval::wilson_95(confident.len(), n).map(|p| p * 100.0);
    let mut reasons = std::collections::BTreeMap::<String, usize>::new();
    for s in surveys {
        if let Some(f) = &s.failure {
            let reason = serde_json::to_value(f)
                .ok()
                .and_then(|v| v["reason"].as_str().map(str::to_owned))
                .unwrap_or_default();
            *reasons.entry(reason).or_default() += 1;
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied()
    };
    let centre = median(confident.iter().filter_map(|s| s.centre_error_m).collect());
    let axis = median(confident.iter().filter_map(|s| s.axis_error_rad).collect());
    let why: Vec<String> = reasons.iter().map(|(r, k)| format!("{k} `{r}`")).collect();
    format!(
        "\nPerception of the survey ({} masks): {}/{n} configurations gave a confident target \
         (95 % CI {lo:.0}–{hi:.0} %), {gross} of them grossly wrong (> 20 mm or > 10°); \
         median error of the confident: centre {} mm, axis {}°. No target: {}.\n",
        match surveys.first().map(|s| s.masks) {
            Some(SurveyMasks::Segmenter) => "the segmenter's",
            _ => "rendered",
        },
        confident.len(),
        centre.map_or("–".to_owned(), |c| format!("{:.1}", c * 1e3)),
        axis.map_or("–".to_owned(), |a| format!("{:.2}", a.to_degrees())),
        if why.is_empty() {
            "none".to_owned()
        } else {
            why.join(", ")
        }
    )
}
