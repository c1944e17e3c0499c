//! Each agent's own estimate of the payload's state at `P_s`, from its own sensor's samples
//! only: a Kalman filter on position and velocity and a multiplicative EKF on attitude and
//! angular velocity, each on a white-noise-acceleration model.
//!
//! **Model.** Between samples the payload's acceleration and angular acceleration are white
//! (spectral densities `q_a`, m²/s³, and `q_α`, rad²/s³, [`ProcessNoise`]):
//!
//! ```text
//! ṗ = v,   v̇ = w_a,        Ṙ = [ω]× R,   ω̇ = w_α        (world frame, ω the world angular velocity)
//! ```
//!
//! **Translation** (exact discretisation over `Δ`): each axis is the pair `(p, v)` with
//! `F = [[1, Δ], [0, 1]]` and `Q = q_a [[Δ³/3, Δ²/2], [Δ²/2, Δ]]`. The three axes have the same
//! model and the same sensor noise, so they share one 2×2 covariance.
//!
//! **Rotation** (multiplicative error on the left, world frame): `R = exp(δθ) R̂`, `ω = ω̂ + δω`.
//! The mean moves as `R̂ ← exp(ω̂ Δ) R̂`; to first order in the error
//!
//! ```text
//! δθ' = E δθ + J_l(ω̂ Δ) Δ δω,   δω' = δω,     E = exp(ω̂ Δ)
//! ```
//!
//! (from `exp((ω̂ + δω) Δ) = exp(J_l(ω̂Δ) δω Δ) exp(ω̂ Δ)` and `E exp(δθ) Eᵀ = exp(E δθ)`;
//! [`cotransport_model::so3::left_jacobian`]), with the translational `Q` per axis.
//!
//! **Measurement.** The sensor reports the pose (`p_m = p + n_p`, `R_m = exp(n_R) R`) and, if it
//! measures the twist, `v_m = v + n_v`, `ω_m = ω + n_ω` ([`Measures`]), every noise white, zero
//! mean, with the same deviation on every axis ([`SensorNoise`]). The innovations are
//! `p_m − p̂`, `log(R_m R̂ᵀ)` (`= δθ + n_R` to first order), `v_m − v̂`, `ω_m − ω̂`; the update
//! is the Kalman update in Joseph form (`P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ`, symmetric and
//! positive semi-definite for any gain), and the rotation's correction is applied as
//! `R̂ ← exp(δθ̂) R̂`.
//!
//! **Between samples** (a sensor slower than the control rate, or late) the estimate is the
//! model's prediction from the last sample ([`Estimator::state_at`]): `p̂ + v̂ τ`,
//! `exp(ω̂ τ) R̂`.
//!
//! **Consistency** is what the tests check: on data drawn from the model, the normalised
//! estimation error squared ([`Estimator::nees`]) and the normalised innovation squared
//! ([`Update::nis`]) have the χ² distributions of their dimensions.

use cotransport_model::BodyState;
use cotransport_model::so3::{exp, left_jacobian, log};
use nalgebra::{Complex, Matrix2, Matrix3, Matrix6, Rotation3, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::ControlError;

/// What a sensor reports each sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Measures {
    /// Position, attitude, velocity and angular velocity of `P_s` (motion capture with its
    /// own differentiation, or a state estimate).
    #[default]
    PoseAndTwist,
    /// Position and attitude only: the twist is the filter's.
    Pose,
}

impl Measures {
    /// Whether the sensor reports the twist.
    pub fn twist(self) -> bool {
        self == Self::PoseAndTwist
    }
}

/// A sensor's noise: standard deviations per axis per sample, white from sample to sample, the
/// same on every axis (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Position of `P_s`, m.
    pub position: f64,
    /// Attitude (a rotation vector applied on the left), rad.
    pub attitude: f64,
    /// Velocity of `P_s`, m/s.
    pub velocity: f64,
    /// Angular velocity, rad/s.
    pub angular_velocity: f64,
}

impl SensorNoise {
    /// The noise a filter assumes of this sensor: each deviation at least [`NOISE_FLOOR`], so a
    /// noiseless sensor's filter still weighs its samples against its model.
    pub fn assumed(&self) -> Self {
        Self {
            position: self.position.max(NOISE_FLOOR),
            attitude: self.attitude.max(NOISE_FLOOR),
            velocity: self.velocity.max(NOISE_FLOOR),
            angular_velocity: self.angular_velocity.max(NOISE_FLOOR),
        }
    }
}

/// The filter's model of what moves the payload between samples: spectral densities of a white
/// acceleration and a white angular acceleration, the same on every axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProcessNoise {
    /// `q_a`, m²/s³.
    pub acceleration: f64,
    /// `q_α`, rad²/s³.
    pub angular_acceleration: f64,
}

/// The least deviation a filter assumes of its sensor (m, rad, m/s, rad/s;
/// [`SensorNoise::assumed`]), and the least a bandwidth's process noise is formed from: a
/// noiseless sensor still gets a filter that follows it at that bandwidth.
pub const NOISE_FLOOR: f64 = 1e-4;

impl ProcessNoise {
    /// The process noise that gives a pose-only filter the natural frequency `bandwidth`
    /// (rad/s) on samples every `period` seconds: its steady state is, in continuous time,
    /// the second-order filter `ω_f = (q / r)^{1/4}` at damping ratio `1/√2` for a position
    /// noise of spectral density `r = σ² T_s`, so `q = ω_f⁴ σ² T_s`. The deviation `σ` is the
    /// larger of the pose noise and the twist noise's equivalent at `ω_f` (`σ_v / ω_f`), and at
    /// least [`NOISE_FLOOR`].
    pub fn for_bandwidth(bandwidth: f64, noise: &SensorNoise, period: f64) -> Self {
        let q = |pose: f64, rate: f64| {
            let sigma = pose.max(rate / bandwidth).max(NOISE_FLOOR);
            bandwidth.powi(4) * sigma * sigma * period
        };
        Self {
            acceleration: q(noise.position, noise.velocity),
            angular_acceleration: q(noise.attitude, noise.angular_velocity),
        }
    }
}

