//! One agent of the team (docs/model.md §4): the agent that holds its estimates and integrates
//! them, on the stateless law of [`crate::law`].
//!
//! ```text
//! ŵ_i = [f̂_i; τ̂_i] = Y â_i − D_i s               desired wrench about P_s, world frame
//! f_i = f̂_i,  τ_i = τ̂_i − (R d̂_i) × f̂_i            applied at the agent's own point
//! â̇_i = −Γ_a Yᵀ s
//! ḋ̂_i = Γ_d Rᵀ (f̂_i × s_ω)
//! ```
//!
//! with the damping `D_i s = K s` about `P_s` (the paper's law) or `G_i K G_iᵀ s` at the agent's
//! own point (docs/model.md §7a, [`Feedback`]). How the team's parameters are split among the agents
//! is set by each agent's `Γ_a` and first estimate ([`crate::sharing`]); the law does not change.
//! Under measurement noise each rate is less the bias the noise gives it ([`crate::noise`]).
//!
//! The agent sees only the shared measurement, the reference, its own gains and its own
//! estimates: no communication.

use cotransport_model::{BodyState, Gravity, ParamVector, Reference};
use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::gains::Feedback;
use crate::law::{
    EstimateRates, Estimates, LawOutput, adaptation_rates, check_period, control_law,
    damping_matrix,
};
use crate::noise::{MeasurementNoise, factor_bias};
use crate::{ControlError, Gains, Matrix10};

/// Halvings of `[κ_min, 1]` that make the grid of [`Agent::step_with`]: `κ` to within `2⁻⁶` of
/// the interval.
pub const MARGIN_BISECTIONS: usize = 6;

/// Points of the margin grid below `κ = 1`: `κ_0 = κ_min, …, κ_{63}`; `κ_{64} = 1`.
const MARGIN_GRID: usize = 1 << MARGIN_BISECTIONS;

