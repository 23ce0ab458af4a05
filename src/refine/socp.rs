//! One SOCP step: the observation quantities linearized at a state with the geometric Jacobian,
//! the lateral bound as a second-order cone, axis and standoff bounds linear, joint limits and
//! a trust region as boxes, solved by Clarabel.
//!
//! Clarabel solves `min ½xᵀPx + qᵀx  s.t.  Ax + s = b, s ∈ K` (P upper triangular). A row block
//! `s = b − Ax ≥ 0` is a linear constraint; `‖Mx + c‖ ≤ t₀ − gᵀx` is the second-order-cone
//! block with rows `[gᵀ; −M]` and right-hand side `[t₀; c]`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::graph::Graph;
use crate::observe::orthonormal_pair;
use crate::robot::{Chain, Iso, fk_frames, jacobian};
use crate::settings::RefineMode;

/// What one SOCP solve ended with (every Clarabel status mapped).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum StepStatus {
    /// Solved (to full or reduced accuracy).
    Solved,
    /// The linearized region is empty within the trust region.
    Infeasible,
    /// The model is unbounded (cannot happen with a trust region; kept for completeness).
    Unbounded,
    /// Iteration or time limit, or no progress.
    Stalled,
    /// A numerical failure in the solver.
    NumericalError,
    /// The problem could not be set up.
    SetupFailed,
}

impl StepStatus {
    /// Maps Clarabel's status exhaustively.
    pub fn from_clarabel(status: SolverStatus) -> Self {
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Self::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Self::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => Self::Unbounded,
            SolverStatus::MaxIterations
            | SolverStatus::MaxTime
            | SolverStatus::InsufficientProgress
            | SolverStatus::Unsolved
            | SolverStatus::CallbackTerminated => Self::Stalled,
            SolverStatus::NumericalError => Self::NumericalError,
        }
    }
}

/// The linearization of the observation quantities at one state.
struct Linearization {
    /// Camera centre and its Jacobian (3 × n).
    p: Vector3<f64>,
    jp: DMatrix<f64>,
    /// Optical axis and its Jacobian `−[z]× J_ω` (3 × n).
    z: Vector3<f64>,
    jz: DMatrix<f64>,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

fn linearize(graph: &Graph, chain: &Chain, q: &[f64]) -> Linearization {
    let n = chain.dof();
    let mut frames = vec![Iso::identity(); n + 1];
    fk_frames(chain, q, &mut frames);
    let camera = graph.camera(&frames);
    let p = camera.translation.vector;
    let z = camera.rotation * Vector3::z();
    let mut columns = vec![Vector6::zeros(); n];
    jacobian(chain, &frames, &p, &mut columns);
    let jp = DMatrix::from_fn(3, n, |r, c| columns[c][r]);
    let jw = DMatrix::from_fn(3, n, |r, c| columns[c][r + 3]);
    let jz = -DMatrix::from_column_slice(3, 3, skew(&z).as_slice()) * jw;
    Linearization { p, jp, z, jz }
}

/// A dense problem in Clarabel's form, built row block by row block.
struct Problem {
    n: usize,
    p: DMatrix<f64>,
    q: DVector<f64>,
    rows: Vec<Vec<f64>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Problem {
    fn new(n: usize) -> Self {
        Self {
            n,
            p: DMatrix::zeros(n, n),
            q: DVector::zeros(n),
            rows: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
        }
    }

    /// `row · x ≤ rhs`.
    fn le(&mut self, row: Vec<f64>, rhs: f64) {
        self.rows.push(row);
        self.b.push(rhs);
        self.cones.push(SupportedConeT::NonnegativeConeT(1));
    }

    /// `‖M x + c‖ ≤ t0 − g·x`.
    fn soc(&mut self, g: Vec<f64>, t0: f64, m: &DMatrix<f64>, c: &[f64]) {
        self.rows.push(g);
        self.b.push(t0);
        for (r, &cr) in c.iter().enumerate() {
            self.rows.push((0..self.n).map(|j| -m[(r, j)]).collect());
            self.b.push(cr);
        }
        self.cones
            .push(SupportedConeT::SecondOrderConeT(c.len() + 1));
    }

    /// Adds `w ‖G x + r‖²` to the objective.
    fn square(&mut self, w: f64, g: &DMatrix<f64>, r: &DVector<f64>) {
        self.p += g.transpose() * g * (2.0 * w);
        self.q += g.transpose() * r * (2.0 * w);
    }

    fn solve(self) -> (StepStatus, Vec<f64>) {
        let n = self.n;
        let dense: Vec<Vec<f64>> = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| if c >= r { self.p[(r, c)] } else { 0.0 })
                    .collect()
            })
            .collect();
        let p = CscMatrix::from(dense.iter().map(|r| r.iter()));
        let a = CscMatrix::from(self.rows.iter().map(|r| r.iter()));
        // Small dense problems: no presolve, one thread, and
        // tolerances far below what a joint step of micro-radians can use.
        let Ok(settings) = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(50)
            .presolve_enable(false)
            .max_threads(1)
            .tol_gap_abs(1e-7)
            .tol_gap_rel(1e-7)
            .tol_feas(1e-7)
            .iterative_refinement_enable(false)
            .equilibrate_enable(false)
            .build()
        else {
            return (StepStatus::SetupFailed, vec![0.0; n]);
        };
        let q: Vec<f64> = self.q.iter().copied().collect();
        match DefaultSolver::new(&p, &q, &a, &self.b, &self.cones, settings) {
            Ok(mut solver) => {
                solver.solve();
                let status = StepStatus::from_clarabel(solver.solution.status);
                (status, solver.solution.x.clone())
            }
            Err(_) => (StepStatus::SetupFailed, vec![0.0; n]),
        }
    }
}

