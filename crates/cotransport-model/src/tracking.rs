//! Reference motion, attitude error and the composite error `s` (docs/model.md §3).
//!
//! ```text
//! R_e = R_dᵀ R,   e_R = vee(Pa(R_e))                       attitude error, desired frame
//! ξ_r = [ ṗ_d + β (p_d − p) ;  ω_d − β R_d e_R ]           reference twist
//! s   = ξ − ξ_r                                             composite error
//! ė_R = ½ (tr(R_e) I − R_e) u,   u = R_dᵀ (ω − ω_d)        since Ṙ_e = (u×) R_e
//! ξ̇_r = [ p̈_d + β (ṗ_d − v) ;  ω̇_d − β (ω_d × R_d e_R + R_d ė_R) ]
//! ```
//!
//! `ξ̇_r` depends on the measured twist but not on the measured acceleration, so the controller
//! never needs to differentiate a measurement.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::dynamics::{angular, linear, stack};
use crate::so3::{pa, vee};

/// The measured state of the payload at `P_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyState {
    /// Position `p` of `P_s` in the world frame, m.
    pub position: Vector3<f64>,
    /// Orientation `R` (body to world).
    pub rotation: Rotation3<f64>,
    /// World twist at `P_s`, `ξ = [v; ω]`, m/s and rad/s.
    pub twist: Vector6<f64>,
}

/// The desired pose of `P_s` with its first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Desired position `p_d`, world frame, m.
    pub position: Vector3<f64>,
    /// Desired orientation `R_d` (body to world).
    pub rotation: Rotation3<f64>,
    /// `ṗ_d`, m/s.
    pub velocity: Vector3<f64>,
    /// Desired world angular velocity `ω_d` (`Ṙ_d = (ω_d×) R_d`), rad/s.
    pub angular_velocity: Vector3<f64>,
    /// `p̈_d`, m/s².
    pub acceleration: Vector3<f64>,
    /// `ω̇_d`, rad/s².
    pub angular_acceleration: Vector3<f64>,
}

impl Reference {
    /// Holding a pose: zero velocities and accelerations.
    pub fn hold(position: Vector3<f64>, rotation: Rotation3<f64>) -> Self {
        Self {
            position,
            rotation,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }
}

/// The attitude error `e_R = vee(Pa(R_dᵀ R))` (dimensionless; `|e_R| = sin θ` for the error angle
/// `θ`), returned with `R_e = R_dᵀ R`.
pub fn attitude_error(rd: &Rotation3<f64>, r: &Rotation3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let re = rd.matrix().transpose() * r.matrix();
    (re, vee(&pa(&re)))
}

/// `ė_R = ½ (tr(R_e) I − R_e) u` for `Ṙ_e = (u×) R_e`, 1/s.
pub fn attitude_error_rate(re: &Matrix3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    (Matrix3::identity() * re.trace() - re) * u * 0.5
}

/// Every error the controller and the reports use, for one state and reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackingError {
    /// `p − p_d`, m.
    pub position_error: Vector3<f64>,
    /// `e_R = vee(Pa(R_e))`, dimensionless.
    pub attitude_error: Vector3<f64>,
    /// The paper's rotation metric `tr(R_e) − 3` (0 when aligned, −4 at a half turn).
    pub rotation_metric: f64,
    /// `ξ_r`, m/s and rad/s.
    pub reference_twist: Vector6<f64>,
    /// `ξ̇_r`, m/s² and rad/s².
    pub reference_twist_rate: Vector6<f64>,
    /// `s = ξ − ξ_r`, m/s and rad/s.
    pub s: Vector6<f64>,
}

