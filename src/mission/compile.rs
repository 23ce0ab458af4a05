//! MissionSpec → Mission: resolve the platform and robot, transform targets into the base
//! frame, resolve every constraint, and check every value. All errors are collected.

use std::collections::BTreeSet;
use std::path::Path;

use sha2::{Digest, Sha256};

use super::checks::Checker;
use super::legs::{Leg, legs};
use super::platform::{compile_platform, obstacles, resolve_platform_file};
use super::robot::{CompiledRobot, Layer, resolve_posture};
use super::settings::{StageSettings, check_zenoh_config, compile_settings};
use super::targets::{TargetScope, compile_targets, constraints};
use super::types::{Mission, MissionSet};
use crate::dsl::{
    Anchor, ErrorKind, Loaded, MissionSpec, PlatformRef, SourceFile, SpecError, load_mission_spec,
    load_platform_spec,
};
use crate::observe::Constraints;
use crate::robot::Chain;

/// Loads, compiles and checks a mission of one platform.
///
/// # Errors
/// Every error found in the mission, its platform file and its URDF, each at its node; a
/// mission that spans platforms is an error here (the main job runs those: [`load_missions`]).
pub fn load_mission(path: &Path) -> Result<Mission, Vec<SpecError>> {
    let mut set = load_missions(path)?;
    if set.spans_platforms {
        let names: Vec<&str> = set
            .missions
            .iter()
            .map(|m| m.platform.name.as_str())
            .collect();
        return Err(vec![
            SpecError::at(
                ErrorKind::Type,
                &set.missions[0].source,
                "/platforms",
                Anchor::Key,
                format!(
                    "this command takes a mission of one platform; this one spans {}",
                    names.join(", ")
                ),
                "`platform: <name>`",
            )
            .with_help("`cylrun SPEC` and `cylrun validate` run missions that span platforms"),
        ]);
    }
    Ok(set.missions.remove(0))
}

/// Loads, compiles and checks a mission: one [`Mission`] per platform it names.
///
/// # Errors
/// Every error found in the mission, its platform files and their URDFs, each at its node.
pub fn load_missions(path: &Path) -> Result<MissionSet, Vec<SpecError>> {
    let loaded: Loaded<MissionSpec> = load_mission_spec(path)?;
    let spec = &loaded.spec;
    let file = &loaded.file;
    let legs = legs(spec, file)?;
    let mut errors = Vec::new();
    let mut check = Checker {
        file,
        errors: &mut errors,
    };
    let settings = compile_settings(&mut check, spec, path);
    check_zenoh_config(&mut check, &settings.dispatch);
    check_fault_targets(&mut check, spec, &legs);
    let mut missions = Vec::new();
    for leg in &legs {
        let mission = compile_leg(path, &loaded, leg, &settings, &mut errors);
        if let Some(m) = mission {
            if let Some(twin) = missions
                .iter()
                .find(|o: &&Mission| o.platform.name == m.platform.name)
            {
                errors.push(SpecError::at(
                    ErrorKind::Duplicate,
                    file,
                    &format!("{}/platform", leg.at),
                    Anchor::Value,
                    format!("platform `{}` has two sections", twin.platform.name),
                    "one section per platform",
                ));
            }
            missions.push(m);
        }
    }
    dedupe(&mut errors);
    if !errors.is_empty() || missions.len() != legs.len() {
        return Err(not_empty(errors, file));
    }
    Ok(MissionSet {
        name: spec.name.clone(),
        description: spec.description.clone(),
        spec_path: path.to_owned(),
        spec_sha256: hex_sha256(file.text.as_bytes()),
        spans_platforms: !spec.platforms.is_empty(),
        missions,
    })
}

