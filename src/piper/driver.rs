//! The Piper driver behind the agent ([`Driver`]): before moving it reads the status and the
//! joints and refuses an arm in error, in teach mode or away from the plan's start; it enables
//! the motors and waits for the drivers to confirm, sets CAN command mode with MOVE J, streams
//! the plan's timed trajectory as joint targets at a fixed rate while a watchdog reads the
//! feedback, and finishes when the feedback settles at the last waypoint.

use std::time::{Duration, Instant};

use super::bus::{BusError, CanRx, CanTx};
use super::frames::{Command, JointMode, millidegrees};
use super::link::{ArmLink, Measured};
use crate::dispatch::{
    Capture, CaptureError, Driver, ExecutionResult, ExecutionStatus, JointState, PROTOCOL_VERSION,
    Plan, PlatformInfo, TrackingStats, now_unix_s,
};
use crate::plan::TimedWaypoint;
use crate::sim::SimCamera;

/// How the driver streams and what it tolerates.
#[derive(Clone, Debug, PartialEq)]
pub struct PiperSettings {
    /// Joint targets per second while streaming.
    pub rate_hz: f64,
    /// Feedback older than this stops the motion (the watchdog), s.
    pub feedback_timeout_s: f64,
    /// The arm may start at most this far from the plan's first waypoint, per joint, rad.
    pub start_tolerance_rad: f64,
    /// The motion has ended when every joint is this close to the last waypoint, rad.
    pub settle_tolerance_rad: f64,
    /// Longest wait for that after the last target, s.
    pub settle_timeout_s: f64,
    /// Longest wait for the motor drivers to report enabled, s.
    pub enable_timeout_s: f64,
    /// Position-velocity or the MIT-backed joint mode.
    pub joint_mode: JointMode,
    /// Wall time per arm second: 1 on a real arm; below 1 only against the emulator.
    pub time_scale: f64,
}

impl Default for PiperSettings {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            feedback_timeout_s: 0.1,
            start_tolerance_rad: 0.05,
            settle_tolerance_rad: 0.005,
            settle_timeout_s: 2.0,
            enable_timeout_s: 1.0,
            joint_mode: JointMode::PositionVelocity,
            time_scale: 1.0,
        }
    }
}

/// Why the driver could not start.
#[derive(Debug, thiserror::Error)]
pub enum PiperError {
    /// The bus failed.
    #[error(transparent)]
    Bus(#[from] BusError),
    /// Nothing came back.
    #[error(
        "no feedback from the Piper on `{bus}` within {seconds} s: is it powered, and the bus up at 1 Mbit/s?"
    )]
    Silent {
        /// The bus.
        bus: String,
        /// How long the driver waited.
        seconds: f64,
    },
}

/// Why a motion did not start, or did not end at its goal (the result's `message`).
#[derive(Debug, thiserror::Error)]
enum Halt {
    #[error(transparent)]
    Bus(#[from] BusError),
    #[error("no feedback from the arm for {0:.0} ms")]
    Silent(f64),
    #[error("the arm reports {0}")]
    Fault(String),
    #[error(
        "the arm is {distance:.3} rad from the plan's first waypoint at {joint} (tolerance {tolerance} rad)"
    )]
    AwayFromStart {
        distance: f64,
        joint: String,
        tolerance: f64,
    },
    #[error("motors {0:?} did not report enabled within {1} s")]
    NotEnabled(Vec<usize>, f64),
    #[error("the arm did not settle within {seconds} s: {off:.4} rad off at {joint}")]
    Unsettled {
        seconds: f64,
        off: f64,
        joint: String,
    },
}

/// The AgileX Piper over CAN.
pub struct PiperDriver {
    info: PlatformInfo,
    link: ArmLink,
    settings: PiperSettings,
    camera: Option<SimCamera>,
    /// Wall time from entering `execute` to the first joint target on the bus, of the last plan.
    pub last_latency: Option<Duration>,
    /// Joint-target cycles streamed and the arm seconds they took, of the last plan.
    pub last_stream: Option<(u64, f64)>,
}

