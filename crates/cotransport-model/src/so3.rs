//! SO(3) helpers: the hat and vee maps, the skew part `Pa`, and the exponential and logarithm.
//!
//! Conventions (docs/model.md, notation): `hat(x) y = x × y`; `vee` is the inverse of `hat` on skew
//! matrices; `Pa(X) = (X − Xᵀ)/2`. A rotation `R` maps body coordinates to world coordinates, and
//! a world angular velocity `ω` moves it as `Ṙ = hat(ω) R`, so `R(t) = exp(t ω) R(0)` for a
//! constant `ω`.
//!
//! The exponential is Rodrigues' formula `I + a(θ) Φ + b(θ) Φ²` (`Φ = hat(φ)`, `θ = |φ|`,
//! `Φ² = φφᵀ − θ² I`) with
//! `a = sin θ / θ` and `b = (1 − cos θ)/θ²` from their Taylor series below
//! [`EXP_SERIES_BELOW`] (the step of a rigid body's integrator, where no `sin`/`cos` is needed)
//! and from `sin(θ/2)`, `cos(θ/2)` above (`b = 2 sin²(θ/2)/θ²`, no cancellation). The
//! logarithm is written here because nalgebra's `scaled_axis` loses accuracy at both ends: its
//! angle comes from `acos` (relative error `≈ ε/θ²` for small `θ`) and its axis from the skew part
//! alone (ill-conditioned as `θ → π`).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// The skew matrix of `x`: `hat(x) y = x × y`.
#[inline]
pub fn hat(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// The inverse of [`hat`] on skew matrices: reads `[X₃₂, X₁₃, X₂₁]`.
///
/// On a matrix that is not skew it reads those three entries and ignores the rest; apply [`pa`]
/// first to take the skew part (`vee(Pa(X))`), as the attitude error does.
#[inline]
pub fn vee(x: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(x[(2, 1)], x[(0, 2)], x[(1, 0)])
}

/// The skew-symmetric part `Pa(X) = (X − Xᵀ)/2`.
#[inline]
pub fn pa(x: &Matrix3<f64>) -> Matrix3<f64> {
    (x - x.transpose()) * 0.5
}

/// Below this angle, rad, [`exp`] takes `sin θ / θ` and `(1 − cos θ)/θ²` from their series to
/// `θ⁸`: the first term left out is below `θ¹⁰/11! < 3·10⁻¹⁸` of the leading one.
pub const EXP_SERIES_BELOW: f64 = 0.1;

/// The exponential map: the rotation by `|φ|` radians about `φ/|φ|` (`exp(hat(φ))`), by
/// Rodrigues' formula (module docs).
#[inline]
pub fn exp(phi: &Vector3<f64>) -> Rotation3<f64> {
    let t2 = phi.norm_squared();
    let (a, b) = if t2 < EXP_SERIES_BELOW * EXP_SERIES_BELOW {
        (
            1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0))),
            0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0)))),
        )
    } else {
        let t = t2.sqrt();
        let (s, c) = (0.5 * t).sin_cos();
        (2.0 * s * c / t, 2.0 * s * s / t2)
    };
    // Φ² = φφᵀ − θ² I, written out.
    let (x, y, z) = (phi.x, phi.y, phi.z);
    let d = 1.0 - b * t2;
    Rotation3::from_matrix_unchecked(Matrix3::new(
        d + b * x * x,
        b * x * y - a * z,
        b * x * z + a * y,
        b * x * y + a * z,
        d + b * y * y,
        b * y * z - a * x,
        b * x * z - a * y,
        b * y * z + a * x,
        d + b * z * z,
    ))
}

