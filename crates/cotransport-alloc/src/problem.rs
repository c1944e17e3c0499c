//! The allocation QP (docs/model.md §5), one per agent:
//!
//! ```text
//! min_u  J(u) = ‖W_w (B u − w)‖² + ε ‖W_u (u − u_pref)‖²     s.t.  u_min ≤ u ≤ u_max
//!      = uᵀ H u + 2 cᵀ u + const,   H = Bᵀ W_w² B + ε W_u²,   c = −(Bᵀ W_w² w + ε W_u² u_pref)
//! ```
//!
//! `H` depends only on the vehicle and the weights, so it is formed once; only `c` changes with
//! the desired wrench `w`. The same objective is the least-squares problem
//!
//! ```text
//! J(u) = ‖A u − b‖²,   A = [W_w B; √ε W_u]  ((6 + k) × k),   b = [W_w w; √ε W_u u_pref]
//! ```
//!
//! which the exact solvers factor instead of `H`: forming `H = AᵀA` squares the condition number
//! (small `ε`, large axis weights), a QR of `A` does not. `A` is checked at setup: a condition
//! number above [`MAX_CONDITION`] is refused with the figure, naming the regularization.

use nalgebra::{DMatrix, DVector, Vector6};
use serde::{Deserialize, Serialize};

use crate::{AllocError, Effectiveness};

/// Weights of the allocation QP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// `W_w` diagonal: priority of each wrench axis `[f_x, f_y, f_z, τ_x, τ_y, τ_z]`, in 1/N for
    /// forces and 1/(N m) for torques (so `J` is dimensionless). Default all 1.
    pub axis: [f64; 6],
    /// `ε` > 0: weight of the regularization toward the preferred commands; it also makes `H`
    /// positive definite when actuators are redundant. Default 1e-6.
    pub regularization: f64,
    /// `W_u` diagonal, one per actuator, in 1/(command unit). Empty (the default): `1/(u_max −
    /// u_min)`, which makes the regularization independent of the command's units.
    pub actuator: Vec<f64>,
    /// `u_pref`, one per actuator. Empty (the default): the command nearest zero in range.
    pub preferred: Vec<f64>,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            axis: [1.0; 6],
            regularization: 1e-6,
            actuator: Vec::new(),
            preferred: Vec::new(),
        }
    }
}

/// Largest condition number of the stacked matrix `A = [W_w B; √ε W_u]` accepted at setup. A
/// QR of `A` solves the least-squares problem to about `cond(A) · 2⁻⁵²` in the worst direction,
/// so 1e14 leaves the commands accurate to about 1 % in directions the objective barely sees and
/// the objective and its gradient to round-off; beyond it the regularization no longer makes the
/// problem well posed in floating point.
pub const MAX_CONDITION: f64 = 1e14;

/// The QP data of one vehicle, formed once.
#[derive(Debug, Clone)]
pub struct AllocationProblem {
    /// The vehicle's effectiveness and bounds.
    pub effectiveness: Effectiveness,
    /// `W_w²` diagonal.
    pub axis_weight_sq: Vector6<f64>,
    /// `ε W_u²` diagonal.
    pub reg_weight_sq: DVector<f64>,
    /// `u_pref`.
    pub preferred: DVector<f64>,
    /// `H = Bᵀ W_w² B + ε W_u²` (k×k, symmetric positive definite), for solvers that take it
    /// (Clarabel).
    pub hessian: DMatrix<f64>,
    /// `A = [W_w B; √ε W_u]`, `(6 + k) × k`: `J(u) = ‖A u − b‖²`.
    pub stacked: DMatrix<f64>,
    /// `cond(A)`, the ratio of its extreme singular values.
    pub condition: f64,
    /// The weights in use: the given ones with the defaults filled in (`W_u = 1/(u_max − u_min)`
    /// and `u_pref` the command nearest zero in range where the given lists were empty).
    pub weights: Weights,
    /// The unconstrained minimizer is `pinv_wrench · w + pinv_offset` (k×6 and k): `A⁺ b` from a
    /// QR of `A`, split into its parts in `w` and in `u_pref`.
    pinv_wrench: DMatrix<f64>,
    pinv_offset: DVector<f64>,
}

