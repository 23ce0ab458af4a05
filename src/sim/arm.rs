//! The simulated arm: replays a trajectory and reports a measured state with tracking error.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use image::GrayImage;

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};

use super::faults::{Degradation, degrade};
use super::render::{RenderScene, Rendered};
use crate::dispatch::{
    Capture, CaptureError, Driver, ExecutionResult, ExecutionStatus, JointState, Monitor,
    PROTOCOL_VERSION, Plan, PlatformInfo, Reading, StateError, TrackingStats, now_unix_s,
};
use crate::perceive::Inputs;
use crate::robot::{Chain, Intrinsics, Iso};
use crate::segment::{Segmenter, best_overlap};
use crate::settings::{ExecutionSettings, MaskFaultKind, MaskFaults};

/// The simulated arm's control period: cancel takes effect within one, s.
const CONTROL_PERIOD_S: f64 = 0.01;

/// The simulated eye-in-hand camera: renders the true scene from the arm's measured state.
pub struct SimCamera {
    /// What the camera sees (the truth).
    pub scene: RenderScene,
    /// The chain, for the camera pose.
    pub chain: Chain,
    /// ᴱT_C.
    pub tip_from_camera: Iso,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Images taken so far (each is rendered with its own noise seed).
    pub captures: u64,
    /// A segmenter's faults in chosen targets' masks of the first captures.
    pub faults: Option<MaskFaults>,
    /// The learned segmenter whose masks replace the renderer's (`execution.masks:
    /// segmenter`).
    pub segmenter: Option<Arc<Segmenter>>,
    /// The image alone, no masks (`execution.masks: none`), as a real camera gives.
    pub image_only: bool,
}

impl SimCamera {
    /// An image of the true scene from joint state `q`, with each tube's masks.
    pub fn capture(&mut self, q: &[f64]) -> Capture {
        let pose = crate::observe::camera_fk(&self.chain, q, &self.tip_from_camera);
        let mut scene = self.scene.clone();
        let index = self.captures;
        scene.seed = scene.seed.wrapping_add(index);
        self.captures += 1;
        let mut r = scene.render(&pose, &self.intrinsics);
        if let Some(segmenter) = &self.segmenter {
            segmented_masks(segmenter, &mut r);
        }
        let mut rgb = r.rgb;
        let faults = self.faults.as_ref().filter(|f| index < f.captures);
        let mut masks = Vec::with_capacity(scene.tubes.len());
        for (i, t) in scene.tubes.iter().enumerate() {
            let (body, opening) = (r.body[i].clone(), r.opening[i].clone());
            let Some(f) = faults.filter(|f| f.targets.contains(&t.id)) else {
                masks.push((t.id.clone(), body, opening));
                continue;
            };
            let degradation = match f.kind {
                MaskFaultKind::Combined => Degradation::Combined,
                MaskFaultKind::Leak => Degradation::Leak,
                MaskFaultKind::WrongPipe => {
                    // The next tube that shows: a sound pipe, the wrong one.
                    let shown = |j: &usize| r.opening[*j].pixels().any(|p| p.0[0] > 0);
                    let n = scene.tubes.len();
                    let other = (1..n).map(|k| (i + k) % n).find(shown).unwrap_or(i);
                    masks.push((
                        t.id.clone(),
                        r.body[other].clone(),
                        r.opening[other].clone(),
                    ));
                    continue;
                }
                MaskFaultKind::FlippedBody => Degradation::FlippedBody,
            };
            // An occluder darkens the image too: the faults go on the shared image.
            let mut inputs = Inputs { rgb, body, opening };
            degrade(&mut inputs, degradation, f.seed.wrapping_add(index));
            rgb = inputs.rgb;
            masks.push((t.id.clone(), inputs.body, inputs.opening));
        }
        if self.image_only {
            masks.clear();
        }
        Capture {
            rgb,
            masks,
            joints: q.to_vec(),
            intrinsics: self.intrinsics,
        }
    }
}

/// Replaces each tube's rendered masks by those of the pipe the segmenter found over its
/// opening (the renderer's opening only names which pipe is which target); empty masks when
/// it found none. A segmenter that fails on the image finds nothing.
fn segmented_masks(segmenter: &Segmenter, r: &mut Rendered) {
    let pipes = segmenter.segment(&r.rgb).unwrap_or_default();
    let (w, h) = r.rgb.dimensions();
    for (body, opening) in r.body.iter_mut().zip(&mut r.opening) {
        let found = best_overlap(&pipes, opening).map(|(p, _)| p);
        *body = found.map_or_else(|| GrayImage::new(w, h), |p| p.body.clone());
        *opening = found.map_or_else(|| GrayImage::new(w, h), |p| p.opening.clone());
    }
}

/// The simulated arm's state as the agent reads it: the model's, current at every call (it
/// has no feedback stream to go stale).
struct SimMonitor(Mutex<Vec<f64>>);

impl Monitor for SimMonitor {
    fn state(&self) -> Result<Reading, StateError> {
        let q = self.0.lock().map_err(|_| StateError::NoFeedback)?;
        Ok(Reading {
            position_rad: q.clone(),
            stamp_unix_s: now_unix_s(),
            age_s: 0.0,
        })
    }
}

/// A simulated arm.
pub struct SimulatedArm {
    info: PlatformInfo,
    /// The measured state, shared with the agent.
    shared: Arc<SimMonitor>,
    model: ExecutionSettings,
    rng: Xoshiro256PlusPlus,
    camera: Option<SimCamera>,
}

