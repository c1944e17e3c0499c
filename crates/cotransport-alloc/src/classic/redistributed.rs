//! The redistributed pseudo-inverse (RPI; Virnig & Bodden 1994, "Multivariable control
//! allocation and control law conditioning when control effectors limit", AIAA GNC), which is
//! the same algorithm as the cascaded generalized inverse (CGI; Bordignon 1996, Virginia Tech
//! PhD thesis, after Bordignon & Durham 1995; Härkegård's QCAT `cgi_alloc.m`):
//!
//! 1. `u = A⁺ b`, the unconstrained minimizer of `J` ([`AllocationProblem::unconstrained`]);
//! 2. every free command outside its range is clipped to the bound it crossed and fixed there;
//! 3. the free commands are re-solved for what is left, `u_F = A_F⁺ (b − A_X u_X)` (`X` the
//!    fixed ones), and step 2 repeats; it stops when no free command violates its range or
//!    none is free. Each pass fixes at least one command, so there are at most `k + 1` solves.
//!
//! QCAT's `cgi_alloc` is this loop: all violators of a pass are clipped at once (not only the
//! worst), fixed, and the remaining variables re-solved for the remaining virtual control. It
//! solves the sequential problem `min ‖W_u(u − u_d)‖` over the minimizers of `‖W_v(Bu − v)‖`,
//! which is the limit `ε → 0` of the regularised `J` used here: with the project's `ε > 0` each
//! pass is the same weighted least squares with the regularization rows kept, so the two agree
//! to `O(ε)` wherever the free columns span the wrench. Virnig & Bodden and Bordignon describe
//! the same redistribution; the names differ, the algorithm does not, so it is implemented once
//! and [`CascadedGeneralizedInverse`] is an alias. (Jin 2005's "modified pseudo-inverse
//! redistribution" is a different method and is not implemented.)
//!
//! Its failure mode: a command fixed at a bound is never released, so attainable wrenches are
//! left unrealised (docs/allocation.md gives the measured fraction on the hexarotor).

use nalgebra::{DMatrix, DVector, Vector6};

use super::least_squares_in_place;
use crate::{AllocError, AllocationProblem, Allocator, Status};

/// The redistributed pseudo-inverse (= cascaded generalized inverse): see the module
/// documentation. Buffers for the passes are allocated at construction; a solve through
/// [`Allocator::solve_into`] allocates nothing.
#[derive(Debug, Clone)]
pub struct RedistributedPseudoInverse {
    problem: AllocationProblem,
    /// Which commands are still free in the current solve.
    free: Vec<bool>,
    /// The free columns of `A`, copied for the in-place QR ((6 + k) × k).
    work: DMatrix<f64>,
    /// The right-hand side `b − A_X u_X` (6 + k).
    rhs: DVector<f64>,
    /// The free commands' solution of a pass (k).
    solution: Vec<f64>,
    /// Indices of the free commands of a pass, in column order of `work`.
    index: Vec<usize>,
}

/// The cascaded generalized inverse (Bordignon; QCAT's `cgi_alloc`): the same algorithm as the
/// redistributed pseudo-inverse.
pub type CascadedGeneralizedInverse = RedistributedPseudoInverse;

impl RedistributedPseudoInverse {
    /// Wraps the problem and allocates the buffers of the passes.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let k = problem.len();
        Ok(Self {
            free: vec![true; k],
            work: DMatrix::zeros(6 + k, k),
            rhs: DVector::zeros(6 + k),
            solution: vec![0.0; k],
            index: Vec::with_capacity(k),
            problem,
        })
    }

    /// Clips every free command outside its range and fixes it; returns how many were fixed.
    fn clip_violators(&mut self, u: &mut DVector<f64>) -> usize {
        let e = &self.problem.effectiveness;
        let mut fixed = 0;
        for j in 0..u.len() {
            if self.free[j] && (u[j].is_nan() || u[j] < e.lower[j] || u[j] > e.upper[j]) {
                // A NaN (never from finite data) is fixed at the lower bound too.
                u[j] = if u[j] > e.upper[j] {
                    e.upper[j]
                } else {
                    e.lower[j]
                };
                self.free[j] = false;
                fixed += 1;
            }
        }
        fixed
    }
}

impl Allocator for RedistributedPseudoInverse {
    fn name(&self) -> &'static str {
        "redistributed_pseudo_inverse"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        crate::allocator::solve_by_into(self, desired)
    }

    /// Returns the number of pseudo-inverse solutions computed (as QCAT's `iter`).
    fn solve_into(&mut self, desired: &Vector6<f64>, u: &mut DVector<f64>) -> (Status, u32) {
        let k = self.problem.len();
        self.problem.unconstrained_into(desired, u);
        self.free.iter_mut().for_each(|f| *f = true);
        let mut solves = 1;
        while self.clip_violators(u) > 0 {
            self.index.clear();
            self.index.extend((0..k).filter(|&j| self.free[j]));
            if self.index.is_empty() {
                break;
            }
            let a = &self.problem.stacked;
            let rows = 6 + k;
            // b − A_X u_X, with b = [W_w w; √ε W_u u_pref].
            for i in 0..rows {
                let b = if i < 6 {
                    self.problem.weights.axis[i] * desired[i]
                } else {
                    a[(i, i - 6)] * self.problem.preferred[i - 6]
                };
                let fixed: f64 = (0..k)
                    .filter(|&j| !self.free[j])
                    .map(|j| a[(i, j)] * u[j])
                    .sum();
                self.rhs[i] = b - fixed;
            }
            for (c, &j) in self.index.iter().enumerate() {
                for i in 0..rows {
                    self.work[(i, c)] = a[(i, j)];
                }
            }
            let n = self.index.len();
            solves += 1;
            // The free columns include their regularization rows, so they are independent:
            // a refusal is round-off beyond `MAX_CONDITION`, and the clipped pass is kept.
            if !least_squares_in_place(&mut self.work, n, &mut self.rhs, &mut self.solution) {
                let e = &self.problem.effectiveness;
                for j in 0..k {
                    u[j] = u[j].clamp(e.lower[j], e.upper[j]);
                }
                return (
                    Status::FellBack("a free column was dependent; clipped".into()),
                    solves,
                );
            }
            for (c, &j) in self.index.iter().enumerate() {
                u[j] = self.solution[c];
            }
        }
        (Status::Solved, solves)
    }
}
