//! Motion between the stages: a timed path becomes a plan message, goes to the platform, and
//! comes back as a motion record with the measured state.

use crate::dispatch::{
    DispatchFailure, ExecutionStatus, PROTOCOL_VERSION, Plan, check_execution, now_unix_s,
};
use crate::mission::Mission;
use crate::plan::{PlannedPath, plan_motion};
use crate::report::MotionReport;

use super::run::Runner;

impl Runner<'_> {
    /// The plan message for `path`, with the run's next plan id.
    pub(super) fn next_plan(&mut self, target_id: &str, path: &PlannedPath) -> Plan {
        self.plans += 1;
        let id = format!("{}-{:02}-{target_id}", self.run_id, self.plans);
        plan_message(self.mission, id, target_id, path)
    }

    /// Sends a plan and turns the answer into a motion record, or the dispatch failure.
    pub(super) fn dispatch(
        &mut self,
        rank: usize,
        plan: &Plan,
    ) -> Result<MotionReport, DispatchFailure> {
        let result = self.executor.execute(plan)?;
        check_execution(plan, &result, &self.mission.robot.chain).map_err(|e| DispatchFailure {
            message: format!(
                "the platform's answer to plan {} is unusable: {e}",
                plan.plan_id
            ),
        })?;
        Ok(MotionReport {
            rank,
            plan_id: plan.plan_id.clone(),
            goal_joints_rad: plan.expected_final_rad.clone(),
            achieved_joints_rad: result.measured_final_rad.clone(),
            trajectory: plan.waypoints.clone(),
            duration_s: plan.duration_s(),
            status: result.status,
            message: result.message.clone(),
            tracking: result.tracking,
            replayed: result.replayed,
        })
    }

    /// Plans and executes a move to a posture (the survey, a capture posture); `None` when it
    /// could not be planned (a dispatch failure is a motion with an empty achieved state).
    pub(super) fn move_to(
        &mut self,
        name: &str,
        goal: &[f64],
        measured: &[f64],
        attempt: u64,
    ) -> Option<MotionReport> {
        let chain = &self.mission.robot.chain;
        let mut current = measured.to_vec();
        chain.clamp(&mut current);
        let limits = &self.mission.platform.limits;
        let path = plan_motion(
            chain,
            &self.world,
            limits,
            &current,
            goal,
            &self.planner,
            attempt,
        )
        .ok()?;
        let plan = self.next_plan(name, &path);
        match self.dispatch(0, &plan) {
            Ok(m) => Some(m),
            Err(failure) => Some(MotionReport {
                rank: 0,
                plan_id: plan.plan_id.clone(),
                goal_joints_rad: goal.to_vec(),
                achieved_joints_rad: Vec::new(),
                trajectory: plan.waypoints,
                duration_s: 0.0,
                status: ExecutionStatus::Failed,
                message: Some(failure.message),
                tracking: Default::default(),
                replayed: false,
            }),
        }
    }
}

/// A plan message for a timed path.
pub fn plan_message(
    mission: &Mission,
    plan_id: String,
    target_id: &str,
    path: &PlannedPath,
) -> Plan {
    let last = path
        .trajectory
        .last()
        .map(|w| w.joints_rad.clone())
        .unwrap_or_default();
    Plan {
        protocol: PROTOCOL_VERSION,
        plan_id,
        mission: mission.name.clone(),
        target_id: target_id.to_owned(),
        platform: mission.platform.name.clone(),
        joint_names: mission.robot.chain.joint_names(),
        created_unix_s: now_unix_s(),
        waypoints: path.trajectory.clone(),
        expected_final_rad: last,
    }
}
