//! The RGB front end (§III-C) on rendered views, its CLI on files, its failures, and the
//! perception benchmark's determinism.

use std::path::Path;

use cylrun::bench::perception::{
    Degradation, Method, PerceptionRun, Record, degrade, evaluate, run_perception_bench, views,
};
use cylrun::perceive::{Inputs, bottom_at_first_look, perceive};
use cylrun::report::Outcome;
use cylrun::robot::Intrinsics;
use cylrun::settings::PerceptionSettings;
use image::{GrayImage, Luma, Rgb, RgbImage};

use super::common::{assert_images_travel, at, cylrun, run_spec, scratch, stderr, stdout};

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Clean masks, tilts of 15° and more: the views of the benchmark's seed 1, undegraded.
fn clean_oblique_records(method: Method) -> Vec<Record> {
    let k = Intrinsics::default();
    views(60, 1, None, &k, &[])
        .into_iter()
        .filter(|v| v.tilt_rad.to_degrees() >= 15.0)
        .take(24)
        .map(|view| {
            let (rendered, truth) = view.render(&k);
            let inputs = Inputs {
                rgb: rendered.rgb,
                body: rendered.body[0].clone(),
                opening: rendered.opening[0].clone(),
            };
            evaluate(
                &view,
                &inputs,
                &k,
                &truth,
                method,
                &PerceptionSettings::default(),
            )
        })
        .collect()
}

#[test]
fn on_clean_oblique_views_the_estimate_is_within_millimetres_and_degrees_and_beats_the_naive_fit() {
    let ours = clean_oblique_records(Method::Cylrun);
    let naive = clean_oblique_records(Method::Naive);
    assert_eq!(ours.len(), 24);
    let failures: Vec<_> = ours.iter().filter_map(|r| r.failure.clone()).collect();
    assert!(failures.len() <= 1, "failures: {failures:?}");

    let centre = |rs: &[Record]| median(rs.iter().filter_map(|r| r.centre_error_m).collect());
    let axis = |rs: &[Record]| median(rs.iter().filter_map(|r| r.axis_error_rad).collect());
    let (c, a) = (centre(&ours), axis(&ours));
    assert!(c < 0.005, "median centre error {:.1} mm", c * 1e3);
    assert!(
        a < 3f64.to_radians(),
        "median axis error {:.2}°",
        a.to_degrees()
    );

    let signs: Vec<bool> = ours.iter().filter_map(|r| r.sign_correct).collect();
    let right = signs.iter().filter(|&&s| s).count();
    assert!(
        right * 10 >= signs.len() * 8,
        "sign right on {right}/{}",
        signs.len()
    );

    assert!(
        c < centre(&naive),
        "centre {:.1} mm vs naive {:.1} mm",
        c * 1e3,
        centre(&naive) * 1e3
    );
    assert!(
        a < axis(&naive),
        "axis {:.2}° vs naive {:.2}°",
        a.to_degrees(),
        axis(&naive).to_degrees()
    );
}

#[test]
fn the_body_mask_tells_what_occludes_the_rim() {
    // Something in front hides a third of the rim: the occluder's straight edge is not the
    // rim, and the body mask says so (seed 1, the benchmark's occluded views).
    let k = Intrinsics::default();
    let aware = PerceptionSettings::default();
    let unaware = PerceptionSettings {
        occlusion_aware: false,
        ..PerceptionSettings::default()
    };
    let (mut on, mut off) = (Vec::new(), Vec::new());
    for view in views(80, 1, None, &k, &[])
        .into_iter()
        .filter(|v| v.degradation == Degradation::Occluded)
    {
        let (rendered, truth) = view.render(&k);
        let mut inputs = Inputs {
            rgb: rendered.rgb,
            body: rendered.body[0].clone(),
            opening: rendered.opening[0].clone(),
        };
        degrade(&mut inputs, view.degradation, view.seed);
        let error = |s: &PerceptionSettings| {
            perceive(&inputs, &k, 0.05, 1.2, s).map_or(f64::INFINITY, |e| {
                (nalgebra::Vector3::from(e.opening_camera_m)
                    - nalgebra::Vector3::from(truth.opening_camera_m))
                .norm()
            })
        };
        on.push(error(&aware));
        off.push(error(&unaware));
    }
    assert_eq!(on.len(), 10);
    let (on, off) = (median(on), median(off));
    assert!(on < 0.015, "median centre error {:.1} mm", on * 1e3);
    assert!(
        2.0 * on < off,
        "{:.1} mm vs {:.1} mm without the body mask",
        on * 1e3,
        off * 1e3
    );
}

