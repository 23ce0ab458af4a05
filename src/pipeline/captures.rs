//! The source stage of the whole mission, before any target: move to each capture posture
//! once, capture there, perceive every target's image, and add perceived tubes to the
//! collision world.

use std::sync::Arc;
use std::time::Instant;

use crate::dispatch::{
    CaptureRequest, CaptureResult, CaptureStatus, DispatchFailure, ExecutionStatus,
    PROTOCOL_VERSION, check_capture,
};
use crate::mission::TargetSource;

use super::run::{Event, Runner};
use super::source::{Resolved, SourceFailure, from_capture, from_files};
use super::world::tube_obstacle;

/// One capture posture's image, or why there is none.
struct Captured {
    posture: String,
    image: Result<CaptureResult, SourceFailure>,
}

impl Runner<'_> {
    /// Resolves every target's source up front. Returns each target (or why not) with the time
    /// its source took, and the arm's state after the captures.
    pub(super) fn sources(&mut self, start: &[f64]) -> (Vec<(Resolved, f64)>, Vec<f64>) {
        let mut current = start.to_vec();
        let mut captures: Vec<Captured> = Vec::new();
        for task in &self.mission.targets {
            let TargetSource::Capture { posture, q, .. } = &task.source else {
                continue;
            };
            if captures.iter().any(|c| &c.posture == posture) {
                continue;
            }
            (self.progress)(Event::Capture(posture.clone()));
            let motion = self.move_to(&format!("capture-{posture}"), q, &current, 0);
            let reached = motion
                .as_ref()
                .is_some_and(|m| m.status == ExecutionStatus::Succeeded);
            if let Some(m) = motion
                .as_ref()
                .filter(|m| !m.achieved_joints_rad.is_empty())
            {
                current = m.achieved_joints_rad.clone();
            }
            let image = match &motion {
                _ if reached => self.capture(posture),
                // The move never reached the platform: a dispatch failure, not perception's.
                Some(m) if m.achieved_joints_rad.is_empty() => {
                    Err(SourceFailure::Dispatch(DispatchFailure {
                        message: m.message.clone().unwrap_or_default(),
                    }))
                }
                _ => Err(SourceFailure::PostureUnreachable {
                    posture: posture.clone(),
                }),
            };
            if let Some(m) = motion {
                self.report.captures.push(m);
            }
            captures.push(Captured {
                posture: posture.clone(),
                image,
            });
        }
        let mut out = Vec::new();
        for task in &self.mission.targets {
            let started = Instant::now();
            let resolved: Resolved = match &task.source {
                TargetSource::Known { opening, axis } => {
                    Resolved::given(task.target_at(*opening, *axis))
                }
                TargetSource::Files {
                    image,
                    body_mask,
                    rim_mask,
                    posture,
                    q,
                } => {
                    let folder = self.image_folder("inputs", &task.id);
                    let files = [image.as_path(), body_mask, rim_mask];
                    from_files(self.mission, task, files, posture, q, &folder)
                }
                TargetSource::Capture { posture, .. } => {
                    let captured = captures.iter().find(|c| &c.posture == posture);
                    match captured.map(|c| &c.image) {
                        Some(Ok(capture)) => {
                            let folder = self.image_folder("captures", posture);
                            from_capture(self.mission, task, capture, posture, &folder, None)
                        }
                        Some(Err(why)) => Resolved::failed(why.clone()),
                        None => Resolved::failed(SourceFailure::NoCapture),
                    }
                }
            };
            if let (Ok(target), Some(_), true) = (&resolved.target, &resolved.record, task.collide)
            {
                Arc::make_mut(&mut self.world).add_obstacle(&tube_obstacle(&task.id, target));
            }
            out.push((resolved, started.elapsed().as_secs_f64()));
        }
        (out, current)
    }

    /// Asks the platform for an image at its current state.
    pub(super) fn capture(&mut self, label: &str) -> Result<CaptureResult, SourceFailure> {
        let request = CaptureRequest {
            protocol: PROTOCOL_VERSION,
            request_id: format!("{}-capture-{label}", self.run_id),
        };
        let c = self.executor.capture(&request)?;
        let robot = &self.mission.robot;
        check_capture(&request, &c, &robot.chain, &robot.intrinsics).map_err(|e| {
            SourceFailure::Dispatch(DispatchFailure {
                message: format!(
                    "the platform's capture {} is unusable: {e}",
                    request.request_id
                ),
            })
        })?;
        if c.status == CaptureStatus::Captured {
            Ok(c)
        } else {
            Err(SourceFailure::NotCaptured {
                message: c.message.unwrap_or_default(),
            })
        }
    }
}