impl AllocationProblem {
    /// Checks the weights and forms `H`.
    pub fn new(effectiveness: Effectiveness, weights: &Weights) -> Result<Self, AllocError> {
        let k = effectiveness.len();
        let bad = |field: &str, reason: String| AllocError::Invalid {
            field: format!("weights.{field}"),
            reason,
        };
        for (i, &w) in weights.axis.iter().enumerate() {
            if !(w.is_finite() && w >= 0.0) {
                return Err(bad(
                    &format!("axis[{i}]"),
                    format!("must be finite and >= 0, got {w}"),
                ));
            }
        }
        let eps = weights.regularization;
        if !(eps.is_finite() && eps > 0.0) {
            return Err(bad(
                "regularization",
                format!("must be finite and > 0, got {eps}"),
            ));
        }
        let (lo, hi) = (&effectiveness.lower, &effectiveness.upper);
        if let Some(i) =
            (0..k).find(|&i| lo[i].partial_cmp(&hi[i]) != Some(std::cmp::Ordering::Less))
        {
            return Err(AllocError::Invalid {
                field: format!("actuators[{i}]"),
                reason: format!("bounds need min < max, got [{}, {}]", lo[i], hi[i]),
            });
        }
        let wu: DVector<f64> = match weights.actuator.len() {
            0 => DVector::from_fn(k, |i, _| 1.0 / (hi[i] - lo[i])),
            n if n == k => DVector::from_column_slice(&weights.actuator),
            n => {
                return Err(bad(
                    "actuator",
                    format!("has {n} entries, the vehicle has {k} actuators"),
                ));
            }
        };
        if let Some(i) = (0..k).find(|&i| !(wu[i].is_finite() && wu[i] > 0.0)) {
            return Err(bad(
                &format!("actuator[{i}]"),
                format!("must be finite and > 0, got {}", wu[i]),
            ));
        }
        let preferred: DVector<f64> = match weights.preferred.len() {
            0 => DVector::from_fn(k, |i, _| 0.0f64.clamp(lo[i], hi[i])),
            n if n == k => DVector::from_column_slice(&weights.preferred),
            n => {
                return Err(bad(
                    "preferred",
                    format!("has {n} entries, the vehicle has {k} actuators"),
                ));
            }
        };
        if let Some(i) = (0..k).find(|&i| !preferred[i].is_finite()) {
            return Err(bad(
                &format!("preferred[{i}]"),
                format!("is not finite ({})", preferred[i]),
            ));
        }
        let axis_weight_sq = Vector6::from_iterator(weights.axis.iter().map(|w| w * w));
        let reg_weight_sq = wu.map(|w| eps * w * w);
        let b = &effectiveness.matrix;
        let hessian = b.transpose()
            * DMatrix::from_diagonal(&DVector::from_column_slice(axis_weight_sq.as_slice()))
            * b
            + DMatrix::from_diagonal(&reg_weight_sq);
        let sqrt_eps = eps.sqrt();
        let stacked = DMatrix::from_fn(6 + k, k, |i, j| {
            if i < 6 {
                weights.axis[i] * b[(i, j)]
            } else if i - 6 == j {
                sqrt_eps * wu[j]
            } else {
                0.0
            }
        });
        let sv = stacked.singular_values();
        // AᵀA ⪰ ε W_u², so σ_min ≥ √ε min W_u: a computed σ_min below that (0 in floating point
        // for a tiny ε) is round-off, and the bound is what the regularization guarantees.
        let floor = sqrt_eps * wu.min();
        let (smax, smin) = (sv.max(), sv.min().max(floor));
        let condition = smax / smin;
        if !(condition.is_finite() && condition <= MAX_CONDITION) {
            // In logarithms, so that neither the figure nor the suggestion overflows.
            let log_condition = smax.ln() - smin.ln();
            // σ_min grows as √ε where the regularization sets it: the ε that brings the
            // condition number down to the bound.
            let log_needed = eps.ln() + 2.0 * (log_condition - MAX_CONDITION.ln());
            let sci = |ln: f64| {
                let e = ln / std::f64::consts::LN_10;
                if e.abs() < 300.0 {
                    format!("{:.1e}", 10f64.powf(e))
                } else {
                    format!("1e{}", e.round())
                }
            };
            let suggestion = if log_needed < f64::MAX.ln() {
                format!(
                    "use at least about {} or smaller axis weights",
                    sci(log_needed)
                )
            } else {
                "no regularization makes it accurate: use smaller axis weights".to_owned()
            };
            return Err(bad(
                "regularization",
                format!(
                    "{eps:e} is too small for these weights and this vehicle: the stacked matrix \
                     [W_w B; √ε W_u] has condition number {} (at most {MAX_CONDITION:e} is \
                     solved accurately); {suggestion}",
                    sci(log_condition)
                ),
            ));
        }
        // A⁺ = R⁻¹ Qᵀ from a thin QR of A (full column rank: the regularization block is).
        let qr = stacked.clone().qr();
        let (q, r) = (qr.q(), qr.r());
        let r_inv = r
            .try_inverse()
            .ok_or_else(|| AllocError::Solver("the stacked matrix is singular".into()))?;
        let pinv = r_inv * q.transpose();
        let pinv_wrench = DMatrix::from_fn(k, 6, |i, j| pinv[(i, j)] * weights.axis[j]);
        let reg_rhs = DVector::from_fn(k, |i, _| sqrt_eps * wu[i] * preferred[i]);
        let pinv_offset = pinv.columns(6, k) * reg_rhs;
        let in_use = Weights {
            axis: weights.axis,
            regularization: eps,
            actuator: wu.iter().copied().collect(),
            preferred: preferred.iter().copied().collect(),
        };
        Ok(Self {
            effectiveness,
            axis_weight_sq,
            reg_weight_sq,
            preferred,
            hessian,
            stacked,
            condition,
            weights: in_use,
            pinv_wrench,
            pinv_offset,
        })
    }

