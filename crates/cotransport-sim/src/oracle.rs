//! The team oracle (docs/model.md §8): could *any* split of the team's total demand over every living
//! actuator have realised it? It tells a shortfall forced by physics from one caused by the
//! decentralized split.
//!
//! In the payload frame, about `P_s`, vehicle `i`'s commands put `G(d_i) diag(R_Ui, R_Ui) B_i u_i`
//! on the body ([`Mount::lift`] of `B_i u_i`); stacked over the living vehicles that is one 6×N
//! matrix `A`, constant while the living set and the actuators' health do not change (a stuck
//! actuator's output and a lost one's zero move to a fixed wrench `w_fixed`). The team's demand
//! at a tick is `W* = Σ_i lift_i(w_i*)`, each agent's desired wrench in its vehicle frame lifted
//! to `P_s`. The oracle solves
//!
//! ```text
//! min ‖A u + w_fixed − W*‖      over  u_min ≤ u ≤ u_max
//! ```
//!
//! with [`JointAllocator`] (unit axis weights, `ε` = [`ORACLE_REGULARIZATION`] on normalised
//! commands, preferred commands mid-range), and reports the least relative shortfall
//! `‖r‖ / max(‖W*‖, 1)` — the same measure, with the same tolerance
//! ([`REALISED_RTOL`]), as an agent's own shortfall. The payload frame is used because `A` is
//! constant there; the norm is the world frame's too (a rotation of both halves of a wrench keeps
//! its norm).
//!
//! The same test at hover (the composite's weight, `s = 0`) says whether a team can carry a load
//! at all: [`hover`]. Along the reference (the true composite's inverse dynamics on it, sampled)
//! it says whether any controller could keep the load exactly on that path: [`along_reference`].

use cotransport_alloc::Effectiveness;
use cotransport_alloc::joint::{JointAllocator, JointSolution};
use cotransport_alloc::saturation::REALISED_RTOL;
use cotransport_model::InertialParams;
use cotransport_model::dynamics::{RigidBody, angular, linear, stack, twist_rotation};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};
use serde::Serialize;

use crate::error::SimError;
use crate::plant::{Mount, composite, reweighed};
use crate::scenario::Scenario;

/// `ε` of the oracle's joint problem, on commands normalised to `[0, 1]`. It biases the least
/// residual by about `ε` over the smallest wrench a full actuator range makes (a few 1e-11 N
/// here), six orders below [`REALISED_RTOL`].
pub const ORACLE_REGULARIZATION: f64 = 1e-9;

/// The reference test's sampling step (s): 20 samples a second, 16 or more a period for motion
/// up to 7.8 rad/s (the built-in missions and the random ones repeat at 0.6 rad/s or slower).
/// Each sample costs one joint least-squares solve.
pub const REFERENCE_STEP: f64 = 0.05;

/// One vehicle as the oracle sees it.
#[derive(Debug, Clone)]
pub struct TeamVehicle<'a> {
    /// Its effectiveness `B_i` (vehicle frame, about its centre of mass; N and N m per command
    /// unit).
    pub matrix: &'a Matrix6xX<f64>,
    /// Where it sits on the payload.
    pub mount: Mount,
    /// Its command bounds.
    pub lower: &'a DVector<f64>,
    /// Its command bounds.
    pub upper: &'a DVector<f64>,
    /// Per actuator: `None` if it follows its command, `Some(u)` if its output is fixed at `u`
    /// (stuck there, or 0 when lost).
    pub fixed: Vec<Option<f64>>,
    /// Whether the vehicle is alive (a dead one gives nothing).
    pub alive: bool,
}

impl<'a> TeamVehicle<'a> {
    /// A living vehicle whose every actuator follows its command.
    pub fn healthy(effectiveness: &'a Effectiveness, mount: Mount) -> Self {
        Self {
            matrix: &effectiveness.matrix,
            mount,
            lower: &effectiveness.lower,
            upper: &effectiveness.upper,
            fixed: vec![None; effectiveness.len()],
            alive: true,
        }
    }
}

