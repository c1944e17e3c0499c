//! The stateless law of one agent (docs/model.md §4, §7): measurement, reference and estimates
//! to the desired wrench, the damping in each feedback form, and the adaptation rates. The agent
//! that holds the estimates and steps them is [`crate::agent`]; the noise's bias on the rates is
//! [`crate::noise`]. Both build on this module, which depends on neither.

use cotransport_model::dynamics::{angular, linear, stack};
use cotransport_model::{
    BodyState, Gravity, ParamVector, Reference, Regressor, TrackingError, regressor,
};
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::gains::Feedback;
use crate::{ControlError, Gains};

/// An agent's estimates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimates {
    /// `â_i`: its share of the composite's 10-vector `a` (true value `a/n`), kg, kg m, kg m².
    pub a: ParamVector,
    /// `d̂_i`: the point where it applies its wrench (its centre of mass) relative to `P_s`, in
    /// the payload frame B, m.
    pub d: Vector3<f64>,
}

/// The rates of the estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimateRates {
    /// `â̇_i`, per second.
    pub a: ParamVector,
    /// `ḋ̂_i`, m/s.
    pub d: Vector3<f64>,
}

/// What the law computes at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput {
    /// The errors (`s`, `ξ_r`, `ξ̇_r`, `e_R`, …).
    pub tracking: TrackingError,
    /// The regressor `Y(R, ξ, ξ_r, ξ̇_r)`.
    pub regressor: Regressor,
    /// `ŵ_i = Y â_i − D_i s`: desired wrench about `P_s`, world frame, N and N·m.
    pub wrench: Vector6<f64>,
    /// `[f_i; τ_i]`: the wrench to apply about the agent's own point, world frame, N and N·m.
    pub applied: Vector6<f64>,
    /// The fraction `κ` of `K`'s torque block the damping used (1 but under
    /// [`Feedback::MarginAware`]).
    pub kappa: f64,
}

/// The damping term `D_i s` of the law, about `P_s`, world frame (N, N·m): `K s` for
/// [`Feedback::MeasurementPoint`]; for [`Feedback::OwnPoint`], with `r = R d̂_i`,
/// `G_iᵀ s = [s_v + s_ω × r; s_ω]` (the error twist at the agent's point) and
/// `G_i w = [w_f; w_τ + r × w_f]` (a wrench at the agent's point, moved to `P_s`); for
/// [`Feedback::MarginAware`], the same with `K` replaced by `S K S`, `S = diag(I, √κ I)`: the
/// torque block scaled by `κ` (`kappa`, in `[0, 1]`; ignored by the other two).
pub fn damping_wrench(
    gains: &Gains,
    rotation: &Rotation3<f64>,
    d_hat: &Vector3<f64>,
    s: &Vector6<f64>,
    kappa: f64,
) -> Vector6<f64> {
    match gains.feedback {
        Feedback::MeasurementPoint => gains.k * s,
        Feedback::OwnPoint | Feedback::MarginAware => {
            let r = rotation * d_hat;
            let at_point = stack(&(linear(s) + angular(s).cross(&r)), &angular(s));
            let w = scaled_k(gains, kappa) * at_point;
            stack(&linear(&w), &(angular(&w) + r.cross(&linear(&w))))
        }
    }
}

/// `K`, or `S K S` with `S = diag(I, √κ I)` under [`Feedback::MarginAware`].
fn scaled_k(gains: &Gains, kappa: f64) -> Matrix6<f64> {
    match gains.feedback {
        Feedback::MarginAware if kappa != 1.0 => {
            let root = kappa.sqrt();
            let s = Vector6::new(1.0, 1.0, 1.0, root, root, root);
            Matrix6::from_fn(|i, j| s[i] * gains.k[(i, j)] * s[j])
        }
        _ => gains.k,
    }
}

/// `G = [I 0; (r×) I]`: a wrench applied at the point `r` (world frame, from `P_s`) as the same
/// wrench about `P_s`. `Gᵀ` maps a twist at `P_s` to the twist at the point.
pub fn point_to_reference(r: &Vector3<f64>) -> Matrix6<f64> {
    let mut g = Matrix6::identity();
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&Matrix3::new(
        0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0,
    ));
    g
}

/// The damping matrix `D_i` of [`damping_wrench`] as a 6×6 matrix, built from `G` explicitly:
/// `K`, or `G_i K G_iᵀ` with `G_i` = [`point_to_reference`]`(R d̂_i)` (`S K S` in place of `K`
/// under [`Feedback::MarginAware`]). Symmetric positive semi-definite whenever `K` is positive
/// definite and `κ ≥ 0` (definite for `κ > 0`). For the proof's prediction `V̇ = −Σ sᵀ D_i s`
/// and for linearizations.
pub fn damping_matrix(
    gains: &Gains,
    rotation: &Rotation3<f64>,
    d_hat: &Vector3<f64>,
    kappa: f64,
) -> Matrix6<f64> {
    match gains.feedback {
        Feedback::MeasurementPoint => gains.k,
        Feedback::OwnPoint | Feedback::MarginAware => {
            let g = point_to_reference(&(rotation * d_hat));
            g * scaled_k(gains, kappa) * g.transpose()
        }
    }
}

