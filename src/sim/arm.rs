//! The simulated arm: replays a trajectory and reports a measured state with tracking error.

use std::time::Duration;

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rand_distr::{Distribution, StandardNormal};

use super::render::RenderScene;
use crate::dispatch::{
    Capture, CaptureError, Driver, ExecutionResult, ExecutionStatus, JointState, PROTOCOL_VERSION,
    Plan, PlatformInfo, TrackingStats, now_unix_s,
};
use crate::robot::{Chain, Intrinsics, Iso};
use crate::settings::ExecutionSettings;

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
}

/// A simulated arm.
pub struct SimulatedArm {
    info: PlatformInfo,
    state: Vec<f64>,
    model: ExecutionSettings,
    rng: Xoshiro256PlusPlus,
    camera: Option<SimCamera>,
    captures: u64,
}

impl SimulatedArm {
    /// An arm at `start`.
    pub fn new(info: PlatformInfo, start: Vec<f64>, model: ExecutionSettings) -> Self {
        Self {
            info,
            state: start,
            rng: Xoshiro256PlusPlus::seed_from_u64(model.rng_seed),
            model,
            camera: None,
            captures: 0,
        }
    }

    /// The arm with a simulated camera.
    #[must_use]
    pub fn with_camera(mut self, camera: SimCamera) -> Self {
        self.camera = Some(camera);
        self
    }

    fn measure(&mut self, commanded: &[f64], with_bias: bool) -> Vec<f64> {
        commanded
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let bias = if with_bias { self.model.bias[j] } else { 0.0 };
                let z: f64 = StandardNormal.sample(&mut self.rng);
                c + bias + self.model.noise_std[j] * z
            })
            .collect()
    }
}

impl Driver for SimulatedArm {
    fn info(&self) -> &PlatformInfo {
        &self.info
    }

    fn state(&self) -> Vec<f64> {
        self.state.clone()
    }

    fn execute(
        &mut self,
        plan: &Plan,
        publish: &mut dyn FnMut(JointState),
        cancelled: &dyn Fn() -> bool,
    ) -> ExecutionResult {
        let started = now_unix_s();
        let (mut worst, mut squares, mut samples) = (0.0f64, 0.0, 0usize);
        let mut previous_t = 0.0;
        let last = plan.waypoints.len() - 1;
        for (k, w) in plan.waypoints.iter().enumerate() {
            if self.model.realtime_factor > 0.0 {
                let wait = (w.t_s - previous_t) * self.model.realtime_factor;
                std::thread::sleep(Duration::from_secs_f64(wait.max(0.0)));
            }
            previous_t = w.t_s;
            let measured = if k == last {
                self.measure(&w.joints_rad, true)
            } else {
                self.measure(&w.joints_rad, false)
            };
            for (m, c) in measured.iter().zip(&w.joints_rad) {
                let e = (m - c).abs();
                worst = worst.max(e);
                squares += e * e;
            }
            samples += measured.len();
            self.state = measured.clone();
            publish(JointState {
                plan_id: plan.plan_id.clone(),
                stamp_unix_s: now_unix_s(),
                names: self.info.joint_names.clone(),
                position_rad: measured,
            });
            if k < last && cancelled() {
                return ExecutionResult {
                    protocol: PROTOCOL_VERSION,
                    plan_id: plan.plan_id.clone(),
                    status: ExecutionStatus::Cancelled,
                    message: Some(format!("cancelled; stopped at waypoint {k} of {last}")),
                    measured_final_rad: self.state.clone(),
                    stopped_at_waypoint: Some(k),
                    started_unix_s: started,
                    finished_unix_s: now_unix_s(),
                    tracking: stats(worst, squares, samples),
                    replayed: false,
                };
            }
        }
        ExecutionResult {
            protocol: PROTOCOL_VERSION,
            plan_id: plan.plan_id.clone(),
            status: ExecutionStatus::Succeeded,
            message: None,
            measured_final_rad: self.state.clone(),
            stopped_at_waypoint: Some(last),
            started_unix_s: started,
            finished_unix_s: now_unix_s(),
            tracking: stats(worst, squares, samples),
            replayed: false,
        }
    }

    fn capture(&mut self) -> Result<Capture, CaptureError> {
        self.render()
    }
}

impl SimulatedArm {
    fn render(&mut self) -> Result<Capture, CaptureError> {
        let camera = self.camera.as_ref().ok_or(CaptureError::NoScene)?;
        let pose = crate::observe::camera_fk(&camera.chain, &self.state, &camera.tip_from_camera);
        let mut scene = camera.scene.clone();
        scene.seed = scene.seed.wrapping_add(self.captures);
        self.captures += 1;
        let r = scene.render(&pose, &camera.intrinsics);
        let masks = scene
            .tubes
            .iter()
            .zip(r.body)
            .zip(r.opening)
            .map(|((t, b), o)| (t.id.clone(), b, o))
            .collect();
        Ok(Capture {
            rgb: r.rgb,
            masks,
            joints: self.state.clone(),
            intrinsics: camera.intrinsics,
        })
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
