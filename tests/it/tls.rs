//! TLS as shipped (`robots/zenoh/agent_tls.json5`, `runner_tls.json5`), with certificate
//! authorities made for the test: the main job verifies 5/5 over `tls/`, and a runner whose
//! certificate another CA signed, or that has none, never sees the agent.

use std::path::{Path, PathBuf};
use std::time::Duration;

use cylrun::dispatch::free_loopback_port;
use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair};

use super::agents::{read_report, run_bounded, spawn_agent_at};
use super::common::{assert_exit, root, scratch, stderr};

/// A certificate authority: its certificate (PEM) and what it signs with.
struct Authority {
    pem: String,
    issuer: Issuer<'static, KeyPair>,
}

fn authority(name: &str) -> Authority {
    let mut params = CertificateParams::new(Vec::<String>::new()).expect("params");
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params.distinguished_name.push(DnType::CommonName, name);
    let key = KeyPair::generate().expect("key");
    let pem = params.self_signed(&key).expect("self-signed").pem();
    Authority {
        pem,
        issuer: Issuer::new(params, key),
    }
}

/// Writes `<stem>-cert.pem` and `<stem>-key.pem`: a leaf for `names`, signed by `ca`.
fn leaf(dir: &Path, stem: &str, names: &[&str], ca: &Authority) {
    let names: Vec<String> = names.iter().map(|n| (*n).to_owned()).collect();
    let mut params = CertificateParams::new(names).expect("params");
    params.distinguished_name.push(DnType::CommonName, stem);
    let key = KeyPair::generate().expect("key");
    let cert = params.signed_by(&key, &ca.issuer).expect("signed");
    std::fs::write(dir.join(format!("{stem}-cert.pem")), cert.pem()).expect("write");
    std::fs::write(dir.join(format!("{stem}-key.pem")), key.serialize_pem()).expect("write");
}

/// A shipped configuration with its certificate paths moved to `dir` (and the runner's
/// certificate swapped for `runner_stem`'s).
fn config(dir: &Path, shipped: &str, runner_stem: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("robots/zenoh").join(shipped)).expect("read");
    assert!(
        text.contains("robots/zenoh/ca.pem"),
        "{shipped} names the CA"
    );
    let moved = text
        .replace("robots/zenoh/", &format!("{}/", dir.display()))
        .replace("runner-", &format!("{runner_stem}-"));
    let path = dir.join(format!("{runner_stem}-{shipped}"));
    std::fs::write(&path, moved).expect("write");
    path
}

#[test]
fn the_main_job_runs_over_mutual_tls_and_a_foreign_certificate_is_refused() {
    let dir = scratch("tls-pki");
    std::fs::create_dir_all(&dir).expect("dir");
    let lab = authority("cylrun test lab CA");
    let rogue = authority("somebody else's CA");
    std::fs::write(dir.join("ca.pem"), &lab.pem).expect("write");
    leaf(&dir, "robot", &["localhost", "127.0.0.1"], &lab);
    leaf(&dir, "runner", &["runner"], &lab);
    leaf(&dir, "intruder", &["runner"], &rogue);
    let port = free_loopback_port().expect("port");
    let endpoint = format!("tls/127.0.0.1:{port}");
    let agent_config = config(&dir, "agent_tls.json5", "runner");
    let agent = spawn_agent_at(
        "robots/platforms/tabletop.yaml",
        &endpoint,
        &[
            "--realtime",
            "0",
            "--camera-scene",
            "specs/astm_bottom.yaml",
            "--zenoh-config",
            &agent_config.display().to_string(),
        ],
    );
    let run_with = |runner_config: &Path, out: &Path| {
        run_bounded(
            &[
                "specs/astm_bottom.yaml",
                "--connect",
                &agent.endpoint,
                "--zenoh-config",
                &runner_config.display().to_string(),
                "--out",
                &out.display().to_string(),
            ],
            Duration::from_secs(180),
        )
    };
    let run_as = |stem: &str, out: &Path| run_with(&config(&dir, "runner_tls.json5", stem), out);
    let out = scratch("tls-runner");
    let runner = run_as("runner", &out);
    assert_exit(&runner, 0);
    let report = read_report(&out).expect("report");
    assert_eq!(
        report.summary.succeeded, 5,
        "the main job verifies over TLS"
    );
    // A certificate from another CA: the handshake fails, no agent is ever seen.
    let intruder = run_as("intruder", &scratch("tls-intruder"));
    // No certificate at all: it trusts the robot, the robot does not trust it.
    let bare = dir.join("bare.json5");
    std::fs::write(
        &bare,
        format!(
            r#"{{ mode: "peer", scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }},
                 transport: {{ link: {{ tls: {{ root_ca_certificate: "{}" }} }} }} }}"#,
            dir.join("ca.pem").display()
        ),
    )
    .expect("write");
    let anonymous = run_with(&bare, &scratch("tls-anonymous"));
    for refused in [intruder, anonymous] {
        assert_exit(&refused, 3);
        assert!(
            stderr(&refused).contains("no platform agent"),
            "{}",
            stderr(&refused)
        );
    }
}
