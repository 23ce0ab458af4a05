//! The source stage: where each target's opening and axis come from — the spec, image files,
//! or a capture — turned into a target in the base frame (eq:target_transform) with the camera
//! pose at which the image was taken.

use std::path::{Path, PathBuf};

use image::{GrayImage, RgbImage};
use nalgebra::{Unit, Vector3};

use crate::dispatch::{CaptureResult, DecodeError, DispatchFailure};
use crate::mission::{Mission, TargetTask};
use crate::observe::{Target, camera_fk, target_transform};
use crate::perceive::{Cavity, Failure, Inputs, estimate};
use crate::report::{PerceptionRecord, PipeMatch};

/// Why a task has no target to visit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SourceFailure {
    /// Perception found no opening in the image.
    #[error("perception failed: {0}")]
    Perception(Failure),
    /// No collision-free motion to where the image is taken was found.
    #[error("no motion to the capture posture `{posture}` was found")]
    PostureUnplanned {
        /// The posture.
        posture: String,
    },
    /// The platform refused or failed the move to where the image is taken.
    #[error("the move to the capture posture `{posture}` {status}: {message}")]
    PostureNotReached {
        /// The posture.
        posture: String,
        /// How the move ended (`failed`, `refused`, `cancelled`).
        status: String,
        /// The driver's message.
        message: String,
    },
    /// The platform answered without an image.
    #[error("the platform did not capture: {message}")]
    NotCaptured {
        /// The platform's message.
        message: String,
    },
    /// No capture was made for the target's posture.
    #[error("no capture")]
    NoCapture,
    /// The capture request did not reach the platform, or no answer came back.
    #[error("{0}")]
    Dispatch(#[from] DispatchFailure),
}

/// The target of a task, or why there is none.
pub struct Resolved {
    /// The target, or why there is none.
    pub target: Result<Target, SourceFailure>,
    /// What perception made of it, when it was perceived.
    pub record: Option<PerceptionRecord>,
    /// Earlier captures' records, set aside for a more confident one (in capture order).
    pub set_aside: Vec<PerceptionRecord>,
}

impl Resolved {
    /// Whether capturing again from another posture may give a target: perception failed or
    /// was not confident enough, or the image was not taken (not when the link failed).
    pub fn worth_retrying(&self) -> bool {
        matches!(
            self.target,
            Err(SourceFailure::Perception(_)
                | SourceFailure::PostureUnplanned { .. }
                | SourceFailure::PostureNotReached { .. }
                | SourceFailure::NotCaptured { .. }
                | SourceFailure::NoCapture)
        )
    }

    /// The confidence of the estimate, 0 without one.
    fn confidence(&self) -> f64 {
        self.record
            .as_ref()
            .and_then(|r| r.estimate.as_ref())
            .map_or(0.0, |e| e.confidence)
    }

    /// Chooses by confidence between this result and `again`, a later capture's: a target
    /// (confident enough) wins, else the more confident estimate (the earlier on a tie). The
    /// other record is set aside, after those set aside before.
    #[must_use]
    pub fn or_better(self, again: Resolved) -> Resolved {
        let again_wins = match (&self.target, &again.target) {
            (Ok(_), _) => false,
            (Err(_), Ok(_)) => true,
            (Err(_), Err(_)) => again.confidence() > self.confidence(),
        };
        let mut set_aside = self.set_aside;
        let (mut kept, other) = if again_wins {
            (
                again,
                Resolved {
                    set_aside: Vec::new(),
                    ..self
                },
            )
        } else {
            (
                Resolved {
                    set_aside: Vec::new(),
                    ..self
                },
                again,
            )
        };
        set_aside.extend(other.record);
        kept.set_aside = set_aside;
        kept
    }

    /// A target without perception (given in the spec).
    pub fn given(target: Target) -> Self {
        Self {
            target: Ok(target),
            record: None,
            set_aside: Vec::new(),
        }
    }

    /// No target, for a reason other than perception.
    pub fn failed(why: SourceFailure) -> Self {
        Self {
            target: Err(why),
            record: None,
            set_aside: Vec::new(),
        }
    }
}

/// Where and how an image was taken.
struct Shot<'a> {
    /// The joint state the image was taken at (measured for a capture).
    joints: &'a [f64],
    /// `files` or `capture`.
    source: &'a str,
    /// The posture's name.
    posture: &'a str,
    /// The image and the masks (paths).
    images: [String; 3],
}