impl PiperDriver {
    /// Connects on a bus and waits (at most 1 s of arm time) for the arm's first feedback.
    ///
    /// # Errors
    /// [`PiperError`] when the bus fails or the arm stays silent.
    pub fn connect(
        info: PlatformInfo,
        bus: &str,
        tx: Box<dyn CanTx>,
        rx: Box<dyn CanRx>,
        settings: PiperSettings,
    ) -> Result<Self, PiperError> {
        let mut link = ArmLink::start(bus, tx, rx);
        let wait = Duration::from_secs_f64(settings.time_scale);
        link.send(&Command::QueryFirmware)?;
        let first = link
            .wait_for(wait, |m| m.fresh(wait) || m.gone.is_some())
            .map_err(|m| *m);
        match first {
            Ok(m) if m.gone.is_none() => {}
            Ok(m) | Err(m) => {
                return Err(match m.gone {
                    Some(e) => PiperError::Bus(e),
                    None => PiperError::Silent {
                        bus: bus.to_owned(),
                        seconds: 1.0,
                    },
                });
            }
        }
        Ok(Self {
            info,
            link,
            settings,
            camera: None,
            last_latency: None,
            last_stream: None,
        })
    }

    /// The driver with a simulated eye-in-hand camera rendering from the measured joints (the
    /// Piper has no camera on the bus).
    #[must_use]
    pub fn with_camera(mut self, camera: SimCamera) -> Self {
        self.camera = Some(camera);
        self
    }

    /// The latest feedback (for `cylrun piper status`).
    pub fn measured(&self) -> Measured {
        self.link.snapshot()
    }

    fn wall(&self, arm_s: f64) -> Duration {
        Duration::from_secs_f64(arm_s * self.settings.time_scale)
    }

    fn feedback_ok(&self) -> Result<Measured, Halt> {
        let within = self.wall(self.settings.feedback_timeout_s);
        match self.link.wait_for(within, |m| m.fresh(within)) {
            Ok(m) => Ok(m),
            Err(m) => Err(match m.gone {
                Some(e) => Halt::Bus(e),
                None => Halt::Silent(self.settings.feedback_timeout_s * 1e3),
            }),
        }
    }

    /// Checks the arm before anything is sent: fresh feedback, no fault, at the plan's start.
    fn preflight(&self, plan: &Plan) -> Result<Measured, Halt> {
        let m = self.feedback_ok()?;
        if let Some((status, _)) = m.status
            && let Some(fault) = status.fault()
        {
            return Err(Halt::Fault(fault));
        }
        let q = m.joints_rad();
        let first = &plan.waypoints[0].joints_rad;
        if let Some((j, d)) = worst(&q, first)
            && d > self.settings.start_tolerance_rad
        {
            return Err(Halt::AwayFromStart {
                distance: d,
                joint: self.info.joint_names[j].clone(),
                tolerance: self.settings.start_tolerance_rad,
            });
        }
        Ok(m)
    }

    fn enable(&mut self) -> Result<(), Halt> {
        self.link.send(&Command::Enable { motor: 7, on: true })?;
        let wait = self.wall(self.settings.enable_timeout_s);
        self.link
            .wait_for(wait, |m| m.disabled_motors().is_empty())
            .map_err(|m| Halt::NotEnabled(m.disabled_motors(), self.settings.enable_timeout_s))?;
        Ok(self.link.send(&Command::Mode {
            speed_percent: 100,
            joint_mode: self.settings.joint_mode,
        })?)
    }

