//! The bias measurement noise puts into the adaptation rates, and its removal.
//!
//! The law reads one noisy measurement per tick, and the same sample enters both factors of
//! each adaptation rate: `s` and the regressor (`ξ̇_r` holds `−β ṽ`, `C(R, ξ)` the twist), or
//! `s_ω` and `f̂_i` (through `Y` and the damping `−D_i s`). With noise `n` zero-mean, white from
//! tick to tick, independent across coordinates, the rates' factors
//! `F = (Yᵀ s, Rᵀ (f̂_i × s_ω))` have, to second order in `n`,
//!
//! ```text
//! E[F(x + n)] = F(x) + b,   b = ½ Σ_k σ_k² ∂²F/∂x_k²
//! ```
//!
//! over the coordinates `x_k` the noise enters: the attitude (a rotation vector applied on the
//! left, world frame, `σ_R`), the velocity of `P_s` (`σ_v`) and the angular velocity (`σ_ω`).
//! In the twist `F` is exactly quadratic (`Y` and `f̂` are affine in `ξ` at a fixed pose,
//! estimates and `κ`, and `∂s/∂ξ = I`): there `b` has no higher terms and does not depend on
//! `ξ`; in the attitude the next terms are of order `σ_R⁴`. [`factor_bias`] computes the
//! twist's part of `b` in closed form ([`twist_bias`], no law evaluation) and the attitude's
//! from the law at the vertices of a tetrahedron of radius `σ_R` ([`attitude_bias`], four
//! evaluations, to a relative `O(σ_R)`), and the compensated rates
//!
//! ```text
//! â̇_i = −Γ_a (Yᵀ s − b_a),   ḋ̂_i = Γ_d (Rᵀ (f̂_i × s_ω) − b_d)
//! ```
//!
//! have the noiseless law's rates as their expectation: the proof's `V̇ ≤ 0` holds on average,
//! and the noise is left as a zero-mean term, where uncompensated it pushed the estimates the
//! same way on every tick. Without noise `b = 0`: the paper's rates.
//!
//! The bias's size at rest on the reference (`ξ = ξ_d = 0`, `R = R_d`; unit test
//! `bias_at_rest_has_its_closed_form`):
//! - the mass of the parameters about a point `d` (payload frame, from `P_s`; docs/model.md §7b's
//!   `T(d)`) meets the `−β ṽ` of `ξ̇_r` against the `ṽ` of `s` at that point:
//!   `(T(d)ᵀ b_a)_m = −β (3 σ_v² + 2 |d|² σ_ω²)`. Uncompensated, an own-point share's mass `m̂_i`
//!   grows by `Γ_m β (3 σ_v² + 2 |d|² σ_ω²)` kg/s wherever nothing restores it (zero gravity, a
//!   held pose);
//! - with `â_i = 0` under own-point feedback, `b_d = −2 K_f (σ_ω² + β² σ_R²) d̂_i`, from
//!   `f̂ × s_ω ⊃ −K_f (s_ω × R d̂_i) × s_ω`: uncompensated, `d̂_i` shrinks towards `P_s` at the
//!   rate `2 K_f Γ_d (σ_ω² + β² σ_R²)`.
//!
//! Position noise is not compensated: it enters `s` as `β ñ_p` and the regressor only through
//! `C(R, ξ) ξ_r`, so its bias is of order `β² σ_p² |ξ|`, and nothing in `f̂` meets it.

use cotransport_model::dynamics::{angular, linear};
use cotransport_model::so3::{exp, hat};
use cotransport_model::{BodyState, ParamVector, Reference};
use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::law::{Estimates, LawOutput, damping_wrench};
use crate::{ControlError, Gains};

/// The measurement noise the adaptation compensates: standard deviation per axis and per
/// sample, white from sample to sample, the same on every axis (world frame). All zero by
/// default: the paper's law.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementNoise {
    /// Attitude (a rotation vector applied on the left), rad.
    pub attitude: f64,
    /// Velocity of `P_s`, m/s.
    pub velocity: f64,
    /// Angular velocity, rad/s.
    pub angular_velocity: f64,
}

