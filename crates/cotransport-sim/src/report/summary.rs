//! The summary of a run as data: tracking per phase, estimates against the truth, actuator
//! margins and the saturation verdict ([`super::saturation`]).

use cotransport_model::ParamVector;
use cotransport_model::inertia::unpack_inertia;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use super::columns::PARAMETERS;
use super::saturation::{SaturationSummary, TickCause, cause, saturation};
use crate::mission::{Outcome, Tick};
use crate::oracle::{
    HoverCheck, REFERENCE_STEP, ReferenceCheck, along_reference, hover, hover_load,
};
use crate::scenario::Scenario;

/// Settled: `|p − p_d|` within this, m, ...
pub const SETTLE_POSITION: f64 = 0.01;
/// ... and `|e_R|` within this, rad, from then to the end of the phase.
pub const SETTLE_ATTITUDE: f64 = 0.01;
/// Seconds into a phase after which [`Phase::position_max_after_recovery`] is taken.
pub const RECOVERY: f64 = 2.0;

/// Tracking over one stretch between events.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Phase {
    /// What started it ("start", "agent 0 lost").
    pub label: String,
    /// Start and end, s.
    pub from: f64,
    /// End, s.
    pub to: f64,
    /// RMS of `|p − p_d|`, m.
    pub position_rms: f64,
    /// `|p − p_d|` at the end, m.
    pub position_final: f64,
    /// Largest `|p − p_d|` over the second half of the phase, m.
    pub position_max_late: f64,
    /// Largest `|p − p_d|` over the phase, m.
    pub position_max: f64,
    /// Largest `|p − p_d|` from [`RECOVERY`] seconds into the phase to its end, m (0 for a
    /// shorter phase).
    pub position_max_after_recovery: f64,
    /// RMS of `|e_R|`, rad.
    pub attitude_rms: f64,
    /// `|e_R|` at the end, rad.
    pub attitude_final: f64,
    /// The paper's `tr(R_e) − 3` at the end.
    pub rotation_metric_final: f64,
    /// `V` at the start and end of the phase, J.
    pub lyapunov: [f64; 2],
    /// Ticks of the phase on which some living agent's wrench was not realised.
    pub unrealised_ticks: usize,
    /// Largest relative shortfall `|Δw| / max(|w|, 1)` of any living agent in the phase, and
    /// when (s).
    pub worst_shortfall: [f64; 2],
    /// Of the unrealised ticks, those the team oracle says no split of the living actuators
    /// could have realised (short by physics); `None` when the oracle was off.
    pub physics_short_ticks: Option<usize>,
    /// Of the unrealised ticks, those on which a split of the team's total existed (short
    /// because of the split); `None` when the oracle was off.
    pub split_short_ticks: Option<usize>,
    /// Largest team shortfall in the phase (the least over every split), and when (s); `None`
    /// when the oracle was off.
    pub worst_team_shortfall: Option<[f64; 2]>,
    /// Per agent, the largest local torque it asked for about its own centre of mass in the
    /// phase, `max |τ_i|`, N m (0 once dead).
    pub local_torque_max: Vec<f64>,
    /// Seconds from the phase's start after which `|p − p_d| ≤` [`SETTLE_POSITION`] and
    /// `|e_R| ≤` [`SETTLE_ATTITUDE`] hold to its end; `None` if they never do.
    pub settle_time: Option<f64>,
}

/// One agent's estimates at the end against the truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentEstimate {
    /// Agent index.
    pub agent: usize,
    /// Alive at the end.
    pub alive: bool,
    /// `m̂_i` and the equal share `m / n_alive`, kg (the agent's own truth only under equal
    /// sharing: under own-point sharing only the team's sum has a truth).
    pub mass: [f64; 2],
    /// `|ĥ_i − h/n_alive|`, kg m (against the equal share, as `mass`).
    pub first_moment_error: f64,
    /// `‖Ĵ_i − J/n_alive‖_F`, kg m² (against the equal share, as `mass`).
    pub inertia_error: f64,
    /// `d̂_i` and the true `d_i`: the vehicle's centre of mass relative to `P_s`, payload frame,
    /// m (the point the agent applies its wrench at; its gripper's grasp point is in
    /// [`Truth::grasps`]).
    pub point: [[f64; 3]; 2],
    /// `|d̂_i − d_i|`, m.
    pub point_error: f64,
}