/// One sample of a sensor: the pose of `P_s` and, if the sensor measures it, its twist.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Position of `P_s`, world frame, m.
    pub position: Vector3<f64>,
    /// Attitude (body to world).
    pub rotation: Rotation3<f64>,
    /// Twist `[v; ω]` at `P_s`, world frame, m/s and rad/s (`None` for a pose-only sensor).
    pub twist: Option<Vector6<f64>>,
}

impl Measurement {
    /// The sample a sensor measuring `measures` reports of `state`.
    pub fn of(state: &BodyState, measures: Measures) -> Self {
        Self {
            position: state.position,
            rotation: state.rotation,
            twist: measures.twist().then_some(state.twist),
        }
    }
}

/// What one update did: its normalised innovation squared `yᵀ S⁻¹ y` and `y`'s dimension
/// (6 for a pose, 12 with the twist).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// `yᵀ S⁻¹ y`: χ² with [`Self::dof`] degrees of freedom when the filter is consistent.
    pub nis: f64,
    /// The innovation's dimension.
    pub dof: usize,
}

/// The standard deviation assumed for a velocity the first sample does not measure, m/s.
pub const INITIAL_SPEED: f64 = 1.0;
/// The standard deviation assumed for an angular velocity the first sample does not measure,
/// rad/s.
pub const INITIAL_RATE: f64 = 1.0;

/// One agent's filter (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    noise: SensorNoise,
    process: ProcessNoise,
    /// The time the estimate describes (the last sample's), s.
    t: f64,
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    /// Covariance of `(p, v)` along each axis, m², m²/s, m²/s².
    translation: Matrix2<f64>,
    rotation: Rotation3<f64>,
    omega: Vector3<f64>,
    /// Covariance of `(δθ, δω)`, rad², rad²/s, rad²/s².
    attitude: Matrix6<f64>,
}

