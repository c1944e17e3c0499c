//! A fast exact solver for the allocation QP: the closed form when no bound is active, a primal
//! active-set method otherwise, warm-started from the previous tick's active set.
//!
//! The closed form is `u = −H⁻¹ c` with `H⁻¹` precomputed (one k×k product per tick). When it
//! leaves the box, the active-set loop fixes the working set's commands at their bounds, solves
//! `H_FF u_F = −(c_F + H_FA u_A)` for the free ones by a Cholesky factorization on the stack,
//! steps toward that point until the first bound blocks (adding it), and, at a subspace optimum,
//! releases the bound whose multiplier has the wrong sign. It stops when every multiplier has
//! the right sign: then the KKT conditions of the QP hold and the solution is the QP's unique
//! minimizer (`H` is positive definite). No allocation happens per tick.

// The dense kernels below index several stack arrays with one loop variable; iterator chains
// would obscure them.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DVector, Vector6};

use crate::{AllocError, AllocationProblem, Allocator, BoundState, Status};

/// The most actuators the solver handles (it keeps k×k matrices on the stack).
pub const MAX_ACTUATORS: usize = 16;

const M: usize = MAX_ACTUATORS;

/// The active-set allocator.
#[derive(Debug, Clone)]
pub struct ActiveSet {
    problem: AllocationProblem,
    k: usize,
    /// `H`, row-major with stride `M`.
    h: [f64; M * M],
    /// The Cholesky factor `L` of `H` (`H = L Lᵀ`), row-major with stride `M`.
    h_chol: [f64; M * M],
    /// `−Bᵀ W_w²`, row-major k×6.
    neg_bt_w: [[f64; 6]; M],
    /// `−ε W_u² u_pref`.
    neg_c_pref: [f64; M],
    lower: [f64; M],
    upper: [f64; M],
    /// The working set of the last solve (the warm start of the next).
    state: [BoundState; M],
    /// Iteration cap of the active-set loop.
    pub max_iterations: u32,
}