/// `κ_j` of the margin grid (`j ≤ 64`): the lower end the bisection of `[κ_min, 1]` reaches
/// when the binary digits of `j` (most significant first) say which half it keeps, the same
/// number to the bit whichever way the search got there; `κ_{64} = 1`.
pub fn margin_grid(kappa_min: f64, j: usize) -> f64 {
    if j >= MARGIN_GRID {
        return 1.0;
    }
    let (mut lo, mut hi) = (kappa_min, 1.0);
    for level in (0..MARGIN_BISECTIONS).rev() {
        let mid = 0.5 * (lo + hi);
        if (j >> level) & 1 == 1 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The largest `j < 64` that `accepts`, given that the accepted points are those below a
/// threshold (a prefix of `0..64`), searched from `start`, the last answer. From `start ≥ 64`
/// (no answer below 1 to start from) it is the bisection of `[κ_min, 1]`: `0` first, then six
/// halvings. Otherwise `start` first, then steps of 1, 2, 4, … up from an accepted point or
/// down from a refused one until the threshold is bracketed, then bisection of the bracket: 2
/// calls when the threshold has not moved by a grid point, about `2 log₂(m + 1) + 1` when it
/// moved by `m`. `None` if not even `0` is accepted. Every call past the first accepted one is
/// above it, so the last accepted call is the answer.
pub fn largest_accepted<E>(
    start: usize,
    accepts: &mut dyn FnMut(usize) -> Result<bool, E>,
) -> Result<Option<usize>, E> {
    // `lo` accepted (if any), `hi` refused (64: κ = 1, refused by the caller's first call).
    let (mut lo, mut hi) = (None, MARGIN_GRID);
    if start >= MARGIN_GRID {
        if accepts(0)? {
            lo = Some(0);
        }
    } else if accepts(start)? {
        lo = Some(start);
        let mut step = 1;
        while start + step < hi {
            if accepts(start + step)? {
                lo = Some(start + step);
                step *= 2;
            } else {
                hi = start + step;
            }
        }
    } else {
        hi = start;
        let mut step = 1;
        while lo.is_none() && hi > 0 {
            let j = hi.saturating_sub(step);
            if accepts(j)? {
                lo = Some(j);
            } else {
                hi = j;
                step *= 2;
            }
        }
    }
    let Some(mut lo) = lo else {
        return Ok(None);
    };
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if accepts(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Some(lo))
}

/// The set `Θ_i` an agent's estimates are projected onto after each step (docs/model.md §8): its mass
/// share `â_i[0]` in `[0, mass_max]`, and its point `d̂_i` within `grasp_radius` of
/// `grasp_centre`. Each projection is in its own term's metric of the Lyapunov function
/// (`Γ_{a,i}⁻¹`, `Γ_d⁻¹`), so it keeps the proof (`V̇ ≤ −Σ (G_iᵀs)ᵀK(G_iᵀs)`) whenever the
/// truth lies in the set: some split of the composite has every share's mass in
/// `[0, mass_max]` (always, when `mass_max` bounds the whole composite's mass: one agent may
/// then carry all of it), and the agent's point is within `grasp_radius` of the centre. It
/// stops the estimates winding up while the actuators cannot deliver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateBounds {
    /// Largest mass share, kg.
    pub mass_max: f64,
    /// Centre of the ball the point estimate stays in (payload frame, from `P_s`), m.
    pub grasp_centre: Vector3<f64>,
    /// Radius of that ball, m.
    pub grasp_radius: f64,
}

/// Bisections of the multiplier in [`EstimateBounds::project_point`]: to round-off.
const BALL_BISECTIONS: usize = 100;

impl EstimateBounds {
    /// The `Γ⁻¹`-metric projection of `a` onto `{0 ≤ a[0] ≤ mass_max}`: `a` itself inside, else
    /// `a − Γ e₀ (a[0] − m) / Γ₀₀` with `m` the nearer bound (the slab's closest point in that
    /// metric, which moves the other entries along `Γ e₀`). `gamma` must be positive definite.
    pub fn project_mass(&self, gamma: &Matrix10, a: &ParamVector) -> ParamVector {
        let m = a[0].clamp(0.0, self.mass_max);
        if m == a[0] {
            return *a;
        }
        let mut x = a - gamma.column(0) * ((a[0] - m) / gamma[(0, 0)]);
        x[0] = m;
        x
    }

    /// The `Γ⁻¹`-metric projection of `d` onto the ball: `d` itself inside, else
    /// `c + Q diag(1 / (1 + μ λ_k)) Qᵀ (d − c)` with `Γ = Q Λ Qᵀ` and `μ > 0` the multiplier
    /// that puts it on the sphere (radial when `Γ ∝ I`). `gamma` must be positive definite.
    pub fn project_point(&self, gamma: &Matrix3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
        let r = d - self.grasp_centre;
        let rho = self.grasp_radius;
        if r.norm() <= rho {
            return *d;
        }
        let eig = gamma.symmetric_eigen();
        let z = eig.eigenvectors.transpose() * r;
        let at = |mu: f64| -> Vector3<f64> {
            Vector3::from_fn(|k, _| z[k] / (1.0 + mu * eig.eigenvalues[k]))
        };
        // |at(μ)| falls from |r| > ρ at μ = 0; at μ_hi = |r| / (ρ λ_min) it is ≤ ρ.
        let (mut lo, mut hi) = (0.0, r.norm() / (rho * eig.eigenvalues.min()));
        for _ in 0..BALL_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if at(mid).norm() > rho {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.grasp_centre + eig.eigenvectors * at(hi)
    }
}

/// Options of the adaptation; all off by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AgentOptions {
    /// Project the estimates onto these bounds after each update (keeps the proof).
    pub bounds: Option<EstimateBounds>,
    /// Freeze adaptation while `|s| <` this (m/s and rad/s mixed, as `s` is); 0 turns it off.
    /// Stops slow parameter drift under noise at the cost of a small residual error.
    pub deadband: f64,
    /// The measurement noise whose bias the rates remove ([`crate::noise`]); zero (the default)
    /// leaves the paper's rates.
    pub noise: MeasurementNoise,
}

/// One agent: its gains, options and estimates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Agent {
    gains: Gains,
    gravity: Gravity,
    options: AgentOptions,
    estimates: Estimates,
    /// The torque damping's fraction in use (1 but under [`Feedback::MarginAware`], where
    /// [`Agent::step_with`] sets it each tick).
    kappa: f64,
}