/// The stateless law: measurement, reference and estimates to wrench, with the torque damping
/// scaled by `kappa` under [`Feedback::MarginAware`] (pass 1 otherwise).
pub fn control_law(
    gains: &Gains,
    gravity: Gravity,
    state: &BodyState,
    reference: &Reference,
    estimates: &Estimates,
    kappa: f64,
) -> LawOutput {
    let tracking = TrackingError::new(state, reference, gains.beta);
    let y = regressor(
        &state.rotation,
        &state.twist,
        &tracking.reference_twist,
        &tracking.reference_twist_rate,
        gravity,
    );
    let wrench =
        y * estimates.a - damping_wrench(gains, &state.rotation, &estimates.d, &tracking.s, kappa);
    let f = linear(&wrench);
    let arm = state.rotation * estimates.d;
    let applied = stack(&f, &(angular(&wrench) - arm.cross(&f)));
    LawOutput {
        tracking,
        regressor: y,
        wrench,
        applied,
        kappa,
    }
}

/// The adaptation rates `â̇_i = −Γ_a Yᵀ s`, `ḋ̂_i = Γ_d Rᵀ (f̂_i × s_ω)`.
pub fn adaptation_rates(gains: &Gains, state: &BodyState, out: &LawOutput) -> EstimateRates {
    let s = &out.tracking.s;
    let a = -(gains.gamma_a * (out.regressor.transpose() * s));
    let d = gains.gamma_d * (state.rotation.inverse() * linear(&out.wrench).cross(&angular(s)));
    EstimateRates { a, d }
}

/// A control period `dt` (s) must be finite and positive.
pub(crate) fn check_period(dt: f64) -> Result<(), ControlError> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(ControlError::NotPositive {
            field: "dt",
            value: dt,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law's cheap own-point damping (cross products) equals `G K Gᵀ s` built from `G`, and
    /// its local part at the agent's point is `−K Gᵀ s`: no lever arm.
    #[test]
    fn own_point_damping_is_g_k_g_transpose() {
        let gains = Gains {
            feedback: Feedback::OwnPoint,
            k: Matrix6::from_fn(|i, j| if i == j { 10.0 + i as f64 } else { 0.3 }),
            ..Gains::default()
        };
        let rotation = Rotation3::from_scaled_axis(Vector3::new(0.3, -0.5, 0.2));
        let d = Vector3::new(-0.8, 1.2, 0.1);
        let s = Vector6::new(0.1, -0.2, 0.3, 0.05, 0.4, -0.1);
        let fast = damping_wrench(&gains, &rotation, &d, &s, 1.0);
        let g = point_to_reference(&(rotation * d));
        let slow = g * gains.k * g.transpose() * s;
        assert!((fast - slow).norm() <= 1e-13 * slow.norm(), "{fast} {slow}");
        assert!(
            (damping_matrix(&gains, &rotation, &d, 1.0) * s - slow).norm() <= 1e-13 * slow.norm()
        );
        let local = g.try_inverse().unwrap() * fast;
        assert!((local - gains.k * g.transpose() * s).norm() <= 1e-13 * slow.norm());
        // `G` moves a wrench at r to P_s: τ_P = τ + r × f.
        let r = rotation * d;
        let w = Vector6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0);
        let moved = g * w;
        assert!((angular(&moved) - r.cross(&linear(&w))).norm() <= 1e-14);
        let paper = Gains::default();
        assert_eq!(damping_wrench(&paper, &rotation, &d, &s, 0.3), paper.k * s);
    }

    /// Margin-aware damping is `G S K S Gᵀ s` with `S = diag(I, √κ I)`; at `κ = 1` it is the
    /// own-point damping.
    #[test]
    fn margin_aware_damping_scales_the_torque_block() {
        let k = Matrix6::from_fn(|i, j| if i == j { 10.0 + i as f64 } else { 0.3 });
        let gains = Gains {
            feedback: Feedback::MarginAware,
            k,
            ..Gains::default()
        };
        let own = Gains {
            feedback: Feedback::OwnPoint,
            ..gains
        };
        let rotation = Rotation3::from_scaled_axis(Vector3::new(0.3, -0.5, 0.2));
        let d = Vector3::new(-0.8, 1.2, 0.1);
        let s = Vector6::new(0.1, -0.2, 0.3, 0.05, 0.4, -0.1);
        let kappa: f64 = 0.2;
        let root = kappa.sqrt();
        let sv = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, root, root, root));
        let g = point_to_reference(&(rotation * d));
        let slow = g * sv * k * sv * g.transpose() * s;
        let fast = damping_wrench(&gains, &rotation, &d, &s, kappa);
        assert!((fast - slow).norm() <= 1e-13 * slow.norm(), "{fast} {slow}");
        assert_eq!(
            damping_wrench(&gains, &rotation, &d, &s, 1.0),
            damping_wrench(&own, &rotation, &d, &s, 1.0)
        );
    }
}
