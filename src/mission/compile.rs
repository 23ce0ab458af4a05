//! MissionSpec → Mission: resolve the platform and robot, transform targets into the base
//! frame, resolve every constraint, and check every value. All errors are collected.

use std::collections::BTreeSet;
use std::path::Path;

use nalgebra::{Point3, Unit, Vector3};
use sha2::{Digest, Sha256};

use super::checks::Checker;
use super::platform::{compile_platform, obstacles, resolve_platform_file};
use super::robot::{CompiledRobot, Layer, Postures, relative_to, resolve_posture};
use super::types::{Cavity, Mission, TargetSource, TargetTask};
use crate::observe::{Constraints, camera_fk};
use crate::robot::Chain;
use crate::spec::{
    Anchor, ErrorKind, FrameKind, Loaded, MissionSpec, ObservationSpec, PlatformRef,
    PoseSourceSpec, SourceSpec, SpecError, load_mission_spec, load_platform_spec,
};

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
    let mut ids = BTreeSet::new();
    let mut targets = Vec::new();
    for (i, target) in spec.targets.iter().enumerate() {
        let at = format!("/targets/{i}");
        if !ids.insert(target.id.clone()) {
            check.error(
                ErrorKind::Duplicate,
                &format!("{at}/id"),
                format!("target id `{}` is used twice", target.id),
                "a unique id",
            );
        } else if target.collide && names.contains(&target.id) {
            check.error(
                ErrorKind::Duplicate,
                &format!("{at}/id"),
                format!(
                    "target id `{}` is also the name of a scene obstacle",
                    target.id
                ),
                "an id unlike any obstacle name",
            );
        }
        let cavity = cavity(&mut check, &format!("{at}/cavity"), &target.cavity);
        let constraints = constraints(
            &mut check,
            &format!("{at}/observation"),
            &target.observation,
            &defaults,
            fx,
        );
        if let Some(c) = cavity
            && constraints.clearance_m >= c.inner_radius
        {
            check.error(
                ErrorKind::OutOfRange,
                &format!("{at}/observation/rim_clearance"),
                format!(
                    "rim clearance {} m leaves no aperture in a cavity of inner radius {} m",
                    constraints.clearance_m, c.inner_radius
                ),
                "a clearance smaller than the inner radius",
            );
        }
        let posture = |check: &mut Checker<'_>, name: &str, pointer: &str| {
            let robot = robot.as_ref()?;
            resolve_posture(
                &crate::spec::PostureRef::Named(name.to_owned()),
                &robot.postures(),
                &robot.model.chain,
                check.file,
                pointer,
                check.errors,
            )
        };
        let source = match &target.source {
            SourceSpec::Pose(pose) => pose_source(
                &mut check,
                &format!("{at}/source/pose"),
                pose,
                robot.as_ref(),
                &platform.world_from_base,
            )
            .map(|(opening, axis)| TargetSource::Known { opening, axis }),
            SourceSpec::Perception(p) => {
                let pointer = format!("{at}/source/perception");
                let mut files = Vec::new();
                for (field, rel) in [
                    ("image", &p.image),
                    ("body_mask", &p.body_mask),
                    ("rim_mask", &p.rim_mask),
                ] {
                    let resolved = relative_to(path, rel);
                    if !resolved.is_file() {
                        check.error(
                            ErrorKind::MissingFile,
                            &format!("{pointer}/{field}"),
                            format!("{field} not found: tried `{}`", resolved.display()),
                            "an existing PNG file",
                        );
                    }
                    files.push(resolved);
                }
                let q = posture(&mut check, &p.posture, &format!("{pointer}/posture"));
                match (q, files.as_slice()) {
                    (Some(q), [image, body_mask, rim_mask]) => Some(TargetSource::Files {
                        image: image.clone(),
                        body_mask: body_mask.clone(),
                        rim_mask: rim_mask.clone(),
                        posture: p.posture.clone(),
                        q,
                    }),
                    _ => None,
                }
            }
            SourceSpec::Capture(c) => posture(
                &mut check,
                &c.posture,
                &format!("{at}/source/capture/posture"),
            )
            .map(|q| TargetSource::Capture {
                posture: c.posture.clone(),
                q,
                second_look: c.second_look,
            }),
        };
        let truth = target.truth.as_ref().and_then(|t| {
            pose_source(
                &mut check,
                &format!("{at}/truth"),
                t,
                robot.as_ref(),
                &platform.world_from_base,
            )
        });
        if let (Some(cavity), Some(source)) = (cavity, source) {
            targets.push(TargetTask {
                id: target.id.clone(),
                pointer: at,
                cavity,
                source,
                constraints,
                collide: target.collide,
                truth,
            });
        }
    }

    settings(&mut check, spec);
    let mut wrist_joints = None;
    let mut seed_around = Vec::new();
    let mut survey = None;
    if let Some(robot) = &robot {
        survey = spec.survey.as_ref().and_then(|reference| {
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
        wrist_joints = wrist(&mut check, &spec.solver.wrist_joints, chain);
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
    }
    if let Some(config) = &spec.dispatch.zenoh_config {
        let resolved = relative_to(path, config);
        if !resolved.exists() {
            check.error(
                ErrorKind::MissingFile,
                "/dispatch/zenoh_config",
                format!(
                    "Zenoh configuration not found: tried `{}`",
                    resolved.display()
                ),
                "an existing JSON5 file",
            );
        }
    }

    let (Some(robot), true) = (robot, errors.is_empty()) else {
        return Err(errors);
    };
    let (Some(start), Some(wrist_joints)) = (robot.start.clone(), wrist_joints) else {
        return Err(errors);
    };
    let mut dispatch = spec.dispatch.clone();
    dispatch.zenoh_config = dispatch.zenoh_config.map(|c| relative_to(path, &c));
    Ok(Mission {
        name: spec.name.clone(),
        description: spec.description.clone(),
        spec_path: path.to_owned(),
        spec_sha256: hex_sha256(file.text.as_bytes()),
        source: file.clone(),
        start,
        survey,
        robot: robot.model,
        platform,
        targets,
        defaults,
        solver: spec.solver.clone(),
        wrist_joints,
        seed_around,
        planner: spec.planner.clone(),
        execution: spec.execution.clone(),
        dispatch,
        perception: spec.perception.clone(),
        bench: spec.bench.clone(),
    })
}

/// SHA-256 of bytes, as lowercase hex.
pub fn hex_sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn cavity(check: &mut Checker<'_>, at: &str, spec: &crate::spec::CavitySpec) -> Option<Cavity> {
    let inner = spec.inner_diameter.si();
    let outer = spec.outer_diameter.si();
    let length = spec.length.si();
    let ok = [
        check.positive(&format!("{at}/inner_diameter"), inner, "the inner diameter"),
        check.positive(&format!("{at}/outer_diameter"), outer, "the outer diameter"),
        check.positive(&format!("{at}/length"), length, "the cavity length"),
    ]
    .iter()
    .all(|&ok| ok);
    if ok && inner >= outer {
        check.error_with_help(
            ErrorKind::DiameterOrder,
            &format!("{at}/inner_diameter"),
            format!("inner diameter {inner} m is not smaller than the outer diameter {outer} m"),
            "an inner diameter smaller than the outer one",
            "the wall thickness is (outer − inner) / 2; check that the two are not swapped",
        );
        return None;
    }
    ok.then_some(Cavity {
        inner_radius: inner / 2.0,
        outer_radius: outer / 2.0,
        length,
    })
}

/// Resolves observation constraints: `spec` over `fallback`, then checks them. `fx` turns the
/// acuity requirement into a depth bound: a gap `g` spans `fx g / Z` pixels at depth `Z`.
fn constraints(
    check: &mut Checker<'_>,
    at: &str,
    spec: &ObservationSpec,
    fallback: &Constraints,
    fx: f64,
) -> Constraints {
    let mut c = fallback.clone();
    let standoff = spec.standoff.clone().unwrap_or_default();
    let gaze = spec.gaze.clone().unwrap_or_default();
    c.axis_max_rad = spec.axis_max.map_or(c.axis_max_rad, |v| v.si());
    c.lateral_max_m = spec.lateral_max.map_or(c.lateral_max_m, |v| v.si());
    c.standoff_min_m = standoff.min.map_or(c.standoff_min_m, |v| v.si());
    c.standoff_desired_m = standoff.desired.map_or(c.standoff_desired_m, |v| v.si());
    c.standoff_max_m = standoff.max.map_or(c.standoff_max_m, |v| v.si());
    c.clearance_m = spec.rim_clearance.map_or(c.clearance_m, |v| v.si());
    c.visibility_min = spec.visibility_min.unwrap_or(c.visibility_min);
    c.gaze_alpha = gaze.alpha.unwrap_or(c.gaze_alpha);
    c.gaze_offset_m = gaze.offset.map_or(c.gaze_offset_m, |v| v.si());
    c.visibility_samples = spec.visibility_samples.unwrap_or(c.visibility_samples);
    if let Some(v) = spec.clearance_min {
        c.scene_clearance_min_m = Some(v.si());
    }
    // Only what this section sets is checked here: inherited values were checked where set.
    let half_pi = std::f64::consts::FRAC_PI_2;
    if spec.axis_max.is_some() && !(c.axis_max_rad > 0.0 && c.axis_max_rad < half_pi) {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{at}/axis_max"),
            format!(
                "θ_max = {:.4} rad ({:.1}°) is outside (0, π/2)",
                c.axis_max_rad,
                c.axis_max_rad.to_degrees()
            ),
            "an angle in (0, π/2), e.g. `0.15 rad`",
        );
    }
    if spec.lateral_max.is_some() {
        check.positive(&format!("{at}/lateral_max"), c.lateral_max_m, "e_lat,max");
    }
    let standoff_set = spec.standoff.is_some();
    if standoff_set {
        check.positive(
            &format!("{at}/standoff/min"),
            c.standoff_min_m,
            "the minimum standoff",
        );
    }
    if standoff_set && c.standoff_min_m > c.standoff_desired_m {
        check.error(
            ErrorKind::StandoffOrder,
            &format!("{at}/standoff/min"),
            format!(
                "standoff min {} m is larger than desired {} m",
                c.standoff_min_m, c.standoff_desired_m
            ),
            "min ≤ desired ≤ max",
        );
    }
    if standoff_set && c.standoff_desired_m > c.standoff_max_m {
        check.error(
            ErrorKind::StandoffOrder,
            &format!("{at}/standoff/max"),
            format!(
                "standoff desired {} m is larger than max {} m",
                c.standoff_desired_m, c.standoff_max_m
            ),
            "min ≤ desired ≤ max",
        );
    }
    if spec.rim_clearance.is_some() {
        check.non_negative(&format!("{at}/rim_clearance"), c.clearance_m, "r_clear");
    }
    if spec.visibility_min.is_some() && !(0.0..=1.0).contains(&c.visibility_min) {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{at}/visibility_min"),
            format!("V_min = {} is outside [0, 1]", c.visibility_min),
            "a fraction in [0, 1]",
        );
    }
    if spec.visibility_samples.is_some() {
        check.positive(
            &format!("{at}/visibility_samples"),
            f64::from(c.visibility_samples),
            "the number of visibility samples",
        );
    }
    if gaze.alpha.is_some() {
        check.finite(&format!("{at}/gaze/alpha"), c.gaze_alpha, "α");
    }
    if let Some(v) = spec.clearance_min {
        check.non_negative(
            &format!("{at}/clearance_min"),
            v.si(),
            "the minimum clearance",
        );
    }
    if let Some(acuity) = &spec.acuity {
        let gap_ok = check.positive(&format!("{at}/acuity/gap"), acuity.gap.si(), "the gap");
        let px_ok = check.positive(&format!("{at}/acuity/pixels"), acuity.pixels, "pixels");
        if gap_ok && px_ok {
            c.bottom_depth_max_m = Some(fx * acuity.gap.si() / acuity.pixels);
        }
    }
    c
}

