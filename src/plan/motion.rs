//! Planning one motion: a straight segment first, then RRT-Connect, shortcuts and timing.

use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use serde::Serialize;

use super::{
    Checker, RrtFailure, RrtSettings, RrtStats, TimedWaypoint, rrt_connect, shortcut, time_path,
};
use crate::collision::{CollisionWorld, Contact};
use crate::platform::MotionLimits;
use crate::robot::Chain;
use crate::settings::PlannerSettings;

/// Why a goal could not be planned to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum PlanFailure {
    /// The start state is in collision.
    StartInCollision {
        /// What collides.
        contact: String,
    },
    /// The goal state is in collision.
    GoalInCollision {
        /// What collides.
        contact: String,
    },
    /// From the goal state, an obstacle stands between the camera and the opening.
    SightBlocked {
        /// The obstacle.
        obstacle: String,
    },
    /// No path within the iteration budget.
    NoPath {
        /// Iterations run.
        iterations: u32,
    },
    /// No path within the wall-clock budget.
    Timeout {
        /// Iterations run.
        iterations: u32,
    },
}

impl std::fmt::Display for PlanFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StartInCollision { contact } => write!(f, "start in collision: {contact}"),
            Self::GoalInCollision { contact } => write!(f, "goal in collision: {contact}"),
            Self::SightBlocked { obstacle } => write!(f, "line of sight blocked by {obstacle}"),
            Self::NoPath { iterations } => {
                write!(f, "no path after {iterations} RRT-Connect iterations")
            }
            Self::Timeout { iterations } => {
                write!(f, "planner time budget spent after {iterations} iterations")
            }
        }
    }
}

/// A collision-free timed path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlannedPath {
    /// Waypoints after smoothing, start first.
    pub waypoints: Vec<Vec<f64>>,
    /// Timed samples of the trajectory.
    pub trajectory: Vec<TimedWaypoint>,
    /// Whether the straight segment sufficed.
    pub straight: bool,
    /// RRT counters (zero for a straight segment).
    pub rrt: RrtStats,
    /// Collision checks made.
    pub checks: u64,
}

fn contact_text(c: &Contact) -> String {
    c.to_string()
}

/// Plans from `start` to `goal`; `attempt` varies the seed between candidates of one target.
///
/// # Errors
/// The [`PlanFailure`] that stopped planning.
pub fn plan_motion(
    chain: &Chain,
    world: &CollisionWorld,
    limits: &MotionLimits,
    start: &[f64],
    goal: &[f64],
    settings: &PlannerSettings,
    attempt: u64,
) -> Result<PlannedPath, PlanFailure> {
    let mut checker = Checker::new(chain, world, settings.resolution);
    if let Some(c) = checker.contact(start) {
        return Err(PlanFailure::StartInCollision {
            contact: contact_text(&c),
        });
    }
    if let Some(c) = checker.contact(goal) {
        return Err(PlanFailure::GoalInCollision {
            contact: contact_text(&c),
        });
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(
        settings.rng_seed ^ attempt.wrapping_mul(0x9e37_79b9_7f4a_7c15),
    );
    let (waypoints, straight, rrt) = if checker.edge_free(start, goal) {
        (
            vec![start.to_vec(), goal.to_vec()],
            true,
            RrtStats::default(),
        )
    } else {
        let rrt_settings = RrtSettings {
            step: settings.step,
            max_iterations: settings.max_iterations,
            time_budget_s: settings.time_budget_s,
        };
        let (result, stats) = rrt_connect(start, goal, &mut checker, &mut rng, &rrt_settings);
        match result {
            Ok(path) => (
                shortcut(path, &mut checker, &mut rng, settings.shortcut_attempts),
                false,
                stats,
            ),
            Err(RrtFailure::Iterations) => {
                return Err(PlanFailure::NoPath {
                    iterations: stats.iterations,
                });
            }
            Err(RrtFailure::Time) => {
                return Err(PlanFailure::Timeout {
                    iterations: stats.iterations,
                });
            }
        }
    };
    let scale = |v: &[f64]| v.iter().map(|x| x * limits.scaling).collect::<Vec<f64>>();
    let trajectory = time_path(
        &waypoints,
        &scale(&limits.velocity_rad_s),
        &scale(&limits.acceleration_rad_s2),
        settings.sample_period_s,
    );
    Ok(PlannedPath {
        waypoints,
        trajectory,
        straight,
        rrt,
        checks: checker.checks,
    })
}