impl MeasurementNoise {
    /// Refuses a negative or non-finite deviation, naming it.
    pub fn validate(&self) -> Result<(), ControlError> {
        for (field, value) in [
            ("options.noise.attitude", self.attitude),
            ("options.noise.velocity", self.velocity),
            ("options.noise.angular_velocity", self.angular_velocity),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::Negative { field, value });
            }
        }
        Ok(())
    }

    /// Whether any deviation is non-zero.
    pub fn is_on(&self) -> bool {
        self.attitude > 0.0 || self.velocity > 0.0 || self.angular_velocity > 0.0
    }
}

/// The two factors of the adaptation rates at one measurement: `Yᵀ s` (the units of `Yᵀ s`)
/// and `Rᵀ (f̂ × s_ω)` (payload frame, N rad/s): `â̇_i = −Γ_a Yᵀ s`, `ḋ̂_i = Γ_d Rᵀ (f̂ × s_ω)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Factors {
    /// `Yᵀ s`.
    pub regressor: ParamVector,
    /// `Rᵀ (f̂ × s_ω)`.
    pub grasp: Vector3<f64>,
}

impl Factors {
    /// The factors of the law's output `out` at the measurement `state`.
    pub fn of(state: &BodyState, out: &LawOutput) -> Self {
        Self {
            regressor: out.regressor.transpose() * out.tracking.s,
            grasp: state.rotation.inverse() * linear(&out.wrench).cross(&angular(&out.tracking.s)),
        }
    }
}

/// The bias `b = ½ Σ_k σ_k² ∂²F/∂x_k²` of the factors at `out`, the law of `gains` at the
/// measurement `state` against `reference`, with `estimates`: the twist's part in closed form
/// ([`twist_bias`]), the attitude's from the law at the same reference, estimates and `κ`
/// ([`attitude_bias`]; `law_at`, four evaluations when `σ_R > 0`). Zero without noise.
pub fn factor_bias(
    noise: &MeasurementNoise,
    gains: &Gains,
    state: &BodyState,
    reference: &Reference,
    estimates: &Estimates,
    out: &LawOutput,
    law_at: impl FnMut(&BodyState) -> LawOutput,
) -> Factors {
    let twist = twist_bias(noise, gains, state, reference, estimates, out);
    let attitude = attitude_bias(noise, state, out, law_at);
    Factors {
        regressor: twist.regressor + attitude.regressor,
        grasp: twist.grasp + attitude.grasp,
    }
}

/// The attitude's part of the bias, `½ σ_R² tr(∂²F/∂δ²)` (`δ` a rotation vector on the left,
/// world frame: the noise is the same on every axis, so only the Hessian's trace counts), from
/// the law at the four vertices `v_j` of a regular tetrahedron of radius `σ_R` about the
/// measurement: `Σ_j v_j = 0` and `Σ_j v_j v_jᵀ = (4/3) σ_R² I` give
/// `Σ_j F(v_j) − 4 F(0) = (2/3) σ_R² tr(∂²F/∂δ²) + O(σ_R³)`. Zero when `σ_R = 0`.
pub fn attitude_bias(
    noise: &MeasurementNoise,
    state: &BodyState,
    out: &LawOutput,
    mut law_at: impl FnMut(&BodyState) -> LawOutput,
) -> Factors {
    let mut b = Factors {
        regressor: ParamVector::zeros(),
        grasp: Vector3::zeros(),
    };
    let sigma = noise.attitude;
    if sigma == 0.0 {
        return b;
    }
    let f0 = Factors::of(state, out);
    let edge = sigma / 3f64.sqrt();
    for signs in TETRAHEDRON {
        let mut at = *state;
        at.rotation = exp(&(Vector3::from(signs) * edge)) * state.rotation;
        let f = Factors::of(&at, &law_at(&at));
        b.regressor += f.regressor - f0.regressor;
        b.grasp += f.grasp - f0.grasp;
    }
    // ½ σ² tr H = ½ σ² · (3 / (2 σ²)) (Σ_j F(v_j) − 4 F(0)).
    b.regressor *= 0.75;
    b.grasp *= 0.75;
    b
}

