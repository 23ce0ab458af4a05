//! The strategy benchmark: the generator's distribution, every strategy through the shared
//! pipeline, verified successes, outputs, determinism.

use cylrun::bench::{
    BenchPlan, Stage, Strategy, SurveyMasks, Surveyor, generate, run_bench, run_repeated,
};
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

/// The paper's protocol: generated configurations, the targets given.
fn given(strategies: &[Strategy], jobs: usize) -> BenchPlan<'_> {
    BenchPlan {
        targets: None,
        strategies,
        jobs,
        surveyor: None,
    }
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
    let run = run_bench(&m, &given(&Strategy::ALL, 2), &|| {}).expect("bench runs");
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
    let one = run_bench(&m, &given(&Strategy::ALL, 1), &|| {}).expect("bench");
    let two = run_bench(&m, &given(&Strategy::ALL, 2), &|| {}).expect("bench");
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

#[test]
fn the_cli_runs_table_i_from_the_segmenters_masks_over_repeated_seeds() {
    let dir = scratch("bench-perceived");
    let out = cylrun(&[
        "bench",
        "specs/bench_paper.yaml",
        "--targets",
        "tests/fixtures/bench_targets.json",
        "--strategies",
        "cylrun",
        "--perception",
        "segmenter",
        "--repeat",
        "2",
        "--out",
        &dir.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let table = stdout(&out);
    for part in [
        "(/6)",
        "Successes per bench seed",
        "Perception of the survey (the segmenter's masks)",
    ] {
        assert!(table.contains(part), "{part}: {table}");
    }
    let text = std::fs::read_to_string(dir.join("bench.json")).expect("bench.json");
    let json: serde_json::Value = serde_json::from_str(&text).expect("json");
    assert_eq!(json["perception"], "segmenter");
    assert_eq!(json["seeds"], serde_json::json!([2026, 2027]));
    let trials = json["trials"].as_array().expect("trials");
    assert_eq!(trials.len(), 6);
    assert!(trials.iter().all(|t| t["survey"]["masks"] == "segmenter"));
    assert!(
        trials
            .iter()
            .all(|t| t["survey"]["pipes"].as_u64().is_some())
    );
    let zero = cylrun(&["bench", "specs/bench_paper.yaml", "--repeat", "0"]);
    assert_eq!(zero.status.code(), Some(2), "{}", stderr(&zero));
}

#[test]
fn table_i_from_the_image_searches_on_the_estimate_and_judges_against_the_truth() {
    let m = bench_mission(6);
    let strategies = [Strategy::ProposedRefined, Strategy::Cylrun];
    let surveyor = Surveyor {
        masks: SurveyMasks::Rendered,
        segmenter: None,
    };
    let plan = BenchPlan {
        surveyor: Some(&surveyor),
        ..given(&strategies, 2)
    };
    let run = run_bench(&m, &plan, &|| {}).expect("bench runs");
    assert_eq!(run.records.len(), 12);
    for (i, r) in run.records.iter().enumerate() {
        let config = &run.configurations[i / strategies.len()];
        assert_eq!(r.configuration, config.id);
        let survey = (r.survey.as_ref()).expect("every trial says what perception made of it");
        // One survey per configuration, shared by every strategy.
        let mut same = run
            .records
            .iter()
            .filter(|o| o.configuration == r.configuration);
        assert!(same.all(|o| o.survey.as_ref() == Some(survey)));
        if survey.failure.is_some() {
            assert_eq!(r.stage, Stage::PerceptionFailed, "{}", r.configuration);
            assert_eq!(r.candidates, 0);
            continue;
        }
        let (centre, axis) = (survey.centre_error_m, survey.axis_error_rad);
        let (centre, axis) = (centre.expect("centre"), axis.expect("axis"));
        assert!(
            centre > 0.0 && centre < 0.02,
            "{}: {centre}",
            r.configuration
        );
        assert!(axis < 10f64.to_radians(), "{}: {axis}", r.configuration);
        // The search saw the estimate; the verification saw the truth.
        let believed = survey.believed.expect("estimate");
        assert_ne!(believed.0, config.opening_m);
        if let Some((opening, _)) = r.target_base {
            assert_eq!(opening, config.opening_m, "{}", r.configuration);
        }
    }
    assert!(run.records.iter().any(|r| r.stage == Stage::Success));
    assert_eq!(run.rows[0].stages.values().sum::<usize>(), 6);
}

#[test]
fn a_survey_without_a_confident_estimate_runs_nothing() {
    let mut m = bench_mission(3);
    m.perception.confidence_min = 1.0 + 1e-9;
    let surveyor = Surveyor {
        masks: SurveyMasks::Rendered,
        segmenter: None,
    };
    let strategies = [Strategy::Cylrun];
    let plan = BenchPlan {
        surveyor: Some(&surveyor),
        ..given(&strategies, 2)
    };
    let run = run_bench(&m, &plan, &|| {}).expect("bench runs");
    for r in &run.records {
        assert_eq!(r.stage, Stage::PerceptionFailed);
        let survey = r.survey.as_ref().expect("survey");
        assert!(
            survey.confidence.is_some(),
            "perception did answer, below the threshold"
        );
        assert!(survey.believed(&run.configurations[0]).is_none());
    }
    assert_eq!(run.rows[0].successes, 0);
    assert_eq!(run.rows[0].success_ci_pct[0], 0.0);
}

#[test]
fn repeated_runs_pool_their_seeds_with_wilson_intervals() {
    let m = bench_mission(3);
    let strategies = [Strategy::FixedPoseIk];
    let run = run_repeated(&m, &given(&strategies, 2), 2, &|| {}).expect("bench runs");
    assert_eq!(run.seeds, vec![2026, 2027]);
    assert_eq!(run.records.len(), 6);
    assert!(
        run.records[..3]
            .iter()
            .all(|r| r.configuration.starts_with("s2026/"))
    );
    assert!(
        run.records[3..]
            .iter()
            .all(|r| r.configuration.starts_with("s2027/"))
    );
    // The first seed's trials are those of a single run at that seed.
    let single = run_bench(&m, &given(&strategies, 2), &|| {}).expect("bench runs");
    let stages = |rs: &[cylrun::bench::TrialRecord]| rs.iter().map(|r| r.stage).collect::<Vec<_>>();
    assert_eq!(stages(&run.records[..3]), stages(&single.records));
    let row = &run.rows[0];
    assert_eq!(row.trials, 6);
    let [lo, hi] = cylrun::bench::wilson_95(row.successes, 6).map(|p| p * 100.0);
    assert_eq!(row.success_ci_pct, [lo, hi]);
    assert!(lo <= 100.0 * row.successes as f64 / 6.0 && hi >= 100.0 * row.successes as f64 / 6.0);
}
