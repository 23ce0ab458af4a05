//! The shipped segmenter (`models/`) on the simulated camera's images, the training set it
//! learned from, and `cylrun perceive` without masks.

use cylrun::mission::{TargetSource, load_mission};
use cylrun::robot::Intrinsics;
use cylrun::segment::{SegmentError, Segmenter, best_overlap};
use cylrun::settings::MaskSource;
use cylrun::sim::{SimCamera, dataset_view, fixture_view, instance_labels, scene_from_mission};
use image::GrayImage;

use super::common::{at, cylrun, scratch, stderr};

fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let both = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p[0] > 0 && q[0] > 0);
    let either = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p[0] > 0 || q[0] > 0);
    both.count() as f64 / either.count().max(1) as f64
}

fn shipped() -> Segmenter {
    Segmenter::open(&at("models/segmenter.json")).expect("the shipped segmenter loads")
}

#[test]
fn the_training_set_is_seeded_and_labels_every_pipe_in_view() {
    let (a, b) = (dataset_view(3, 7), dataset_view(3, 7));
    assert_eq!((&a.scene, a.camera), (&b.scene, b.camera));
    assert_ne!(dataset_view(3, 8).scene, a.scene);
    assert_ne!(dataset_view(4, 7).scene, a.scene);
    let k = Intrinsics::default();
    let mut labelled = 0;
    for index in 0..6 {
        let view = dataset_view(3, index);
        let rendered = view.scene.render(&view.camera, &k);
        let (body, opening) = instance_labels(&rendered);
        for (i, truth) in rendered.truth.iter().enumerate() {
            let id = (i + 1) as u8;
            let count = opening.pixels().filter(|p| p[0] == id).count();
            assert_eq!(count, truth.opening_pixels, "view {index} pipe {id}");
            let outside = (opening.pixels().zip(body.pixels()))
                .filter(|(o, b)| o[0] == id && b[0] != id)
                .count();
            assert_eq!(
                outside, 0,
                "view {index} pipe {id}: the opening is in the body"
            );
            labelled += usize::from(count > 0);
        }
    }
    assert!(labelled >= 6, "{labelled} openings labelled in 6 views");
}

#[test]
fn fixture_views_show_the_missions_own_pipes_from_random_viewpoints() {
    let mission = load_mission(&at("specs/astm_bottom.yaml")).expect("spec");
    let fixture = scene_from_mission(&mission, 1);
    let view = |i| fixture_view(&fixture, 3, i).expect("the fixture has pipes");
    let (a, b) = (view(7), view(7));
    assert_eq!((&a.scene, a.camera), (&b.scene, b.camera), "seeded");
    assert_ne!(view(8).camera, a.camera);
    assert_eq!(a.scene.tubes, fixture.tubes, "the fixture's own pipes");
    let lowest = (fixture.tubes.iter())
        .map(|t| t.base_from_tube.translation.vector.z)
        .fold(f64::INFINITY, f64::min);
    let k = Intrinsics::default();
    let mut seen = 0;
    for index in 0..8 {
        let view = view(index);
        assert!(view.camera.translation.vector.z >= lowest - 0.05 - 1e-9);
        let rendered = view.scene.render(&view.camera, &k);
        let (_, opening) = instance_labels(&rendered);
        seen += usize::from(opening.pixels().any(|p| p[0] > 0));
    }
    assert!(seen >= 7, "{seen} of 8 views show an opening");
}

