//! The source stage: where each target's opening and axis come from — the spec, image files,
//! or a capture — turned into a target in the base frame (eq:target_transform) with the camera
//! pose at which the image was taken.

use std::path::Path;

use nalgebra::{Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::dispatch::CaptureResult;
use crate::mission::{Mission, TargetTask};
use crate::observe::{Target, camera_fk, target_transform};
use crate::perceive::{BottomFit, Estimate, Failure, Inputs, axis_from_bottom, perceive};
use crate::report::PoseReport;

/// What perception made of one target: evidence for the report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PerceptionRecord {
    /// `files` or `capture`.
    pub source: String,
    /// The posture the image was taken at.
    pub posture: String,
    /// The joint state of the camera pose, rad (measured for a capture).
    pub joints_rad: Vec<f64>,
    /// The camera pose in the base frame.
    pub base_from_camera: PoseReport,
    /// The image and masks (paths; a capture's are written next to the report).
    pub images: [String; 3],
    /// The estimate, when perception succeeded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Estimate>,
    /// Why perception failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// The perceived opening in the base frame, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opening_base_m: Option<[f64; 3]>,
    /// The perceived axis in the base frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_base: Option<[f64; 3]>,
    /// Against the simulation's truth: distance of the opening centres, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub centre_error_m: Option<f64>,
    /// Against the truth: angle between the axes, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_error_rad: Option<f64>,
    /// At a second look: the bottom circle the axis was fitted from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom: Option<BottomFit>,
}

impl PerceptionRecord {
    /// A record of an image taken at joint values `joints` with camera pose `camera`, before
    /// perception.
    pub fn new(
        source: &str,
        posture: &str,
        joints: &[f64],
        camera: &crate::robot::Iso,
        images: [String; 3],
    ) -> Self {
        Self {
            source: source.to_owned(),
            posture: posture.to_owned(),
            joints_rad: joints.to_vec(),
            base_from_camera: PoseReport::from(camera),
            images,
            estimate: None,
            failure: None,
            opening_base_m: None,
            axis_base: None,
            centre_error_m: None,
            axis_error_rad: None,
            bottom: None,
        }
    }
}

impl PerceptionRecord {
    /// The angle between the perceived axis and the viewing ray to the opening, rad: how
    /// oblique the view was (the tilt is well conditioned only away from 0).
    pub fn obliquity_rad(&self) -> Option<f64> {
        let e = self.estimate.as_ref()?;
        let ray = Vector3::from(e.opening_camera_m).normalize();
        Some(Vector3::from(e.axis_camera).angle(&ray))
    }
}

/// The target of a task, or why there is none.
pub struct Resolved {
    /// The target, or why there is none.
    pub target: Result<Target, String>,
    /// What perception made of it, when it was perceived.
    pub record: Option<PerceptionRecord>,
}

impl Resolved {
    /// A target without perception (given in the spec).
    pub fn given(target: Target) -> Self {
        Self {
            target: Ok(target),
            record: None,
        }
    }

    /// No target, for a reason other than perception.
    pub fn failed(why: String) -> Self {
        Self {
            target: Err(why),
            record: None,
        }
    }
}

/// Perceives `task`'s opening; with a `prior` (a second look) the axis comes from the bottom
/// circle when it can be fitted.
#[allow(clippy::too_many_arguments)]
fn perceive_at(
    mission: &Mission,
    task: &TargetTask,
    inputs: Result<Inputs, Failure>,
    prior: Option<&Target>,
    joints: &[f64],
    source: &str,
    posture: &str,
    images: [String; 3],
) -> Resolved {
    let camera = camera_fk(&mission.robot.chain, joints, &mission.robot.tip_from_camera);
    let mut record = PerceptionRecord::new(source, posture, joints, &camera, images);
    let d = 2.0 * task.cavity.inner_radius;
    let ratio = task.cavity.outer_radius / task.cavity.inner_radius;
    let s = &mission.perception;
    let k = &mission.robot.intrinsics;
    let estimate = inputs.and_then(|i| {
        let mut e = perceive(&i, k, d, ratio, s)?;
        if let Some(prior) = prior.filter(|_| s.bottom_axis) {
            let axis = camera.rotation.inverse() * prior.axis.into_inner();
            let c = Vector3::from(e.opening_camera_m);
            let r = task.cavity.inner_radius;
            match axis_from_bottom(
                &i.gray(),
                &i.opening,
                &e.ellipse,
                &c,
                &axis,
                k,
                r,
                task.cavity.length,
                s,
            ) {
                Some(fit) => {
                    e.axis_camera = fit.axis_camera;
                    record.bottom = Some(fit);
                }
                None => e
                    .warnings
                    .push("no bottom circle matched the edges: the axis is the rim's".to_owned()),
            }
        }
        Ok(e)
    });
    match estimate {
        Err(failure) => {
            let reason = format!("perception failed: {failure}");
            record.failure = Some(failure);
            Resolved {
                target: Err(reason),
                record: Some(record),
            }
        }
        Ok(e) => {
            let axis = Unit::new_normalize(Vector3::from(e.axis_camera));
            let (opening, axis) =
                target_transform(&camera, &Vector3::from(e.opening_camera_m), &axis);
            let target = task.target_at(opening, axis);
            record.opening_base_m = Some(opening.into());
            record.axis_base = Some(axis.into_inner().into());
            if let Some(truth) = task.true_target().filter(|_| task.truth.is_some()) {
                record.centre_error_m = Some((truth.opening - opening).norm());
                record.axis_error_rad = Some(truth.axis.angle(&axis));
            }
            record.estimate = Some(e);
            Resolved {
                target: Ok(target),
                record: Some(record),
            }
        }
    }
}

/// A target perceived from image files taken at joint values `q`.
pub fn from_files(
    mission: &Mission,
    task: &TargetTask,
    files: [&Path; 3],
    posture: &str,
    q: &[f64],
) -> Resolved {
    let inputs = Inputs::read(files[0], files[1], files[2]);
    let names = files.map(|p| p.display().to_string());
    perceive_at(mission, task, inputs, None, q, "files", posture, names)
}

/// A target perceived from a capture; its images are written to `dir`. A `prior` estimate
/// (a second look) lets the axis come from the bottom circle.
pub fn from_capture(
    mission: &Mission,
    task: &TargetTask,
    capture: &CaptureResult,
    posture: &str,
    dir: &Path,
    prior: Option<&Target>,
) -> Resolved {
    let decoded = capture.decode(&task.id);
    let names = [
        "image.png".to_owned(),
        format!("{}_body.png", task.id),
        format!("{}_rim.png", task.id),
    ];
    let paths = names.clone().map(|n| dir.join(n).display().to_string());
    let inputs = decoded
        .map_err(Failure::Input)
        .and_then(|(rgb, body, opening)| {
            let _ = std::fs::create_dir_all(dir);
            for (image, name) in [
                (image::DynamicImage::ImageRgb8(rgb.clone()), &names[0]),
                (image::DynamicImage::ImageLuma8(body.clone()), &names[1]),
                (image::DynamicImage::ImageLuma8(opening.clone()), &names[2]),
            ] {
                if let Err(e) = image.save(dir.join(name)) {
                    tracing::warn!("cannot save {name}: {e}");
                }
            }
            let inputs = Inputs { rgb, body, opening };
            inputs.check()?;
            Ok(inputs)
        });
    perceive_at(
        mission,
        task,
        inputs,
        prior,
        &capture.joints_rad,
        "capture",
        posture,
        paths,
    )
}
