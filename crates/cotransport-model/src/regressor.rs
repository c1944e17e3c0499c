//! The regressor `Y(R, ξ, ξ_r, ξ̇_r)` (6×10) with `Y a = M(R) ξ̇_r + C(R, ξ) ξ_r + g(R)`
//! (docs/model.md §2).
//!
//! Derivation. With `h_W = R h`, `J_W = R J Rᵀ`, `ξ = [v; ω]`, `ξ_r = [v_r; ω_r]`,
//! `ξ̇_r = [a_r; α_r]`, expanding the world-frame `M` and `C` gives
//!
//! ```text
//! force  = m (a_r − ω × v_r − v × ω_r − g_W) + (α_r × + ω_r × ω ×) R h
//! torque = −m v × v_r − (a_r − g_W) × R h + R L(Rᵀ(α_r − ω × ω_r)) j + ω_r × R L(Rᵀω) j
//! ```
//!
//! where `j = [J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]` and `L(x) j = J x`. The columns of `Y` are
//! read off these: column 0 multiplies `m`, columns 1–3 multiply `h = m c`, columns 4–9 `j`.

use nalgebra::{Matrix3, Rotation3, SMatrix, Vector3, Vector6};

use crate::dynamics::{Gravity, angular, linear};
use crate::so3::hat;

/// A 6×10 regressor matrix.
pub type Regressor = SMatrix<f64, 6, 10>;

/// `L(x)` (3×6) with `L(x) j = J x` for the inertia entries `j` of the 10-vector.
pub fn inertia_regressor(x: &Vector3<f64>) -> SMatrix<f64, 3, 6> {
    SMatrix::<f64, 3, 6>::new(
        x.x, x.y, x.z, 0.0, 0.0, 0.0, //
        0.0, x.x, 0.0, x.y, x.z, 0.0, //
        0.0, 0.0, x.x, 0.0, x.y, x.z,
    )
}

/// `Y(R, ξ, ξ_r, ξ̇_r)`: `Y a = M(R) ξ̇_r + C(R, ξ) ξ_r + g(R)` for every parameter vector `a`.
///
/// `ξ` is the measured world twist at `P_s`, `ξ_r` the reference twist and `ξ̇_r` its derivative
/// (docs/model.md §3); with `ξ_r = ξ` and `ξ̇_r = ξ̇` it is the regressor of the dynamics itself.
pub fn regressor(
    r: &Rotation3<f64>,
    xi: &Vector6<f64>,
    xi_r: &Vector6<f64>,
    xi_r_dot: &Vector6<f64>,
    gravity: Gravity,
) -> Regressor {
    let rm = r.matrix();
    let gw = gravity.vector();
    let (v, w) = (linear(xi), angular(xi));
    let (vr, wr) = (linear(xi_r), angular(xi_r));
    let (ar, alr) = (linear(xi_r_dot), angular(xi_r_dot));

    let mut y = Regressor::zeros();
    let col_m_force = ar - w.cross(&vr) - v.cross(&wr) - gw;
    let col_m_torque = -v.cross(&vr);
    y.fixed_view_mut::<3, 1>(0, 0).copy_from(&col_m_force);
    y.fixed_view_mut::<3, 1>(3, 0).copy_from(&col_m_torque);

    let h_force: Matrix3<f64> = (hat(&alr) + hat(&wr) * hat(&w)) * rm;
    let h_torque: Matrix3<f64> = -hat(&(ar - gw)) * rm;
    y.fixed_view_mut::<3, 3>(0, 1).copy_from(&h_force);
    y.fixed_view_mut::<3, 3>(3, 1).copy_from(&h_torque);

    let rt = rm.transpose();
    let j_torque = rm * inertia_regressor(&(rt * (alr - w.cross(&wr))))
        + hat(&wr) * rm * inertia_regressor(&(rt * w));
    y.fixed_view_mut::<3, 6>(3, 4).copy_from(&j_torque);
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::RigidBody;
    use crate::inertia::unpack_inertia;
    use crate::strategies::{inertial_params, param_vector, rotation, twist, vector3};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn inertia_regressor_multiplies_by_j(a in param_vector(), x in vector3(5.0)) {
            let j = a.fixed_rows::<6>(4).into_owned();
            let lhs = inertia_regressor(&x) * j;
            prop_assert!((lhs - unpack_inertia(&a) * x).norm() <= 1e-13 * (1.0 + a.norm() * x.norm()));
        }

        /// `Y a = M ξ̇_r + C ξ_r + g` for physical bodies and for arbitrary (estimate) vectors.
        #[test]
        fn regressor_times_parameters_is_the_dynamics(
            body in inertial_params(), est in param_vector(), r in rotation(),
            xi in twist(5.0, 5.0), xi_r in twist(5.0, 5.0), xi_r_dot in twist(20.0, 20.0),
            g in prop_oneof![Just(Gravity::EARTH), Just(Gravity::ZERO), Just(Gravity::MARS)],
        ) {
            let y = regressor(&r, &xi, &xi_r, &xi_r_dot, g);
            for a in [body.to_vector(), est] {
                let rb = RigidBody::from_vector(&a, g);
                let direct = rb.mass_matrix(&r) * xi_r_dot + rb.coriolis(&r, &xi) * xi_r + rb.gravity_wrench(&r);
                let scale = a.norm() * (1.0 + xi_r_dot.norm() + xi.norm() * xi_r.norm() + g.0);
                prop_assert!((y * a - direct).norm() <= 1e-13 * scale, "{} vs {}", y * a, direct);
            }
        }
    }
}