fn pose_source(
    check: &mut Checker<'_>,
    at: &str,
    pose: &PoseSourceSpec,
    robot: Option<&CompiledRobot>,
    world_from_base: &crate::robot::Iso,
) -> Option<(Vector3<f64>, Unit<Vector3<f64>>)> {
    let raw = Vector3::from(pose.axis);
    let norm = raw.norm();
    if !norm.is_finite() || norm < 1e-9 {
        check.error_with_help(
            ErrorKind::ZeroAxis,
            &format!("{at}/axis"),
            "the cavity axis has zero length",
            "a non-zero direction from the opening into the cavity",
            "give the direction the cavity extends into, e.g. [1, 0, 0]",
        );
        return None;
    }
    let axis = Unit::new_normalize(raw);
    let opening = Vector3::from(pose.opening.map(|v| v.si()));
    let frame_from = match (pose.frame, &pose.posture) {
        (FrameKind::Camera, None) => {
            check.error(
                ErrorKind::Schema,
                &format!("{at}/frame"),
                "`frame: camera` needs the posture at which the camera frame is taken",
                "a `posture` next to `frame: camera`",
            );
            return None;
        }
        (FrameKind::Camera, Some(name)) => {
            let robot = robot?;
            let postures: Postures<'_> = robot.postures();
            let q = resolve_posture(
                &crate::spec::PostureRef::Named(name.clone()),
                &postures,
                &robot.model.chain,
                check.file,
                &format!("{at}/posture"),
                check.errors,
            )?;
            camera_fk(&robot.model.chain, &q, &robot.model.tip_from_camera)
        }
        (_, Some(_)) => {
            check.error(
                ErrorKind::Schema,
                &format!("{at}/posture"),
                "`posture` only applies to `frame: camera`",
                "no posture for this frame",
            );
            return None;
        }
        (FrameKind::Base, None) => crate::robot::Iso::identity(),
        (FrameKind::World, None) => world_from_base.inverse(),
    };
    Some((
        frame_from.transform_point(&Point3::from(opening)).coords,
        Unit::new_normalize(frame_from.rotation * axis.into_inner()),
    ))
}

