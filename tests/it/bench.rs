//! The strategy benchmark: the generator's distribution, every strategy through the shared
//! pipeline, verified successes, outputs, determinism.

use cylrun::bench::{Stage, Strategy, generate, run_bench};
use cylrun::mission::{Mission, load_mission};
use cylrun::observe::{Target, camera_fk};
use cylrun::verify::verify;
use nalgebra::{Point3, Unit, Vector3};

use super::common::{at, cylrun, scratch, stderr, stdout};

fn bench_mission(configurations: u32) -> Mission {
    let mut m = load_mission(&at("specs/bench_paper.yaml")).unwrap_or_else(|e| panic!("{e:?}"));
    if let Some(b) = m.bench.as_mut() {
        b.configurations = configurations;
        b.oracle_seeds = 64;
    }
    m
}

#[test]
fn generated_configurations_follow_the_protocol() {
    let m = bench_mission(500);
    let spec = m.bench.clone().expect("bench section");
    let camera = camera_fk(&m.robot.chain, &m.start, &m.robot.tip_from_camera);
    let configs = generate(&spec, &camera, &m.robot.intrinsics, &mut |_| true).configurations;
    assert_eq!(configs.len(), 500);
    let k = &m.robot.intrinsics;
    let camera_from_base = camera.inverse();
    let (mut near, mut far, mut steep) = (false, false, false);
    for c in &configs {
        let p = camera_from_base
            .transform_point(&Point3::from(c.opening_m))
            .coords;
        // Depth along the optical axis of the q0 camera.
        assert!((0.40 - 1e-9..=0.70 + 1e-9).contains(&p.z), "{p:?}");
        assert!((p.z - c.depth_m.expect("depth")).abs() < 1e-9);
        // Projects inside the central half of the image.
        let (u, v) = k.project(&p).expect("in front");
        assert!((u - k.cx).abs() <= 0.25 * f64::from(k.width) + 1e-9);
        assert!((v - k.cy).abs() <= 0.25 * f64::from(k.height) + 1e-9);
        // The axis is tilted from the viewing ray by at most 50°, and points away from the camera.
        let a = camera_from_base.rotation * Vector3::from(c.axis);
        let tilt = a.angle(&p);
        assert!(tilt <= 50f64.to_radians() + 1e-9);
        assert!((tilt - c.tilt_rad.expect("tilt")).abs() < 1e-9);
        near |= p.z < 0.43;
        far |= p.z > 0.67;
        steep |= tilt > 45f64.to_radians();
    }
    assert!(near && far && steep, "the range is covered");
}

#[test]
fn every_strategy_runs_through_the_shared_pipeline_and_every_success_is_verified() {
    let m = bench_mission(4);
    let run = run_bench(&m, None, &Strategy::ALL, 2, &|| {}).expect("bench runs");
    assert_eq!(run.records.len(), 4 * Strategy::ALL.len());
    for s in Strategy::ALL {
        assert_eq!(
            run.records.iter().filter(|r| r.strategy == s).count(),
            4,
            "{s:?}"
        );
    }
    let mut successes = 0;
    for r in run.records.iter().filter(|r| r.stage == Stage::Success) {
        successes += 1;
        let q = r.achieved_joints_rad.as_ref().expect("measured state");
        let (opening, axis) = r.target_base.expect("target");
        let target = Target {
            opening: Vector3::from(opening),
            axis: Unit::new_normalize(Vector3::from(axis)),
            length: 0.055,
            inner_radius: 0.025,
            outer_radius: 0.03,
        };
        let v = verify(
            &m.robot.chain,
            &m.robot.tip_from_camera,
            &m.robot.intrinsics,
            &target,
            &m.defaults,
            q,
            &m.platform.world_from_base.inverse(),
        )
        .expect("one value per joint");
        assert!(v.success, "{} {:?}: {v:?}", r.configuration, r.strategy);
        assert_eq!(Some(v.visibility), r.visibility);
    }
    assert!(
        successes > 0,
        "some strategy succeeds on four configurations"
    );
    // Table rows add up.
    for row in &run.rows {
        assert_eq!(row.stages.values().sum::<usize>(), row.trials);
        assert_eq!(row.stages["success"], row.successes);
    }
}

#[test]
fn the_same_spec_gives_the_same_table_on_one_and_two_threads() {
    // Every strategy, the IK baselines too: no wall clock decides an outcome.
    let m = bench_mission(12);
    let one = run_bench(&m, None, &Strategy::ALL, 1, &|| {}).expect("bench");
    let two = run_bench(&m, None, &Strategy::ALL, 2, &|| {}).expect("bench");
    let strip = |run: &cylrun::bench::BenchRun| -> Vec<(String, Stage, Option<Vec<f64>>)> {
        run.records
            .iter()
            .map(|r| {
                (
                    r.configuration.clone(),
                    r.stage,
                    r.achieved_joints_rad.clone(),
                )
            })
            .collect()
    };
    assert_eq!(strip(&one), strip(&two));
}

#[test]
fn a_targets_file_drives_the_cli_and_all_four_outputs_are_written() {
    let dir = scratch("bench-targets");
    let out = cylrun(&[
        "bench",
        "specs/bench_paper.yaml",
        "--targets",
        "tests/fixtures/bench_targets.json",
        "--strategies",
        "fixed_pose_ik,proposed_refined",
        "--jobs",
        "2",
        "--out",
        &dir.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let table = stdout(&out);
    assert!(
        table.contains("| Fixed Pose + IK |") && table.contains("(/3)"),
        "{table}"
    );
    for file in ["bench.md", "bench.json", "bench.csv", "bench.html"] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    let csv = std::fs::read_to_string(dir.join("bench.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 1 + 3 * 2);
    let bad = cylrun(&["bench", "specs/bench_paper.yaml", "--strategies", "magic"]);
    assert_eq!(bad.status.code(), Some(2));
}
