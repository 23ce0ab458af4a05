//! The AgileX Piper over CAN: the protocol's frames (`frames`), the bus and its `candump -L`
//! log (`bus`), the feedback reader (`link`), the driver behind the agent (`driver`), and a
//! model of the arm's firmware to test it against (`emulator`).

mod bus;
mod driver;
mod emulator;
mod frames;
mod link;
mod socket;

pub use bus::{BusError, CanLog, CanRx, CanTx, Logged, MemoryEnd, MemoryRx, MemoryTx, memory_bus};
pub use driver::{PiperDriver, PiperError, PiperSettings};
pub use emulator::{
    EMULATED_FIRMWARE, EmulatorConfig, FEEDBACK_PERIOD_S, Faults, spawn_emulator, spawn_emulator_on,
};
pub use frames::{
    ArmStatus, Command, Feedback, Frame, JointMode, MOTOR_ENABLED, decode_command, id,
    millidegrees, radians,
};
pub use link::{ArmLink, Measured};
pub use socket::{SocketRx, SocketTx, open_socketcan};
