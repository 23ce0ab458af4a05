//! One perception: the same image gives the same estimate whichever command asks — the
//! library's entry point, `cylrun perceive`, `cylrun read`, a mission perceiving image files and
//! `bench-perception` — the bottom step included.

use cylrun::bench::perception::{CAVITY, Method, evaluate, views};
use cylrun::perceive::{Cavity, Inputs, estimate};
use cylrun::robot::Intrinsics;
use cylrun::settings::PerceptionSettings;
use nalgebra::Vector3;

use super::common::{at, cylrun, read_report, scratch, stdout};

fn json(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", stdout(out)))
}

fn vector(v: &serde_json::Value) -> Vector3<f64> {
    let at = |i: usize| v[i].as_f64().expect("a number");
    Vector3::new(at(0), at(1), at(2))
}

/// Seen within 3° of its axis (view 232 of seed 2, clean masks), the rim alone puts the axis
/// 12° off; the bottom circle puts it right. Every command must say the bottom's axis.
#[test]
fn every_command_gives_the_same_estimate_for_the_same_image() {
    let k = Intrinsics::default();
    let s = PerceptionSettings::default();
    let view = &views(420, 2, None, &k, &[])[232];
    let (rendered, truth) = view.render(&k);
    let inputs = Inputs {
        rgb: rendered.rgb,
        body: rendered.body[0].clone(),
        opening: rendered.opening[0].clone(),
    };
    let (inner, outer, length) = CAVITY;
    let cavity = Cavity {
        inner_radius_m: inner,
        outer_radius_m: outer,
        length_m: Some(length),
    };
    let library = estimate(&inputs, &k, &cavity, None, &s).expect("an estimate");
    let e = &library.estimate;
    let (axis, opening) = (
        Vector3::from(e.axis_camera),
        Vector3::from(e.opening_camera_m),
    );
    let truth_axis = Vector3::from(truth.axis_camera);
    let axis_error = |a: &Vector3<f64>| {
        let angle = a.angle(&truth_axis);
        angle.min(std::f64::consts::PI - angle)
    };
    assert!(library.bottom.is_some(), "the bottom step ran");
    assert!(axis_error(&axis).to_degrees() < 3.0);

    let dir = scratch("one-perception");
    let path = |name: &str| dir.join(name).display().to_string();
    inputs.rgb.save(path("image.png")).expect("image");
    inputs.body.save(path("body.png")).expect("body");
    inputs.opening.save(path("rim.png")).expect("rim");
    std::fs::write(path("camera.json"), serde_json::to_vec(&k).expect("json")).expect("camera");
    let files = [
        "--image",
        &path("image.png"),
        "--body-mask",
        &path("body.png"),
        "--rim-mask",
        &path("rim.png"),
        "--camera",
        &path("camera.json"),
        "--diameter",
        "50mm",
        "--outer-diameter",
        "60mm",
        "--length",
        "55mm",
        "--json",
    ];
    let same = |what: &str, a: Vector3<f64>, o: Vector3<f64>| {
        assert!(
            (a - axis).norm() < 1e-9,
            "{what}: axis {a:?}, the library's {axis:?}"
        );
        assert!((o - opening).norm() < 1e-9, "{what}: opening {o:?}");
    };

    let perceived = json(&cylrun(&[&["perceive"], &files[..]].concat()));
    same(
        "cylrun perceive",
        vector(&perceived["axis_camera"]),
        vector(&perceived["opening_camera_m"]),
    );
    let read = json(&cylrun(&[&["read"], &files[..]].concat()));
    same(
        "cylrun read",
        vector(&read["axis_camera"]),
        vector(&read["opening_camera_m"]),
    );

    // A mission perceiving the same files (the tabletop's camera is the same D435i stream).
    let spec = dir.join("mission.yaml");
    let template = std::fs::read_to_string(at("tests/fixtures/missions/from_files.yaml"))
        .expect("the from_files fixture");
    let mission = template
        .replace("../perception/pipe_3/image.png", &path("image.png"))
        .replace("../perception/pipe_3/body_mask.png", &path("body.png"))
        .replace("../perception/pipe_3/rim_mask.png", &path("rim.png"))
        .replace("$schema=../../../schemas/", "$schema=")
        .lines()
        .filter(|l| !l.trim_start().starts_with("truth:"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&spec, mission).expect("mission");
    let out = dir.join("report");
    let _ = cylrun(&[
        &spec.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    let report = read_report(&out);
    let record = report.targets[0].perception.as_ref().expect("perceived");
    let mission_estimate = record.estimate.as_ref().expect("an estimate");
    same(
        "a mission",
        Vector3::from(mission_estimate.axis_camera),
        Vector3::from(mission_estimate.opening_camera_m),
    );
    assert!(record.bottom.is_some(), "the mission's bottom step ran");

    // bench-perception's record of the same view: the same axis error and confidence.
    let bench = evaluate(view, &inputs, &k, &truth, Method::Cylrun, &s);
    let bench_axis = bench.axis_error_rad.expect("an estimate");
    assert!(
        (bench_axis - axis_error(&axis)).abs() < 1e-9,
        "bench-perception"
    );
    assert_eq!(bench.confidence, Some(e.confidence));
}