/// The team's joint attainable set about `P_s`: a [`JointAllocator`] over the free actuators of
/// the living vehicles, the fixed actuators' wrench, and which vehicle and actuator each column
/// is. The oracle ([`Self::oracle`]) and the centralized allocator ([`Self::new`]) are the same
/// problem with other weights.
#[derive(Debug, Clone)]
pub struct TeamAllocation {
    joint: Option<JointAllocator>,
    fixed: Vector6<f64>,
    columns: Vec<(usize, usize)>,
}

/// The oracle: the team's allocation with unit axis weights (N and N m together, as an agent's
/// shortfall), `ε` = [`ORACLE_REGULARIZATION`] and preferred commands mid-range.
pub type TeamOracle = TeamAllocation;

/// The oracle's answer for one demand.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamCheck {
    /// The least relative shortfall `‖r‖ / max(‖W*‖, 1)` over every split.
    pub shortfall: f64,
    /// The least residual `W* − A u − w_fixed`, payload frame, about `P_s`, N and N m.
    pub residual: Vector6<f64>,
    /// Whether the demand was out of every split's reach: `shortfall` beyond [`REALISED_RTOL`].
    pub short: bool,
}

/// `|r| / max(|w|, 1)`, scaled first so that a huge demand gives a finite ratio rather than ∞/∞.
pub fn relative_shortfall(residual: &Vector6<f64>, w: &Vector6<f64>) -> f64 {
    let scale = w.amax().max(residual.amax()).max(1.0);
    (residual / scale).norm() / (w / scale).norm().max(1.0 / scale)
}

