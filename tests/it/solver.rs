//! The viewpoint stage: feasibility-first search and Clarabel refinement on real missions.

use cylrun::graph::{Graph, Objective};
use cylrun::mission::{Mission, load_mission};
use cylrun::observe::{Target, camera_fk, observation_geometry};
use cylrun::pipeline::{Solved, solve_target};
use cylrun::refine::{RefineSettings, refine, refine_all};
use cylrun::search::{Candidate, SearchOutcome, search};
use cylrun::settings::RefineMode;
use nalgebra::{Unit, Vector3};

use super::common::at;

fn mission(spec: &str) -> Mission {
    load_mission(&at(spec)).unwrap_or_else(|e| panic!("{spec}: {e:?}"))
}

fn graph_for(m: &Mission, index: usize, target: Target, q_ref: &[f64]) -> Graph {
    Graph::for_task(m, &m.targets[index], target, q_ref, None)
}

fn start(m: &Mission) -> Vec<f64> {
    m.survey.clone().unwrap_or_else(|| m.start.clone())
}

/// The mission's search on `graph` from `q0`, which must reach the observation region.
fn feasible(m: &Mission, graph: &Graph, q0: &[f64], what: &str) -> Vec<Candidate> {
    let result = search(graph, &m.robot.chain, &[q0.to_vec()], &m.search);
    let SearchOutcome::Feasible(candidates) = result.outcome else {
        panic!("{what} should be reachable");
    };
    candidates
}

#[test]
fn a_reachable_target_yields_candidates_inside_the_observation_region() {
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    for (i, task) in m.targets.iter().enumerate() {
        let graph = graph_for(&m, i, task.known_target().expect("pose"), &q0);
        let candidates = feasible(&m, &graph, &q0, &task.id);
        assert!(!candidates.is_empty() && candidates.len() <= 16);
        for c in &candidates {
            // Recompute from FK with the observation model itself, not the search's numbers.
            let camera = camera_fk(&m.robot.chain, &c.q, &m.robot.tip_from_camera);
            let g = observation_geometry(&camera, &graph.target);
            assert!(task.constraints.contains(&g), "{}: {g:?}", task.id);
            assert!(m.robot.chain.first_out_of_limits(&c.q).is_none());
        }
        // Ranked lexicographically.
        assert!(
            candidates
                .windows(2)
                .all(|w| !w[1].cost.better_than(&w[0].cost))
        );
    }
}

#[test]
fn an_unreachable_target_is_a_no_feasible_view_outcome_with_violated_terms() {
    let m = mission("specs/minimal.yaml");
    let q0 = start(&m);
    let far = Target {
        opening: Vector3::new(1.5, 0.0, 0.2),
        axis: Unit::new_normalize(Vector3::x()),
        length: 0.055,
        inner_radius: 0.025,
        outer_radius: 0.03,
    };
    let graph = graph_for(&m, 0, far, &q0);
    let result = search(&graph, &m.robot.chain, std::slice::from_ref(&q0), &m.search);
    match result.outcome {
        SearchOutcome::NoFeasibleView { best, violated } => {
            assert!(best.cost.hard > 0.0);
            assert!(
                violated.iter().any(|v| v == "axial_distance"),
                "{violated:?}"
            );
        }
        SearchOutcome::Feasible(_) => panic!("a target 1.5 m away is out of reach"),
    }
}

#[test]
fn search_results_are_identical_on_one_and_two_threads() {
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    let graph = graph_for(&m, 0, m.targets[0].known_target().expect("pose"), &q0);
    let settings = m.search.clone();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            search(&graph, &m.robot.chain, std::slice::from_ref(&q0), &settings).outcome
        })
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(2));
}

#[test]
fn refinement_never_worsens_the_lexicographic_cost() {
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    for mode in [RefineMode::Quality, RefineMode::Robust] {
        let settings = RefineSettings {
            mode,
            ..m.refine.clone()
        };
        for (i, task) in m.targets.iter().enumerate() {
            let graph = graph_for(&m, i, task.known_target().expect("pose"), &q0);
            let candidates = feasible(&m, &graph, &q0, &task.id);
            for c in candidates.iter().take(4) {
                let r = refine(&graph, &m.robot.chain, c, &settings);
                let rec = r.refinement.expect("refined");
                assert!(rec.after.hard <= rec.before.hard, "{}: {rec:?}", task.id);
                match mode {
                    RefineMode::Quality => assert!(!rec.before.better_than(&rec.after), "{rec:?}"),
                    RefineMode::Robust => {
                        assert!(rec.min_slack_after >= rec.min_slack_before, "{rec:?}")
                    }
                }
                // The refined state is still in C_obs by the observation model.
                let camera = camera_fk(&m.robot.chain, &r.candidate.q, &m.robot.tip_from_camera);
                assert!(
                    task.constraints
                        .contains(&observation_geometry(&camera, &graph.target))
                );
            }
        }
    }
}

#[test]
fn robust_refinement_strictly_increases_the_smallest_slack() {
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    let task = &m.targets[2];
    let graph = graph_for(&m, 2, task.known_target().expect("pose"), &q0);
    let candidates = feasible(&m, &graph, &q0, &task.id);
    let settings = RefineSettings {
        mode: RefineMode::Robust,
        ..m.refine.clone()
    };
    let r = refine(&graph, &m.robot.chain, &candidates[0], &settings);
    let rec = r.refinement.expect("refined");
    assert!(rec.min_slack_after > rec.min_slack_before + 1e-3, "{rec:?}");
}