/// Perceives `task`'s opening; with a `prior` (a second look), or in a near-frontal view, the
/// axis comes from the bottom circle when it can be fitted.
fn perceive_at(
    mission: &Mission,
    task: &TargetTask,
    inputs: Result<Inputs, Failure>,
    prior: Option<&Target>,
    shot: Shot<'_>,
) -> Resolved {
    let camera = camera_fk(
        &mission.robot.chain,
        shot.joints,
        &mission.robot.tip_from_camera,
    );
    let mut record =
        PerceptionRecord::new(shot.source, shot.posture, shot.joints, &camera, shot.images);
    let s = &mission.perception;
    let k = &mission.robot.intrinsics;
    let cavity = Cavity {
        inner_radius_m: task.cavity.inner_radius,
        outer_radius_m: task.cavity.outer_radius,
        length_m: Some(task.cavity.length),
    };
    let prior_axis = prior.map(|p| camera.rotation.inverse() * p.axis.into_inner());
    let estimate = inputs
        .and_then(|i| estimate(&i, k, &cavity, prior_axis, s))
        .map(|p| {
            record.bottom = p.bottom;
            p.estimate
        });
    // Where the estimate puts the target, and how far that is from the truth, whether or not
    // it is confident enough to act on.
    let estimate = estimate.and_then(|e| {
        let axis = Unit::new_normalize(Vector3::from(e.axis_camera));
        let (opening, axis) = target_transform(&camera, &Vector3::from(e.opening_camera_m), &axis);
        record.opening_base_m = Some(opening.into());
        record.axis_base = Some(axis.into_inner().into());
        if let Some(truth) = task.true_target().filter(|_| task.truth.is_some()) {
            record.centre_error_m = Some((truth.opening - opening).norm());
            record.axis_error_rad = Some(truth.axis.angle(&axis));
        }
        let offset = task
            .expected()
            .map(|x| ((opening - x.opening).norm(), x.within));
        let refused = if e.confidence < s.confidence_min {
            Failure::LowConfidence {
                confidence: e.confidence,
                min: s.confidence_min,
                warnings: e.warnings.clone(),
            }
        } else if let Some((offset_m, within_m)) = offset.filter(|(o, w)| o > w) {
            Failure::NotWhereExpected { offset_m, within_m }
        } else {
            return Ok((e, opening, axis));
        };
        record.estimate = Some(e);
        Err(refused)
    });
    match estimate {
        Err(failure) => {
            record.failure = Some(failure.clone());
            Resolved {
                target: Err(SourceFailure::Perception(failure)),
                record: Some(record),
                set_aside: Vec::new(),
            }
        }
        Ok((e, opening, axis)) => {
            let target = task.target_at(opening, axis);
            record.estimate = Some(e);
            Resolved {
                target: Ok(target),
                record: Some(record),
                set_aside: Vec::new(),
            }
        }
    }
}

/// A target perceived from image files taken at joint values `q`; with a report folder the
/// files are copied into `folder` and the report names the copies.
pub fn from_files(
    mission: &Mission,
    task: &TargetTask,
    files: [&Path; 3],
    posture: &str,
    q: &[f64],
    folder: &ImageFolder,
) -> Resolved {
    let inputs = Inputs::read(files[0], files[1], files[2]);
    let names = files.map(|p| match (folder.target_dir(), p.file_name()) {
        (Some(dir), Some(name)) => {
            let name = name.to_string_lossy();
            let copied = std::fs::create_dir_all(&dir)
                .and_then(|()| std::fs::copy(p, dir.join(name.as_ref())));
            match copied {
                Ok(_) => folder.recorded(&name),
                Err(e) => {
                    tracing::warn!("cannot copy {} into the report: {e}", p.display());
                    p.display().to_string()
                }
            }
        }
        _ => p.display().to_string(),
    });
    let shot = Shot {
        joints: q,
        source: "files",
        posture,
        images: names,
    };
    perceive_at(mission, task, inputs, None, shot)
}

/// Where a capture's images go: a folder relative to the report's, which the report names
/// (so a copied or archived report folder keeps its images).
#[derive(Clone, Debug)]
pub struct ImageFolder {
    /// The folder relative to the report folder, e.g. `captures/survey`.
    pub relative: PathBuf,
    /// The report folder; `None` when the run writes no report (nothing is written).
    pub report: Option<PathBuf>,
}

impl ImageFolder {
    /// The path the report records for the image `name`: relative to the report folder.
    pub fn recorded(&self, name: &str) -> String {
        self.relative.join(name).display().to_string()
    }

    /// The folder to write into, when the run writes a report.
    pub fn target_dir(&self) -> Option<PathBuf> {
        self.report.as_ref().map(|r| r.join(&self.relative))
    }
}

/// A target perceived from a capture; its images go to `folder`. A `prior` estimate (a second
/// look) lets the axis come from the bottom circle. `matched` is how the runner found the
/// target's pipe when the platform sent the image alone (recorded, and the reason when none).
pub fn from_capture(
    mission: &Mission,
    task: &TargetTask,
    capture: &CaptureResult,
    posture: &str,
    folder: &ImageFolder,
    prior: Option<&Target>,
    matched: Option<&PipeMatch>,
) -> Resolved {
    let names = [
        "image.png".to_owned(),
        format!("{}_body.png", task.id),
        format!("{}_rim.png", task.id),
    ];
    // The header was checked on arrival; pixels that do not decode are the platform's fault.
    let inputs = match capture.decode(&task.id) {
        Ok((rgb, body, opening)) => {
            if let Some(dir) = folder.target_dir() {
                save_images(&dir, &names, &rgb, &body, &opening);
            }
            let inputs = Inputs { rgb, body, opening };
            inputs.check().map(|()| inputs)
        }
        Err(e @ (DecodeError::Base64 { .. } | DecodeError::Png { .. })) => {
            return Resolved::failed(SourceFailure::Dispatch(DispatchFailure {
                message: format!(
                    "the platform's capture {} is unusable: {e}",
                    capture.request_id
                ),
            }));
        }
        Err(e @ DecodeError::NoMasks { .. }) => Err(Failure::Input(match matched {
            Some(m) => format!("{e}, and the runner's segmenter found none: {}", m.note),
            None if mission.segmenter.is_none() => format!(
                "{e}, and the mission has no `perception.segmenter` to find them in the image"
            ),
            None => e.to_string(),
        })),
    };
    let paths = names.clone().map(|n| folder.recorded(&n));
    let shot = Shot {
        joints: &capture.joints_rad,
        source: "capture",
        posture,
        images: paths,
    };
    let mut resolved = perceive_at(mission, task, inputs, prior, shot);
    if let Some(record) = &mut resolved.record {
        record.segmented = matched.cloned();
    }
    resolved
}

fn save_images(
    dir: &Path,
    names: &[String; 3],
    rgb: &RgbImage,
    body: &GrayImage,
    opening: &GrayImage,
) {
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
}