impl Estimator {
    /// The filter started on `first`, sampled at `t` (s): the sample's values with its noise's
    /// variance, an unmeasured velocity at zero with [`INITIAL_SPEED`] and [`INITIAL_RATE`].
    /// Refuses a negative or non-finite deviation and a process noise that is not positive.
    pub fn new(
        noise: SensorNoise,
        process: ProcessNoise,
        first: &Measurement,
        t: f64,
    ) -> Result<Self, ControlError> {
        for (field, value) in [
            ("noise.position", noise.position),
            ("noise.attitude", noise.attitude),
            ("noise.velocity", noise.velocity),
            ("noise.angular_velocity", noise.angular_velocity),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::Negative { field, value });
            }
        }
        for (field, value) in [
            ("estimator.acceleration", process.acceleration),
            (
                "estimator.angular_acceleration",
                process.angular_acceleration,
            ),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ControlError::NotPositive { field, value });
            }
        }
        let noise = noise.assumed();
        let (velocity, omega, sv, sw) = match first.twist {
            Some(x) => (
                x.fixed_rows::<3>(0).into_owned(),
                x.fixed_rows::<3>(3).into_owned(),
                noise.velocity,
                noise.angular_velocity,
            ),
            None => (
                Vector3::zeros(),
                Vector3::zeros(),
                INITIAL_SPEED,
                INITIAL_RATE,
            ),
        };
        let mut attitude = Matrix6::zeros();
        for i in 0..3 {
            attitude[(i, i)] = noise.attitude * noise.attitude;
            attitude[(i + 3, i + 3)] = sw * sw;
        }
        Ok(Self {
            noise,
            process,
            t,
            position: first.position,
            velocity,
            translation: Matrix2::new(noise.position * noise.position, 0.0, 0.0, sv * sv),
            rotation: first.rotation,
            omega,
            attitude,
        })
    }

    /// The time the estimate describes (its last sample's), s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The sensor noise the filter assumes ([`SensorNoise::assumed`] of the one it was given).
    pub fn noise(&self) -> &SensorNoise {
        &self.noise
    }

    /// The process noise the filter assumes.
    pub fn process(&self) -> &ProcessNoise {
        &self.process
    }

    /// The estimate at its own time ([`Self::time`]).
    pub fn state(&self) -> BodyState {
        BodyState {
            position: self.position,
            rotation: self.rotation,
            twist: Vector6::new(
                self.velocity.x,
                self.velocity.y,
                self.velocity.z,
                self.omega.x,
                self.omega.y,
                self.omega.z,
            ),
        }
    }

    /// The model's prediction at `t` (s, not before [`Self::time`]; an earlier `t` gives the
    /// estimate at its own time): `p̂ + v̂ τ`, `exp(ω̂ τ) R̂`, the twist held.
    pub fn state_at(&self, t: f64) -> BodyState {
        let tau = (t - self.t).max(0.0);
        let mut s = self.state();
        if tau > 0.0 {
            s.position += self.velocity * tau;
            s.rotation = exp(&(self.omega * tau)) * self.rotation;
        }
        s
    }

    /// Covariance of `(p, v)` along each axis (the same on every axis): m², m²/s, m²/s².
    pub fn translation_covariance(&self) -> &Matrix2<f64> {
        &self.translation
    }

    /// Covariance of the attitude error `δθ` (`R = exp(δθ) R̂`, world frame) and the angular
    /// velocity's: rad², rad²/s, rad²/s².
    pub fn attitude_covariance(&self) -> &Matrix6<f64> {
        &self.attitude
    }

    /// Moves the estimate to `t` (s) by the model: the mean as in [`Self::state_at`], the
    /// covariances by `F P Fᵀ + Q`. An earlier `t` leaves it as it is.
    pub fn predict(&mut self, t: f64) {
        let dt = t - self.t;
        if dt <= 0.0 {
            return;
        }
        self.t = t;
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let q = Matrix2::new(dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt);
        self.translation = f * self.translation * f.transpose() + q * self.process.acceleration;
        self.position += self.velocity * dt;

        let phi = self.omega * dt;
        let e = exp(&phi);
        let j = left_jacobian(&phi) * dt;
        let mut big = Matrix6::identity();
        big.fixed_view_mut::<3, 3>(0, 0).copy_from(e.matrix());
        big.fixed_view_mut::<3, 3>(0, 3).copy_from(&j);
        let qa = self.process.angular_acceleration;
        let mut qr = Matrix6::zeros();
        for i in 0..3 {
            qr[(i, i)] = q[(0, 0)] * qa;
            qr[(i, i + 3)] = q[(0, 1)] * qa;
            qr[(i + 3, i)] = q[(1, 0)] * qa;
            qr[(i + 3, i + 3)] = q[(1, 1)] * qa;
        }
        self.attitude = big * self.attitude * big.transpose() + qr;
        self.rotation = e * self.rotation;
    }

    /// Takes the sample `m` taken at `t` (s): predicts to `t`, then updates on it. Returns the
    /// update's normalised innovation squared.
    pub fn update(&mut self, m: &Measurement, t: f64) -> Result<Update, ControlError> {
        let finite = m.position.iter().all(|x| x.is_finite())
            && m.rotation.matrix().iter().all(|x| x.is_finite())
            && m.twist.is_none_or(|x| x.iter().all(|x| x.is_finite()));
        if !finite {
            return Err(ControlError::NonFinite {
                field: "measurement".into(),
                value: f64::NAN,
            });
        }
        self.predict(t);
        let (rp, rv) = (self.noise.position.powi(2), self.noise.velocity.powi(2));
        let (rr, rw) = (
            self.noise.attitude.powi(2),
            self.noise.angular_velocity.powi(2),
        );
        let dp = m.position - self.position;
        let dtheta = log(&(m.rotation * self.rotation.inverse()));
        let mut nis = 0.0;
        let dof;
        match m.twist {
            None => {
                // Translation: H = [1 0] per axis.
                let p = self.translation;
                let s = p[(0, 0)] + rp;
                let k = Vector2::new(p[(0, 0)], p[(1, 0)]) / s;
                self.position += dp * k[0];
                self.velocity += dp * k[1];
                let a = Matrix2::new(1.0 - k[0], 0.0, -k[1], 1.0);
                self.translation = a * p * a.transpose() + k * k.transpose() * rp;
                nis += dp.norm_squared() / s;
                // Rotation: H = [I 0].
                let p = self.attitude;
                let s = p.fixed_view::<3, 3>(0, 0) + Matrix3::identity() * rr;
                let s_inv = inverse_spd3(&s)?;
                let k = p.fixed_view::<6, 3>(0, 0) * s_inv;
                let dx = k * dtheta;
                let mut a = Matrix6::identity();
                let mut left = a.fixed_view_mut::<6, 3>(0, 0);
                left -= &k;
                self.attitude = a * p * a.transpose() + k * k.transpose() * rr;
                self.correct(&dx);
                nis += dtheta.dot(&(s_inv * dtheta));
                dof = 6;
            }
            Some(x) => {
                let dv = x.fixed_rows::<3>(0) - self.velocity;
                let dw = x.fixed_rows::<3>(3) - self.omega;
                // Translation: H = I per axis.
                let p = self.translation;
                let s = p + Matrix2::new(rp, 0.0, 0.0, rv);
                let s_inv = s
                    .try_inverse()
                    .ok_or_else(|| singular("translation", s.determinant()))?;
                let k = p * s_inv;
                for i in 0..3 {
                    let y = Vector2::new(dp[i], dv[i]);
                    let c = k * y;
                    self.position[i] += c[0];
                    self.velocity[i] += c[1];
                    nis += y.dot(&(s_inv * y));
                }
                let a = Matrix2::identity() - k;
                self.translation =
                    a * p * a.transpose() + k * Matrix2::new(rp, 0.0, 0.0, rv) * k.transpose();
                // Rotation: H = I.
                let p = self.attitude;
                let mut r = Matrix6::zeros();
                for i in 0..3 {
                    r[(i, i)] = rr;
                    r[(i + 3, i + 3)] = rw;
                }
                let s = p + r;
                let s_inv = s
                    .cholesky()
                    .map(|c| c.inverse())
                    .ok_or_else(|| singular("attitude", s.determinant()))?;
                let k = p * s_inv;
                let y = Vector6::new(dtheta.x, dtheta.y, dtheta.z, dw.x, dw.y, dw.z);
                let dx = k * y;
                let a = Matrix6::identity() - k;
                self.attitude = a * p * a.transpose() + k * r * k.transpose();
                self.correct(&dx);
                nis += y.dot(&(s_inv * y));
                dof = 12;
            }
        }
        Ok(Update { nis, dof })
    }

    /// Applies the attitude filter's correction `(δθ̂, δω̂)`.
    fn correct(&mut self, dx: &Vector6<f64>) {
        self.rotation = exp(&dx.fixed_rows::<3>(0).into_owned()) * self.rotation;
        self.omega += dx.fixed_rows::<3>(3);
    }

    /// The normalised estimation error squared of the estimate against `truth` at the
    /// estimate's time: `Σ_axes eᵀ P_t⁻¹ e` over `e = (p − p̂, v − v̂)` plus `eᵀ P_r⁻¹ e` over
    /// `e = (log(R R̂ᵀ), ω − ω̂)`; χ² with 12 degrees of freedom when the filter is consistent.
    /// `None` while a covariance is singular.
    pub fn nees(&self, truth: &BodyState) -> Option<f64> {
        let pt = self.translation.try_inverse()?;
        let pr = self.attitude.cholesky()?.inverse();
        let dp = truth.position - self.position;
        let dv = truth.twist.fixed_rows::<3>(0) - self.velocity;
        let mut e = 0.0;
        for i in 0..3 {
            let y = Vector2::new(dp[i], dv[i]);
            e += y.dot(&(pt * y));
        }
        let dtheta = log(&(truth.rotation * self.rotation.inverse()));
        let dw = truth.twist.fixed_rows::<3>(3) - self.omega;
        let y = Vector6::new(dtheta.x, dtheta.y, dtheta.z, dw.x, dw.y, dw.z);
        Some(e + y.dot(&(pr * y)))
    }
}

