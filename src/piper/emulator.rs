//! A model of the Piper's controller firmware on the other end of an in-memory bus, answering
//! the frames the real arm answers: motor enable per motor, control and move modes, joint
//! targets tracked with a first-order lag under the joint velocity limits, status and joint
//! feedback every 5 ms (motor feedback every 20 ms), error codes for targets beyond the
//! limits, emergency stop and resume, the firmware version. Faults can be injected for tests.

use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::bus::{CanRx, CanTx, MemoryEnd, memory_bus};
use super::frames::{
    ArmStatus, Command, Feedback, Frame, MOTOR_ENABLED, decode_command, millidegrees, radians,
};
use crate::dispatch::PlatformInfo;

/// The firmware version the emulator reports.
pub const EMULATED_FIRMWARE: &[u8; 8] = b"S-V1.6-3";

/// What to break, for tests. The clocks start at the first joint target of motion number
/// `from_motion` (motions are counted by the enable commands that start them; 0 and 1 both
/// mean the first).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Faults {
    /// Feedback stops this long (emulated time, s) after the clocks start.
    pub silent_after_s: Option<f64>,
    /// The status reports `joint 3 communication error` this long after the clocks start.
    pub error_after_s: Option<f64>,
    /// The motion whose first joint target starts the clocks.
    pub from_motion: usize,
}

/// The emulated arm.
#[derive(Clone, Debug, PartialEq)]
pub struct EmulatorConfig {
    /// Lower joint limits, rad.
    pub lower: Vec<f64>,
    /// Upper joint limits, rad.
    pub upper: Vec<f64>,
    /// Joint velocity limits, rad/s.
    pub velocity: Vec<f64>,
    /// Where the arm is at power-on, rad.
    pub start: Vec<f64>,
    /// Time constant of the joint servo's first-order lag, s.
    pub lag_s: f64,
    /// Wall time per emulated second (1 real time; 0.2 five times faster).
    pub time_scale: f64,
    /// Injected faults.
    pub faults: Faults,
}

impl EmulatorConfig {
    /// The arm of a platform, powered on at `start`, its clock at `time_scale`, no faults.
    pub fn of(info: &PlatformInfo, start: &[f64], time_scale: f64) -> Self {
        Self {
            lower: info.lower_rad.clone(),
            upper: info.upper_rad.clone(),
            velocity: info.velocity_rad_s.clone(),
            start: start.to_vec(),
            lag_s: 0.03,
            time_scale,
            faults: Faults::default(),
        }
    }
}

/// The feedback period, s (200 Hz).
pub const FEEDBACK_PERIOD_S: f64 = 0.005;

struct Firmware {
    config: EmulatorConfig,
    position: Vec<f64>,
    target: Vec<f64>,
    enabled: [bool; 6],
    can_mode: bool,
    status: ArmStatus,
    moving_since: Option<f64>,
    motions: usize,
    firmware_asked: bool,
}

impl Firmware {
    fn apply(&mut self, command: Command, pair: Option<usize>, now: f64) {
        match command {
            Command::EmergencyStop => self.status.arm_status = 1,
            Command::Resume => {
                self.status.arm_status = 0;
                self.target.clone_from(&self.position);
            }
            Command::Mode { .. } => {
                self.can_mode = true;
                self.status.ctrl_mode = 1;
                self.status.mode_feed = 1;
            }
            Command::Enable { motor, on } => {
                self.motions += usize::from(on);
                for (m, e) in self.enabled.iter_mut().enumerate() {
                    if motor == 7 || usize::from(motor) == m + 1 {
                        *e = on;
                    }
                }
            }
            Command::QueryFirmware => self.firmware_asked = true,
            Command::JointTargets(t) => {
                let Some(k) = pair else { return };
                if self.motions >= self.config.faults.from_motion {
                    self.moving_since.get_or_insert(now);
                }
                for j in [2 * k, 2 * k + 1] {
                    let q = radians(t[j]);
                    if q < self.config.lower[j] - 1e-4 || q > self.config.upper[j] + 1e-4 {
                        // The firmware refuses the target and says which joint.
                        self.status.arm_status = 4;
                        self.status.err_code |= 1 << (j + 8);
                    } else if self.status.arm_status == 0 {
                        self.target[j] = q;
                    }
                }
            }
        }
    }

