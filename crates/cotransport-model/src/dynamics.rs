//! World-frame rigid-body dynamics about the body point `P_s` (docs/model.md §2).
//!
//! Body-frame form (Fossen), with `ν = [Rᵀv; Rᵀω]`, `h = m c`:
//!
//! ```text
//! M_b    = [[ m I, −h× ], [ h×, J ]]
//! C_b(ν) = [[ 0, −m v_b× − ω_b× h× ], [ −m v_b× + h× ω_b×, −(J ω_b)× ]]      skew for every ν
//! ```
//!
//! World form, `T = blkdiag(R, R)`, `Ω = blkdiag(ω×, ω×)`:
//!
//! ```text
//! M(R) = T M_b Tᵀ,   C(R, ξ) = T C_b(Tᵀξ) Tᵀ − M(R) Ω,   g(R) = −[ m g_W ; (R h) × g_W ]
//! M ξ̇ + C ξ + g = w          (w: total wrench about P_s, world frame)
//! ```
//!
//! The paper's printed `M` and `C` are wrong (docs/model.md, Errata); these are the checked forms.

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::inertia::{InertialParams, ParamVector, unpack_inertia};
use crate::so3::hat;

/// Gravitational acceleration, m/s², acting along the world's −z axis (z is up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Gravity(pub f64);

impl Gravity {
    /// Earth, 9.81 m/s².
    pub const EARTH: Self = Self(9.81);
    /// The Moon, 1.62 m/s².
    pub const MOON: Self = Self(1.62);
    /// Mars, 3.71 m/s².
    pub const MARS: Self = Self(3.71);
    /// Free fall in orbit: no gravity in the co-moving frame.
    pub const ZERO: Self = Self(0.0);

    /// The world-frame vector `g_W = [0, 0, −g]`, m/s².
    pub fn vector(self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -self.0)
    }
}

/// Why a gravity setting was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("gravity must be earth, moon, mars, zero or a finite value >= 0 in m/s², got {0:?}")]
pub struct GravityError(pub String);

impl std::str::FromStr for Gravity {
    type Err = GravityError;

    /// `earth`, `moon`, `mars`, `zero` (case-insensitive) or a magnitude in m/s².
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "earth" => Ok(Self::EARTH),
            "moon" => Ok(Self::MOON),
            "mars" => Ok(Self::MARS),
            "zero" | "orbit" => Ok(Self::ZERO),
            other => match other.parse::<f64>() {
                Ok(g) if g.is_finite() && g >= 0.0 => Ok(Self(g)),
                _ => Err(GravityError(s.to_owned())),
            },
        }
    }
}

/// Places the 3×3 blocks `[[a, b], [c, d]]` into a 6×6 matrix.
pub fn blocks(
    a: &Matrix3<f64>,
    b: &Matrix3<f64>,
    c: &Matrix3<f64>,
    d: &Matrix3<f64>,
) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(c);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(d);
    m
}

/// `T = blkdiag(R, R)`: maps a body-frame twist or wrench to the world frame.
pub fn twist_rotation(r: &Rotation3<f64>) -> Matrix6<f64> {
    let z = Matrix3::zeros();
    blocks(r.matrix(), &z, &z, r.matrix())
}

/// `Ω = blkdiag(ω×, ω×)` for the world angular velocity in a twist `ξ = [v; ω]`.
pub fn twist_omega(xi: &Vector6<f64>) -> Matrix6<f64> {
    let w = hat(&angular(xi));
    blocks(&w, &Matrix3::zeros(), &Matrix3::zeros(), &w)
}

/// The linear part `v` of a twist `[v; ω]` (or the force of a wrench `[f; τ]`).
#[inline]
pub fn linear(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(0).into_owned()
}

/// The angular part `ω` of a twist `[v; ω]` (or the torque of a wrench `[f; τ]`).
#[inline]
pub fn angular(x: &Vector6<f64>) -> Vector3<f64> {
    x.fixed_rows::<3>(3).into_owned()
}

/// Stacks `[top; bottom]`.
#[inline]
pub fn stack(top: &Vector3<f64>, bottom: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(top.x, top.y, top.z, bottom.x, bottom.y, bottom.z)
}