#[test]
fn the_perception_benchmark_gives_the_same_records_for_any_number_of_threads() {
    let k = Intrinsics::default();
    let strip = |jobs| {
        let run = PerceptionRun {
            n: 8,
            seed: 5,
            split: None,
            camera: &k,
            degradations: &[],
            confidence_min: 0.5,
            segmenter: None,
        };
        let bench = run_perception_bench(&run, jobs, &PerceptionSettings::default(), &|| {})
            .expect("bench runs");
        bench
            .records
            .into_iter()
            .map(|r| Record {
                runtime_s: 0.0,
                ..r
            })
            .collect::<Vec<_>>()
    };
    let one = strip(1);
    assert_eq!(one.len(), 8 * Method::ALL.len());
    // Eight views cover every degradation once, the combined one too.
    let kinds: std::collections::BTreeSet<_> = one.iter().map(|r| r.degradation.name()).collect();
    assert_eq!(kinds.len(), Degradation::ALL.len(), "{kinds:?}");
    assert!(one.iter().any(|r| r.degradation == Degradation::Clean));
    assert_eq!(one, strip(2));
}

const FIXTURE: &str = "tests/fixtures/perception/pipe_3";

fn perceive_args<'a>(dir: &'a str, image: &'a str, body: &'a str, rim: &'a str) -> Vec<String> {
    let at = |f: &str| format!("{dir}/{f}");
    vec![
        "perceive".into(),
        "--image".into(),
        at(image),
        "--body-mask".into(),
        at(body),
        "--rim-mask".into(),
        at(rim),
        "--camera".into(),
        format!("{FIXTURE}/camera.json"),
        "--diameter".into(),
        "50mm".into(),
    ]
}

fn run(args: &[String]) -> std::process::Output {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    cylrun(&refs)
}

#[test]
fn perceive_on_rendered_files_finds_the_opening_and_writes_overlays() {
    let debug = scratch("perception-debug");
    let mut args = perceive_args(FIXTURE, "image.png", "body_mask.png", "rim_mask.png");
    args.extend(["--outer-diameter".into(), "60mm".into(), "--json".into()]);
    args.extend(["--debug".into(), debug.display().to_string()]);
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let estimate: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON estimate");
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(at(&format!("{FIXTURE}/truth.json"))).expect("truth"),
    )
    .expect("truth parses");
    let vector = |v: &serde_json::Value| -> nalgebra::Vector3<f64> {
        let xs: Vec<f64> = v
            .as_array()
            .expect("array")
            .iter()
            .map(|x| x.as_f64().expect("number"))
            .collect();
        nalgebra::Vector3::new(xs[0], xs[1], xs[2])
    };
    let centre =
        (vector(&estimate["opening_camera_m"]) - vector(&truth["opening_camera_m"])).norm();
    let axis = vector(&estimate["axis_camera"]).angle(&vector(&truth["axis_camera"]));
    assert!(centre < 0.005, "centre off by {:.1} mm", centre * 1e3);
    assert!(
        axis < 3f64.to_radians(),
        "axis off by {:.2}° (sign included)",
        axis.to_degrees()
    );
    assert_eq!(estimate["hypotheses"].as_array().map(Vec::len), Some(2));
    for overlay in ["band.png", "estimate.png"] {
        let img = image::open(debug.join(overlay)).unwrap_or_else(|e| panic!("{overlay}: {e}"));
        assert_eq!((img.width(), img.height()), (640, 480));
    }
}

