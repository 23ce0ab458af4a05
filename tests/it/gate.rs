//! The gate tested forwards (README, "What decided, and how strongly"): missions whose survey
//! masks are wrong in the ways a segmenter is wrong — another pipe's masks, a body mask that
//! reaches the wrong way, a leak, a learned segmenter's combined faults — never move the arm on
//! a grossly wrong estimate (a centre more than 20 mm or an axis more than 10° off), and an
//! estimate within 5 mm and 3° of the truth is never refused.

use cylrun::perceive::Failure;
use cylrun::report::{Outcome, PerceptionRecord, Report};

use super::common::{cylrun, read_report, scratch};

const SPEC: &str = "tests/fixtures/missions/gate_forward.yaml";
const FAULTS: &str = "mask_faults: { kind: combined, targets: [pipe_3], captures: 1, seed: 1 }";

/// `gate_forward.yaml` with pipe_3's survey masks faulty as `kind` says; run, and its report.
fn run_with(kind: &str) -> Report {
    let spec = std::fs::read_to_string(SPEC).expect("spec");
    assert!(spec.contains(FAULTS), "the fixture names its faults");
    let dir = scratch(&format!("gate-{kind}"));
    let path = dir.join("gate.yaml");
    let faults = FAULTS.replace("kind: combined", &format!("kind: {kind}"));
    std::fs::write(&path, spec.replace(FAULTS, &faults)).expect("write");
    let out = dir.join("out");
    let run = cylrun(&[
        &path.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(out.join("report.json").is_file(), "{kind}: {run:?}");
    read_report(&out)
}

/// The record's centre (mm) and axis (°) errors against the truth.
fn errors(r: &PerceptionRecord) -> (f64, f64) {
    (
        r.centre_error_m.expect("a truth and an estimate") * 1e3,
        r.axis_error_rad
            .expect("a truth and an estimate")
            .to_degrees(),
    )
}

/// What every faulty mission must show: the arm moved only on estimates near the truth, and
/// no estimate near the truth was refused.
fn check_gate(kind: &str, report: &Report) {
    for t in &report.targets {
        let chosen = t.perception.as_ref().expect("perceived");
        if t.executed.is_some() {
            let (centre, axis) = errors(chosen);
            assert!(
                centre <= 20.0 && axis <= 10.0,
                "{kind}/{}: moved on an estimate {centre:.1} mm and {axis:.1}° off",
                t.id
            );
            assert!(chosen.failure.is_none(), "{kind}/{}", t.id);
        }
        for r in std::iter::once(chosen).chain(&t.perception_set_aside) {
            let Some((centre, axis)) = r.centre_error_m.map(|_| errors(r)) else {
                continue;
            };
            let faulty = t.id == "pipe_3" && r.posture == "survey";
            if centre < 5.0 && axis < 3.0 && !faulty {
                assert!(
                    r.failure.is_none(),
                    "{kind}/{} at {}: a correct estimate ({centre:.1} mm, {axis:.1}°) was refused: {:?}",
                    t.id,
                    r.posture,
                    r.failure
                );
            }
        }
    }
}

#[test]
fn another_pipes_masks_are_refused_by_where_the_target_is_expected() {
    let report = run_with("wrong_pipe");
    check_gate("wrong_pipe", &report);
    let pipe_3 = &report.targets[0];
    assert_eq!(pipe_3.outcome, Outcome::Success, "{:?}", pipe_3.reason);
    let [survey] = pipe_3.perception_set_aside.as_slice() else {
        panic!("the survey set aside: {:?}", pipe_3.perception_set_aside);
    };
    // A sound estimate of pipe_4, 120 mm away: confident, and not where pipe_3 is.
    assert!(errors(survey).0 > 50.0, "{:?}", errors(survey));
    assert!(
        matches!(survey.failure, Some(Failure::NotWhereExpected { offset_m, within_m })
            if offset_m > 0.05 && within_m == 0.04),
        "{:?}",
        survey.failure
    );
    assert_eq!(
        pipe_3.perception.as_ref().map(|p| p.posture.as_str()),
        Some("front")
    );
}

#[test]
fn a_body_mask_that_reaches_the_wrong_way_does_not_decide() {
    let report = run_with("flipped_body");
    check_gate("flipped_body", &report);
    let pipe_3 = &report.targets[0];
    assert_eq!(pipe_3.outcome, Outcome::Success, "{:?}", pipe_3.reason);
    let [survey] = pipe_3.perception_set_aside.as_slice() else {
        panic!("the survey set aside: {:?}", pipe_3.perception_set_aside);
    };
    let estimate = survey.estimate.as_ref().expect("an estimate");
    // The image does not bear the mirrored outline out: the body's word is weak.
    assert!(
        estimate.decided_by.strength < 0.5,
        "{:?}",
        estimate.decided_by
    );
    assert!(matches!(
        survey.failure,
        Some(Failure::LowConfidence { .. })
    ));
}

#[test]
fn leaks_and_a_segmenters_combined_faults_never_move_the_arm_on_a_gross_error() {
    for kind in ["leak", "combined"] {
        let report = run_with(kind);
        check_gate(kind, &report);
        assert!(
            report.targets.iter().all(|t| t.outcome == Outcome::Success),
            "{kind}: {:?}",
            report
                .targets
                .iter()
                .map(|t| (&t.id, t.outcome, &t.reason))
                .collect::<Vec<_>>()
        );
    }
}
