//! Reading the chart at the bottom (README, "Reading the chart"): the main job reads every
//! pipe's chart against the truth, `observation.read` decides success, charts that do not fit
//! are refused at load, and `cylrun read` reads one image.

use cylrun::read::ReadStatus;
use cylrun::report::Outcome;
use cylrun::settings::Direction;

use crate::common::{assert_exit, at, cylrun, run_spec, scratch, stdout};

#[test]
fn the_main_job_reads_every_chart_down_to_two_millimetres_and_never_confidently_wrong() {
    let dir = scratch("reading-main");
    let (out, report) = run_spec("specs/astm_bottom.yaml", &dir);
    let text = stdout(&out);
    assert!(
        text.contains("pipe_3       success      read 4 mm ↖ 2 mm → 1 mm ↓"),
        "{text}"
    );
    for t in &report.targets {
        assert_eq!(t.outcome, Outcome::Success, "{}: {:?}", t.id, t.reason);
        assert_eq!(t.thresholds.read_gap_m, Some(0.002));
        let reading = t.reading.as_ref().expect("every pipe is read");
        let truth = reading.truth.as_ref().expect("graded against the truth");
        for o in &truth.optotypes {
            assert_ne!(o.status, ReadStatus::Wrong, "{}: {o:?}", t.id);
            if o.gap_m >= 0.002 {
                assert_eq!(o.status, ReadStatus::Correct, "{}: {o:?}", t.id);
                assert!(o.visible && o.pixels_per_gap > 4.0, "{}: {o:?}", t.id);
            }
        }
        assert!(truth.smallest_correct_gap_m.is_some_and(|g| g <= 0.002));
        let rectified = image::open(dir.join(&reading.rectified)).expect("the rectified bottom");
        assert_eq!(rectified.width(), 500, "50 mm at 0.1 mm per pixel");
    }
    // pipe_1's chart is the spec's: a 6 mm C opening left and a 2 mm C opening up-right.
    let pipe_1 = report.targets[0]
        .reading
        .as_ref()
        .and_then(|r| r.truth.as_ref());
    let directions: Vec<_> = pipe_1
        .expect("graded")
        .optotypes
        .iter()
        .map(|o| (o.gap_m, o.read))
        .collect();
    assert_eq!(
        directions,
        [
            (0.006, Some(Direction::Left)),
            (0.002, Some(Direction::UpRight))
        ]
    );
}

#[test]
fn a_gap_too_small_for_the_view_fails_the_target_with_the_reason() {
    let dir = scratch("reading-too-small");
    let spec = at("tests/fixtures/missions/read_far.yaml");
    let out = cylrun(&[
        &spec.display().to_string(),
        "--out",
        &dir.display().to_string(),
    ]);
    assert_exit(&out, 1);
    let report = crate::common::read_report(&dir);
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::ReadFailed, "{:?}", t.reason);
    let verification = t.verification.as_ref().expect("verified first");
    assert!(verification.success, "the view itself is good");
    let acuity = verification
        .acuity
        .as_ref()
        .expect("the acuity model at the measured state");
    assert!(acuity.readable && acuity.pixels < 2.0, "{acuity:?}");
    let reason = t.reason.as_deref().unwrap_or_default();
    assert!(
        reason.contains("0.5 mm ring") && reason.contains("px per gap"),
        "{reason}"
    );
}

#[test]
fn the_search_refuses_views_the_acuity_model_says_cannot_read_the_ring() {
    let dir = scratch("reading-acuity");
    let text =
        std::fs::read_to_string(at("tests/fixtures/missions/read_far.yaml")).expect("fixture");
    let strict = text.replace("  acuity: { gap: 0.5 mm, pixels: 0.5 }\n", "");
    assert_ne!(strict, text);
    let spec = dir.join("strict.yaml");
    std::fs::write(&spec, strict).expect("spec");
    let out = cylrun(&[
        &spec.display().to_string(),
        "--out",
        &dir.join("run").display().to_string(),
    ]);
    assert_exit(&out, 1);
    let report = crate::common::read_report(&dir.join("run"));
    let t = &report.targets[0];
    assert_eq!(t.outcome, Outcome::NoFeasibleView, "{:?}", t.reason);
    assert!(
        t.violated.iter().any(|v| v == "gap_pixels"),
        "{:?}",
        t.violated
    );
}