impl TeamAllocation {
    /// The team oracle of `team`.
    pub fn oracle(team: &[TeamVehicle<'_>]) -> Result<Self, SimError> {
        Self::new(team, [1.0; 6], ORACLE_REGULARIZATION)
    }

    /// The joint allocation of `team` with axis weights `axis` (`W_w` diagonal, 1/N and
    /// 1/(N m)) and regularization `regularization` (`ε` on commands normalised to `[0, 1]`,
    /// toward mid-range: of the exact splits, the one farthest from the bounds in the
    /// least-squares sense). Refuses non-finite or empty bounds, naming the vehicle.
    pub fn new(
        team: &[TeamVehicle<'_>],
        axis: [f64; 6],
        regularization: f64,
    ) -> Result<Self, SimError> {
        let mut lifted: Vec<Vector6<f64>> = Vec::new();
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        let mut columns = Vec::new();
        let mut fixed = Vector6::zeros();
        for (i, v) in team.iter().enumerate() {
            if !v.alive {
                continue;
            }
            for (j, column) in v.matrix.column_iter().enumerate() {
                let l = v.mount.lift(&column.into_owned());
                match v.fixed.get(j).copied().flatten() {
                    Some(u) => fixed += l * u,
                    None => {
                        let (lo, hi) = (v.lower[j], v.upper[j]);
                        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                            return Err(SimError::invalid(
                                format!("agents[{i}].vehicle.actuators[{j}]"),
                                format!("bounds need finite min < max, got [{lo}, {hi}]"),
                            ));
                        }
                        lifted.push(l);
                        lower.push(lo);
                        upper.push(hi);
                        columns.push((i, j));
                    }
                }
            }
        }
        if lifted.is_empty() {
            return Ok(Self {
                joint: None,
                fixed,
                columns,
            });
        }
        let n = lifted.len();
        let matrix = DMatrix::from_fn(6, n, |r, c| lifted[c][r]);
        let joint = JointAllocator::new(
            matrix,
            DVector::from_vec(lower),
            DVector::from_vec(upper),
            axis,
            regularization,
            DVector::repeat(n, 0.5),
        )
        .map_err(|e| SimError::invalid("team allocation", e.to_string()))?;
        Ok(Self {
            joint: Some(joint),
            fixed,
            columns,
        })
    }

    /// Tests `demand` (payload frame, about `P_s`, N and N m): the least shortfall.
    pub fn check(&mut self, demand: &Vector6<f64>) -> TeamCheck {
        let fixed = self.fixed;
        let residual = match self.joint.as_mut() {
            Some(j) => j.residual(&(demand - fixed)),
            None => demand - fixed,
        };
        Self::checked(residual, demand)
    }

    /// Allocates `demand` (payload frame, about `P_s`) jointly: the free actuators' commands in
    /// the order of [`Self::columns`] (`None` when no actuator is free) and the answer's check.
    pub fn allocate(&mut self, demand: &Vector6<f64>) -> (Option<JointSolution>, TeamCheck) {
        let fixed = self.fixed;
        let solution = self.joint.as_mut().map(|j| j.solve(&(demand - fixed)));
        let residual = solution.as_ref().map_or(demand - fixed, |s| s.residual);
        (solution, Self::checked(residual, demand))
    }

    /// The check of an answer that leaves `residual` of `demand` unrealised.
    fn checked(residual: Vector6<f64>, demand: &Vector6<f64>) -> TeamCheck {
        let shortfall = relative_shortfall(&residual, demand);
        TeamCheck {
            shortfall,
            residual,
            short: shortfall > REALISED_RTOL,
        }
    }

    /// The largest factor `λ` in `[1, HOVER_MARGIN_MAX]` with `λ demand` realised (payload
    /// frame, about `P_s`), or `None` if `demand` itself is not. The attainable set is convex,
    /// so the factors it realises along `demand` form an interval: every factor between 1 and a
    /// realised one is realised, and [`HOVER_MARGIN_HALVINGS`] halvings of
    /// `[1, HOVER_MARGIN_MAX]` bracket the largest; the lower end of the last bracket is
    /// returned, a factor the oracle realised.
    pub fn largest_factor(&mut self, demand: &Vector6<f64>) -> Option<f64> {
        let mut realised = |l: f64| !self.check(&(demand * l)).short;
        if !realised(1.0) {
            return None;
        }
        if realised(HOVER_MARGIN_MAX) {
            return Some(HOVER_MARGIN_MAX);
        }
        let (mut lo, mut hi) = (1.0, HOVER_MARGIN_MAX);
        for _ in 0..HOVER_MARGIN_HALVINGS {
            let mid = 0.5 * (lo + hi);
            if realised(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(lo)
    }

    /// Which vehicle and actuator each free column is.
    pub fn columns(&self) -> &[(usize, usize)] {
        &self.columns
    }
}

/// Whether a team can hold its composite still: the oracle's test at hover.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HoverCheck {
    /// The wrench that holds the composite against gravity at the reference's first attitude,
    /// payload frame, about `P_s`, N and N m: `[m g Rᵀe_z; (m c) × (g Rᵀe_z)]`.
    pub demand: [f64; 6],
    /// The team's least relative shortfall at hover (0 in zero gravity), the worst of the
    /// whole team's and, after each scheduled agent loss, the survivors'.
    pub shortfall: f64,
    /// Whether every living actuator together can hold it, at the start and after each
    /// scheduled agent loss: `shortfall` within [`REALISED_RTOL`].
    pub carriable: bool,
    /// When it first cannot be held: the time of the loss after which the survivors cannot
    /// (s); `None` if the whole team cannot, or if it can throughout.
    pub short_after: Option<f64>,
}

/// The hover test of `scenario`'s team: can its vehicles together hold the composite (payload and
/// vehicles) still at the attitude the reference starts at — the whole team, and the survivors
/// after each agent loss the scenario schedules (a lost vehicle's mass stays on)?
pub fn hover(scenario: &Scenario) -> Result<HoverCheck, SimError> {
    let (matrices, bodies, demand) = hover_problem(scenario)?;
    let mut vehicles = healthy(&matrices, &bodies);
    let mut check = TeamAllocation::oracle(&vehicles)?.check(&demand);
    let mut short_after = None;
    let losses = changes(scenario).into_iter().filter_map(|(at, c)| match c {
        Change::Loss(agent) => Some((at, agent)),
        Change::PayloadMass(_) => None,
    });
    for (at, agent) in losses {
        if check.short {
            break;
        }
        vehicles[agent].alive = false;
        let after = TeamAllocation::oracle(&vehicles)?.check(&demand);
        if after.shortfall > check.shortfall {
            if after.short {
                short_after = Some(at);
            }
            check = after;
        }
    }
    Ok(HoverCheck {
        demand: [
            linear(&demand)[0],
            linear(&demand)[1],
            linear(&demand)[2],
            angular(&demand)[0],
            angular(&demand)[1],
            angular(&demand)[2],
        ],
        shortfall: check.shortfall,
        carriable: !check.short,
        short_after,
    })
}

/// The largest factor [`TeamAllocation::largest_factor`] (and so [`hover_margin`]) reports
/// (dimensionless).
pub const HOVER_MARGIN_MAX: f64 = 16.0;
/// Halvings of `[1, HOVER_MARGIN_MAX]` in [`TeamAllocation::largest_factor`]: a bracket
/// 15 / 2¹⁴ = 9.2e-4 wide.
pub const HOVER_MARGIN_HALVINGS: u32 = 14;

/// The hover margin of `scenario`'s team: the largest factor `λ` on the hover wrench of
/// [`hover`] (the composite's weight, at its centre of mass, at the reference's first attitude)
/// that every living actuator together realises, the least over the whole team and the
/// survivors after each scheduled loss (a lost vehicle's mass stays on). Dimensionless, at least
/// 1; hover then takes `1/λ` of the living team's authority along that wrench. `None` in zero
/// gravity, where hover needs no wrench, and where the whole team or the survivors of a loss
/// cannot hold the composite still at all ([`hover`]'s shortfall says by how much).
pub fn hover_margin(scenario: &Scenario) -> Result<Option<f64>, SimError> {
    if scenario.gravity.0 <= 0.0 {
        return Ok(None);
    }
    let (matrices, bodies, demand) = hover_problem(scenario)?;
    let mut vehicles = healthy(&matrices, &bodies);
    let mut least = TeamAllocation::oracle(&vehicles)?.largest_factor(&demand);
    for (_, change) in changes(scenario) {
        if let Change::Loss(agent) = change {
            vehicles[agent].alive = false;
            let after = TeamAllocation::oracle(&vehicles)?.largest_factor(&demand);
            least = least.zip(after).map(|(a, b)| a.min(b));
        }
    }
    Ok(least)
}

/// The hover load of `scenario`: `1/λ` for its [`hover_margin`] `λ`, the share of the living
/// actuators' authority (along the hover wrench) that holding the composite still takes at the
/// mission's weakest phase, the whole team or the survivors of a scheduled loss
/// (dimensionless, at most 1). `None` where [`hover_margin`] is.
pub fn hover_load(scenario: &Scenario) -> Result<Option<f64>, SimError> {
    Ok(hover_margin(scenario)?.map(|l| 1.0 / l))
}

/// The hover margins of a team before and after each single loss ([`single_loss_margins`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LossMargins {
    /// The whole team's hover margin (dimensionless, at least 1).
    pub whole: f64,
    /// The survivors' hover margin after losing agent `i`, for each `i`; `None` where they
    /// cannot hold the composite still.
    pub after_loss: Vec<Option<f64>>,
}

impl LossMargins {
    /// The worst single loss: the agent, and the survivors' margin (`None`: they cannot hold
    /// it); `None` for a team of one.
    pub fn worst(&self) -> Option<(usize, Option<f64>)> {
        let key = |m: &Option<f64>| m.unwrap_or(0.0);
        self.after_loss
            .iter()
            .enumerate()
            .min_by(|a, b| key(a.1).total_cmp(&key(b.1)))
            .map(|(i, m)| (i, *m))
    }
}

/// The hover margin ([`hover_margin`]) of `scenario`'s whole team and of its survivors after
/// each possible single loss, whatever its events schedule: how much of a loss the team can
/// absorb before it flies. `None` in zero gravity and where the whole team cannot hold the
/// composite still.
pub fn single_loss_margins(scenario: &Scenario) -> Result<Option<LossMargins>, SimError> {
    if scenario.gravity.0 <= 0.0 {
        return Ok(None);
    }
    let (matrices, bodies, demand) = hover_problem(scenario)?;
    let mut vehicles = healthy(&matrices, &bodies);
    let Some(whole) = TeamAllocation::oracle(&vehicles)?.largest_factor(&demand) else {
        return Ok(None);
    };
    let mut after_loss = Vec::with_capacity(vehicles.len());
    for i in 0..vehicles.len() {
        vehicles[i].alive = false;
        after_loss.push(TeamAllocation::oracle(&vehicles)?.largest_factor(&demand));
        vehicles[i].alive = true;
    }
    Ok(Some(LossMargins { whole, after_loss }))
}

/// One vehicle's part of the team oracle's hover split ([`hover_split`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentHover {
    /// The agent.
    pub agent: usize,
    /// Whether it is alive in this split (a lost one gives nothing).
    pub alive: bool,
    /// Its force, payload frame, N.
    pub force: [f64; 3],
    /// Its local torque about its vehicle's centre of mass, payload frame, N m.
    pub torque: [f64; 3],
    /// The largest of its commands' positions in their ranges, `(u − u_min) / (u_max − u_min)`
    /// (dimensionless, 0–1; 0 for a lost vehicle).
    pub command_fraction: f64,
}

