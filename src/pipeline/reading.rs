//! Reading the chart at the bottom (a stage after verification): the image at the executed
//! state, rectified by the camera pose of the joints it was taken at and the cavity the view
//! was solved for (what the robot knows; the truth only grades the reading).

use std::time::Instant;

use crate::dispatch::CaptureResult;
use crate::mission::TargetTask;
use crate::observe::{Target, camera_fk};
use crate::read::{METRES_PER_PX, grade, read_bottom};
use crate::report::ReadingRecord;

use super::run::{Event, Runner};

impl Runner<'_> {
    /// A capture at the executed state (`final-<id>`), its PNG saved as it came; `None` when
    /// the platform does not capture.
    pub(super) fn final_capture(&mut self, task: &TargetTask) -> Option<(String, CaptureResult)> {
        let label = format!("final-{}", task.id);
        let capture = self.capture(&label).ok()?;
        let folder = self.image_folder("captures", &label);
        let Some(dir) = folder.target_dir() else {
            return Some((String::new(), capture));
        };
        // The PNG as it came (its header was checked on arrival): no decode, no re-encode.
        let saved = capture
            .image_png_bytes()
            .map_err(|e| e.to_string())
            .and_then(|png| {
                std::fs::create_dir_all(&dir)
                    .and_then(|()| std::fs::write(dir.join("image.png"), png))
                    .map_err(|e| e.to_string())
            });
        match saved {
            Ok(()) => Some((folder.recorded("image.png"), capture)),
            Err(e) => {
                tracing::warn!("cannot save the final image of {}: {e}", task.id);
                Some((String::new(), capture))
            }
        }
    }

    /// Reads the chart of `task` in `capture` (saved as `image`), rectified against `target`.
    pub(super) fn read(
        &mut self,
        task: &TargetTask,
        target: &Target,
        capture: &CaptureResult,
        image: &str,
    ) -> ReadingRecord {
        (self.progress)(Event::Stage("read"));
        let started = Instant::now();
        let robot = &self.mission.robot;
        let k = capture.intrinsics.unwrap_or(robot.intrinsics);
        let camera = camera_fk(&robot.chain, &capture.joints_rad, &robot.tip_from_camera);
        let mut record = ReadingRecord {
            image: image.to_owned(),
            rectified: String::new(),
            metres_per_px: METRES_PER_PX,
            joints_rad: capture.joints_rad.clone(),
            optotypes: Vec::new(),
            truth: None,
            error: None,
            read_s: 0.0,
        };
        let rgb = capture
            .image_png_bytes()
            .map_err(|e| e.to_string())
            .and_then(|png| image::load_from_memory(&png).map_err(|e| e.to_string()));
        let reading = rgb.and_then(|rgb| {
            read_bottom(&rgb.to_rgb8(), &k, &camera, target, &task.chart_up)
                .map_err(|e| e.to_string())
        });
        match reading {
            Err(why) => record.error = Some(why),
            Ok(reading) => {
                let folder = self.image_folder("captures", &format!("bottom-{}", task.id));
                if let Some(dir) = folder.target_dir() {
                    let saved = std::fs::create_dir_all(&dir)
                        .map_err(|e| e.to_string())
                        .and_then(|()| {
                            reading
                                .rectified
                                .save(dir.join("rectified.png"))
                                .map_err(|e| e.to_string())
                        });
                    match saved {
                        Ok(()) => record.rectified = folder.recorded("rectified.png"),
                        Err(e) => tracing::warn!("cannot save the bottom of {}: {e}", task.id),
                    }
                }
                record.truth = task.truth.is_some().then(|| grade(&reading, &task.chart));
                record.optotypes = reading.optotypes;
            }
        }
        record.read_s = started.elapsed().as_secs_f64();
        record
    }
}