/// The logarithm: the rotation vector `φ` with `|φ| ∈ [0, π]` and `exp(φ) = R`.
///
/// Accurate to round-off over the whole range. At exactly `θ = π` the sign of the axis is not
/// determined by `R`; either sign is returned.
pub fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    // 2 sin θ n = vee(R − Rᵀ), 2 cos θ = tr R − 1; atan2 keeps θ accurate for every angle.
    let skew = vee(&(m - m.transpose()));
    let sin2 = skew.norm();
    let cos2 = m.trace() - 1.0;
    let theta = sin2.atan2(cos2);
    if theta < 1e-4 {
        // θ/(2 sin θ) = ½ (1 + θ²/6 + 7θ⁴/360 + …); the θ⁴ term is below round-off here.
        return skew * (0.5 * (1.0 + theta * theta / 6.0));
    }
    if theta < 3.0 {
        return skew * (theta / sin2);
    }
    // Near π the skew part vanishes: take the axis from the symmetric part,
    // (R + Rᵀ)/2 − cos θ I = (1 − cos θ) n nᵀ, using its largest column, and the sign from the
    // skew part.
    let cos_t = 0.5 * cos2;
    let s = (m + m.transpose()) * 0.5 - Matrix3::identity() * cos_t;
    let k = (0..3)
        .max_by(|&i, &j| s[(i, i)].total_cmp(&s[(j, j)]))
        .unwrap_or(0);
    let mut axis = s.column(k).into_owned();
    axis /= axis.norm();
    if axis.dot(&skew) < 0.0 {
        axis = -axis;
    }
    axis * theta
}

