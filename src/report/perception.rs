//! What perception made of one target, as the report records it: where the image was taken,
//! the images, the estimate or the failure, and the error against the truth.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::pose::PoseReport;
use crate::perceive::{BottomFit, Estimate, Failure};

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
    /// At a second look, in a near-frontal view, or where it chose the circle-pose hypothesis:
    /// the bottom circle the axis was fitted from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bottom: Option<BottomFit>,
    /// When the platform sent the image alone: how the runner's segmenter found this
    /// target's pipe in it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segmented: Option<PipeMatch>,
}

/// How the runner found a target's pipe in an image the platform sent without masks: the
/// segmenter's pipes, and the one whose opening is nearest where the target is expected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PipeMatch {
    /// The target.
    pub target_id: String,
    /// How many pipes the segmenter found in the image.
    pub pipes: usize,
    /// The pipe given to the target (1-based, in the segmenter's order); none when no pipe
    /// was near enough.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pipe: Option<usize>,
    /// Where the expected opening projects into the image, px.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_px: Option<[f64; 2]>,
    /// How far the pipe's opening is from there, m at the expected depth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_m: Option<f64>,
    /// How the pipe was chosen, or why none was.
    pub note: String,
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
            segmented: None,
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