/// Writes an RGB image and two masks of the given sizes; `opening` decides the rim mask.
fn write_inputs(
    dir: &Path,
    size: (u32, u32),
    mask_size: (u32, u32),
    opening: impl Fn(u32, u32) -> bool,
) {
    RgbImage::from_pixel(size.0, size.1, Rgb([90, 90, 90]))
        .save(dir.join("image.png"))
        .expect("image");
    let mask = GrayImage::from_fn(mask_size.0, mask_size.1, |x, y| {
        Luma([if opening(x, y) { 255 } else { 0 }])
    });
    mask.save(dir.join("body.png")).expect("body");
    mask.save(dir.join("rim.png")).expect("rim");
}

fn failure_of(dir: &Path) -> (Option<i32>, String) {
    let d = dir.display().to_string();
    let out = run(&perceive_args(&d, "image.png", "body.png", "rim.png"));
    (
        out.status.code(),
        format!("{}{}", stdout(&out), stderr(&out)),
    )
}

#[test]
fn degenerate_inputs_are_clear_errors() {
    let full = (640, 480);
    type Case = (
        &'static str,
        (u32, u32),
        (u32, u32),
        fn(u32, u32) -> bool,
        &'static str,
    );
    let cases: [Case; 4] = [
        ("empty", full, full, |_, _| false, "rim mask is empty"),
        ("everything", full, full, |_, _| true, "whole image"),
        ("tiny", (1, 1), (1, 1), |_, _| true, "1×1"),
        ("mismatch", full, (320, 240), |_, _| false, "320×240"),
    ];
    for (name, size, mask_size, opening, expected) in cases {
        let dir = scratch(&format!("perception-{name}"));
        write_inputs(&dir, size, mask_size, opening);
        let (code, text) = failure_of(&dir);
        assert_ne!(code, Some(0), "{name}: {text}");
        assert!(!text.contains("panicked"), "{name}: {text}");
        assert!(
            text.contains(expected),
            "{name}: expected `{expected}` in\n{text}"
        );
    }

    let dir = scratch("perception-not_png");
    write_inputs(&dir, full, full, |x, y| {
        (x as i64 - 320).pow(2) + (y as i64 - 240).pow(2) < 900
    });
    std::fs::write(dir.join("image.png"), "this is not a PNG").expect("write");
    let (code, text) = failure_of(&dir);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("image.png"), "{text}");

    let missing = scratch("perception-missing");
    let (code, text) = failure_of(&missing);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("image.png"), "{text}");
}

#[test]
fn a_mission_perceives_its_target_from_files_and_verifies_against_the_truth() {
    let dir = scratch("perception-from_files");
    let (_, report) = run_spec("tests/fixtures/missions/from_files.yaml", &dir);
    // The spec's files are copied into the report folder, which names the copies; then the
    // capture at the executed state the chart is read from, and its rectified bottom.
    assert_eq!(assert_images_travel(&dir), 5);
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::Success);
    let p = t.perception.as_ref().expect("a perception record");
    let centre = p
        .centre_error_m
        .expect("truth given, so the error is measured");
    let axis = p.axis_error_rad.expect("axis error");
    assert!(centre < 0.005, "centre off by {:.1} mm", centre * 1e3);
    assert!(
        axis < 3f64.to_radians(),
        "axis off by {:.2}°",
        axis.to_degrees()
    );
}

#[test]
fn a_rim_without_edges_falls_back_to_the_mask_boundary_and_says_so() {
    let k = Intrinsics::default();
    let s = PerceptionSettings::default();
    let view = views(70, 1, None, &k, &[])
        .into_iter()
        .find(|v| v.degradation == Degradation::Clean)
        .expect("a clean view");
    let (rendered, _) = view.render(&k);
    let mut inputs = Inputs {
        rgb: rendered.rgb,
        body: rendered.body[0].clone(),
        opening: rendered.opening[0].clone(),
    };
    let says =
        |e: &cylrun::perceive::Estimate| e.warnings.iter().any(|w| w.contains("rim edge points"));
    let sharp = perceive(&inputs, &k, 0.05, 1.2, &s).expect("sharp estimate");
    assert!(!says(&sharp), "{:?}", sharp.warnings);
    // An image without contrast (a washed-out or badly blurred frame): Canny finds no edge.
    inputs.rgb = RgbImage::from_pixel(inputs.rgb.width(), inputs.rgb.height(), Rgb([128; 3]));
    let blurred = perceive(&inputs, &k, 0.05, 1.2, &s).expect("blurred estimate");
    assert!(says(&blurred), "{:?}", blurred.warnings);
    assert!(
        blurred.confidence < sharp.confidence,
        "{} vs {}",
        blurred.confidence,
        sharp.confidence
    );
}