impl SimulatedArm {
    /// An arm at `start`.
    pub fn new(info: PlatformInfo, start: Vec<f64>, model: ExecutionSettings) -> Self {
        Self {
            info,
            shared: Arc::new(SimMonitor(Mutex::new(start))),
            rng: Xoshiro256PlusPlus::seed_from_u64(model.rng_seed),
            model,
            camera: None,
        }
    }

    /// The arm with a simulated camera.
    #[must_use]
    pub fn with_camera(mut self, camera: SimCamera) -> Self {
        self.camera = Some(camera);
        self
    }

    /// The measured state at `commanded`: bias (at the goal) and Gaussian noise, clamped into
    /// the joint limits, as a real arm's encoders can never read beyond its stops.
    fn measure(&mut self, commanded: &[f64], with_bias: bool) -> Vec<f64> {
        commanded
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let bias = if with_bias { self.model.bias[j] } else { 0.0 };
                let z: f64 = StandardNormal.sample(&mut self.rng);
                let v = c + bias + self.model.noise_std[j] * z;
                v.clamp(self.info.lower_rad[j], self.info.upper_rad[j])
            })
            .collect()
    }

    /// Plays the segment from `t0_s` to `t1_s` in real time (scaled by the realtime factor), one
    /// control period at a time; `Some(fraction)` of the segment done when `cancelled()` turned
    /// true inside it. Instant playback (factor 0) never waits.
    fn play_segment(&self, t0_s: f64, t1_s: f64, cancelled: &dyn Fn() -> bool) -> Option<f64> {
        let total = (t1_s - t0_s) * self.model.realtime_factor;
        if total <= 0.0 || !total.is_finite() {
            return None;
        }
        let mut done = 0.0;
        while done < total {
            if cancelled() {
                return Some(done / total);
            }
            let step = CONTROL_PERIOD_S.min(total - done);
            std::thread::sleep(Duration::from_secs_f64(step));
            done += step;
        }
        None
    }

    /// The measured joints.
    fn joints(&self) -> Vec<f64> {
        self.shared.0.lock().map(|q| q.clone()).unwrap_or_default()
    }

    fn publish_state(
        &mut self,
        plan: &Plan,
        measured: &[f64],
        publish: &mut dyn FnMut(JointState),
    ) {
        if let Ok(mut shared) = self.shared.0.lock() {
            shared.clone_from_slice(measured);
        }
        publish(JointState {
            plan_id: plan.plan_id.clone(),
            stamp_unix_s: now_unix_s(),
            names: self.info.joint_names.clone(),
            position_rad: measured.to_vec(),
            error: None,
        });
    }
}

impl Driver for SimulatedArm {
    fn info(&self) -> &PlatformInfo {
        &self.info
    }

    fn kind(&self) -> &str {
        "simulated"
    }

    fn monitor(&self) -> Arc<dyn Monitor> {
        self.shared.clone()
    }

    fn execute(
        &mut self,
        plan: &Plan,
        publish: &mut dyn FnMut(JointState),
        cancelled: &dyn Fn() -> bool,
    ) -> ExecutionResult {
        let started = now_unix_s();
        let (mut worst, mut squares, mut samples) = (0.0f64, 0.0, 0usize);
        let last = plan.waypoints.len() - 1;
        let result = |arm: &Self, status, message, stopped, tracking| ExecutionResult {
            protocol: PROTOCOL_VERSION,
            plan_id: plan.plan_id.clone(),
            status,
            message,
            measured_final_rad: arm.joints(),
            stopped_at_waypoint: stopped,
            started_unix_s: started,
            finished_unix_s: now_unix_s(),
            tracking,
            replayed: false,
        };
        for (k, w) in plan.waypoints.iter().enumerate() {
            if k > 0
                && let Some(fraction) =
                    self.play_segment(plan.waypoints[k - 1].t_s, w.t_s, cancelled)
            {
                // Cancelled inside the segment: hold where the arm is at this control cycle.
                let from = &plan.waypoints[k - 1].joints_rad;
                let commanded: Vec<f64> = from
                    .iter()
                    .zip(&w.joints_rad)
                    .map(|(a, b)| a + (b - a) * fraction)
                    .collect();
                let measured = self.measure(&commanded, false);
                self.publish_state(plan, &measured, publish);
                let message = format!("cancelled between waypoints {} and {k} of {last}", k - 1);
                let tracking = stats(worst, squares, samples);
                return result(
                    self,
                    ExecutionStatus::Cancelled,
                    Some(message),
                    Some(k - 1),
                    tracking,
                );
            }
            let measured = self.measure(&w.joints_rad, k == last);
            for (m, c) in measured.iter().zip(&w.joints_rad) {
                let e = (m - c).abs();
                worst = worst.max(e);
                squares += e * e;
            }
            samples += measured.len();
            self.publish_state(plan, &measured, publish);
            if k < last && cancelled() {
                let message = format!("cancelled; stopped at waypoint {k} of {last}");
                let tracking = stats(worst, squares, samples);
                return result(
                    self,
                    ExecutionStatus::Cancelled,
                    Some(message),
                    Some(k),
                    tracking,
                );
            }
        }
        let tracking = stats(worst, squares, samples);
        result(self, ExecutionStatus::Succeeded, None, Some(last), tracking)
    }

    fn capture(&mut self) -> Result<Capture, CaptureError> {
        let q = self.joints();
        let camera = self.camera.as_mut().ok_or(CaptureError::NoScene)?;
        Ok(camera.capture(&q))
    }
}

fn stats(worst: f64, squares: f64, samples: usize) -> TrackingStats {
    TrackingStats {
        samples,
        max_error_rad: worst,
        rms_error_rad: if samples > 0 {
            (squares / samples as f64).sqrt()
        } else {
            0.0
        },
    }
}
