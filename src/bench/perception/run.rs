//! Running the perception benchmark: render each view, degrade its masks, run every method.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::segmentation::{SegmentRecord, segment_view};
use super::{CAVITY, Degradation, View, degrade, views};
use crate::bench::{BenchError, Split};
use crate::perceive::{
    Cavity, DecidedBy, Estimate, Evidence, Inputs, estimate, perceive, perceive_naive,
};
use crate::robot::{Intrinsics, Response};
use crate::segment::Segmenter;
use crate::settings::{PerceptionSettings, PoseModel};

/// A perception method under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// A direct ellipse fit to the whole opening-mask contour, its centre taken as the opening
    /// centre, the sign from the body centre.
    Naive,
    /// §III-C as written: eq:ellipse_geometry with the bounded centre corrections.
    Paper,
    /// cylrun's defaults: the exact circle pose from the conic.
    Cylrun,
    /// cylrun's defaults on the grey levels as they are, the camera's response not decoded
    /// (what perception did before it knew the response curve).
    CylrunUndecoded,
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Self; 4] = [
        Self::Naive,
        Self::Paper,
        Self::Cylrun,
        Self::CylrunUndecoded,
    ];

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Naive => "naive (mask contour)",
            Self::Paper => "paper §III-C",
            Self::Cylrun => "cylrun (conic pose)",
            Self::CylrunUndecoded => "cylrun, response not decoded",
        }
    }
}

/// One method on one view.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The view's index.
    pub view: usize,
    /// The method.
    pub method: Method,
    /// The view's tilt, deg.
    pub tilt_deg: f64,
    /// Its depth, m.
    pub depth_m: f64,
    /// Its degradation.
    pub degradation: Degradation,
    /// Why it failed, when it did.
    pub failure: Option<String>,
    /// Distance of the estimated opening centre from the truth, m.
    pub centre_error_m: Option<f64>,
    /// The centre error along the true viewing ray, signed: positive when the opening is
    /// estimated too far, m.
    pub along_ray_error_m: Option<f64>,
    /// Angle between the estimated and the true axis lines (sign aside), rad.
    pub axis_error_rad: Option<f64>,
    /// Whether the estimated axis points into the cavity.
    pub sign_correct: Option<bool>,
    /// The estimate's confidence.
    pub confidence: Option<f64>,
    /// The terms the confidence was made of (cylrun's methods), to calibrate it against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evidence: Option<Evidence>,
    /// The cue that decided the axis, and how strongly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decided_by: Option<DecidedBy>,
    /// Wall time of perception (not rendering), s.
    pub runtime_s: f64,
}

