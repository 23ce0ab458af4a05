//! How a runner reaches its platform: an agent embedded in this process on loopback (the
//! default; still a real Zenoh session), or a `cylrun agent` at the mission's or the command
//! line's endpoints.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use super::agent::AgentCore;
use super::capture::{CaptureRequest, CaptureResult};
use super::client::{ClientSettings, ZenohExecutor};
use super::driver::Driver;
use super::messages::{ExecutionResult, JointState, Plan};
use super::runner::{DispatchFailure, Executor};
use super::serve::AgentServer;
use super::transport::{Endpoints, Keys, TransportError, free_loopback_port, open};
use crate::settings::{DispatchMode, DispatchSettings};

/// Command-line overrides of a mission's dispatch section.
#[derive(Clone, Debug, Default)]
pub struct DispatchOverrides {
    /// Connect to these endpoints (a running `cylrun agent`) instead.
    pub connect: Vec<String>,
    /// A Zenoh configuration file for the runner's session.
    pub zenoh_config: Option<PathBuf>,
}

/// A connected executor, with the embedded agent it talks to (kept alive for the run).
pub struct Link {
    /// The executor.
    pub executor: ZenohExecutor,
    /// The embedded agent, when there is one.
    pub agent: Option<AgentServer>,
    /// A line for people: how dispatch goes.
    pub description: String,
}

impl Executor for Link {
    fn execute(&mut self, plan: &Plan) -> Result<ExecutionResult, DispatchFailure> {
        self.executor.execute(plan)
    }

    fn capture(&mut self, request: &CaptureRequest) -> Result<CaptureResult, DispatchFailure> {
        self.executor.capture(request)
    }

    fn state(&mut self) -> Result<JointState, DispatchFailure> {
        self.executor.state()
    }
}

/// Why the runner could not reach its platform.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// A remote platform without endpoints.
    #[error("`dispatch.mode: zenoh` needs endpoints: list them in the spec or pass --connect")]
    NoEndpoints,
    /// No loopback port for the embedded agent.
    #[error("no free loopback port for the embedded agent: {0}")]
    NoPort(#[from] std::io::Error),
    /// A session could not be opened or a key declared.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// No agent answered (its liveliness token never appeared).
    #[error(transparent)]
    NoAgent(#[from] DispatchFailure),
}

/// Connects a runner for `platform` under `settings`: to a remote agent when the settings or
/// `overrides` name endpoints, else to an agent started here around `embedded()`.
///
/// # Errors
/// [`ConnectError`]; the command line exits with code 3.
pub fn connect(
    settings: &DispatchSettings,
    platform: &str,
    overrides: &DispatchOverrides,
    embedded: impl FnOnce() -> Box<dyn Driver>,
) -> Result<Link, ConnectError> {
    let d = settings;
    let keys = Keys::new(&d.key_prefix, platform);
    let client = ClientSettings {
        connect_timeout: Duration::from_secs_f64(d.connect_timeout_s),
        query_timeout: Duration::from_secs_f64(d.query_timeout_s),
        retries: d.retries,
    };
    let remote = !overrides.connect.is_empty() || d.mode == DispatchMode::Zenoh;
    let config_file = overrides
        .zenoh_config
        .clone()
        .or_else(|| d.zenoh_config.clone());
    if remote {
        let connect = if overrides.connect.is_empty() {
            d.endpoints.clone()
        } else {
            overrides.connect.clone()
        };
        if connect.is_empty() && config_file.is_none() {
            return Err(ConnectError::NoEndpoints);
        }
        let session = open(&Endpoints {
            listen: Vec::new(),
            connect: connect.clone(),
            config_file,
        })?;
        let executor = ZenohExecutor::connect(session, keys, client, &connect)?;
        return Ok(Link {
            executor,
            agent: None,
            description: format!("dispatch: Zenoh to {}", connect.join(", ")),
        });
    }
    let core = Arc::new(AgentCore::new(embedded()));
    let endpoint = format!("tcp/127.0.0.1:{}", free_loopback_port()?);
    let agent_session = open(&Endpoints {
        listen: vec![endpoint.clone()],
        connect: Vec::new(),
        config_file: None,
    })?;
    let agent = AgentServer::start(agent_session, core, &d.key_prefix)?;
    let session = open(&Endpoints {
        listen: Vec::new(),
        connect: vec![endpoint.clone()],
        config_file,
    })?;
    let executor = ZenohExecutor::connect(session, keys, client, std::slice::from_ref(&endpoint))?;
    Ok(Link {
        executor,
        agent: Some(agent),
        description: format!("dispatch: embedded simulated agent over Zenoh on {endpoint}"),
    })
}