/// The deviations, per axis, of the part of a settled filter's error that its sensor's noise
/// makes: position (m), attitude (rad), velocity (m/s) and angular velocity (rad/s), read
/// `lead` seconds after an update (a sensor's latency and hold), on samples every `period`
/// seconds of a sensor measuring `measures`.
///
/// This is what measurement noise leaves in the estimate the law reads, whatever moves the
/// payload: the filter's steady gain `K` (from its Riccati recursion on the noise it assumes,
/// [`SensorNoise::assumed`], and the process noise) applied to the sensor's actual `noise` makes the error's noise part obey `e⁺ = (I − K H) F e⁺ − K n`, whose covariance is
/// the fixed point of `Σ = (I − K H) F Σ Fᵀ (I − K H)ᵀ + K R Kᵀ`; it is read `lead` later as
/// `F(lead) Σ F(lead)ᵀ`. The filter's own covariance is larger: it also counts the assumed
/// process noise, which is a design choice, not the payload's motion. Per axis every block is
/// the 2×2 of one coordinate and its rate (the attitude's at `ω̂ = 0`, where `E = I` and
/// `J_l = I`). Iterated to a relative change below 1e-13 (at most 100 000 samples).
pub fn noise_deviations(
    noise: SensorNoise,
    process: ProcessNoise,
    measures: Measures,
    period: f64,
    lead: f64,
) -> SensorNoise {
    let twist = measures.twist();
    let (p, v) = SteadyAxis::new(
        noise.position,
        noise.velocity,
        twist,
        process.acceleration,
        period,
    )
    .noise_part(lead, noise.position, noise.velocity);
    let (r, w) = SteadyAxis::new(
        noise.attitude,
        noise.angular_velocity,
        twist,
        process.angular_acceleration,
        period,
    )
    .noise_part(lead, noise.attitude, noise.angular_velocity);
    SensorNoise {
        position: p,
        attitude: r,
        velocity: v,
        angular_velocity: w,
    }
}

/// The covariance of one axis's sample noise: `diag(pose², rate²)`, the rate's 0 unless the
/// sensor measures it.
fn noise_covariance(pose: f64, rate: f64, twist: bool) -> Matrix2<f64> {
    Matrix2::new(pose * pose, 0.0, 0.0, if twist { rate * rate } else { 0.0 })
}

/// Recursion steps [`SteadyAxis::new`] takes before Newton's.
const STARTING_STEPS: usize = 30;

/// The symmetric solution of the Stein equation `X = A X Aᵀ + W` (2×2, `W` symmetric), from its
/// three unknowns' linear system; `None` where that is singular or the solution not finite.
fn stein(a: &Matrix2<f64>, w: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    let (a11, a12, a21, a22) = (a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]);
    // (x11, x12, x22) ↦ the (11, 12, 22) entries of A X Aᵀ.
    let m = Matrix3::new(
        a11 * a11,
        2.0 * a11 * a12,
        a12 * a12,
        a11 * a21,
        a11 * a22 + a12 * a21,
        a12 * a22,
        a21 * a21,
        2.0 * a21 * a22,
        a22 * a22,
    );
    let x = (Matrix3::identity() - m)
        .lu()
        .solve(&Vector3::new(w[(0, 0)], w[(0, 1)], w[(1, 1)]))?;
    x.iter()
        .all(|v| v.is_finite())
        .then(|| Matrix2::new(x[0], x[1], x[1], x[2]))
}

/// One axis of the settled filter: a coordinate measured with deviation `pose` and, if `twist`,
/// its rate with deviation `rate` (each at least [`NOISE_FLOOR`], as the filter assumes), on
/// the white-acceleration model of density `q`, sampled every `dt` seconds. Its steady gain
/// `K H` (2×2; the second column zero for a pose-only sensor), its transition `F` and the
/// noise covariance `R` it assumes.
struct SteadyAxis {
    /// The steady prior covariance (read by the tests, which check it is the fixed point).
    #[cfg_attr(not(test), allow(dead_code))]
    prior: Matrix2<f64>,
    gain: Matrix2<f64>,
    f: Matrix2<f64>,
    r: Matrix2<f64>,
}