#[test]
fn charts_that_do_not_fit_or_lack_the_read_gap_are_refused_at_their_line() {
    let dir = scratch("reading-refused");
    let base =
        std::fs::read_to_string(at("tests/fixtures/missions/read_far.yaml")).expect("fixture");
    let cases = [
        (
            "landolt: [{ gap: 12 mm, orientation: up }]",
            "beyond its radius",
        ),
        (
            "landolt: [{ gap: 4 mm, orientation: up }, { gap: 1 mm, orientation: down, centre: [8 mm, 0 mm] }]",
            "overlap",
        ),
        (
            "landolt: [{ gap: 3 mm, orientation: up }]",
            "asks for the 0.5 mm",
        ),
    ];
    for (i, (chart, expected)) in cases.iter().enumerate() {
        let text = base.replace(
            "chart: { landolt: [{ gap: 3 mm, orientation: up }, { gap: 0.5 mm, orientation: left }] }",
            &format!("chart: {{ {chart} }}"),
        );
        assert_ne!(text, base, "the fixture has the chart to replace");
        let spec = dir.join(format!("case{i}.yaml"));
        std::fs::write(&spec, text).expect("spec");
        let out = cylrun(&["validate", &spec.display().to_string()]);
        let err = crate::common::stderr(&out);
        assert_ne!(out.status.code(), Some(0), "{err}");
        assert!(err.contains(expected), "{chart}: {err}");
        assert!(
            err.contains(&format!("case{i}.yaml:")),
            "names the file and line: {err}"
        );
    }
}

#[test]
fn read_reads_one_image_in_the_camera_frame() {
    let dir = scratch("reading-cli");
    let spec = at("tests/fixtures/missions/read_far.yaml");
    let out = cylrun(&[
        "render",
        "--target",
        "pipe_3",
        "--posture",
        "facing",
        "--out",
        &dir.display().to_string(),
        &spec.display().to_string(),
    ]);
    assert_exit(&out, 0);
    let file = |name: &str| dir.join(name).display().to_string();
    let args = [
        "read",
        "--image",
        &file("image.png"),
        "--camera",
        &file("camera.json"),
        "--body-mask",
        &file("body_mask.png"),
        "--rim-mask",
        &file("rim_mask.png"),
        "--diameter",
        "50mm",
        "--length",
        "55mm",
        "--json",
    ];
    let out = cylrun(&args);
    assert_exit(&out, 0);
    let json: serde_json::Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    let found = json["optotypes"].as_array().expect("optotypes");
    let big = found
        .iter()
        .find(|o| (o["gap_m"].as_f64().unwrap_or(0.0) - 0.003).abs() < 3e-4)
        .unwrap_or_else(|| panic!("the 3 mm C is found: {json}"));
    assert_eq!(big["readable"], true, "{big}");
    // Its gap opens up (world +z): in the camera frame of the posture, that direction
    // projected onto the bottom plane (perpendicular to the axis, world +x).
    let mission = cylrun::load_mission(&spec).expect("spec");
    let q = [0.2449, 1.6936, -0.5645, 0.2807, -1.0606, 1.8343];
    let robot = &mission.robot;
    let camera = cylrun::observe::camera_fk(&robot.chain, &q, &robot.tip_from_camera);
    let up_base = mission.platform.world_from_base.inverse().rotation * nalgebra::Vector3::z();
    let expected = camera.inverse().rotation * up_base;
    let read: Vec<f64> = serde_json::from_value(big["direction_camera"].clone()).expect("vector");
    let read = nalgebra::Vector3::new(read[0], read[1], read[2]);
    let angle = read.angle(&expected).to_degrees();
    assert!(angle < 10.0, "the gap reads {angle:.1}° off world up");
    // Without masks the segmenter finds them, as for `cylrun perceive`: the same C is read.
    let bare = [&args[..5], &args[9..13]].concat();
    let out = cylrun(&bare);
    assert_exit(&out, 0);
    assert!(crate::common::stderr(&out).contains("segmenter: 1 pipe(s)"));
    assert!(stdout(&out).contains("gap  3.0 mm"), "{}", stdout(&out));
}