#[test]
fn the_shipped_segmenter_finds_the_five_astm_pipes_in_the_survey() {
    let mission = load_mission(&at("specs/astm_bottom.yaml")).expect("spec");
    let TargetSource::Capture { q, .. } = &mission.targets[0].source else {
        panic!("the ASTM mission captures");
    };
    let capture = SimCamera::for_mission(&mission).capture(q);
    let pipes = shipped().segment(&capture.rgb).expect("segments");
    assert_eq!(pipes.len(), 5, "one instance per pipe");
    // Measured: openings 0.98, 0.77, 0.98, 0.98, 0.98; bodies 0.74, 0.72, 0.88, 0.90, 0.84
    // (pipe_2, tilted 20° with its opening looking down, is the weak one).
    let scores: Vec<(f64, f64)> = (capture.masks.iter())
        .map(|(_, body, rim)| {
            (pipes.iter())
                .map(|p| (iou(&p.opening, rim), iou(&p.body, body)))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .expect("pipes")
        })
        .collect();
    let good = scores.iter().filter(|(opening, _)| *opening > 0.9).count();
    assert!(good >= 4, "opening and body IoU per pipe: {scores:.3?}");
    assert!(
        scores.iter().all(|&(o, b)| o > 0.4 && b > 0.5),
        "opening and body IoU per pipe: {scores:.3?}"
    );
}

/// `cylrun perceive` on the fixture's image and camera, no masks, with `extra` arguments.
fn perceive_unmasked(extra: &[&str]) -> std::process::Output {
    let fixture = "tests/fixtures/perception/pipe_3";
    let (image, camera) = (
        format!("{fixture}/image.png"),
        format!("{fixture}/camera.json"),
    );
    let mut args = vec!["perceive", "--image", &image, "--camera", &camera];
    args.extend(["--diameter", "50mm"]);
    args.extend(extra);
    cylrun(&args)
}

fn json(path: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(at(path)).expect("readable");
    serde_json::from_str(&text).expect("JSON")
}

