//! The Piper's CAN protocol V2, as the vendor's SDK implements it (`piper_sdk` 0.6.2, MIT:
//! `protocol/protocol_v2/piper_protocol_v2.py` and `piper_msgs/msg_v2/can_id.py`): the IDs
//! cylrun uses, and every frame it sends or reads, encoded and decoded here and nowhere else.
//! Frames have standard 11-bit IDs and 8 data bytes; integers are big-endian; joint angles are
//! signed 0.001° units.

/// The CAN IDs cylrun uses.
pub mod id {
    /// Motion control 1: emergency stop (1) / resume (2), trajectory and drag-teach control.
    pub const MOTION_CTRL_1: u16 = 0x150;
    /// Motion control 2: control mode, move mode, speed percentage, MIT mode.
    pub const MOTION_CTRL_2: u16 = 0x151;
    /// Joint targets: joints 1–2, 3–4, 5–6, two int32 each.
    pub const JOINT_CTRL: [u16; 3] = [0x155, 0x156, 0x157];
    /// Motor enable (2) / disable (1); motor 7 is all of them.
    pub const MOTOR_ENABLE: u16 = 0x471;
    /// Firmware version: query (data `01`) and the arm's answer (ASCII, `S-V…`).
    pub const FIRMWARE: u16 = 0x4AF;
    /// Arm status feedback.
    pub const ARM_STATUS: u16 = 0x2A1;
    /// Joint feedback: joints 1–2, 3–4, 5–6, two int32 each.
    pub const JOINT_FEEDBACK: [u16; 3] = [0x2A5, 0x2A6, 0x2A7];
    /// Low-speed motor feedback of motors 1–6 (voltage, temperatures, driver status bits).
    pub const MOTOR_FEEDBACK: [u16; 6] = [0x261, 0x262, 0x263, 0x264, 0x265, 0x266];
}

/// A CAN frame as the Piper sends and reads them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame {
    /// The standard (11-bit) identifier.
    pub id: u16,
    /// The 8 data bytes.
    pub data: [u8; 8],
}

/// Radians to the protocol's 0.001° units (rounded, saturating at the int32 range).
pub fn millidegrees(rad: f64) -> i32 {
    (rad.to_degrees() * 1000.0).round() as i32
}

/// The protocol's 0.001° units to radians.
pub fn radians(millidegrees: i32) -> f64 {
    (f64::from(millidegrees) / 1000.0).to_radians()
}

/// How the firmware moves to joint targets (0x151 byte 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointMode {
    /// Position-velocity control (0x00), every firmware.
    PositionVelocity,
    /// The fast MIT-backed joint mode (0xAD), firmware V1.5-2 and later.
    Mit,
}

/// What cylrun sends the arm.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Command {
    /// Emergency stop (0x150 byte 0 = 1): the arm stops and holds with brakes.
    EmergencyStop,
    /// Resume after an emergency stop (0x150 byte 0 = 2).
    Resume,
    /// CAN command mode, MOVE J, at a speed percentage, in a joint mode (0x151).
    Mode {
        /// 0–100 % of the firmware's joint speed.
        speed_percent: u8,
        /// Position-velocity or MIT.
        joint_mode: JointMode,
    },
    /// Joint targets, 0.001° (three frames, 0x155–0x157).
    JointTargets([i32; 6]),
    /// Enables (or disables) a motor, 1–6, or all of them (7) (0x471).
    Enable {
        /// The motor, 1–7.
        motor: u8,
        /// Enable (true) or disable.
        on: bool,
    },
    /// Asks for the firmware version (0x4AF).
    QueryFirmware,
}

fn frame(id: u16, head: &[u8]) -> Frame {
    let mut data = [0u8; 8];
    data[..head.len()].copy_from_slice(head);
    Frame { id, data }
}

fn pair(id: u16, a: i32, b: i32) -> Frame {
    let mut data = [0u8; 8];
    data[..4].copy_from_slice(&a.to_be_bytes());
    data[4..].copy_from_slice(&b.to_be_bytes());
    Frame { id, data }
}

fn int32(data: &[u8; 8], at: usize) -> i32 {
    i32::from_be_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]])
}

