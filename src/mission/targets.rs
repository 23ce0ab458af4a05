//! The targets of a mission: cavity, constraints, and where the opening is known from (a pose
//! given in the spec, files, or a capture), each resolved into the robot base frame.

use std::collections::BTreeSet;
use std::path::Path;

use nalgebra::{Point3, Unit, Vector3};

use super::checks::Checker;
use super::robot::{CompiledRobot, Postures, relative_to, resolve_posture};
use super::types::{Cavity, Expected, TargetSource, TargetTask};
use crate::dsl::{ErrorKind, FrameKind, ObservationSpec, PoseSourceSpec, SourceSpec, TargetSpec};
use crate::observe::{Constraints, camera_fk};
use crate::robot::Iso;

/// What the targets of one platform are compiled against.
pub(super) struct TargetScope<'a> {
    /// Pointer of the platform's part of the spec (`""` or `/platforms/<i>`).
    pub at: &'a str,
    /// The spec file (paths are relative to it).
    pub path: &'a Path,
    /// The robot, when it compiled.
    pub robot: Option<&'a CompiledRobot>,
    /// The platform's base in its world frame.
    pub world_from_base: &'a Iso,
    /// The scene's obstacle names (a colliding target may not reuse one).
    pub obstacle_names: &'a BTreeSet<String>,
    /// The mission-wide observation constraints.
    pub defaults: &'a Constraints,
}