/// The team oracle's split of the hover wrench of [`hover`] over every actuator of the team with
/// agent `lost` lost (if any; a lost vehicle's mass stays on): each vehicle's force and local
/// torque, the exact split farthest from the bounds in the least-squares sense (the oracle's
/// regularization toward mid-range), one of the many splits that hold the composite still.
/// Lifted to `P_s` ([`Mount::lift`]) the parts sum to the hover wrench. `None` in zero gravity
/// and where no split holds it (`hover`'s shortfall says by how much).
pub fn hover_split(
    scenario: &Scenario,
    lost: Option<usize>,
) -> Result<Option<Vec<AgentHover>>, SimError> {
    if scenario.gravity.0 <= 0.0 {
        return Ok(None);
    }
    let (matrices, bodies, demand) = hover_problem(scenario)?;
    let mut vehicles = healthy(&matrices, &bodies);
    if let Some(i) = lost {
        let Some(v) = vehicles.get_mut(i) else {
            return Err(SimError::invalid(
                "lost",
                format!("no agent {i} (the team has {})", matrices.len()),
            ));
        };
        v.alive = false;
    }
    let mut oracle = TeamAllocation::oracle(&vehicles)?;
    let (solution, check) = oracle.allocate(&demand);
    let Some(solution) = solution.filter(|_| !check.short) else {
        return Ok(None);
    };
    // Every actuator of a living vehicle is free: each column is one of them.
    let mut commands: Vec<DVector<f64>> =
        matrices.iter().map(|e| DVector::zeros(e.len())).collect();
    for (c, &(i, j)) in oracle.columns().iter().enumerate() {
        commands[i][j] = solution.commands[c];
    }
    Ok(Some(
        vehicles
            .iter()
            .zip(&matrices)
            .zip(&commands)
            .enumerate()
            .map(|(agent, ((v, e), u))| {
                let (w, fraction) = if v.alive {
                    let range = &e.upper - &e.lower;
                    let fraction = (u - &e.lower)
                        .component_div(&range)
                        .iter()
                        .fold(0.0, |a: f64, &b| a.max(b));
                    (e.wrench(u), fraction)
                } else {
                    (Vector6::zeros(), 0.0)
                };
                // Both halves into the payload frame, the torque still about the vehicle.
                let w = twist_rotation(&v.mount.rotation) * w;
                AgentHover {
                    agent,
                    alive: v.alive,
                    force: linear(&w).into(),
                    torque: angular(&w).into(),
                    command_fraction: fraction,
                }
            })
            .collect(),
    ))
}

