//! Gains from the team: the rule that derives `β`, `K`, `Γ_a` (`Γ_θ`), `Γ_d` and the first
//! estimate `θ(0)` from the vehicles' authority, the team size, a payload mass bound, the
//! reference and the loop's delays (docs/tuning.md), and the bounds the estimates are
//! projected onto ([`mass_max`], [`grasp_error_max`]). A scenario whose `[controller]` omits
//! any of [`crate::scenario::DERIVED_KEYS`] flies on these.
//!
//! The rule, step by step (SI units throughout; `n` agents):
//!
//! 1. **Loop rate** `a` (1/s): the team's damping rate `n K_f / M_d` at the design mass. The
//!    loop's delay is `τ_d = 1.5 T + τ_s` (zero-order hold plus one period of computation,
//!    control period `T`; `τ_s` the sensor's latency and mean hold `(T_s − T) / 2`) and its
//!    actuators lag `τ_l` (first order); `a` is the rate at which they cost
//!    [`PHASE_BUDGET`] of phase, `atan(a τ_l) + a τ_d = φ`, capped at [`RATE_CAP`] and at the
//!    rate whose correction of an [`ERROR_SCALE`] error, `a β e ≈ a² e / 8`, fits in the team's
//!    spare acceleration at the design mass, `F / M_d − (Y − MARGIN_ACCELERATION)`, and at the
//!    rate whose response to measurement noise fits: the damping `K_f = a_f m_v`,
//!    `K_τ = a_τ J_v` (`J_v + m_v ℓ²` under the paper's `−K s` about `P_s`) turns the noise of
//!    `s` (`σ_v + β σ_p + ℓ (σ_ω + β σ_R)` at a grasp, `β` at [`BETA_CAP`]) into the force
//!    `a_f m_v σ` per agent and `σ_ω + β σ_R` into the local torque `a_τ J_v σ`; their
//!    [`NOISE_SIGMAS`] spread stays within half the spare acceleration and half the torque
//!    authority at the noise rates `a_f`, `a_τ` (`a` is at most the lesser); and at most the
//!    sampled loop's rate ([`sampled_rate`]): the team's damping at step 2's `K` makes at
//!    most [`SAMPLED_GAIN`] of `T λ_max(M_min⁻¹ D)` per tick on the vehicles alone, so on
//!    every payload. Under each agent's filter the phase left must also hold the filter's
//!    rate lag at `a M_d / M_min` ([`rate_lag`]; the loop's rate on the vehicles alone, the
//!    fastest on any payload), its bandwidth the slowest that fits (at most
//!    [`BANDWIDTH_CAP`]` / T_s`) unless `controller.estimator_bandwidth` fixes it, and the
//!    noise rates take the noise the filter leaves ([`noise_deviations`]) with the force block
//!    at `a` uncapped: `a` is the fastest rate at which loop and filter fit together
//!    (bisection), and the derived bandwidth is written back. Where noise caps the force
//!    block (no filter), steps 3–6 take the rate the damping gives, `n K_f / M_d`.
//! 2. **Damping** per agent, for the design composite: `n K_f = a M_d`, the loop rate at the
//!    design mass, with the composite modelled as the team's vehicles scaled by
//!    `M_d / M_min` (`M_min = n m_v`, the composite without payload): `K_f = a m_v M_d / M_min`
//!    (N s/m, `m_v` the team's mean vehicle mass) and `K_τ = a J_v M_d / M_min` (N m s/rad,
//!    `J_v` the mean largest principal inertia of a vehicle) under own-point and margin-aware
//!    feedback, whose force damping already covers each vehicle's `m_v r²` through its lever
//!    arm, or `K_τ = a (J_v + m_v ℓ²) M_d / M_min` under the paper's `−K s` about `P_s` (`ℓ`
//!    the mean grasp distance from `P_s`); each block at most its noise rate's, `a_f m_v` and
//!    `a_τ J_v`. Lighter composites are damped faster than `a`, heavier ones slower.
//! 3. **`β`** (1/s) = `a / 8`, at most [`BETA_CAP`]: the error `e` converges an order slower
//!    than `s` is damped, so the two loops stay apart.
//! 4. **Mass adaptation**: the mass estimate and `s` form a second-order mode
//!    `λ² + (n K_f / M) λ + n Γ_m Y² / M = 0` at composite mass `M`,
//!    `Y = √(g² + a_r²) + MARGIN_ACCELERATION` the regressor's scale (gravity, the reference's
//!    peak acceleration `a_r` and a margin for corrections).
//!    `Γ_m = a² M_d / (4 ζ² n Y²)` (kg²/J) with `n K_f = a M_d` gives it the damping ratio
//!    `ζ` = [`MASS_DAMPING_RATIO`] (`1/√2`) and the natural frequency `a / (2 ζ)` at the design
//!    mass `M_d = √(M_min M_max)`, the geometric mean of the composite without payload and with
//!    the heaviest one the bound allows; at `M`, natural frequency `(a / 2ζ) √(M_d / M)` and
//!    damping ratio `ζ √(M_d / M)`, when noise does not cap `K_f`. The mass shares are how a
//!    team moves a lost agent's share to the survivors (differential thrust); critically damped
//!    at `M_d` (`ζ = 1`, `Γ_m` half this) the random missions held 85.8 % against 89.1 %, and
//!    were feasible in 61.5 % against 57.5 % (docs/tuning.md). On that critically damped mode,
//!    damping sized for the lightest composite instead (`n K_f = a M_min`, damping ratio
//!    `M_min / M_d` at the design mass) held 80.4 % against 85.8 %; without the noise cap on
//!    `K` 86.2 %, but only 42.5 % of the runs free of saturation against 61.5 %.
//! 5. **Moments and grasp points** are learned through torque, which each agent makes locally
//!    only up to its torque authority `τ_a` (the least roll / pitch / yaw authority at its share
//!    of the design thrust); `ℓ_τ = τ_a / F_a` (m, `F_a` the force authority along the hover
//!    direction, or the weakest force axis in zero gravity) is the lever that turns force
//!    authority into local torque. First moments `Γ_h = Γ_m ℓ_τ²` (kg²m²/J), inertia diagonal
//!    `Γ_J = Γ_h ℓ²` (kg²m⁴/J, products a quarter of it).
//! 6. **Grasp points**: a grasp error `d̃` costs the torque `f_i × d̃`, `f_i = m_a Y` the agent's
//!    share of the design force (`m_a = M_d / n`), on the team's rotational inertia `M_d ℓ²`:
//!    the mode `n Γ_d f_i² / (M_d ℓ²) = (c a)²` with `c` = [`GRASP_RATE`], five times slower
//!    than the loop (faster grasp learning piles the torque a loss leaves onto the most loaded
//!    agent: the estimate's torque grows as `|f̂_i|²`), so `Γ_d = (c a ℓ)² M_d / (n f_i²)`
//!    (m²/J).
//! 7. **First estimate**: each agent knows its own vehicle and nothing of the payload: `θ(0)` is
//!    its own vehicle about its first grasp estimate (own-point and centralized sharing), or the
//!    team's vehicles about `P_s` shared equally (equal sharing); mean over the team when the
//!    vehicles differ (the scenario has one `initial_a`).
//!
//! The payload mass bound is `controller.payload_mass_bound` (kg), or else the team's
//! [`capacity`]: the heaviest payload the team's force authority can push at `Y`.

