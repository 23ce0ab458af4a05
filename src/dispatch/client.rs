//! The runner side over Zenoh: wait for the agent's liveliness token, send each plan as an
//! `execute` query with a timeout, retry with the same plan id, ask the agent what became of the
//! plan when no attempt was answered, and fail the dispatch when the token disappears during
//! execution.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use zenoh::Wait;
use zenoh::pubsub::Subscriber;
use zenoh::sample::SampleKind;
use zenoh::session::Session;

use super::capture::{CaptureRequest, CaptureResult};
use super::messages::{
    ExecutionResult, JointState, PROTOCOL_VERSION, Plan, PlanState, PlanStatus, StatusRequest,
};
use super::runner::{DispatchFailure, Executor};
use super::transport::Keys;

/// Timeouts and retries of the runner.
#[derive(Clone, Debug, PartialEq)]
pub struct ClientSettings {
    /// How long to wait for the agent's token.
    pub connect_timeout: Duration,
    /// Added to each plan's duration for the query timeout.
    pub query_timeout: Duration,
    /// Retries of a query without an answer.
    pub retries: u32,
}

/// Plans to a remote (or embedded) agent over Zenoh.
pub struct ZenohExecutor {
    session: Session,
    keys: Keys,
    settings: ClientSettings,
    alive: Arc<AtomicBool>,
    _watch: Subscriber<()>,
    /// Where the session connects, for messages.
    endpoints: String,
}