/// The dynamics of one rigid body about the body point `P_s`, for the parameters in a 10-vector.
///
/// The parameters need not be physical (an estimate, say); [`Self::new`] takes a validated body.
/// All quantities are SI: kg, m, s, N, N·m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBody {
    /// Mass `m`, kg.
    pub mass: f64,
    /// First moment `h = m c` in B, kg m.
    pub first_moment: Vector3<f64>,
    /// Inertia `J` about `P_s` in B, kg m².
    pub inertia: Matrix3<f64>,
    /// Gravity.
    pub gravity: Gravity,
}

impl RigidBody {
    /// The dynamics of a physically consistent body.
    pub fn new(params: &InertialParams, gravity: Gravity) -> Self {
        Self::from_vector(&params.to_vector(), gravity)
    }

    /// The dynamics for any 10-vector `a`, physical or not.
    pub fn from_vector(a: &ParamVector, gravity: Gravity) -> Self {
        Self {
            mass: a[0],
            first_moment: Vector3::new(a[1], a[2], a[3]),
            inertia: unpack_inertia(a),
            gravity,
        }
    }

    /// The 10-vector `a = [m, h, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]` of this body.
    pub fn parameter_vector(&self) -> ParamVector {
        crate::inertia::pack(self.mass, &self.first_moment, &self.inertia)
    }

    /// `M_b`: the constant body-frame mass matrix, symmetric positive definite for a physical body.
    pub fn body_mass_matrix(&self) -> Matrix6<f64> {
        let h = hat(&self.first_moment);
        blocks(&(Matrix3::identity() * self.mass), &-h, &h, &self.inertia)
    }

    /// `C_b(ν)`: the body-frame Coriolis and centripetal matrix, skew-symmetric for every `ν`.
    pub fn body_coriolis(&self, nu: &Vector6<f64>) -> Matrix6<f64> {
        let vb = hat(&linear(nu));
        let wb = hat(&angular(nu));
        let h = hat(&self.first_moment);
        let jw = hat(&(self.inertia * angular(nu)));
        blocks(
            &Matrix3::zeros(),
            &(-vb * self.mass - wb * h),
            &(-vb * self.mass + h * wb),
            &-jw,
        )
    }

    /// `M(R) = T M_b Tᵀ`, world frame.
    pub fn mass_matrix(&self, r: &Rotation3<f64>) -> Matrix6<f64> {
        let t = twist_rotation(r);
        t * self.body_mass_matrix() * t.transpose()
    }

    /// `C(R, ξ) = T C_b(Tᵀξ) Tᵀ − M(R) Ω`, world frame.
    pub fn coriolis(&self, r: &Rotation3<f64>, xi: &Vector6<f64>) -> Matrix6<f64> {
        let t = twist_rotation(r);
        let nu = t.transpose() * xi;
        t * self.body_coriolis(&nu) * t.transpose() - self.mass_matrix(r) * twist_omega(xi)
    }

    /// `g(R) = −[m g_W; (R h) × g_W]`, the gravity wrench moved to the left-hand side, N and N·m.
    pub fn gravity_wrench(&self, r: &Rotation3<f64>) -> Vector6<f64> {
        let gw = self.gravity.vector();
        let hw = r * self.first_moment;
        -stack(&(gw * self.mass), &hw.cross(&gw))
    }

    /// `M ξ̇ + C ξ + g`: the wrench about `P_s` (world frame) that produces the acceleration `ξ̇`.
    pub fn inverse_dynamics(
        &self,
        r: &Rotation3<f64>,
        xi: &Vector6<f64>,
        xi_dot: &Vector6<f64>,
    ) -> Vector6<f64> {
        self.mass_matrix(r) * xi_dot + self.coriolis(r, xi) * xi + self.gravity_wrench(r)
    }

    /// The direct Newton–Euler equations about the moving body point `P_s` (docs/model.md §2), written
    /// without `M` or `C`:
    ///
    /// ```text
    /// f   = m (a_P + α × r + ω × (ω × r)) − m g_W
    /// τ_P = J_P α + ω × J_P ω + m r × a_P − r × m g_W,      r = R c,  J_P = R J Rᵀ
    /// ```
    ///
    /// with `[a_P; α] = ξ̇`. It must equal [`Self::inverse_dynamics`].
    pub fn newton_euler(
        &self,
        r: &Rotation3<f64>,
        xi: &Vector6<f64>,
        xi_dot: &Vector6<f64>,
    ) -> Vector6<f64> {
        let m = self.mass;
        let gw = self.gravity.vector();
        let rc = r * (self.first_moment / m);
        let jp = r.matrix() * self.inertia * r.matrix().transpose();
        let (w, ap, alpha) = (angular(xi), linear(xi_dot), angular(xi_dot));
        let f = (ap + alpha.cross(&rc) + w.cross(&w.cross(&rc))) * m - gw * m;
        let tau = jp * alpha + w.cross(&(jp * w)) + rc.cross(&ap) * m - rc.cross(&gw) * m;
        stack(&f, &tau)
    }

