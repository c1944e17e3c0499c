//! The allocation QP solved by Clarabel (interior point), built once per vehicle and updated each
//! tick: only `q` changes with the desired wrench (`update_q`, presolve off so the data can be
//! updated). Every Clarabel status maps to a [`Status`]; on a failure the commands come from the
//! clipped pseudo-inverse and the status says so.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DVector, Vector6};

use crate::{AllocError, AllocationProblem, Allocator, ClippedPseudoInverse, Status};

/// The Clarabel allocator.
pub struct ClarabelQp {
    problem: AllocationProblem,
    solver: DefaultSolver<f64>,
    fallback: ClippedPseudoInverse,
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("actuators", &self.problem.len())
            .finish()
    }
}

/// Clarabel's settings for allocation: quiet, presolve off (required for data updates), and
/// gap and feasibility tolerances of 1e-10 instead of the default 1e-8: with the default, a
/// command near a bound could sit 4e-4 of its range away from the exact minimizer, which the
/// agreement test caught.
pub fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .expect("constant settings are valid")
}

/// `P = 2H` (upper triangle), `A = [I; −I]`, `b = [u_max; −u_min]`.
fn data(problem: &AllocationProblem) -> (CscMatrix<f64>, CscMatrix<f64>, Vec<f64>) {
    let k = problem.len();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..k {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(2.0 * problem.hessian[(i, j)]);
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(k, k, colptr, rowval, nzval);
    let a = CscMatrix::new(
        2 * k,
        k,
        (0..=k).map(|j| 2 * j).collect(),
        (0..k).flat_map(|j| [j, k + j]).collect(),
        (0..k).flat_map(|_| [1.0, -1.0]).collect(),
    );
    let e = &problem.effectiveness;
    let b = e
        .upper
        .iter()
        .copied()
        .chain(e.lower.iter().map(|l| -l))
        .collect();
    (p, a, b)
}

impl ClarabelQp {
    /// Sets the solver up once for this vehicle.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let (p, a, b) = data(&problem);
        let q = vec![0.0; problem.len()];
        let cones = [SupportedConeT::NonnegativeConeT(2 * problem.len())];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings())
            .map_err(|e| AllocError::Solver(e.to_string()))?;
        let fallback = ClippedPseudoInverse::new(problem.clone())?;
        Ok(Self {
            problem,
            solver,
            fallback,
        })
    }

    /// Maps a Clarabel status.
    pub fn map_status(status: SolverStatus) -> Result<Status, String> {
        match status {
            SolverStatus::Solved => Ok(Status::Solved),
            SolverStatus::AlmostSolved => Ok(Status::SolvedInexactly),
            SolverStatus::MaxIterations | SolverStatus::MaxTime => Err(format!("{status:?}")),
            SolverStatus::Unsolved
            | SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated => Err(format!("{status:?}")),
        }
    }
}

impl Allocator for ClarabelQp {
    fn name(&self) -> &'static str {
        "clarabel"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let q: Vec<f64> = self
            .problem
            .linear_term(desired)
            .iter()
            .map(|c| 2.0 * c)
            .collect();
        if let Err(e) = self.solver.update_q(&q) {
            let (u, _, _) = self.fallback.solve(desired);
            return (u, Status::FellBack(format!("update_q: {e}")), 0);
        }
        self.solver.solve();
        let iterations = self.solver.info.iterations;
        match Self::map_status(self.solver.solution.status) {
            Ok(status) => {
                let e = &self.problem.effectiveness;
                // Interior-point iterates sit strictly inside; clip the last 1e-9 of slack.
                let u = DVector::from_column_slice(&self.solver.solution.x).zip_zip_map(
                    &e.lower,
                    &e.upper,
                    |u, lo, hi| u.clamp(lo, hi),
                );
                (u, status, iterations)
            }
            Err(reason) => {
                let (u, _, _) = self.fallback.solve(desired);
                (u, Status::FellBack(reason), iterations)
            }
        }
    }
}