/// The truth the agents do not know, for checks from the files alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    /// The composite's 10-vector `a` (payload and every vehicle, about `P_s`, payload frame;
    /// kg, kg m, kg m²) at the start, by entry name.
    pub parameters_start: Vec<(String, f64)>,
    /// The same at the end (differs after a payload-mass event).
    pub parameters_end: Vec<(String, f64)>,
    /// Each vehicle's centre of mass relative to `P_s`, payload frame, m: the true `d_i`.
    pub points: Vec<[f64; 3]>,
    /// Each gripper's grasp point relative to `P_s`, payload frame, m (the scenario's
    /// `agents[i].grasp`).
    pub grasps: Vec<[f64; 3]>,
}

/// The adaptation gains an agent flew with, as formed for its sharing: what `V`'s parameter and
/// grasp terms are weighted by.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentGains {
    /// Agent index.
    pub agent: usize,
    /// `Γ_{a,i}`, 10×10 by rows, in the order of the 10-vector (`[a_k][a_l]/J`).
    pub gamma_a: Vec<[f64; 10]>,
    /// `Γ_d`, 3×3 by rows, m²/J.
    pub gamma_d: [[f64; 3]; 3],
}

/// The true state at `t = duration`, after the last tick (the trajectory's rows end one control
/// period earlier).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinalState {
    /// Time, s.
    pub t: f64,
    /// Position of `P_s`, world, m.
    pub position: [f64; 3],
    /// Attitude (payload to world) as a unit quaternion `(w, x, y, z)`.
    pub quaternion: [f64; 4],
    /// Velocity of `P_s`, world, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, world, rad/s.
    pub angular_velocity: [f64; 3],
}

/// How far the estimates moved from their first values: a mission whose estimates stay put was
/// flown by the feedback `−K s` alone, whatever its adaptation gains.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Excitation {
    /// Largest `|m̂_i(t) − m̂_i(0)|` of a living agent over the run, over the true mass.
    pub mass: f64,
    /// Largest `|ĥ_i(t) − ĥ_i(0)|`, over `m ℓ` (`ℓ` the largest `|d_i|`, the team's lever).
    pub first_moment: f64,
    /// Largest `‖Ĵ_i(t) − Ĵ_i(0)‖_F`, over the true `‖J‖_F` about `P_s`.
    pub inertia: f64,
    /// Largest `|d̂_i(t) − d̂_i(0)|`, m.
    pub points: f64,
    /// Whether a parameter estimate's change reached [`EXCITED`].
    pub parameters_moved: bool,
    /// Whether a point estimate's change reached [`EXCITED`] of `ℓ`.
    pub points_moved: bool,
    /// The finding in words.
    pub note: String,
}

/// Relative change below which an estimate counts as not having moved.
pub const EXCITED: f64 = 1e-3;

/// Where the actuators came closest to a bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// Smallest distance to the bound as a fraction of the range (0: on it).
    pub fraction: f64,
    /// Agent index.
    pub agent: usize,
    /// Actuator index.
    pub actuator: usize,
    /// When, s.
    pub t: f64,
}