/// Compiles `specs`, one platform's targets (their ids unique on the platform); a target with
/// an error is left out (the error is in `check`).
pub(super) fn compile_targets(
    check: &mut Checker<'_>,
    specs: &[TargetSpec],
    scope: &TargetScope<'_>,
) -> Vec<TargetTask> {
    let TargetScope {
        path,
        robot,
        world_from_base,
        obstacle_names: names,
        defaults,
        ..
    } = *scope;
    let fx = robot.map_or(615.0, |r| r.model.intrinsics.fx);
    let mut ids = BTreeSet::new();
    let mut targets = Vec::new();
    for (i, target) in specs.iter().enumerate() {
        let at = format!("{}/targets/{i}", scope.at);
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
        let cavity = cavity(check, &format!("{at}/cavity"), &target.cavity);
        let constraints = constraints(
            check,
            &format!("{at}/observation"),
            &target.observation,
            defaults,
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
            let robot = robot?;
            resolve_posture(
                &crate::dsl::PostureRef::Named(name.to_owned()),
                &robot.postures(),
                &robot.model.chain,
                check.file,
                pointer,
                check.errors,
            )
        };
        let source = match &target.source {
            SourceSpec::Pose(pose) => pose_source(
                check,
                &format!("{at}/source/pose"),
                pose,
                robot,
                world_from_base,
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
                let q = posture(check, &p.posture, &format!("{pointer}/posture"));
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
            SourceSpec::Capture(c) => {
                let q = posture(check, &c.posture, &format!("{at}/source/capture/posture"));
                let retries: Vec<_> = c
                    .retry_postures
                    .iter()
                    .enumerate()
                    .map(|(i, name)| {
                        let pointer = format!("{at}/source/capture/retry_postures/{i}");
                        posture(check, name, &pointer).map(|q| (name.clone(), q))
                    })
                    .collect();
                let retries: Option<Vec<_>> = retries.into_iter().collect();
                let at = format!("{at}/source/capture/expected");
                // `Some(None)`: none given; `None`: given but unusable (reported).
                let expected = match &c.expected {
                    None => Some(None),
                    Some(e) => expected(check, &at, e, world_from_base).map(Some),
                };
                q.zip(retries)
                    .zip(expected)
                    .map(|((q, retries), expected)| TargetSource::Capture {
                        posture: c.posture.clone(),
                        q,
                        second_look: c.second_look,
                        retries,
                        expected,
                    })
            }
        };
        let truth = target.truth.as_ref().and_then(|t| {
            pose_source(
                check,
                &format!("{at}/truth"),
                &t.pose(),
                robot,
                world_from_base,
            )
        });
        let chart = cavity.and_then(|c| {
            let spec = target.truth.as_ref().and_then(|t| t.chart.as_ref());
            super::chart::chart(
                check,
                &format!("{at}/truth/chart"),
                &target.id,
                spec,
                c.inner_radius,
            )
        });
        if let (Some(chart), Some(gap), Some(_)) = (&chart, constraints.read_gap_m, truth)
            && !chart.optotypes.iter().any(|o| (o.gap - gap).abs() < 1e-9)
        {
            let gaps: Vec<String> = chart
                .optotypes
                .iter()
                .map(|o| format!("{} mm", o.gap * 1e3))
                .collect();
            check.error(
                ErrorKind::UnknownName,
                &format!("{at}/truth"),
                format!(
                    "`observation.read` asks for the {} mm ring, but this bottom's chart has {}",
                    gap * 1e3,
                    gaps.join(", ")
                ),
                "a chart with an optotype of the gap read, or another `read.gap`",
            );
        }
        let nominal_axis = truth.map(|(_, a)| a).or(match &source {
            Some(TargetSource::Known { axis, .. }) => Some(*axis),
            _ => None,
        });
        let chart_up = super::chart::chart_up(
            check,
            &format!("{at}/chart_up"),
            target.chart_up,
            nominal_axis.as_ref(),
            world_from_base,
        );
        if let (Some(cavity), Some(source), Some(chart), Some(chart_up)) =
            (cavity, source, chart, chart_up)
        {
            targets.push(TargetTask {
                id: target.id.clone(),
                pointer: at,
                cavity,
                source,
                constraints,
                collide: target.collide,
                truth,
                chart,
                chart_up,
            });
        }
    }

    targets
}

fn cavity(check: &mut Checker<'_>, at: &str, spec: &crate::dsl::CavitySpec) -> Option<Cavity> {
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
pub(super) fn constraints(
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
    c.visibility_model = spec.visibility_model.unwrap_or(c.visibility_model);
    c.image_margin_px = spec.image_margin_px.unwrap_or(c.image_margin_px);
    if spec.image_margin_px.is_some()
        && !(c.image_margin_px >= 0.0 && c.image_margin_px.is_finite())
    {
        check.error(
            ErrorKind::OutOfRange,
            &format!("{at}/image_margin_px"),
            format!(
                "image margin {} px is negative or not finite",
                c.image_margin_px
            ),
            "a margin ≥ 0 px",
        );
    }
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
            c.acuity_gap_m = Some(acuity.gap.si());
            c.acuity_pixels = Some(acuity.pixels);
        }
    }
    if let Some(read) = &spec.read
        && check.positive(&format!("{at}/read/gap"), read.gap.si(), "the gap")
    {
        c.read_gap_m = Some(read.gap.si());
    }
    c
}

/// A capture target's expected opening in the base frame; `None` (with the error reported)
/// when it cannot be used.
fn expected(
    check: &mut Checker<'_>,
    at: &str,
    spec: &crate::dsl::ExpectedSpec,
    world_from_base: &crate::robot::Iso,
) -> Option<Expected> {
    let opening = Vector3::from(spec.opening.map(|v| v.si()));
    let finite =
        (0..3).all(|i| check.finite(&format!("{at}/opening/{i}"), opening[i], "a coordinate"));
    let within = check.positive(&format!("{at}/within"), spec.within.si(), "the tolerance");
    let base_from = match spec.frame {
        FrameKind::Base => crate::robot::Iso::identity(),
        FrameKind::World => world_from_base.inverse(),
        FrameKind::Camera => {
            check.error(
                ErrorKind::Schema,
                &format!("{at}/frame"),
                "an expected opening in the camera frame",
                "`world` or `base`",
            );
            return None;
        }
    };
    (finite && within).then(|| Expected {
        opening: base_from.transform_point(&Point3::from(opening)).coords,
        within: spec.within.si(),
    })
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
                &crate::dsl::PostureRef::Named(name.clone()),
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
