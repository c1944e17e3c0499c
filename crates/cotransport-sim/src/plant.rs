//! The truth plant: the rigid composite (payload plus every vehicle, alive or dead) driven by the
//! wrenches the vehicles' actuators produce.
//!
//! [`Plant`] is the interface a physics backend implements; [`RigidPlant`] is ours. It integrates
//! the body-frame equations of docs/model.md §2 (Fossen's form, `ν = [v_b; ω_b] = Tᵀξ`):
//!
//! ```text
//! M_b ν̇ + C_b(ν) ν + g_b(R) = w_b,      g_b = −[m Rᵀg_W ; (m c) × Rᵀg_W]
//! ṗ = R v_b,                           Ṙ = R (ω_b×)
//! ```
//!
//! with `w_b` the total wrench about `P_s` in the payload frame. Body-fixed actuators under a
//! zero-order hold give a constant `w_b` over a step (the world-frame wrench turns with the body),
//! and `M_b` is constant, so its inverse is formed once per body.
//!
//! The step is Runge–Kutta–Munthe-Kaas of order 4 on `R³ × SO(3) × R⁶`: within a step the
//! attitude is `R₀ exp(θ×)` and the local coordinate obeys `θ̇ = J_r⁻¹(θ) ω_b`, where
//!
//! ```text
//! J_r⁻¹(θ) = I + ½ (θ×) + (1/|θ|² − (1 + cos|θ|) / (2 |θ| sin|θ|)) (θ×)²
//! ```
//!
//! is the inverse right Jacobian of SO(3) (`R₀ exp(θ×)` has body rate `J_r(θ) θ̇`). The tests
//! check fourth-order convergence, conservation of energy and angular momentum, and agreement
//! with the world-frame forward dynamics of [`RigidBody`].

use cotransport_model::dynamics::{angular, linear, stack};
use cotransport_model::so3::{exp, hat};
use cotransport_model::{BodyState, Composite, InertialParams, Part, Placement, RigidBody};
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};

use crate::error::SimError;

/// Where one vehicle sits on the composite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// The vehicle's centre of mass relative to `P_s`, payload frame, m.
    pub centre: Vector3<f64>,
    /// The vehicle frame's orientation in the payload frame, `R_BU`.
    pub rotation: Rotation3<f64>,
}

impl Mount {
    /// The wrench about `P_s` in the payload frame of a wrench `[f; τ]` (vehicle frame, about the
    /// vehicle's centre of mass): `[R_BU f ; R_BU τ + r × R_BU f]`.
    pub fn lift(&self, vehicle_wrench: &Vector6<f64>) -> Vector6<f64> {
        let f = self.rotation * linear(vehicle_wrench);
        let tau = self.rotation * angular(vehicle_wrench) + self.centre.cross(&f);
        stack(&f, &tau)
    }
}

/// The payload after a payload-mass event: `mass` (kg), the centre of mass where it was and the
/// inertia scaled with the mass.
pub(crate) fn reweighed(payload: &InertialParams, mass: f64) -> Result<InertialParams, SimError> {
    let ratio = mass / payload.mass();
    InertialParams::new(mass, payload.com(), payload.inertia_com() * ratio)
        .map_err(|e| SimError::invalid("events.mass", e.to_string()))
}

/// The composite the plant flies: `payload` with each vehicle's body attached at its mount
/// (about `P_s`, payload frame).
pub(crate) fn composite(
    payload: &InertialParams,
    vehicles: &[(InertialParams, Mount)],
) -> Result<InertialParams, SimError> {
    let mut c = Composite::new(*payload);
    for (i, (body, mount)) in vehicles.iter().enumerate() {
        c.attach(Part {
            name: format!("agent {i}"),
            params: *body,
            placement: Placement {
                position: mount.centre,
                rotation: mount.rotation,
            },
        });
    }
    c.params()
        .map_err(|e| SimError::invalid("composite", e.to_string()))
}

/// A physics backend for the composite.
///
/// The caller passes each vehicle's wrench (vehicle frame, about its centre of mass, N and N m),
/// held constant over the step; dead vehicles pass zeros and stay attached.
pub trait Plant {
    /// A short name for reports ("rigid", "mujoco").
    fn name(&self) -> &'static str;

