//! Know the fleet: which platforms have a live agent (their liveliness tokens), and what each
//! says of itself (`info`).

use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::session::Session;

use super::messages::AgentInfo;
use super::transport::{Keys, TransportError};

/// One live agent, as `cylrun agents` lists it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct AgentListing {
    /// The platform, from the token's key.
    pub platform: String,
    /// What the agent said of itself.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub info: Option<AgentInfo>,
    /// Why it said nothing (no answer, denied, unreadable).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The agents alive under `prefix` seen from `session`, sorted by platform; each is asked for
/// its `info`, waiting up to `timeout` per query.
///
/// A session just opened may not have its routes yet (a router's gossip takes a moment on a
/// loaded machine), and a query sent before then comes back empty at once. So an empty
/// answer is asked again, every [`RETRY`], until `timeout` is spent: "no live agents" is said
/// only after the whole wait.
///
/// # Errors
/// [`TransportError`] when the liveliness query cannot be sent.
pub fn list_agents(
    session: &Session,
    prefix: &str,
    timeout: Duration,
) -> Result<Vec<AgentListing>, TransportError> {
    let deadline = Instant::now() + timeout;
    let mut platforms = live_platforms(session, prefix, timeout)?;
    while platforms.is_empty() {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            break;
        }
        std::thread::sleep(RETRY.min(left));
        let left = deadline.saturating_duration_since(Instant::now());
        platforms = live_platforms(session, prefix, left.max(RETRY))?;
    }
    Ok(platforms
        .into_iter()
        .map(|platform| {
            let key = Keys::new(prefix, &platform).info();
            match ask(session, &key, timeout) {
                Ok(info) => AgentListing {
                    platform,
                    info: Some(info),
                    error: None,
                },
                Err(silence) => AgentListing {
                    platform,
                    info: None,
                    error: Some(silence.to_string()),
                },
            }
        })
        .collect())
}

/// How long an empty liveliness answer waits before it is asked again.
const RETRY: Duration = Duration::from_millis(100);

/// The platforms whose agent tokens answer one liveliness query, sorted.
fn live_platforms(
    session: &Session,
    prefix: &str,
    timeout: Duration,
) -> Result<Vec<String>, TransportError> {
    let tokens = format!("{}/*/agent", prefix.trim_matches('/'));
    let replies = session
        .liveliness()
        .get(&tokens)
        .timeout(timeout)
        .wait()
        .map_err(|e| TransportError::Declare {
            key: tokens.clone(),
            reason: e.to_string(),
        })?;
    let mut platforms: Vec<String> = Vec::new();
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result()
            && let Some(platform) = sample.key_expr().as_str().split('/').rev().nth(1)
            && !platforms.iter().any(|p| p == platform)
        {
            platforms.push(platform.to_owned());
        }
    }
    platforms.sort();
    Ok(platforms)
}

/// Why an agent said nothing of itself.
#[derive(Debug, thiserror::Error)]
enum Silence {
    /// The query could not be sent.
    #[error("cannot query `{key}`: {reason}")]
    Query { key: String, reason: String },
    /// No answer in time (an agent before `info`, or one that is stuck).
    #[error("no answer from `{key}` in {seconds:.1} s")]
    NoAnswer { key: String, seconds: f64 },
    /// An error reply (e.g. denied by an ACL on the way).
    #[error("`{key}` answered an error: {message}")]
    Error { key: String, message: String },
    /// Not an [`AgentInfo`].
    #[error("unreadable answer from `{key}`: {reason}")]
    Unreadable { key: String, reason: String },
}

/// One `info` query: the first answer, or why there was none.
fn ask(session: &Session, key: &str, timeout: Duration) -> Result<AgentInfo, Silence> {
    let key = key.to_owned();
    let replies = match session.get(&key).timeout(timeout).wait() {
        Ok(replies) => replies,
        Err(e) => {
            let reason = e.to_string();
            return Err(Silence::Query { key, reason });
        }
    };
    let Ok(reply) = replies.recv() else {
        let seconds = timeout.as_secs_f64();
        return Err(Silence::NoAnswer { key, seconds });
    };
    match reply.result() {
        Ok(sample) => serde_json::from_slice(&sample.payload().to_bytes()).map_err(|e| {
            let reason = e.to_string();
            Silence::Unreadable { key, reason }
        }),
        Err(err) => {
            let message = String::from_utf8_lossy(&err.payload().to_bytes()).into_owned();
            Err(Silence::Error { key, message })
        }
    }
}