/// The summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// The plant that ran it.
    pub plant: String,
    /// The allocation method.
    pub allocator: String,
    /// How the parameters are shared (`"equal"`, `"own-point"`, `"centralized"`).
    pub sharing: String,
    /// Whether that law needs communication between the agents (`"centralized"`: one
    /// controller for the whole team, a baseline, not a decentralized law).
    pub needs_communication: bool,
    /// Where the damping acts (`"p_s"`, `"own-point"`).
    pub feedback: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Control ticks.
    pub ticks: usize,
    /// Events: time (s) and label.
    pub events: Vec<(f64, String)>,
    /// Tracking per phase (split at the events).
    pub phases: Vec<Phase>,
    /// Estimates at the end.
    pub estimates: Vec<AgentEstimate>,
    /// `Σ â_i` over the agents alive at the end, against the true `a`: `[name, estimate, truth]`.
    pub team_estimate: Vec<(String, f64, f64)>,
    /// Saturation.
    pub saturation: SaturationSummary,
    /// The team oracle's hover test: whether every actuator of the team together can hold the
    /// composite still at the reference's first attitude (`None` when the oracle is off).
    pub hover: Option<HoverCheck>,
    /// The team oracle's hover load ([`crate::oracle::hover_load`]): the share of the living
    /// actuators' authority that holding the composite still takes at the mission's weakest
    /// phase (dimensionless, at most 1). `None` in zero gravity, when the team cannot hold the
    /// composite still, or when the oracle is off.
    pub hover_load: Option<f64>,
    /// The team oracle's reference test: whether the agents alive at each instant could realise
    /// the wrench the reference itself needs, sampled every [`REFERENCE_STEP`] (`None` when the
    /// oracle is off).
    pub reference: Option<ReferenceCheck>,
    /// Smallest headroom below an upper bound.
    pub upper_margin: Option<Margin>,
    /// Smallest distance above a lower bound.
    pub lower_margin: Option<Margin>,
    /// How far the estimates moved.
    pub excitation: Excitation,
    /// The truth: parameters, points, grasps.
    pub truth: Truth,
    /// The true state at the end of the run.
    pub final_state: FinalState,
    /// Each agent's adaptation gains.
    pub gains: Vec<AgentGains>,
}

/// Wall time of a run (not deterministic: written apart from the summary).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Wall time, s.
    pub wall: f64,
    /// Simulated time over wall time.
    pub real_time_factor: f64,
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
}

fn phases(outcome: &Outcome, duration: f64) -> Vec<Phase> {
    let mut cuts: Vec<(f64, String)> = vec![(0.0, "start".into())];
    cuts.extend(outcome.events.iter().cloned());
    let mut out = Vec::with_capacity(cuts.len());
    for (i, (from, label)) in cuts.iter().enumerate() {
        let to = cuts.get(i + 1).map_or(duration, |c| c.0);
        let ticks: Vec<&Tick> = outcome
            .ticks
            .iter()
            .filter(|t| t.t >= *from - 1e-9 && t.t < to - 1e-9)
            .collect();
        let (Some(first), Some(last)) = (ticks.first(), ticks.last()) else {
            continue;
        };
        let mid = 0.5 * (from + to);
        let mut worst_shortfall = [0.0, *from];
        let mut local_torque_max = vec![0.0; first.agents.len()];
        for t in &ticks {
            for (a, m) in t.agents.iter().zip(local_torque_max.iter_mut()) {
                if a.alive {
                    *m = f64::max(*m, a.desired.fixed_rows::<3>(3).norm());
                    if a.shortfall > worst_shortfall[0] {
                        worst_shortfall = [a.shortfall, t.t];
                    }
                }
            }
        }
        let unsettled = ticks.iter().rposition(|t| {
            t.tracking.position_error.norm() > SETTLE_POSITION
                || t.tracking.attitude_error.norm() > SETTLE_ATTITUDE
        });
        let settle_time = match unsettled {
            None => Some(0.0),
            Some(i) => ticks.get(i + 1).map(|t| t.t - from),
        };
        let oracle = ticks.iter().all(|t| t.team.is_some());
        let count = |c: TickCause| ticks.iter().filter(|t| cause(t) == c).count();
        let worst_team = ticks
            .iter()
            .filter_map(|t| t.team.as_ref().map(|x| [x.shortfall, t.t]))
            .fold([0.0, *from], |a, b| if b[0] > a[0] { b } else { a });
        let errors = || ticks.iter().map(|t| t.tracking.position_error.norm());
        out.push(Phase {
            label: label.clone(),
            from: *from,
            to,
            position_rms: rms(ticks.iter().map(|t| t.tracking.position_error.norm())),
            position_final: last.tracking.position_error.norm(),
            position_max_late: ticks
                .iter()
                .filter(|t| t.t >= mid)
                .map(|t| t.tracking.position_error.norm())
                .fold(0.0, f64::max),
            position_max: errors().fold(0.0, f64::max),
            position_max_after_recovery: ticks
                .iter()
                .filter(|t| t.t >= from + RECOVERY - 1e-9)
                .map(|t| t.tracking.position_error.norm())
                .fold(0.0, f64::max),
            attitude_rms: rms(ticks.iter().map(|t| t.tracking.attitude_error.norm())),
            attitude_final: last.tracking.attitude_error.norm(),
            rotation_metric_final: last.tracking.rotation_metric,
            lyapunov: [first.lyapunov.value(), last.lyapunov.value()],
            unrealised_ticks: ticks
                .iter()
                .filter(|t| t.agents.iter().any(|a| a.alive && !a.exact()))
                .count(),
            worst_shortfall,
            physics_short_ticks: oracle.then(|| count(TickCause::Physics)),
            split_short_ticks: oracle.then(|| count(TickCause::Split)),
            worst_team_shortfall: oracle.then_some(worst_team),
            local_torque_max,
            settle_time,
        });
    }
    out
}

