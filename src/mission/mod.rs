//! Compilation: MissionSpec → Mission. Resolves the platform (by name, path or inline) and the
//! robot (platform values with the mission's overrides), loads the URDF, transforms targets
//! into the base frame, resolves constraints, and checks every value against the semantic
//! rules, collecting every error with its place in the YAML.

mod chart;
mod checks;
mod compile;
mod legs;
mod platform;
mod robot;
mod settings;
mod targets;
mod types;

pub use compile::{hex_sha256, load_mission, load_missions};
pub use platform::{load_platform, resolve_platform_file};
pub use robot::CompiledRobot;
pub use settings::StageSettings;
pub use types::{Cavity, Expected, Mission, MissionSet, TargetSource, TargetTask};