    fn step(&mut self, dt: f64) {
        let moving =
            self.can_mode && self.status.arm_status == 0 && self.enabled.iter().all(|e| *e);
        let mut settled = true;
        for j in 0..self.position.len() {
            if moving {
                let v = ((self.target[j] - self.position[j]) / self.config.lag_s)
                    .clamp(-self.config.velocity[j], self.config.velocity[j]);
                self.position[j] += v * dt;
            }
            settled &= (self.target[j] - self.position[j]).abs() < 1e-3;
        }
        self.status.motion_status = u8::from(!settled);
    }

    fn feedback(&mut self, tick: u64) -> Vec<Feedback> {
        let mut out = vec![Feedback::Status(self.status)];
        for k in 0..3 {
            out.push(Feedback::Joints {
                pair: k,
                millidegrees: [
                    millidegrees(self.position[2 * k]),
                    millidegrees(self.position[2 * k + 1]),
                ],
            });
        }
        if tick.is_multiple_of(4) {
            for (motor, on) in self.enabled.iter().enumerate() {
                let status = if *on { MOTOR_ENABLED } else { 0 };
                out.push(Feedback::Motor { motor, status });
            }
        }
        if std::mem::take(&mut self.firmware_asked) {
            out.push(Feedback::Firmware(*EMULATED_FIRMWARE));
        }
        out
    }
}

/// Starts the emulator on a new in-memory bus; returns the driver's end and the thread, which
/// ends when the driver's end is dropped.
pub fn spawn_emulator(config: EmulatorConfig) -> (MemoryEnd, JoinHandle<()>) {
    let (driver_end, arm_end) = memory_bus("emulator");
    let (tx, rx) = arm_end.split();
    (
        driver_end,
        spawn_emulator_on(Box::new(tx), Box::new(rx), config),
    )
}

/// Starts the emulator on a bus of its own (e.g. the far end of a SocketCAN interface); the
/// thread ends when the bus fails.
pub fn spawn_emulator_on(
    tx: Box<dyn CanTx>,
    rx: Box<dyn CanRx>,
    config: EmulatorConfig,
) -> JoinHandle<()> {
    std::thread::spawn(move || run(tx, rx, config))
}

/// Every frame waiting on `rx`, or `None` when the bus is gone.
fn drain(rx: &mut dyn CanRx) -> Option<Vec<Frame>> {
    let mut out = Vec::new();
    loop {
        match rx.recv(Duration::ZERO) {
            Ok(Some(f)) => out.push(f),
            Ok(None) => return Some(out),
            Err(_) => return None,
        }
    }
}

fn run(mut tx: Box<dyn CanTx>, mut rx: Box<dyn CanRx>, config: EmulatorConfig) {
    let scale = config.time_scale.max(0.01);
    let faults = config.faults.clone();
    let mut arm = Firmware {
        position: config.start.clone(),
        target: config.start.clone(),
        enabled: [false; 6],
        can_mode: false,
        status: ArmStatus::default(),
        moving_since: None,
        motions: 0,
        firmware_asked: false,
        config,
    };
    let started = Instant::now();
    let mut tick = 0u64;
    loop {
        let now = tick as f64 * FEEDBACK_PERIOD_S;
        let Some(frames) = drain(rx.as_mut()) else {
            return;
        };
        for frame in &frames {
            if let Some((command, pair)) = decode_command(frame) {
                arm.apply(command, pair, now);
            }
        }
        arm.step(FEEDBACK_PERIOD_S);
        let since = arm.moving_since.map(|t| now - t);
        if let (Some(after), Some(since)) = (faults.error_after_s, since)
            && since >= after
        {
            arm.status.arm_status = 5;
            arm.status.err_code |= 1 << 2;
        }
        let silent = matches!((faults.silent_after_s, since), (Some(a), Some(s)) if s >= a);
        if !silent {
            for f in arm.feedback(tick) {
                if tx.send(&f.frame()).is_err() {
                    return;
                }
            }
        }
        tick += 1;
        let next = started + Duration::from_secs_f64(tick as f64 * FEEDBACK_PERIOD_S * scale);
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
}