impl TrackingError {
    /// The errors of `state` against `reference` with the error gain `beta` (1/s, > 0; it sets the
    /// rate `e^{−βt}` at which `p − p_d` and `e_R` decay once `s = 0`; typically 0.5–5).
    pub fn new(state: &BodyState, reference: &Reference, beta: f64) -> Self {
        let rd = reference.rotation;
        let (re, e_r) = attitude_error(&rd, &state.rotation);
        let (v, w) = (linear(&state.twist), angular(&state.twist));
        let rd_er = rd * e_r;
        let u = rd.inverse() * (w - reference.angular_velocity);
        let e_r_dot = attitude_error_rate(&re, &u);

        let position_error = state.position - reference.position;
        let reference_twist = stack(
            &(reference.velocity - position_error * beta),
            &(reference.angular_velocity - rd_er * beta),
        );
        let reference_twist_rate = stack(
            &(reference.acceleration + (reference.velocity - v) * beta),
            &(reference.angular_acceleration
                - (reference.angular_velocity.cross(&rd_er) + rd * e_r_dot) * beta),
        );
        Self {
            position_error,
            attitude_error: e_r,
            rotation_metric: re.trace() - 3.0,
            reference_twist,
            reference_twist_rate,
            s: state.twist - reference_twist,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::{exp, hat};
    use crate::strategies::{rotation, unit_vector, vector3};
    use proptest::prelude::*;

    /// A state and a reference that each turn about a fixed world axis with constant angular
    /// acceleration and translate with constant acceleration: closed-form pose and twist at any t.
    #[derive(Debug, Clone)]
    struct Motion {
        p0: Vector3<f64>,
        v0: Vector3<f64>,
        acc: Vector3<f64>,
        r0: Rotation3<f64>,
        axis: Vector3<f64>,
        w0: f64,
        dw: f64,
    }

    impl Motion {
        fn pose(&self, t: f64) -> (Vector3<f64>, Rotation3<f64>, Vector3<f64>, Vector3<f64>) {
            let p = self.p0 + self.v0 * t + self.acc * (0.5 * t * t);
            let angle = self.w0 * t + 0.5 * self.dw * t * t;
            let r = exp(&(self.axis * angle)) * self.r0;
            (
                p,
                r,
                self.v0 + self.acc * t,
                self.axis * (self.w0 + self.dw * t),
            )
        }
        fn state(&self, t: f64) -> BodyState {
            let (p, r, v, w) = self.pose(t);
            BodyState {
                position: p,
                rotation: r,
                twist: stack(&v, &w),
            }
        }
        fn reference(&self, t: f64) -> Reference {
            let (p, r, v, w) = self.pose(t);
            Reference {
                position: p,
                rotation: r,
                velocity: v,
                angular_velocity: w,
                acceleration: self.acc,
                angular_acceleration: self.axis * self.dw,
            }
        }
    }

    fn motion() -> impl Strategy<Value = Motion> {
        (
            vector3(2.0),
            vector3(2.0),
            vector3(3.0),
            rotation(),
            unit_vector(),
            -2.0..2.0f64,
            -2.0..2.0f64,
        )
            .prop_map(|(p0, v0, acc, r0, axis, w0, dw)| Motion {
                p0,
                v0,
                acc,
                r0,
                axis: axis.into_inner(),
                w0,
                dw,
            })
    }

    /// Fourth-order central difference of `f` at `t`.
    fn derivative<F: Fn(f64) -> Vector6<f64>>(f: F, t: f64, h: f64) -> Vector6<f64> {
        (f(t - 2.0 * h) - f(t - h) * 8.0 + f(t + h) * 8.0 - f(t + 2.0 * h)) / (12.0 * h)
    }

    proptest! {
        /// `ξ̇_r` equals the time derivative of `ξ_r` along the motion (docs/model.md §3).
        #[test]
        fn reference_twist_rate_is_the_derivative_of_the_reference_twist(
            body in motion(), desired in motion(), beta in 0.1..5.0f64, t in 0.0..1.0f64,
        ) {
            let xi_r = |t: f64| TrackingError::new(&body.state(t), &desired.reference(t), beta).reference_twist;
            let fd = derivative(xi_r, t, 1e-3);
            let exact = TrackingError::new(&body.state(t), &desired.reference(t), beta).reference_twist_rate;
            prop_assert!((fd - exact).norm() <= 1e-7 * (1.0 + exact.norm()), "fd {fd} exact {exact}");
        }

        /// `Ṙ_e = (u×) R_e` with `u = R_dᵀ(ω − ω_d)`, and `ė_R` is the derivative of `e_R`.
        #[test]
        fn attitude_error_kinematics(body in motion(), desired in motion(), t in 0.0..1.0f64) {
            let h = 1e-4;
            let re = |t: f64| attitude_error(&desired.reference(t).rotation, &body.state(t).rotation);
            let (re0, _) = re(t);
            let u = desired.reference(t).rotation.inverse()
                * (angular(&body.state(t).twist) - desired.reference(t).angular_velocity);
            let re_dot_fd = (re(t + h).0 - re(t - h).0) / (2.0 * h);
            prop_assert!((re_dot_fd - hat(&u) * re0).norm() <= 1e-6 * (1.0 + u.norm()).powi(3));
            let er_dot_fd = (re(t + h).1 - re(t - h).1) / (2.0 * h);
            prop_assert!((er_dot_fd - attitude_error_rate(&re0, &u)).norm() <= 1e-6 * (1.0 + u.norm()).powi(3));
        }

        /// `|e_R| = sin θ` and `tr(R_e) − 3 = 2 (cos θ − 1)` for the error angle θ.
        #[test]
        fn attitude_error_and_rotation_metric_measure_the_error_angle(
            rd in rotation(), axis in unit_vector(), theta in 0.0..std::f64::consts::PI,
        ) {
            let r = rd * exp(&(axis.into_inner() * theta));
            let e = TrackingError::new(
                &BodyState { position: Vector3::zeros(), rotation: r, twist: Vector6::zeros() },
                &Reference::hold(Vector3::zeros(), rd),
                1.0,
            );
            prop_assert!((e.attitude_error.norm() - theta.sin()).abs() <= 1e-14);
            prop_assert!((e.rotation_metric - 2.0 * (theta.cos() - 1.0)).abs() <= 1e-14);
            // e_R points along the error axis, expressed in the desired frame
            prop_assert!((e.attitude_error - axis.into_inner() * theta.sin()).norm() <= 1e-14);
        }

        /// `s = 0` implies exponential convergence (docs/model.md §3): on the manifold `s = 0` the
        /// position error decays as `e^{−βt}` and the attitude error angle obeys
        /// `θ̇ = −β sin θ`, i.e. `tan(θ/2) = tan(θ₀/2) e^{−βt}`. Build the state from that closed
        /// form along an arbitrary desired motion and check that its composite error is zero.
        #[test]
        fn zero_composite_error_means_exponential_convergence(
            desired in motion(), e0 in vector3(1.0), axis in unit_vector(),
            theta0 in 0.0..3.0f64, beta in 0.1..5.0f64, t in 0.0..2.0f64,
        ) {
            let n = axis.into_inner();
            let theta = |t: f64| 2.0 * ((theta0 / 2.0).tan() * (-beta * t).exp()).atan();
            let theta_dot = -beta * theta(t).sin();
            let rf = desired.reference(t);
            let state = BodyState {
                position: rf.position + e0 * (-beta * t).exp(),
                rotation: rf.rotation * exp(&(n * theta(t))),
                twist: stack(
                    &(rf.velocity - e0 * (beta * (-beta * t).exp())),
                    &(rf.angular_velocity + rf.rotation * n * theta_dot),
                ),
            };
            let e = TrackingError::new(&state, &rf, beta);
            prop_assert!(e.s.norm() <= 1e-13 * (1.0 + state.twist.norm()), "s = {}", e.s);
            // and the closed form is the solution of θ̇ = −β sin θ (checked by central difference)
            let h = 1e-5;
            let fd = (theta(t + h) - theta(t - h)) / (2.0 * h);
            prop_assert!((fd - theta_dot).abs() <= 1e-8);
        }

        /// On the reference (same pose and twist) every error vanishes, and `s` is `ξ − ξ_r`.
        #[test]
        fn errors_vanish_on_the_reference(m in motion(), beta in 0.1..5.0f64, t in 0.0..1.0f64) {
            let e = TrackingError::new(&m.state(t), &m.reference(t), beta);
            prop_assert!(e.position_error.norm() == 0.0);
            prop_assert!(e.attitude_error.norm() <= 1e-15);
            prop_assert!(e.s.norm() <= 1e-14 * (1.0 + m.state(t).twist.norm()));
        }
    }
}