#[test]
fn the_paper_row_is_the_paper_and_nothing_more() {
    let paper = cylrun::bench::perception::paper_settings();
    assert_eq!(paper.pose, cylrun::settings::PoseModel::Paper);
    // None of cylrun's additions to §III-C.
    assert!(!paper.axis_from_viewing_ray);
    assert!(!paper.occlusion_aware);
    assert!(!paper.edge_refinements);
    // And `pose: paper` in a spec is the paper's pose model too, unless asked for more.
    assert!(!PerceptionSettings::default().axis_from_viewing_ray);
}

/// A segmenter's faults at once on the survey image of `from_files.yaml`'s pipe: each seed's
/// faulty mask either still gives a sound estimate, or perception says it cannot be trusted and
/// the arm does not move for that target. Some seed must be caught, or nothing was tested.
#[test]
fn a_survey_estimate_from_a_faulty_mask_never_drives_motion() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/perception/pipe_3");
    let spec = std::fs::read_to_string("tests/fixtures/missions/from_files.yaml").expect("spec");
    let open = |name: &str| image::open(fixture.join(name)).expect(name);
    let mut caught = 0;
    for seed in 1..=4 {
        let dir = scratch(&format!("perception-faulty-{seed}"));
        let mut inputs = Inputs {
            rgb: open("image.png").to_rgb8(),
            body: open("body_mask.png").to_luma8(),
            opening: open("rim_mask.png").to_luma8(),
        };
        degrade(&mut inputs, Degradation::Combined, seed);
        inputs.rgb.save(dir.join("image.png")).expect("write");
        inputs.body.save(dir.join("body_mask.png")).expect("write");
        inputs
            .opening
            .save(dir.join("rim_mask.png"))
            .expect("write");
        let spec_path = dir.join("faulty.yaml");
        std::fs::write(&spec_path, spec.replace("../perception/pipe_3/", "./")).expect("write");
        let out = dir.join("out");
        cylrun(&[
            &spec_path.display().to_string(),
            "--out",
            &out.display().to_string(),
        ]);
        let report = super::common::read_report(&out);
        let t = &report.targets[0];
        let p = t.perception.as_ref().expect("a perception record");
        if t.outcome == Outcome::PerceptionFailed {
            assert!(
                t.executed.is_none(),
                "seed {seed}: moved on a rejected estimate"
            );
            assert!(
                matches!(
                    p.failure,
                    Some(cylrun::perceive::Failure::LowConfidence { .. })
                        | Some(cylrun::perceive::Failure::NoEllipse)
                ),
                "seed {seed}: {:?}",
                p.failure
            );
            let reason = t.reason.as_deref().unwrap_or_default();
            assert!(
                reason.contains("confidence") || reason.contains("ellipse"),
                "{reason}"
            );
            caught += 1;
        } else {
            let centre = p.centre_error_m.expect("truth given");
            let axis = p.axis_error_rad.expect("truth given");
            assert!(
                centre < 0.02 && axis < 10f64.to_radians(),
                "seed {seed}: acted on an estimate {:.1} mm / {:.1}° off (confidence {:?})",
                centre * 1e3,
                axis.to_degrees(),
                p.estimate.as_ref().map(|e| e.confidence)
            );
        }
    }
    assert!(
        caught > 0,
        "no faulty mask was caught: the gate was not exercised"
    );
}

