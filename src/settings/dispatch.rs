//! Settings of how plans reach the platform agent.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::problem::{ProblemKind, Problems};

/// Dispatch mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DispatchMode {
    /// The simulated agent runs in this process, reached over Zenoh on loopback.
    #[default]
    Embedded,
    /// A remote `cylrun agent`, reached over Zenoh.
    Zenoh,
}

/// Dispatch settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DispatchSettings {
    /// Embedded simulated agent, or a remote one.
    pub mode: DispatchMode,
    /// Zenoh endpoints to connect to (mode `zenoh`).
    pub endpoints: Vec<String>,
    /// Prefix of every key expression.
    pub key_prefix: String,
    /// Zenoh configuration file (JSON5), resolved against the spec's folder.
    pub zenoh_config: Option<PathBuf>,
    /// How long to wait for the agent's liveliness token, s.
    pub connect_timeout_s: f64,
    /// Timeout of one execute query beyond the plan's duration, s.
    pub query_timeout_s: f64,
    /// Retries of a timed-out execute query (same plan id).
    pub retries: u32,
}

impl Default for DispatchSettings {
    fn default() -> Self {
        Self {
            mode: DispatchMode::Embedded,
            endpoints: Vec::new(),
            key_prefix: "cylrun".to_owned(),
            zenoh_config: None,
            connect_timeout_s: 5.0,
            query_timeout_s: 5.0,
            retries: 2,
        }
    }
}

impl DispatchSettings {
    /// Every setting that cannot work.
    pub fn validate(&self) -> Problems {
        let mut p = Problems::default();
        p.positive(
            "connect_timeout_s",
            self.connect_timeout_s,
            "the connect timeout",
        );
        p.positive("query_timeout_s", self.query_timeout_s, "the query timeout");
        let prefix = &self.key_prefix;
        if prefix.trim_matches('/').is_empty() || prefix.contains(['*', '$', '#', '?']) {
            p.push(
                ProblemKind::OutOfRange,
                "key_prefix",
                format!("`{prefix}` is not a usable key prefix"),
                "a key expression prefix such as `cylrun` or `lab/cylrun`",
            );
        }
        p
    }
}
