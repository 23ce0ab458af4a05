//! RRT-Connect (Kuffner & LaValle 2000) in joint space, seeded: two trees grown toward
//! uniform samples of the joint box and toward each other.

use rand::RngExt;
use rand::rngs::Xoshiro256PlusPlus;

use super::edge::Checker;

struct Node {
    q: Vec<f64>,
    parent: Option<usize>,
}

struct Tree {
    nodes: Vec<Node>,
}

enum Extend {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

impl Tree {
    fn new(root: &[f64]) -> Self {
        Self {
            nodes: vec![Node {
                q: root.to_vec(),
                parent: None,
            }],
        }
    }

    fn nearest(&self, q: &[f64], weights: &[f64]) -> usize {
        let distance = |a: &[f64]| -> f64 {
            a.iter()
                .zip(q)
                .zip(weights)
                .map(|((x, y), w)| ((x - y) * w).powi(2))
                .sum()
        };
        let mut best = (0, f64::INFINITY);
        for (i, n) in self.nodes.iter().enumerate() {
            let d = distance(&n.q);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }

    fn path_to_root(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.nodes[i].q.clone()];
        while let Some(p) = self.nodes[i].parent {
            out.push(self.nodes[p].q.clone());
            i = p;
        }
        out
    }
}

/// Planner limits.
pub struct RrtSettings {
    /// Largest joint-space step of one extension (Euclidean, rad).
    pub step: f64,
    /// Iterations at most.
    pub max_iterations: u32,
    /// Wall-clock budget, s (a safety net; iterations are the reproducible limit).
    pub time_budget_s: f64,
}

/// Why RRT-Connect found no path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RrtFailure {
    /// Iteration budget spent.
    Iterations,
    /// Wall-clock budget spent.
    Time,
}

/// Counters of one RRT-Connect run.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
pub struct RrtStats {
    /// Iterations run.
    pub iterations: u32,
    /// Tree nodes at the end (both trees).
    pub nodes: usize,
}

fn extend(
    tree: &mut Tree,
    target: &[f64],
    checker: &mut Checker<'_>,
    step: f64,
    weights: &[f64],
) -> Extend {
    let near = tree.nearest(target, weights);
    let from = &tree.nodes[near].q;
    let gap: f64 = from
        .iter()
        .zip(target)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let (q, reached) = if gap <= step {
        (target.to_vec(), true)
    } else {
        let t = step / gap;
        (
            from.iter()
                .zip(target)
                .map(|(a, b)| a + (b - a) * t)
                .collect(),
            false,
        )
    };
    let from = from.clone();
    if !checker.free(&q) || !checker.edge_free(&from, &q) {
        return Extend::Trapped;
    }
    tree.nodes.push(Node {
        q,
        parent: Some(near),
    });
    let index = tree.nodes.len() - 1;
    if reached {
        Extend::Reached(index)
    } else {
        Extend::Advanced(index)
    }
}

fn connect(
    tree: &mut Tree,
    target: &[f64],
    checker: &mut Checker<'_>,
    step: f64,
    weights: &[f64],
) -> Option<usize> {
    loop {
        match extend(tree, target, checker, step, weights) {
            Extend::Reached(i) => return Some(i),
            Extend::Advanced(_) => {}
            Extend::Trapped => return None,
        }
    }
}

/// Plans from `start` to `goal` (both free). Returns the path, start first.
///
/// # Errors
/// [`RrtFailure`] when a budget is spent first; the counters are returned either way.
pub fn rrt_connect(
    start: &[f64],
    goal: &[f64],
    checker: &mut Checker<'_>,
    rng: &mut Xoshiro256PlusPlus,
    settings: &RrtSettings,
) -> (Result<Vec<Vec<f64>>, RrtFailure>, RrtStats) {
    let started = std::time::Instant::now();
    let chain = checker.chain;
    let weights = vec![1.0; chain.dof()];
    let mut a = Tree::new(start);
    let mut b = Tree::new(goal);
    let mut a_is_start = true;
    let mut sample = vec![0.0; chain.dof()];
    for iteration in 0..settings.max_iterations {
        if started.elapsed().as_secs_f64() > settings.time_budget_s {
            let stats = RrtStats {
                iterations: iteration,
                nodes: a.nodes.len() + b.nodes.len(),
            };
            return (Err(RrtFailure::Time), stats);
        }
        for (s, j) in sample.iter_mut().zip(&chain.joints) {
            *s = rng.random_range(j.lower..=j.upper);
        }
        let new = match extend(&mut a, &sample, checker, settings.step, &weights) {
            Extend::Trapped => None,
            Extend::Reached(i) | Extend::Advanced(i) => Some(i),
        };
        if let Some(i) = new {
            let q = a.nodes[i].q.clone();
            if let Some(j) = connect(&mut b, &q, checker, settings.step, &weights) {
                let mut from_a = a.path_to_root(i);
                from_a.reverse();
                let to_b = b.path_to_root(j);
                let mut path = from_a;
                path.extend(to_b.into_iter().skip(1));
                if !a_is_start {
                    path.reverse();
                }
                let stats = RrtStats {
                    iterations: iteration + 1,
                    nodes: a.nodes.len() + b.nodes.len(),
                };
                return (Ok(path), stats);
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    let stats = RrtStats {
        iterations: settings.max_iterations,
        nodes: a.nodes.len() + b.nodes.len(),
    };
    (Err(RrtFailure::Iterations), stats)
}