use cotransport_alloc::analysis::{Zonotope, torque_authority};
use cotransport_control::Feedback;
use cotransport_control::Gains;
use cotransport_control::Sharing;
use cotransport_control::estimator::{ProcessNoise, SensorNoise, noise_deviations, rate_lag};
use cotransport_control::law::damping_matrix;
use cotransport_model::inertia::shift_point;
use cotransport_model::{InertialParams, ParamVector, RigidBody};
use nalgebra::{Matrix6, Rotation3, Vector3, Vector6};
use serde::Serialize;

use crate::error::SimError;
use crate::scenario::{EstimatorKind, Scenario};

/// Phase the loop's delay and lag may cost at the loop rate, rad.
pub const PHASE_BUDGET: f64 = 0.5;
/// Highest loop rate the rule gives, 1/s (beyond it measurement noise, not delay, limits).
pub const RATE_CAP: f64 = 30.0;
/// Highest `β` the rule gives, 1/s.
pub const BETA_CAP: f64 = 2.0;
/// Acceleration the team keeps in hand beyond gravity and the reference's peak, m/s²: what
/// correcting errors takes, and in zero gravity the least acceleration a payload is designed for.
pub const MARGIN_ACCELERATION: f64 = 0.1;
/// The error the loop should correct without running out of spare authority, m.
pub const ERROR_SCALE: f64 = 0.1;
/// Standard deviations of the measurement noise the loop's response to it must fit in.
pub const NOISE_SIGMAS: f64 = 3.0;
/// The grasp estimates' mode, as a fraction of the loop rate `a` (dimensionless).
pub const GRASP_RATE: f64 = 0.2;
/// Damping ratio of the mass mode at the design mass (dimensionless): `1/√2`, the second-order
/// mode's fastest settling without a marked overshoot (4 %). The mass shares are the channel
/// by which a team moves a lost agent's share to the survivors as differential thrust.
pub const MASS_DAMPING_RATIO: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Samples of the reference over the mission when finding its peak acceleration.
const REFERENCE_SAMPLES: usize = 2000;

/// The gains the rule gives, with every intermediate figure it used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derivation {
    /// Agents.
    pub agents: usize,
    /// Loop delay `τ_d = 1.5 T + τ_s`, s.
    pub delay: f64,
    /// The sensor's part of the delay `τ_s`: its latency and mean hold `(T_s − T) / 2`, s.
    pub sensor_delay: f64,
    /// Each agent's filter, under `controller.estimator = "kalman"`.
    pub filter: Option<FilterFigures>,
    /// Actuator lag `τ_l`, s.
    pub lag: f64,
    /// Loop rate `a`, 1/s.
    pub rate: f64,
    /// The highest loop rate the sampled loop allows ([`sampled_rate`]), 1/s: `a` is at most
    /// this.
    pub sampled_rate: f64,
    /// Mean vehicle mass `m_v`, kg.
    pub vehicle_mass: f64,
    /// Mean largest principal inertia of a vehicle `J_v`, kg m².
    pub vehicle_inertia: f64,
    /// Mean grasp distance from `P_s`, `ℓ`, m.
    pub radius: f64,
    /// The reference's peak acceleration `a_r`, m/s².
    pub reference_acceleration: f64,
    /// Design acceleration (regressor scale) `Y = √(g² + a_r²) + MARGIN_ACCELERATION`, m/s².
    pub excitation: f64,
    /// The payload mass bound, kg.
    pub payload_mass_bound: f64,
    /// Whether the bound is the team's capacity (none given).
    pub bound_is_capacity: bool,
    /// Design mass `M_d = √(M_min M_max)`, kg.
    pub design_mass: f64,
    /// Mean force authority per agent `F_a`, N.
    pub force_authority: f64,
    /// Mean torque authority per agent `τ_a`, N m.
    pub torque_authority: f64,
    /// `ℓ_τ = τ_a / F_a`, m.
    pub torque_lever: f64,
    /// Whether measurement noise caps `K`'s force block and torque block below
    /// [`Derivation::damping_scale`] times the vehicles' damping.
    pub damping_noise_capped: [bool; 2],
    /// `β`, 1/s.
    pub beta: f64,
    /// Diagonal of `K`, N s/m and N m s/rad.
    pub k: [f64; 6],
    /// Diagonal of `Γ_a` (`Γ_θ`), kg²/J, kg²m²/J, kg²m⁴/J.
    pub gamma_a: [f64; 10],
    /// Diagonal of `Γ_d`, m²/J.
    pub gamma_d: [f64; 3],
    /// `θ(0)` (`â(0)` under equal sharing): kg, kg m, kg m².
    pub initial_a: [f64; 10],
}

/// What the team's vehicles can do, per agent.
struct Authority {
    /// Force authority along the hover direction (the weakest force axis in zero gravity), N.
    force: Vec<f64>,
    /// Vehicle masses, kg.
    mass: Vec<f64>,
}

fn hover_direction(scenario: &Scenario) -> Result<Vector3<f64>, SimError> {
    let attitude = scenario.trajectory()?.reference(0.0).rotation;
    Ok(attitude.inverse() * Vector3::z())
}

fn authority(scenario: &Scenario) -> Result<Authority, SimError> {
    let up = hover_direction(scenario)?;
    let mut force = Vec::new();
    let mut mass = Vec::new();
    for (i, (vehicle, mount)) in scenario.team()?.iter().enumerate() {
        let e = vehicle
            .effectiveness()
            .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?;
        let z = Zonotope::wrench_set(&e);
        let along = |d: Vector3<f64>| {
            let d = mount.rotation.inverse() * d;
            z.support(Vector6::new(d.x, d.y, d.z, 0.0, 0.0, 0.0).as_slice())
        };
        let f = if scenario.gravity.0 > 0.0 {
            along(up)
        } else {
            [Vector3::x(), Vector3::y(), Vector3::z()]
                .iter()
                .flat_map(|a| [along(*a), along(-*a)])
                .fold(f64::INFINITY, f64::min)
        };
        force.push(f.max(0.0));
        mass.push(vehicle.body.mass());
    }
    Ok(Authority { force, mass })
}

/// The reference's peak linear acceleration over the mission, m/s² (sampled).
fn reference_acceleration(scenario: &Scenario) -> Result<f64, SimError> {
    let trajectory = scenario.trajectory()?;
    Ok((0..=REFERENCE_SAMPLES)
        .map(|k| {
            let t = scenario.duration * k as f64 / REFERENCE_SAMPLES as f64;
            trajectory.reference(t).acceleration.norm()
        })
        .fold(0.0, f64::max))
}

/// The design acceleration `Y = √(g² + a_r²) + MARGIN_ACCELERATION`, m/s².
fn excitation(g: f64, a_r: f64) -> f64 {
    (g * g + a_r * a_r).sqrt() + MARGIN_ACCELERATION
}

