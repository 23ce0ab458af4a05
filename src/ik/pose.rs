//! Damped least-squares pose IK with random restarts, for the baselines.

use std::time::Instant;

use nalgebra::{Matrix6, Vector3, Vector6};
use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;
use serde::Serialize;

use crate::robot::{Chain, Iso, fk_frames, jacobian};

/// IK settings.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSettings {
    /// Random restarts after the first attempt from the seed.
    pub restarts: u32,
    /// Wall-clock budget, s: a safety net that makes results depend on the machine's speed;
    /// off by default, so the restart count is the only limit and results are reproducible.
    pub time_budget_s: Option<f64>,
    /// Position tolerance, m; rotation tolerance, rad, is the same number.
    pub tolerance: f64,
    /// Iterations per attempt.
    pub iterations: u32,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            restarts: 80,
            time_budget_s: None,
            tolerance: 1e-5,
            iterations: 100,
        }
    }
}

/// The result of an IK solve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IkResult {
    /// Joint values of the best attempt.
    pub q: Vec<f64>,
    /// Its position error, m.
    pub position_error: f64,
    /// Its rotation error, rad.
    pub rotation_error: f64,
    /// Whether both are within tolerance.
    pub converged: bool,
    /// Attempts made (1 + restarts used).
    pub attempts: u32,
}

/// The 6-D error `[p* − p; log(R* Rᵀ)]` of the frame at `pose` toward `goal`.
fn pose_error(pose: &Iso, goal: &Iso) -> Vector6<f64> {
    let dp = goal.translation.vector - pose.translation.vector;
    let dr = (goal.rotation * pose.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn split(e: &Vector6<f64>) -> (f64, f64) {
    (
        Vector3::new(e[0], e[1], e[2]).norm(),
        Vector3::new(e[3], e[4], e[5]).norm(),
    )
}

/// One damped-least-squares descent from `q`; returns the final state and its error.
fn descend(
    chain: &Chain,
    last_from_frame: &Iso,
    goal: &Iso,
    q: &mut [f64],
    s: &IkSettings,
) -> Vector6<f64> {
    let n = chain.dof();
    let mut frames = vec![Iso::identity(); n + 1];
    let mut columns = vec![Vector6::zeros(); n];
    let pose_at = |q: &[f64], frames: &mut [Iso]| {
        fk_frames(chain, q, frames);
        frames[n] * last_from_frame
    };
    let mut pose = pose_at(q, &mut frames);
    let mut error = pose_error(&pose, goal);
    let mut lambda = 1e-3;
    let mut trial = q.to_vec();
    for _ in 0..s.iterations {
        let (dp, dr) = split(&error);
        if dp < s.tolerance && dr < s.tolerance {
            break;
        }
        jacobian(chain, &frames, &pose.translation.vector, &mut columns);
        // Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e: a 6 × 6 solve whatever the number of joints.
        let mut jjt = Matrix6::from_diagonal_element(lambda * lambda);
        for c in &columns {
            jjt += c * c.transpose();
        }
        let Some(y) = jjt.cholesky().map(|ch| ch.solve(&error)) else {
            lambda *= 10.0;
            continue;
        };
        for ((t, v), c) in trial.iter_mut().zip(q.iter()).zip(&columns) {
            *t = v + c.dot(&y);
        }
        chain.clamp(&mut trial);
        let trial_pose = pose_at(&trial, &mut frames);
        let trial_error = pose_error(&trial_pose, goal);
        if trial_error.norm() < error.norm() {
            q.copy_from_slice(&trial);
            pose = trial_pose;
            error = trial_error;
            lambda = (lambda * 0.5).max(1e-6);
        } else {
            if lambda >= 1.0 {
                // Stalled (typically pinned at a joint limit): a restart is a better use of time.
                break;
            }
            lambda = (lambda * 4.0).min(1.0);
            // Restore the frames of the current state for the next Jacobian.
            pose = pose_at(q, &mut frames);
        }
    }
    error
}

/// Solves for joint values that put the frame `last_from_frame` (fixed to the last link) at
/// `goal`, first from `seed`, then from seeded random restarts within the joint limits.
pub fn solve_pose(
    chain: &Chain,
    last_from_frame: &Iso,
    goal: &Iso,
    seed: &[f64],
    settings: &IkSettings,
    rng: &mut Xoshiro256PlusPlus,
) -> IkResult {
    let started = Instant::now();
    let mut best: Option<IkResult> = None;
    for attempt in 0..=settings.restarts {
        let mut q: Vec<f64> = if attempt == 0 {
            seed.to_vec()
        } else {
            chain
                .joints
                .iter()
                .map(|j| rng.random_range(j.lower..=j.upper))
                .collect()
        };
        chain.clamp(&mut q);
        let error = descend(chain, last_from_frame, goal, &mut q, settings);
        let (dp, dr) = split(&error);
        let converged = dp < settings.tolerance && dr < settings.tolerance;
        let result = IkResult {
            q,
            position_error: dp,
            rotation_error: dr,
            converged,
            attempts: attempt + 1,
        };
        let better = best
            .as_ref()
            .is_none_or(|b| dp + dr < b.position_error + b.rotation_error);
        if better {
            best = Some(result);
        }
        let out_of_time = settings
            .time_budget_s
            .is_some_and(|budget| started.elapsed().as_secs_f64() > budget);
        if converged || out_of_time {
            break;
        }
    }
    let mut best = best.unwrap_or(IkResult {
        q: seed.to_vec(),
        position_error: f64::INFINITY,
        rotation_error: f64::INFINITY,
        converged: false,
        attempts: 0,
    });
    best.attempts = best.attempts.max(1);
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn piper() -> Chain {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/robots/piper/piper.urdf"
        ))
        .unwrap_or_default();
        crate::robot::chain_from_str(&text, "base_link", "link6").expect("piper")
    }

    #[test]
    fn solves_random_reachable_poses_from_a_fixed_seed() {
        let chain = piper();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let settings = IkSettings {
            time_budget_s: Some(1.0),
            ..IkSettings::default()
        };
        let seed = vec![0.0, 1.2, -1.0, 0.0, 0.5, 0.0];
        let n = 100;
        let mut solved = 0;
        for _ in 0..n {
            let q: Vec<f64> = chain
                .joints
                .iter()
                .map(|j| rng.random_range(j.lower..=j.upper))
                .collect();
            let goal = crate::robot::fk_tip(&chain, &q);
            let r = solve_pose(&chain, &Iso::identity(), &goal, &seed, &settings, &mut rng);
            if r.converged {
                solved += 1;
                let reached = crate::robot::fk_tip(&chain, &r.q);
                assert!((reached.translation.vector - goal.translation.vector).norm() < 1e-5);
                assert!(chain.first_out_of_limits(&r.q).is_none());
            }
        }
        assert!(solved >= 99, "solved {solved}/{n}");
    }
}
