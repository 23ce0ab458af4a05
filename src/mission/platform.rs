//! The platform: resolved from a name, a path or inline, compiled with the robot it carries.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use super::checks::Checker;
use super::robot::{CompiledRobot, Layer, compile_robot, relative_to};
use crate::dsl::{
    AgentLimitsSpec, DriverSpec, ErrorKind, GeometrySpec, Loaded, ObstacleSpec, PlatformSpec,
    RobotSpec, SourceFile, SpecError, load_platform_spec,
};
use crate::platform::{AgentLimits, DriverChoice, Geometry, MotionLimits, Obstacle, Platform};
use crate::robot::Iso;

/// Default joint acceleration limit when a platform gives none, rad/s².
const DEFAULT_ACCELERATION: f64 = 2.0;

/// Default fraction of the limits planned trajectories use.
const DEFAULT_SCALING: f64 = 0.5;

/// Finds the platform file for a name: `robots/platforms/<name>.yaml` in the spec's folder or
/// any folder above it, then in the working directory. A value with a `/` or ending in `.yaml`
/// is a path relative to the spec.
///
/// # Errors
/// Every path tried, when none exists.
pub fn resolve_platform_file(spec: &Path, name: &str) -> Result<PathBuf, Vec<PathBuf>> {
    if name.contains('/') || name.ends_with(".yaml") || name.ends_with(".yml") {
        let path = relative_to(spec, Path::new(name));
        return if path.exists() {
            Ok(path)
        } else {
            Err(vec![path])
        };
    }
    let file = format!("{name}.yaml");
    let mut tried = Vec::new();
    let mut dir = spec.parent().map(Path::to_path_buf);
    while let Some(d) = dir {
        let candidate = d.join("robots").join("platforms").join(&file);
        if candidate.exists() {
            return Ok(candidate);
        }
        tried.push(candidate);
        dir = d
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(Path::to_path_buf);
    }
    let candidate = Path::new("robots").join("platforms").join(&file);
    if candidate.exists() {
        return Ok(candidate);
    }
    tried.push(candidate);
    Err(tried)
}

/// Loads and compiles a platform file on its own (as `cylrun agent` does).
///
/// # Errors
/// Every error found.
pub fn load_platform(path: &Path) -> Result<(Platform, CompiledRobot), Vec<SpecError>> {
    let loaded: Loaded<PlatformSpec> = load_platform_spec(path)?;
    let mut errors = Vec::new();
    let empty = RobotSpec::default();
    let none = Layer {
        spec: &empty,
        file: &loaded.file,
        pointer: "/robot".to_owned(),
    };
    let (platform, robot) = compile_platform(&loaded.spec, &loaded.file, "", &none, &mut errors);
    match robot {
        Some(robot) if errors.is_empty() => Ok((platform, robot)),
        _ => Err(errors),
    }
}

/// Compiles a platform spec found at `pointer` in `file`, with the mission's robot overrides.
/// The robot is `None` when its chain cannot be loaded (the error is recorded); the platform is
/// still compiled so that later checks can run.
pub fn compile_platform(
    spec: &PlatformSpec,
    file: &SourceFile,
    pointer: &str,
    mission_robot: &Layer<'_>,
    errors: &mut Vec<SpecError>,
) -> (Platform, Option<CompiledRobot>) {
    let layer = Layer {
        spec: &spec.robot,
        file,
        pointer: format!("{pointer}/robot"),
    };
    let robot = compile_robot(&layer, mission_robot, errors);
    let mut check = Checker { file, errors };
    let key_safe = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    if spec.name.is_empty() || !spec.name.chars().all(key_safe) {
        check.error_with_help(
            ErrorKind::OutOfRange,
            &format!("{pointer}/name"),
            format!("`{}` is not a usable platform name", spec.name),
            "letters, digits, `_` or `-`",
            "the name is part of every Zenoh key of the platform (cylrun/<platform>/execute)",
        );
    }
    let world_from_base = check.pose(&format!("{pointer}/world_from_base"), &spec.world_from_base);
    let mut names = BTreeSet::new();
    let scene = obstacles(
        &mut check,
        &format!("{pointer}/scene"),
        &spec.scene,
        &world_from_base,
        &mut names,
    );
    let dof = robot.as_ref().map_or(0, |r| r.model.chain.dof());
    let limits_pointer = format!("{pointer}/limits");
    let per_joint =
        |check: &mut Checker<'_>, name: &str, given: &Option<Vec<f64>>, default: Vec<f64>| {
            let at = format!("{limits_pointer}/{name}");
            match given {
                None => default,
                Some(values) if values.len() != dof && dof > 0 => {
                    check.error(
                        ErrorKind::JointCount,
                        &at,
                        format!("{} values given; the chain has {dof} joints", values.len()),
                        format!("{dof} values"),
                    );
                    default
                }
                Some(values) => {
                    for (i, v) in values.iter().enumerate() {
                        check.positive(&format!("{at}/{i}"), *v, name);
                    }
                    values.clone()
                }
            }
        };
    let urdf_velocity: Vec<f64> = robot
        .as_ref()
        .map(|r| r.model.chain.joints.iter().map(|j| j.velocity).collect())
        .unwrap_or_default();
    let velocity_rad_s = per_joint(
        &mut check,
        "velocity_rad_s",
        &spec.limits.velocity_rad_s,
        urdf_velocity,
    );
    let acceleration_rad_s2 = per_joint(
        &mut check,
        "acceleration_rad_s2",
        &spec.limits.acceleration_rad_s2,
        vec![DEFAULT_ACCELERATION; dof],
    );
    let scaling = spec.limits.scaling.unwrap_or(DEFAULT_SCALING);
    if !(scaling > 0.0 && scaling <= 1.0) {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{limits_pointer}/scaling"),
            format!("scaling {scaling} is outside (0, 1]"),
            "a fraction in (0, 1]",
        );
    }
    let agent = agent_limits(&mut check, &format!("{pointer}/agent"), &spec.agent);
    let driver = match &spec.driver {
        None | Some(DriverSpec::Simulated) => DriverChoice::Simulated,
        Some(DriverSpec::Piper { can }) => {
            if can.trim().is_empty() {
                check.error(
                    ErrorKind::OutOfRange,
                    &format!("{pointer}/driver/can"),
                    "the Piper's bus has no name",
                    "a SocketCAN interface (`can0`) or `emulator`",
                );
            }
            DriverChoice::Piper { can: can.clone() }
        }
    };
    (
        Platform {
            name: spec.name.clone(),
            description: spec.description.clone(),
            world_from_base,
            scene,
            limits: MotionLimits {
                velocity_rad_s,
                acceleration_rad_s2,
                scaling,
            },
            agent,
            driver,
        },
        robot,
    )
}