impl Command {
    /// The frames of this command, in sending order.
    pub fn frames(&self) -> Vec<Frame> {
        match self {
            Self::EmergencyStop => vec![frame(id::MOTION_CTRL_1, &[0x01])],
            Self::Resume => vec![frame(id::MOTION_CTRL_1, &[0x02])],
            Self::Mode {
                speed_percent,
                joint_mode,
            } => {
                let mit = match joint_mode {
                    JointMode::PositionVelocity => 0x00,
                    JointMode::Mit => 0xAD,
                };
                // CAN command mode (0x01), MOVE J (0x01), speed, MIT, residence 0, mount 0.
                vec![frame(
                    id::MOTION_CTRL_2,
                    &[0x01, 0x01, (*speed_percent).min(100), mit],
                )]
            }
            Self::JointTargets(t) => (0..3)
                .map(|k| pair(id::JOINT_CTRL[k], t[2 * k], t[2 * k + 1]))
                .collect(),
            Self::Enable { motor, on } => {
                vec![frame(
                    id::MOTOR_ENABLE,
                    &[*motor, if *on { 0x02 } else { 0x01 }],
                )]
            }
            Self::QueryFirmware => vec![frame(id::FIRMWARE, &[0x01])],
        }
    }
}

/// Arm status (0x2A1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ArmStatus {
    /// 0 standby, 1 CAN command, 2 teaching, 3 Ethernet, 4 Wi-Fi, 5 remote, 6 linkage teaching,
    /// 7 offline trajectory.
    pub ctrl_mode: u8,
    /// 0 normal, 1 emergency stop, 2 no solution, 3 singularity, 4 target beyond limits,
    /// 5 joint communication error, 6 brake not released, 7 collision, 8 teach overspeed,
    /// 9 joint status error, 10 other, 11–13 teaching record / execution / pause, 14–15 over
    /// temperature.
    pub arm_status: u8,
    /// 0 MOVE P, 1 MOVE J, 2 MOVE L, 3 MOVE C, 4 MOVE M, 5 MOVE CPV.
    pub mode_feed: u8,
    /// 0 off; 1–7 a drag-teach state.
    pub teach_status: u8,
    /// 0 target reached, 1 not reached.
    pub motion_status: u8,
    /// Index of the trajectory point being run.
    pub trajectory_num: u8,
    /// Bits 0–5: joint 1–6 communication error; bits 8–13: joint 1–6 beyond its angle limit.
    pub err_code: u16,
}

const CTRL_MODES: [&str; 8] = [
    "standby",
    "CAN command",
    "teaching",
    "Ethernet",
    "Wi-Fi",
    "remote",
    "linkage teaching",
    "offline trajectory",
];
const ARM_STATES: [&str; 16] = [
    "normal",
    "emergency stop",
    "no solution",
    "singularity",
    "target beyond the joint limits",
    "joint communication error",
    "joint brake not released",
    "collision",
    "overspeed while drag-teaching",
    "joint status error",
    "other error",
    "teaching: recording",
    "teaching: executing",
    "teaching: paused",
    "main controller over temperature",
    "release resistor over temperature",
];

fn name(names: &[&'static str], value: u8) -> String {
    names
        .get(usize::from(value))
        .map_or_else(|| format!("unknown (0x{value:02x})"), |n| (*n).to_owned())
}

impl ArmStatus {
    /// The control mode, by name.
    pub fn ctrl_mode_name(&self) -> String {
        name(&CTRL_MODES, self.ctrl_mode)
    }

    /// The arm status, by name.
    pub fn arm_status_name(&self) -> String {
        name(&ARM_STATES, self.arm_status)
    }

    /// The error bits, decoded (`joint 3 beyond its angle limit`, …); empty when none.
    pub fn errors(&self) -> Vec<String> {
        let mut out = Vec::new();
        for j in 0..6 {
            if self.err_code & (1 << j) != 0 {
                out.push(format!("joint {} communication error", j + 1));
            }
            if self.err_code & (1 << (j + 8)) != 0 {
                out.push(format!("joint {} beyond its angle limit", j + 1));
            }
        }
        out
    }

    /// Why the arm must not be moved now, if it must not: an abnormal status, an error bit, or
    /// drag-teaching.
    pub fn fault(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.arm_status != 0 {
            why.push(format!("arm status `{}`", self.arm_status_name()));
        }
        why.extend(self.errors());
        if self.teach_status != 0 || self.ctrl_mode == 2 {
            why.push("the arm is in teach mode".to_owned());
        }
        (!why.is_empty()).then(|| why.join("; "))
    }

    fn frame(&self) -> Frame {
        let e = self.err_code.to_be_bytes();
        frame(
            id::ARM_STATUS,
            &[
                self.ctrl_mode,
                self.arm_status,
                self.mode_feed,
                self.teach_status,
                self.motion_status,
                self.trajectory_num,
                e[0],
                e[1],
            ],
        )
    }
}

/// What the arm sends.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Feedback {
    /// Arm status (0x2A1).
    Status(ArmStatus),
    /// Two joints' angles, 0.001° (0x2A5–0x2A7: `pair` 0, 1, 2).
    Joints {
        /// 0 for joints 1–2, 1 for 3–4, 2 for 5–6.
        pair: usize,
        /// The two angles.
        millidegrees: [i32; 2],
    },
    /// A motor's driver status byte (0x261–0x266, byte 5): bit 6 enabled, bits 0–5 and 7 faults.
    Motor {
        /// 0–5 for motors 1–6.
        motor: usize,
        /// The status byte.
        status: u8,
    },
    /// A chunk of the firmware version string (0x4AF).
    Firmware([u8; 8]),
}