/// The hover problem of `scenario`'s team: each vehicle's effectiveness, its body and mount,
/// and the wrench that holds the composite still against gravity at the reference's first
/// attitude, `[m g Rᵀe_z; (m c) × (g Rᵀe_z)]` (payload frame, about `P_s`, N and N m).
fn hover_problem(
    scenario: &Scenario,
) -> Result<(Vec<Effectiveness>, Bodies, Vector6<f64>), SimError> {
    let (matrices, bodies) = team(scenario)?;
    let params = composite(&scenario.payload, &bodies)?;
    let attitude = scenario.trajectory()?.reference(0.0).rotation;
    let up = attitude.inverse() * Vector3::new(0.0, 0.0, scenario.gravity.0);
    let force = up * params.mass();
    let torque = (params.com() * params.mass()).cross(&up);
    Ok((matrices, bodies, stack(&force, &torque)))
}

/// Every vehicle of a team, healthy and alive.
fn healthy<'a>(matrices: &'a [Effectiveness], bodies: &Bodies) -> Vec<TeamVehicle<'a>> {
    matrices
        .iter()
        .zip(bodies)
        .map(|(e, (_, m))| TeamVehicle::healthy(e, *m))
        .collect()
}

/// Each vehicle's true body and its mount on the payload.
type Bodies = Vec<(InertialParams, Mount)>;