impl SteadyAxis {
    /// The steady gain of the Riccati recursion on the prior covariance,
    /// `P ← F ((I − K H) P (I − K H)ᵀ + K R Kᵀ) Fᵀ + Q` with `K` the Kalman gain of `P`:
    /// [`STARTING_STEPS`] of the recursion from `P = Q` (which give a stabilizing gain), then
    /// Hewer's Newton iteration (each step the fixed-gain recursion's fixed point, a Stein
    /// equation, and the gain of that), to a relative change below 1e-13; where a Stein
    /// equation has no solution, the recursion itself, to the same tolerance (at most 100 000
    /// samples).
    fn new(pose: f64, rate: f64, twist: bool, q: f64, dt: f64) -> Self {
        let f = Matrix2::new(1.0, dt, 0.0, 1.0);
        let qd = Matrix2::new(dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * q;
        let r = noise_covariance(pose.max(NOISE_FLOOR), rate.max(NOISE_FLOOR), twist);
        let gain_of = |p: &Matrix2<f64>| -> Matrix2<f64> {
            if twist {
                (p + r).try_inverse().map_or(Matrix2::zeros(), |s| p * s)
            } else {
                let s = p[(0, 0)] + r[(0, 0)];
                Matrix2::new(p[(0, 0)] / s, 0.0, p[(1, 0)] / s, 0.0)
            }
        };
        // The recursion's map at a fixed gain: P ↦ A P Aᵀ + W.
        let closed = |gain: &Matrix2<f64>| {
            let a = f * (Matrix2::identity() - gain);
            let w = f * gain * r * gain.transpose() * f.transpose() + qd;
            (a, w)
        };
        let moved = |next: &Matrix2<f64>, prior: &Matrix2<f64>| {
            (next - prior).norm() / next.norm().max(f64::MIN_POSITIVE)
        };
        let mut prior = qd;
        let mut steps = 0;
        let mut settled = false;
        while steps < STARTING_STEPS {
            let (a, w) = closed(&gain_of(&prior));
            prior = a * prior * a.transpose() + w;
            steps += 1;
        }
        for _ in 0..50 {
            let (a, w) = closed(&gain_of(&prior));
            let Some(next) = stein(&a, &w).filter(|p| p[(0, 0)] >= 0.0 && p[(1, 1)] >= 0.0) else {
                break;
            };
            let m = moved(&next, &prior);
            prior = next;
            if m < 1e-13 {
                settled = true;
                break;
            }
        }
        while !settled && steps < 100_000 {
            let (a, w) = closed(&gain_of(&prior));
            let next = a * prior * a.transpose() + w;
            settled = moved(&next, &prior) < 1e-13;
            prior = next;
            steps += 1;
        }
        Self {
            gain: gain_of(&prior),
            prior,
            f,
            r,
        }
    }

    /// The deviations of the coordinate's and the rate's noise part, read `lead` after an
    /// update, for a sensor of the actual deviations `pose` and `rate` ([`noise_deviations`]):
    /// the fixed point of
    /// `Σ = (I − K H) F Σ Fᵀ (I − K H)ᵀ + K R Kᵀ`, a Stein equation.
    fn noise_part(&self, lead: f64, pose: f64, rate: f64) -> (f64, f64) {
        let (gain, f) = (self.gain, self.f);
        let r = noise_covariance(pose, rate, self.r[(1, 1)] > 0.0);
        let a = (Matrix2::identity() - gain) * f;
        let w = gain * r * gain.transpose();
        let sigma = stein(&a, &w).unwrap_or_else(|| {
            let mut sigma = w;
            for _ in 0..100_000 {
                let next = a * sigma * a.transpose() + w;
                let moved = (next - sigma).norm() / next.norm().max(f64::MIN_POSITIVE);
                sigma = next;
                if moved < 1e-13 {
                    break;
                }
            }
            sigma
        });
        let fl = Matrix2::new(1.0, lead, 0.0, 1.0);
        let read = fl * sigma * fl.transpose();
        (read[(0, 0)].sqrt(), read[(1, 1)].sqrt())
    }

    /// The steady response of the rate estimate to a true rate `e^{jωt}` (its coordinate
    /// `e^{jωt} / (jω)`), sampled noise-free: the updates `x̂_k = A x̂_{k−1} + K H x(t_k)`,
    /// `A = (I − K H) F`, settle to `x̂_k = X z^k` with `(I − A / z) X = K H x₀`,
    /// `z = e^{jω T_s}`, `x₀ = (1 / (jω), 1)`; the rate's entry of `X`.
    fn rate_response(&self, frequency: f64, dt: f64) -> Complex<f64> {
        let c = |x: f64| Complex::new(x, 0.0);
        let a = (Matrix2::identity() - self.gain) * self.f;
        let z_inv = Complex::from_polar(1.0, -frequency * dt);
        // M = I − A / z, b = K H x₀.
        let m = [
            [c(1.0) - c(a[(0, 0)]) * z_inv, -c(a[(0, 1)]) * z_inv],
            [-c(a[(1, 0)]) * z_inv, c(1.0) - c(a[(1, 1)]) * z_inv],
        ];
        let x0 = [Complex::new(0.0, -1.0 / frequency), c(1.0)];
        let b = [
            c(self.gain[(0, 0)]) * x0[0] + c(self.gain[(0, 1)]) * x0[1],
            c(self.gain[(1, 0)]) * x0[0] + c(self.gain[(1, 1)]) * x0[1],
        ];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        (m[0][0] * b[1] - m[1][0] * b[0]) / det
    }
}

/// The phase lag, rad, of the settled filter's rate estimates (velocity and angular velocity,
/// the larger) behind the true rates, for motion at `frequency` rad/s sampled every `period`
/// seconds by a sensor of `measures` with deviations `noise`, under the process noise
/// `process`: `−arg` of the steady response `X` of the update (`(I − A / z) X = K H x₀`,
/// `A = (I − K H) F`, `z = e^{jω T_s}`, a rate `e^{jωt}` whose coordinate is `e^{jωt} / (jω)`;
/// the attitude's at `ω̂ = 0`). At the sample it was taken from; a sensor's latency and hold
/// add their own delay to the rate read later, which the prediction does not advance.
///
/// For a pose-only sensor and `ω T_s ≪ 1` the filter is, in continuous time, the second-order
/// low-pass `ω_f² / (s² + √2 ω_f s + ω_f²)` on the rate, so the lag is
/// `atan2(√2 x, 1 − x²)` at `x = ω / ω_f`; a sensor of the twist lags less.
pub fn rate_lag(
    noise: SensorNoise,
    process: ProcessNoise,
    measures: Measures,
    period: f64,
    frequency: f64,
) -> f64 {
    let twist = measures.twist();
    let lag = |pose: f64, rate: f64, q: f64| {
        -SteadyAxis::new(pose, rate, twist, q, period)
            .rate_response(frequency, period)
            .arg()
    };
    lag(noise.position, noise.velocity, process.acceleration).max(lag(
        noise.attitude,
        noise.angular_velocity,
        process.angular_acceleration,
    ))
}

/// The inverse of a symmetric positive-definite 3×3 matrix, or an error naming it.
fn inverse_spd3(s: &Matrix3<f64>) -> Result<Matrix3<f64>, ControlError> {
    s.cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| singular("attitude", s.determinant()))
}