/// Bit 6 of a motor's driver status: the driver is enabled.
pub const MOTOR_ENABLED: u8 = 1 << 6;

impl Feedback {
    /// Decodes a frame the arm sent; `None` for frames cylrun does not read.
    pub fn decode(frame: &Frame) -> Option<Self> {
        let d = &frame.data;
        let index = |ids: &[u16]| ids.iter().position(|i| *i == frame.id);
        match frame.id {
            id::ARM_STATUS => Some(Self::Status(ArmStatus {
                ctrl_mode: d[0],
                arm_status: d[1],
                mode_feed: d[2],
                teach_status: d[3],
                motion_status: d[4],
                trajectory_num: d[5],
                err_code: u16::from_be_bytes([d[6], d[7]]),
            })),
            id::FIRMWARE => Some(Self::Firmware(*d)),
            _ => {
                if let Some(pair) = index(&id::JOINT_FEEDBACK) {
                    Some(Self::Joints {
                        pair,
                        millidegrees: [int32(d, 0), int32(d, 4)],
                    })
                } else {
                    index(&id::MOTOR_FEEDBACK).map(|motor| Self::Motor {
                        motor,
                        status: d[5],
                    })
                }
            }
        }
    }

    /// The frame of this feedback (the emulator's side).
    pub fn frame(&self) -> Frame {
        match self {
            Self::Status(s) => s.frame(),
            Self::Joints { pair, millidegrees } => pair_frame(*pair, *millidegrees),
            Self::Motor { motor, status } => {
                // 24.0 V, 30 °C driver, 28 °C motor, status, 0.2 A: plausible fixed values.
                frame(
                    id::MOTOR_FEEDBACK[*motor],
                    &[0x00, 0xF0, 0x00, 0x1E, 0x1C, *status, 0x00, 0xC8],
                )
            }
            Self::Firmware(chunk) => Frame {
                id: id::FIRMWARE,
                data: *chunk,
            },
        }
    }
}

fn pair_frame(k: usize, v: [i32; 2]) -> Frame {
    pair(id::JOINT_FEEDBACK[k], v[0], v[1])
}

/// Decodes a frame the arm reads (the emulator's side); `None` for frames it ignores.
pub fn decode_command(frame: &Frame) -> Option<(Command, Option<usize>)> {
    let d = &frame.data;
    match frame.id {
        id::MOTION_CTRL_1 => match d[0] {
            0x01 => Some((Command::EmergencyStop, None)),
            0x02 => Some((Command::Resume, None)),
            _ => None,
        },
        id::MOTION_CTRL_2 => Some((
            Command::Mode {
                speed_percent: d[2],
                joint_mode: if d[3] == 0xAD {
                    JointMode::Mit
                } else {
                    JointMode::PositionVelocity
                },
            },
            None,
        )),
        id::MOTOR_ENABLE => Some((
            Command::Enable {
                motor: d[0],
                on: d[1] == 0x02,
            },
            None,
        )),
        id::FIRMWARE => Some((Command::QueryFirmware, None)),
        _ => id::JOINT_CTRL.iter().position(|i| *i == frame.id).map(|k| {
            let mut t = [0i32; 6];
            t[2 * k] = int32(d, 0);
            t[2 * k + 1] = int32(d, 4);
            (Command::JointTargets(t), Some(k))
        }),
    }
}