/// The team's capacity, kg: the heaviest payload whose composite the team's summed force
/// authority (along the hover direction, or each one's weakest force axis in zero gravity) can
/// push at `Y = √(g² + a_r²) + MARGIN_ACCELERATION`, less the vehicles' own mass; 0 if the team
/// cannot lift itself. Torque is not in it: whether a given payload's centre of mass can be held is
/// the team oracle's hover test ([`crate::oracle::hover`]), and whether it can follow the
/// reference its reference test ([`crate::oracle::along_reference`]).
pub fn capacity(scenario: &Scenario) -> Result<f64, SimError> {
    let a = authority(scenario)?;
    let y = excitation(scenario.gravity.0, reference_acceleration(scenario)?);
    let force: f64 = a.force.iter().sum();
    let own: f64 = a.mass.iter().sum();
    Ok((force / y - own).max(0.0))
}

/// Standard deviation of the noise of `s` per axis (β at [`BETA_CAP`]) that noise of the
/// deviations `n` in the state the law reads makes: `force`, m/s, at a grasp `ℓ` from `P_s`
/// (`σ_v + β σ_p + ℓ (σ_ω + β σ_R)`), and `torque`, rad/s (`σ_ω + β σ_R`). Infinite rates
/// follow from zero noise.
struct SNoise {
    force: f64,
    torque: f64,
}

fn noise_of_s(n: &SensorNoise, radius: f64) -> SNoise {
    let torque = n.angular_velocity + BETA_CAP * n.attitude;
    SNoise {
        force: n.velocity + BETA_CAP * n.position + radius * torque,
        torque,
    }
}

/// The largest mass share an agent's estimate is projected to, kg
/// ([`crate::scenario::ControllerSpec::mass_max`]): the team's vehicles plus the payload mass
/// bound (`controller.payload_mass_bound`, or else the team's [`capacity`]), so one agent may
/// carry the whole composite and the proof's condition holds after any loss.
pub fn mass_max(scenario: &Scenario) -> Result<f64, SimError> {
    let own: f64 = authority(scenario)?.mass.iter().sum();
    let bound = match scenario.controller.payload_mass_bound {
        Some(b) => b,
        None => capacity(scenario)?,
    };
    Ok(round(own + bound))
}

/// How far an agent's point may lie from its first estimate, m
/// ([`crate::scenario::ControllerSpec::grasp_error_max`]): the team's mean grasp distance from
/// `P_s`, the size of its footprint.
pub fn grasp_error_max(scenario: &Scenario) -> f64 {
    round(grasp_radius(scenario))
}

/// The team's mean grasp distance from `P_s`, `ℓ`, m (0 for no agent).
fn grasp_radius(scenario: &Scenario) -> f64 {
    let n = scenario.agents.len().max(1) as f64;
    scenario
        .agents
        .iter()
        .map(|a| Vector3::from(a.grasp).norm())
        .sum::<f64>()
        / n
}

