//! How the main job reaches its platform: the embedded simulated agent on loopback (default),
//! or a `cylrun agent` at the mission's (or the command line's) endpoints.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use crate::dispatch::{
    AgentCore, AgentServer, ClientSettings, Endpoints, Keys, ZenohExecutor, free_loopback_port,
    open,
};
use crate::mission::Mission;
use crate::pipeline::platform_info;
use crate::sim::{SimCamera, SimulatedArm, TrackingModel};
use crate::spec::DispatchMode;

/// Command-line overrides of the mission's dispatch section.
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
    pub _agent: Option<AgentServer>,
    /// A line for people: how dispatch goes.
    pub description: String,
}

/// Connects the runner: starts the embedded agent when the mission says so.
///
/// # Errors
/// A message for people; the caller exits with code 3.
pub fn connect(mission: &Mission, overrides: &DispatchOverrides) -> Result<Link, String> {
    let d = &mission.dispatch;
    let keys = Keys::new(&d.key_prefix, &mission.platform.name);
    let settings = ClientSettings {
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
            return Err(
                "`dispatch.mode: zenoh` needs endpoints: list them in the spec or pass --connect"
                    .to_owned(),
            );
        }
        let session = open(&Endpoints {
            listen: Vec::new(),
            connect: connect.clone(),
            config_file,
        })?;
        let executor =
            ZenohExecutor::connect(session, keys, settings, &connect).map_err(|f| f.message)?;
        return Ok(Link {
            executor,
            _agent: None,
            description: format!("dispatch: Zenoh to {}", connect.join(", ")),
        });
    }
    let arm = SimulatedArm::new(
        platform_info(mission),
        mission.start.clone(),
        TrackingModel::from_spec(&mission.execution, mission.robot.chain.dof()),
    )
    .with_camera(SimCamera::for_mission(mission));
    let core = Arc::new(AgentCore::new(Box::new(arm)));
    let port = free_loopback_port()
        .map_err(|e| format!("no free loopback port for the embedded agent: {e}"))?;
    let endpoint = format!("tcp/127.0.0.1:{port}");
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
    let executor = ZenohExecutor::connect(session, keys, settings, std::slice::from_ref(&endpoint))
        .map_err(|f| f.message)?;
    Ok(Link {
        executor,
        _agent: Some(agent),
        description: format!("dispatch: embedded simulated agent over Zenoh on {endpoint}"),
    })
}
