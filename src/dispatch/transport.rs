//! Zenoh sessions and key expressions of the cylrun protocol.
//!
//! Under a prefix (default `cylrun`) each platform has, in the manner of a ROS 2 driver:
//!
//! | key | kind | payload |
//! |---|---|---|
//! | `<prefix>/<platform>/execute` | queryable | request [`Plan`](super::Plan), reply [`ExecutionResult`](super::ExecutionResult) |
//! | `<prefix>/<platform>/joint_states` | publication | [`JointState`](super::JointState) while moving |
//! | `<prefix>/<platform>/cancel` | subscription | any payload: stop within a control period |
//! | `<prefix>/<platform>/agent` | liveliness token | present while the agent serves |
//! | `<prefix>/<platform>/capture` | queryable | request [`CaptureRequest`](super::CaptureRequest), reply [`CaptureResult`](super::CaptureResult) |
//! | `<prefix>/<platform>/state` | queryable | any request, reply [`JointState`](super::JointState): the arm now |
//! | `<prefix>/<platform>/info` | queryable | any request, reply [`AgentInfo`](super::AgentInfo): platform, driver, busy |
//! | `<prefix>/<platform>/status` | queryable | request [`StatusRequest`](super::StatusRequest), reply [`PlanStatus`](super::PlanStatus) |
//!
//! Payloads are JSON (UTF-8). Without a Zenoh configuration file, sessions are peers with
//! multicast scouting off and gossip scouting on, as rmw_zenoh sets up ROS 2 nodes: a session
//! only finds what it is connected to, directly (an agent) or through a router, and it learns
//! the routes the router knows by gossip (without gossip, a peer behind a router never sees the
//! agents connected to it).

use zenoh::{Config, Session, Wait};

/// The key expressions of one platform.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    prefix: String,
    platform: String,
}

impl Keys {
    /// Keys for `platform` under `prefix`.
    pub fn new(prefix: &str, platform: &str) -> Self {
        Self {
            prefix: prefix.trim_matches('/').to_owned(),
            platform: platform.to_owned(),
        }
    }

    fn key(&self, leaf: &str) -> String {
        format!("{}/{}/{leaf}", self.prefix, self.platform)
    }

    /// The execute queryable.
    pub fn execute(&self) -> String {
        self.key("execute")
    }

    /// The joint-state publication.
    pub fn joint_states(&self) -> String {
        self.key("joint_states")
    }

    /// The cancel subscription.
    pub fn cancel(&self) -> String {
        self.key("cancel")
    }

    /// The agent's liveliness token.
    pub fn agent(&self) -> String {
        self.key("agent")
    }

    /// The capture queryable.
    pub fn capture(&self) -> String {
        self.key("capture")
    }

    /// Query: the arm's measured joint state now (a [`super::JointState`]).
    pub fn state(&self) -> String {
        self.key("state")
    }

    /// Query: what the agent says of itself (a [`super::AgentInfo`]).
    pub fn info(&self) -> String {
        self.key("info")
    }

    /// Query: what became of a plan (a [`super::PlanStatus`]).
    pub fn status(&self) -> String {
        self.key("status")
    }
}

/// Where a session listens and connects, and an optional Zenoh configuration file (JSON5) for
/// everything else: authentication, TLS, access control.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Endpoints {
    /// Endpoints to listen on, e.g. `tcp/0.0.0.0:7447`.
    pub listen: Vec<String>,
    /// Endpoints to connect to, e.g. `tcp/192.168.1.20:7447`.
    pub connect: Vec<String>,
    /// A Zenoh configuration file.
    pub config_file: Option<std::path::PathBuf>,
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).unwrap_or_else(|_| "[]".to_owned())
}

/// A Zenoh session that cannot be configured or opened, or a key that cannot be declared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TransportError {
    /// The configuration file cannot be read or parsed.
    #[error("Zenoh configuration `{}`: {reason}", path.display())]
    ConfigFile {
        /// The file.
        path: std::path::PathBuf,
        /// Zenoh's message.
        reason: String,
    },
    /// A configuration value was rejected.
    #[error("{what}: {reason}")]
    ConfigValue {
        /// Which value.
        what: String,
        /// Zenoh's message.
        reason: String,
    },
    /// The session could not be opened (e.g. an endpoint cannot be bound).
    #[error("cannot open a Zenoh session: {reason}")]
    Open {
        /// Zenoh's message.
        reason: String,
    },
    /// A publisher, subscriber or queryable could not be declared.
    #[error("declare {key}: {reason}")]
    Declare {
        /// The key expression.
        key: String,
        /// Zenoh's message.
        reason: String,
    },
    /// The liveliness token could not be declared.
    #[error("declare the liveliness token {key}: {reason}")]
    Token {
        /// The key expression.
        key: String,
        /// Zenoh's message.
        reason: String,
    },
}

fn value_error<E: std::fmt::Display>(what: String) -> impl FnOnce(E) -> TransportError {
    move |e| TransportError::ConfigValue {
        what,
        reason: e.to_string(),
    }
}

/// The session configuration for `endpoints`.
///
/// # Errors
/// [`TransportError`] when the configuration file cannot be read or a value is rejected.
pub fn session_config(endpoints: &Endpoints) -> Result<Config, TransportError> {
    let mut config = match &endpoints.config_file {
        Some(path) => Config::from_file(path).map_err(|e| TransportError::ConfigFile {
            path: path.clone(),
            reason: e.to_string(),
        })?,
        None => {
            let mut c = Config::default();
            for (key, value) in [
                ("mode", "\"peer\""),
                ("scouting/multicast/enabled", "false"),
                ("scouting/gossip/enabled", "true"),
            ] {
                c.insert_json5(key, value)
                    .map_err(value_error(format!("Zenoh configuration {key}")))?;
            }
            c
        }
    };
    if !endpoints.listen.is_empty() {
        config
            .insert_json5("listen/endpoints", &json_list(&endpoints.listen))
            .map_err(value_error("listen endpoints".to_owned()))?;
    }
    if !endpoints.connect.is_empty() {
        config
            .insert_json5("connect/endpoints", &json_list(&endpoints.connect))
            .map_err(value_error("connect endpoints".to_owned()))?;
    }
    Ok(config)
}

/// Opens a session.
///
/// # Errors
/// [`TransportError`], e.g. when an endpoint cannot be bound.
pub fn open(endpoints: &Endpoints) -> Result<Session, TransportError> {
    let config = session_config(endpoints)?;
    zenoh::open(config)
        .wait()
        .map_err(|e| TransportError::Open {
            reason: e.to_string(),
        })
}

/// Opens a Zenoh router (Zenoh's own routing, in this process) listening on `endpoint`, with
/// multicast scouting off: the rendezvous of `cylrun bench-fleet` and of tests.
///
/// # Errors
/// [`TransportError`] when the endpoint cannot be bound.
pub fn open_router(endpoint: &str) -> Result<Session, TransportError> {
    let mut config = Config::default();
    for (key, value) in [
        ("mode", "\"router\"".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("listen/endpoints", json_list(&[endpoint.to_owned()])),
    ] {
        config
            .insert_json5(key, &value)
            .map_err(value_error(format!("router configuration {key}")))?;
    }
    zenoh::open(config)
        .wait()
        .map_err(|e| TransportError::Open {
            reason: e.to_string(),
        })
}

/// A free TCP port on loopback (bound and released; for the embedded agent).
///
/// # Errors
/// The OS error when no port can be bound.
pub fn free_loopback_port() -> std::io::Result<u16> {
    let listener = std::net::TcpListener::bind(("127.0.0.1", 0))?;
    Ok(listener.local_addr()?.port())
}