impl Agent {
    /// An agent with validated gains and finite initial estimates.
    pub fn new(
        gains: Gains,
        gravity: Gravity,
        initial: Estimates,
        options: AgentOptions,
    ) -> Result<Self, ControlError> {
        gains.validate()?;
        check_finite("gravity", std::slice::from_ref(&gravity.0))?;
        check_finite("estimates.a", initial.a.as_slice())?;
        check_finite("estimates.d", initial.d.as_slice())?;
        if !(options.deadband.is_finite() && options.deadband >= 0.0) {
            return Err(ControlError::Negative {
                field: "options.deadband",
                value: options.deadband,
            });
        }
        options.noise.validate()?;
        if let Some(b) = &options.bounds {
            for (field, value) in [
                ("options.bounds.mass_max", b.mass_max),
                ("options.bounds.grasp_radius", b.grasp_radius),
            ] {
                if !(value.is_finite() && value > 0.0) {
                    return Err(ControlError::NotPositive { field, value });
                }
            }
            check_finite("options.bounds.grasp_centre", b.grasp_centre.as_slice())?;
        }
        Ok(Self {
            gains,
            gravity,
            options,
            estimates: initial,
            kappa: 1.0,
        })
    }

    /// The gains.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The options (bounds, deadband, compensated noise).
    pub fn options(&self) -> &AgentOptions {
        &self.options
    }

    /// The current estimates.
    pub fn estimates(&self) -> &Estimates {
        &self.estimates
    }

    /// Replaces the estimates (a reset, or a state set by an external integrator). Refuses
    /// non-finite values.
    pub fn set_estimates(&mut self, estimates: Estimates) -> Result<(), ControlError> {
        check_finite("estimates.a", estimates.a.as_slice())?;
        check_finite("estimates.d", estimates.d.as_slice())?;
        self.estimates = estimates;
        Ok(())
    }

    /// `D_i` at the attitude `rotation`, the current `d̂_i` and `κ` ([`damping_matrix`]).
    pub fn damping(&self, rotation: &Rotation3<f64>) -> Matrix6<f64> {
        damping_matrix(&self.gains, rotation, &self.estimates.d, self.kappa)
    }

    /// The torque damping's fraction `κ` in use (1 but under [`Feedback::MarginAware`]).
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// Sets `κ` (clamped to `[κ_min, 1]`; ignored but under [`Feedback::MarginAware`]), as
    /// [`Self::step_with`] does each tick.
    pub fn set_kappa(&mut self, kappa: f64) {
        if self.gains.feedback == Feedback::MarginAware && kappa.is_finite() {
            self.kappa = kappa.clamp(self.gains.kappa_min, 1.0);
        }
    }

    /// The law at the current estimates, without changing them. Refuses non-finite inputs.
    pub fn law(&self, state: &BodyState, reference: &Reference) -> Result<LawOutput, ControlError> {
        check_finite("state.position", state.position.as_slice())?;
        check_finite("state.rotation", state.rotation.matrix().as_slice())?;
        check_finite("state.twist", state.twist.as_slice())?;
        check_finite("reference.position", reference.position.as_slice())?;
        check_finite("reference.rotation", reference.rotation.matrix().as_slice())?;
        check_finite("reference.velocity", reference.velocity.as_slice())?;
        check_finite(
            "reference.angular_velocity",
            reference.angular_velocity.as_slice(),
        )?;
        check_finite("reference.acceleration", reference.acceleration.as_slice())?;
        check_finite(
            "reference.angular_acceleration",
            reference.angular_acceleration.as_slice(),
        )?;
        self.law_at(state, reference, self.kappa)
    }

    /// The law at `kappa` on inputs [`Self::law`] checked; refuses a non-finite wrench.
    fn law_at(
        &self,
        state: &BodyState,
        reference: &Reference,
        kappa: f64,
    ) -> Result<LawOutput, ControlError> {
        let out = control_law(
            &self.gains,
            self.gravity,
            state,
            reference,
            &self.estimates,
            kappa,
        );
        // Finite inputs can still overflow (a measurement of 1e308 m/s, say): never pass on a
        // non-finite wrench.
        check_finite("wrench", out.wrench.as_slice())?;
        check_finite("wrench", out.applied.as_slice())?;
        Ok(out)
    }