/// Checks solver, planner, execution and dispatch settings.
fn settings(check: &mut Checker<'_>, spec: &MissionSpec) {
    let s = &spec.solver;
    check.positive("/solver/seeds", f64::from(s.seeds), "the number of seeds");
    check.non_negative("/solver/seed_radius", s.seed_radius.si(), "the seed radius");
    check.positive(
        "/solver/max_updates",
        f64::from(s.max_updates),
        "max_updates",
    );
    let step_ok = check.positive(
        "/solver/step_initial",
        s.step_initial.si(),
        "the initial step",
    );
    if check.positive("/solver/step_min", s.step_min.si(), "the minimum step")
        && step_ok
        && s.step_min.si() > s.step_initial.si()
    {
        check.error(
            ErrorKind::OutOfRange,
            "/solver/step_min",
            "the minimum step is larger than the initial step",
            "step_min ≤ step_initial",
        );
    }
    check.positive(
        "/solver/candidates",
        f64::from(s.candidates),
        "the number of candidates",
    );
    check.non_negative("/solver/distinct_min", s.distinct_min, "distinct_min");
    let h = &s.weights.hard;
    for (name, v) in [
        ("axis", h.axis),
        ("lateral", h.lateral),
        ("standoff", h.standoff),
        ("bounds", h.bounds),
        ("clearance", h.clearance),
        ("acuity", h.acuity),
    ] {
        check.non_negative(&format!("/solver/weights/hard/{name}"), v, "a weight");
    }
    let q = &s.weights.quality;
    for (name, v) in [
        ("motion", q.motion),
        ("wrist", q.wrist),
        ("limit", q.limit),
        ("limit_margin", q.limit_margin),
        ("axis", q.axis),
        ("lateral", q.lateral),
        ("standoff", q.standoff),
        ("gaze", q.gaze),
    ] {
        check.non_negative(&format!("/solver/weights/quality/{name}"), v, "a weight");
    }
    check.positive(
        "/solver/refine/trust_region",
        s.refine.trust_region.si(),
        "the trust region",
    );

    let p = &spec.planner;
    check.non_negative("/planner/padding", p.padding.si(), "the padding");
    check.positive("/planner/resolution", p.resolution.si(), "the resolution");
    check.positive("/planner/step", p.step.si(), "the RRT step");
    check.positive(
        "/planner/max_iterations",
        f64::from(p.max_iterations),
        "max_iterations",
    );
    check.positive("/planner/time_budget_s", p.time_budget_s, "the time budget");
    check.positive(
        "/planner/sample_period_s",
        p.sample_period_s,
        "the sample period",
    );

    let e = &spec.execution;
    for (name, values) in [("noise_std", &e.noise_std), ("bias", &e.bias)] {
        let at = format!("/execution/{name}");
        for (i, v) in values.iter().enumerate() {
            check.finite(&format!("{at}/{i}"), v.si(), name);
        }
    }
    for (i, v) in e.noise_std.iter().enumerate() {
        check.non_negative(&format!("/execution/noise_std/{i}"), v.si(), "σ");
    }
    check.non_negative(
        "/execution/realtime_factor",
        e.realtime_factor,
        "the realtime factor",
    );

    for (field, what) in spec.perception.problems() {
        check.error(
            ErrorKind::OutOfRange,
            &format!("/perception/{field}"),
            format!("perception setting {field}: {what}"),
            what,
        );
    }

    if let Some(b) = &spec.bench {
        check.positive(
            "/bench/configurations",
            f64::from(b.configurations),
            "the number of configurations",
        );
        let lo = check.positive("/bench/depth_min", b.depth_min.si(), "the smallest depth");
        if lo && b.depth_max.si() < b.depth_min.si() {
            check.error(
                ErrorKind::OutOfRange,
                "/bench/depth_max",
                "depth_max is below depth_min",
                "depth_min ≤ depth_max",
            );
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&b.tilt_max.si()) {
            check.error(
                ErrorKind::OutOfRange,
                "/bench/tilt_max",
                "tilt_max is outside [0, π/2)",
                "an angle below 90°",
            );
        }
        if !(b.image_fraction > 0.0 && b.image_fraction <= 1.0) {
            check.error(
                ErrorKind::OutOfRange,
                "/bench/image_fraction",
                "image_fraction is outside (0, 1]",
                "a fraction in (0, 1]",
            );
        }
        let c = &b.cavity;
        if check.positive(
            "/bench/cavity/inner_diameter",
            c.inner_diameter.si(),
            "the inner diameter",
        ) && check.positive(
            "/bench/cavity/outer_diameter",
            c.outer_diameter.si(),
            "the outer diameter",
        ) && c.inner_diameter.si() >= c.outer_diameter.si()
        {
            check.error(
                ErrorKind::DiameterOrder,
                "/bench/cavity/inner_diameter",
                "the inner diameter is not smaller than the outer one",
                "inner < outer",
            );
        }
        check.positive("/bench/cavity/length", c.length.si(), "the cavity length");
        check.positive(
            "/bench/view_samples",
            f64::from(b.view_samples),
            "view_samples",
        );
        check.positive(
            "/bench/ik_time_budget_s",
            b.ik_time_budget_s,
            "the IK time budget",
        );
        check.positive("/bench/ik_tolerance", b.ik_tolerance, "the IK tolerance");
    }

    let d = &spec.dispatch;
    check.positive(
        "/dispatch/connect_timeout_s",
        d.connect_timeout_s,
        "the connect timeout",
    );
    check.positive(
        "/dispatch/query_timeout_s",
        d.query_timeout_s,
        "the query timeout",
    );
    if d.key_prefix.trim_matches('/').is_empty() || d.key_prefix.contains(['*', '$', '#', '?']) {
        check.error(
            ErrorKind::OutOfRange,
            "/dispatch/key_prefix",
            format!("`{}` is not a usable key prefix", d.key_prefix),
            "a key expression prefix such as `cylrun` or `lab/cylrun`",
        );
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