    /// The true state of `P_s`.
    fn state(&self) -> BodyState;

    /// The true composite about `P_s` (payload frame), with gravity.
    fn body(&self) -> RigidBody;

    /// Replaces the composite's inertial parameters (a payload mass change), keeping the pose and
    /// the twist of `P_s`.
    fn set_body(&mut self, params: &InertialParams) -> Result<(), SimError>;

    /// Advances by `dt` seconds under `vehicle_wrenches` (one per mount, in mount order).
    fn step(&mut self, vehicle_wrenches: &[Vector6<f64>], dt: f64) -> Result<(), SimError>;

    /// The commands vehicle `vehicle` sends its actuators for the coming control period, in its
    /// allocator's order and units (faults applied: a stuck actuator's held output, a lost one's
    /// 0), given once per control tick before its steps. A plant that models the actuators
    /// itself (MuJoCo's actuators, with their own lag) drives them from these and ignores the
    /// wrenches [`Plant::step`] is passed; the default ignores the commands, since the wrenches
    /// carry them (through the scenario's actuator lag).
    fn command(&mut self, vehicle: usize, commands: &[f64]) -> Result<(), SimError> {
        let _ = (vehicle, commands);
        Ok(())
    }
}

/// Our plant: the rigid composite integrated by RKMK4 in body coordinates (module docs).
#[derive(Debug, Clone)]
pub struct RigidPlant {
    body: RigidBody,
    /// `M_b⁻¹`, formed once per body from its Cholesky factor (a product per stage is cheaper
    /// than two triangular solves; M_b of a physical body is well conditioned).
    mass_inverse: Matrix6<f64>,
    mounts: Vec<Mount>,
    position: Vector3<f64>,
    rotation: Rotation3<f64>,
    /// Body twist `ν = [v_b; ω_b]`.
    nu: Vector6<f64>,
    /// The vehicle wrenches of the last step and their total about `P_s`: under a zero-order
    /// hold the same wrenches come every physics step of a tick, lifted once.
    held: (Vec<Vector6<f64>>, Vector6<f64>),
}

/// Derivatives of the integrated coordinates `(p, θ, ν)`.
#[derive(Debug, Clone, Copy)]
struct Rate {
    p: Vector3<f64>,
    theta: Vector3<f64>,
    nu: Vector6<f64>,
}

impl RigidPlant {
    /// A plant for `params` (the whole composite about `P_s`, payload frame) under `gravity`, with
    /// vehicles at `mounts`, starting at `initial` (world twist at `P_s`).
    pub fn new(
        params: &InertialParams,
        gravity: cotransport_model::Gravity,
        mounts: Vec<Mount>,
        initial: &BodyState,
    ) -> Result<Self, SimError> {
        let body = RigidBody::new(params, gravity);
        let mass_inverse = inverse_mass(&body)?;
        let r = initial.rotation;
        let nu = stack(
            &(r.inverse() * linear(&initial.twist)),
            &(r.inverse() * angular(&initial.twist)),
        );
        Ok(Self {
            body,
            mass_inverse,
            mounts,
            position: initial.position,
            rotation: r,
            nu,
            held: (Vec::new(), Vector6::zeros()),
        })
    }

    /// The mounts, in order.
    pub fn mounts(&self) -> &[Mount] {
        &self.mounts
    }

    /// The total wrench about `P_s`, payload frame, of the vehicles' wrenches.
    pub fn body_wrench(&self, vehicle_wrenches: &[Vector6<f64>]) -> Vector6<f64> {
        self.mounts
            .iter()
            .zip(vehicle_wrenches)
            .map(|(m, w)| m.lift(w))
            .sum()
    }

    /// `ν̇ = M_b⁻¹ (w_b − C_b(ν)ν − g_b(R))`: the body-frame acceleration.
    pub fn body_acceleration(
        &self,
        rotation: &Rotation3<f64>,
        nu: &Vector6<f64>,
        body_wrench: &Vector6<f64>,
    ) -> Vector6<f64> {
        self.acceleration(
            &(rotation.inverse() * self.body.gravity.vector()),
            nu,
            body_wrench,
        )
    }

