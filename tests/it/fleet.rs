//! Missions that span platforms: both platforms at once through one router, one report with a
//! section per platform, and a platform that is missing or lost failing only its own targets.

use std::path::Path;
use std::time::{Duration, Instant};

use cylrun::dispatch::free_loopback_port;
use cylrun::report::{FleetReport, Outcome, Report};

use super::agents::{read_report, run_bounded, spawn_agent_at, spawn_agent_with};
use super::common::{assert_exit, cylrun, scratch, stderr};
use super::router::router;

fn read_fleet_report(dir: &Path) -> FleetReport {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    serde_json::from_str(&text).expect("a report with a section per platform")
}

fn outcomes(report: &Report) -> Vec<Outcome> {
    report.targets.iter().map(|t| t.outcome).collect()
}

#[test]
fn the_shipped_two_platform_mission_runs_both_at_once_through_a_router_with_a_section_each() {
    let (_router, endpoint) = router();
    let agent = |platform: &str| {
        spawn_agent_with(
            &[
                "--platform",
                &format!("robots/platforms/{platform}.yaml"),
                "--connect",
                &endpoint,
                "--camera-scene",
                "specs/astm_fleet.yaml",
                "--realtime",
                "0",
            ],
            &endpoint,
        )
    };
    let (_tabletop, _a2) = (agent("tabletop"), agent("a2"));
    let out = scratch("fleet-router");
    let dir = out.display().to_string();
    let run = run_bounded(
        &[
            "specs/astm_fleet.yaml",
            "--connect",
            &endpoint,
            "--out",
            &dir,
        ],
        Duration::from_secs(300),
    );
    assert_exit(&run, 0);
    let report = read_fleet_report(&out);
    assert!(report.complete);
    assert_eq!(report.mission, "astm_fleet");
    let platforms: Vec<&str> = report
        .platforms
        .iter()
        .map(|p| p.platform.as_str())
        .collect();
    assert_eq!(platforms, ["tabletop", "a2"]);
    assert_eq!((report.summary.targets, report.summary.succeeded), (10, 10));
    for section in &report.platforms {
        assert_eq!(outcomes(&section.report), [Outcome::Success; 5]);
        assert_eq!(section.report.platform, section.platform);
        assert_eq!(
            section.report.run_id,
            format!("{}-{}", report.run_id, section.platform)
        );
        assert!(section.dispatch.contains(&endpoint), "{}", section.dispatch);
        // The section is the platform's own report, as written in its folder with its page.
        let own = read_report(&out.join(&section.folder)).expect("the platform's report");
        assert_eq!(own, section.report);
        assert!(out.join(&section.folder).join("report.html").is_file());
    }
    let ids: Vec<&str> = report.platforms[1]
        .report
        .targets
        .iter()
        .map(|t| t.id.as_str())
        .collect();
    assert_eq!(ids, ["pipe_1", "pipe_2", "pipe_3", "pipe_4", "pipe_5"]);
    let page = std::fs::read_to_string(out.join("report.html")).expect("index page");
    assert!(page.contains("href=\"a2/report.html\""), "{page}");
    assert!(page.contains("10 of 10 targets verified"), "{page}");
}

#[test]
fn a_platform_without_an_agent_fails_its_own_targets_and_no_other_s() {
    let tabletop = spawn_agent_at(
        "robots/platforms/tabletop.yaml",
        &format!("tcp/127.0.0.1:{}", free_loopback_port().expect("port")),
        &["--realtime", "0"],
    );
    let out = scratch("fleet-missing");
    let dir = out.display().to_string();
    let spec = "tests/fixtures/missions/fleet_given.yaml";
    let run = run_bounded(
        &[spec, "--connect", &tabletop.endpoint, "--out", &dir],
        Duration::from_secs(120),
    );
    assert_exit(&run, 3);
    assert!(stderr(&run).contains("a2: unreachable"), "{}", stderr(&run));
    let report = read_fleet_report(&out);
    assert!(report.complete);
    let (table, a2) = (&report.platforms[0].report, &report.platforms[1].report);
    assert_eq!(outcomes(table), [Outcome::Success; 2]);
    assert_eq!(outcomes(a2), [Outcome::DispatchFailed; 2]);
    assert!(
        report.platforms[1]
            .dispatch
            .starts_with("unreachable: no platform agent")
    );
    let failure = a2.targets[0].reason.as_deref().unwrap_or_default();
    assert!(failure.contains("never reached"), "{failure}");
    assert_eq!(
        report.summary.outcomes.get(&Outcome::DispatchFailed),
        Some(&2)
    );
}

#[test]
fn a_platform_lost_mid_run_fails_its_remaining_targets_and_keeps_what_it_did() {
    let port = || format!("tcp/127.0.0.1:{}", free_loopback_port().expect("port"));
    let tabletop = spawn_agent_at(
        "robots/platforms/tabletop.yaml",
        &port(),
        &["--realtime", "0"],
    );
    // The A2 moves in real time, so it is still busy when it is lost.
    let mut a2 = spawn_agent_at("robots/platforms/a2.yaml", &port(), &["--realtime", "1"]);
    let out = scratch("fleet-lost");
    let spec = "tests/fixtures/missions/fleet_given.yaml";
    let args: Vec<String> = [
        spec,
        "--connect",
        &tabletop.endpoint,
        "--connect",
        &a2.endpoint,
    ]
    .iter()
    .map(|s| (*s).to_owned())
    .chain(["--out".to_owned(), out.display().to_string()])
    .collect();
    let runner = std::thread::spawn(move || {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        run_bounded(&args, Duration::from_secs(180))
    });
    let deadline = Instant::now() + Duration::from_secs(120);
    while read_report(&out.join("a2")).is_none_or(|r| r.targets.is_empty()) {
        assert!(Instant::now() < deadline, "the A2 never finished a target");
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = a2.child.kill();
    let run = runner.join().expect("runner");
    assert_exit(&run, 3);
    let report = read_fleet_report(&out);
    assert!(report.complete);
    assert_eq!(outcomes(&report.platforms[0].report), [Outcome::Success; 2]);
    assert_eq!(
        outcomes(&report.platforms[1].report),
        [Outcome::Success, Outcome::DispatchFailed]
    );
}

#[test]
fn commands_of_one_platform_refuse_a_mission_that_spans_platforms() {
    let out = cylrun(&["solve", "specs/astm_fleet.yaml"]);
    assert_exit(&out, 2);
    let message = stderr(&out);
    assert!(
        message.contains("takes a mission of one platform; this one spans")
            && message.contains("a2"),
        "{message}"
    );
}