/// One platform's mission.
fn compile_leg(
    path: &Path,
    loaded: &Loaded<MissionSpec>,
    leg: &Leg<'_>,
    settings: &StageSettings,
    errors: &mut Vec<SpecError>,
) -> Option<Mission> {
    let spec = &loaded.spec;
    let file = &loaded.file;
    let at = &leg.at;
    let platform_loaded;
    let platform_pointer = format!("{at}/platform");
    let (platform_spec, platform_file, platform_pointer) = match leg.platform {
        PlatformRef::Inline(inline) => (inline.as_ref(), file, platform_pointer.as_str()),
        PlatformRef::File(name) => {
            let resolved = match resolve_platform_file(path, name) {
                Ok(resolved) => resolved,
                Err(tried) => {
                    let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
                    errors.push(
                        SpecError::at(
                            ErrorKind::UnknownName,
                            file,
                            &platform_pointer,
                            Anchor::Value,
                            format!("unknown platform `{name}`"),
                            "a platform name or a platform file",
                        )
                        .with_help(format!("tried: {}", list.join(", "))),
                    );
                    return None;
                }
            };
            match load_platform_spec(&resolved) {
                Ok(l) => platform_loaded = l,
                Err(mut e) => {
                    errors.append(&mut e);
                    return None;
                }
            }
            (&platform_loaded.spec, &platform_loaded.file, "")
        }
    };
    let mission_robot = Layer {
        spec: leg.robot,
        file,
        pointer: format!("{at}/robot"),
    };
    let compiled = compile_platform(
        platform_spec,
        platform_file,
        platform_pointer,
        &mission_robot,
        errors,
    );
    let (mut platform, robot) = compiled;
    let errors_before = errors.len();
    let mut check = Checker { file, errors };

    let mut names: BTreeSet<String> = platform.scene.iter().map(|o| o.name.clone()).collect();
    let fixture = obstacles(
        &mut check,
        &format!("{at}/scene"),
        leg.scene,
        &platform.world_from_base,
        &mut names,
    );
    platform.scene.extend(fixture);

    if leg.targets.is_empty() && spec.bench.is_none() {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{at}/targets"),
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
    let scope = TargetScope {
        at,
        path,
        robot: robot.as_ref(),
        world_from_base: &platform.world_from_base,
        obstacle_names: &names,
        defaults: &defaults,
    };
    let targets = compile_targets(&mut check, leg.targets, &scope);
    let parts = robot
        .as_ref()
        .map(|r| robot_parts(&mut check, spec, leg, r));

    let (Some(robot), Some(parts)) = (robot, parts) else {
        return None;
    };
    let (Some(start), Some(wrist_joints), true) = (
        robot.start.clone(),
        parts.wrist_joints,
        errors.len() == errors_before,
    ) else {
        return None;
    };
    let dof = robot.model.chain.dof();
    let settings = settings.clone();
    Some(Mission {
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
        segmenter: settings.segmenter,
        bench: settings.bench,
    })
}

/// Drops repeated errors (the same node and message): shared sections are checked once per
/// platform.
fn dedupe(errors: &mut Vec<SpecError>) {
    let mut seen = BTreeSet::new();
    errors.retain(|e| seen.insert((e.file.clone(), e.pointer.clone(), e.message.clone())));
}

/// What the mission adds to its robot: the survey posture, the E_wrist joints, the extra seed
/// centres (each `None`/left out where it has an error in `check`).
struct RobotParts {
    survey: Option<Vec<f64>>,
    wrist_joints: Option<Vec<usize>>,
    seed_around: Vec<Vec<f64>>,
}

fn robot_parts(
    check: &mut Checker<'_>,
    spec: &MissionSpec,
    leg: &Leg<'_>,
    robot: &CompiledRobot,
) -> RobotParts {
    let file = check.file;
    let mut seed_around = Vec::new();
    let survey = leg.survey.and_then(|reference| {
        resolve_posture(
            reference,
            &robot.postures(),
            &robot.model.chain,
            file,
            &format!("{}/survey", leg.at),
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

/// Every target `execution.mask_faults` names is one of the mission's.
fn check_fault_targets(check: &mut Checker<'_>, spec: &MissionSpec, legs: &[Leg<'_>]) {
    let Some(faults) = &spec.execution.mask_faults else {
        return;
    };
    let ids: Vec<&str> = legs
        .iter()
        .flat_map(|l| l.targets.iter().map(|t| t.id.as_str()))
        .collect();
    for (i, name) in faults.targets.iter().enumerate() {
        if !ids.contains(&name.as_str()) {
            check.error_with_help(
                ErrorKind::UnknownName,
                &format!("/execution/mask_faults/targets/{i}"),
                format!("unknown target `{name}`"),
                "a target id of the mission",
                format!("targets: {}", ids.join(", ")),
            );
        }
    }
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