    /// Sends targets (clamped into the joint limits: nothing beyond them is ever commanded).
    fn command(&mut self, q: &[f64]) -> Result<(), BusError> {
        let mut t = [0i32; 6];
        for (j, v) in q.iter().enumerate().take(6) {
            t[j] = millidegrees(v.clamp(self.info.lower_rad[j], self.info.upper_rad[j]));
        }
        self.link.send(&Command::JointTargets(t))
    }
}

/// The joint farthest from `b`, and how far.
fn worst(a: &[f64], b: &[f64]) -> Option<(usize, f64)> {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(&y.1))
}

/// The plan's joints at `t` (linear between timed waypoints) and the waypoint before `t`.
fn sample(waypoints: &[TimedWaypoint], t: f64) -> (Vec<f64>, usize) {
    let k = waypoints.partition_point(|w| w.t_s <= t).max(1) - 1;
    let (a, Some(b)) = (&waypoints[k], waypoints.get(k + 1)) else {
        return (waypoints[k].joints_rad.clone(), k);
    };
    let s = ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
    let q = a
        .joints_rad
        .iter()
        .zip(&b.joints_rad)
        .map(|(x, y)| x + (y - x) * s)
        .collect();
    (q, k)
}

/// Tracking error accumulated while streaming.
#[derive(Default)]
struct Tracking {
    worst: f64,
    squares: f64,
    samples: usize,
}

impl Tracking {
    fn add(&mut self, measured: &[f64], commanded: &[f64]) {
        for (m, c) in measured.iter().zip(commanded) {
            let e = (m - c).abs();
            self.worst = self.worst.max(e);
            self.squares += e * e;
            self.samples += 1;
        }
    }

    fn stats(&self) -> TrackingStats {
        TrackingStats {
            samples: self.samples,
            max_error_rad: self.worst,
            rms_error_rad: if self.samples > 0 {
                (self.squares / self.samples as f64).sqrt()
            } else {
                0.0
            },
        }
    }
}

/// How a streamed motion ended.
struct Ended {
    status: ExecutionStatus,
    message: Option<String>,
    stopped: Option<usize>,
}

impl PiperDriver {
    /// Streams the plan; returns how it ended.
    fn stream(
        &mut self,
        plan: &Plan,
        entered: Instant,
        tracking: &mut Tracking,
        publish: &mut dyn FnMut(JointState),
        cancelled: &dyn Fn() -> bool,
    ) -> Ended {
        let last = plan.waypoints.len() - 1;
        let total = plan.waypoints[last].t_s;
        let period = 1.0 / self.settings.rate_hz;
        let began = Instant::now();
        let fail = |message: String, stopped| Ended {
            status: ExecutionStatus::Failed,
            message: Some(message),
            stopped: Some(stopped),
        };
        let mut cycle = 0u64;
        loop {
            let t = (cycle as f64 * period).min(total);
            let (q, k) = sample(&plan.waypoints, t);
            if let Err(e) = self.command(&q) {
                return fail(format!("{e}; streaming stopped at t = {t:.2} s"), k);
            }
            if cycle == 0 {
                self.last_latency = Some(entered.elapsed());
            }
            let m = self.link.snapshot();
            let silent = m
                .joints_age(Instant::now())
                .is_none_or(|a| a > self.wall(self.settings.feedback_timeout_s));
            if silent || m.gone.is_some() {
                let why = m.gone.as_ref().map_or_else(
                    || {
                        format!(
                            "feedback silent for more than {:.0} ms",
                            self.settings.feedback_timeout_s * 1e3
                        )
                    },
                    ToString::to_string,
                );
                let _ = self.command(&m.joints_rad());
                return fail(
                    format!("{why} at t = {t:.2} s; streaming stopped, holding"),
                    k,
                );
            }
            if let Some((status, _)) = m.status
                && let Some(fault) = status.fault()
            {
                let _ = self.command(&m.joints_rad());
                return fail(format!("the arm reports {fault} at t = {t:.2} s"), k);
            }
            let measured = m.joints_rad();
            tracking.add(&measured, &q);
            if cycle.is_multiple_of(4) {
                publish(self.joint_state(plan, measured.clone()));
            }
            if cancelled() {
                let _ = self.command(&measured);
                return Ended {
                    status: ExecutionStatus::Cancelled,
                    message: Some(format!("cancelled at t = {t:.2} s; holding")),
                    stopped: Some(k),
                };
            }
            if t >= total {
                let arm_s = began.elapsed().as_secs_f64() / self.settings.time_scale;
                self.last_stream = Some((cycle + 1, arm_s));
                return Ended {
                    status: ExecutionStatus::Succeeded,
                    message: None,
                    stopped: Some(last),
                };
            }
            cycle += 1;
            let next = began + self.wall(cycle as f64 * period);
            if let Some(wait) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
    }

    /// Waits for the feedback to settle at the goal.
    fn settle(&self, goal: &[f64]) -> Result<Measured, Halt> {
        let tolerance = self.settings.settle_tolerance_rad;
        let wait = self.wall(self.settings.settle_timeout_s);
        self.link
            .wait_for(wait, |m| {
                worst(&m.joints_rad(), goal).is_some_and(|(_, d)| d <= tolerance)
            })
            .map_err(|m| {
                let (j, off) = worst(&m.joints_rad(), goal).unwrap_or((0, f64::NAN));
                Halt::Unsettled {
                    seconds: self.settings.settle_timeout_s,
                    off,
                    joint: self.info.joint_names.get(j).cloned().unwrap_or_default(),
                }
            })
    }

    fn joint_state(&self, plan: &Plan, q: Vec<f64>) -> JointState {
        JointState {
            plan_id: plan.plan_id.clone(),
            stamp_unix_s: now_unix_s(),
            names: self.info.joint_names.clone(),
            position_rad: q,
        }
    }
}

impl Driver for PiperDriver {
    fn info(&self) -> &PlatformInfo {
        &self.info
    }

