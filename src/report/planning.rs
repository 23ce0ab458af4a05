//! What planning made of each candidate, as the report records it.

use serde::{Deserialize, Serialize};

use crate::plan::{PlanFailure, PlannedPath};

/// How planning to one candidate ended (serialized as the strings of the report contract).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A collision-free timed path was found.
    Planned,
    /// The start state is in collision.
    StartInCollision,
    /// The goal state is in collision.
    GoalInCollision,
    /// From the goal, an obstacle stands between the camera and the opening.
    SightBlocked,
    /// No path within the iteration budget.
    NoPath,
    /// The wall-clock safety net fired.
    Timeout,
    /// Not tried: a better-ranked candidate planned.
    NotTried,
}

impl PlanStatus {
    /// The status of a planning failure.
    pub fn of(failure: &PlanFailure) -> Self {
        match failure {
            PlanFailure::StartInCollision { .. } => Self::StartInCollision,
            PlanFailure::GoalInCollision { .. } => Self::GoalInCollision,
            PlanFailure::SightBlocked { .. } => Self::SightBlocked,
            PlanFailure::NoPath { .. } => Self::NoPath,
            PlanFailure::Timeout { .. } => Self::Timeout,
        }
    }

    /// The name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Self::Planned => "planned",
            Self::StartInCollision => "start_in_collision",
            Self::GoalInCollision => "goal_in_collision",
            Self::SightBlocked => "sight_blocked",
            Self::NoPath => "no_path",
            Self::Timeout => "timeout",
            Self::NotTried => "not_tried",
        }
    }
}

impl std::fmt::Display for PlanStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What happened when a candidate was planned to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlanningRecord {
    /// How it ended.
    pub status: PlanStatus,
    /// The failure with its details, when it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<PlanFailure>,
    /// The failure in words, when it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Whether the straight joint-space segment was free.
    #[serde(default)]
    pub straight: bool,
    /// RRT-Connect iterations.
    #[serde(default)]
    pub iterations: u32,
    /// RRT-Connect tree nodes.
    #[serde(default)]
    pub nodes: usize,
    /// Collision checks.
    #[serde(default)]
    pub checks: u64,
    /// Waypoints of the path (before timing).
    #[serde(default)]
    pub waypoints: usize,
    /// Wall time, s.
    #[serde(default)]
    pub planning_s: f64,
}

impl PlanningRecord {
    /// The record of one planning attempt that took `seconds`.
    pub fn of(result: &Result<PlannedPath, PlanFailure>, seconds: f64) -> Self {
        match result {
            Ok(path) => Self {
                status: PlanStatus::Planned,
                straight: path.straight,
                iterations: path.rrt.iterations,
                nodes: path.rrt.nodes,
                checks: path.checks,
                waypoints: path.waypoints.len(),
                planning_s: seconds,
                ..Self::not_tried()
            },
            Err(failure) => Self {
                status: PlanStatus::of(failure),
                reason: Some(failure.to_string()),
                failure: Some(failure.clone()),
                planning_s: seconds,
                ..Self::not_tried()
            },
        }
    }

    /// A candidate not tried because a better-ranked one planned.
    pub fn not_tried() -> Self {
        Self {
            status: PlanStatus::NotTried,
            failure: None,
            reason: None,
            straight: false,
            iterations: 0,
            nodes: 0,
            checks: 0,
            waypoints: 0,
            planning_s: 0.0,
        }
    }
}
