//! The agent's core, independent of the transport: check every plan, refuse a second
//! concurrent one, execute each plan id once (a retry gets the stored result), cancel.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::capture::{CaptureRequest, CaptureResult, CaptureStatus};
use super::check::PlatformInfo;
use super::check::check_plan;
use super::driver::Driver;
use super::messages::{
    ExecutionResult, ExecutionStatus, JointState, PROTOCOL_VERSION, Plan, now_unix_s,
};

/// One platform's agent logic.
pub struct AgentCore {
    driver: Mutex<Box<dyn Driver>>,
    info: PlatformInfo,
    busy: AtomicBool,
    cancel: Arc<AtomicBool>,
    done: Mutex<HashMap<String, ExecutionResult>>,
}

impl AgentCore {
    /// An agent around a driver.
    pub fn new(driver: Box<dyn Driver>) -> Self {
        let info = driver.info().clone();
        Self {
            driver: Mutex::new(driver),
            info,
            busy: AtomicBool::new(false),
            cancel: Arc::new(AtomicBool::new(false)),
            done: Mutex::new(HashMap::new()),
        }
    }

    /// The platform served.
    pub fn info(&self) -> &PlatformInfo {
        &self.info
    }

    /// The arm's measured state (waits for a running plan to finish).
    pub fn state(&self) -> Vec<f64> {
        self.driver.lock().map(|d| d.state()).unwrap_or_default()
    }

    /// Asks the running plan to stop at its next waypoint.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    fn reply(&self, plan_id: &str, status: ExecutionStatus, message: String) -> ExecutionResult {
        let now = now_unix_s();
        ExecutionResult {
            protocol: PROTOCOL_VERSION,
            plan_id: plan_id.to_owned(),
            status,
            message: Some(message),
            measured_final_rad: self.state_if_idle(),
            stopped_at_waypoint: None,
            started_unix_s: now,
            finished_unix_s: now,
            tracking: Default::default(),
            replayed: false,
        }
    }

    fn state_if_idle(&self) -> Vec<f64> {
        self.driver
            .try_lock()
            .map(|d| d.state())
            .unwrap_or_default()
    }

    /// Captures an image at the current state (refused while a plan executes).
    pub fn capture(&self, request: &CaptureRequest) -> CaptureResult {
        if self.busy.load(Ordering::SeqCst) {
            return CaptureResult::refused(
                &request.request_id,
                CaptureStatus::Busy,
                "a plan is executing".to_owned(),
                Vec::new(),
            );
        }
        let Ok(mut driver) = self.driver.lock() else {
            return CaptureResult::refused(
                &request.request_id,
                CaptureStatus::Unavailable,
                "driver poisoned".to_owned(),
                Vec::new(),
            );
        };
        match driver.capture() {
            Ok(capture) => CaptureResult::captured(&request.request_id, &capture),
            Err(error) => CaptureResult::refused(
                &request.request_id,
                CaptureStatus::Unavailable,
                error.to_string(),
                driver.state(),
            ),
        }
    }

    /// Handles one plan: replay a stored result, refuse when busy or invalid, else execute.
    pub fn handle(&self, plan: &Plan, publish: &mut dyn FnMut(JointState)) -> ExecutionResult {
        if let Some(stored) = self
            .done
            .lock()
            .ok()
            .and_then(|d| d.get(&plan.plan_id).cloned())
        {
            return ExecutionResult {
                replayed: true,
                ..stored
            };
        }
        if self.busy.swap(true, Ordering::SeqCst) {
            return self.reply(
                &plan.plan_id,
                ExecutionStatus::Busy,
                "another plan is executing; one plan at a time".to_owned(),
            );
        }
        let result = self.execute_exclusive(plan, publish);
        self.busy.store(false, Ordering::SeqCst);
        result
    }

    fn execute_exclusive(
        &self,
        plan: &Plan,
        publish: &mut dyn FnMut(JointState),
    ) -> ExecutionResult {
        let Ok(mut driver) = self.driver.lock() else {
            return self.reply(
                &plan.plan_id,
                ExecutionStatus::Failed,
                "driver poisoned".to_owned(),
            );
        };
        if let Err(refusal) = check_plan(plan, &self.info, &driver.state(), now_unix_s()) {
            drop(driver);
            return self.reply(&plan.plan_id, ExecutionStatus::Refused, refusal.to_string());
        }
        self.cancel.store(false, Ordering::SeqCst);
        let cancel = self.cancel.clone();
        let result = driver.execute(plan, publish, &|| cancel.load(Ordering::SeqCst));
        if let Ok(mut done) = self.done.lock() {
            done.insert(plan.plan_id.clone(), result.clone());
        }
        result
    }
}
