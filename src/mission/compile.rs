//! MissionSpec → Mission: resolve the platform and robot, transform targets into the base
//! frame, resolve every constraint, and check every value. All errors are collected.

use std::collections::BTreeSet;
use std::path::Path;

use sha2::{Digest, Sha256};

use super::checks::Checker;
use super::platform::{compile_platform, obstacles, resolve_platform_file};
use super::robot::{CompiledRobot, Layer, resolve_posture};
use super::settings::{check_zenoh_config, compile_settings};
use super::targets::{compile_targets, constraints};
use super::types::Mission;
use crate::dsl::{
    Anchor, ErrorKind, Loaded, MissionSpec, PlatformRef, SourceFile, SpecError, load_mission_spec,
    load_platform_spec,
};
use crate::observe::Constraints;
use crate::robot::Chain;

/// Loads, compiles and checks a mission.
///
/// # Errors
/// Every error found in the mission, its platform file and its URDF, each at its node.
pub fn load_mission(path: &Path) -> Result<Mission, Vec<SpecError>> {
    let loaded: Loaded<MissionSpec> = load_mission_spec(path)?;
    let spec = &loaded.spec;
    let file = &loaded.file;
    let mut errors = Vec::new();

    let platform_loaded;
    let (platform_spec, platform_file, platform_pointer) = match &spec.platform {
        PlatformRef::Inline(inline) => (inline.as_ref(), file, "/platform"),
        PlatformRef::File(name) => {
            let resolved = resolve_platform_file(path, name).map_err(|tried| {
                let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
                vec![
                    SpecError::at(
                        ErrorKind::UnknownName,
                        file,
                        "/platform",
                        Anchor::Value,
                        format!("unknown platform `{name}`"),
                        "a platform name or a platform file",
                    )
                    .with_help(format!("tried: {}", list.join(", "))),
                ]
            })?;
            platform_loaded = load_platform_spec(&resolved)?;
            (&platform_loaded.spec, &platform_loaded.file, "")
        }
    };
    let mission_robot = Layer {
        spec: &spec.robot,
        file,
        pointer: "/robot".to_owned(),
    };
    let compiled = compile_platform(
        platform_spec,
        platform_file,
        platform_pointer,
        &mission_robot,
        &mut errors,
    );
    let (mut platform, robot) = compiled;
    let mut check = Checker {
        file,
        errors: &mut errors,
    };

    let mut names: BTreeSet<String> = platform.scene.iter().map(|o| o.name.clone()).collect();
    let fixture = obstacles(
        &mut check,
        "/scene",
        &spec.scene,
        &platform.world_from_base,
        &mut names,
    );
    platform.scene.extend(fixture);

    if spec.targets.is_empty() && spec.bench.is_none() {
        check.error(
            ErrorKind::OutOfRange,
            "/targets",
            "the mission has no targets",
            "at least one target",
        );
    }
    let fx = robot.as_ref().map_or(615.0, |r| r.model.intrinsics.fx);
    let defaults = constraints(
        &mut check,
        "/observation",
        &spec.observation,
        &Constraints::default(),
        fx,
    );
    let targets = compile_targets(
        &mut check,
        spec,
        path,
        robot.as_ref(),
        &platform.world_from_base,
        &names,
        &defaults,
    );
    let settings = compile_settings(&mut check, spec, path);
    let parts = robot.as_ref().map(|r| robot_parts(&mut check, spec, r));
    check_zenoh_config(&mut check, &settings.dispatch);

    let (Some(robot), Some(parts), true) = (robot, parts, errors.is_empty()) else {
        return Err(not_empty(errors, file));
    };
    let (Some(start), Some(wrist_joints)) = (robot.start.clone(), parts.wrist_joints) else {
        return Err(not_empty(errors, file));
    };
    let dof = robot.model.chain.dof();
    Ok(Mission {
        name: spec.name.clone(),
        description: spec.description.clone(),
        spec_path: path.to_owned(),
        spec_sha256: hex_sha256(file.text.as_bytes()),
        source: file.clone(),
        start,
        survey: parts.survey,
        robot: robot.model,
        platform,
        targets,
        defaults,
        search: settings.search,
        refine: settings.refine,
        weights: settings.weights,
        wrist_joints,
        seed_around: parts.seed_around,
        planner: settings.planner,
        execution: settings.execution.per_joint(dof),
        dispatch: settings.dispatch,
        perception: settings.perception,
        bench: settings.bench,
    })
}

/// What the mission adds to its robot: the survey posture, the E_wrist joints, the extra seed
/// centres (each `None`/left out where it has an error in `check`).
struct RobotParts {
    survey: Option<Vec<f64>>,
    wrist_joints: Option<Vec<usize>>,
    seed_around: Vec<Vec<f64>>,
}

fn robot_parts(check: &mut Checker<'_>, spec: &MissionSpec, robot: &CompiledRobot) -> RobotParts {
    let file = check.file;
    let mut seed_around = Vec::new();
    let survey = spec.survey.as_ref().and_then(|reference| {
        resolve_posture(
            reference,
            &robot.postures(),
            &robot.model.chain,
            file,
            "/survey",
            check.errors,
        )
    });
    let chain = &robot.model.chain;
    let wrist_joints = wrist(check, &spec.solver.wrist_joints, chain);
    for (i, reference) in spec.solver.seed_around.iter().enumerate() {
        if let Some(q) = resolve_posture(
            reference,
            &robot.postures(),
            chain,
            file,
            &format!("/solver/seed_around/{i}"),
            check.errors,
        ) {
            seed_around.push(q);
        }
    }
    let dof = chain.dof();
    for (name, values) in [
        ("noise_std", &spec.execution.noise_std),
        ("bias", &spec.execution.bias),
    ] {
        if values.len() != 1 && values.len() != dof {
            check.error(
                ErrorKind::JointCount,
                &format!("/execution/{name}"),
                format!(
                    "{} values given; give one for all joints or {dof}",
                    values.len()
                ),
                format!("1 or {dof} values"),
            );
        }
    }
    RobotParts {
        survey,
        wrist_joints,
        seed_around,
    }
}

/// The errors of a failed compilation, never none: an empty list would read as success.
fn not_empty(mut errors: Vec<SpecError>, file: &SourceFile) -> Vec<SpecError> {
    if errors.is_empty() {
        errors.push(SpecError::at(
            ErrorKind::Type,
            file,
            "",
            Anchor::Value,
            "the mission did not compile, and no check said why",
            "a mission cylrun can compile",
        ));
    }
    errors
}

/// SHA-256 of bytes, as lowercase hex.
pub fn hex_sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The wrist joint indices of E_wrist (default: the last three joints).
fn wrist(check: &mut Checker<'_>, names: &[String], chain: &Chain) -> Option<Vec<usize>> {
    let mut wrist = Vec::new();
    let mut ok = true;
    for (i, name) in names.iter().enumerate() {
        match chain.joint_index(name) {
            Some(j) => wrist.push(j),
            None => {
                ok = false;
                check.error_with_help(
                    ErrorKind::UnknownName,
                    &format!("/solver/wrist_joints/{i}"),
                    format!("unknown joint `{name}`"),
                    "a joint of the chain",
                    format!("joints: {}", chain.joint_names().join(", ")),
                );
            }
        }
    }
    if names.is_empty() {
        wrist = (chain.dof().saturating_sub(3)..chain.dof()).collect();
    }
    ok.then_some(wrist)
}
