//! Time parameterization: each straight segment follows a trapezoidal velocity profile in a
//! path parameter s ∈ [0, 1], synchronized across joints, from rest to rest.
//!
//! For a segment `Δq` and joint limits `v_j`, `a_j` (already scaled), the parameter's limits
//! are `V = min_j v_j/|Δq_j|` and `A = min_j a_j/|Δq_j|`, so every joint is within its limits.
//! Its duration is `2√(1/A)` when the segment is too short to reach `V`, else `1/V + V/A`.

use serde::{Deserialize, Serialize};

/// One sample of a timed trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TimedWaypoint {
    /// Time from the start of the trajectory, s.
    pub t_s: f64,
    /// Joint values, rad, in the plan's joint order.
    pub joints_rad: Vec<f64>,
}

/// The duration of one rest-to-rest segment and the parameter at time `t`.
struct Profile {
    velocity: f64,
    acceleration: f64,
    duration: f64,
    ramp: f64,
}

impl Profile {
    fn new(delta: &[f64], velocity: &[f64], acceleration: &[f64]) -> Self {
        let limit = |limits: &[f64]| {
            delta
                .iter()
                .zip(limits)
                .filter(|(d, _)| d.abs() > 1e-12)
                .map(|(d, l)| l / d.abs())
                .fold(f64::INFINITY, f64::min)
        };
        let (v, a) = (limit(velocity), limit(acceleration));
        if !v.is_finite() || !a.is_finite() {
            return Self {
                velocity: 0.0,
                acceleration: 0.0,
                duration: 0.0,
                ramp: 0.0,
            };
        }
        if 1.0 <= v * v / a {
            let ramp = (1.0 / a).sqrt();
            Self {
                velocity: a * ramp,
                acceleration: a,
                duration: 2.0 * ramp,
                ramp,
            }
        } else {
            Self {
                velocity: v,
                acceleration: a,
                duration: 1.0 / v + v / a,
                ramp: v / a,
            }
        }
    }

    fn s(&self, t: f64) -> f64 {
        if self.duration <= 0.0 {
            return 1.0;
        }
        let t = t.clamp(0.0, self.duration);
        let (a, v, r) = (self.acceleration, self.velocity, self.ramp);
        if t <= r {
            0.5 * a * t * t
        } else if t <= self.duration - r {
            0.5 * a * r * r + v * (t - r)
        } else {
            let left = self.duration - t;
            1.0 - 0.5 * a * left * left
        }
    }
}

/// Times a path: rest-to-rest trapezoids per segment, sampled every `period` seconds plus each
/// segment's end.
pub fn time_path(
    path: &[Vec<f64>],
    velocity: &[f64],
    acceleration: &[f64],
    period: f64,
) -> Vec<TimedWaypoint> {
    let Some(first) = path.first() else {
        return Vec::new();
    };
    let mut out = vec![TimedWaypoint {
        t_s: 0.0,
        joints_rad: first.clone(),
    }];
    let mut clock = 0.0;
    for pair in path.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let delta: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
        let profile = Profile::new(&delta, velocity, acceleration);
        if profile.duration <= 0.0 {
            continue;
        }
        let steps = (profile.duration / period).ceil().max(1.0) as usize;
        for k in 1..=steps {
            let t = profile.duration * k as f64 / steps as f64;
            let s = profile.s(t);
            out.push(TimedWaypoint {
                t_s: clock + t,
                joints_rad: a.iter().zip(&delta).map(|(x, d)| x + d * s).collect(),
            });
        }
        clock += profile.duration;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_segment_cruises_at_the_velocity_limit() {
        // 2 rad at 1 rad/s, 2 rad/s²: ramp 0.5 s, cruise 1.5 s, total 2.5 s.
        let t = time_path(&[vec![0.0], vec![2.0]], &[1.0], &[2.0], 0.01);
        let last = t.last().expect("samples");
        assert!((last.t_s - 2.5).abs() < 1e-9);
        assert!((last.joints_rad[0] - 2.0).abs() < 1e-12);
        let peak = t
            .windows(2)
            .map(|w| (w[1].joints_rad[0] - w[0].joints_rad[0]) / (w[1].t_s - w[0].t_s))
            .fold(0.0, f64::max);
        assert!(peak <= 1.0 + 1e-9 && peak > 0.99, "{peak}");
    }

    #[test]
    fn joints_are_synchronized_and_each_within_its_limits() {
        let velocity = [1.0, 0.5];
        let t = time_path(
            &[vec![0.0, 0.0], vec![1.0, 1.0]],
            &velocity,
            &[4.0, 4.0],
            0.02,
        );
        for w in t.windows(2) {
            let dt = w[1].t_s - w[0].t_s;
            for (j, limit) in velocity.iter().enumerate() {
                let v = (w[1].joints_rad[j] - w[0].joints_rad[j]).abs() / dt;
                assert!(v <= limit + 1e-9);
            }
            // Synchronized: both joints share the path parameter.
            assert!((w[1].joints_rad[0] - w[1].joints_rad[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn a_short_segment_is_triangular() {
        // 0.01 rad at 1 rad/s, 1 rad/s²: never reaches 1 rad/s; 2·√0.01 = 0.2 s.
        let t = time_path(&[vec![0.0], vec![0.01]], &[1.0], &[1.0], 0.001);
        assert!((t.last().map_or(0.0, |w| w.t_s) - 0.2).abs() < 1e-9);
    }
}
