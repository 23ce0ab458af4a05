//! Coarse to fine (beyond the paper): at a pipe's first view the camera captures again from
//! close, and the view is kept, re-solved or moved against the closer estimate.

use std::sync::Arc;
use std::time::Instant;

use crate::dispatch::CaptureResult;
use crate::mission::{TargetSource, TargetTask};
use crate::observe::Target;
use crate::report::{
    LookDecision, MotionReport, PerceptionRecord, SecondLook, TargetBase, Visit, VisitEnd,
};

use super::run::{Event, Runner};
use super::segmented::{Wanted, near, segment_capture};
use super::source::{Resolved, from_capture};
use super::world::tube_obstacle;

/// What the second look made of the first view.
pub(super) struct Look {
    /// The record for the report.
    pub record: SecondLook,
    /// Time spent capturing and perceiving, s.
    pub capture_s: f64,
    /// What happens next.
    pub next: LookNext,
    /// The capture at the first view (it shows the executed state unless the arm moved).
    pub capture: Option<CaptureResult>,
}

/// What follows a second look.
pub(super) enum LookNext {
    /// No closer estimate: verify the first view against the first estimate.
    KeepFirst,
    /// Verify the first view against the closer estimate; `set_aside` is a visit toward it that
    /// could not be solved or planned (the arm still sits at the first view).
    Stay {
        /// The closer estimate.
        closer: Target,
        /// The visit that did not reach a view.
        set_aside: Option<Visit>,
    },
    /// The arm was sent to a new view of the closer estimate (it may have failed); the visit
    /// records the target it was solved for.
    Moved {
        /// The new visit.
        visit: Visit,
    },
}

impl Runner<'_> {
    /// Captures at the first view (`approach`), perceives the opening from close, and stays,
    /// re-solves or moves. `first` is the target the first view was solved for, `survey` the
    /// first estimate's perception record.
    pub(super) fn second_look(
        &mut self,
        task: &TargetTask,
        first: &Target,
        approach: MotionReport,
        survey: Option<&PerceptionRecord>,
    ) -> Look {
        (self.progress)(Event::Stage("second look"));
        let source_started = Instant::now();
        let q = approach.achieved_joints_rad.clone();
        let label = format!("view-{}", task.id);
        let folder = self.image_folder("captures", &label);
        let mut captured = self.capture(&label);
        let resolved = match &mut captured {
            Ok(capture) => {
                let within = match &task.source {
                    TargetSource::Capture { expected, .. } => expected.map(|e| e.within),
                    _ => None,
                };
                let wanted = Wanted {
                    id: &task.id,
                    expected: Some(near(first.opening, within)),
                };
                let matches = segment_capture(self.mission, capture, &[wanted]);
                from_capture(
                    self.mission,
                    task,
                    capture,
                    "first view",
                    &folder,
                    Some(first),
                    matches.first(),
                )
            }
            Err(why) => Resolved::failed(why.clone()),
        };
        let capture = captured.ok();
        let capture_s = source_started.elapsed().as_secs_f64();
        let bare = || {
            let robot = &self.mission.robot;
            let camera = crate::observe::camera_fk(&robot.chain, &q, &robot.tip_from_camera);
            PerceptionRecord::new("capture", "first view", &q, &camera, Default::default())
        };
        let (closer, perception) = (resolved.target, resolved.record.unwrap_or_else(bare));
        let mut record = SecondLook {
            first_target: TargetBase::of(first),
            approach,
            perception,
            opening_shift_m: None,
            axis_turn_rad: None,
            axis_from_first_estimate: false,
            decision: LookDecision::KeptFirst,
            check: None,
            note: None,
        };
        let keep_first = |mut record: SecondLook, why: String| {
            record.note = Some(why);
            Look {
                record,
                capture_s,
                next: LookNext::KeepFirst,
                capture: capture.clone(),
            }
        };
        let closer = match closer {
            Ok(t) => t,
            Err(why) => return keep_first(record, why.to_string()),
        };
        // The closer view fixes the centre (its error grows with depth²); the axis comes from
        // the more oblique view (an ellipse near a circle leaves the tilt ill-conditioned, and
        // the first view looks along the axis by design).
        let oblique = |r: Option<&PerceptionRecord>| {
            r.and_then(PerceptionRecord::obliquity_rad).unwrap_or(0.0)
        };
        record.axis_from_first_estimate = record.perception.bottom.is_none()
            && oblique(survey) > oblique(Some(&record.perception));
        let closer = if record.axis_from_first_estimate {
            task.target_at(closer.opening, first.axis)
        } else {
            closer
        };
        // The camera-side check the search applies from this start (graph::compile), so the
        // stay check, a stay's verification and a re-solve all use the same target.
        let robot = &self.mission.robot;
        let camera = crate::observe::camera_fk(&robot.chain, &q, &robot.tip_from_camera);
        let closer = closer.facing(&camera.translation.vector);
        record.opening_shift_m = Some((closer.opening - first.opening).norm());
        record.axis_turn_rad = Some(closer.axis.angle(&first.axis));
        if task.collide {
            let world = Arc::make_mut(&mut self.world);
            world.remove_obstacle(&task.id);
            world.add_obstacle(&tube_obstacle(&task.id, &closer));
        }
        // Stay only with margin: a view at the edge of the region for the closer estimate is
        // re-solved toward its centre.
        let here = match self.check(task, &closer, &q) {
            Ok(v) => v,
            Err(why) => return keep_first(record, why.to_string()),
        };
        let c = &task.constraints;
        let stay = here.success
            && here.axis_error_rad <= 0.5 * c.axis_max_rad
            && here.lateral_error_m <= 0.5 * c.lateral_max_m;
        record.check = Some(here);
        if stay {
            record.decision = LookDecision::Stayed;
            return Look {
                record,
                capture_s,
                next: LookNext::Stay {
                    closer,
                    set_aside: None,
                },
                capture,
            };
        }
        let visit = self.visit(task, closer.clone(), &q);
        let next = match &visit.end {
            VisitEnd::Executed(_) => {
                record.decision = LookDecision::Moved;
                LookNext::Moved { visit }
            }
            VisitEnd::DispatchFailed { reason } | VisitEnd::ExecutionFailed { reason, .. } => {
                record.decision = LookDecision::Moved;
                record.note = Some(reason.clone());
                LookNext::Moved { visit }
            }
            VisitEnd::NoFeasibleView { .. } | VisitEnd::PlanningFailed { .. } => {
                // The arm still sits at the first view: verify it there against the closer
                // estimate.
                record.decision = LookDecision::StayedUnsolved;
                record.note = visit.end.reason();
                LookNext::Stay {
                    closer,
                    set_aside: Some(visit),
                }
            }
        };
        Look {
            record,
            capture_s,
            next,
            capture,
        }
    }
}