/// The error of an innovation covariance that is not positive definite (its determinant).
fn singular(block: &str, determinant: f64) -> ControlError {
    ControlError::NonFinite {
        field: format!("estimator: {block} innovation covariance (not positive definite)"),
        value: determinant,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    use statrs::distribution::{ChiSquared, ContinuousCDF};

    /// A sensor and the motion it watches, as the strategies draw them.
    #[derive(Debug, Clone, Copy)]
    struct Case {
        measures: Measures,
        noise: SensorNoise,
        process: ProcessNoise,
        /// Sample period, s.
        period: f64,
        seed: u64,
    }

    fn case() -> impl Strategy<Value = Case> {
        (
            prop_oneof![Just(Measures::Pose), Just(Measures::PoseAndTwist)],
            (1e-4..5e-3, 1e-3..2e-2, 1e-3..2e-2, 1e-3..2e-2),
            (1e-3..1.0, 1e-3..1.0),
            prop_oneof![Just(0.01), Just(1.0 / 360.0), Just(0.02)],
            any::<u64>(),
        )
            .prop_map(|(measures, (p, r, v, w), (qa, qw), period, seed)| Case {
                measures,
                noise: SensorNoise {
                    position: p,
                    attitude: r,
                    velocity: v,
                    angular_velocity: w,
                },
                process: ProcessNoise {
                    acceleration: qa,
                    angular_acceleration: qw,
                },
                period,
                seed,
            })
    }

    /// A zero-mean normal vector of deviation `sigma` per axis.
    fn normal3(rng: &mut ChaCha8Rng, sigma: f64) -> Vector3<f64> {
        Vector3::from_fn(|_, _| {
            let z: f64 = StandardNormal.sample(rng);
            z * sigma
        })
    }

    /// Per axis, a pair drawn from `N(0, q [[Δ³/3, Δ²/2], [Δ²/2, Δ]])`: the exact increment of
    /// white acceleration of density `q` over `Δ` to position and velocity.
    fn increment(rng: &mut ChaCha8Rng, q: f64, dt: f64) -> (Vector3<f64>, Vector3<f64>) {
        let l = Matrix2::new(dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * q;
        let l = l.cholesky().expect("Q is positive definite").l();
        let a = normal3(rng, 1.0);
        let b = normal3(rng, 1.0);
        (a * l[(0, 0)], a * l[(1, 0)] + b * l[(1, 1)])
    }

    /// One run of the model: the truth moves by the process noise `c.process`, the sensor adds
    /// `c.noise`; the filter assumes the noise scaled by `assumed`. Returns the NEES at the
    /// last sample and the sum and dimension of the NIS over the samples after a burn-in.
    fn run(c: &Case, stream: u64, samples: usize, assumed: f64) -> (f64, f64, usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
        rng.set_stream(stream);
        let dt = c.period;
        let mut truth = BodyState {
            position: normal3(&mut rng, 1.0),
            rotation: exp(&normal3(&mut rng, 1.0)),
            twist: Vector6::zeros(),
        };
        if c.measures == Measures::Pose {
            // The filter's first velocity is zero with INITIAL_SPEED, INITIAL_RATE: draw the
            // truth from that prior.
            let v = normal3(&mut rng, INITIAL_SPEED);
            let w = normal3(&mut rng, INITIAL_RATE);
            truth.twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        }
        let measure = |rng: &mut ChaCha8Rng, s: &BodyState| {
            let n = &c.noise;
            let dp = normal3(rng, n.position);
            let dr = normal3(rng, n.attitude);
            let dv = normal3(rng, n.velocity);
            let dw = normal3(rng, n.angular_velocity);
            Measurement {
                position: s.position + dp,
                rotation: exp(&dr) * s.rotation,
                twist: c
                    .measures
                    .twist()
                    .then(|| s.twist + Vector6::new(dv.x, dv.y, dv.z, dw.x, dw.y, dw.z)),
            }
        };
        let assumed_noise = SensorNoise {
            position: c.noise.position * assumed,
            attitude: c.noise.attitude * assumed,
            velocity: c.noise.velocity * assumed,
            angular_velocity: c.noise.angular_velocity * assumed,
        };
        let first = measure(&mut rng, &truth);
        let mut filter = Estimator::new(assumed_noise, c.process, &first, 0.0).unwrap();
        let (mut nis, mut dof) = (0.0, 0);
        for k in 1..=samples {
            let (dp, dv) = increment(&mut rng, c.process.acceleration, dt);
            let (dth, dw) = increment(&mut rng, c.process.angular_acceleration, dt);
            let v = truth.twist.fixed_rows::<3>(0).into_owned();
            let w = truth.twist.fixed_rows::<3>(3).into_owned();
            truth.position += v * dt + dp;
            truth.rotation = exp(&dth) * exp(&(w * dt)) * truth.rotation;
            let (v, w) = (v + dv, w + dw);
            truth.twist = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            let m = measure(&mut rng, &truth);
            let u = filter.update(&m, k as f64 * dt).unwrap();
            if k > samples / 4 {
                nis += u.nis;
                dof += u.dof;
            }
        }
        (filter.nees(&truth).unwrap(), nis, dof)
    }

    /// Whether `sum` lies within the two-sided 99.999 % interval of a χ² of `dof` degrees
    /// (about ±4.4 standard deviations: the two properties check 48 sums a run).
    fn within(sum: f64, dof: usize) -> bool {
        let chi = ChiSquared::new(dof as f64).unwrap();
        (chi.inverse_cdf(0.000_005)..=chi.inverse_cdf(0.999_995)).contains(&sum)
    }

    /// Over 40 independent runs of 400 samples the NEES at the end and the NIS after the first
    /// quarter of each run: their sums are χ² with 12 × 40 and `dof` degrees.
    fn consistency(c: &Case, assumed: f64) -> ((f64, usize), (f64, usize)) {
        let runs = 40;
        let (mut nees, mut nis, mut dof) = (0.0, 0.0, 0);
        for stream in 0..runs {
            let (e, s, d) = run(c, stream, 400, assumed);
            nees += e;
            nis += s;
            dof += d;
        }
        ((nees, 12 * runs as usize), (nis, dof))
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// On data drawn from its own model the filter is consistent: NEES and NIS within
        /// their χ² bounds, for pose-only and pose-and-twist sensors, at motion capture's
        /// rates and noise.
        #[test]
        fn the_filter_is_consistent_on_its_own_model(c in case()) {
            let ((nees, n), (nis, m)) = consistency(&c, 1.0);
            prop_assert!(within(nees, n), "NEES {nees:.1} over {n} degrees");
            prop_assert!(within(nis, m), "NIS {nis:.1} over {m} degrees");
        }

        /// A filter that believes its sensor twice as good as it is is caught: its NIS lies
        /// above the bound.
        #[test]
        fn a_filter_with_the_wrong_noise_is_caught(c in case()) {
            let (_, (nis, m)) = consistency(&c, 0.5);
            prop_assert!(!within(nis, m), "NIS {nis:.1} over {m} degrees passed");
        }
    }

    /// On a payload at rest the whole error is the noise's part: the deviations of
    /// [`noise_deviations`] are those of 20 000 settled samples of the filter's error, to the
    /// sampling error (±4 % at 1 - 1e-6 confidence would be wider; 5 % bound).
    #[test]
    fn the_noise_part_is_the_error_on_a_payload_at_rest() {
        for measures in [Measures::Pose, Measures::PoseAndTwist] {
            let noise = SensorNoise {
                position: 1e-3,
                attitude: 8.7e-3,
                velocity: 5e-3,
                angular_velocity: 8.7e-3,
            };
            let period = 0.01;
            let process = ProcessNoise::for_bandwidth(15.0, &noise, period);
            let lead = 0.02;
            let expected = noise_deviations(noise, process, measures, period, lead);
            let truth = BodyState {
                position: Vector3::zeros(),
                rotation: Rotation3::identity(),
                twist: Vector6::zeros(),
            };
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let mut draw = |t: &BodyState| {
                let dp = normal3(&mut rng, noise.position);
                let dr = normal3(&mut rng, noise.attitude);
                let dv = normal3(&mut rng, noise.velocity);
                let dw = normal3(&mut rng, noise.angular_velocity);
                Measurement {
                    position: t.position + dp,
                    rotation: exp(&dr) * t.rotation,
                    twist: measures
                        .twist()
                        .then(|| Vector6::new(dv.x, dv.y, dv.z, dw.x, dw.y, dw.z)),
                }
            };
            let mut f = Estimator::new(noise, process, &draw(&truth), 0.0).unwrap();
            let mut sums = [0.0; 4];
            let (burn, n) = (2_000, 20_000);
            for k in 1..burn + n {
                f.update(&draw(&truth), k as f64 * period).unwrap();
                if k >= burn {
                    let s = f.state_at(f.time() + lead);
                    let r = log(&s.rotation);
                    sums[0] += s.position.norm_squared() / 3.0;
                    sums[1] += r.norm_squared() / 3.0;
                    sums[2] += s.twist.fixed_rows::<3>(0).norm_squared() / 3.0;
                    sums[3] += s.twist.fixed_rows::<3>(3).norm_squared() / 3.0;
                }
            }
            let got = sums.map(|x| (x / n as f64).sqrt());
            let want = [
                expected.position,
                expected.attitude,
                expected.velocity,
                expected.angular_velocity,
            ];
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g / w - 1.0).abs() < 0.05,
                    "{measures:?}: {got:?} against {want:?}"
                );
            }
            assert!(
                expected.velocity < noise.velocity,
                "{measures:?}: {expected:?}"
            );
        }
    }

    /// Between samples the estimate is the model's prediction, and a sample at the estimate's
    /// own time does not move it forward.
    #[test]
    fn between_samples_the_estimate_is_predicted() {
        let noise = SensorNoise {
            position: 1e-3,
            attitude: 1e-2,
            velocity: 5e-3,
            angular_velocity: 1e-2,
        };
        let w = Vector6::new(0.5, -0.2, 0.1, 0.3, 0.0, -0.4);
        let first = Measurement {
            position: Vector3::new(1.0, 2.0, 3.0),
            rotation: Rotation3::identity(),
            twist: Some(w),
        };
        let f = Estimator::new(
            noise,
            ProcessNoise::for_bandwidth(20.0, &noise, 0.01),
            &first,
            2.0,
        )
        .unwrap();
        let s = f.state_at(2.5);
        assert_eq!(s.position, first.position + w.fixed_rows::<3>(0) * 0.5);
        assert_eq!(s.rotation, exp(&(w.fixed_rows::<3>(3).into_owned() * 0.5)));
        assert_eq!(f.state_at(1.0), f.state());
    }

    /// The derived process noise gives a pose-only filter on a noiseless plant the bandwidth it
    /// was asked for: the steady-state position gain of the continuous filter `√2 ω_f`
    /// per unit of `T_s` (`K_p ≈ √2 ω_f T_s`, `K_v ≈ ω_f² T_s` for `ω_f T_s ≪ 1`).
    #[test]
    fn the_derived_process_noise_gives_the_bandwidth() {
        let noise = SensorNoise {
            position: 1e-3,
            attitude: 1e-2,
            velocity: 0.0,
            angular_velocity: 0.0,
        };
        let (wf, ts) = (5.0, 1e-3);
        let q = ProcessNoise::for_bandwidth(wf, &noise, ts);
        let first = Measurement {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: None,
        };
        let mut f = Estimator::new(noise, q, &first, 0.0).unwrap();
        for k in 1..20_000 {
            f.update(&first, k as f64 * ts).unwrap();
        }
        let p = f.translation_covariance();
        let s = p[(0, 0)] + noise.position.powi(2);
        let (kp, kv) = (p[(0, 0)] / s, p[(1, 0)] / s);
        assert!(
            (kp / (2f64.sqrt() * wf * ts) - 1.0).abs() < 0.02,
            "K_p {kp}"
        );
        assert!((kv / (wf * wf * ts) - 1.0).abs() < 0.02, "K_v {kv}");
    }

    /// The measured lag of the running filter's rate estimates behind a noiseless sinusoidal
    /// motion at `frequency` (rad/s, on every axis of translation and rotation, rates of
    /// amplitude `amplitude`), from a least-squares fit of `v̂ = c cos ωt + d sin ωt` over the
    /// last quarter of `samples`: `(translation, rotation)`, rad.
    fn measured_lag(
        noise: SensorNoise,
        process: ProcessNoise,
        measures: Measures,
        period: f64,
        frequency: f64,
        amplitude: f64,
        samples: usize,
    ) -> (f64, f64) {
        let truth = |t: f64| {
            let (s, c) = (frequency * t).sin_cos();
            let w = amplitude * c;
            let angle = amplitude * s / frequency;
            BodyState {
                position: Vector3::repeat(angle),
                rotation: exp(&Vector3::new(angle, 0.0, 0.0)),
                twist: Vector6::new(w, w, w, w, 0.0, 0.0),
            }
        };
        let first = Measurement::of(&truth(0.0), measures);
        let mut f = Estimator::new(noise, process, &first, 0.0).unwrap();
        // Normal equations of the fit for each of the two rates.
        let mut normal = [[0.0; 3]; 2];
        let mut rhs = [[0.0; 2]; 2];
        for k in 1..samples {
            let t = k as f64 * period;
            f.update(&Measurement::of(&truth(t), measures), t).unwrap();
            if k < 3 * samples / 4 {
                continue;
            }
            let (s, c) = (frequency * t).sin_cos();
            let st = f.state();
            for (j, v) in [st.twist[0], st.twist[3]].into_iter().enumerate() {
                normal[j][0] += c * c;
                normal[j][1] += c * s;
                normal[j][2] += s * s;
                rhs[j][0] += c * v;
                rhs[j][1] += s * v;
            }
        }
        let lag = |n: [f64; 3], r: [f64; 2]| {
            let det = n[0] * n[2] - n[1] * n[1];
            let c = (n[2] * r[0] - n[1] * r[1]) / det;
            let d = (n[0] * r[1] - n[1] * r[0]) / det;
            // v̂ = |X| cos(ωt − lag) = |X| (cos lag cos ωt + sin lag sin ωt).
            d.atan2(c)
        };
        (lag(normal[0], rhs[0]), lag(normal[1], rhs[1]))
    }

    /// A sensor, its filter and a frequency, for the lag's checks.
    fn lag_case() -> impl Strategy<Value = (Measures, SensorNoise, f64, f64, f64)> {
        (
            prop_oneof![Just(Measures::Pose), Just(Measures::PoseAndTwist)],
            1e-4..5e-3f64,
            1e-3..2e-2f64,
            prop_oneof![Just(0.002), Just(0.005), Just(0.01)],
            5.0..60.0f64,
            0.1..2.0f64,
        )
            .prop_map(|(measures, pose, rate, period, bandwidth, ratio)| {
                let noise = SensorNoise {
                    position: pose,
                    attitude: 10.0 * pose,
                    velocity: rate,
                    angular_velocity: 3.0 * rate,
                };
                (measures, noise, period, bandwidth, ratio * bandwidth)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// The steady response's lag is the running filter's, on noiseless sinusoidal motion
        /// in translation and rotation (small angles, where the attitude filter is linear).
        #[test]
        fn the_rate_lag_is_the_running_filters((measures, noise, period, bandwidth, frequency) in lag_case()) {
            let process = ProcessNoise::for_bandwidth(bandwidth, &noise, period);
            let samples = ((40.0 / bandwidth + 8.0 * std::f64::consts::TAU / frequency) / period) as usize;
            let (t, r) = measured_lag(noise, process, measures, period, frequency, 1e-4, samples);
            let want = rate_lag(noise, process, measures, period, frequency);
            prop_assert!((t.max(r) - want).abs() < 1e-3 + 1e-3 * want.abs(),
                "measured {t} / {r}, closed form {want}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Newton's steady prior is the Riccati recursion's fixed point: one more step of the
        /// recursion from it moves it by less than 1e-10 of itself.
        #[test]
        fn the_steady_prior_is_the_recursions_fixed_point((measures, noise, period, bandwidth, _) in lag_case()) {
            let process = ProcessNoise::for_bandwidth(bandwidth, &noise, period);
            for (pose, rate, q) in [
                (noise.position, noise.velocity, process.acceleration),
                (noise.attitude, noise.angular_velocity, process.angular_acceleration),
            ] {
                let axis = SteadyAxis::new(pose, rate, measures.twist(), q, period);
                let dt = period;
                let qd = Matrix2::new(dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt) * q;
                let a = Matrix2::identity() - axis.gain;
                let post = a * axis.prior * a.transpose() + axis.gain * axis.r * axis.gain.transpose();
                let next = axis.f * post * axis.f.transpose() + qd;
                let moved = (next - axis.prior).norm() / axis.prior.norm();
                prop_assert!(moved < 1e-10, "moved {moved}");
            }
        }
    }

    /// A pose-only filter at `ω T_s ≪ 1` is the continuous second-order low-pass on the rate:
    /// lag `atan2(√2 x, 1 − x²)` at `x = ω / ω_f`; a sensor of the twist lags less.
    #[test]
    fn a_pose_only_filter_lags_as_its_continuous_low_pass() {
        let noise = SensorNoise {
            position: 1e-3,
            attitude: 1e-3,
            velocity: 5e-3,
            angular_velocity: 5e-3,
        };
        let (wf, ts) = (10.0, 1e-4);
        let q = ProcessNoise::for_bandwidth(wf, &noise, ts);
        for x in [0.1, 0.3, 0.5, 1.0, 2.0] {
            let got = rate_lag(noise, q, Measures::Pose, ts, x * wf);
            let want = (2f64.sqrt() * x).atan2(1.0 - x * x);
            // The discrete filter's extra lag is of order ω T_s.
            assert!(
                (got - want).abs() < 2.0 * x * wf * ts + 1e-3,
                "{x}: {got} {want}"
            );
            let twist = rate_lag(noise, q, Measures::PoseAndTwist, ts, x * wf);
            assert!(twist < got, "{x}: {twist} {got}");
        }
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let first = Measurement {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: None,
        };
        let q = ProcessNoise {
            acceleration: 1.0,
            angular_acceleration: 1.0,
        };
        let bad = SensorNoise {
            velocity: -1.0,
            ..SensorNoise::default()
        };
        let e = Estimator::new(bad, q, &first, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("noise.velocity"), "{e}");
        let zero = ProcessNoise {
            acceleration: 0.0,
            ..q
        };
        let e = Estimator::new(SensorNoise::default(), zero, &first, 0.0).unwrap_err();
        assert!(e.to_string().starts_with("estimator.acceleration"), "{e}");
        let mut f = Estimator::new(SensorNoise::default(), q, &first, 0.0).unwrap();
        let nan = Measurement {
            position: Vector3::new(f64::NAN, 0.0, 0.0),
            ..first
        };
        assert!(f.update(&nan, 0.01).is_err());
    }
}
