//! The fixed-point iteration (Burken, Lu, Wu, Bahm, "Two reconfigurable flight-control design
//! methods: robust servomechanism and control allocation", JGCD 24(3) 482–493, 2001; Härkegård's
//! QCAT `fxp_alloc.m`): a projected gradient on `J` with a fixed step,
//!
//! ```text
//! u ← sat(u − η (AᵀA u − Aᵀb)) = sat(u − η (H u + c)),    η = 1/‖H‖_F,   H = AᵀA
//! ```
//!
//! run for a fixed number of iterations from the previous tick's commands.
//!
//! **The weighting.** Burken et al. minimise `(1 − e)‖W_v(Bu − v)‖² + e‖W_u u‖²` with
//! `H_B = (1 − e) BᵀW_v²B + e W_u²` and step `ω = 1/‖H_B‖_F` (their eq. 25; QCAT sets
//! `e = 1/(γ + 1)` for its `γ‖W_v(Bu − v)‖² + ‖W_u(u − u_d)‖²`). The project's
//! `J = ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖²` is `(1 + ε)` times theirs with `e = ε/(1 + ε)`,
//! `W_v = W_w`; then `H_B = H/(1 + ε)` and `ω H_B = H/‖H‖_F`, so their iteration is exactly
//! the one above: the same steps, the same fixed point. (QCAT's `fxp_alloc` shifts to
//! `x = u − u_d` but keeps the target `v`, so with `u_d ≠ 0` it minimises
//! `‖W_v(B(u − u_d) − v)‖²`, a different problem; Burken's `u_pref` is zero. Here `u_pref` is
//! the project's, so the fixed point is the minimiser of `J` itself.)
//!
//! **Convergence.** `η ≤ 1/λ_max(H)`, so every step lowers `J` and the fixed point of
//! `sat(u − η∇)` is the QP optimum (the KKT conditions). The rate is that of a gradient method:
//! the error shrinks per step by about `1 − λ_min(H)/‖H‖_F` in the slowest direction, and
//! `λ_min ≥ ε min W_u²` is set by the regularization on redundant vehicles, so a small `ε` makes
//! it slow (docs/allocation.md gives the iterations it takes).
//!
//! **The iteration count.** [`DEFAULT_ITERATIONS`] = 100 is QCAT's `imax`; Burken et al. also
//! run a fixed count per frame, warm-started. A fixed count bounds the tick's time (100 steps
//! of a k×k product); it does not bound the error, which the status says
//! ([`Status::IterationLimit`] unless a step left the commands unchanged). From a cold start
//! 100 is not enough for a gap of 1e-6 relative even on the hexarotor (about 250 inside its
//! set); a tick warm-started from the last one starts near the answer.

use nalgebra::{DVector, Vector6};

use crate::{AllocError, AllocationProblem, Allocator, Status};

/// The default number of iterations per solve: QCAT's `fxp_alloc` default `imax`.
pub const DEFAULT_ITERATIONS: u32 = 100;

/// The fixed-point (projected-gradient) allocator: see the module documentation.
#[derive(Debug, Clone)]
pub struct FixedPoint {
    problem: AllocationProblem,
    /// Iterations per solve (default [`DEFAULT_ITERATIONS`]); 0 returns the warm start.
    pub iterations: u32,
    /// The step `η`, in command units squared per objective unit: `1/‖H‖_F` (Burken et al.'s
    /// `ω` mapped onto `J`). Larger steps up to `2/λ_max(H)` still converge to the same fixed
    /// point; beyond it the iteration diverges.
    pub step: f64,
    /// The warm start: the last solve's commands (the box centre before the first, as QCAT).
    current: DVector<f64>,
    /// `c = −(BᵀW_w² w + ε W_u² u_pref)` for the current wrench.
    linear: DVector<f64>,
    /// `H u`.
    product: DVector<f64>,
    /// `−ε W_u² u_pref`, fixed.
    linear_offset: DVector<f64>,
    /// `1/‖H‖_F`, the step used when [`Self::step`] is not finite and positive.
    default_step: f64,
}

impl FixedPoint {
    /// The step from `‖H‖_F`, the warm start at the box centre.
    pub fn new(problem: AllocationProblem) -> Result<Self, AllocError> {
        let k = problem.len();
        let norm = problem.hessian.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(AllocError::Invalid {
                field: "effectiveness".into(),
                reason: format!("the Hessian's Frobenius norm is {norm}: no fixed-point step"),
            });
        }
        let e = &problem.effectiveness;
        let current = (&e.lower + &e.upper) * 0.5;
        let linear_offset = -problem.reg_weight_sq.component_mul(&problem.preferred);
        Ok(Self {
            iterations: DEFAULT_ITERATIONS,
            step: 1.0 / norm,
            default_step: 1.0 / norm,
            current,
            linear: DVector::zeros(k),
            product: DVector::zeros(k),
            linear_offset,
            problem,
        })
    }

    /// Forgets the warm start: the next solve starts from the box centre.
    pub fn reset(&mut self) {
        let e = &self.problem.effectiveness;
        for j in 0..self.current.len() {
            self.current[j] = 0.5 * (e.lower[j] + e.upper[j]);
        }
    }

    /// Starts the next solve from `u` (clipped to the box).
    pub fn warm_start(&mut self, u: &DVector<f64>) {
        let e = &self.problem.effectiveness;
        for j in 0..self.current.len() {
            self.current[j] = u[j].clamp(e.lower[j], e.upper[j]);
        }
    }
}

impl Allocator for FixedPoint {
    fn name(&self) -> &'static str {
        "fixed_point"
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        crate::allocator::solve_by_into(self, desired)
    }

    fn solve_into(&mut self, desired: &Vector6<f64>, u: &mut DVector<f64>) -> (Status, u32) {
        let p = &self.problem;
        let e = &p.effectiveness;
        let k = p.len();
        if u.len() != k {
            *u = DVector::zeros(k);
        }
        if desired.iter().any(|v| !v.is_finite()) {
            // Refused by `allocate`; here the warm start is kept, not poisoned.
            u.copy_from(&self.current);
            return (
                Status::FellBack("the desired wrench is not finite".into()),
                0,
            );
        }
        let weighted = desired.component_mul(&p.axis_weight_sq);
        // c = −Bᵀ W_w² w − ε W_u² u_pref
        e.matrix.tr_mul_to(&weighted, &mut self.linear);
        self.linear.neg_mut();
        self.linear += &self.linear_offset;
        let step = if self.step.is_finite() && self.step > 0.0 {
            self.step
        } else {
            self.default_step
        };
        let mut done = 0;
        let mut still = false;
        while done < self.iterations {
            p.hessian.mul_to(&self.current, &mut self.product);
            still = true;
            for j in 0..k {
                let next = (self.current[j] - step * (self.product[j] + self.linear[j]))
                    .clamp(e.lower[j], e.upper[j]);
                still &= next == self.current[j];
                self.current[j] = next;
            }
            done += 1;
            if still {
                break;
            }
        }
        u.copy_from(&self.current);
        let status = if still {
            Status::Solved
        } else {
            Status::IterationLimit
        };
        (status, done)
    }
}