/// Compiles the `agent` section: each bound given must be positive (the skew may be zero).
fn agent_limits(check: &mut Checker<'_>, pointer: &str, spec: &AgentLimitsSpec) -> AgentLimits {
    let defaults = AgentLimits::default();
    let mut seconds = |name: &str, given: Option<f64>, default: f64, zero_ok: bool| {
        let Some(value) = given else { return default };
        let at = format!("{pointer}/{name}");
        let fine = if zero_ok {
            check.non_negative(&at, value, name)
        } else {
            check.positive(&at, value, name)
        };
        if fine { value } else { default }
    };
    let max_plan_age_s = seconds(
        "max_plan_age_s",
        spec.max_plan_age_s,
        defaults.max_plan_age_s,
        false,
    );
    let max_clock_skew_s = seconds(
        "max_clock_skew_s",
        spec.max_clock_skew_s,
        defaults.max_clock_skew_s,
        true,
    );
    let max_plan_duration_s = seconds(
        "max_plan_duration_s",
        spec.max_plan_duration_s,
        defaults.max_plan_duration_s,
        false,
    );
    let mut count = |name: &str, given: Option<usize>, default: usize| match given {
        Some(0) => {
            check.error(
                ErrorKind::OutOfRange,
                &format!("{pointer}/{name}"),
                format!("{name} 0 refuses every plan"),
                "a count of at least 1",
            );
            default
        }
        Some(value) => value,
        None => default,
    };
    let max_waypoints = count("max_waypoints", spec.max_waypoints, defaults.max_waypoints);
    let max_payload_bytes = count(
        "max_payload_bytes",
        spec.max_payload_bytes,
        defaults.max_payload_bytes,
    );
    AgentLimits {
        max_plan_age_s,
        max_clock_skew_s,
        max_plan_duration_s,
        max_waypoints,
        max_payload_bytes,
    }
}

/// Compiles scene obstacles given in the world frame into the base frame; names must be unique
/// across everything added to `names`.
pub fn obstacles(
    check: &mut Checker<'_>,
    pointer: &str,
    specs: &[ObstacleSpec],
    world_from_base: &Iso,
    names: &mut BTreeSet<String>,
) -> Vec<Obstacle> {
    let base_from_world = world_from_base.inverse();
    specs
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let at = format!("{pointer}/{i}");
            if !names.insert(o.name.clone()) {
                check.error(
                    ErrorKind::Duplicate,
                    &format!("{at}/name"),
                    format!("the name `{}` is used twice in the scene", o.name),
                    "a unique name",
                );
            }
            let world_from_shape = check.pose(&format!("{at}/pose"), &o.pose);
            Obstacle {
                name: o.name.clone(),
                base_from_shape: base_from_world * world_from_shape,
                geometry: geometry(check, &format!("{at}/geometry"), &o.geometry),
            }
        })
        .collect()
}

fn geometry(check: &mut Checker<'_>, pointer: &str, spec: &GeometrySpec) -> Geometry {
    let mut positive = |field: &str, v: f64| {
        check.positive(&format!("{pointer}/{field}"), v, field);
        v
    };
    match spec {
        GeometrySpec::Box { size } => {
            let s = size.map(|v| v.si());
            for (i, v) in s.iter().enumerate() {
                positive(&format!("box/size/{i}"), *v);
            }
            Geometry::Box { size_m: s }
        }
        GeometrySpec::Cylinder { radius, length } => Geometry::Cylinder {
            radius_m: positive("cylinder/radius", radius.si()),
            length_m: positive("cylinder/length", length.si()),
        },
        GeometrySpec::Capsule { radius, length } => Geometry::Capsule {
            radius_m: positive("capsule/radius", radius.si()),
            length_m: positive("capsule/length", length.si()),
        },
        GeometrySpec::Sphere { radius } => Geometry::Sphere {
            radius_m: positive("sphere/radius", radius.si()),
        },
    }
}