/// The rate `a` at which `atan(a τ_l) + a τ_d = φ`, capped at [`RATE_CAP`], 1/s.
pub fn loop_rate(delay: f64, lag: f64) -> f64 {
    let phase = |a: f64| (a * lag).atan() + a * delay;
    if phase(RATE_CAP) <= PHASE_BUDGET {
        return RATE_CAP;
    }
    let (mut lo, mut hi) = (0.0, RATE_CAP);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if phase(mid) > PHASE_BUDGET {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

/// The largest per-tick correction the derived damping may make of the fastest mode of the
/// lightest composite, `T λ_max(M_min⁻¹ D)` (dimensionless). A control tick holds the wrench
/// `−D s_k` over the period `T`, so the sampled loop steps `s_{k+1} ≈ (I − T M⁻¹ D) s_k`: it
/// oscillates from tick to tick beyond 1 and diverges beyond 2, where actuator limits turn the
/// divergence into a limit cycle. 1 keeps every mode monotone, with a gain margin of 2.
pub const SAMPLED_GAIN: f64 = 1.0;

/// The highest loop rate `a` the sampled loop allows, 1/s: the rate at which the team's damping
/// `D = Σ_i D_i` (`D_i = K` under the paper's `−K s`, `G(r_i) K G(r_i)ᵀ` at the vehicle's centre
/// of mass `r_i` otherwise; every damping in the scenario's `feedback`), with `K` the rule's
/// damping at that rate before any noise cap (`diag(per_rate) · a · scale`), makes
/// `T λ_max(M_min⁻¹ D)` = [`SAMPLED_GAIN`]. `M_min` is the mass matrix about `P_s` of the
/// composite without payload, the team's vehicles alone: a payload adds a positive
/// semi-definite mass matrix, which only lowers `λ_max`, so the bound holds for every payload
/// the team may carry. `D` is linear in `a`, so the rate is a closed form; the force and torque
/// blocks of `K` are isotropic, so `λ_max` does not depend on the attitude.
pub fn sampled_rate(
    scenario: &Scenario,
    team: &[(cotransport_alloc::Vehicle, crate::Mount)],
    scale: f64,
    per_rate: [f64; 6],
) -> Result<f64, SimError> {
    let mut vehicles = ParamVector::zeros();
    // The law's own damping forms (κ = 1: the full torque block), at the rule's K.
    let gains = Gains {
        k: Matrix6::from_diagonal(&Vector6::from_column_slice(&per_rate)) * scale,
        feedback: scenario.controller.feedback,
        ..Gains::default()
    };
    let mut damping = Matrix6::zeros();
    for (i, (vehicle, mount)) in team.iter().enumerate() {
        vehicles += cotransport_model::Placement {
            position: mount.centre,
            rotation: mount.rotation,
        }
        .express(&vehicle.body)
        .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?
        .to_vector();
        damping += damping_matrix(&gains, &Rotation3::identity(), &mount.centre, 1.0);
    }
    let body = InertialParams::from_vector(&vehicles)
        .map_err(|e| SimError::invalid("agents", format!("the vehicles together: {e}")))?;
    let mass = RigidBody::new(&body, scenario.gravity).mass_matrix(&Rotation3::identity());
    // λ_max(M⁻¹ D) = λ_max(L⁻¹ D L⁻ᵀ) with M = L Lᵀ: a symmetric eigenproblem.
    let l = mass
        .cholesky()
        .ok_or_else(|| SimError::invalid("agents", "the vehicles' mass matrix is singular"))?
        .l();
    let l_inv = l
        .solve_lower_triangular(&Matrix6::identity())
        .ok_or_else(|| SimError::invalid("agents", "the vehicles' mass matrix is singular"))?;
    let fastest = (l_inv * damping * l_inv.transpose())
        .symmetric_eigenvalues()
        .max();
    Ok(SAMPLED_GAIN / (scenario.control_period * fastest))
}

/// Derives the gains and first estimate for `scenario`'s team (its own gains are not read).
pub fn derive(scenario: &Scenario) -> Result<Derivation, SimError> {
    let team = scenario.team()?;
    let n = team.len();
    let nf = n as f64;
    let g = scenario.gravity.0;
    let auth = authority(scenario)?;
    let a_r = reference_acceleration(scenario)?;
    let y = excitation(g, a_r);
    let m_v = auth.mass.iter().sum::<f64>() / nf;
    let j_v = team
        .iter()
        .map(|(v, _)| v.body.principal_moments()[2])
        .sum::<f64>()
        / nf;
    let radius = grasp_radius(scenario);
    let own: f64 = auth.mass.iter().sum();
    let force_team: f64 = auth.force.iter().sum();
    let (bound, bound_is_capacity) = match scenario.controller.payload_mass_bound {
        Some(b) => (b, false),
        None => ((force_team / y - own).max(0.0), true),
    };
    let design_mass = (own * (own + bound)).sqrt();
    // The sensor's latency and mean hold delay the state the law reads (the filter's
    // prediction advances the pose through them, not the rate).
    let sample_period = scenario.sample_period();
    let sensor_delay = scenario.sensor_delay();
    let delay = 1.5 * scenario.control_period + sensor_delay;
    let lag = scenario.actuators.lag;
    // Torque authority at each agent's share of the design thrust, about its own axes.
    let thrust = design_mass * g / nf;
    let mut torque = 0.0;
    for (i, (vehicle, _)) in team.iter().enumerate() {
        let e = vehicle
            .effectiveness()
            .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?;
        let mut least = f64::INFINITY;
        for k in 0..3 {
            for sign in [1.0, -1.0] {
                let t = torque_authority(&e, thrust, &Vector3::ith(k, sign))
                    .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?
                    .unwrap_or(0.0);
                least = least.min(t);
            }
        }
        torque += least.max(0.0) / nf;
    }
    // Spare acceleration at the design mass; the loop's correction of an ERROR_SCALE error,
    // about `a β e = a² e / 8`, stays within it.
    let spare = (force_team / design_mass - y + MARGIN_ACCELERATION).max(0.0);
    let authority_rate = (8.0 * spare / ERROR_SCALE).sqrt();
    // Measurement noise: the damping `K_f = a_f m_v`, `K_τ = a_τ J` turns the noise of `s`
    // into force and torque; their NOISE_SIGMAS spread stays within half the spare
    // acceleration at the design mass and half the torque authority at the rates
    // `a_f`, `a_τ` below.
    let inertia = match scenario.controller.feedback {
        Feedback::MeasurementPoint => j_v + m_v * radius * radius,
        Feedback::OwnPoint | Feedback::MarginAware => j_v,
    };
    let noise_rates = |n: &SensorNoise| {
        let noise = noise_of_s(n, radius);
        (
            spare * design_mass / (2.0 * NOISE_SIGMAS * noise.force * own),
            torque / (2.0 * NOISE_SIGMAS * noise.torque * inertia),
        )
    };
    let sampled_rate = sampled_rate(
        scenario,
        &team,
        design_mass / own,
        [m_v, m_v, m_v, inertia, inertia, inertia],
    )?;
    let sensor = scenario.noise.sensor_noise();
    let (rate, (noise_force_rate, noise_torque_rate), filter) = match scenario.estimator() {
        EstimatorKind::None => {
            let (force_rate, torque_rate) = noise_rates(&sensor);
            let rate = loop_rate(delay, lag)
                .min(authority_rate)
                .min(force_rate.min(torque_rate))
                .min(sampled_rate);
            (rate, (force_rate, torque_rate), None)
        }
        EstimatorKind::Kalman => {
            let design = FilterDesign {
                sensor,
                measures: scenario.noise.measures,
                sample_period,
                sensor_delay,
                delay,
                lag,
                bandwidth: scenario.controller.estimator_bandwidth,
                scale: design_mass / own,
            };
            let cap = RATE_CAP.min(authority_rate).min(sampled_rate);
            match design.fastest(cap, &noise_rates) {
                Some((rate, filter)) => (rate, filter.noise_rates, Some(filter)),
                None => {
                    return Err(SimError::invalid(
                        "controller",
                        format!(
                            "no gains can be derived: no loop rate leaves each agent's filter \
                             the phase it needs at a bandwidth whose noise the loop can take \
                             (loop delay {delay:.4} s with the sensor's {sensor_delay:.4} s, \
                             actuator lag {lag:.4} s)"
                        ),
                    ));
                }
            }
        }
    };
    if rate.is_nan() || rate <= 0.0 {
        return Err(SimError::invalid(
            "controller",
            format!(
                "no gains can be derived: the team has no spare force authority at its design \
                 mass {design_mass:.3} kg (force authority {force_team:.3} N)"
            ),
        ));
    }

    let force = force_team / nf;
    let lever_floor = 1e-3 * radius.max(0.1);
    let torque_lever = if force > 0.0 {
        (torque / force).clamp(lever_floor, radius.max(lever_floor))
    } else {
        lever_floor
    };

    // The damping is sized for the design composite (the vehicles scaled by M_d / M_min), each
    // block at most what its response to noise allows.
    let scale = design_mass / own;
    let noise_capped = [
        noise_force_rate < rate * scale,
        noise_torque_rate < rate * scale,
    ];
    let k_f = (rate * scale).min(noise_force_rate) * m_v;
    let k_tau = (rate * scale).min(noise_torque_rate) * inertia;
    // The loop rate the damping gives at the design mass, `n K_f / M_d`: `a` unless noise caps
    // the force block. The loops sized from it (the error's, the estimates') keep their ratios
    // to the damping, so a capped block does not leave the mass mode underdamped.
    let rate = rate.min(noise_force_rate / scale);
    let beta = (rate / 8.0).min(BETA_CAP);
    let zeta = MASS_DAMPING_RATIO;
    let gamma_m = rate * rate * design_mass / (4.0 * zeta * zeta * nf * y * y);
    let gamma_h = gamma_m * torque_lever * torque_lever;
    let gamma_j = gamma_h * radius * radius;
    // The grasp mode n Γ_d f_i² / (M_d ℓ²) = (c a)², f_i = M_d Y / n.
    let share = design_mass / nf;
    let gamma_d = (GRASP_RATE * rate * radius).powi(2) * design_mass / (nf * (share * y).powi(2));

    let initial = first_estimate(scenario, &team)?;
    let beta = round(beta);
    let gamma_jo = round(gamma_j / 4.0);
    let (k_f, k_tau, gamma_m, gamma_h, gamma_j, gamma_d) = (
        round(k_f),
        round(k_tau),
        round(gamma_m),
        round(gamma_h),
        round(gamma_j),
        round(gamma_d),
    );
    Ok(Derivation {
        agents: n,
        delay,
        lag,
        rate,
        sampled_rate,
        sensor_delay,
        filter: filter.map(|f| FilterFigures {
            bandwidth: round(f.bandwidth),
            rate_lag: f.rate_lag,
        }),
        vehicle_mass: m_v,
        vehicle_inertia: j_v,
        radius,
        reference_acceleration: a_r,
        excitation: y,
        payload_mass_bound: bound,
        bound_is_capacity,
        design_mass,
        force_authority: force,
        torque_authority: torque,
        torque_lever,
        damping_noise_capped: noise_capped,
        beta,
        k: [k_f, k_f, k_f, k_tau, k_tau, k_tau],
        gamma_a: [
            gamma_m, gamma_h, gamma_h, gamma_h, gamma_j, gamma_jo, gamma_jo, gamma_j, gamma_jo,
            gamma_j,
        ],
        gamma_d: [gamma_d; 3],
        initial_a: initial,
    })
}

/// Each agent's filter as the rule designs it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FilterFigures {
    /// Its natural frequency `ω_f`, rad/s (`controller.estimator_bandwidth`, given or derived).
    pub bandwidth: f64,
    /// Its rates' phase lag at the vehicles' own damping rate `a M_d / M_min`, the fastest the
    /// loop runs on any payload the bound allows, rad ([`rate_lag`]).
    pub rate_lag: f64,
}

/// Highest filter bandwidth the rule gives, times the sample rate (`ω_f T_s`, dimensionless):
/// beyond it the filter passes its samples almost as they are.
pub const BANDWIDTH_CAP: f64 = 1.0;

/// The sensor and loop a filter is designed for (step 1 of the rule).
struct FilterDesign {
    sensor: SensorNoise,
    measures: cotransport_control::Measures,
    sample_period: f64,
    sensor_delay: f64,
    delay: f64,
    lag: f64,
    /// A bandwidth the scenario fixes, rad/s; else the rule's.
    bandwidth: Option<f64>,
    /// `M_d / M_min`, the factor the force block's damping rate `K_f / m_v` is of `a`.
    scale: f64,
}

/// A filter that fits a loop rate: its bandwidth and lag, and the noise rates it leaves.
struct Filter {
    bandwidth: f64,
    rate_lag: f64,
    noise_rates: (f64, f64),
}

impl FilterDesign {
    /// The filter at loop rate `a` (1/s), if one fits: the phase the loop's delay and lag
    /// leave, `φ − atan(a τ_l) − a τ_d`, holds the filter's rate lag at `a M_d / M_min` (the
    /// rate the damping gives the vehicles alone, the fastest the loop runs on any payload
    /// down to none: a filter's lag grows with frequency faster than a delay's), and the noise it
    /// passes into `s` allows the damping `a` asks for (`noise_rates`: the force and torque
    /// blocks' highest rates for the noise in the state the law reads; the force block's
    /// `K_f / m_v = a M_d / M_min` at most its rate, so the loop runs at `a` and the filter is
    /// designed for the loop it serves, and `a` at most the torque block's). The bandwidth is the scenario's, or else the lowest
    /// (the least noise) whose lag fits, at most [`BANDWIDTH_CAP`]` / T_s`, found by bisection
    /// (the lag falls as the bandwidth rises).
    fn at(&self, a: f64, noise_rates: &dyn Fn(&SensorNoise) -> (f64, f64)) -> Option<Filter> {
        let left = PHASE_BUDGET - (a * self.lag).atan() - a * self.delay;
        if !(left > 0.0 && a > 0.0) {
            return None;
        }
        let ts = self.sample_period;
        let process = |w: f64| ProcessNoise::for_bandwidth(w, &self.sensor, ts);
        let lag_at = |w: f64| rate_lag(self.sensor, process(w), self.measures, ts, a * self.scale);
        let bandwidth = match self.bandwidth {
            Some(w) => w,
            None => {
                let mut hi = BANDWIDTH_CAP / ts;
                if lag_at(hi) > left {
                    return None;
                }
                let mut lo = 0.01 * a;
                for _ in 0..FILTER_BISECTIONS {
                    let mid = (lo * hi).sqrt();
                    if lag_at(mid) > left {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                hi
            }
        };
        let rate_lag = lag_at(bandwidth);
        if rate_lag > left {
            return None;
        }
        let read = noise_deviations(
            self.sensor,
            process(bandwidth),
            self.measures,
            ts,
            self.sensor_delay,
        );
        let noise_rates = noise_rates(&read);
        (a * self.scale <= noise_rates.0 && a <= noise_rates.1).then_some(Filter {
            bandwidth,
            rate_lag,
            noise_rates,
        })
    }

    /// The fastest loop rate at most `cap` (1/s) a filter fits ([`Self::at`]), by bisection
    /// (a faster loop leaves less phase and takes more bandwidth, so more noise), and its
    /// filter; `None` if none fits.
    fn fastest(
        &self,
        cap: f64,
        noise_rates: &dyn Fn(&SensorNoise) -> (f64, f64),
    ) -> Option<(f64, Filter)> {
        if let Some(f) = self.at(cap, noise_rates) {
            return Some((cap, f));
        }
        let (mut lo, mut hi) = (0.0, cap);
        for _ in 0..RATE_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if self.at(mid, noise_rates).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        self.at(lo, noise_rates).map(|f| (lo, f))
    }
}

/// Bisections of the loop rate and of the filter's bandwidth when a filter is designed.
const RATE_BISECTIONS: usize = 40;
const FILTER_BISECTIONS: usize = 30;

/// Each agent's own vehicle about its first grasp estimate (own-point, centralized), or the
/// vehicles about `P_s` shared equally (equal sharing); the team's mean.
fn first_estimate(
    scenario: &Scenario,
    team: &[(cotransport_alloc::Vehicle, crate::Mount)],
) -> Result<[f64; 10], SimError> {
    let nf = team.len() as f64;
    let mut sum = ParamVector::zeros();
    for (i, ((vehicle, mount), agent)) in team.iter().zip(&scenario.agents).enumerate() {
        let placed = cotransport_model::Placement {
            position: mount.centre,
            rotation: mount.rotation,
        }
        .express(&vehicle.body)
        .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?;
        let about_ps = placed.to_vector();
        sum += match scenario.controller.sharing {
            Sharing::Equal => about_ps,
            Sharing::OwnPoint | Sharing::Centralized => {
                shift_point(&about_ps, &-Vector3::from(agent.initial_d))
            }
        };
    }
    let mean = sum / nf;
    let scale = mean.amax();
    let mean = mean.map(|x| {
        if x.abs() <= 1e-9 * scale {
            0.0
        } else {
            round(x)
        }
    });
    // The mean of bodies is a body, but rounding (or round-off, for a flat frame on
    // I_z = I_x + I_y) can push it just outside the consistent set: move it back, naming the
    // vehicles it came from if nothing can.
    let mean = match InertialParams::from_vector(&mean) {
        Ok(_) => mean,
        Err(_) => InertialParams::nearest_consistent(&mean)
            .map_err(|e| SimError::invalid("agents[].vehicle.body", e.to_string()))?
            .to_vector(),
    };
    let mut out = [0.0; 10];
    out.copy_from_slice(mean.as_slice());
    Ok(out)
}

/// `x` to four significant figures: the rule's figures are not more precise than that, and the
/// written scenario reads better.
fn round(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = 10f64.powi(3 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}

impl Derivation {
    /// The derivation as TOML comment lines (`# …`), each figure with its unit.
    pub fn comment(&self) -> String {
        let bound = if self.bound_is_capacity {
            "the team's capacity"
        } else {
            "controller.payload_mass_bound"
        };
        let capped = match self.damping_noise_capped {
            [false, false] => "",
            [true, false] => " (force block capped by measurement noise)",
            [false, true] => " (torque block capped by measurement noise)",
            [true, true] => " (both blocks capped by measurement noise)",
        };
        format!(
            "# Gains derived from the team (docs/tuning.md):\n\
             # {} agents; delay 1.5 T{} = {:.4} s, actuator lag {:.4} s -> loop rate a = {:.2} 1/s\n\
             # (the sampled loop allows at most {:.2} 1/s on the vehicles alone){}\n\
             # vehicle mass {:.3} kg, largest inertia {:.3} kg m2, grasp radius {:.3} m\n\
             # payload bound {:.2} kg ({bound}); design mass {:.2} kg; regressor scale {:.3} m/s2\n\
             # force authority {:.1} N, torque authority {:.2} N m per agent -> lever {:.4} m\n\
             # damping for the design composite: the vehicles' x M_d / M_min = {:.3}{capped}\n",
            self.agents,
            if self.sensor_delay > 0.0 {
                " + the sensor's"
            } else {
                ""
            },
            self.delay,
            self.lag,
            self.rate,
            self.sampled_rate,
            self.filter.map_or(String::new(), |f| format!(
                "\n# each agent's filter: bandwidth {:.2} rad/s, its rates' lag {:.3} rad at a M_d / M_min",
                f.bandwidth, f.rate_lag
            )),
            self.vehicle_mass,
            self.vehicle_inertia,
            self.radius,
            self.payload_mass_bound,
            self.design_mass,
            self.excitation,
            self.force_authority,
            self.torque_authority,
            self.torque_lever,
            self.damping_scale(),
        )
    }

    /// `M_d / M_min`: the design composite's mass over the vehicles', the factor the damping
    /// scales the vehicles' by (dimensionless).
    pub fn damping_scale(&self) -> f64 {
        self.design_mass / (self.agents as f64 * self.vehicle_mass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{BUILTIN, DEFAULT, DERIVED_KEYS, builtin_text};
    use cotransport_control::Measures;

    /// The default mission's text with the five gain keys left out.
    fn without_gains(name: &str) -> String {
        builtin_text(name)
            .unwrap()
            .lines()
            .filter(|l| {
                let key = l.split('=').next().unwrap_or("").trim();
                !DERIVED_KEYS.contains(&key)
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn the_loop_rate_spends_the_phase_budget_or_is_capped() {
        for (delay, lag) in [
            (0.0015, 0.0),
            (0.015, 0.0),
            (0.015, 0.02),
            (0.003, 0.05),
            (0.1, 0.1),
        ] {
            let a = loop_rate(delay, lag);
            let phase = (a * lag).atan() + a * delay;
            if a < RATE_CAP {
                assert!(
                    (phase - PHASE_BUDGET).abs() < 1e-9,
                    "{delay} {lag}: {phase}"
                );
            } else {
                assert!(phase <= PHASE_BUDGET, "{delay} {lag}: {phase}");
            }
        }
        // 50 ms of lag at 10 ms control: atan(0.05 a) + 0.015 a = 0.5 near a = 8 1/s.
        let a = loop_rate(0.015, 0.05);
        assert!((7.5..8.5).contains(&a), "{a}");
    }

    /// The figures the rule states are the figures it used: each identity of the module's
    /// documentation, to the four significant figures the gains are rounded to.
    #[test]
    fn the_derivation_meets_its_own_identities() {
        for (name, _) in BUILTIN {
            let s = Scenario::builtin(name).unwrap();
            let d = derive(&s).unwrap();
            let n = d.agents as f64;
            let y2 = d.excitation * d.excitation;
            // The damping: the vehicles' at the loop rate, scaled by M_d / M_min, unless noise
            // caps it (never above).
            let scale = d.design_mass / (n * d.vehicle_mass);
            let k_tau = match s.controller.feedback {
                Feedback::MeasurementPoint => {
                    d.vehicle_inertia + d.vehicle_mass * d.radius * d.radius
                }
                Feedback::OwnPoint | Feedback::MarginAware => d.vehicle_inertia,
            } * d.rate
                * scale;
            let quiet = s.noise.position == 0.0
                && s.noise.attitude == 0.0
                && s.noise.velocity == 0.0
                && s.noise.angular_velocity == 0.0;
            assert!(
                n * d.k[0] <= d.rate * d.design_mass * (1.0 + 1e-3),
                "{name}"
            );
            assert!(d.k[3] <= k_tau * (1.0 + 1e-3), "{name}");
            // The mass mode λ² + (n K_f / M_d) λ + n Γ_m Y² / M_d at the design mass:
            // natural frequency a / (2 ζ); without noise damping ratio ζ = MASS_DAMPING_RATIO.
            let omega2 = n * d.gamma_a[0] * y2 / d.design_mass;
            let zeta0 = MASS_DAMPING_RATIO;
            assert!(
                rel(4.0 * zeta0 * zeta0 * omega2, d.rate * d.rate) < 1e-3,
                "{name}"
            );
            let zeta = n * d.k[0] / d.design_mass / (2.0 * omega2.sqrt());
            // The factor against the composite without payload, from the team's own bodies.
            let m_min: f64 = s.team().unwrap().iter().map(|(v, _)| v.body.mass()).sum();
            assert!(
                rel(d.damping_scale(), d.design_mass / m_min) < 1e-12,
                "{name}"
            );
            if quiet {
                assert_eq!(d.damping_noise_capped, [false, false], "{name}");
                assert!(!d.comment().contains("capped"), "{name}");
                assert!(rel(n * d.k[0], d.rate * d.design_mass) < 1e-3, "{name}");
                assert!(rel(d.k[3], k_tau) < 1e-3, "{name}: {} vs {k_tau}", d.k[3]);
                assert!(rel(zeta, zeta0) < 2e-3, "{name}: ζ = {zeta}");
            }
            // The grasp mode at GRASP_RATE of the loop rate.
            let f = d.design_mass / n * d.excitation;
            let mode = n * d.gamma_d[0] * f * f / (d.design_mass * d.radius * d.radius);
            assert!(
                rel(mode, (GRASP_RATE * d.rate).powi(2)) < 2e-3,
                "{name}: {mode}"
            );
            assert!(rel(d.gamma_a[1], d.gamma_a[0] * d.torque_lever.powi(2)) < 2e-3);
            assert!(d.beta <= BETA_CAP && rel(d.beta, (d.rate / 8.0).min(BETA_CAP)) < 1e-3);
            // Every gain positive, so a scenario can fly on them.
            assert!(
                d.k.iter()
                    .chain(&d.gamma_a)
                    .chain(&d.gamma_d)
                    .all(|g| *g > 0.0)
            );
            s.with_derived_gains().unwrap();
        }
    }

    /// Noise read raw (no estimator) slows the loop until the damping's response to it, at
    /// NOISE_SIGMAS, takes half the spare acceleration or half the torque authority, whichever
    /// binds first.
    #[test]
    fn measurement_noise_slows_the_loop_until_its_response_fits() {
        let mut s = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        let quiet = derive(&s).unwrap();
        s.controller.estimator = Some(EstimatorKind::None);
        // Ten times motion capture's: 1 cm, 5°, 5 cm/s, 5°/s.
        let deg = std::f64::consts::PI / 180.0;
        s.noise.position = 1e-2;
        s.noise.attitude = 5.0 * deg;
        s.noise.velocity = 5e-2;
        s.noise.angular_velocity = 5.0 * deg;
        let d = derive(&s).unwrap();
        assert!(d.rate < 0.5 * quiet.rate, "{} vs {}", d.rate, quiet.rate);
        let n = d.agents as f64;
        let spare = n * d.force_authority / d.design_mass - d.excitation + MARGIN_ACCELERATION;
        let sigma_w = s.noise.angular_velocity + BETA_CAP * s.noise.attitude;
        let sigma_f = s.noise.velocity + BETA_CAP * s.noise.position + d.radius * sigma_w;
        // The damping's response: the team's force noise over the design mass, and one
        // agent's local torque noise.
        let force = NOISE_SIGMAS * n * d.k[0] * sigma_f / d.design_mass;
        let torque = NOISE_SIGMAS * d.k[3] * sigma_w;
        // To the four significant figures the gains are rounded to.
        let (f_cap, t_cap) = (spare / 2.0, d.torque_authority / 2.0);
        assert!(
            force <= f_cap * (1.0 + 1e-3) && torque <= t_cap * (1.0 + 1e-3),
            "{force} of {f_cap} m/s², {torque} of {t_cap} N m"
        );
        assert!(
            rel(force, f_cap) < 1e-3 || rel(torque, t_cap) < 1e-3,
            "neither binds: {force} of {f_cap} m/s², {torque} of {t_cap} N m"
        );
        // The derivation says which block the noise caps, in the written scenario too.
        assert_eq!(
            d.damping_noise_capped,
            [rel(force, f_cap) < 1e-3, rel(torque, t_cap) < 1e-3]
        );
        assert!(d.comment().contains("capped by measurement noise"));
        assert_eq!(quiet.damping_noise_capped, [false, false]);
    }

    /// Under each agent's filter the rule designs the loop and the filter together: the loop's
    /// phase, its delay (the sensor's latency and mean hold in it) and lag at `a` and the
    /// filter's rate lag at `a M_d / M_min`, stays within the budget; the filter is the slowest whose lag fits (a
    /// slightly slower one does not) unless the bandwidth cap binds; the force block damps at
    /// `a` (never capped) and the 3σ force noise the filter leaves fits half the spare
    /// acceleration, binding where the phase does not; a noisier sensor slows the loop; a
    /// bandwidth the scenario fixes is kept; the written scenario marks the derived bandwidth.
    #[test]
    fn a_filtered_loop_spends_its_phase_and_noise_budgets() {
        let deg = std::f64::consts::PI / 180.0;
        let base = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        let mut rates = Vec::new();
        for (position, attitude, measures, rate, latency) in [
            (2e-4, 0.05 * deg, Measures::Pose, None, 0.0),
            (1e-3, 0.5 * deg, Measures::Pose, Some(50.0), 0.02),
            (1e-3, 0.5 * deg, Measures::PoseAndTwist, None, 0.01),
            (3e-3, 1.5 * deg, Measures::Pose, Some(50.0), 0.02),
        ] {
            let mut s = base.clone();
            s.noise.seed = 1;
            s.noise.position = position;
            s.noise.attitude = attitude;
            s.noise.velocity = 5.0 * position;
            s.noise.angular_velocity = attitude;
            s.noise.measures = measures;
            s.noise.rate = rate;
            s.noise.latency = latency;
            assert_eq!(s.estimator(), EstimatorKind::Kalman);
            let d = derive(&s).unwrap();
            let f = d.filter.expect("a filter");
            let t = s.control_period;
            let ts = s.sample_period();
            assert!(rel(d.sensor_delay, latency + 0.5 * (ts - t)) < 1e-12);
            assert!(rel(d.delay, 1.5 * t + d.sensor_delay) < 1e-12);
            let a = d.rate;
            let left = PHASE_BUDGET - (a * d.lag).atan() - a * d.delay;
            let sensor = s.noise.sensor_noise();
            let lag_at = |w: f64| {
                rate_lag(
                    sensor,
                    ProcessNoise::for_bandwidth(w, &sensor, ts),
                    measures,
                    ts,
                    a * d.damping_scale(),
                )
            };
            // The bandwidth is rounded to four figures, its lag with it.
            assert!(
                lag_at(f.bandwidth) <= left + 2e-3,
                "{:?}: {f:?} {left}",
                s.noise
            );
            let capped = f.bandwidth >= 0.999 * BANDWIDTH_CAP / ts;
            if !capped {
                assert!(lag_at(0.99 * f.bandwidth) > left - 1e-3, "{:?}", s.noise);
            }
            // The force block damps at a; its noise fits.
            let n = d.agents as f64;
            assert!(rel(n * d.k[0], a * d.design_mass) < 1e-3);
            assert!(!d.damping_noise_capped[0]);
            let read = noise_deviations(
                sensor,
                ProcessNoise::for_bandwidth(f.bandwidth, &sensor, ts),
                measures,
                ts,
                d.sensor_delay,
            );
            let sigma = noise_of_s(&read, d.radius).force;
            let spare = n * d.force_authority / d.design_mass - d.excitation + MARGIN_ACCELERATION;
            let force = NOISE_SIGMAS * n * d.k[0] * sigma / d.design_mass;
            assert!(force <= 0.5 * spare * (1.0 + 2e-3), "{force} of {spare}");
            // At the fastest rate some budget binds: the phase, the force noise, the torque
            // noise or a cap.
            let binds = rel(lag_at(f.bandwidth), left) < 5e-3
                || rel(force, 0.5 * spare) < 5e-3
                || d.damping_noise_capped[1]
                || rel(a, d.sampled_rate) < 1e-6
                || rel(a, RATE_CAP) < 1e-6;
            assert!(binds, "{:?}: nothing binds at {a}", s.noise);
            rates.push(a);
            // The written scenario flies the bandwidth its gains were designed for.
            let tuned = s.with_derived_gains().unwrap();
            assert_eq!(tuned.controller.estimator_bandwidth, Some(f.bandwidth));
            let text = tuned.to_toml().unwrap();
            let written = Scenario::from_toml(&text).unwrap();
            assert_eq!(written.controller.estimator_bandwidth, Some(f.bandwidth));
            assert!(
                text.lines()
                    .any(|l| l.starts_with("estimator_bandwidth") && l.ends_with("# derived")),
                "{text}"
            );
            let mut fixed = s.clone();
            fixed.controller.estimator_bandwidth = Some(2.0 * f.bandwidth);
            let df = derive(&fixed).unwrap();
            assert_eq!(df.filter.map(|f| f.bandwidth), Some(2.0 * f.bandwidth));
        }
        // The same sensor noisier (the second row and the fourth, three times its noise).
        assert!(rates[3] < rates[1], "{rates:?}");
    }

    /// The capacity against its closed form for the hexarotor team: each of the six rotors
    /// pushes at most `k_f ω_max² = 80 N` along an axis tilted 20° from the vertical.
    #[test]
    fn the_capacity_of_four_hexarotors_is_their_lift_less_their_mass() {
        let s = Scenario::builtin(DEFAULT).unwrap();
        let h = cotransport_alloc::presets::HEXAROTOR;
        let lift = 6.0 * h.k_f * h.speed[1] * h.speed[1] * h.tilt.cos();
        // The default path's peak acceleration: amplitude 1 m, 0.5 rad/s on both axes.
        let a_r = reference_acceleration(&s).unwrap();
        assert!(rel(a_r, 0.25) < 1e-3, "{a_r}");
        let y = (s.gravity.0.powi(2) + a_r * a_r).sqrt() + MARGIN_ACCELERATION;
        let expected = 4.0 * lift / y - 4.0 * h.mass;
        let got = capacity(&s).unwrap();
        assert!(rel(got, expected) < 1e-9, "{got} vs {expected}");
        // The design mass lies between the empty team and the team at its bound.
        let d = derive(&s).unwrap();
        assert!(rel(d.design_mass, (32.0 * (32.0 + expected)).sqrt()) < 1e-9);
    }

    /// The first estimate is the agent's own vehicle about its grasp estimate: 8 kg whose
    /// centre of mass hangs the gripper rod below the grasp point.
    #[test]
    fn the_first_estimate_is_the_agents_own_vehicle() {
        let s = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        let a = s.controller.initial_a;
        let rod = Vector3::from(cotransport_model::paper::GRIPPER_ROD);
        assert_eq!(a[0], 8.0);
        for k in 0..3 {
            assert!((a[1 + k] + 8.0 * rod[k]).abs() < 1e-9, "{a:?}");
        }
    }

    /// A vehicle whose inertia sits on the triangle equality (a flat hub and arms) is a valid
    /// body: its derived first estimate, shifted to the grasp and rounded, is moved back into
    /// the consistent set rather than refused through a field the file never wrote.
    #[test]
    fn a_flat_frame_gets_a_physical_first_estimate() {
        let base = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        // Planar frames, I_z = I_x + I_y, from a small hub to a 24 kg m² frame: moments whose
        // four-figure rounding about the grasp point lands on either side of the boundary.
        for k in 0..40 {
            let ix = 0.05 * 1.17f64.powi(k);
            let iy = ix * 1.234_567_8;
            let mut s = base.clone();
            let mut flat = s.team().unwrap()[0].0.clone();
            flat.body = InertialParams::with_principal_inertia(
                8.0,
                Vector3::zeros(),
                Vector3::new(ix, iy, ix + iy),
            )
            .unwrap();
            s.vehicles.insert("flat".into(), flat);
            for a in &mut s.agents {
                a.vehicle = "flat".into();
            }
            let a = first_estimate(&s, &s.team().unwrap()).unwrap();
            let body = InertialParams::from_vector(&ParamVector::from_column_slice(&a)).unwrap();
            let [l1, l2, l3] = body.principal_moments();
            assert!(l3 <= (l1 + l2) * (1.0 + 1e-9), "{ix}: {l1} {l2} {l3}");
            assert!((body.mass() - 8.0).abs() < 1e-9);
        }
    }

    #[test]
    fn omitted_gains_are_derived_and_written_back_marked() {
        let s = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        assert_eq!(s.controller.derived, DERIVED_KEYS.to_vec());
        let d = derive(&s).unwrap();
        assert_eq!(
            (s.controller.beta, s.controller.k, s.controller.gamma_d),
            (d.beta, d.k, d.gamma_d)
        );
        let text = s.to_toml().unwrap();
        assert!(text.contains("# Gains derived from the team"), "{text}");
        assert_eq!(
            text.matches("  # derived").count(),
            DERIVED_KEYS.len(),
            "{text}"
        );
        // Read back, the numbers are the file's own, and the same.
        let again = Scenario::from_toml(&text).unwrap();
        assert!(again.controller.derived.is_empty());
        assert_eq!(again.controller.k, s.controller.k);
        assert_eq!(again.controller.gamma_a, s.controller.gamma_a);
        assert_eq!(again.controller.initial_a, s.controller.initial_a);
    }

    #[test]
    fn only_the_keys_left_out_are_derived() {
        let text = builtin_text(DEFAULT).unwrap();
        let line = text.lines().find(|l| l.starts_with("beta")).unwrap();
        let s = Scenario::from_toml(&text.replace(line, "")).unwrap();
        assert_eq!(s.controller.derived, vec!["beta"]);
        let given = Scenario::builtin(DEFAULT).unwrap();
        assert_eq!(s.controller.k, given.controller.k);
        assert_eq!(s.controller.beta, derive(&given).unwrap().beta);
        assert_ne!(s.controller.beta, given.controller.beta);
    }

    /// An override of the team re-derives the gains the file left out (and only those).
    #[test]
    fn overrides_re_derive_for_the_changed_team() {
        let s = Scenario::from_toml(&without_gains(DEFAULT)).unwrap();
        let slow = s
            .with_overrides([("actuators.lag", toml::Value::Float(0.05))])
            .unwrap();
        assert_eq!(slow.controller.derived, DERIVED_KEYS.to_vec());
        assert!(slow.controller.k[0] < s.controller.k[0]);
        assert_eq!(slow.controller.k, derive(&slow).unwrap().k);
        let fixed = s
            .with_overrides([("controller.beta", toml::Value::Float(0.7))])
            .unwrap();
        assert_eq!(fixed.controller.beta, 0.7);
        assert!(!fixed.controller.derived.contains(&"beta"));
    }

    #[test]
    fn a_bad_mass_bound_is_refused_naming_the_field() {
        let text = without_gains(DEFAULT)
            .replace("[controller]", "[controller]\npayload_mass_bound = -1.0");
        let e = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(e.starts_with("controller.payload_mass_bound:"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }

    /// A filter the scenario fixes slower than the rule's own slows the loop until the filter's
    /// lag fits it: the slower the filter, the slower the loop.
    #[test]
    fn a_slower_fixed_filter_slows_the_loop() {
        let text = without_gains(DEFAULT)
            + "\n[noise]\nposition = 0.001\nattitude = 0.001\nmeasures = \"pose\"\n";
        let s = Scenario::from_toml(&text).unwrap();
        let own = derive(&s).unwrap();
        let w = own.filter.unwrap().bandwidth;
        let mut last = own.rate;
        for factor in [0.5, 0.1, 0.01] {
            let mut slow = s.clone();
            slow.controller.estimator_bandwidth = Some(factor * w);
            let d = derive(&slow).unwrap();
            let f = d.filter.unwrap();
            assert_eq!(f.bandwidth, round(factor * w));
            assert!(d.rate < last, "{factor}: {} after {last}", d.rate);
            let left = PHASE_BUDGET - (d.rate * d.lag).atan() - d.rate * d.delay;
            assert!(f.rate_lag <= left + 1e-9, "{factor}: {f:?} {left}");
            last = d.rate;
        }
    }
}
