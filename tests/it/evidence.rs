//! The integrity of the evidence: every verification block of a report is recomputed from
//! `report.json` alone, and the truth is never re-oriented toward wherever the camera ended up.

use cylrun::observe::{Target, camera_fk};
use cylrun::report::{LookDecision, Outcome, Report, TargetBase, TargetReport};
use cylrun::robot::{Chain, Iso, load_chain};
use cylrun::verify::{Verification, verify};
use nalgebra::{Unit, Vector3};

use super::common::{assert_images_travel, at, cylrun, read_report, run_spec, scratch, stdout};

/// What the report says about its robot: the chain from its URDF, the camera mount.
struct Robot {
    chain: Chain,
    mount: Iso,
}

impl Robot {
    fn of(report: &Report) -> Self {
        let r = &report.robot;
        Self {
            chain: load_chain(&at(&r.urdf), &r.base_link, &r.tip_link).expect("urdf"),
            mount: r.tip_from_camera.to_iso(),
        }
    }
}

/// The target `t` at the pose `base`, as given (never re-oriented).
fn target(t: &TargetReport, base: &TargetBase) -> Target {
    Target {
        opening: Vector3::from(base.opening_m),
        axis: Unit::new_normalize(Vector3::from(base.axis)),
        length: t.cavity.length_m,
        inner_radius: t.cavity.inner_radius_m,
        outer_radius: t.cavity.outer_radius_m,
    }
}

/// Asserts that two verifications agree to rounding (the report's poses are rounded through
/// quaternions).
fn assert_same(a: &Verification, b: &Verification, what: &str) {
    let numbers = |v: &Verification| {
        [
            v.axis_error_rad,
            v.lateral_error_m,
            v.axial_distance_m,
            v.gaze_error_rad,
            v.visibility,
            v.visibility_closed_form,
            v.visibility_in_image,
            v.position_error_m,
            v.angular_error_rad,
        ]
    };
    let close = numbers(a)
        .iter()
        .zip(numbers(b))
        .all(|(x, y)| (x - y).abs() < 1e-9);
    assert!(
        close && a.in_region == b.in_region && a.success == b.success,
        "{what}:\n{a:?}\n{b:?}"
    );
}

/// The verification at `q` against `base`, from the report alone.
fn recompute(
    report: &Report,
    robot: &Robot,
    t: &TargetReport,
    base: &TargetBase,
    q: &[f64],
) -> Verification {
    let against = target(t, base);
    let v = verify(
        &robot.chain,
        &robot.mount,
        &report.robot.camera,
        &against,
        &t.thresholds,
        q,
        &report.world_from_base.to_iso().inverse(),
    )
    .expect("the report's joint vectors have one value per joint");
    // The paper's eq:observation_geometry by hand, not through the library.
    let camera = camera_fk(&robot.chain, q, &robot.mount);
    let (p, z) = (camera.translation.vector, camera.rotation * Vector3::z());
    let a = against.axis.into_inner();
    let offset = p - against.opening;
    let axial = -offset.dot(&a);
    assert!((z.dot(&a).clamp(-1.0, 1.0).acos() - v.axis_error_rad).abs() < 1e-9);
    assert!((axial - v.axial_distance_m).abs() < 1e-9);
    assert!(((offset + a * axial).norm() - v.lateral_error_m).abs() < 1e-9);
    v
}

/// Checks every verification block of `report` and every second-look decision against a
/// recomputation from the report alone; returns the decisions seen.
fn check_report(report: &Report) -> Vec<LookDecision> {
    let robot = Robot::of(report);
    let mut decisions = Vec::new();
    for t in &report.targets {
        let id = &t.id;
        if let Some(v) = &t.verification {
            let q = &t.executed.as_ref().expect("executed").achieved_joints_rad;
            // Against the truth as given when there is one, else against target_base.
            let against = t.truth_base.as_ref().unwrap_or(&t.target_base);
            let what = format!("{id}: verification");
            assert_same(&recompute(report, &robot, t, against, q), v, &what);
            assert_eq!(t.outcome == Outcome::Success, v.success, "{id}");
            match (&t.truth_base, &t.verification_perceived) {
                (Some(_), Some(p)) => assert_same(
                    &recompute(report, &robot, t, &t.target_base, q),
                    p,
                    &format!("{id}: verification_perceived"),
                ),
                (None, None) => {}
                other => panic!("{id}: verification_perceived without a truth: {other:?}"),
            }
        }
        let Some(look) = &t.second_look else {
            continue;
        };
        decisions.push(look.decision);
        let q = &look.approach.achieved_joints_rad;
        let stays = matches!(
            look.decision,
            LookDecision::Stayed | LookDecision::StayedUnsolved | LookDecision::KeptFirst
        );
        if stays && let Some(executed) = &t.executed {
            assert_eq!(&executed.achieved_joints_rad, q, "{id}: the arm stayed");
        }
        match (look.decision, &look.check) {
            (LookDecision::KeptFirst, None) => {
                assert_eq!(look.first_target, t.target_base, "{id}: kept the first");
            }
            (decision, Some(check)) => {
                assert_same(
                    &recompute(report, &robot, t, &t.target_base, q),
                    check,
                    &format!("{id}: the second-look check"),
                );
                let c = &t.thresholds;
                let margin = check.success
                    && check.axis_error_rad <= 0.5 * c.axis_max_rad
                    && check.lateral_error_m <= 0.5 * c.lateral_max_m;
                assert_eq!(
                    margin,
                    decision == LookDecision::Stayed,
                    "{id}: {decision:?}"
                );
            }
            other => panic!("{id}: a decision without its check: {other:?}"),
        }
    }
    decisions
}