impl ZenohExecutor {
    /// Waits for the agent's liveliness token, then returns an executor.
    ///
    /// # Errors
    /// A [`DispatchFailure`] naming the key waited for and the endpoints when no agent answers.
    pub fn connect(
        session: Session,
        keys: Keys,
        settings: ClientSettings,
        endpoints: &[String],
    ) -> Result<Self, DispatchFailure> {
        let endpoints = if endpoints.is_empty() {
            "(no endpoints)".to_owned()
        } else {
            endpoints.join(", ")
        };
        let alive = Arc::new(AtomicBool::new(false));
        let flag = alive.clone();
        let watch = session
            .liveliness()
            .declare_subscriber(keys.agent())
            .history(true)
            .callback(move |sample| flag.store(sample.kind() == SampleKind::Put, Ordering::SeqCst))
            .wait()
            .map_err(|e| DispatchFailure {
                message: format!("cannot watch {}: {e}", keys.agent()),
            })?;
        let deadline = Instant::now() + settings.connect_timeout;
        while !alive.load(Ordering::SeqCst) {
            if Instant::now() >= deadline {
                return Err(DispatchFailure {
                    message: format!(
                        "no platform agent: waited {:.1} s for the liveliness token `{}` on {endpoints}",
                        settings.connect_timeout.as_secs_f64(),
                        keys.agent()
                    ),
                });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(Self {
            session,
            keys,
            settings,
            alive,
            _watch: watch,
            endpoints,
        })
    }

    /// Waits up to `timeout` for the agent's liveliness token (an agent that went away and came
    /// back is usable again: its new token is seen).
    ///
    /// # Errors
    /// A [`DispatchFailure`] naming the token when it is not back in time.
    pub fn wait_alive(&self, timeout: Duration) -> Result<(), DispatchFailure> {
        let deadline = Instant::now() + timeout;
        while !self.alive.load(Ordering::SeqCst) {
            if Instant::now() >= deadline {
                return Err(self.lost());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(())
    }

    /// Asks the agent to stop the running plan (within one control period of its driver).
    ///
    /// # Errors
    /// A [`DispatchFailure`] with Zenoh's message.
    pub fn cancel(&self) -> Result<(), DispatchFailure> {
        self.session
            .put(self.keys.cancel(), "cancel")
            .wait()
            .map_err(|e| DispatchFailure {
                message: format!("cannot publish cancel: {e}"),
            })
    }

    fn lost(&self) -> DispatchFailure {
        DispatchFailure {
            message: format!(
                "the agent's liveliness token `{}` disappeared (agent gone or unreachable on {})",
                self.keys.agent(),
                self.endpoints
            ),
        }
    }

    /// One query attempt: `Ok(Some)` with the answer, `Ok(None)` when it timed out.
    fn attempt<T: serde::de::DeserializeOwned>(
        &self,
        key: &str,
        body: &[u8],
        timeout: Duration,
    ) -> Result<Option<T>, DispatchFailure> {
        let replies = self
            .session
            .get(key)
            .payload(body.to_vec())
            .timeout(timeout)
            .wait()
            .map_err(|e| DispatchFailure {
                message: format!("query {key}: {e}"),
            })?;
        loop {
            if !self.alive.load(Ordering::SeqCst) {
                return Err(self.lost());
            }
            match replies.recv_timeout(Duration::from_millis(50)) {
                Ok(Some(reply)) => {
                    return match reply.result() {
                        Ok(sample) => {
                            let bytes = sample.payload().to_bytes();
                            let mut json = serde_json::Deserializer::from_slice(&bytes);
                            serde_path_to_error::deserialize(&mut json)
                                .map(Some)
                                .map_err(|e| DispatchFailure {
                                    message: format!(
                                        "unreadable answer from {key} at `{}`: {}",
                                        e.path(),
                                        e.inner()
                                    ),
                                })
                        }
                        // Zenoh answers a query that timed out with this error reply: no
                        // answer, to be retried like a channel that closed unanswered.
                        Err(err) if err.payload().to_bytes().as_ref() == b"Timeout" => Ok(None),
                        Err(err) => Err(DispatchFailure {
                            message: format!(
                                "{key} answered an error: {}",
                                String::from_utf8_lossy(&err.payload().to_bytes())
                            ),
                        }),
                    };
                }
                Ok(None) => {}
                // The channel closes when the query is finalized: the timeout passed unanswered.
                Err(_) => return Ok(None),
            }
        }
    }
}

impl ZenohExecutor {
    /// Sends `request` to `key` and waits up to `timeout` per attempt, retrying the same
    /// request (the agent's idempotency makes that safe); `None` when no attempt was answered.
    fn request<Request: serde::Serialize, Reply: serde::de::DeserializeOwned>(
        &self,
        key: &str,
        request: &Request,
        timeout: Duration,
    ) -> Result<Option<Reply>, DispatchFailure> {
        if !self.alive.load(Ordering::SeqCst) {
            return Err(self.lost());
        }
        let body = serde_json::to_vec(request).map_err(|e| DispatchFailure {
            message: e.to_string(),
        })?;
        for _ in 0..=self.settings.retries {
            if let Some(reply) = self.attempt(key, &body, timeout)? {
                return Ok(Some(reply));
            }
        }
        Ok(None)
    }
}

impl Executor for ZenohExecutor {
    fn capture(&mut self, request: &CaptureRequest) -> Result<CaptureResult, DispatchFailure> {
        let key = self.keys.capture();
        self.request(&key, request, self.settings.query_timeout)?
            .ok_or_else(|| DispatchFailure {
                message: format!(
                    "no answer from `{key}` in {} attempts",
                    self.settings.retries + 1
                ),
            })
    }

    fn state(&mut self) -> Result<JointState, DispatchFailure> {
        let key = self.keys.state();
        let request = serde_json::json!({ "protocol": super::PROTOCOL_VERSION });
        self.request(&key, &request, self.settings.query_timeout)?
            .ok_or_else(|| DispatchFailure {
                message: format!(
                    "no answer from `{key}` in {} attempts",
                    self.settings.retries + 1
                ),
            })
    }

    fn execute(&mut self, plan: &Plan) -> Result<ExecutionResult, DispatchFailure> {
        let duration =
            Duration::try_from_secs_f64(plan.duration_s()).map_err(|e| DispatchFailure {
                message: format!("plan {} has no usable duration: {e}", plan.plan_id),
            })?;
        let timeout = duration.saturating_add(self.settings.query_timeout);
        let key = self.keys.execute();
        if let Some(result) = self.request(&key, plan, timeout)? {
            return Ok(result);
        }
        let unanswered = format!(
            "no answer from `{key}` in {} attempts (timeout {:.1} s each; plan {})",
            self.settings.retries + 1,
            timeout.as_secs_f64(),
            plan.plan_id
        );
        self.settle(plan, &unanswered)
    }
}

impl ZenohExecutor {
    /// After every `execute` attempt went unanswered, asks the agent what became of the plan
    /// (the answer may have been lost while the arm moved): a finished plan's stored result is
    /// the answer; a plan still executing is cancelled; either way the failure says whether the
    /// arm may have moved.
    fn settle(&self, plan: &Plan, unanswered: &str) -> Result<ExecutionResult, DispatchFailure> {
        let request = StatusRequest {
            protocol: PROTOCOL_VERSION,
            plan_id: plan.plan_id.clone(),
        };
        let fail = |why: String| {
            Err(DispatchFailure {
                message: format!("{unanswered}; {why}"),
            })
        };
        let status: PlanStatus =
            match self.request(&self.keys.status(), &request, self.settings.query_timeout) {
                Ok(Some(status)) => status,
                Ok(None) => {
                    return fail("its status went unanswered too: the arm may have moved".into());
                }
                Err(e) => {
                    return fail(format!(
                        "its status query failed ({e}): the arm may have moved"
                    ));
                }
            };
        if status.plan_id != plan.plan_id {
            return fail(format!(
                "the status answered plan `{}`: the arm may have moved",
                status.plan_id
            ));
        }
        match (status.state, status.result) {
            (PlanState::Finished, Some(result)) => {
                tracing::warn!(
                    "{unanswered}; the agent says it finished ({:?}): its stored result is used",
                    result.status
                );
                Ok(result)
            }
            (PlanState::Executing, _) => {
                let cancel = match self.cancel() {
                    Ok(()) => "cancel sent".to_owned(),
                    Err(e) => format!("cancel failed: {e}"),
                };
                fail(format!("the agent is still executing it: {cancel}"))
            }
            (PlanState::Finished, None) | (PlanState::Unknown, _) => fail(format!(
                "the agent has no result for it: nothing moved (the arm is at {:?})",
                status.measured_rad
            )),
        }
    }
}