/// Each vehicle's effectiveness, and its body and mount (payload frame, about `P_s`).
fn team(scenario: &Scenario) -> Result<(Vec<Effectiveness>, Bodies), SimError> {
    let team = scenario.team()?;
    let mut matrices = Vec::with_capacity(team.len());
    let mut bodies = Vec::with_capacity(team.len());
    for (i, (vehicle, mount)) in team.iter().enumerate() {
        let e = vehicle
            .effectiveness()
            .map_err(|e| SimError::invalid(format!("agents[{i}].vehicle"), e.to_string()))?;
        matrices.push(e);
        bodies.push((vehicle.body, *mount));
    }
    Ok((matrices, bodies))
}

/// A change the reference test follows: an agent lost, or the payload's mass changed (kg).
#[derive(Debug, Clone, Copy)]
enum Change {
    Loss(usize),
    PayloadMass(f64),
}

/// The scenario's agent losses and payload-mass changes `(time s, change)`, in time order.
fn changes(scenario: &Scenario) -> Vec<(f64, Change)> {
    let mut changes: Vec<(f64, Change)> = scenario
        .events
        .iter()
        .filter_map(|e| match e.kind {
            crate::scenario::EventKind::AgentLoss { agent } => Some((e.at, Change::Loss(agent))),
            crate::scenario::EventKind::PayloadMass { mass } => {
                Some((e.at, Change::PayloadMass(mass)))
            }
            _ => None,
        })
        .collect();
    changes.sort_by(|a, b| a.0.total_cmp(&b.0));
    changes
}

/// The most samples the reference test takes (one joint solve each).
pub const REFERENCE_SAMPLES_MAX: usize = 1_000_000;

/// The oracle's test along the reference: could the living team realise, at each sampled
/// instant, the wrench the reference itself needs?
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReferenceCheck {
    /// The sampling step (s).
    pub step: f64,
    /// The number of instants tested (`t = 0, step, …` below the duration, and the duration).
    pub samples: usize,
    /// The largest least relative shortfall over the samples.
    pub shortfall: f64,
    /// When it was largest (s).
    pub worst_at: f64,
    /// The demand then: the true composite's `M ξ̇_d + C ξ_d + g` on the reference, payload
    /// frame, about `P_s`, N and N m.
    pub worst_demand: [f64; 6],
    /// Whether every sample was within reach: `shortfall` within [`REALISED_RTOL`].
    pub carriable: bool,
}

