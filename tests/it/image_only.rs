//! Captures that carry the image alone, as a real camera's do (`execution.masks: none`): the
//! runner segments the image with the mission's segmenter and gives each target the pipe
//! whose opening is nearest where it is expected (`source.capture.expected`).

use cylrun::mission::{TargetSource, load_mission};
use cylrun::report::{Outcome, PerceptionRecord, Report};
use cylrun::sim::SimCamera;

use super::common::{at, cylrun, read_report, scratch, stderr, stdout};

/// The shipped image-only spec with `edit` applied, written next to a copy of nothing else
/// it needs (the model paths made absolute).
fn edited_spec(name: &str, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(at("specs/astm_bottom_segmented.yaml")).expect("spec");
    let models = at("models").display().to_string();
    let text = edit(text.replace("../models", &models));
    let path = scratch(name).join("spec.yaml");
    std::fs::write(&path, text).expect("write the spec");
    path.display().to_string()
}

fn run(spec: &str, name: &str) -> (Report, String) {
    let dir = scratch(&format!("{name}-out"));
    let out = cylrun(&[spec, "--out", &dir.display().to_string()]);
    assert!(matches!(out.status.code(), Some(0 | 1)), "{}", stderr(&out));
    let report = read_report(&dir);
    assert!(report.complete, "{}", stdout(&out));
    (report, stdout(&out))
}

fn survey<'a>(report: &'a Report, id: &str) -> &'a PerceptionRecord {
    let target = report.targets.iter().find(|t| t.id == id).expect("target");
    // The survey's record is kept, or set aside for a more confident retry.
    (target.perception.iter())
        .chain(&target.perception_set_aside)
        .find(|p| p.posture == "survey")
        .expect("a survey record")
}

#[test]
fn a_mission_from_images_alone_segments_them_and_tells_the_pipes_apart() {
    let mission = load_mission(&at("specs/astm_bottom_segmented.yaml")).expect("spec");
    let TargetSource::Capture { q, .. } = &mission.targets[0].source else {
        panic!("the mission captures");
    };
    let capture = SimCamera::for_mission(&mission).capture(q);
    assert!(capture.masks.is_empty(), "the camera sends the image alone");

    let (report, printed) = run(
        &at("specs/astm_bottom_segmented.yaml").display().to_string(),
        "image-only",
    );
    let mut pipes = Vec::new();
    for target in &report.targets {
        let record = survey(&report, &target.id);
        let matched = record.segmented.as_ref().expect("found by the runner");
        assert_eq!(matched.pipes, 5, "{}: {}", target.id, matched.note);
        let offset = matched
            .offset_m
            .expect("an offset from the expected opening");
        assert!(offset < 0.015, "{}: {}", target.id, matched.note);
        pipes.push(matched.pipe.expect("a pipe"));
    }
    pipes.sort_unstable();
    assert_eq!(pipes, [1, 2, 3, 4, 5], "one pipe per target");
    // Every pipe verified. Pipe 2's opening looks down: from the survey posture, high and far
    // back, its estimate is not confident and is set aside, and the retry from `front` (level
    // with the rail) is the one the arm acts on (README, "Segmentation from the RGB image").
    let verified = report
        .targets
        .iter()
        .filter(|t| t.outcome == Outcome::Success);
    assert_eq!(verified.count(), 5, "{printed}");
    let pipe_2 = report
        .targets
        .iter()
        .find(|t| t.id == "pipe_2")
        .expect("pipe_2");
    let kept = pipe_2.perception.as_ref().expect("an estimate");
    assert_eq!(kept.posture, "front", "{printed}");
    let confidence = |p: &PerceptionRecord| p.estimate.as_ref().map(|e| e.confidence);
    assert!(confidence(kept) >= Some(0.5), "{printed}");
    assert!(
        confidence(survey(&report, "pipe_2")) < Some(0.5),
        "{printed}"
    );
}

#[test]
fn a_pipe_goes_to_the_nearest_target_and_none_beyond_the_tolerance() {
    // pipe_2 expected 19 cm above where it is; pipe_3 expected where pipe_1 is.
    let spec = edited_spec("image-only-far", |text| {
        text.replace("[0.55, -0.12, 0.21]", "[0.55, -0.12, 0.40]")
            .replace("[0.55, 0.0, 0.17]", "[0.55, -0.21, 0.17]")
    });
    let (report, printed) = run(&spec, "image-only-far");
    for (id, why) in [
        (
            "pipe_2",
            "no pipe's opening within 40 mm of where `pipe_2` is expected (5 pipes found)",
        ),
        (
            "pipe_3",
            "no pipe's opening within 40 mm of where `pipe_3` is expected (5 pipes found)",
        ),
    ] {
        let target = report.targets.iter().find(|t| t.id == id).expect("target");
        assert_eq!(target.outcome, Outcome::PerceptionFailed, "{printed}");
        let matched = survey(&report, id)
            .segmented
            .as_ref()
            .expect("a match record");
        assert_eq!((matched.pipe, matched.note.as_str()), (None, why));
    }
    // pipe_1's opening is nearer its own expected point than pipe_3's: it keeps its pipe.
    let first = survey(&report, "pipe_1")
        .segmented
        .as_ref()
        .expect("a match");
    assert!(
        first.pipe.is_some() && first.offset_m < Some(0.005),
        "{}",
        first.note
    );
}

#[test]
fn an_expected_opening_that_cannot_be_used_is_a_spec_error_at_its_node() {
    let cases = [
        (
            "{ frame: camera, opening: [0.55, -0.22, 0.17] }",
            "/targets/0/source/capture/expected/frame",
            "an expected opening in the camera frame",
        ),
        (
            "{ frame: world, opening: [0.55, -0.22, 0.17], within: 0 mm }",
            "/targets/0/source/capture/expected/within",
            "the tolerance",
        ),
    ];
    let text = std::fs::read_to_string(at("specs/astm_bottom_segmented.yaml")).expect("spec");
    let line = 1
        + (text.lines())
            .position(|l| l.contains("expected: {"))
            .expect("an expected opening");
    for (i, (expected, pointer, wanted)) in cases.iter().enumerate() {
        let spec = edited_spec(&format!("image-only-bad{i}"), |text| {
            text.replace("{ frame: world, opening: [0.55, -0.22, 0.17] }", expected)
        });
        let out = cylrun(&["validate", "--message-format", "json", &spec]);
        assert_eq!(out.status.code(), Some(2), "case {i}: {}", stderr(&out));
        let errors: serde_json::Value = serde_json::from_slice(&out.stderr).expect("JSON errors");
        let error = &errors[0];
        assert_eq!(error["pointer"], *pointer, "case {i}: {error}");
        assert_eq!(error["line"], line, "case {i}: {error}");
        let message = error["message"].as_str().expect("a message");
        assert!(message.contains(wanted), "case {i}: {message}");
    }
}
