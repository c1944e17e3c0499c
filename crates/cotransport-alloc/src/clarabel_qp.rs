//! The allocation QP solved by Clarabel (interior point), built once per vehicle and updated each
//! tick: only `q` changes with the desired wrench (`update_q`, presolve off so the data can be
//! updated). Every Clarabel status maps to a [`Status`]; on a failure the commands come from the
//! clipped pseudo-inverse and the status says so.
//!
//! Clarabel's answer is then **polished**: each bound whose dual exceeds its slack in Clarabel's
//! answer (the usual identification of the active set from an interior point) is taken as
//! active, and the exact active-set solver starts from there ([`ActiveSet::solve_from`]): one
//! subspace solve when the identification is right, a few active-set steps when it is not. The
//! result replaces Clarabel's when that solver ends `Solved` (the KKT conditions hold to
//! round-off); otherwise Clarabel's stays and the status says [`Status::SolvedInexactly`]. An
//! interior point stops `√μ` inside the bounds it should sit on; the polish puts them there.
//! [`ClarabelQp::polish_steps`] counts the active-set steps the polish needed. When Clarabel
//! itself fails, the clipped pseudo-inverse is polished the same way.
//!
//! Clarabel solves the QP in normalised commands `t = (u − u_min) / (u_max − u_min) ∈ [0, 1]`:
//! `min tᵀ (D H D) t + 2 (D (H u_min + c))ᵀ t` with `D = diag(u_max − u_min)`. Rotor commands
//! are squared speeds (1e4–1e6 rad²/s²) against effectiveness entries near 1e-5; unscaled, the
//! example program's hexarotor came back `AlmostSolved` with 30 times the exact objective.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DVector, Vector6};

use crate::{
    ActiveSet, AllocError, AllocationProblem, Allocator, BoundState, ClippedPseudoInverse, Status,
};

/// The Clarabel allocator.
pub struct ClarabelQp {
    problem: AllocationProblem,
    solver: DefaultSolver<f64>,
    fallback: ClippedPseudoInverse,
    /// `D = u_max − u_min`.
    range: DVector<f64>,
    /// `H u_min`.
    h_lower: DVector<f64>,
    /// The exact solver that polishes Clarabel's answers.
    polisher: ActiveSet,
    /// Whether to polish (default true; off to see Clarabel's own answer).
    pub polish: bool,
    /// Active-set steps the polish took beyond its first subspace solve, summed over the solves
    /// (0 when every identification was right).
    pub polish_steps: u64,
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("actuators", &self.problem.len())
            .finish()
    }
}

/// Clarabel's settings for allocation: quiet, presolve off (required for data updates), and gap
/// and feasibility tolerances of 1e-10 instead of the default 1e-8.
///
/// Measured trade-off (hexarotor, `cargo bench --bench allocation`, update + solve): the default
/// 1e-8 leaves objectives up to about 1e-6 (relative) above the exact minimum on random cases,
/// failing the 1e-6 agreement bar; turning iterative refinement off cuts the median from about
/// 55 µs to 33–42 µs but doubles that error. 1e-10 meets the bar on 10,000 random cases. An
/// interior point also stops `√μ` inside the bounds, so its commands approach the exact ones
/// only as fast as its objective gap allows (`tests/allocation_matches_clarabel.rs`).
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

/// `P = 2 D H D` (upper triangle), `A = [I; −I]`, `b = [1; 0]`.
fn data(
    problem: &AllocationProblem,
    range: &DVector<f64>,
) -> (CscMatrix<f64>, CscMatrix<f64>, Vec<f64>) {
    let k = problem.len();
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for j in 0..k {
        for i in 0..=j {
            rowval.push(i);
            nzval.push(2.0 * range[i] * problem.hessian[(i, j)] * range[j]);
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
    let b = std::iter::repeat_n(1.0, k)
        .chain(std::iter::repeat_n(0.0, k))
        .collect();
    (p, a, b)
}

impl ClarabelQp {
    /// Sets the solver up once for this vehicle.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let e = &problem.effectiveness;
        let range = &e.upper - &e.lower;
        let h_lower = &problem.hessian * &e.lower;
        let (p, a, b) = data(&problem, &range);
        let q = vec![0.0; problem.len()];
        let cones = [SupportedConeT::NonnegativeConeT(2 * problem.len())];
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings())
            .map_err(|e| AllocError::Solver(e.to_string()))?;
        let fallback = ClippedPseudoInverse::new(problem.clone())?;
        let polisher = ActiveSet::new(problem.clone())?;
        Ok(Self {
            problem,
            solver,
            fallback,
            range,
            h_lower,
            polisher,
            polish: true,
            polish_steps: 0,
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
        let c = self.problem.linear_term(desired) + &self.h_lower;
        let q: Vec<f64> = c
            .iter()
            .zip(self.range.iter())
            .map(|(c, d)| 2.0 * d * c)
            .collect();
        if let Err(e) = self.solver.update_q(&q) {
            let (u, _, _) = self.fallback.solve(desired);
            return (u, Status::FellBack(format!("update_q: {e}")), 0);
        }
        self.solver.solve();
        let iterations = self.solver.info.iterations;
        match Self::map_status(self.solver.solution.status) {
            Ok(clarabel_status) => {
                let e = &self.problem.effectiveness;
                // u = u_min + D t; interior-point iterates sit strictly inside, clip round-off.
                let t = DVector::from_column_slice(&self.solver.solution.x);
                let u = (&e.lower + t.component_mul(&self.range)).zip_zip_map(
                    &e.lower,
                    &e.upper,
                    |u, lo, hi| u.clamp(lo, hi),
                );
                if !self.polish {
                    return (u, clarabel_status, iterations);
                }
                // Rows j (t_j ≤ 1) and k + j (−t_j ≤ 0): active where the dual beats the slack.
                let (z, s) = (&self.solver.solution.z, &self.solver.solution.s);
                let k = self.problem.len();
                let guess: Vec<BoundState> = (0..k)
                    .map(|j| {
                        if z[k + j] > s[k + j] {
                            BoundState::Lower
                        } else if z[j] > s[j] {
                            BoundState::Upper
                        } else {
                            BoundState::Free
                        }
                    })
                    .collect();
                match self.polisher.solve_from(desired, &guess, &u) {
                    // Exact after the polish, whether Clarabel said Solved or AlmostSolved.
                    (exact, Status::Solved, steps) => {
                        self.polish_steps += u64::from(steps.saturating_sub(1));
                        (exact, Status::Solved, iterations + steps)
                    }
                    _ => (u, Status::SolvedInexactly, iterations),
                }
            }
            Err(reason) => {
                let (u, _, _) = self.fallback.solve(desired);
                if !self.polish {
                    return (u, Status::FellBack(reason), iterations);
                }
                // Polish from the clipped pseudo-inverse: its clipped commands as the guess.
                let e = &self.problem.effectiveness;
                let guess: Vec<BoundState> = (0..u.len())
                    .map(|j| {
                        if u[j] <= e.lower[j] {
                            BoundState::Lower
                        } else if u[j] >= e.upper[j] {
                            BoundState::Upper
                        } else {
                            BoundState::Free
                        }
                    })
                    .collect();
                match self.polisher.solve_from(desired, &guess, &u) {
                    (exact, Status::Solved, steps) => (
                        exact,
                        Status::FellBack(format!(
                            "{reason}; polished from the clipped pseudo-inverse"
                        )),
                        iterations + steps,
                    ),
                    _ => (u, Status::FellBack(reason), iterations),
                }
            }
        }
    }
}