#[test]
fn optional_clearance_and_acuity_terms_hold_at_the_candidates() {
    let m = mission("specs/inline_platform.yaml");
    let q0 = start(&m);
    let scene = cylrun::pipeline::mission_scene(&m);
    let world = std::sync::Arc::new(cylrun::pipeline::mission_world(&m, &scene).expect("world"));
    let task = &m.targets[0];
    let graph = Graph::for_task(
        &m,
        task,
        task.known_target().expect("pose"),
        &q0,
        Some(world),
    );
    assert!(graph.needs_frames());
    let candidates = feasible(&m, &graph, &q0, "the inline mission's pipe");
    let depth_max = task.constraints.bottom_depth_max_m.expect("acuity");
    // 615 px · 1.8 mm / 3 px.
    assert!((depth_max - 0.369).abs() < 1e-9);
    for c in &candidates {
        assert!(c.terms.clearance.expect("clearance term") >= 0.01 - 1e-12);
        // The acuity model: 3 px across the 1.8 mm gap, worst direction, and the ring seen;
        // that bounds the depth by f g / 3 (a plane's smallest stretch is at most f / Z).
        assert!(c.terms.gap_pixels.expect("acuity term") >= 3.0 - 1e-9);
        assert_eq!(c.terms.acuity_ring, Some(0.0));
        assert!(c.terms.bottom_depth.expect("acuity term") <= depth_max + 1e-12);
    }
}

#[test]
fn solve_prints_candidates_for_all_five_pipes() {
    let out = super::common::cylrun(&["solve", "specs/astm_bottom_given.yaml"]);
    let text = super::common::stdout(&out);
    assert_eq!(out.status.code(), Some(0), "{text}");
    for id in ["pipe_1", "pipe_2", "pipe_3", "pipe_4", "pipe_5"] {
        assert!(text.contains(&format!("{id}: feasible")), "{text}");
    }
    let json = super::common::cylrun(&[
        "solve",
        "specs/astm_bottom_given.yaml",
        "--target",
        "pipe_4",
        "--json",
    ]);
    let doc: serde_json::Value = serde_json::from_slice(&json.stdout).expect("json");
    assert_eq!(doc[0]["id"], "pipe_4");
    assert!(
        doc[0]["candidates"][0]["terms"]
            .as_array()
            .is_some_and(|t| t.len() >= 10)
    );
}

#[test]
fn a_target_the_local_seeds_miss_is_found_by_the_escalated_search() {
    // Configuration c027 of the Table I benchmark, seen from its start posture: none of the 48
    // seeds around q0 reaches the observation region, 256 more over the whole range do.
    let mut m = mission("specs/minimal.yaml");
    let q0 = [0.0, 0.8, -1.2, 0.0, 1.0, 0.0];
    let target = Target {
        opening: Vector3::new(0.6191, 0.1067, 0.2830),
        axis: Unit::new_normalize(Vector3::new(0.9679, -0.2075, 0.1417)),
        length: 0.055,
        inner_radius: 0.025,
        outer_radius: 0.03,
    };
    let solve = |m: &Mission| solve_target(m, &m.targets[0], target.clone(), &q0, None);

    m.search.escalation_seeds = 0;
    let once = solve(&m);
    assert!(
        matches!(once.outcome, Solved::NoFeasibleView { .. }),
        "the paper's search finds it"
    );
    assert!(!once.stats.escalated);
    assert_eq!(once.stats.seeds, 48);

    m.search.escalation_seeds = 256;
    let escalated = solve(&m);
    assert!(escalated.stats.escalated);
    assert_eq!(escalated.stats.seeds, 48 + 256);
    assert!(escalated.stats.evaluations > once.stats.evaluations);
    let Solved::Candidates(list) = escalated.outcome else {
        panic!("the escalated search finds no view");
    };
    let best = &list[0].candidate;
    assert_eq!(best.cost.hard, 0.0);
    let t = &best.terms;
    assert!(t.axis_error <= 0.15 && t.lateral_error <= 0.005, "{t:?}");
}

#[test]
fn robust_mode_ranks_by_the_slack_it_optimized() {
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    let settings = RefineSettings {
        mode: RefineMode::Robust,
        ..m.refine.clone()
    };
    let mut ranked = 0;
    for (i, task) in m.targets.iter().enumerate() {
        let graph = graph_for(&m, i, task.known_target().expect("pose"), &q0);
        let candidates = feasible(&m, &graph, &q0, &task.id);
        let refined = refine_all(&graph, &m.robot.chain, &candidates, &settings, 0.05);
        let keys: Vec<(f64, f64)> = refined
            .iter()
            .map(|r| (r.candidate.cost.hard, graph.min_slack(&r.candidate.terms)))
            .collect();
        for pair in keys.windows(2) {
            let ((h0, s0), (h1, s1)) = (pair[0], pair[1]);
            assert!(h0 < h1 || (h0 == h1 && s0 >= s1), "{}: {keys:?}", task.id);
        }
        ranked += keys.len();
    }
    assert!(ranked > 5, "{ranked}");
}

#[test]
fn quality_refinement_strictly_lowers_the_quality_cost_where_it_can() {
    // Pipe 3 faces the robot: the search's best state is near, not at, the quality optimum.
    let m = mission("specs/astm_bottom_given.yaml");
    let q0 = start(&m);
    let task = &m.targets[2];
    let graph = graph_for(&m, 2, task.known_target().expect("pose"), &q0);
    let candidates = feasible(&m, &graph, &q0, &task.id);
    let settings = RefineSettings {
        mode: RefineMode::Quality,
        ..m.refine.clone()
    };
    let rec = refine(&graph, &m.robot.chain, &candidates[0], &settings)
        .refinement
        .expect("refined");
    assert_eq!(rec.after.hard, 0.0, "{rec:?}");
    assert!(rec.accepted > 0, "{rec:?}");
    assert!(
        rec.after.quality < rec.before.quality * (1.0 - 1e-3),
        "{rec:?}"
    );
}