    fn kind(&self) -> &str {
        if self.link.bus() == "emulator" {
            "piper (emulator)"
        } else {
            "piper"
        }
    }

    fn state(&self) -> Vec<f64> {
        self.link.snapshot().joints_rad()
    }

    fn execute(
        &mut self,
        plan: &Plan,
        publish: &mut dyn FnMut(JointState),
        cancelled: &dyn Fn() -> bool,
    ) -> ExecutionResult {
        let entered = Instant::now();
        let started = now_unix_s();
        let mut tracking = Tracking::default();
        let ended = match self.preflight(plan).and_then(|_| self.enable()) {
            Err(why) => Ended {
                status: ExecutionStatus::Failed,
                message: Some(format!("{why}; nothing moved")),
                stopped: None,
            },
            Ok(()) => {
                let ended = self.stream(plan, entered, &mut tracking, publish, cancelled);
                match ended.status {
                    ExecutionStatus::Succeeded => match self.settle(&plan.expected_final_rad) {
                        Ok(_) => ended,
                        Err(why) => Ended {
                            status: ExecutionStatus::Failed,
                            message: Some(why.to_string()),
                            stopped: ended.stopped,
                        },
                    },
                    _ => ended,
                }
            }
        };
        let measured = self.link.snapshot().joints_rad();
        publish(self.joint_state(plan, measured.clone()));
        ExecutionResult {
            protocol: PROTOCOL_VERSION,
            plan_id: plan.plan_id.clone(),
            status: ended.status,
            message: ended.message,
            measured_final_rad: measured,
            stopped_at_waypoint: ended.stopped,
            started_unix_s: started,
            finished_unix_s: now_unix_s(),
            tracking: tracking.stats(),
            replayed: false,
        }
    }

    fn capture(&mut self) -> Result<Capture, CaptureError> {
        let q = self.state();
        let camera = self.camera.as_mut().ok_or(CaptureError::NoCamera)?;
        Ok(camera.capture(&q))
    }
}