/// The reference test of `scenario`: the true composite moving exactly on the reference needs
/// the wrench `W*(t) = M(R_d) ξ̇_d + C(R_d, ξ_d) ξ_d + g(R_d)` about `P_s`. At `t = 0, step, …`
/// below the duration `T`, and at `T`, the oracle says whether the agents alive at `t` (a lost
/// vehicle's mass stays on) can realise it, with the payload's mass as the events have set it.
/// A short sample means no controller, however informed, can keep the payload exactly on the
/// reference then: the reference asks for more than the actuators have. Sampling can miss a
/// peak between samples, so the test errs towards *carriable*; so does its treating stuck or
/// lost actuators (other than a whole agent's loss) as healthy, like [`hover`]. At rest (a
/// hold reference) it is the hover test at every instant. Refuses a step that is not finite
/// and positive or gives more than [`REFERENCE_SAMPLES_MAX`] samples, naming `step`.
pub fn along_reference(scenario: &Scenario, step: f64) -> Result<ReferenceCheck, SimError> {
    let duration = scenario.duration;
    let intervals = (duration / step).ceil();
    if !(step.is_finite() && step > 0.0 && intervals < REFERENCE_SAMPLES_MAX as f64) {
        return Err(SimError::invalid(
            "step",
            format!(
                "the reference test's step must be finite, > 0 s and give at most \
                 {REFERENCE_SAMPLES_MAX} samples over {duration} s, got {step}"
            ),
        ));
    }
    // t = 0, step, 2 step, … below the duration, and the duration itself.
    let steps = intervals as usize;
    let times = (0..steps)
        .map(|k| k as f64 * step)
        .filter(|t| *t < duration * (1.0 - 1e-12))
        .chain(std::iter::once(duration));
    let (matrices, bodies) = team(scenario)?;
    let mut vehicles: Vec<TeamVehicle<'_>> = matrices
        .iter()
        .zip(&bodies)
        .map(|(e, (_, m))| TeamVehicle::healthy(e, *m))
        .collect();
    let mut payload = scenario.payload;
    let mut body = RigidBody::new(&composite(&payload, &bodies)?, scenario.gravity);
    let trajectory = scenario.trajectory()?;
    let changes = changes(scenario);
    let mut next = 0;
    let mut oracle = TeamAllocation::oracle(&vehicles)?;
    let mut samples = 0;
    let mut worst = (f64::NEG_INFINITY, 0.0, [0.0; 6]);
    for t in times {
        let (mut lost, mut mass_changed) = (false, false);
        while next < changes.len() && changes[next].0 <= t {
            match changes[next].1 {
                Change::Loss(agent) => {
                    vehicles[agent].alive = false;
                    lost = true;
                }
                Change::PayloadMass(mass) => {
                    payload = reweighed(&payload, mass)?;
                    mass_changed = true;
                }
            }
            next += 1;
        }
        if lost {
            oracle = TeamAllocation::oracle(&vehicles)?;
        }
        if mass_changed {
            body = RigidBody::new(&composite(&payload, &bodies)?, scenario.gravity);
        }
        let r = trajectory.reference(t);
        let xi = stack(&r.velocity, &r.angular_velocity);
        let xi_dot = stack(&r.acceleration, &r.angular_acceleration);
        let world = body.inverse_dynamics(&r.rotation, &xi, &xi_dot);
        let to_body = r.rotation.inverse();
        let demand = stack(&(to_body * linear(&world)), &(to_body * angular(&world)));
        let check = oracle.check(&demand);
        samples += 1;
        if check.shortfall > worst.0 {
            worst = (check.shortfall, t, demand.into());
        }
    }
    Ok(ReferenceCheck {
        step,
        samples,
        shortfall: worst.0,
        worst_at: worst.1,
        worst_demand: worst.2,
        carriable: worst.0 <= REALISED_RTOL,
    })
}