#[test]
fn bench_reading_writes_its_tables_and_plot_and_is_independent_of_threads() {
    let dir = scratch("reading-bench");
    let run = |jobs: &str, out: &std::path::Path| {
        let out_s = out.display().to_string();
        let o = cylrun(&[
            "bench-reading",
            "--n",
            "8",
            "--seed",
            "3",
            "--jobs",
            jobs,
            "--out",
            &out_s,
        ]);
        assert_exit(&o, 0);
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("bench-reading.json")).expect("json"),
        )
        .expect("JSON");
        (stdout(&o), json)
    };
    let (text, json) = run("1", &dir.join("one"));
    let (_, again) = run("2", &dir.join("two"));
    assert_eq!(
        json["records"], again["records"],
        "the same records on 1 and 2 threads"
    );
    let records = json["records"].as_array().expect("records");
    assert_eq!(records.len(), 24, "three optotypes per view");
    for r in records {
        let predicted = r["visible"] == true && r["pixels_per_gap"].as_f64().unwrap_or(0.0) >= 2.0;
        if predicted {
            assert_ne!(r["status"], "wrong", "{r}");
        }
    }
    assert!(text.contains("| predicted readable |"), "{text}");
    let html = std::fs::read_to_string(dir.join("one/bench-reading.html")).expect("html");
    assert!(
        html.contains("<svg") && html.contains("<polyline"),
        "the plot"
    );
    assert!(dir.join("one/bench-reading.md").is_file());
}

/// Held-out views under a lab's hard conditions, rendered once and kept as PNG files
/// (`tests/fixtures/reading_hard/views.json` says how): the rim's shadow across the bottom,
/// grey and dark grey tubes, vignetting. Every C whole in view and at least 2 camera pixels
/// across the gap is read right; nothing is read wrong.
#[test]
fn the_chart_is_read_in_the_rims_shadow_on_dark_tubes_and_under_vignetting() {
    use cylrun::bench::reading::ReadingView;
    use cylrun::read::{grade, read_bottom};
    use cylrun::robot::{Intrinsics, Iso};

    let dir = at("tests/fixtures/reading_hard");
    let text = std::fs::read_to_string(dir.join("views.json")).expect("views.json");
    let file: serde_json::Value = serde_json::from_str(&text).expect("json");
    let views: Vec<ReadingView> =
        serde_json::from_value(file["views"].clone()).expect("reading views");
    assert_eq!(views.len(), 5);
    let k = Intrinsics::default();
    let (mut plain, mut read) = (0, 0);
    for view in &views {
        assert!(
            view.hard,
            "view {} is one of the hard conditions",
            view.index
        );
        let path = dir.join(format!("view_{:04}.png", view.index));
        let rgb = image::open(&path).expect("a PNG").to_rgb8();
        let (_, up) = view.geometry();
        let reading = read_bottom(&rgb, &k, &Iso::identity(), &view.target(), &up)
            .unwrap_or_else(|e| panic!("view {}: {e}", view.index));
        for o in grade(&reading, &view.chart()).optotypes {
            assert_ne!(o.status, ReadStatus::Wrong, "view {}: {o:?}", view.index);
            if o.visible && o.pixels_per_gap >= 2.0 {
                plain += 1;
                assert_eq!(o.status, ReadStatus::Correct, "view {}: {o:?}", view.index);
            }
            read += usize::from(o.status == ReadStatus::Correct);
        }
    }
    assert!(plain >= 8, "the fixtures hold C's plain to see ({plain})");
    assert!(read >= plain);
}
