//! The `dispatch:` section: how plans reach the platform agent.

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::settings::{DispatchMode, DispatchSettings};

/// How plans reach the platform agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DispatchSpec {
    /// `embedded` starts the simulated agent in-process (still over Zenoh on loopback);
    /// `zenoh` talks to a `cylrun agent` at `endpoints`.
    pub mode: DispatchMode,
    /// Zenoh endpoints to connect to, e.g. `tcp/192.168.1.20:7447` (mode `zenoh`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub endpoints: Vec<String>,
    /// Prefix of every key expression (`<prefix>/<platform>/execute`, ...).
    pub key_prefix: String,
    /// Zenoh configuration file (JSON5) passed through: authentication, TLS, ACL.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zenoh_config: Option<PathBuf>,
    /// How long to wait for the agent's liveliness token, in seconds.
    pub connect_timeout_s: f64,
    /// Timeout of one execute query beyond the plan's duration, in seconds.
    pub query_timeout_s: f64,
    /// Retries of a timed-out execute query (same plan id, so the agent executes once).
    pub retries: u32,
}

impl Default for DispatchSpec {
    fn default() -> Self {
        let d = DispatchSettings::default();
        Self {
            mode: d.mode,
            endpoints: d.endpoints,
            key_prefix: d.key_prefix,
            zenoh_config: d.zenoh_config,
            connect_timeout_s: d.connect_timeout_s,
            query_timeout_s: d.query_timeout_s,
            retries: d.retries,
        }
    }
}
