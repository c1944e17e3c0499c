//! The allocation QP (MODEL.md §5), one per agent:
//!
//! ```text
//! min_u  J(u) = ‖W_w (B u − w)‖² + ε ‖W_u (u − u_pref)‖²     s.t.  u_min ≤ u ≤ u_max
//!      = uᵀ H u + 2 cᵀ u + const,   H = Bᵀ W_w² B + ε W_u²,   c = −(Bᵀ W_w² w + ε W_u² u_pref)
//! ```
//!
//! `H` depends only on the vehicle and the weights, so it is formed once; only `c` changes with
//! the desired wrench `w`.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Vector6};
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
    /// `H = Bᵀ W_w² B + ε W_u²` (k×k, symmetric positive definite).
    pub hessian: DMatrix<f64>,
    /// Its Cholesky factorization.
    factor: Cholesky<f64, Dyn>,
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
        let factor = hessian
            .clone()
            .cholesky()
            .ok_or_else(|| AllocError::Solver("H is not positive definite".into()))?;
        Ok(Self {
            effectiveness,
            axis_weight_sq,
            reg_weight_sq,
            preferred,
            hessian,
            factor,
        })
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

    /// The unconstrained minimizer `−H⁻¹ c`: what each actuator would be asked for without
    /// limits (the "demand" of the saturation report).
    pub fn unconstrained(&self, w: &Vector6<f64>) -> DVector<f64> {
        -self.factor.solve(&self.linear_term(w))
    }

    /// `J(u)`.
    pub fn objective(&self, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
        let r = self.effectiveness.wrench(u) - w;
        let d = u - &self.preferred;
        r.component_mul(&r).dot(&self.axis_weight_sq) + d.component_mul(&d).dot(&self.reg_weight_sq)
    }

    /// `∇J(u) = 2 (H u + c)`.
    pub fn gradient(&self, u: &DVector<f64>, c: &DVector<f64>) -> DVector<f64> {
        (&self.hessian * u + c) * 2.0
    }
}