    /// The acceleration `ξ̇ = M⁻¹ (w − C ξ − g)` under the wrench `w` about `P_s` (world frame).
    ///
    /// `None` when `M` is not positive definite (a non-physical parameter vector).
    pub fn forward_dynamics(
        &self,
        r: &Rotation3<f64>,
        xi: &Vector6<f64>,
        wrench: &Vector6<f64>,
    ) -> Option<Vector6<f64>> {
        let rhs = wrench - self.coriolis(r, xi) * xi - self.gravity_wrench(r);
        self.mass_matrix(r).cholesky().map(|c| c.solve(&rhs))
    }

    /// The kinetic energy `½ ξᵀ M ξ`, J.
    pub fn kinetic_energy(&self, r: &Rotation3<f64>, xi: &Vector6<f64>) -> f64 {
        0.5 * xi.dot(&(self.mass_matrix(r) * xi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategies::{inertial_params, rotation, twist};
    use proptest::prelude::*;

    proptest! {
        /// `M_b` is symmetric and `C_b(ν)` skew-symmetric for every ν (docs/model.md §2).
        #[test]
        fn body_mass_symmetric_and_body_coriolis_skew(b in inertial_params(), nu in twist(5.0, 5.0)) {
            let rb = RigidBody::new(&b, Gravity::EARTH);
            let mb = rb.body_mass_matrix();
            prop_assert_eq!(mb, mb.transpose());
            let cb = rb.body_coriolis(&nu);
            prop_assert!((cb + cb.transpose()).norm() <= 1e-14 * (1.0 + cb.norm()));
        }

        /// `M ξ̇ + C ξ + g` equals the direct Newton–Euler equations about `P_s`.
        #[test]
        fn inverse_dynamics_is_newton_euler(
            b in inertial_params(), r in rotation(), xi in twist(5.0, 5.0), xd in twist(20.0, 20.0),
        ) {
            let rb = RigidBody::new(&b, Gravity::EARTH);
            let lhs = rb.inverse_dynamics(&r, &xi, &xd);
            let rhs = rb.newton_euler(&r, &xi, &xd);
            let scale = rb.mass_matrix(&r).norm() * (xd.norm() + xi.norm_squared() + 9.81);
            prop_assert!((lhs - rhs).norm() <= 1e-13 * (1.0 + scale));
        }

        /// `from_vector` and `parameter_vector` are inverse.
        #[test]
        fn parameter_vector_round_trip(a in crate::strategies::param_vector()) {
            prop_assert_eq!(RigidBody::from_vector(&a, Gravity::EARTH).parameter_vector(), a);
        }

        /// Forward dynamics inverts inverse dynamics.
        #[test]
        fn forward_dynamics_inverts_inverse_dynamics(
            b in inertial_params(), r in rotation(), xi in twist(5.0, 5.0), xd in twist(20.0, 20.0),
        ) {
            let rb = RigidBody::new(&b, Gravity::MOON);
            let w = rb.inverse_dynamics(&r, &xi, &xd);
            let back = rb.forward_dynamics(&r, &xi, &w).expect("M is positive definite");
            let m = rb.mass_matrix(&r);
            let cond = m.symmetric_eigenvalues().max() / m.symmetric_eigenvalues().min();
            prop_assert!((back - xd).norm() <= 1e-13 * cond * (1.0 + xd.norm() + xi.norm_squared()));
        }
    }

    #[test]
    fn gravity_presets_and_parsing() {
        assert_eq!(Gravity::EARTH.vector(), Vector3::new(0.0, 0.0, -9.81));
        assert_eq!("Moon".parse::<Gravity>(), Ok(Gravity::MOON));
        assert_eq!("zero".parse::<Gravity>(), Ok(Gravity::ZERO));
        assert_eq!("3.5".parse::<Gravity>(), Ok(Gravity(3.5)));
        for bad in ["-1", "NaN", "inf", "jupiter", ""] {
            let e = bad.parse::<Gravity>().unwrap_err();
            assert!(e.to_string().starts_with("gravity must be"), "{bad}: {e}");
        }
    }
}