/// Solves one SOCP step at `q` within `trust` (rad per joint). Returns the status and the joint
/// step δ (quality mode) or δ with the achieved model slack (robust mode).
pub fn step(
    graph: &Graph,
    chain: &Chain,
    q: &[f64],
    trust: f64,
    mode: RefineMode,
) -> (StepStatus, Vec<f64>) {
    let n = chain.dof();
    let lin = linearize(graph, chain, q);
    let c = &graph.constraints;
    let target = &graph.target;
    let a = target.axis.into_inner();
    let (u, v) = orthonormal_pair(&a);
    let basis = DMatrix::from_row_slice(2, 3, &[u.x, u.y, u.z, v.x, v.y, v.z]);
    let offset = lin.p - target.opening;
    let d = -a.dot(&offset);
    let a_row = DMatrix::from_row_slice(1, 3, a.as_slice());
    let dz = (&a_row * &lin.jz)
        .row(0)
        .iter()
        .copied()
        .collect::<Vec<f64>>(); // d(a·z)/dδ
    let dd: Vec<f64> = (&a_row * &lin.jp).row(0).iter().map(|x| -x).collect(); // d(d_axial)/dδ
    let lateral_m = &basis * &lin.jp;
    let lateral_c: Vec<f64> = (&basis * DVector::from_column_slice(offset.as_slice()))
        .iter()
        .copied()
        .collect();
    let cos_max = c.axis_max_rad.cos();
    let (lower, upper, range) = graph.limits();
    let robust = mode == RefineMode::Robust;
    let vars = if robust { n + 1 } else { n };
    let mut problem = Problem::new(vars);
    let pad = |row: &[f64], t: f64| {
        let mut out = row.to_vec();
        if robust {
            out.push(t);
        }
        out
    };

    // Boxes: joint limits and the trust region.
    for i in 0..n {
        let mut e = vec![0.0; vars];
        e[i] = 1.0;
        problem.le(e.clone(), (upper[i] - q[i]).min(trust));
        e[i] = -1.0;
        problem.le(e, (q[i] - lower[i]).min(trust));
    }

    let half = (c.standoff_max_m - c.standoff_min_m) / 2.0;
    let mid = (c.standoff_max_m + c.standoff_min_m) / 2.0;
    if robust {
        // Maximize t: every normalized observation slack is at least t (t ≤ 1).
        let mut row = vec![0.0; vars];
        row[n] = 1.0;
        problem.le(row, 1.0);
        let scale = 1.0 - cos_max;
        let axis: Vec<f64> = dz.iter().map(|x| -x / scale).collect();
        problem.le(pad(&axis, 1.0), (a.dot(&lin.z) - cos_max) / scale);
        let neg_dd: Vec<f64> = dd.iter().map(|x| -x).collect();
        problem.le(pad(&dd, half), half - (d - mid));
        problem.le(pad(&neg_dd, half), half - (mid - d));
        problem.soc(
            pad(&vec![0.0; n], c.lateral_max_m),
            c.lateral_max_m,
            &pad_cols(&lateral_m, robust),
            &lateral_c,
        );
        problem.q[n] = -1.0;
    } else {
        // The hard constraints, linearized.
        let neg_dz: Vec<f64> = dz.iter().map(|x| -x).collect();
        problem.le(neg_dz, a.dot(&lin.z) - cos_max);
        let neg_dd: Vec<f64> = dd.iter().map(|x| -x).collect();
        problem.le(neg_dd, d - c.standoff_min_m);
        problem.le(dd.clone(), c.standoff_max_m - d);
        problem.soc(vec![0.0; n], c.lateral_max_m, &lateral_m, &lateral_c);
    }

    // The Gauss–Newton model of J_quality (a small weight in robust mode picks among ties).
    let scale = if robust { 1e-3 } else { 1.0 };
    let w = &graph.quality;
    let q_ref = graph.q_ref();
    let mask = graph.wrist_mask();
    let select = |m: &DMatrix<f64>| pad_cols(m, robust);
    let vector = |x: &[f64]| DVector::from_column_slice(x);
    let mut motion_g = DMatrix::zeros(n, n);
    let mut motion_r = DVector::zeros(n);
    let mut wrist_g = DMatrix::zeros(n, n);
    let mut limit_g = DMatrix::zeros(n, n);
    let mut limit_r = DVector::zeros(n);
    for i in 0..n {
        let delta = crate::graph::wrap(q[i] - q_ref[i]);
        motion_g[(i, i)] = 1.0 / range[i];
        motion_r[i] = delta / range[i];
        if mask[i] {
            wrist_g[(i, i)] = 1.0 / range[i];
        }
        let (low, high) = ((q[i] - lower[i]) / range[i], (upper[i] - q[i]) / range[i]);
        let margin = low.min(high);
        if margin < w.limit_margin {
            limit_r[i] = w.limit_margin - margin;
            limit_g[(i, i)] = if low <= high {
                -1.0 / range[i]
            } else {
                1.0 / range[i]
            };
        }
    }
    let wrist_r = DVector::from_fn(n, |i, _| if mask[i] { motion_r[i] } else { 0.0 });
    problem.square(scale * w.motion, &select(&motion_g), &motion_r);
    problem.square(scale * w.wrist, &select(&wrist_g), &wrist_r);
    problem.square(scale * w.limit, &select(&limit_g), &limit_r);
    problem.square(
        scale * w.axis,
        &select(&lin.jz),
        &vector((lin.z - a).as_slice()),
    );
    problem.square(scale * w.lateral, &select(&lateral_m), &vector(&lateral_c));
    let dd_m = DMatrix::from_row_slice(1, n, &dd);
    problem.square(
        scale * w.standoff,
        &select(&dd_m),
        &DVector::from_element(1, d - c.standoff_desired_m),
    );
    let ray = graph.proxy() - lin.p;
    let rho = ray.norm().max(1e-9);
    let g = ray / rho;
    let dg = (Matrix3::identity() - g * g.transpose()) / rho;
    let gaze_g = &lin.jz + DMatrix::from_column_slice(3, 3, dg.as_slice()) * &lin.jp;
    problem.square(
        scale * w.gaze,
        &select(&gaze_g),
        &vector((lin.z - g).as_slice()),
    );
    // Levenberg damping keeps the model strictly convex.
    for i in 0..n {
        problem.p[(i, i)] += 1e-9;
    }
    let (status, x) = problem.solve();
    (status, x.into_iter().take(n).collect())
}