    /// The adaptation rates at `out`, the law at `state` and `reference` (zero inside the
    /// deadband), less the bias of the options' measurement noise ([`crate::noise`]).
    pub fn rates(
        &self,
        state: &BodyState,
        reference: &Reference,
        out: &LawOutput,
    ) -> EstimateRates {
        if out.tracking.s.norm() < self.options.deadband {
            return EstimateRates {
                a: ParamVector::zeros(),
                d: Vector3::zeros(),
            };
        }
        let mut rates = adaptation_rates(&self.gains, state, out);
        if self.options.noise.is_on() {
            let bias = factor_bias(
                &self.options.noise,
                &self.gains,
                state,
                reference,
                &self.estimates,
                out,
                |moved| {
                    control_law(
                        &self.gains,
                        self.gravity,
                        moved,
                        reference,
                        &self.estimates,
                        out.kappa,
                    )
                },
            );
            rates.a += self.gains.gamma_a * bias.regressor;
            rates.d -= self.gains.gamma_d * bias.grasp;
        }
        rates
    }

    /// One control tick of `dt` seconds: the law at the current estimates, then a forward-Euler
    /// step of the estimates (and the bounds, if set). Returns the law's output.
    pub fn step(
        &mut self,
        state: &BodyState,
        reference: &Reference,
        dt: f64,
    ) -> Result<LawOutput, ControlError> {
        check_period(dt)?;
        let out = self.law(state, reference)?;
        let rates = self.rates(state, reference, &out);
        self.integrate(&rates, dt);
        Ok(out)
    }

    /// One control tick under [`Feedback::MarginAware`]: the largest `κ` of the margin grid
    /// ([`margin_grid`]: `κ_min`, 63 points the bisection of `[κ_min, 1]` reaches, and 1) whose
    /// wrench `realisable` accepts (the agent's own allocator: no communication), then the law
    /// at that `κ` and a forward-Euler step of the estimates. `κ = 1` first (one call when the
    /// full damping is realisable); otherwise the search starts from the last tick's `κ`
    /// ([`largest_accepted`]: two calls when the margin has not moved by a grid point). With a
    /// block-diagonal `K` the wrench is affine in `κ` and the attainable set convex, so the
    /// realisable `κ` form an interval and this is the bisection's answer; the search assumes so.
    /// If not even `κ_min` is realisable, `κ_min`. Under the other feedbacks it is
    /// [`Self::step`] and `realisable` is not called.
    pub fn step_with(
        &mut self,
        state: &BodyState,
        reference: &Reference,
        dt: f64,
        realisable: &mut dyn FnMut(&LawOutput) -> bool,
    ) -> Result<LawOutput, ControlError> {
        if self.gains.feedback != Feedback::MarginAware {
            return self.step(state, reference, dt);
        }
        check_period(dt)?;
        let kappa_min = self.gains.kappa_min;
        // The last tick's grid point (κ may also have been set by the caller).
        let last = ((self.kappa - kappa_min) / (1.0 - kappa_min) * MARGIN_GRID as f64).round();
        self.kappa = 1.0;
        let mut out = self.law(state, reference)?;
        if !realisable(&out) {
            let mut best = None;
            let found = largest_accepted(last as usize, &mut |j| {
                let candidate = self.law_at(state, reference, margin_grid(kappa_min, j))?;
                let ok = realisable(&candidate);
                if ok {
                    best = Some(candidate);
                }
                Ok::<_, ControlError>(ok)
            })?;
            out = match (found, best) {
                (Some(_), Some(accepted)) => accepted,
                _ => self.law_at(state, reference, kappa_min)?,
            };
            self.kappa = out.kappa;
        }
        let rates = self.rates(state, reference, &out);
        self.integrate(&rates, dt);
        Ok(out)
    }

