//! What the checks examine: anything that claims to give `M(R)`, `C(R, ξ)` and `g(R)` for a body.
//!
//! The project's own [`RigidBody`] is one; [`PaperPrinted`] is the paper's printed `M` and `C`
//! (docs/model.md, Errata), kept here only so that each check can be shown to fail on a wrong model.

use cotransport_model::dynamics::{angular, blocks, linear};
use cotransport_model::so3::hat;
use cotransport_model::{Gravity, ParamVector, RigidBody};
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector6};

/// A candidate model of the dynamics `M(R) ξ̇ + C(R, ξ) ξ + g(R) = w` about `P_s` (world frame).
pub trait DynamicsModel {
    /// A short name for reports.
    fn name(&self) -> &str;
    /// The body it claims to model, as the 10-vector `a` (kg, kg m, kg m²).
    fn parameters(&self) -> ParamVector;
    /// The gravity it claims to model.
    fn gravity(&self) -> Gravity;
    /// `M(R)`.
    fn mass_matrix(&self, r: &Rotation3<f64>) -> Matrix6<f64>;
    /// `C(R, ξ)`.
    fn coriolis(&self, r: &Rotation3<f64>, xi: &Vector6<f64>) -> Matrix6<f64>;
    /// `g(R)` (gravity on the left-hand side).
    fn gravity_wrench(&self, r: &Rotation3<f64>) -> Vector6<f64>;
}

impl DynamicsModel for RigidBody {
    fn name(&self) -> &str {
        "docs/model.md §2"
    }
    fn parameters(&self) -> ParamVector {
        self.parameter_vector()
    }
    fn gravity(&self) -> Gravity {
        self.gravity
    }
    fn mass_matrix(&self, r: &Rotation3<f64>) -> Matrix6<f64> {
        RigidBody::mass_matrix(self, r)
    }
    fn coriolis(&self, r: &Rotation3<f64>, xi: &Vector6<f64>) -> Matrix6<f64> {
        RigidBody::coriolis(self, r, xi)
    }
    fn gravity_wrench(&self, r: &Rotation3<f64>) -> Vector6<f64> {
        RigidBody::gravity_wrench(self, r)
    }
}

/// The paper's printed `M(q)` and/or `C(q, q̇)` (section "Dynamics"), on top of a correct body.
///
/// As printed, with `d̄ = c`, `J_d = J` about `P_s`, `R` body to world:
///
/// ```text
/// M = [[ m I, −m (R d̄)× ], [ −m (R d̄)×, R J_d Rᵀ ]]
/// C = [[ 0, −m ω× (R d̄)× ], [ −m ω× (R d̄)×, ω× R J_d Rᵀ − m ((R d̄)× v)× ]]
/// ```
///
/// The printed `C` has `R J_d R` in its lower-right block and `q̇` inside the last cross product;
/// they are read as `R J_d Rᵀ` and `v`, the only readings with consistent dimensions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperPrinted {
    /// The body, and the correct terms used wherever the printed ones are not selected.
    pub body: RigidBody,
    /// Use the printed `M` (its lower-left block has the wrong sign).
    pub printed_mass: bool,
    /// Use the printed `C` (not one for which `Ṁ − 2C` is skew).
    pub printed_coriolis: bool,
}

impl PaperPrinted {
    /// Both printed matrices.
    pub fn new(body: RigidBody) -> Self {
        Self {
            body,
            printed_mass: true,
            printed_coriolis: true,
        }
    }
    /// Only the printed `M`; `C` and `g` correct.
    pub fn mass_only(body: RigidBody) -> Self {
        Self {
            body,
            printed_mass: true,
            printed_coriolis: false,
        }
    }
    /// Only the printed `C`; `M` and `g` correct.
    pub fn coriolis_only(body: RigidBody) -> Self {
        Self {
            body,
            printed_mass: false,
            printed_coriolis: true,
        }
    }
}

impl DynamicsModel for PaperPrinted {
    fn name(&self) -> &str {
        match (self.printed_mass, self.printed_coriolis) {
            (true, true) => "paper, printed M and C",
            (true, false) => "paper, printed M",
            (false, true) => "paper, printed C",
            (false, false) => "paper, corrected",
        }
    }
    fn parameters(&self) -> ParamVector {
        self.body.parameters()
    }
    fn gravity(&self) -> Gravity {
        self.body.gravity
    }
    fn mass_matrix(&self, r: &Rotation3<f64>) -> Matrix6<f64> {
        if !self.printed_mass {
            return self.body.mass_matrix(r);
        }
        let b = &self.body;
        let md = hat(&(r * b.first_moment));
        let jw = r.matrix() * b.inertia * r.matrix().transpose();
        blocks(&(Matrix3::identity() * b.mass), &-md, &-md, &jw)
    }
    fn coriolis(&self, r: &Rotation3<f64>, xi: &Vector6<f64>) -> Matrix6<f64> {
        if !self.printed_coriolis {
            return self.body.coriolis(r, xi);
        }
        let b = &self.body;
        let w = hat(&angular(xi));
        let rd = r * (b.first_moment / b.mass);
        let off = -w * hat(&rd) * b.mass;
        let jw = r.matrix() * b.inertia * r.matrix().transpose();
        let lower_right = w * jw - hat(&(rd.cross(&linear(xi)))) * b.mass;
        blocks(&Matrix3::zeros(), &off, &off, &lower_right)
    }
    fn gravity_wrench(&self, r: &Rotation3<f64>) -> Vector6<f64> {
        self.body.gravity_wrench(r)
    }
}
