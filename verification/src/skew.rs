//! `Ṁ − 2C` is skew-symmetric (docs/model.md §2): the property that removes `sᵀ(½Ṁ − C)s` from `V̇`.
//!
//! `Ṁ` is obtained by linearizing `M` along the motion, independently of any formula for it: the
//! derivative of `M(exp(t ω×) R)` at `t = 0`, by a fourth-order central difference in the rotation
//! angle `θ = t|ω|`. The step `δθ = 1.5e-3` balances truncation (`δθ⁴/30 ≈ 2e-13`) against
//! round-off (`ε/δθ ≈ 1.5e-13`), relative to `|ω| ‖M‖`, and is independent of `|ω|`. It is
//! cross-checked against the closed form `Ṁ = Ω M − M Ω`. With `N = Ṁ − 2C` the reported
//! statistic is `‖N + Nᵀ‖_F / ‖N‖_F`, so about 1e-13 is round-off and the tolerance 1e-9 leaves
//! four orders of margin while any real error in `C` is O(1).

use cotransport_model::dynamics::{angular, twist_omega};
use cotransport_model::so3::exp;
use nalgebra::{Matrix6, Rotation3, Vector3};

use crate::evidence::{Bound, Check, Figure, Outcome, Reduce};
use crate::model_under_test::DynamicsModel;
use crate::motion::Motion;

/// The step in rotation angle of the central difference, rad.
pub const ANGLE_STEP: f64 = 1.5e-3;

/// The tolerance on `‖N + Nᵀ‖ / ‖N‖` and on the relative `Ṁ` cross-check.
pub const SKEW_TOL: f64 = 1e-9;

/// `Ṁ = d/dt M(exp(t ω×) R) |₀` by a fourth-order central difference.
pub fn mass_matrix_rate(
    model: &dyn DynamicsModel,
    r: &Rotation3<f64>,
    w: &Vector3<f64>,
) -> Matrix6<f64> {
    let speed = w.norm();
    if speed == 0.0 {
        return Matrix6::zeros();
    }
    let axis = w / speed;
    let at = |theta: f64| model.mass_matrix(&(exp(&(axis * theta)) * r));
    let h = ANGLE_STEP;
    let d_theta = (at(-2.0 * h) - at(-h) * 8.0 + at(h) * 8.0 - at(2.0 * h)) / (12.0 * h);
    d_theta * speed
}

/// `‖A‖ / ‖B‖`, with 0/0 read as 0 (both exactly zero: nothing to compare).
fn ratio(a: f64, b: f64) -> f64 {
    if a == 0.0 { 0.0 } else { a / b }
}

/// The figures at one motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkewFigures {
    /// `‖N + Nᵀ‖_F / ‖N‖_F` with `N = Ṁ − 2C`.
    pub skew_ratio: f64,
    /// `‖Ṁ_fd − (ΩM − MΩ)‖_F / ‖ΩM − MΩ‖_F`.
    pub mdot_error: f64,
}

/// Computes the figures at one motion.
pub fn skew_figures(model: &dyn DynamicsModel, motion: &Motion) -> SkewFigures {
    let r = &motion.rotation;
    let xi = &motion.twist;
    let mdot = mass_matrix_rate(model, r, &angular(xi));
    let m = model.mass_matrix(r);
    let om = twist_omega(xi);
    let closed = om * m - m * om;
    let n = mdot - model.coriolis(r, xi) * 2.0;
    SkewFigures {
        skew_ratio: ratio((n + n.transpose()).norm(), n.norm()),
        mdot_error: ratio((mdot - closed).norm(), closed.norm()),
    }
}

/// The check.
#[derive(Debug, Clone, Copy, Default)]
pub struct SkewSymmetry;

impl Check for SkewSymmetry {
    fn name(&self) -> &'static str {
        "skew_symmetry"
    }
    fn property(&self) -> &'static str {
        "Ṁ − 2C skew-symmetric"
    }
    fn statistic(&self) -> &'static str {
        "|N + Nᵀ| / |N|, N = Ṁ − 2C"
    }
    fn bound(&self) -> Bound {
        Bound::AtMost(SKEW_TOL)
    }
    fn evaluate(&self, model: &dyn DynamicsModel, motion: &Motion) -> Outcome {
        let f = skew_figures(model, motion);
        Outcome {
            value: f.skew_ratio,
            ok: self.bound().holds(f.skew_ratio) && f.mdot_error <= SKEW_TOL,
            figures: vec![Figure {
                name: "largest |Ṁ_fd − (ΩM − MΩ)| / |ΩM − MΩ|",
                value: f.mdot_error,
                reduce: Reduce::Max,
            }],
        }
    }
}