fn estimates(outcome: &Outcome) -> (Vec<AgentEstimate>, Vec<(String, f64, f64)>) {
    let Some(last) = outcome.ticks.last() else {
        return (Vec::new(), Vec::new());
    };
    let alive = last.agents.iter().filter(|a| a.alive).count().max(1);
    let share: ParamVector = last.truth / alive as f64;
    let mut team = ParamVector::zeros();
    let agents = last
        .agents
        .iter()
        .zip(&outcome.points)
        .enumerate()
        .map(|(i, (a, d))| {
            let e = &a.estimates;
            if a.alive {
                team += e.a;
            }
            let err = e.a - share;
            AgentEstimate {
                agent: i,
                alive: a.alive,
                mass: [e.a[0], share[0]],
                first_moment_error: Vector3::new(err[1], err[2], err[3]).norm(),
                inertia_error: unpack_inertia(&err).norm(),
                point: [e.d.into(), (*d).into()],
                point_error: (e.d - d).norm(),
            }
        })
        .collect();
    let team = PARAMETERS
        .iter()
        .enumerate()
        .map(|(j, n)| ((*n).to_owned(), team[j], last.truth[j]))
        .collect();
    (agents, team)
}

fn margins(outcome: &Outcome) -> (Option<Margin>, Option<Margin>) {
    let mut upper: Option<Margin> = None;
    let mut lower: Option<Margin> = None;
    for tick in &outcome.ticks {
        for (i, (a, (lo, hi))) in tick.agents.iter().zip(&outcome.bounds).enumerate() {
            if !a.alive {
                continue;
            }
            for (j, u) in a.commands.iter().enumerate() {
                let range = hi[j] - lo[j];
                let (up, down) = ((hi[j] - u) / range, (u - lo[j]) / range);
                let m = |fraction| Margin {
                    fraction,
                    agent: i,
                    actuator: j,
                    t: tick.t,
                };
                if upper.as_ref().is_none_or(|x| up < x.fraction) {
                    upper = Some(m(up));
                }
                if lower.as_ref().is_none_or(|x| down < x.fraction) {
                    lower = Some(m(down));
                }
            }
        }
    }
    (upper, lower)
}

fn named(a: &ParamVector) -> Vec<(String, f64)> {
    PARAMETERS
        .iter()
        .zip(a.iter())
        .map(|(n, v)| ((*n).to_owned(), *v))
        .collect()
}

fn truth(scenario: &Scenario, outcome: &Outcome) -> Truth {
    let (start, end) = match (outcome.ticks.first(), outcome.ticks.last()) {
        (Some(f), Some(l)) => (named(&f.truth), named(&l.truth)),
        _ => (Vec::new(), Vec::new()),
    };
    Truth {
        parameters_start: start,
        parameters_end: end,
        points: outcome.points.iter().map(|d| (*d).into()).collect(),
        grasps: scenario.agents.iter().map(|a| a.grasp).collect(),
    }
}

fn final_state(scenario: &Scenario, outcome: &Outcome) -> FinalState {
    let s = &outcome.final_state;
    let q = UnitQuaternion::from_rotation_matrix(&s.rotation);
    FinalState {
        t: scenario.duration,
        position: s.position.into(),
        quaternion: [q.w, q.i, q.j, q.k],
        velocity: [s.twist[0], s.twist[1], s.twist[2]],
        angular_velocity: [s.twist[3], s.twist[4], s.twist[5]],
    }
}