#[test]
fn every_verification_block_is_recomputed_from_the_report_alone() {
    let mut decisions = Vec::new();
    for spec in [
        "specs/astm_bottom.yaml",
        "specs/astm_bottom_a2.yaml",
        "specs/astm_bottom_given.yaml",
    ] {
        let dir = scratch(&format!("evidence-{}", spec.replace('/', "-")));
        let (out, _) = run_spec(spec, &dir);
        let report = read_report(&dir);
        assert_eq!(report.summary.succeeded, 5, "{spec}: {}", stdout(&out));
        decisions.extend(check_report(&report));
        let images = assert_images_travel(&dir);
        if !spec.ends_with("given.yaml") {
            // Survey and second look (image and two masks each), and the final view.
            assert!(images >= 5 * 7, "{spec}: {images} images");
        }
    }
    assert!(decisions.contains(&LookDecision::Stayed), "{decisions:?}");
    assert!(decisions.contains(&LookDecision::Moved), "{decisions:?}");
}

#[test]
fn a_camera_on_the_closed_side_of_the_true_pipe_fails_verification() {
    // The pose given points the other way from the truth: the view solved for it looks at the
    // pipe's closed back. The robot believes it succeeded; the truth says otherwise.
    let dir = scratch("evidence-closed-side");
    let d = dir.display().to_string();
    let out = cylrun(&["tests/fixtures/missions/closed_side.yaml", "--out", &d]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    let report = read_report(&dir);
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::VerificationFailed, "{t:?}");
    assert!(
        t.verification_perceived
            .as_ref()
            .expect("perceived")
            .success
    );
    assert!(!t.verification.as_ref().expect("verified").in_region);
    check_report(&report);
}

#[test]
fn without_a_truth_the_view_is_verified_against_the_target_the_search_used() {
    // A given axis sign pointing out of the cavity: the search turns it in; verifying against
    // the raw pose would fail a good view and report numbers that disagree with target_base.
    let dir = scratch("evidence-flipped");
    let (_, report) = run_spec("tests/fixtures/missions/flipped_sign.yaml", &dir);
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::Success, "{:?}", t.reason);
    assert!(
        (t.target_base.axis[0] - 1.0).abs() < 1e-12,
        "{:?}",
        t.target_base
    );
    check_report(&report);
}

#[test]
fn in_image_visibility_keeps_the_bottom_inside_the_image_in_the_search_and_the_verdict() {
    // A 20 px margin: the view keeps the whole bottom inside the image and succeeds on V
    // counted inside the image.
    let dir = scratch("evidence-in-image");
    let (_, report) = run_spec("tests/fixtures/missions/in_image_20.yaml", &dir);
    let t = &report.targets[0];
    let v = t.verification.as_ref().expect("verified");
    assert_eq!(t.outcome, Outcome::Success);
    assert!(
        v.visibility_in_image >= t.thresholds.visibility_min,
        "{v:?}"
    );
    check_report(&report);
    // A 220 px margin leaves a 40 px band of a 480 px image: even at d_max the bottom circle
    // is ~70 px across, so no view holds it, and the search says which term it could not meet.
    let dir = scratch("evidence-in-image-220");
    let d = dir.display().to_string();
    let out = cylrun(&["tests/fixtures/missions/in_image_220.yaml", "--out", &d]);
    assert_eq!(out.status.code(), Some(1), "{}", stdout(&out));
    let t = &read_report(&dir).targets[0];
    assert_eq!(t.outcome, Outcome::NoFeasibleView, "{t:?}");
    assert!(
        t.violated.contains(&"bottom_in_image".to_owned()),
        "{:?}",
        t.violated
    );
}