/// Seen within a few degrees of its axis, the rim leaves the tilt ill-conditioned: view 232 of
/// seed 2 (clean masks, tilt 2.5°) has the rim's axis 12° off. The bottom circle, 55 mm down
/// the axis, puts it right.
#[test]
fn a_near_frontal_view_takes_its_axis_from_the_bottom_circle() {
    let k = Intrinsics::default();
    let s = PerceptionSettings::default();
    let view = &views(420, 2, None, &k, &[])[232];
    assert_eq!(view.degradation, Degradation::Clean);
    assert!(view.tilt_rad.to_degrees() < 3.0);
    let (rendered, truth) = view.render(&k);
    let inputs = Inputs {
        rgb: rendered.rgb,
        body: rendered.body[0].clone(),
        opening: rendered.opening[0].clone(),
    };
    let mut e = perceive(&inputs, &k, 0.05, 1.2, &s).expect("an estimate");
    let axis_error = |a: [f64; 3]| {
        let angle = nalgebra::Vector3::from(a).angle(&nalgebra::Vector3::from(truth.axis_camera));
        angle.min(std::f64::consts::PI - angle).to_degrees()
    };
    let from_rim = axis_error(e.axis_camera);
    assert!(from_rim > 10.0, "the rim alone: {from_rim:.1}°");
    let fit = bottom_at_first_look(&mut e, &inputs, &k, 0.025, 0.055, &s).expect("a bottom circle");
    let from_bottom = axis_error(e.axis_camera);
    assert!(
        from_bottom < 3.0,
        "{from_bottom:.1}° (the rim's {from_rim:.1}°)"
    );
    assert!(fit.chamfer_px <= s.bottom_max_chamfer_px);
    assert!(
        e.warnings.iter().any(|w| w.contains("bottom circle's")),
        "{:?}",
        e.warnings
    );
    // Off, or in a view that is not near-frontal, nothing changes.
    let off = PerceptionSettings {
        bottom_axis: false,
        ..s.clone()
    };
    let mut again = perceive(&inputs, &k, 0.05, 1.2, &off).expect("an estimate");
    assert!(bottom_at_first_look(&mut again, &inputs, &k, 0.025, 0.055, &off).is_none());
    assert!((axis_error(again.axis_camera) - from_rim).abs() < 1e-9);
}

/// The two circle-pose hypotheses of a tilted view put the bottom circle in different places:
/// view 215 of seed 1 (clean masks, tilt 4°) has the body cues choose the one 11° off, at no
/// confidence. The bottom matches the other, which is then chosen, with its axis refined. (Its
/// rim's axes differ by under `decision.unresolved_tilt_px`: it is looked at as near-frontal,
/// the bottom searched from both hypotheses.)
#[test]
fn the_bottom_circle_chooses_between_the_two_circle_poses() {
    let k = Intrinsics::default();
    let s = PerceptionSettings::default();
    let view = &views(420, 1, None, &k, &[Degradation::Clean])[215];
    let (rendered, truth) = view.render(&k);
    let inputs = Inputs {
        rgb: rendered.rgb,
        body: rendered.body[0].clone(),
        opening: rendered.opening[0].clone(),
    };
    let axis_error = |a: [f64; 3]| {
        let angle = nalgebra::Vector3::from(a).angle(&nalgebra::Vector3::from(truth.axis_camera));
        angle.min(std::f64::consts::PI - angle).to_degrees()
    };
    let mut e = perceive(&inputs, &k, 0.05, 1.2, &s).expect("an estimate");
    assert!(e.geometry.ratio <= s.near_frontal_ratio, "not near-frontal");
    let (cues, from_cues) = (e.chosen, axis_error(e.axis_camera));
    assert!(from_cues > 10.0, "the body cues' choice: {from_cues:.1}°");
    assert!(e.confidence < s.confidence_min);
    let fit = bottom_at_first_look(&mut e, &inputs, &k, 0.025, 0.055, &s).expect("a bottom");
    assert_ne!(e.chosen, cues);
    let from_bottom = axis_error(e.axis_camera);
    assert!(from_bottom < 2.0, "{from_bottom:.1}°");
    assert!(fit.chamfer_px <= s.bottom_max_chamfer_px);
    assert!(e.confidence >= s.confidence_min, "{}", e.confidence);
    assert!(
        e.warnings
            .iter()
            .any(|w| w.contains("other circle-pose hypothesis")),
        "{:?}",
        e.warnings
    );
    // Without the bottom's choice the cues' stands.
    let off = PerceptionSettings {
        bottom_choice: false,
        ..s.clone()
    };
    let mut again = perceive(&inputs, &k, 0.05, 1.2, &off).expect("an estimate");
    bottom_at_first_look(&mut again, &inputs, &k, 0.025, 0.055, &off);
    assert_eq!(again.chosen, cues);
}