    /// `b = [W_w w; √ε W_u u_pref]` for the desired wrench `w`: `J(u) = ‖A u − b‖²`.
    pub fn stacked_rhs(&self, w: &Vector6<f64>) -> DVector<f64> {
        let k = self.len();
        DVector::from_fn(6 + k, |i, _| {
            if i < 6 {
                self.stacked_row_weight(i) * w[i]
            } else {
                self.stacked[(i, i - 6)] * self.preferred[i - 6]
            }
        })
    }

    /// `W_w`'s diagonal entry for wrench axis `i`.
    fn stacked_row_weight(&self, i: usize) -> f64 {
        self.axis_weight_sq[i].sqrt()
    }

    /// Which commands sit on a bound (within [`crate::allocator::ON_BOUND_RTOL`] of the range),
    /// as [`crate::Allocator::allocate`] reports them.
    pub fn bound_states(&self, commands: &DVector<f64>) -> Vec<crate::BoundState> {
        let mut states = Vec::with_capacity(commands.len());
        self.bound_states_into(commands, &mut states);
        states
    }

    /// [`Self::bound_states`] into `states` (cleared first; no allocation once it has the
    /// capacity).
    pub fn bound_states_into(&self, commands: &DVector<f64>, states: &mut Vec<crate::BoundState>) {
        let e = &self.effectiveness;
        states.clear();
        states.extend((0..commands.len()).map(|i| {
            let tol = crate::allocator::ON_BOUND_RTOL * (e.upper[i] - e.lower[i]);
            if commands[i] <= e.lower[i] + tol {
                crate::BoundState::Lower
            } else if commands[i] >= e.upper[i] - tol {
                crate::BoundState::Upper
            } else {
                crate::BoundState::Free
            }
        }));
    }

    /// Number of actuators.
    pub fn len(&self) -> usize {
        self.effectiveness.len()
    }

    /// Whether the vehicle has no actuators.
    pub fn is_empty(&self) -> bool {
        self.effectiveness.is_empty()
    }

    /// The linear term `c = −(Bᵀ W_w² w + ε W_u² u_pref)` for the desired wrench `w`.
    pub fn linear_term(&self, w: &Vector6<f64>) -> DVector<f64> {
        let ww = w.component_mul(&self.axis_weight_sq);
        -(self.effectiveness.matrix.transpose() * ww
            + self.reg_weight_sq.component_mul(&self.preferred))
    }

    /// The unconstrained minimizer `−H⁻¹ c = A⁺ b`: what each actuator would be asked for
    /// without limits (the "demand" of the saturation report). From a QR of `A`, not from `H`.
    pub fn unconstrained(&self, w: &Vector6<f64>) -> DVector<f64> {
        let mut u = DVector::zeros(self.len());
        self.unconstrained_into(w, &mut u);
        u
    }

    /// [`Self::unconstrained`] with each command clipped to its range: the clipped
    /// pseudo-inverse, and the fallback of a solver that has no answer of its own.
    pub fn clipped_unconstrained(&self, w: &Vector6<f64>) -> DVector<f64> {
        let e = &self.effectiveness;
        self.unconstrained(w)
            .zip_zip_map(&e.lower, &e.upper, |u, lo, hi| u.clamp(lo, hi))
    }