fn excitation(outcome: &Outcome) -> Excitation {
    let (mut mass, mut first_moment, mut inertia, mut points) =
        (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let Some(first) = outcome.ticks.first() else {
        return Excitation {
            mass,
            first_moment,
            inertia,
            points,
            parameters_moved: false,
            points_moved: false,
            note: "no ticks".into(),
        };
    };
    let a = &first.truth;
    let lever = outcome
        .points
        .iter()
        .map(|d| d.norm())
        .fold(0.0, f64::max)
        .max(1e-3);
    let m = a[0].max(f64::MIN_POSITIVE);
    let j = unpack_inertia(a).norm().max(f64::MIN_POSITIVE);
    for tick in &outcome.ticks {
        for (x, x0) in tick.agents.iter().zip(&first.agents) {
            if !x.alive {
                continue;
            }
            let da = x.estimates.a - x0.estimates.a;
            mass = mass.max(da[0].abs() / m);
            first_moment = first_moment.max(Vector3::new(da[1], da[2], da[3]).norm() / (m * lever));
            inertia = inertia.max(unpack_inertia(&da).norm() / j);
            points = points.max((x.estimates.d - x0.estimates.d).norm());
        }
    }
    let parameters = mass.max(first_moment).max(inertia) >= EXCITED;
    let grasp = points >= EXCITED * lever;
    let figures = format!(
        "mass {:.2} %, first moments {:.2} %, inertia {:.2} % of the truth; points {:.1} mm",
        100.0 * mass,
        100.0 * first_moment,
        100.0 * inertia,
        1e3 * points
    );
    let note = match (parameters, grasp) {
        (true, true) => format!("the estimates moved (largest change: {figures})"),
        (false, false) => format!(
            "the estimates did not move (largest change: {figures}): the mission was flown by the \
             feedback −K s alone, the adaptation was not excited"
        ),
        (false, true) => format!(
            "the parameter estimates did not move, only the points (largest change: {figures})"
        ),
        (true, false) => format!(
            "the points did not move, only the parameter estimates (largest change: {figures})"
        ),
    };
    Excitation {
        mass,
        first_moment,
        inertia,
        points,
        parameters_moved: parameters,
        points_moved: grasp,
        note,
    }
}

/// The team's allocation method: the one name when every agent has it, else each agent's in
/// order, joined by `/`.
fn allocator_names(names: &[&str]) -> String {
    match names.first() {
        Some(first) if names.iter().all(|n| n == first) => (*first).to_owned(),
        _ => names.join("/"),
    }
}

/// The summary of `outcome`.
pub fn summarise(scenario: &Scenario, plant: &str, outcome: &Outcome) -> Summary {
    let (estimates, team_estimate) = estimates(outcome);
    let (upper_margin, lower_margin) = margins(outcome);
    Summary {
        scenario: scenario.name.clone(),
        plant: plant.to_owned(),
        allocator: allocator_names(&outcome.allocators),
        sharing: scenario.controller.sharing.name().to_owned(),
        needs_communication: scenario.controller.sharing.needs_communication(),
        feedback: scenario.controller.feedback.name().to_owned(),
        duration: scenario.duration,
        ticks: outcome.ticks.len(),
        events: outcome.events.clone(),
        phases: phases(outcome, scenario.duration),
        estimates,
        team_estimate,
        saturation: saturation(outcome),
        hover: if scenario.analysis.oracle {
            hover(scenario).ok()
        } else {
            None
        },
        hover_load: if scenario.analysis.oracle {
            hover_load(scenario).ok().flatten()
        } else {
            None
        },
        reference: if scenario.analysis.oracle {
            along_reference(scenario, REFERENCE_STEP).ok()
        } else {
            None
        },
        upper_margin,
        lower_margin,
        excitation: excitation(outcome),
        truth: truth(scenario, outcome),
        final_state: final_state(scenario, outcome),
        gains: outcome
            .gains
            .iter()
            .enumerate()
            .map(|(agent, g)| AgentGains {
                agent,
                gamma_a: (0..10)
                    .map(|r| std::array::from_fn(|c| g.gamma_a[(r, c)]))
                    .collect(),
                gamma_d: std::array::from_fn(|r| std::array::from_fn(|c| g.gamma_d[(r, c)])),
            })
            .collect(),
    }
}
