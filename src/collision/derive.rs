//! Derives a self-collision matrix by sampling, as MoveIt's setup assistant does: pairs that
//! are adjacent, or that never (or always) collide over many random configurations, are never
//! checked.

use std::collections::BTreeSet;

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

use super::matrix::{DisabledPair, Reason, SelfCollisionMatrix};
use super::world::CollisionWorld;
use crate::robot::{Chain, Iso};

/// Derives the matrix of `chain` by sampling `samples` configurations with `seed`.
pub fn derive_matrix(chain: &Chain, samples: u32, seed: u64) -> SelfCollisionMatrix {
    let names: Vec<String> = chain.bodies.iter().map(|b| b.link.clone()).collect();
    let mut disabled = BTreeSet::new();
    let mut candidates = Vec::new();
    // The link a joint moves directly (or the base link on frame 0).
    let is_chain_link = |body: &crate::robot::Body| match body.frame {
        0 => body.link == chain.base_link,
        f => body.link == chain.joints[f - 1].child_link,
    };
    for (i, a) in chain.bodies.iter().enumerate() {
        for b in &chain.bodies[i + 1..] {
            let parent_child =
                a.frame.abs_diff(b.frame) == 1 && is_chain_link(a) && is_chain_link(b);
            if a.frame == b.frame || parent_child {
                disabled.insert(DisabledPair {
                    a: a.link.clone(),
                    b: b.link.clone(),
                    reason: Reason::Adjacent,
                });
            } else {
                candidates.push((a.link.clone(), b.link.clone()));
            }
        }
    }
    let mut hits = vec![0u32; candidates.len()];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut frames = vec![Iso::identity(); chain.dof() + 1];
    let mut q = vec![0.0; chain.dof()];
    let world = CollisionWorld::new(chain, &SelfCollisionMatrix::default(), &[], 0.0);
    let index = |name: &str| names.iter().position(|n| n == name).unwrap_or(0);
    let pairs: Vec<(usize, usize)> = candidates
        .iter()
        .map(|(a, b)| (index(a), index(b)))
        .collect();
    for _ in 0..samples {
        for (v, j) in q.iter_mut().zip(&chain.joints) {
            *v = rng.random_range(j.lower..=j.upper);
        }
        crate::robot::fk_frames(chain, &q, &mut frames);
        for (hit, &(a, b)) in hits.iter_mut().zip(&pairs) {
            if world.bodies_intersect(&frames, a, b) {
                *hit += 1;
            }
        }
    }
    for ((a, b), hit) in candidates.into_iter().zip(hits) {
        let reason = match hit {
            0 => Some(Reason::Never),
            h if h == samples => Some(Reason::Always),
            _ => None,
        };
        if let Some(reason) = reason {
            disabled.insert(DisabledPair { a, b, reason });
        }
    }
    SelfCollisionMatrix {
        robot: chain.name.clone(),
        samples,
        seed,
        disabled: disabled.into_iter().collect(),
    }
}
