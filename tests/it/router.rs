//! The router deployment of the README, as written: a Zenoh router (Zenoh's own, opened in
//! `router` mode), the tabletop and A2 agents and two runners all `--connect` to it with the
//! default session settings, both missions at once.

use std::time::Duration;

use cylrun::dispatch::{free_loopback_port, open_router};

use super::agents::{read_report, run_bounded, spawn_agent_with};
use super::common::{assert_exit, scratch};

/// A Zenoh router on a free loopback port, and its endpoint.
pub(super) fn router() -> (zenoh::Session, String) {
    let endpoint = format!("tcp/127.0.0.1:{}", free_loopback_port().expect("port"));
    (open_router(&endpoint).expect("router"), endpoint)
}

#[test]
fn two_platforms_run_their_missions_at_once_through_one_router_by_default() {
    let (_router, endpoint) = router();
    let agent = |platform: &str, scene: &str| {
        spawn_agent_with(
            &[
                "--platform",
                &format!("robots/platforms/{platform}.yaml"),
                "--connect",
                &endpoint,
                "--camera-scene",
                scene,
                "--realtime",
                "0",
            ],
            &endpoint,
        )
    };
    let _tabletop = agent("tabletop", "specs/astm_bottom.yaml");
    let _a2 = agent("a2", "specs/astm_bottom_a2.yaml");
    // The fleet, as `cylrun agents` sees it through the router.
    let listed = run_bounded(
        &["agents", "--connect", &endpoint, "--json"],
        Duration::from_secs(30),
    );
    assert_exit(&listed, 0);
    let fleet: serde_json::Value = serde_json::from_slice(&listed.stdout).expect("json");
    let platforms: Vec<(&str, &str, bool)> = fleet
        .as_array()
        .expect("a list")
        .iter()
        .map(|a| {
            (
                a["platform"].as_str().expect("platform"),
                a["info"]["driver"].as_str().expect("driver"),
                a["info"]["busy"].as_bool().expect("busy"),
            )
        })
        .collect();
    assert_eq!(
        platforms,
        [("a2", "simulated", false), ("tabletop", "simulated", false)]
    );
    let table = run_bounded(&["agents", "--connect", &endpoint], Duration::from_secs(30));
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("tabletop       simulated  1        idle"),
        "{text}"
    );
    let runs: Vec<_> = ["specs/astm_bottom.yaml", "specs/astm_bottom_a2.yaml"]
        .into_iter()
        .enumerate()
        .map(|(i, spec)| {
            let (endpoint, out) = (endpoint.clone(), scratch(&format!("router-{i}")));
            std::thread::spawn(move || {
                let dir = out.display().to_string();
                let args = [spec, "--connect", &endpoint, "--out", &dir];
                (run_bounded(&args, Duration::from_secs(300)), out)
            })
        })
        .collect();
    for run in runs {
        let (output, out) = run.join().expect("runner");
        assert_exit(&output, 0);
        let report = read_report(&out).expect("report");
        assert_eq!(report.summary.succeeded, 5, "{}", report.mission);
    }
}

/// `cylrun bench-fleet … --json`: the summary.
fn bench_fleet(args: &[&str]) -> serde_json::Value {
    let out = run_bounded(
        &[&["bench-fleet", "--json"], args].concat(),
        Duration::from_secs(120),
    );
    assert_exit(&out, 0);
    serde_json::from_slice(&out.stdout).expect("json")
}

#[test]
fn the_fleet_bench_accounts_for_every_plan_and_a_restarted_agent_loses_at_most_one() {
    let count = |r: &serde_json::Value, field: &str| r[field].as_u64().expect(field);
    // Runners own their arms: every plan executes.
    let owned = bench_fleet(&["--agents", "3", "--runners", "2", "--plans", "15"]);
    assert_eq!(count(&owned, "sent"), 30);
    assert_eq!(count(&owned, "succeeded"), 30, "{owned}");
    // Agent 0 stops half-way and comes back: only a plan in flight at that moment fails.
    let restarted = bench_fleet(&[
        "--agents",
        "2",
        "--runners",
        "2",
        "--plans",
        "20",
        "--restart",
    ]);
    assert_eq!(count(&restarted, "restarts"), 1);
    assert_eq!(count(&restarted, "sent"), 40);
    assert!(count(&restarted, "failed") <= 1, "{restarted}");
    assert_eq!(
        count(&restarted, "succeeded") + count(&restarted, "failed"),
        40
    );
    // More runners than arms: contention shows as busy or refused, nothing is lost.
    let shared = bench_fleet(&["--agents", "1", "--runners", "3", "--plans", "10"]);
    let answered = ["succeeded", "busy", "refused"].map(|f| count(&shared, f));
    assert_eq!(answered.iter().sum::<u64>(), 30, "{shared}");
    assert_eq!(count(&shared, "failed"), 0);
}

#[test]
fn a_router_without_agents_lists_none_after_the_whole_wait() {
    let (_router, endpoint) = router();
    let started = std::time::Instant::now();
    let out = run_bounded(
        &["agents", "--connect", &endpoint, "--timeout", "0.8"],
        Duration::from_secs(30),
    );
    assert_exit(&out, 0);
    assert_eq!(String::from_utf8_lossy(&out.stdout), "no live agents\n");
    // An empty answer is asked again until the timeout is spent, not believed at once.
    assert!(started.elapsed() >= Duration::from_millis(800));
}