/// `m` with a zero column appended when the problem has the slack variable.
fn pad_cols(m: &DMatrix<f64>, robust: bool) -> DMatrix<f64> {
    if robust {
        m.clone().insert_column(m.ncols(), 0.0)
    } else {
        m.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_constrained_quadratic_matches_the_hand_solution() {
        // min (x − 2)² s.t. x ≤ 1: x = 1.
        let mut p = Problem::new(1);
        p.square(
            1.0,
            &DMatrix::from_element(1, 1, 1.0),
            &DVector::from_element(1, -2.0),
        );
        p.le(vec![1.0], 1.0);
        let (status, x) = p.solve();
        assert_eq!(status, StepStatus::Solved);
        assert!((x[0] - 1.0).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn second_order_cone_bounds_the_norm() {
        // min −x₀ − x₁ s.t. ‖(x₀, x₁)‖ ≤ 1: x = (1/√2, 1/√2).
        let mut p = Problem::new(2);
        p.q = DVector::from_vec(vec![-1.0, -1.0]);
        p.soc(vec![0.0, 0.0], 1.0, &DMatrix::identity(2, 2), &[0.0, 0.0]);
        let (status, x) = p.solve();
        assert_eq!(status, StepStatus::Solved);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((x[0] - h).abs() < 1e-6 && (x[1] - h).abs() < 1e-6, "{x:?}");
    }

    #[test]
    fn contradictory_bounds_map_to_infeasible() {
        // x ≤ −1 and x ≥ 1.
        let mut p = Problem::new(1);
        p.square(1.0, &DMatrix::from_element(1, 1, 1.0), &DVector::zeros(1));
        p.le(vec![1.0], -1.0);
        p.le(vec![-1.0], -1.0);
        assert_eq!(p.solve().0, StepStatus::Infeasible);
    }

    #[test]
    fn every_clarabel_status_maps_to_an_outcome() {
        use SolverStatus::*;
        let all = [
            Unsolved,
            Solved,
            PrimalInfeasible,
            DualInfeasible,
            AlmostSolved,
            AlmostPrimalInfeasible,
            AlmostDualInfeasible,
            MaxIterations,
            MaxTime,
            NumericalError,
            InsufficientProgress,
            CallbackTerminated,
        ];
        let solved = all
            .iter()
            .filter(|s| StepStatus::from_clarabel(**s) == StepStatus::Solved)
            .count();
        assert_eq!(solved, 2, "only Solved and AlmostSolved count as solved");
    }
}
