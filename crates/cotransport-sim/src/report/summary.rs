//! The summary of a run as data: tracking per phase, estimates against the truth, actuator
//! margins and the saturation verdict ([`super::saturation`]).

use cotransport_model::ParamVector;
use cotransport_model::inertia::unpack_inertia;
use nalgebra::Vector3;
use serde::Serialize;

use super::saturation::{SaturationSummary, saturation};
use crate::mission::{Outcome, Tick};
use crate::scenario::Scenario;

/// Names of the entries of the 10-vector `a`.
pub const PARAMETERS: [&str; 10] = [
    "m", "h_x", "h_y", "h_z", "J_xx", "J_xy", "J_xz", "J_yy", "J_yz", "J_zz",
];

/// The start's transient, s: shortfalls before it do not make a mission infeasible.
pub const TRANSIENT: f64 = 1.0;

/// After an event (an agent lost, say), s: shortfalls within this window that stay within
/// [`EVENT_SHORTFALL`] are reported as the event's transient, not as infeasibility.
pub const EVENT_WINDOW: f64 = 2.0;

/// Largest relative shortfall (`|Δw| / max(|w|, 1)`) an event's transient may have and the
/// mission still count as feasible.
pub const EVENT_SHORTFALL: f64 = 0.01;

/// Settled: `|p − p_d|` within this, m, ...
pub const SETTLE_POSITION: f64 = 0.01;
/// ... and `|e_R|` within this, rad, from then to the end of the phase.
pub const SETTLE_ATTITUDE: f64 = 0.01;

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
    /// `d̂_i` and the true `d_i`, m.
    pub grasp: [[f64; 3]; 2],
    /// `|d̂_i − d_i|`, m.
    pub grasp_error: f64,
}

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
    /// How the parameters are shared (`"equal"`, `"own-point"`).
    pub sharing: String,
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
    /// Smallest headroom below an upper bound.
    pub upper_margin: Option<Margin>,
    /// Smallest distance above a lower bound.
    pub lower_margin: Option<Margin>,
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
            attitude_rms: rms(ticks.iter().map(|t| t.tracking.attitude_error.norm())),
            attitude_final: last.tracking.attitude_error.norm(),
            rotation_metric_final: last.tracking.rotation_metric,
            lyapunov: [first.lyapunov.value(), last.lyapunov.value()],
            unrealised_ticks: ticks
                .iter()
                .filter(|t| t.agents.iter().any(|a| a.alive && !a.exact()))
                .count(),
            worst_shortfall,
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
                grasp: [e.d.into(), (*d).into()],
                grasp_error: (e.d - d).norm(),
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

/// The summary of `outcome`.
pub fn summarise(scenario: &Scenario, plant: &str, outcome: &Outcome) -> Summary {
    let (estimates, team_estimate) = estimates(outcome);
    let (upper_margin, lower_margin) = margins(outcome);
    Summary {
        scenario: scenario.name.clone(),
        plant: plant.to_owned(),
        allocator: scenario.allocation.method.name().to_owned(),
        sharing: scenario.controller.sharing.name().to_owned(),
        feedback: scenario.controller.feedback.name().to_owned(),
        duration: scenario.duration,
        ticks: outcome.ticks.len(),
        events: outcome.events.clone(),
        phases: phases(outcome, scenario.duration),
        estimates,
        team_estimate,
        saturation: saturation(outcome),
        upper_margin,
        lower_margin,
    }
}