    /// [`Self::body_acceleration`] with gravity given in the body frame, `Rᵀ g_W` (m/s²).
    fn acceleration(
        &self,
        gb: &Vector3<f64>,
        nu: &Vector6<f64>,
        body_wrench: &Vector6<f64>,
    ) -> Vector6<f64> {
        let b = &self.body;
        let (vb, wb) = (linear(nu), angular(nu));
        let h = b.first_moment;
        // C_b(ν) ν written out (docs/model.md §2; the m v_b × v_b term vanishes).
        let c_top = -(vb.cross(&wb) * b.mass) - wb.cross(&h.cross(&wb));
        let c_bottom = h.cross(&wb.cross(&vb)) + wb.cross(&(b.inertia * wb));
        let rhs = body_wrench - stack(&c_top, &c_bottom) + stack(&(gb * b.mass), &h.cross(gb));
        self.mass_inverse * rhs
    }

    /// The rates at the stage `R₀ exp(θ×)`, with `g0 = R₀ᵀ g_W`: rotating vectors through
    /// `exp(θ×)` is cheaper than forming the stage's attitude.
    fn rate(
        &self,
        r0: &Rotation3<f64>,
        g0: &Vector3<f64>,
        theta: &Vector3<f64>,
        nu: &Vector6<f64>,
        body_wrench: &Vector6<f64>,
    ) -> Rate {
        let e = exp(theta);
        Rate {
            p: r0 * (e * linear(nu)),
            theta: inverse_right_jacobian(theta) * angular(nu),
            nu: self.acceleration(&(e.inverse() * g0), nu, body_wrench),
        }
    }

    /// One RKMK4 step of `h` seconds under a constant body wrench.
    fn advance(&mut self, body_wrench: &Vector6<f64>, h: f64) {
        let (p0, r0, nu0) = (self.position, self.rotation, self.nu);
        let g0 = r0.inverse() * self.body.gravity.vector();
        let stage = |k: &Rate, c: f64| (k.theta * (c * h), nu0 + k.nu * (c * h));
        // At θ = 0, J_r⁻¹ = I.
        let k1 = Rate {
            p: r0 * linear(&nu0),
            theta: angular(&nu0).into_owned(),
            nu: self.acceleration(&g0, &nu0, body_wrench),
        };
        let (th, nu) = stage(&k1, 0.5);
        let k2 = self.rate(&r0, &g0, &th, &nu, body_wrench);
        let (th, nu) = stage(&k2, 0.5);
        let k3 = self.rate(&r0, &g0, &th, &nu, body_wrench);
        let (th, nu) = stage(&k3, 1.0);
        let k4 = self.rate(&r0, &g0, &th, &nu, body_wrench);
        let sum = |f: fn(&Rate) -> Vector6<f64>| {
            (f(&k1) + f(&k2) * 2.0 + f(&k3) * 2.0 + f(&k4)) * (h / 6.0)
        };
        let dp = sum(|k| stack(&k.p, &k.theta));
        self.position = p0 + linear(&dp);
        // One Newton–Schulz step towards the nearest rotation, `R (3I − RᵀR) / 2`: the product
        // of two rotations is orthogonal to round-off `ε`, and the step leaves `O(ε²)`, so the
        // error does not accumulate over steps (a non-finite state stays non-finite for the
        // caller's check to stop).
        let r = (r0 * exp(&angular(&dp))).into_inner();
        let r = r * (Matrix3::identity() * 3.0 - r.transpose() * r) * 0.5;
        self.rotation = Rotation3::from_matrix_unchecked(r);
        self.nu = nu0 + sum(|k| k.nu);
    }
}

/// Below this `|θ|`, rad, [`inverse_right_jacobian`] takes its last coefficient from the series
/// `Σ |B₂ₙ| θ²ⁿ⁻² / (2n)! = 1/12 + θ²/720 + θ⁴/30240 + θ⁶/1209600 + θ⁸/47900160` (Bernoulli
/// numbers; the first term left out is below `10⁻¹⁹` here), which needs no `sin`/`cos`: a stage
/// of a physics step turns by far less.
pub const JACOBIAN_SERIES_BELOW: f64 = 0.1;