/// A finished perception benchmark.
pub struct PerceptionBench {
    /// The views.
    pub views: Vec<View>,
    /// One record per view × method, in view then method order.
    pub records: Vec<Record>,
    /// With a segmenter: one record per view.
    pub segmentation: Vec<SegmentRecord>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// The paper's §III-C and nothing more: its pose formulas (inclination from the optical axis),
/// its rim band, arcs, ranking and refit; none of cylrun's additions (occlusion cue, sub-pixel
/// and outermost edges, inner-lip refit).
pub fn paper_settings() -> PerceptionSettings {
    PerceptionSettings {
        pose: PoseModel::Paper,
        axis_from_viewing_ray: false,
        occlusion_aware: false,
        edge_refinements: false,
        ..PerceptionSettings::default()
    }
}

/// cylrun's perception of the benchmark's tube, as a mission runs it at a first look: the rim,
/// and a near-frontal view's axis from the bottom circle.
fn cylrun_method(
    inputs: &Inputs,
    k: &Intrinsics,
    s: &PerceptionSettings,
) -> Result<Estimate, crate::perceive::Failure> {
    let (inner, outer, length) = CAVITY;
    let cavity = Cavity {
        inner_radius_m: inner,
        outer_radius_m: outer,
        length_m: Some(length),
    };
    estimate(inputs, k, &cavity, None, s).map(|p| p.estimate)
}

/// Runs `method` on one view's inputs and measures it against the truth; the `cylrun` method
/// uses `cylrun` settings.
pub fn evaluate(
    view: &View,
    inputs: &Inputs,
    k: &Intrinsics,
    truth: &crate::sim::GroundTruth,
    method: Method,
    cylrun: &PerceptionSettings,
) -> Record {
    let (inner, outer, _) = CAVITY;
    let started = Instant::now();
    let estimate = match method {
        Method::Naive => perceive_naive(inputs, k, 2.0 * inner),
        Method::Paper => perceive(inputs, k, 2.0 * inner, outer / inner, &paper_settings()),
        Method::Cylrun => cylrun_method(inputs, k, cylrun),
        Method::CylrunUndecoded => {
            let undecoded = Intrinsics {
                response: Response::Linear,
                ..*k
            };
            cylrun_method(inputs, &undecoded, cylrun)
        }
    };
    let runtime_s = started.elapsed().as_secs_f64();
    let mut record = Record {
        view: view.index,
        method,
        tilt_deg: view.tilt_rad.to_degrees(),
        depth_m: view.depth_m,
        degradation: view.degradation,
        failure: None,
        centre_error_m: None,
        along_ray_error_m: None,
        axis_error_rad: None,
        sign_correct: None,
        confidence: None,
        evidence: None,
        decided_by: None,
        runtime_s,
    };
    match estimate {
        Err(f) => record.failure = Some(f.to_string()),
        Ok(e) => {
            let axis = Vector3::from(truth.axis_camera);
            let estimated = Vector3::from(e.axis_camera);
            let angle = estimated.angle(&axis);
            let (estimated_centre, true_centre) = (
                Vector3::from(e.opening_camera_m),
                Vector3::from(truth.opening_camera_m),
            );
            let offset = estimated_centre - true_centre;
            record.centre_error_m = Some(offset.norm());
            record.along_ray_error_m = Some(offset.dot(&true_centre.normalize()));
            record.axis_error_rad = Some(angle.min(std::f64::consts::PI - angle));
            record.sign_correct = Some(estimated.dot(&axis) > 0.0);
            record.confidence = Some(e.confidence);
            record.evidence = e.evidence;
            record.decided_by = Some(e.decided_by);
        }
    }
    record
}

/// What a perception benchmark runs: `n` views from `seed` through the camera `camera`, the
/// `degradations` cycled over them (every one when empty).
#[derive(Clone, Debug)]
pub struct PerceptionRun<'a> {
    /// Views.
    pub n: usize,
    /// Seed of the views.
    pub seed: u64,
    /// The split the views are drawn from (`seed` within its stream), if any.
    pub split: Option<Split>,
    /// The camera: its pinhole, sensor and response.
    pub camera: &'a Intrinsics,
    /// The degradations.
    pub degradations: &'a [Degradation],
    /// A gross error with at least this confidence is a confident one.
    pub confidence_min: f64,
    /// Masks from this segmenter instead of the renderer (the degradations apply on top).
    pub segmenter: Option<&'a Segmenter>,
}

/// Runs the views with `jobs` threads, the `cylrun` method with `cylrun` settings.
///
/// # Errors
/// [`BenchError`] when the worker threads cannot start.
pub fn run_perception_bench(
    run: &PerceptionRun<'_>,
    jobs: usize,
    cylrun: &PerceptionSettings,
    tick: &(dyn Fn() + Sync),
) -> Result<PerceptionBench, BenchError> {
    let started = Instant::now();
    let k = run.camera;
    let views = views(run.n, run.seed, run.split, k, run.degradations);
    let one = |view: &View| {
        let (rendered, truth) = view.render(k);
        let mut inputs = Inputs {
            rgb: rendered.rgb,
            body: rendered.body[0].clone(),
            opening: rendered.opening[0].clone(),
        };
        let segmented = (run.segmenter)
            .map(|s| segment_view(view.index, &mut inputs, s))
            .transpose()
            .map_err(BenchError::from)?;
        degrade(&mut inputs, view.degradation, view.seed);
        let records: Vec<Record> = Method::ALL
            .iter()
            .map(|&m| evaluate(view, &inputs, k, &truth, m, cylrun))
            .collect();
        tick();
        Ok((records, segmented))
    };
    let done = crate::bench::pool(jobs)?.install(|| {
        views
            .par_iter()
            .map(one)
            .collect::<Result<Vec<_>, BenchError>>()
    })?;
    let (records, segmentation): (Vec<_>, Vec<_>) = done.into_iter().unzip();
    Ok(PerceptionBench {
        views,
        records: records.into_iter().flatten().collect(),
        segmentation: segmentation.into_iter().flatten().collect(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}