    /// Advances the estimates by `rates · dt` and projects them onto the bounds, if set.
    pub fn integrate(&mut self, rates: &EstimateRates, dt: f64) {
        self.estimates.a += rates.a * dt;
        self.estimates.d += rates.d * dt;
        if let Some(b) = &self.options.bounds {
            self.estimates.a = b.project_mass(&self.gains.gamma_a, &self.estimates.a);
            self.estimates.d = b.project_point(&self.gains.gamma_d, &self.estimates.d);
        }
    }
}

fn check_finite(field: &'static str, values: &[f64]) -> Result<(), ControlError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(ControlError::NonFinite {
            field: field.to_owned(),
            value: *v,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_model::strategies::{param_vector, unit_vector, vector3};
    use nalgebra::Rotation3;
    use nalgebra::Vector6;
    use proptest::prelude::*;
    use proptest::test_runner::TestCaseError;

    fn agent() -> Agent {
        let initial = Estimates {
            a: ParamVector::zeros(),
            d: Vector3::zeros(),
        };
        Agent::new(
            Gains::default(),
            Gravity::EARTH,
            initial,
            AgentOptions::default(),
        )
        .unwrap()
    }

    fn state() -> BodyState {
        BodyState {
            position: Vector3::new(0.1, 0.0, 0.0),
            rotation: Rotation3::identity(),
            twist: Vector6::zeros(),
        }
    }

    /// `step_with` settles on the largest realisable `κ` of the margin grid: from `κ = 1`
    /// (the bisection's eight calls), then from the last tick's `κ` (two calls).
    #[test]
    fn margin_aware_step_settles_on_the_largest_realisable_kappa() {
        let gains = Gains {
            feedback: Feedback::MarginAware,
            k: Matrix6::from_fn(|i, j| if i == j { 10.0 + i as f64 } else { 0.3 }),
            ..Gains::default()
        };
        let d = Vector3::new(-0.8, 1.2, 0.1);
        let mut agent = Agent::new(
            gains,
            Gravity::EARTH,
            Estimates {
                a: ParamVector::repeat(0.1),
                d,
            },
            AgentOptions::default(),
        )
        .unwrap();
        agent.set_kappa(-3.0);
        assert_eq!(agent.kappa(), gains.kappa_min);
        agent.set_kappa(7.0);
        assert_eq!(agent.kappa(), 1.0);
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let mut calls = 0;
        let out = agent
            .step_with(&state(), &r, 0.01, &mut |o| {
                calls += 1;
                o.kappa <= 0.3
            })
            .unwrap();
        assert!(out.kappa <= 0.3 && out.kappa > 0.3 - (1.0 - gains.kappa_min) / 64.0);
        assert_eq!(calls, 2 + MARGIN_BISECTIONS);
        let mut warm = 0;
        let again = agent
            .step_with(&state(), &r, 0.01, &mut |o| {
                warm += 1;
                o.kappa <= 0.3
            })
            .unwrap();
        assert_eq!((again.kappa, warm), (out.kappa, 3));
        let out = agent.step_with(&state(), &r, 0.01, &mut |_| true).unwrap();
        assert_eq!(out.kappa, 1.0);
    }

    /// The bisection of `[κ_min, 1]` as it was written before the warm start: `κ = 1`, then
    /// `κ_min`, then [`MARGIN_BISECTIONS`] halvings (the reference the search must match).
    fn bisection(kappa_min: f64, accepts: impl Fn(f64) -> bool) -> f64 {
        if accepts(1.0) {
            return 1.0;
        }
        let (mut lo, mut hi) = (kappa_min, 1.0);
        if accepts(lo) {
            for _ in 0..MARGIN_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if accepts(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        lo
    }

    /// Every answer of `search` from every start against every threshold (exhaustive: 65 × 65
    /// cases) is the largest accepted point, and it takes at most `2 ⌊log₂ m⌋ + 3` calls when
    /// the answer is `m ≥ 1` grid points from a warm start (2 when `m = 0`), at most 7 cold.
    fn check_search(
        search: impl Fn(usize, &mut dyn FnMut(usize) -> Result<bool, ()>) -> Option<usize>,
    ) -> Result<(), String> {
        for threshold in 0..=MARGIN_GRID {
            let answer = threshold.checked_sub(1);
            for start in 0..=MARGIN_GRID {
                let mut calls = 0u32;
                let found = search(start, &mut |j| {
                    calls += 1;
                    Ok(j < threshold)
                });
                if found != answer {
                    return Err(format!("start {start}, threshold {threshold}: {found:?}"));
                }
                let bound = if start >= MARGIN_GRID {
                    1 + MARGIN_BISECTIONS as u32
                } else {
                    match answer.unwrap_or(0).abs_diff(start) {
                        0 => 2,
                        m => 2 * m.ilog2() + 3,
                    }
                };
                if calls > bound {
                    return Err(format!(
                        "start {start}, threshold {threshold}: {calls} calls > {bound}"
                    ));
                }
            }
        }
        Ok(())
    }

    #[test]
    fn the_warm_search_finds_the_largest_accepted_point() {
        check_search(|start, accepts| largest_accepted(start, accepts).unwrap()).unwrap();
    }

    /// The check fails a search that stops at its bracket's lower end without bisecting it.
    #[test]
    fn the_search_check_fails_a_search_without_its_last_bisection() {
        let broken = |start: usize, accepts: &mut dyn FnMut(usize) -> Result<bool, ()>| {
            let start = start.min(MARGIN_GRID - 1);
            let mut step = 1;
            if !accepts(start).unwrap() {
                return None;
            }
            let mut lo = start;
            while lo + step < MARGIN_GRID && accepts(lo + step).unwrap() {
                lo += step;
                step *= 2;
            }
            Some(lo)
        };
        assert!(check_search(broken).is_err());
    }

    proptest! {
        #![proptest_config(cotransport_model::strategies::cases(2000))]

        /// The grid points are the bisection's numbers to the bit: from any start, the search's
        /// `κ` is the bisection's for a realisable set `κ ≤ θ`.
        #[test]
        fn the_search_gives_the_bisections_kappa_to_the_bit(
            kappa_min in 1e-3f64..0.9,
            fraction in 0.0f64..1.0,
            start in 0usize..=MARGIN_GRID,
        ) {
            let theta = kappa_min + fraction * (1.0 - kappa_min);
            let reference = bisection(kappa_min, |k| k <= theta);
            let found = largest_accepted(start, &mut |j| {
                Ok::<_, ()>(margin_grid(kappa_min, j) <= theta)
            })
            .unwrap();
            let kappa = found.map_or(kappa_min, |j| margin_grid(kappa_min, j));
            prop_assert_eq!(kappa.to_bits(), reference.to_bits(), "{} {}", kappa, reference);
        }
    }

    #[test]
    fn non_finite_measurements_are_refused() {
        let mut s = state();
        s.twist[4] = f64::NAN;
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let e = agent().law(&s, &r).unwrap_err();
        assert_eq!(e.to_string(), "state.twist is not finite (NaN)");
        let mut a = agent();
        let e = a.step(&state(), &r, 0.0).unwrap_err();
        assert_eq!(e.to_string(), "dt must be positive, got 0");
    }

    #[test]
    fn an_overflowing_wrench_is_refused() {
        let mut s = state();
        s.twist[0] = 1e308;
        s.twist[4] = 1e308;
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let initial = Estimates {
            a: ParamVector::repeat(1.0),
            d: Vector3::zeros(),
        };
        let a = Agent::new(
            Gains::default(),
            Gravity::EARTH,
            initial,
            AgentOptions::default(),
        )
        .unwrap();
        let e = a.law(&s, &r).unwrap_err();
        assert!(e.to_string().starts_with("wrench is not finite"), "{e}");
    }

    #[test]
    fn deadband_freezes_adaptation_and_bounds_hold_the_mass() {
        let r = Reference::hold(Vector3::zeros(), Rotation3::identity());
        let initial = Estimates {
            a: ParamVector::zeros(),
            d: Vector3::zeros(),
        };
        let opts = AgentOptions {
            deadband: 1e3,
            bounds: None,
            ..AgentOptions::default()
        };
        let mut a = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap();
        a.step(&state(), &r, 0.01).unwrap();
        assert_eq!(a.estimates().a, ParamVector::zeros());

        let bounds = bounds(1e-6);
        let opts = AgentOptions {
            deadband: 0.0,
            bounds: Some(bounds),
            ..AgentOptions::default()
        };
        let mut a = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap();
        for _ in 0..100 {
            a.step(&state(), &r, 0.1).unwrap();
            let m = a.estimates().a[0];
            assert!((0.0..=1e-6).contains(&m), "{m}");
        }
    }

    fn bounds(mass_max: f64) -> EstimateBounds {
        EstimateBounds {
            mass_max,
            grasp_centre: Vector3::new(0.5, -0.2, 0.1),
            grasp_radius: 1.0,
        }
    }

    /// A positive definite 10×10 metric `A Aᵀ + 0.1 I`, from a matrix with entries in
    /// `[−2, 2]`: strongly coupled, the case an entrywise clip gets wrong.
    fn metric() -> impl Strategy<Value = Matrix10> {
        proptest::collection::vec(-2.0..=2.0f64, 100).prop_map(|v| {
            let a = Matrix10::from_column_slice(&v);
            a * a.transpose() + Matrix10::identity() * 0.1
        })
    }

    /// `⟨y − x, z − x⟩_{Γ⁻¹} ≤ 0` for the projection `x` of `y` and every `z` of the set: the
    /// inequality the proof needs (docs/model.md §8), and `x` in the set.
    fn check_projection(
        gamma: &Matrix10,
        y: &ParamVector,
        z: &ParamVector,
        project: impl Fn(&ParamVector) -> ParamVector,
    ) -> Result<(), TestCaseError> {
        let x = project(y);
        let bounds = bounds(2.0);
        prop_assert!((0.0..=bounds.mass_max).contains(&x[0]), "{}", x[0]);
        let inv = gamma.cholesky().expect("positive definite").inverse();
        let inner = (y - x).dot(&(inv * (z - x)));
        let scale = (y - x).dot(&(inv * (y - x))).sqrt() * (z - x).dot(&(inv * (z - x))).sqrt();
        prop_assert!(inner <= 1e-9 * scale.max(1.0), "⟨y − x, z − x⟩ = {inner}");
        Ok(())
    }

    proptest! {
        #![proptest_config(cotransport_model::strategies::cases(2000))]

        #[test]
        fn bounds_project_in_the_lyapunov_metric(
            gamma in metric(),
            y in param_vector(),
            z in param_vector(),
            m in 0.0..=2.0f64,
        ) {
            let bounds = bounds(2.0);
            let mut z = z;
            z[0] = m;
            check_projection(&gamma, &y, &z, |y| bounds.project_mass(&gamma, y))?;
        }
    }

    /// A positive definite 3×3 metric `A Aᵀ + 0.01 I`: anisotropic, where a radial clip is
    /// wrong.
    fn metric3() -> impl Strategy<Value = Matrix3<f64>> {
        proptest::collection::vec(-2.0..=2.0f64, 9).prop_map(|v| {
            let a = Matrix3::from_column_slice(&v);
            a * a.transpose() + Matrix3::identity() * 0.01
        })
    }

    /// The same inequality for the point estimate and the ball.
    fn check_point_projection(
        gamma: &Matrix3<f64>,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
        project: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Result<(), TestCaseError> {
        let b = bounds(2.0);
        let x = project(y);
        let r = (x - b.grasp_centre).norm();
        prop_assert!(r <= b.grasp_radius * (1.0 + 1e-12), "|x − c| = {r}");
        let inv = gamma.cholesky().expect("positive definite").inverse();
        let inner = (y - x).dot(&(inv * (z - x)));
        let scale = (y - x).dot(&(inv * (y - x))).sqrt() * (z - x).dot(&(inv * (z - x))).sqrt();
        prop_assert!(
            inner <= 1e-7 * scale.max(1e-9),
            "⟨y − x, z − x⟩ = {inner} of {scale}"
        );
        Ok(())
    }

    proptest! {
        #![proptest_config(cotransport_model::strategies::cases(2000))]

        #[test]
        fn the_point_projects_onto_its_ball_in_the_lyapunov_metric(
            gamma in metric3(),
            y in vector3(4.0),
            u in unit_vector(),
            t in 0.0..=1.0f64,
        ) {
            let b = bounds(2.0);
            let z = b.grasp_centre + u.into_inner() * (t * b.grasp_radius);
            check_point_projection(&gamma, &y, &z, |y| b.project_point(&gamma, y))?;
        }
    }

    /// The point check catches a radial clip under an anisotropic `Γ_d`, and passes it when
    /// `Γ_d ∝ I`, where radial is the projection.
    #[test]
    fn a_radial_clip_fails_the_point_check_unless_the_metric_is_isotropic() {
        let b = bounds(2.0);
        let radial = |y: &Vector3<f64>| {
            let r = y - b.grasp_centre;
            b.grasp_centre + r * (b.grasp_radius / r.norm()).min(1.0)
        };
        let gamma = Matrix3::from_diagonal(&Vector3::new(1.0, 0.01, 1.0));
        let y = b.grasp_centre + Vector3::new(2.0, 2.0, 0.0);
        let z = b.grasp_centre + Vector3::new(0.0, 1.0, 0.0);
        assert!(check_point_projection(&gamma, &y, &z, radial).is_err());
        check_point_projection(&gamma, &y, &z, |y| b.project_point(&gamma, y)).unwrap();
        let iso = Matrix3::identity() * 0.3;
        let x = b.project_point(&iso, &y);
        assert!((x - radial(&y)).norm() < 1e-12, "{x} vs {}", radial(&y));
    }

    /// The check catches a projection in the wrong metric: clipping the mass entry alone.
    #[test]
    fn an_entrywise_clip_fails_the_projection_check() {
        let mut gamma = Matrix10::identity();
        gamma[(0, 1)] = 0.9;
        gamma[(1, 0)] = 0.9;
        let mut y = ParamVector::zeros();
        y[0] = 3.0;
        let mut z = ParamVector::zeros();
        z[0] = 2.0;
        z[1] = -1.0;
        let clip = |y: &ParamVector| {
            let mut x = *y;
            x[0] = x[0].clamp(0.0, 2.0);
            x
        };
        assert!(check_projection(&gamma, &y, &z, clip).is_err());
        let bounds = bounds(2.0);
        check_projection(&gamma, &y, &z, |y| bounds.project_mass(&gamma, y)).unwrap();
    }

    #[test]
    fn bad_options_are_refused() {
        let initial = Estimates {
            a: ParamVector::zeros(),
            d: Vector3::zeros(),
        };
        let opts = AgentOptions {
            deadband: -1.0,
            bounds: None,
            ..AgentOptions::default()
        };
        let e = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap_err();
        assert!(e.to_string().contains("options.deadband"), "{e}");
        for (noise, field) in [
            (
                MeasurementNoise {
                    velocity: -1e-3,
                    ..MeasurementNoise::default()
                },
                "options.noise.velocity",
            ),
            (
                MeasurementNoise {
                    angular_velocity: f64::NAN,
                    ..MeasurementNoise::default()
                },
                "options.noise.angular_velocity",
            ),
        ] {
            let opts = AgentOptions {
                noise,
                ..AgentOptions::default()
            };
            let e = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap_err();
            assert!(e.to_string().contains(field), "{e}");
        }
        for mass_max in [0.0, -1.0, f64::NAN] {
            let opts = AgentOptions {
                deadband: 0.0,
                bounds: Some(bounds(mass_max)),
                ..AgentOptions::default()
            };
            let e = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap_err();
            assert!(e.to_string().contains("options.bounds.mass_max"), "{e}");
            let opts = AgentOptions {
                deadband: 0.0,
                bounds: Some(EstimateBounds {
                    grasp_radius: mass_max,
                    ..bounds(1.0)
                }),
                ..AgentOptions::default()
            };
            let e = Agent::new(Gains::default(), Gravity::EARTH, initial, opts).unwrap_err();
            assert!(e.to_string().contains("options.bounds.grasp_radius"), "{e}");
        }
        let bad = Estimates {
            a: ParamVector::repeat(f64::INFINITY),
            d: Vector3::zeros(),
        };
        let e = Agent::new(
            Gains::default(),
            Gravity::EARTH,
            bad,
            AgentOptions::default(),
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("estimates.a is not finite"),
            "{e}"
        );
    }
}