fn vector(v: &serde_json::Value) -> Vec<f64> {
    (v.as_array().expect("array").iter())
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

#[test]
fn perceive_without_masks_segments_the_image_and_finds_the_opening() {
    // The fixture is a survey of five pipes; its truth is pipe_3's. The segmenter lists the
    // pipes it found with their regions; the one around pipe_3's projected opening is chosen.
    let debug = scratch("segmenter-perceive");
    let debug_arg = debug.display().to_string();
    let out = perceive_unmasked(&["--debug", &debug_arg]);
    assert!(out.status.code().is_some(), "{}", stderr(&out));
    for file in ["body_1.png", "opening_1.png", "pipes.json"] {
        assert!(debug.join("segment").join(file).is_file(), "{file} written");
    }
    let truth = json("tests/fixtures/perception/pipe_3/truth.json");
    let camera = json("tests/fixtures/perception/pipe_3/camera.json");
    let t = vector(&truth["opening_camera_m"]);
    let k = |f: &str| camera[f].as_f64().expect("intrinsic");
    let (u, v) = (
        k("fx") * t[0] / t[2] + k("cx"),
        k("fy") * t[1] / t[2] + k("cy"),
    );
    let listed = std::fs::read_to_string(debug.join("segment/pipes.json")).expect("pipes.json");
    let pipes: Vec<serde_json::Value> = serde_json::from_str(&listed).expect("JSON");
    let around = pipes.iter().position(|p| {
        let r = |f: &str| p["roi"][f].as_f64().expect("roi");
        (r("x")..r("x") + r("width")).contains(&u) && (r("y")..r("y") + r("height")).contains(&v)
    });
    let pipe = (around.expect("a pipe around pipe_3's opening") + 1).to_string();
    let out = perceive_unmasked(&["--pipe", &pipe, "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let estimate: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON estimate");
    let c = vector(&estimate["opening_camera_m"]);
    let error = c
        .iter()
        .zip(&t)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(error < 0.005, "centre error {:.1} mm", error * 1e3);
    let out = perceive_unmasked(&["--pipe", "99"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("--pipe 99"), "{}", stderr(&out));
}

#[test]
fn a_segmenter_that_cannot_load_is_an_error_naming_the_file() {
    let out = perceive_unmasked(&["--segmenter", "no/such/segmenter.json"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no/such/segmenter.json"),
        "{}",
        stderr(&out)
    );
    let bad = scratch("segmenter-bad").join("segmenter.json");
    std::fs::write(&bad, "{ body: { path: body.onnx, input: [0, 8], output: { format: logits, classes: 2, class: 1 } }, opening: { path: o.onnx, input: [8, 8], output: { format: logits, classes: 2, class: 2 } } }").expect("write");
    let error = Segmenter::open(&bad).expect_err("settings that cannot work");
    assert!(matches!(error, SegmentError::Settings { .. }), "{error}");
    let message = error.to_string();
    assert!(
        message.contains("input/0") && message.contains("output/class"),
        "{message}"
    );
}

#[test]
fn the_simulated_camera_can_give_the_segmenters_masks_instead_of_the_renderers() {
    let mut mission = load_mission(&at("specs/astm_bottom_segmented.yaml")).expect("spec");
    mission.execution.masks = MaskSource::Segmenter;
    let TargetSource::Capture { q, .. } = &mission.targets[0].source else {
        panic!("the mission captures");
    };
    let capture = SimCamera::for_mission(&mission).capture(q);
    let rendered =
        SimCamera::for_mission(&load_mission(&at("specs/astm_bottom.yaml")).expect("spec"))
            .capture(q);
    assert_eq!(capture.rgb, rendered.rgb, "the same image");
    let pipes = shipped().segment(&capture.rgb).expect("segments");
    assert_eq!(capture.masks.len(), 5);
    for ((id, body, rim), (_, _, true_rim)) in capture.masks.iter().zip(&rendered.masks) {
        let (found, _) = best_overlap(&pipes, true_rim).expect("a pipe over each opening");
        assert!(
            *body == found.body && *rim == found.opening,
            "{id}: the segmenter's masks"
        );
        assert!(iou(rim, true_rim) < 0.999, "{id}: not the renderer's");
    }
}

#[test]
fn a_mission_segmenter_that_cannot_work_is_a_spec_error_at_its_node() {
    let dir = scratch("segmenter-spec");
    let minimal = std::fs::read_to_string(at("specs/minimal.yaml")).expect("spec");
    let models = at("models");
    let cases = [
        (
            "execution: { masks: segmenter }".to_owned(),
            "/execution/masks",
            "`masks: segmenter` but the spec has no `perception.segmenter`",
        ),
        (
            "execution: { masks: none }".to_owned(),
            "/execution/masks",
            "`masks: none` but the spec has no `perception.segmenter`",
        ),
        (
            format!(
                "perception: {{ segmenter: {{ body: {{ path: {0}/body.onnx, input: [100, 100] }}, opening: {{ path: {0}/opening.onnx }} }} }}",
                models.display()
            ),
            "/perception/segmenter",
            "the model's input is 1×3×120×160, but the settings say 1×3×100×100",
        ),
        (
            "perception: { segmenter: { body: { path: no_such.onnx }, opening: { path: no_such.onnx } } }".to_owned(),
            "/perception/segmenter",
            "no_such.onnx",
        ),
    ];
    for (i, (section, pointer, wanted)) in cases.iter().enumerate() {
        let spec = dir.join(format!("case{i}.yaml"));
        std::fs::write(&spec, format!("{minimal}{section}\n")).expect("write");
        let path = spec.display().to_string();
        let out = cylrun(&["validate", "--message-format", "json", &path]);
        assert_eq!(out.status.code(), Some(2), "case {i}: {}", stderr(&out));
        let errors: serde_json::Value = serde_json::from_slice(&out.stderr).expect("JSON errors");
        let error = &errors[0];
        assert_eq!(error["pointer"], *pointer, "case {i}: {error}");
        assert_eq!(
            error["line"],
            minimal.lines().count() + 1,
            "case {i}: {error}"
        );
        let message = error["message"].as_str().expect("a message");
        assert!(message.contains(wanted), "case {i}: {message}");
    }
}