/// The directions of a regular tetrahedron's vertices, `√3` long (even numbers of minus signs).
const TETRAHEDRON: [[f64; 3]; 4] = [
    [1.0, 1.0, 1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
];

/// The twist's part of the bias in closed form (exact: `F` is quadratic in the twist). With
/// `∂ξ̇_r/∂ξ = −β blkdiag(I, E)`, `E = R_d ½ (tr(R_e) I − R_e) R_dᵀ`, and `∂s/∂ξ = I`:
///
/// ```text
/// b_a · θ = tr(Σ ∂(Y θ)/∂ξ) = −β (3 σ_v² m + σ_ω² tr(J Rᵀ E R))
/// b_d     = σ_ω² Rᵀ w(∂f̂/∂ω),   w(X)_i = Σ_jk ε_ijk X_jk,
/// ∂f̂/∂ω  = β [ĥ]× E + [ĥ × ω_r]× + m̂ [v_r]× − [ĥ]× [ω_r]× − D_fω
/// ```
///
/// (`θ`'s `J` the inertia about `P_s` in the payload frame; the Coriolis term's two parts,
/// `T C_b Tᵀ` and `−M Ω`, contribute `±2 σ_ω² ĥ · v_r` to `b_a` and cancel; `ĥ = R m̂ ĉ` and
/// `m̂` from `estimates`, `ξ_r = [v_r; ω_r]`, `D_fω` the damping's force-by-angular block).
pub fn twist_bias(
    noise: &MeasurementNoise,
    gains: &Gains,
    state: &BodyState,
    reference: &Reference,
    estimates: &Estimates,
    out: &LawOutput,
) -> Factors {
    let sw = noise.angular_velocity * noise.angular_velocity;
    let beta = gains.beta;
    let e = reference_rate_slope(&state.rotation, &reference.rotation);
    let mass = estimates.a[0];
    let h = state.rotation * Vector3::new(estimates.a[1], estimates.a[2], estimates.a[3]);
    let (v_r, w_r) = (
        linear(&out.tracking.reference_twist),
        angular(&out.tracking.reference_twist),
    );
    // D_fω column by column: the damping's force for a unit angular error.
    let d_fw = Matrix3::from_fn(|i, k| {
        let unit = Vector6::ith(3 + k, 1.0);
        damping_wrench(gains, &state.rotation, &estimates.d, &unit, out.kappa)[i]
    });
    let slope =
        beta * hat(&h) * e + hat(&h.cross(&w_r)) + mass * hat(&v_r) - hat(&h) * hat(&w_r) - d_fw;
    let w = Vector3::new(
        slope[(1, 2)] - slope[(2, 1)],
        slope[(2, 0)] - slope[(0, 2)],
        slope[(0, 1)] - slope[(1, 0)],
    );
    Factors {
        regressor: regressor_twist_bias(noise, beta, state, reference),
        grasp: sw * (state.rotation.inverse() * w),
    }
}

/// The twist's part of `b_a` alone ([`twist_bias`]): `−β (3 σ_v² m + σ_ω² tr(J Rᵀ E R))` as a
/// 10-vector. It does not depend on the estimates.
pub fn regressor_twist_bias(
    noise: &MeasurementNoise,
    beta: f64,
    state: &BodyState,
    reference: &Reference,
) -> ParamVector {
    let (sv, sw) = (
        noise.velocity * noise.velocity,
        noise.angular_velocity * noise.angular_velocity,
    );
    let r = state.rotation.matrix();
    let a = r.transpose() * reference_rate_slope(&state.rotation, &reference.rotation) * r;
    let mut b = ParamVector::zeros();
    b[0] = -3.0 * beta * sv;
    // tr(J A) over J's six entries [xx, xy, xz, yy, yz, zz].
    let j = [
        a[(0, 0)],
        a[(0, 1)] + a[(1, 0)],
        a[(0, 2)] + a[(2, 0)],
        a[(1, 1)],
        a[(1, 2)] + a[(2, 1)],
        a[(2, 2)],
    ];
    for (k, v) in j.iter().enumerate() {
        b[4 + k] = -beta * sw * v;
    }
    b
}

/// `E = R_d ½ (tr(R_e) I − R_e) R_dᵀ`, with `∂ξ̇_r/∂ω = −β E`.
fn reference_rate_slope(rotation: &Rotation3<f64>, desired: &Rotation3<f64>) -> Matrix3<f64> {
    let rd = desired.matrix();
    let re = rd.transpose() * rotation.matrix();
    rd * (0.5 * (re.trace() * Matrix3::identity() - re)) * rd.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::{Agent, AgentOptions};
    use crate::gains::{Feedback, Gains};
    use crate::law::{EstimateRates, Estimates};
    use cotransport_model::inertia::point_shift;
    use cotransport_model::strategies::{body_state, param_vector, reference, rotation, vector3};
    use cotransport_model::{Gravity, Reference};
    use nalgebra::Matrix6;
    use proptest::prelude::*;

    /// The coordinates the noise enters (attitude, velocity, angular velocity; three each).
    const NOISE_COORDINATES: usize = 9;

    /// `state` moved by `step` along noise coordinate `k` (0–2: the attitude by `exp(step e_k)`
    /// on the left; 3–8: the twist entry `k − 3`).
    fn moved(state: &BodyState, k: usize, step: f64) -> BodyState {
        let mut out = *state;
        if k < 3 {
            out.rotation = exp(&Vector3::ith(k, step)) * state.rotation;
        } else {
            out.twist += Vector6::ith(k - 3, step);
        }
        out
    }

    fn agent(
        feedback: Feedback,
        gravity: Gravity,
        estimates: Estimates,
        noise: MeasurementNoise,
    ) -> Agent {
        let gains = Gains {
            beta: 0.7,
            feedback,
            k: Matrix6::from_diagonal(&Vector6::new(12.0, 12.0, 12.0, 4.0, 4.0, 4.0)),
            ..Gains::default()
        };
        let options = AgentOptions {
            noise,
            ..AgentOptions::default()
        };
        Agent::new(gains, gravity, estimates, options).unwrap()
    }

    /// The agent's rates at the measurement `state`.
    fn rates(agent: &Agent, state: &BodyState, reference: &Reference) -> EstimateRates {
        let out = agent.law(state, reference).unwrap();
        agent.rates(state, reference, &out)
    }

    /// The rates' expectation when `noise` is added to `truth`: the mean over the sigma points
    /// `truth ± 3 σ_k e_k` (weights 1/18), which have the noise's mean and covariance, so it is
    /// the Gaussian expectation exactly for a quadratic and to fourth order otherwise. It is
    /// computed from the rates alone, not from the bias's formula.
    fn expected_rates(
        agent: &Agent,
        truth: &BodyState,
        reference: &Reference,
        noise: &MeasurementNoise,
    ) -> EstimateRates {
        let mut sum = EstimateRates {
            a: ParamVector::zeros(),
            d: Vector3::zeros(),
        };
        let spread = (NOISE_COORDINATES as f64).sqrt();
        for k in 0..NOISE_COORDINATES {
            for sign in [1.0, -1.0] {
                let r = rates(
                    agent,
                    &moved(truth, k, sign * spread * sigma(noise, k)),
                    reference,
                );
                sum.a += r.a;
                sum.d += r.d;
            }
        }
        let w = 1.0 / (2 * NOISE_COORDINATES) as f64;
        EstimateRates {
            a: sum.a * w,
            d: sum.d * w,
        }
    }

    /// The deviation of noise coordinate `k` (0–2 attitude, 3–5 velocity, 6–8 angular
    /// velocity).
    fn sigma(noise: &MeasurementNoise, k: usize) -> f64 {
        [noise.attitude, noise.velocity, noise.angular_velocity][k / 3]
    }

    /// `½ Σ_k σ_k² ∂²F/∂x_k²` over the noise coordinates `coordinates` by central differences
    /// of the law with steps `±σ_k`: the reference for the closed form and the tetrahedron.
    fn numeric_bias(
        noise: &MeasurementNoise,
        agent: &Agent,
        state: &BodyState,
        reference: &Reference,
        coordinates: std::ops::Range<usize>,
    ) -> Factors {
        let f = |x: &BodyState| Factors::of(x, &agent.law(x, reference).unwrap());
        let f0 = f(state);
        let mut b = Factors {
            regressor: ParamVector::zeros(),
            grasp: Vector3::zeros(),
        };
        for k in coordinates {
            let h = sigma(noise, k);
            if h == 0.0 {
                continue;
            }
            let (plus, minus) = (f(&moved(state, k, h)), f(&moved(state, k, -h)));
            b.regressor += 0.5 * (plus.regressor + minus.regressor - 2.0 * f0.regressor);
            b.grasp += 0.5 * (plus.grasp + minus.grasp - 2.0 * f0.grasp);
        }
        b
    }

    /// The bias through the agent's own call.
    fn bias(agent: &Agent, state: &BodyState, reference: &Reference) -> Factors {
        let out = agent.law(state, reference).unwrap();
        factor_bias(
            &agent_noise(agent),
            agent.gains(),
            state,
            reference,
            agent.estimates(),
            &out,
            |m| agent.law(m, reference).unwrap(),
        )
    }

    fn agent_noise(agent: &Agent) -> MeasurementNoise {
        agent.options().noise
    }

    fn noise() -> impl Strategy<Value = MeasurementNoise> {
        (0.0..0.01f64, 1e-3..0.05f64, 1e-3..0.05f64).prop_map(
            |(attitude, velocity, angular_velocity)| MeasurementNoise {
                attitude,
                velocity,
                angular_velocity,
            },
        )
    }

    proptest! {
        #![proptest_config(cotransport_model::strategies::cases(128))]

        /// The compensated rates' expectation under the noise is the noiseless rates at the
        /// truth (to the sigma points' fourth order in the attitude), and the uncompensated
        /// rates' is off by exactly the bias the compensation removes.
        #[test]
        fn compensated_rates_are_unbiased(
            truth in body_state(),
            reference in reference(),
            a in param_vector(),
            d in vector3(2.0),
            noise in noise(),
            margin in any::<bool>(),
        ) {
            let feedback = if margin { Feedback::MarginAware } else { Feedback::OwnPoint };
            let estimates = Estimates { a, d };
            let plain = agent(feedback, Gravity::EARTH, estimates, MeasurementNoise::default());
            let compensated = agent(feedback, Gravity::EARTH, estimates, noise);
            let at_truth = rates(&plain, &truth, &reference);
            let unbiased = expected_rates(&compensated, &truth, &reference, &noise);
            let biased = expected_rates(&plain, &truth, &reference, &noise);
            let scale = at_truth.a.norm() + biased.a.norm() + 1.0;
            let scale_d = at_truth.d.norm() + biased.d.norm() + 1e-3;
            // The uncompensated rates' bias, from the formula, at the truth.
            let b = bias(&compensated, &truth, &reference);
            let out = compensated.law(&truth, &reference).unwrap();
            let f0 = Factors::of(&truth, &out);
            // The twist's closed form against central differences (exact there but for
            // rounding: F(+σ) + F(−σ) − 2 F(0) loses about ε |F|).
            let twist = twist_bias(&noise, compensated.gains(), &truth, &reference, compensated.estimates(), &out);
            let numeric = numeric_bias(&noise, &compensated, &truth, &reference, 3..NOISE_COORDINATES);
            let close = |x: &Factors, y: &Factors, rtol: f64| {
                (x.regressor - y.regressor).norm()
                    <= rtol * y.regressor.norm() + 1e-12 * (f0.regressor.norm() + 1.0)
                    && (x.grasp - y.grasp).norm() <= rtol * y.grasp.norm() + 1e-12 * (f0.grasp.norm() + 1.0)
            };
            prop_assert!(close(&twist, &numeric, 1e-6), "twist {:?} against {:?}", twist, numeric);
            // The tetrahedron against the octahedron of central differences: O(σ_R) apart.
            let attitude = attitude_bias(&noise, &truth, &out, |m| compensated.law(m, &reference).unwrap());
            let numeric = numeric_bias(&noise, &compensated, &truth, &reference, 0..3);
            prop_assert!(close(&attitude, &numeric, 10.0 * noise.attitude + 1e-6),
                "attitude {:?} against {:?}", attitude, numeric);
            let bias_a = -(plain.gains().gamma_a * b.regressor);
            let bias_d = plain.gains().gamma_d * b.grasp;
            // Rounding, the attitude's terms beyond second order (relative (3σ_R)² to the
            // bias) and the tetrahedron's (relative σ_R), bounded generously; the twist's are
            // exact.
            let rel = 50.0 * (3.0 * noise.attitude).powi(2) + 10.0 * noise.attitude;
            let tol_a = 1e-9 * scale + rel * bias_a.norm();
            let tol_d = 1e-9 * scale_d + rel * bias_d.norm();
            let off_a = (unbiased.a - at_truth.a).norm();
            let off_d = (unbiased.d - at_truth.d).norm();
            prop_assert!(off_a <= tol_a, "â̇ off by {off_a:e} (bias {:e})", bias_a.norm());
            prop_assert!(off_d <= tol_d, "ḋ̂ off by {off_d:e} (bias {:e})", bias_d.norm());
            // Uncompensated: off by the bias (the check above can fail).
            let miss_a = (biased.a - at_truth.a - bias_a).norm();
            prop_assert!(miss_a <= tol_a, "{miss_a:e}");
            let miss_d = (biased.d - at_truth.d - bias_d).norm();
            prop_assert!(miss_d <= tol_d, "{miss_d:e}");
        }
    }

    /// The centralized baseline's rate, compensated, is unbiased in the same sense (its
    /// expectation over the sigma points is the noiseless rate at the truth), and uncompensated
    /// it is not.
    #[test]
    fn the_centralized_rate_is_unbiased() {
        let noise = MeasurementNoise {
            attitude: 0.005,
            velocity: 0.02,
            angular_velocity: 0.03,
        };
        let gains = Gains {
            beta: 0.7,
            feedback: Feedback::OwnPoint,
            ..Gains::default()
        };
        let points = vec![Vector3::new(1.0, 0.5, 0.1), Vector3::new(-0.8, -0.4, 0.1)];
        let strategy = (body_state(), reference(), param_vector());
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        runner
            .run(&strategy, |(truth, reference, a)| {
                let plain =
                    crate::Centralized::new(gains, Gravity::EARTH, points.clone(), a).unwrap();
                let compensated = plain.clone().with_noise(noise).unwrap();
                let rate = |c: &crate::Centralized, x: &BodyState| {
                    c.rate(x, &reference, &c.law(x, &reference).unwrap())
                };
                let expected = |c: &crate::Centralized| {
                    let spread = (NOISE_COORDINATES as f64).sqrt();
                    let mut sum = ParamVector::zeros();
                    for k in 0..NOISE_COORDINATES {
                        for sign in [1.0, -1.0] {
                            sum += rate(c, &moved(&truth, k, sign * spread * sigma(&noise, k)));
                        }
                    }
                    sum / (2 * NOISE_COORDINATES) as f64
                };
                let at_truth = rate(&plain, &truth);
                let biased = expected(&plain) - at_truth;
                let left = expected(&compensated) - at_truth;
                let scale = at_truth.norm() + 1.0;
                let rel = 50.0 * (3.0 * noise.attitude).powi(2) + 10.0 * noise.attitude;
                prop_assert!(
                    left.norm() <= 1e-9 * scale + rel * biased.norm(),
                    "{left} against {biased}"
                );
                prop_assert!(biased.norm() > 1e-6 * scale, "no bias to remove: {biased}");
                Ok(())
            })
            .unwrap();
    }

    /// At rest on the reference in zero gravity, the bias has the closed forms of the module's
    /// documentation: the mass of the parameters about `d` is biased by `−β (3σ_v² + 2|d|²σ_ω²)`,
    /// and with `â = 0` under own-point feedback `b_d = −2 K_f (σ_ω² + β² σ_R²) d̂`.
    #[test]
    fn bias_at_rest_has_its_closed_form() {
        let noise = MeasurementNoise {
            attitude: 0.008,
            velocity: 0.005,
            angular_velocity: 0.009,
        };
        let strategy = (rotation(), vector3(5.0), vector3(2.0), param_vector());
        let mut runner = proptest::test_runner::TestRunner::deterministic();
        runner
            .run(&strategy, |(r, p, d, a)| {
                let reference = Reference::hold(p, r);
                let truth = BodyState {
                    position: p,
                    rotation: r,
                    twist: Vector6::zeros(),
                };
                // The mass about d, from any estimates.
                let some = agent(Feedback::OwnPoint, Gravity::ZERO, Estimates { a, d }, noise);
                let b = bias(&some, &truth, &reference);
                let mass = (point_shift(&d).transpose() * b.regressor)[0];
                let beta = some.gains().beta;
                let want = -beta
                    * (3.0 * noise.velocity.powi(2)
                        + 2.0 * d.norm_squared() * noise.angular_velocity.powi(2));
                prop_assert!((mass - want).abs() <= 1e-9 * want.abs(), "{mass} {want}");
                // The point, with â = 0.
                let bare = Estimates {
                    a: ParamVector::zeros(),
                    d,
                };
                let bare = agent(Feedback::OwnPoint, Gravity::ZERO, bare, noise);
                let b = bias(&bare, &truth, &reference);
                let k_f = bare.gains().k[(0, 0)];
                let want = -2.0
                    * k_f
                    * (noise.angular_velocity.powi(2) + (beta * noise.attitude).powi(2))
                    * d;
                prop_assert!(
                    (b.grasp - want).norm() <= 1e-3 * want.norm(),
                    "{} {}",
                    b.grasp,
                    want
                );
                Ok(())
            })
            .unwrap();
    }

    /// Uncompensated, the rates at rest are biased (the mass share grows): the expectation the
    /// unbiasedness test checks does fail for the paper's rates.
    #[test]
    fn uncompensated_rates_drift_at_rest() {
        let noise = MeasurementNoise {
            attitude: 0.0,
            velocity: 0.005,
            angular_velocity: 0.009,
        };
        let reference = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let truth = BodyState {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: Vector6::zeros(),
        };
        let estimates = Estimates {
            a: ParamVector::zeros(),
            d: Vector3::new(1.0, -0.5, 0.2),
        };
        let plain = agent(
            Feedback::OwnPoint,
            Gravity::ZERO,
            estimates,
            MeasurementNoise::default(),
        );
        let compensated = agent(Feedback::OwnPoint, Gravity::ZERO, estimates, noise);
        assert_eq!(rates(&plain, &truth, &reference).a, ParamVector::zeros());
        let drift = expected_rates(&plain, &truth, &reference, &noise).a[0];
        // Γ_m β 3σ_v² at P_s (the default Γ_a is diagonal about P_s).
        let want = plain.gains().gamma_a[(0, 0)] * 0.7 * 3.0 * noise.velocity.powi(2);
        assert!((drift - want).abs() <= 1e-9 * want, "{drift} {want}");
        let left = expected_rates(&compensated, &truth, &reference, &noise).a[0];
        assert!(left.abs() <= 1e-9 * want, "{left}");
    }

    #[test]
    fn no_noise_is_the_papers_rates() {
        let state = BodyState {
            position: Vector3::new(0.1, -0.2, 0.3),
            rotation: Rotation3::from_scaled_axis(Vector3::new(0.2, 0.1, -0.3)),
            twist: Vector6::new(0.1, 0.2, -0.1, 0.3, -0.2, 0.1),
        };
        let reference = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let estimates = Estimates {
            a: ParamVector::repeat(0.3),
            d: Vector3::new(1.0, -0.5, 0.2),
        };
        let a = agent(
            Feedback::OwnPoint,
            Gravity::EARTH,
            estimates,
            MeasurementNoise::default(),
        );
        let out = a.law(&state, &reference).unwrap();
        let paper = crate::adaptation_rates(a.gains(), &state, &out);
        assert_eq!(a.rates(&state, &reference, &out), paper);
    }
}
