//! Missions act on perception's confidence (README, "How far to trust an estimate"): a
//! capture whose estimate is not confident enough is captured again from the target's
//! `retry_postures`, and the arm never moves on the estimate set aside.

use cylrun::perceive::Failure;
use cylrun::report::Outcome;

use super::common::{cylrun, read_report, scratch};

const SPEC: &str = "tests/fixtures/missions/faulty_survey.yaml";

/// `faulty_survey.yaml` with the simulated segmenter's faults in the first `captures` images,
/// from `seed`; run, and its report.
fn run_faulty(captures: u64, seed: u64) -> cylrun::report::Report {
    let dir = scratch(&format!("recapture-{captures}-{seed}"));
    let spec = std::fs::read_to_string(SPEC).expect("spec");
    let faults = "mask_faults: { targets: [pipe_3], captures: 1, seed: 3 }";
    assert!(spec.contains(faults), "the fixture names its faults");
    let spec = spec.replace(
        faults,
        &format!("mask_faults: {{ targets: [pipe_3], captures: {captures}, seed: {seed} }}"),
    );
    let path = dir.join("faulty.yaml");
    std::fs::write(&path, spec).expect("write");
    let out = dir.join("out");
    let run = cylrun(&[
        &path.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert!(out.join("report.json").is_file(), "{run:?}");
    read_report(&out)
}

#[test]
fn a_faulty_survey_is_captured_again_and_the_arm_moves_on_the_confident_estimate() {
    // Seed 3's faulty masks leave the survey estimate below the threshold: set aside, captured
    // again.
    let report = run_faulty(1, 3);
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::Success, "{:?}", t.reason);
    let [survey] = t.perception_set_aside.as_slice() else {
        panic!("one capture set aside: {:?}", t.perception_set_aside);
    };
    assert_eq!(survey.posture, "survey");
    assert!(
        matches!(survey.failure, Some(Failure::LowConfidence { .. })),
        "{:?}",
        survey.failure
    );
    // The end-face fit finds the rim despite the faults (1.4 mm off), but the evidence against
    // the faulty masks stays weak: the arm does not act on it.
    let doubted = survey.estimate.as_ref().expect("an estimate").confidence;
    assert!(doubted < 0.5, "confidence {doubted}");
    assert!(survey.centre_error_m.is_some_and(|e| e.is_finite()));
    let chosen = t.perception.as_ref().expect("the chosen capture");
    assert_eq!(chosen.posture, "nearer");
    assert!(chosen.failure.is_none());
    assert!(chosen.centre_error_m.expect("truth given") < 0.005);
    assert!(
        chosen.estimate.as_ref().expect("an estimate").confidence >= 0.5,
        "acted on an estimate below the threshold"
    );
    let moves: Vec<&str> = report.captures.iter().map(|m| m.plan_id.as_str()).collect();
    assert_eq!(moves.len(), 2, "{moves:?}");
    assert!(moves[1].ends_with("capture-nearer"), "{moves:?}");
    // The view was solved for the re-captured estimate, and it sees the true pipe.
    let base = chosen.opening_base_m.expect("in the base frame");
    let solved = t.target_base.opening_m;
    let shift = (0..3)
        .map(|i| (base[i] - solved[i]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(shift < 1e-9, "solved for {solved:?}, perceived {base:?}");
    assert!(t.verification.as_ref().is_some_and(|v| v.success));
}

#[test]
fn a_target_faulty_at_every_capture_is_perception_failed_and_never_visited() {
    for seed in [3, 4] {
        let report = run_faulty(2, seed);
        let t = &report.targets[0];
        assert_eq!(t.outcome, Outcome::PerceptionFailed, "seed {seed}");
        assert!(
            t.executed.is_none(),
            "seed {seed}: moved on a rejected estimate"
        );
        assert!(
            t.candidates.is_empty(),
            "seed {seed}: searched a rejected estimate"
        );
        let reason = t.reason.as_deref().unwrap_or_default();
        assert!(
            reason.contains("below perception.confidence_min")
                && reason.contains("the most confident of 2 captures"),
            "seed {seed}: {reason}"
        );
        // The record kept is the more confident of the two, the other is set aside.
        let kept = t.perception.as_ref().expect("a record");
        let [aside] = t.perception_set_aside.as_slice() else {
            panic!("seed {seed}: {:?}", t.perception_set_aside);
        };
        let confidence = |r: &cylrun::report::PerceptionRecord| {
            r.estimate.as_ref().map_or(0.0, |e| e.confidence)
        };
        assert!(confidence(kept) >= confidence(aside), "seed {seed}");
        assert_eq!(
            report.captures.len(),
            2,
            "seed {seed}: both postures visited"
        );
    }
}

#[test]
fn mask_faults_and_retry_postures_name_what_exists() {
    let dir = scratch("recapture-names");
    let spec = std::fs::read_to_string(SPEC).expect("spec");
    for (from, to, expected) in [
        (
            "targets: [pipe_3], captures",
            "targets: [pipe_9], captures",
            "unknown target `pipe_9`",
        ),
        (
            "retry_postures: [nearer]",
            "retry_postures: [nearest]",
            "unknown posture `nearest`",
        ),
    ] {
        let path = dir.join("names.yaml");
        std::fs::write(&path, spec.replace(from, to)).expect("write");
        let out = cylrun(&["validate", &path.display().to_string()]);
        let text = String::from_utf8_lossy(&out.stderr).into_owned()
            + &String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{to}: accepted");
        assert!(text.contains(expected), "{to}: {text}");
        assert!(text.contains("names.yaml:"), "names the file: {text}");
    }
}
