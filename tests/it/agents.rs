//! `cylrun agent` as a child process, and the runner binary run with a bound on its time.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use cylrun::dispatch::free_loopback_port;
use cylrun::report::Report;

use super::common::root;

/// A `cylrun agent` child process, killed on drop.
pub(super) struct AgentProcess {
    pub(super) child: Child,
    pub(super) endpoint: String,
}

impl Drop for AgentProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `cylrun agent` for the tabletop on a free TCP port (see [`spawn_agent_at`]).
pub(super) fn spawn_agent(extra: &[&str]) -> AgentProcess {
    let port = free_loopback_port().expect("port");
    spawn_agent_at(
        "robots/platforms/tabletop.yaml",
        &format!("tcp/127.0.0.1:{port}"),
        extra,
    )
}

/// Starts `cylrun agent --platform <platform> --listen <endpoint>` and waits (at most 10 s)
/// for its ready line.
pub(super) fn spawn_agent_at(platform: &str, endpoint: &str, extra: &[&str]) -> AgentProcess {
    let args = [&["--platform", platform, "--listen", endpoint], extra].concat();
    spawn_agent_with(&args, endpoint)
}

/// Starts `cylrun agent <args>`, reached at `endpoint` (its own or a router's), and waits (at
/// most 10 s) for its ready line.
pub(super) fn spawn_agent_with(args: &[&str], endpoint: &str) -> AgentProcess {
    let endpoint = endpoint.to_owned();
    let mut child = Command::new(env!("CARGO_BIN_EXE_cylrun"))
        .arg("agent")
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("agent starts");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let line = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("agent ready within 10 s");
    assert!(line.starts_with("agent ready"), "{line}");
    AgentProcess { child, endpoint }
}

/// Runs the binary, killing it if it takes longer than `limit`.
pub(super) fn run_bounded(args: &[&str], limit: Duration) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cylrun"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cylrun runs");
    let deadline = Instant::now() + limit;
    while child.try_wait().ok().flatten().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("cylrun {args:?} took longer than {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

pub(super) fn read_report(dir: &Path) -> Option<Report> {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).ok()?).ok()
}
