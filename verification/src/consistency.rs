//! Two consistency checks of the dynamics' terms (docs/model.md §2), both at round-off level:
//!
//! - the regressor: `Y(R, ξ, ξ_r, ξ̇_r) a` against the direct `M ξ̇_r + C ξ_r + g`;
//! - Newton–Euler: `M ξ̇ + C ξ + g` against the direct Newton–Euler equations about the moving
//!   point `P_s`, which use neither `M` nor `C`.
//!
//! Residuals are relative to the sum of the magnitudes of the terms, so they measure round-off
//! against the size of the numbers actually added.

use cotransport_model::{RigidBody, regressor};
use nalgebra::Vector6;

use crate::evidence::{Bound, Check, Outcome};
use crate::model_under_test::DynamicsModel;
use crate::motion::Motion;

/// The tolerance for a round-off-level relative residual: `512 ε ≈ 1.1e-13`. The terms are sums
/// of a few dozen products, each rounded once; measured residuals stay below about `10 ε`.
pub const ROUND_OFF_TOL: f64 = 512.0 * f64::EPSILON;

fn relative(residual: f64, scale: f64) -> f64 {
    if residual == 0.0 {
        0.0
    } else {
        residual / scale
    }
}

/// `‖Y a − (M ξ̇_r + C ξ_r + g)‖ / (‖M ξ̇_r‖ + ‖C ξ_r‖ + ‖g‖)`.
pub fn regressor_residual(model: &dyn DynamicsModel, motion: &Motion) -> f64 {
    let r = &motion.rotation;
    let y = regressor(
        r,
        &motion.twist,
        &motion.reference_twist,
        &motion.reference_twist_rate,
        model.gravity(),
    );
    let terms: [Vector6<f64>; 3] = [
        model.mass_matrix(r) * motion.reference_twist_rate,
        model.coriolis(r, &motion.twist) * motion.reference_twist,
        model.gravity_wrench(r),
    ];
    let direct: Vector6<f64> = terms.iter().sum();
    let scale: f64 =
        terms.iter().map(|t| t.norm()).sum::<f64>() + (y.abs() * model.parameters().abs()).norm();
    relative((y * model.parameters() - direct).norm(), scale)
}

/// `‖(M ξ̇ + C ξ + g) − NE(ξ, ξ̇)‖ / (‖M ξ̇‖ + ‖C ξ‖ + ‖g‖)`.
pub fn newton_euler_residual(model: &dyn DynamicsModel, motion: &Motion) -> f64 {
    let r = &motion.rotation;
    let terms: [Vector6<f64>; 3] = [
        model.mass_matrix(r) * motion.twist_rate,
        model.coriolis(r, &motion.twist) * motion.twist,
        model.gravity_wrench(r),
    ];
    let lhs: Vector6<f64> = terms.iter().sum();
    let direct = RigidBody::from_vector(&model.parameters(), model.gravity()).newton_euler(
        r,
        &motion.twist,
        &motion.twist_rate,
    );
    let scale: f64 = terms.iter().map(|t| t.norm()).sum();
    relative((lhs - direct).norm(), scale)
}

/// The regressor check.
#[derive(Debug, Clone, Copy, Default)]
pub struct RegressorConsistency;

impl Check for RegressorConsistency {
    fn name(&self) -> &'static str {
        "regressor"
    }
    fn property(&self) -> &'static str {
        "Y a = M ξ̇_r + C ξ_r + g"
    }
    fn statistic(&self) -> &'static str {
        "relative residual"
    }
    fn bound(&self) -> Bound {
        Bound::AtMost(ROUND_OFF_TOL)
    }
    fn evaluate(&self, model: &dyn DynamicsModel, motion: &Motion) -> Outcome {
        let value = regressor_residual(model, motion);
        Outcome {
            value,
            ok: self.bound().holds(value),
            figures: vec![],
        }
    }
}

/// The Newton–Euler check.
#[derive(Debug, Clone, Copy, Default)]
pub struct NewtonEulerConsistency;

impl Check for NewtonEulerConsistency {
    fn name(&self) -> &'static str {
        "newton_euler"
    }
    fn property(&self) -> &'static str {
        "M ξ̇ + C ξ + g = Newton–Euler about P_s"
    }
    fn statistic(&self) -> &'static str {
        "relative residual"
    }
    fn bound(&self) -> Bound {
        Bound::AtMost(ROUND_OFF_TOL)
    }
    fn evaluate(&self, model: &dyn DynamicsModel, motion: &Motion) -> Outcome {
        let value = newton_euler_residual(model, motion);
        Outcome {
            value,
            ok: self.bound().holds(value),
            figures: vec![],
        }
    }
}
