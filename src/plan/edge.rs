//! Checking states and straight joint-space edges for collision, at a resolution bounded by
//! the largest Cartesian displacement of any robot point.

use crate::collision::{CollisionWorld, Contact};
use crate::robot::{Chain, Iso};

/// A collision checker with its scratch frames (one per thread).
pub struct Checker<'a> {
    /// The chain.
    pub chain: &'a Chain,
    /// The world.
    pub world: &'a CollisionWorld,
    /// Largest displacement of any robot point between two checks along an edge, m.
    pub resolution: f64,
    frames: Vec<Iso>,
    point: Vec<f64>,
    /// States checked so far.
    pub checks: u64,
}

impl<'a> Checker<'a> {
    /// A checker.
    pub fn new(chain: &'a Chain, world: &'a CollisionWorld, resolution: f64) -> Self {
        Self {
            chain,
            world,
            resolution,
            frames: vec![Iso::identity(); chain.dof() + 1],
            point: vec![0.0; chain.dof()],
            checks: 0,
        }
    }

    /// The contact at `q`, if any.
    pub fn contact(&mut self, q: &[f64]) -> Option<Contact> {
        self.checks += 1;
        self.world.contact(self.chain, q, &mut self.frames)
    }

    /// Whether `q` is collision-free.
    pub fn free(&mut self, q: &[f64]) -> bool {
        self.contact(q).is_none()
    }

    /// Interior checks needed on the edge `a → b`: no robot point moves more than the
    /// resolution between consecutive checks (by the per-joint reach bound).
    pub fn steps(&self, a: &[f64], b: &[f64]) -> usize {
        let travel: f64 = a
            .iter()
            .zip(b)
            .zip(self.world.reach())
            .map(|((x, y), r)| (x - y).abs() * r)
            .sum();
        (travel / self.resolution).ceil().max(1.0) as usize
    }

    /// Whether the straight edge `a → b` is free (endpoints are assumed checked).
    pub fn edge_free(&mut self, a: &[f64], b: &[f64]) -> bool {
        let n = self.steps(a, b);
        // Bisection order finds collisions in the middle of an edge early.
        let mut order: Vec<usize> = (1..n).collect();
        order.sort_by_key(|&k| {
            let mut bits = 0u32;
            let mut m = k;
            while m % 2 == 0 && m > 0 {
                m /= 2;
                bits += 1;
            }
            std::cmp::Reverse(bits)
        });
        for k in order {
            let t = k as f64 / n as f64;
            for ((p, x), y) in self.point.iter_mut().zip(a).zip(b) {
                *p = x + (y - x) * t;
            }
            let point = std::mem::take(&mut self.point);
            let free = self.free(&point);
            self.point = point;
            if !free {
                return false;
            }
        }
        true
    }
}