    /// [`Self::unconstrained`] into `u` (no allocation when it has one entry per actuator).
    pub fn unconstrained_into(&self, w: &Vector6<f64>, u: &mut DVector<f64>) {
        if u.len() != self.len() {
            *u = DVector::zeros(self.len());
        }
        self.pinv_wrench.mul_to(w, u);
        *u += &self.pinv_offset;
    }

    /// `J(u)`.
    pub fn objective(&self, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
        let r = self.effectiveness.wrench(u) - w;
        let axes: f64 = r
            .iter()
            .zip(self.axis_weight_sq.iter())
            .map(|(r, q)| r * r * q)
            .sum();
        let regularization: f64 = u
            .iter()
            .zip(self.preferred.iter())
            .zip(self.reg_weight_sq.iter())
            .map(|((u, p), q)| (u - p) * (u - p) * q)
            .sum();
        axes + regularization
    }

    /// `∇J(u) = 2 (H u + c)`.
    pub fn gradient(&self, u: &DVector<f64>, c: &DVector<f64>) -> DVector<f64> {
        (&self.hessian * u + c) * 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    fn tug(eps: f64) -> Result<AllocationProblem, AllocError> {
        let weights = Weights {
            regularization: eps,
            ..Weights::default()
        };
        AllocationProblem::new(presets::space_tug().effectiveness().unwrap(), &weights)
    }

    /// A regularization too small for the vehicle is refused at setup, naming the field and the
    /// condition number, instead of failing at solve time; 1e-16 on the redundant tug is not
    /// too small for a QR of `A` (it was for a Cholesky of `H`, whose condition is the square).
    #[test]
    fn a_too_small_regularization_is_refused_at_setup() {
        let e = tug(1e-30).unwrap_err().to_string();
        assert!(
            e.starts_with("weights.regularization 1e-30 is too small"),
            "{e}"
        );
        assert!(e.contains("condition number"), "{e}");
        // On the 12-thruster tug σ_min is 0 in floating point at ε = 1e-30: the figure and the
        // suggestion come from the bound σ_min ≥ √ε min W_u, finite, and the suggestion works.
        let tug12 = |eps: f64| {
            let weights = Weights {
                regularization: eps,
                ..Weights::default()
            };
            AllocationProblem::new(
                presets::by_name("space-tug-12")
                    .unwrap()
                    .effectiveness()
                    .unwrap(),
                &weights,
            )
        };
        let e = tug12(1e-30).unwrap_err().to_string();
        assert!(!e.contains("inf") && !e.contains("NaN"), "{e}");
        let suggested: f64 = e
            .split("use at least about ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("no suggestion in {e}"));
        assert!(tug12(suggested * 4.0).is_ok(), "{suggested}: {e}");
        let p = tug(1e-16).unwrap();
        assert!(p.condition <= MAX_CONDITION, "{}", p.condition);
        // cond(A) ≈ 2.3e8, so cond(H) ≈ 5e16: H does not even factor.
        assert!(p.condition > 1e8 && p.condition < 1e9, "{}", p.condition);
        assert!(p.hessian.clone().cholesky().is_none());
        use crate::Allocator;
        let mut s = crate::ActiveSet::new(p).unwrap();
        let w = Vector6::new(0.5, -0.3, 0.2, 0.4, 0.1, -0.2);
        assert_eq!(s.allocate(&w).unwrap().status, crate::Status::Solved);
    }

    /// `J(u) = ‖A u − b‖²` is the QP's objective, and the closed form is its unconstrained
    /// minimizer: `Aᵀ(A u − b) = 0`.
    #[test]
    fn the_stacked_form_is_the_objective() {
        let p = tug(1e-6).unwrap();
        let w = Vector6::new(0.3, -0.2, 0.1, 0.05, -0.02, 0.01);
        let u = DVector::from_fn(p.len(), |i, _| 0.1 * i as f64 - 0.2);
        let r = &p.stacked * &u - p.stacked_rhs(&w);
        assert!((r.norm_squared() - p.objective(&u, &w)).abs() <= 1e-12 * p.objective(&u, &w));
        let star = p.unconstrained(&w);
        let g = p.stacked.transpose() * (&p.stacked * &star - p.stacked_rhs(&w));
        assert!(
            g.amax() <= 1e-12 * p.stacked.norm() * p.stacked_rhs(&w).norm(),
            "{g}"
        );
    }
}