/// The left Jacobian of SO(3), `J_l(φ) = I + (1 − cos θ)/θ² Φ + (θ − sin θ)/θ³ Φ²`
/// (`Φ = hat(φ)`, `θ = |φ|`; series below [`EXP_SERIES_BELOW`]): to first order in `δ`,
/// `exp(φ + δ) = exp(J_l(φ) δ) exp(φ)`.
pub fn left_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = phi.norm_squared();
    let (b, c) = if t2 < EXP_SERIES_BELOW * EXP_SERIES_BELOW {
        (
            0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0)))),
            (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0)))) / 6.0,
        )
    } else {
        let t = t2.sqrt();
        let s = (0.5 * t).sin();
        (2.0 * s * s / t2, (t - t.sin()) / (t2 * t))
    };
    let h = hat(phi);
    Matrix3::identity() + h * b + h * h * c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategies::{rotation, vector3};
    use proptest::prelude::*;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    proptest! {
        #[test]
        fn hat_is_the_cross_product(x in vector3(10.0), y in vector3(10.0)) {
            prop_assert!((hat(&x) * y - x.cross(&y)).norm() <= 1e-14 * (1.0 + x.norm() * y.norm()));
        }

        #[test]
        fn hat_is_skew_and_vee_inverts_it(x in vector3(10.0)) {
            let h = hat(&x);
            prop_assert_eq!(h.transpose(), -h);
            prop_assert_eq!(vee(&h), x);
            prop_assert_eq!(vee(&pa(&h)), x);
        }

        #[test]
        fn pa_is_the_idempotent_skew_part(x in rotation(), y in vector3(3.0)) {
            let a = x.matrix() + y * y.transpose();
            let p = pa(&a);
            prop_assert!(close(&p.transpose(), &-p, 0.0));
            prop_assert!(close(&pa(&p), &p, 1e-15));
            prop_assert!(close(&(p + (a + a.transpose()) * 0.5), &a, 1e-14));
        }

        #[test]
        fn conjugating_hat_rotates_its_vector(r in rotation(), x in vector3(10.0)) {
            let lhs = r.matrix() * hat(&x) * r.matrix().transpose();
            prop_assert!(close(&lhs, &hat(&(r * x)), 1e-13 * (1.0 + x.norm())));
        }

        /// `(u×) A + Aᵀ (u×) = ((tr A · I − A) u)×` for every 3×3 `A`: the identity behind the
        /// attitude-error rate of docs/model.md §3.
        #[test]
        fn hat_anticommutator_identity(r in rotation(), y in vector3(2.0), u in vector3(5.0)) {
            let a = r.matrix() * 1.5 + y * r.matrix().column(0).transpose();
            let lhs = hat(&u) * a + a.transpose() * hat(&u);
            let rhs = hat(&((Matrix3::identity() * a.trace() - a) * u));
            prop_assert!(close(&lhs, &rhs, 1e-13 * (1.0 + u.norm() * a.norm())));
        }

        #[test]
        fn exp_is_a_rotation_and_exp_of_minus_is_its_inverse(phi in vector3(10.0)) {
            let r = exp(&phi);
            let m = r.matrix();
            prop_assert!(close(&(m.transpose() * m), &Matrix3::identity(), 1e-14));
            prop_assert!((m.determinant() - 1.0).abs() <= 1e-14);
            prop_assert!(close(&(m * exp(&-phi).matrix()), &Matrix3::identity(), 1e-14));
        }

        /// Rodrigues' formula here (series below [`EXP_SERIES_BELOW`]) against nalgebra's
        /// rotation about a normalised axis, at angles on both sides of the switch.
        #[test]
        fn exp_matches_nalgebras_axis_angle_rotation(
            axis in crate::strategies::unit_vector(),
            theta in prop_oneof![
                0.0..1e-6,
                0.0..EXP_SERIES_BELOW,
                (EXP_SERIES_BELOW * (1.0 - 1e-9))..(EXP_SERIES_BELOW * (1.0 + 1e-9)),
                0.0..10.0,
            ],
        ) {
            let ours = exp(&(axis.into_inner() * theta));
            let theirs = Rotation3::from_axis_angle(&axis, theta);
            prop_assert!(close(ours.matrix(), theirs.matrix(), 4e-16 * (1.0 + theta)), "θ {theta}: {:e}", (ours.matrix() - theirs.matrix()).norm());
        }

        #[test]
        fn log_inverts_exp_inside_the_principal_ball(
            axis in crate::strategies::unit_vector(),
            theta in prop_oneof![0.0..1e-6, 0.0..std::f64::consts::PI, (std::f64::consts::PI - 1e-6)..std::f64::consts::PI],
        ) {
            let phi = axis.into_inner() * theta;
            let back = log(&exp(&phi));
            prop_assert!((back - phi).norm() <= 1e-12 * (1.0 + theta), "phi {phi:?} back {back:?}");
        }

        /// `exp(φ + h δ) exp(φ)ᵀ = exp(h J_l(φ) δ) + O(h²)`: central differences of the
        /// exponential against the left Jacobian, on both sides of the series' switch.
        #[test]
        fn left_jacobian_is_the_derivative_of_exp(
            axis in crate::strategies::unit_vector(),
            theta in prop_oneof![0.0..EXP_SERIES_BELOW, 0.0..3.0],
            delta in vector3(1.0),
        ) {
            let phi = axis.into_inner() * theta;
            let h = 1e-6;
            let plus = exp(&(phi + delta * h)) * exp(&phi).inverse();
            let minus = exp(&(phi - delta * h)) * exp(&phi).inverse();
            let numeric = (log(&plus) - log(&minus)) / (2.0 * h);
            let exact = left_jacobian(&phi) * delta;
            prop_assert!((numeric - exact).norm() <= 1e-8 * (1.0 + delta.norm()), "{numeric:?} {exact:?}");
        }

        #[test]
        fn exp_inverts_log(r in rotation()) {
            let phi = log(&r);
            prop_assert!(phi.norm() <= std::f64::consts::PI + 1e-15);
            prop_assert!(close(exp(&phi).matrix(), r.matrix(), 1e-13));
        }

        /// `d/dt exp(t ω) R |₀ = ω× R`, the kinematics `Ṙ = (ω×) R` of docs/model.md §1.
        #[test]
        fn exp_moves_a_rotation_with_world_angular_velocity(r in rotation(), w in vector3(5.0)) {
            let h = 1e-5;
            let fd = (exp(&(w * h)).matrix() - exp(&(w * -h)).matrix()) * r.matrix() / (2.0 * h);
            prop_assert!(close(&fd, &(hat(&w) * r.matrix()), 1e-8 * (1.0 + w.norm()).powi(3)));
        }
    }

    #[test]
    fn log_of_identity_and_of_half_turns() {
        assert_eq!(log(&Rotation3::identity()), Vector3::zeros());
        for axis in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, -2.0, 0.5).normalize(),
        ] {
            let phi = axis * std::f64::consts::PI;
            let back = log(&exp(&phi));
            // At exactly π either sign of the axis is a correct logarithm.
            assert!(
                (back - phi).norm().min((back + phi).norm()) < 1e-12,
                "{axis:?}: {back:?}"
            );
        }
    }
}