impl ActiveSet {
    /// Precomputes `H`, `H⁻¹` and the linear-term factors. Refuses more than
    /// [`MAX_ACTUATORS`] actuators.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let k = problem.len();
        if k > M {
            return Err(AllocError::Invalid {
                field: "actuators".into(),
                reason: format!("has {k} entries; the active-set solver takes at most {M}"),
            });
        }
        let mut s = Self {
            k,
            h: [0.0; M * M],
            h_chol: [0.0; M * M],
            neg_bt_w: [[0.0; 6]; M],
            neg_c_pref: [0.0; M],
            lower: [0.0; M],
            upper: [0.0; M],
            state: [BoundState::Free; M],
            max_iterations: 8 * M as u32,
            problem,
        };
        let p = &s.problem;
        for i in 0..k {
            for j in 0..k {
                s.h[i * M + j] = p.hessian[(i, j)];
            }
            for r in 0..6 {
                s.neg_bt_w[i][r] = -p.effectiveness.matrix[(r, i)] * p.axis_weight_sq[r];
            }
            s.neg_c_pref[i] = -p.reg_weight_sq[i] * p.preferred[i];
            s.lower[i] = p.effectiveness.lower[i];
            s.upper[i] = p.effectiveness.upper[i];
        }
        s.h_chol = s.h;
        if !cholesky_factor(&mut s.h_chol, k) {
            return Err(AllocError::Solver("H is not positive definite".into()));
        }
        Ok(s)
    }

    /// The working set left by the last solve.
    pub fn working_set(&self) -> &[BoundState] {
        &self.state[..self.k]
    }

    /// Forgets the warm start.
    pub fn reset(&mut self) {
        self.state = [BoundState::Free; M];
    }

    fn solve_into(&mut self, w: &Vector6<f64>, x: &mut [f64; M]) -> (Status, u32) {
        let k = self.k;
        let mut c = [0.0; M];
        for i in 0..k {
            let row = &self.neg_bt_w[i];
            // c = −Bᵀ W_w² w − ε W_u² u_pref
            c[i] = row.iter().zip(w.iter()).map(|(b, w)| b * w).sum::<f64>() + self.neg_c_pref[i];
        }
        // The closed form u = −H⁻¹ c, by the precomputed Cholesky factor (backward stable, so
        // the gradient residual does not grow with cond(H) as an explicit inverse's would).
        for i in 0..k {
            x[i] = -c[i];
        }
        cholesky_substitute(&self.h_chol, k, x);
        let inside = (0..k).all(|i| x[i] >= self.lower[i] && x[i] <= self.upper[i]);
        if inside {
            self.state = [BoundState::Free; M];
            return (Status::Solved, 0);
        }
        // Warm start: the previous working set at its bounds, the rest clipped (feasible).
        for i in 0..k {
            x[i] = match self.state[i] {
                BoundState::Lower => self.lower[i],
                BoundState::Upper => self.upper[i],
                BoundState::Free => x[i].clamp(self.lower[i], self.upper[i]),
            };
        }
        let scale = (0..k).fold(0.0f64, |a, i| a.max(c[i].abs())) + 1e-300;
        let tol = 1e-11 * scale;
        let mut free = [0usize; M];
        let mut a = [0.0; M * M];
        let mut rhs = [0.0; M];
        for it in 1..=self.max_iterations {
            let mut nf = 0;
            for i in 0..k {
                if self.state[i] == BoundState::Free {
                    free[nf] = i;
                    nf += 1;
                }
            }
            for (r, &i) in free[..nf].iter().enumerate() {
                let mut b = -c[i];
                for j in 0..k {
                    if self.state[j] != BoundState::Free {
                        b -= self.h[i * M + j] * x[j];
                    }
                }
                rhs[r] = b;
                for (s, &j) in free[..nf].iter().enumerate() {
                    a[r * M + s] = self.h[i * M + j];
                }
            }
            if !cholesky_solve(&mut a, nf, &mut rhs) {
                return (Status::FellBack("singular reduced Hessian".into()), it);
            }
            // Step toward the subspace minimizer until the first bound blocks.
            let mut alpha = 1.0;
            let mut block: Option<(usize, BoundState)> = None;
            for (r, &i) in free[..nf].iter().enumerate() {
                let d = rhs[r] - x[i];
                if rhs[r] < self.lower[i] {
                    let t = (self.lower[i] - x[i]) / d;
                    if t < alpha {
                        alpha = t;
                        block = Some((i, BoundState::Lower));
                    }
                } else if rhs[r] > self.upper[i] {
                    let t = (self.upper[i] - x[i]) / d;
                    if t < alpha {
                        alpha = t;
                        block = Some((i, BoundState::Upper));
                    }
                }
            }
            for (r, &i) in free[..nf].iter().enumerate() {
                x[i] = (x[i] + alpha * (rhs[r] - x[i])).clamp(self.lower[i], self.upper[i]);
            }
            if let Some((i, s)) = block {
                x[i] = if s == BoundState::Lower {
                    self.lower[i]
                } else {
                    self.upper[i]
                };
                self.state[i] = s;
                continue;
            }
            // Subspace optimum: release the bound with the most wrong-signed multiplier.
            let mut worst = tol;
            let mut release = None;
            for i in 0..k {
                let s = self.state[i];
                if s == BoundState::Free {
                    continue;
                }
                let mut g = c[i];
                for j in 0..k {
                    g += self.h[i * M + j] * x[j];
                }
                // On a lower bound the gradient must be ≥ 0, on an upper bound ≤ 0.
                let violation = if s == BoundState::Lower { -g } else { g };
                if violation > worst {
                    worst = violation;
                    release = Some(i);
                }
            }
            match release {
                Some(i) => self.state[i] = BoundState::Free,
                None => return (Status::Solved, it),
            }
        }
        (Status::IterationLimit, self.max_iterations)
    }
}

/// Factors the leading `n×n` block of `a` (row-major, stride `M`) in place as `L Lᵀ`, `L` in
/// the lower triangle. Returns false if it is not positive definite.
fn cholesky_factor(a: &mut [f64; M * M], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * M + j];
        for p in 0..j {
            d -= a[j * M + p] * a[j * M + p];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * M + j] = d;
        for i in j + 1..n {
            let mut v = a[i * M + j];
            for p in 0..j {
                v -= a[i * M + p] * a[j * M + p];
            }
            a[i * M + j] = v / d;
        }
    }
    true
}

/// Solves `L Lᵀ y = b` in place, `L` from [`cholesky_factor`].
fn cholesky_substitute(l: &[f64; M * M], n: usize, b: &mut [f64; M]) {
    for i in 0..n {
        let mut v = b[i];
        for p in 0..i {
            v -= l[i * M + p] * b[p];
        }
        b[i] = v / l[i * M + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for p in i + 1..n {
            v -= l[p * M + i] * b[p];
        }
        b[i] = v / l[i * M + i];
    }
}

/// Solves `A y = b` in place for the leading `n×n` block of `a`. Returns false if `A` is not
/// positive definite.
fn cholesky_solve(a: &mut [f64; M * M], n: usize, b: &mut [f64; M]) -> bool {
    if !cholesky_factor(a, n) {
        return false;
    }
    cholesky_substitute(a, n, b);
    true
}

impl Allocator for ActiveSet {
    fn name(&self) -> &'static str {
        "active_set"
    }
    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let mut x = [0.0; M];
        let (status, it) = self.solve_into(desired, &mut x);
        (DVector::from_column_slice(&x[..self.k]), status, it)
    }
}
