//! The ceiling (issue #14): cylrun's collision-aware search reaches the collision-aware
//! oracle's count on hard configurations of three sets (the shipped one, and two generated
//! with other seeds and start postures), with no goal in collision and no view that fails
//! verification where the oracle succeeds; physically invalid configurations are reported,
//! not run; a search after planning failed excludes the failed states.

use std::path::Path;

use cylrun::bench::{BenchPlan, Stage, Strategy, ceiling, run_bench};
use cylrun::mission::load_mission;
use cylrun::pipeline::{Solved, solve_excluding, solve_target};
use cylrun::search::{
    EscalationReason, Kept, VIEW_DISTINCT_M, VIEW_DISTINCT_RAD, normalized_distance,
};

use super::common::{at, cylrun, scratch, stderr};

/// Each set's configurations the paper's method misses or plans into a collision, where
/// the oracle succeeds, plus two no method solves and two easy ones (chosen from full runs
/// of `tests/fixtures/ceiling/*_all.json`, which the README's commands replay).
const SETS: [&str; 3] = ["shipped", "seed7", "seed99"];

#[test]
fn cylrun_reaches_the_collision_aware_oracle_on_hard_configurations() {
    let m = load_mission(&at("specs/bench_paper.yaml")).unwrap_or_else(|e| panic!("{e:?}"));
    let strategies = [
        Strategy::ProposedRefined,
        Strategy::Cylrun,
        Strategy::Oracle,
    ];
    for set in SETS {
        let file = at(&format!("tests/fixtures/ceiling/{set}.json"));
        let run = run_bench(
            &m,
            &BenchPlan {
                targets: Some(Path::new(&file)),
                strategies: &strategies,
                jobs: 2,
                surveyor: None,
            },
            &|| {},
        )
        .expect("bench");
        let row = |s: Strategy| run.rows.iter().find(|r| r.strategy == s).expect("row");
        let (paper, ours, oracle) = (
            row(Strategy::ProposedRefined),
            row(Strategy::Cylrun),
            row(Strategy::Oracle),
        );
        assert_eq!(ours.successes, oracle.successes, "{set}: cylrun vs oracle");
        assert!(
            ours.successes > paper.successes,
            "{set}: cylrun beats the paper's method"
        );
        assert_eq!(ours.stages["all_in_collision"], 0, "{set}");
        // A view that fails verification after execution only where the oracle's every view
        // fails too (a region thinner than the tracking error).
        for r in run
            .records
            .iter()
            .filter(|r| r.strategy == Strategy::Cylrun)
        {
            if r.stage == Stage::VerificationFailed {
                let oracle = run
                    .records
                    .iter()
                    .find(|o| o.strategy == Strategy::Oracle && o.configuration == r.configuration);
                assert_ne!(
                    oracle.map(|o| o.stage),
                    Some(Stage::Success),
                    "{set} {}",
                    r.configuration
                );
            }
        }
        let gaps = ceiling::gaps(&run.records, &strategies);
        let mine = gaps
            .iter()
            .find(|g| g.strategy == Strategy::Cylrun)
            .expect("cylrun's gap");
        assert!(
            mine.missed.is_empty() && mine.beyond_oracle.is_empty(),
            "{set}: {mine:?}"
        );
        // Every configuration no method solves has its one-word reason.
        for u in ceiling::unsolved(&run.records, &strategies) {
            assert!(
                [
                    "out_of_reach",
                    "axis",
                    "lateral",
                    "standoff",
                    "visibility",
                    "collision"
                ]
                .contains(&u.why),
                "{set} {u:?}"
            );
        }
        assert!(
            run.records
                .iter()
                .any(|r| r.strategy == Strategy::Oracle && r.stage != Stage::Success),
            "{set}: the set holds configurations nobody solves"
        );
    }
}

#[test]
fn a_tube_through_the_table_is_an_invalid_configuration_not_a_failure() {
    let dir = scratch("bench-invalid");
    let out = cylrun(&[
        "bench",
        "specs/bench_paper.yaml",
        "--targets",
        "tests/fixtures/ceiling/through_table.json",
        "--strategies",
        "cylrun",
        "--out",
        &dir.display().to_string(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let md = std::fs::read_to_string(dir.join("bench.md")).expect("bench.md");
    assert!(
        md.contains("(/1)"),
        "only the valid configuration counts:\n{md}"
    );
    assert!(
        md.contains("`invalid_configuration` (1)")
            && md.contains("- through_table: the tube intersects table"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("bench.json")).expect("json"))
            .expect("json");
    assert_eq!(json["invalid_configurations"][0]["id"], "through_table");
    assert_eq!(json["trials"].as_array().map(Vec::len), Some(1));
    // The run's configurations replay as a targets file.
    let targets: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("targets.json")).expect("targets"))
            .expect("targets");
    assert_eq!(targets["targets"][0]["id"], "facing");
}

#[test]
fn candidates_are_collision_free_distinct_views_with_the_margin_first() {
    let m = load_mission(&at("specs/astm_bottom_given.yaml")).unwrap_or_else(|e| panic!("{e:?}"));
    let world = std::sync::Arc::new(
        cylrun::pipeline::mission_world(&m, &cylrun::pipeline::mission_scene(&m)).expect("world"),
    );
    let chain = &m.robot.chain;
    let mut frames = vec![cylrun::robot::Iso::identity(); chain.dof() + 1];
    for task in &m.targets {
        let target = task.known_target().expect("poses given");
        let solution = solve_target(&m, task, target.clone(), &m.start, Some(world.clone()));
        let Solved::Candidates(list) = &solution.outcome else {
            panic!("{}: no candidates", task.id);
        };
        let reports = solution.candidate_reports();
        let mut covered_seen_uncovered = false;
        let mut bests = 0;
        for (r, report) in list.iter().zip(&reports) {
            assert_eq!(
                world.contact(chain, &r.candidate.q, &mut frames),
                None,
                "{}",
                task.id
            );
            match report.kept.expect("why it was kept") {
                Kept::Best => bests += 1,
                Kept::Distinct {
                    joint_distance,
                    camera_offset_m,
                    camera_angle_rad,
                    ..
                } => {
                    assert!(joint_distance >= m.search.distinct_min);
                    assert!(
                        camera_offset_m >= VIEW_DISTINCT_M || camera_angle_rad >= VIEW_DISTINCT_RAD,
                        "{}: one view twice",
                        task.id
                    );
                }
            }
            let covered = report.min_slack >= report.slack_at_risk.expect("margin");
            assert!(
                !(covered && covered_seen_uncovered),
                "{}: margin first",
                task.id
            );
            covered_seen_uncovered |= !covered;
        }
        assert!(bests <= 1, "{}: one best", task.id);
        // Searching again with every candidate failed keeps none of them.
        let failed: Vec<Vec<f64>> = list.iter().map(|r| r.candidate.q.clone()).collect();
        let again = solve_excluding(&m, task, target, &m.start, Some(world.clone()), &failed);
        let escalation = again.stats.escalation.clone().expect("escalation recorded");
        assert_eq!(escalation.reason, EscalationReason::PlanningFailed);
        assert_eq!(escalation.excluded_states, failed.len());
        if let Solved::Candidates(others) = &again.outcome {
            let range: Vec<f64> = chain.joints.iter().map(|j| j.range()).collect();
            for o in others {
                for f in &failed {
                    // The search kept none this close; refinement may move one afterwards.
                    let d = normalized_distance(&o.candidate.q, f, &range);
                    assert!(
                        d >= m.search.distinct_min || o.refinement.is_some(),
                        "{}",
                        task.id
                    );
                }
            }
        }
    }
}