#[cfg(test)]
mod tests {
    //! Every expected byte string below was printed by the vendor's SDK (`piper_sdk` 0.6.2,
    //! `C_PiperParserV2.EncodeMessage` / `DecodeMessage`); `.ci/run` repeats the comparison
    //! against the installed SDK (`tests/interop/piper_frames.py`).

    use super::*;

    fn hex(frame: &Frame) -> String {
        let data: String = frame.data.iter().map(|b| format!("{b:02x}")).collect();
        format!("{:03x}#{data}", frame.id)
    }

    fn encoded(command: &Command) -> Vec<String> {
        command.frames().iter().map(hex).collect()
    }

    #[test]
    fn commands_encode_as_the_sdk_encodes_them() {
        let mode = |speed_percent, joint_mode| Command::Mode {
            speed_percent,
            joint_mode,
        };
        let cases = [
            (
                mode(50, JointMode::PositionVelocity),
                "151#0101320000000000",
            ),
            (mode(100, JointMode::Mit), "151#010164ad00000000"),
            (
                Command::Enable { motor: 7, on: true },
                "471#0702000000000000",
            ),
            (
                Command::Enable {
                    motor: 7,
                    on: false,
                },
                "471#0701000000000000",
            ),
            (Command::EmergencyStop, "150#0100000000000000"),
            (Command::Resume, "150#0200000000000000"),
            (Command::QueryFirmware, "4af#0100000000000000"),
        ];
        for (command, bytes) in cases {
            assert_eq!(encoded(&command), [bytes], "{command:?}");
        }
        let targets = Command::JointTargets([10000, -5000, -150_000, 2618, 0, -1]);
        assert_eq!(
            encoded(&targets),
            [
                "155#00002710ffffec78",
                "156#fffdb61000000a3a",
                "157#00000000ffffffff"
            ]
        );
    }

    #[test]
    fn feedback_decodes_as_the_sdk_decodes_it() {
        let status = Frame {
            id: 0x2A1,
            data: [0x01, 0x00, 0x01, 0x00, 0x00, 0x03, 0x01, 0x02],
        };
        // The SDK: CAN_CTRL, NORMAL, MOVE_J, DISABLED, REACH_TARGET_POS_SUCCESSFULLY, 3, 258.
        let Some(Feedback::Status(s)) = Feedback::decode(&status) else {
            panic!("a status frame");
        };
        assert_eq!(
            (s.ctrl_mode, s.arm_status, s.mode_feed, s.teach_status),
            (1, 0, 1, 0)
        );
        assert_eq!((s.motion_status, s.trajectory_num, s.err_code), (0, 3, 258));
        assert_eq!(
            s.errors(),
            [
                "joint 1 beyond its angle limit",
                "joint 2 communication error"
            ]
        );
        assert_eq!(s.frame(), status);
        let joints = Frame {
            id: 0x2A5,
            data: [0x00, 0x00, 0x27, 0x10, 0xff, 0xff, 0xec, 0x78],
        };
        let decoded = Feedback::decode(&joints);
        assert_eq!(
            decoded,
            Some(Feedback::Joints {
                pair: 0,
                millidegrees: [10000, -5000]
            })
        );
        // The SDK: vol 400, foc_temp 30, motor_temp 28, foc_status 64 (enabled), bus 200.
        let motor = Frame {
            id: 0x261,
            data: [0x01, 0x90, 0x00, 0x1e, 0x1c, 0x40, 0x00, 0xc8],
        };
        assert_eq!(
            Feedback::decode(&motor),
            Some(Feedback::Motor {
                motor: 0,
                status: MOTOR_ENABLED
            })
        );
    }

    #[test]
    fn what_is_encoded_decodes_back() {
        let targets = Command::JointTargets([1, -2, 3, -4, 5, i32::MIN]);
        let mut merged = [0i32; 6];
        for f in targets.frames() {
            let Some((Command::JointTargets(t), Some(k))) = decode_command(&f) else {
                panic!("joint frame");
            };
            merged[2 * k..2 * k + 2].copy_from_slice(&t[2 * k..2 * k + 2]);
        }
        assert_eq!(Command::JointTargets(merged), targets);
        assert_eq!(millidegrees(radians(123_456)), 123_456);
        assert_eq!(millidegrees(std::f64::consts::FRAC_PI_2), 90_000);
    }
}