/// `J_r⁻¹(θ)` (module docs); its last coefficient from the series below
/// [`JACOBIAN_SERIES_BELOW`].
pub fn inverse_right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    let k = if t2 < JACOBIAN_SERIES_BELOW * JACOBIAN_SERIES_BELOW {
        1.0 / 12.0
            + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 * (1.0 / 1209600.0 + t2 / 47900160.0)))
    } else {
        let t = t2.sqrt();
        let (s, c) = t.sin_cos();
        1.0 / t2 - (1.0 + c) / (2.0 * t * s)
    };
    // (θ×)² = θθᵀ − |θ|² I.
    Matrix3::identity() * (1.0 - k * t2) + hat(theta) * 0.5 + theta * theta.transpose() * k
}

fn inverse_mass(body: &RigidBody) -> Result<Matrix6<f64>, SimError> {
    body.body_mass_matrix()
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| SimError::Invalid {
            field: "composite".into(),
            reason: "mass matrix is not positive definite".into(),
        })
}

impl Plant for RigidPlant {
    fn name(&self) -> &'static str {
        "rigid"
    }

    fn state(&self) -> BodyState {
        let r = self.rotation;
        BodyState {
            position: self.position,
            rotation: r,
            twist: stack(&(r * linear(&self.nu)), &(r * angular(&self.nu))),
        }
    }

    fn body(&self) -> RigidBody {
        self.body
    }

    fn set_body(&mut self, params: &InertialParams) -> Result<(), SimError> {
        let body = RigidBody::new(params, self.body.gravity);
        self.mass_inverse = inverse_mass(&body)?;
        self.body = body;
        Ok(())
    }

    fn step(&mut self, vehicle_wrenches: &[Vector6<f64>], dt: f64) -> Result<(), SimError> {
        if vehicle_wrenches.len() != self.mounts.len() {
            return Err(SimError::Invalid {
                field: "vehicle_wrenches".into(),
                reason: format!(
                    "has {} entries for {} mounts",
                    vehicle_wrenches.len(),
                    self.mounts.len()
                ),
            });
        }
        if self.held.0 != vehicle_wrenches {
            self.held.1 = self.body_wrench(vehicle_wrenches);
            // Lagging actuators change the wrenches every step: reuse the buffer.
            self.held.0.clear();
            self.held.0.extend_from_slice(vehicle_wrenches);
        }
        let w = self.held.1;
        self.advance(&w, dt);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_model::Gravity;
    use cotransport_model::dynamics::twist_rotation;
    use cotransport_model::strategies::{body_state, inertial_params, rotation, twist, vector3};
    use proptest::prelude::*;

    fn plant(params: &InertialParams, gravity: Gravity, initial: &BodyState) -> RigidPlant {
        RigidPlant::new(params, gravity, Vec::new(), initial).unwrap()
    }

    /// A tumbling asymmetric body, off-centre reference point.
    fn tumbling() -> (InertialParams, BodyState) {
        let params = InertialParams::new(
            3.0,
            Vector3::new(0.3, -0.2, 0.1),
            Matrix3::new(1.0, 0.1, 0.0, 0.1, 2.0, 0.2, 0.0, 0.2, 2.5),
        )
        .unwrap();
        let state = BodyState {
            position: Vector3::new(0.1, 0.2, 0.3),
            rotation: exp(&Vector3::new(0.3, -0.5, 0.2)),
            twist: Vector6::new(0.2, -0.1, 0.3, 1.0, 2.0, -1.5),
        };
        (params, state)
    }

    fn run(params: &InertialParams, gravity: Gravity, s0: &BodyState, h: f64, t: f64) -> BodyState {
        let mut p = plant(params, gravity, s0);
        for _ in 0..(t / h).round() as usize {
            p.advance(&Vector6::zeros(), h);
        }
        p.state()
    }

    fn distance(a: &BodyState, b: &BodyState) -> f64 {
        let dr = cotransport_model::so3::log(&(a.rotation.inverse() * b.rotation)).norm();
        (a.position - b.position).norm() + dr + (a.twist - b.twist).norm()
    }

    /// Halving the step divides the error by about 2⁴ = 16.
    #[test]
    fn converges_at_fourth_order() {
        let (params, s0) = tumbling();
        let exact = run(&params, Gravity::EARTH, &s0, 1.0 / 1024.0, 2.0);
        let e1 = distance(&run(&params, Gravity::EARTH, &s0, 1.0 / 32.0, 2.0), &exact);
        let e2 = distance(&run(&params, Gravity::EARTH, &s0, 1.0 / 64.0, 2.0), &exact);
        let order = (e1 / e2).log2();
        assert!(
            (3.7..4.3).contains(&order),
            "order {order} ({e1:e} → {e2:e})"
        );
    }

    /// Torque-free in zero gravity: kinetic energy and angular momentum about the centre of mass
    /// (world frame) are conserved; the centre of mass moves in a straight line.
    #[test]
    fn conserves_energy_and_momentum() {
        let (params, s0) = tumbling();
        let body = RigidBody::new(&params, Gravity::ZERO);
        let momentum = |s: &BodyState| {
            let c = s.rotation * params.com();
            let w = angular(&s.twist);
            let v_c = linear(&s.twist) + w.cross(&c);
            let j_c = s.rotation.matrix() * params.inertia_com() * s.rotation.matrix().transpose();
            (j_c * w, v_c * params.mass(), s.position + c)
        };
        let (l0, p0, c0) = momentum(&s0);
        let e0 = body.kinetic_energy(&s0.rotation, &s0.twist);
        let s1 = run(&params, Gravity::ZERO, &s0, 1e-3, 10.0);
        let (l1, p1, c1) = momentum(&s1);
        let e1 = body.kinetic_energy(&s1.rotation, &s1.twist);
        assert!((e1 - e0).abs() <= 1e-9 * e0, "energy {e0} → {e1}");
        assert!((l1 - l0).norm() <= 1e-9 * l0.norm(), "momentum {l0} → {l1}");
        assert!(
            (p1 - p0).norm() <= 1e-9 * p0.norm(),
            "linear momentum {p0} → {p1}"
        );
        assert!((c1 - (c0 + p0 / params.mass() * 10.0)).norm() <= 1e-9);
    }

    /// Under gravity alone the centre of mass falls on the exact parabola, whatever the spin.
    #[test]
    fn centre_of_mass_falls_on_a_parabola() {
        let (params, s0) = tumbling();
        let c = |s: &BodyState| s.position + s.rotation * params.com();
        let v0 = linear(&s0.twist) + angular(&s0.twist).cross(&(s0.rotation * params.com()));
        let s1 = run(&params, Gravity::EARTH, &s0, 1e-3, 3.0);
        let expected = c(&s0) + v0 * 3.0 + Gravity::EARTH.vector() * 4.5;
        assert!(
            (c(&s1) - expected).norm() <= 1e-8,
            "{}",
            (c(&s1) - expected).norm()
        );
    }

    /// A non-finite wrench gives a non-finite state, promptly (an iterative renormalization
    /// would never converge on NaN: the Newton–Schulz step is a fixed computation).
    #[test]
    fn a_non_finite_wrench_ends_in_a_non_finite_state() {
        let (params, s0) = tumbling();
        let mut p = plant(&params, Gravity::EARTH, &s0);
        p.advance(&Vector6::repeat(f64::NAN), 1e-3);
        assert!(p.state().position.iter().all(|x| x.is_nan()));
        p.advance(&Vector6::zeros(), 1e-3);
        assert!(p.state().rotation.matrix().iter().any(|x| !x.is_finite()));
    }

    proptest! {
        /// The body-frame acceleration, mapped to the world (`ξ̇ = Ωξ + T ν̇`), equals the
        /// world-frame forward dynamics under the same wrench.
        #[test]
        fn body_form_matches_world_forward_dynamics(
            params in inertial_params(), s in body_state(), w in twist(50.0, 50.0)
        ) {
            let p = plant(&params, Gravity::EARTH, &s);
            let t = twist_rotation(&s.rotation);
            let nu = t.transpose() * s.twist;
            let nu_dot = p.body_acceleration(&s.rotation, &nu, &(t.transpose() * w));
            let omega = angular(&s.twist);
            let xi_dot = stack(&omega.cross(&linear(&s.twist)), &Vector3::zeros()) + t * nu_dot;
            let world = p.body().forward_dynamics(&s.rotation, &s.twist, &w).unwrap();
            prop_assert!((xi_dot - world).norm() <= 1e-9 * (1.0 + world.norm()), "{xi_dot} vs {world}");
        }

        /// `R₀ exp(θ×)` has body rate `J_r(θ) θ̇`: a finite difference of the exponential along
        /// `θ̇ = J_r⁻¹(θ) ω` turns at `ω` in the body frame.
        #[test]
        fn inverse_right_jacobian_inverts_the_exponential(theta in vector3(2.5), w in vector3(1.0), r in rotation()) {
            let h = 1e-6;
            let td = inverse_right_jacobian(&theta) * w;
            let a = r * exp(&(theta - td * h));
            let b = r * exp(&(theta + td * h));
            let body_rate = cotransport_model::so3::log(&(a.inverse() * b)) / (2.0 * h);
            prop_assert!((body_rate - w).norm() <= 1e-7, "{body_rate} vs {w}");
        }

        /// `J_r⁻¹(θ) J_r(θ) = I` with `J_r = I − ((1 − cos θ)/θ²) (θ×) + ((θ − sin θ)/θ³) (θ×)²`
        /// in closed form, on both sides of [`JACOBIAN_SERIES_BELOW`] (above 0.01 rad, where
        /// the closed form's cancellation costs less than `10⁻¹¹`).
        #[test]
        fn inverse_right_jacobian_inverts_the_right_jacobian(
            axis in cotransport_model::strategies::unit_vector(),
            t in prop_oneof![0.01..JACOBIAN_SERIES_BELOW, (JACOBIAN_SERIES_BELOW * 0.999)..(JACOBIAN_SERIES_BELOW * 1.001), 0.01..3.0],
        ) {
            let theta = axis.into_inner() * t;
            let x = hat(&theta);
            let jr = Matrix3::identity() - x * ((1.0 - t.cos()) / (t * t)) + x * x * ((t - t.sin()) / (t * t * t));
            let err = (inverse_right_jacobian(&theta) * jr - Matrix3::identity()).norm();
            prop_assert!(err <= 1e-11, "θ {t}: {err:e}");
        }

        /// One physics step leaves the attitude a rotation to round-off.
        #[test]
        fn a_step_keeps_the_attitude_a_rotation(s in body_state(), w in twist(50.0, 50.0)) {
            let (params, _) = tumbling();
            let mut p = plant(&params, Gravity::EARTH, &s);
            for _ in 0..100 {
                p.advance(&w, 1e-3);
            }
            let r = p.state().rotation.into_inner();
            prop_assert!((r.transpose() * r - Matrix3::identity()).norm() <= 1e-15);
            prop_assert!((r.determinant() - 1.0).abs() <= 1e-15);
        }

        /// Lifting a vehicle wrench to `P_s` in the payload frame agrees with the controller's
        /// world-frame [`cotransport_control::wrench_on_body`] rotated into the payload frame.
        #[test]
        fn lift_agrees_with_wrench_on_body(
            centre in vector3(2.0), mounting in rotation(), s in body_state(), w in twist(10.0, 10.0)
        ) {
            let m = Mount { centre, rotation: mounting };
            let to_world = twist_rotation(&(s.rotation * mounting));
            let world = cotransport_control::wrench_on_body(&s, &centre, &(to_world * w));
            let expected = twist_rotation(&s.rotation).transpose() * world;
            prop_assert!((m.lift(&w) - expected).norm() <= 1e-12 * (1.0 + w.norm()));
        }
    }
}
