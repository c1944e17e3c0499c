//! What a run writes: the trajectory CSV (one row per control tick), the summary JSON, the
//! saturation report (JSON and CSV) and, through [`crate::plot`], the SVG figures.
//!
//! Every file is written atomically (a temporary file renamed into place). All of it is a pure
//! function of the scenario, so two runs give byte-identical files; the wall time, which is not,
//! goes to `timing.json` alone.

use std::path::{Path, PathBuf};

use cotransport_alloc::saturation::{AXES, REALISED_RTOL, SaturationReport, write_atomic};
use cotransport_model::ParamVector;
use cotransport_model::inertia::unpack_inertia;
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::mission::{Outcome, Tick};
use crate::scenario::Scenario;
use crate::{SimError, plot};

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

/// The saturation verdict of the whole team.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaturationSummary {
    /// Whether every living agent's wrench was realised on every tick after the first
    /// [`TRANSIENT`] seconds (a start off the path may ask for more than the actuators have).
    pub feasible: bool,
    /// The verdict in words.
    pub verdict: String,
    /// Ticks on which some agent's wrench was not realised, of all ticks.
    pub unrealised_ticks: [usize; 2],
    /// Ticks after the first [`TRANSIENT`] seconds on which some wrench was not realised.
    pub unrealised_ticks_after_transient: usize,
    /// Of those, the ticks within [`EVENT_WINDOW`] after an event whose every shortfall was
    /// within [`EVENT_SHORTFALL`]: the event's transient.
    pub event_transient_ticks: usize,
    /// Largest relative shortfall after the first [`TRANSIENT`] seconds, and when (s).
    pub worst_shortfall_after_transient: [f64; 2],
    /// Largest unrealised force of any agent, N, and when.
    pub worst_force: [f64; 2],
    /// Largest unrealised torque of any agent, N m, and when.
    pub worst_torque: [f64; 2],
    /// Tolerance: a residual within this fraction of the demand counts as realised.
    pub tolerance: f64,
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

fn saturation(outcome: &Outcome) -> SaturationSummary {
    let short = |t: &Tick| t.agents.iter().any(|a| a.alive && !a.exact());
    let worst = |t: &Tick| {
        t.agents
            .iter()
            .filter(|a| a.alive)
            .map(|a| a.shortfall)
            .fold(0.0, f64::max)
    };
    let after_event = |t: &Tick| {
        outcome
            .events
            .iter()
            .any(|(at, _)| t.t >= *at - 1e-9 && t.t < *at + EVENT_WINDOW - 1e-9)
    };
    let total = outcome.ticks.iter().filter(|t| short(t)).count();
    let late: Vec<&Tick> = outcome
        .ticks
        .iter()
        .filter(|t| t.t >= TRANSIENT && short(t))
        .collect();
    let event_ticks = late
        .iter()
        .filter(|t| after_event(t) && worst(t) <= EVENT_SHORTFALL)
        .count();
    let beyond = late.len() - event_ticks;
    let worst_late = late
        .iter()
        .map(|t| [worst(t), t.t])
        .fold([0.0, 0.0], |a, b| if b[0] > a[0] { b } else { a });
    let mut worst_force = [0.0, 0.0];
    let mut worst_torque = [0.0, 0.0];
    for r in &outcome.saturation {
        for (axis, a) in r.axes.iter().enumerate() {
            let w = if axis < 3 {
                &mut worst_force
            } else {
                &mut worst_torque
            };
            if a.worst > w[0] {
                *w = [a.worst, a.worst_time];
            }
        }
    }
    let n = outcome.ticks.len();
    let start = total - late.len();
    let verdict = if total == 0 {
        "every agent's wrench was realised on every tick".to_owned()
    } else if late.is_empty() {
        format!(
            "feasible after the start: every wrench was realised after the first {TRANSIENT} s; \
             {total} ticks of the start's transient went short (worst {:.3} N at t = {:.2} s, \
             {:.3} N m at t = {:.2} s)",
            worst_force[0], worst_force[1], worst_torque[0], worst_torque[1]
        )
    } else if beyond == 0 {
        format!(
            "feasible: every wrench was realised after the first {TRANSIENT} s except on \
             {event_ticks} ticks within {EVENT_WINDOW} s after an event, each short by at most \
             {:.2} % of its demand (t = {:.2} s); {start} ticks of the start's transient went short",
            100.0 * worst_late[0],
            worst_late[1]
        )
    } else {
        let mut who: Vec<String> = Vec::new();
        for (i, r) in outcome.saturation.iter().enumerate() {
            if r.unrealised_ticks > 0 {
                who.push(format!(
                    "agent {i} on {} ticks ({:.1} %)",
                    r.unrealised_ticks,
                    100.0 * r.unrealised_ticks as f64 / r.ticks.max(1) as f64
                ));
            }
        }
        format!(
            "NOT FEASIBLE with these actuator limits: wrenches went unrealised on {total} of {n} \
             ticks ({} after the first {TRANSIENT} s): {}; worst shortfall {:.3} N at \
             t = {:.2} s and {:.3} N m at t = {:.2} s",
            late.len(),
            who.join(", "),
            worst_force[0],
            worst_force[1],
            worst_torque[0],
            worst_torque[1]
        )
    };
    SaturationSummary {
        feasible: beyond == 0,
        verdict,
        unrealised_ticks: [total, n],
        unrealised_ticks_after_transient: late.len(),
        event_transient_ticks: event_ticks,
        worst_shortfall_after_transient: worst_late,
        worst_force,
        worst_torque,
        tolerance: REALISED_RTOL,
    }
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

fn csv_error(e: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: "trajectory.csv".into(),
        reason: e.to_string(),
    }
}

/// The trajectory CSV, built row by row (so it can be formatted while the mission runs): one
/// row per control tick; columns in the header; units SI, angles rad, attitude as a unit
/// quaternion `q_w, q_x, q_y, q_z`; agent columns prefixed `a<i>_`; the last twelve columns are
/// the total realised wrench on the body about `P_s` in the world frame, then in the payload
/// frame. Numbers are written in their shortest round-trip form (ryu).
pub struct TrajectoryCsv {
    header: Vec<String>,
    bytes: Vec<u8>,
    row: Vec<f64>,
    buf: ryu::Buffer,
}

impl TrajectoryCsv {
    /// A writer for ticks shaped like `first` (its agents and their actuator counts), room
    /// reserved for `ticks` rows.
    pub fn new(first: &Tick, ticks: usize) -> Result<Self, SimError> {
        let mut header: Vec<String> = Vec::new();
        let xyz = |p: &str, header: &mut Vec<String>| {
            for c in ["x", "y", "z"] {
                header.push(format!("{p}_{c}"));
            }
        };
        header.push("t".into());
        xyz("p", &mut header);
        header.extend(["q_w", "q_x", "q_y", "q_z"].map(String::from));
        xyz("v", &mut header);
        xyz("w", &mut header);
        xyz("ref_p", &mut header);
        header.extend(["ref_q_w", "ref_q_x", "ref_q_y", "ref_q_z"].map(String::from));
        xyz("ref_v", &mut header);
        xyz("ref_w", &mut header);
        xyz("e_p", &mut header);
        xyz("e_r", &mut header);
        header.push("rotation_metric".into());
        for c in ["v_x", "v_y", "v_z", "w_x", "w_y", "w_z"] {
            header.push(format!("s_{c}"));
        }
        header.extend(["V", "V_kinetic", "V_parameters", "V_grasp"].map(String::from));
        for (i, a) in first.agents.iter().enumerate() {
            header.push(format!("a{i}_alive"));
            for p in PARAMETERS {
                header.push(format!("a{i}_{p}"));
            }
            xyz(&format!("a{i}_d"), &mut header);
            for kind in ["desired", "realised"] {
                for axis in AXES {
                    header.push(format!("a{i}_{kind}_{axis}"));
                }
            }
            for j in 0..a.commands.len() {
                header.push(format!("a{i}_u{j}"));
            }
        }
        for frame in ["world", "body"] {
            for axis in AXES {
                header.push(format!("total_{frame}_{axis}"));
            }
        }
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&header).map_err(csv_error)?;
        // The rows hold only finite numbers, which never need quoting: they go straight into
        // the buffer (csv's per-field quoting scan doubled the cost).
        let mut bytes = w.into_inner().map_err(csv_error)?;
        bytes.reserve(ticks * header.len() * 20);
        Ok(Self {
            row: Vec::with_capacity(header.len()),
            header,
            bytes,
            buf: ryu::Buffer::new(),
        })
    }

    /// Appends one tick's row; refuses a non-finite value or a tick of another shape.
    pub fn push(&mut self, tick: &Tick) -> Result<(), SimError> {
        let row = &mut self.row;
        row.clear();
        let quat = |r: &nalgebra::Rotation3<f64>| {
            let q = UnitQuaternion::from_rotation_matrix(r);
            [q.w, q.i, q.j, q.k]
        };
        let s = &tick.state;
        let r = &tick.reference;
        let e = &tick.tracking;
        row.push(tick.t);
        row.extend(s.position.iter());
        row.extend(quat(&s.rotation));
        row.extend(s.twist.iter());
        row.extend(r.position.iter());
        row.extend(quat(&r.rotation));
        row.extend(r.velocity.iter());
        row.extend(r.angular_velocity.iter());
        row.extend(e.position_error.iter());
        row.extend(e.attitude_error.iter());
        row.push(e.rotation_metric);
        row.extend(e.s.iter());
        let v = &tick.lyapunov;
        row.extend([v.value(), v.kinetic, v.parameters, v.grasp]);
        for a in &tick.agents {
            row.push(if a.alive { 1.0 } else { 0.0 });
            row.extend(a.estimates.a.iter());
            row.extend(a.estimates.d.iter());
            row.extend(a.desired.iter());
            row.extend(a.realised.iter());
            row.extend(a.commands.iter());
        }
        row.extend(tick.total_world.iter());
        row.extend(tick.total_body.iter());
        if row.len() != self.header.len() {
            return Err(csv_error(format!(
                "row at t = {} has {} fields for {} columns",
                tick.t,
                row.len(),
                self.header.len()
            )));
        }
        for (j, x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(csv_error(format!(
                    "{} is {x} at t = {}",
                    self.header[j], tick.t
                )));
            }
            if j > 0 {
                self.bytes.push(b',');
            }
            self.bytes
                .extend_from_slice(self.buf.format_finite(*x).as_bytes());
        }
        self.bytes.push(b'\n');
        Ok(())
    }

    /// The CSV text.
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}

/// The whole trajectory CSV of `outcome` (see [`TrajectoryCsv`]).
pub fn trajectory_csv(outcome: &Outcome) -> Result<Vec<u8>, SimError> {
    let Some(first) = outcome.ticks.first() else {
        return Err(csv_error("no ticks to write"));
    };
    let mut csv = TrajectoryCsv::new(first, outcome.ticks.len())?;
    for tick in &outcome.ticks {
        csv.push(tick)?;
    }
    Ok(csv.finish())
}

/// The team's saturation report as JSON: the verdict, then each agent's report.
pub fn saturation_json(summary: &SaturationSummary, reports: &[SaturationReport]) -> String {
    #[derive(Serialize)]
    struct Agent<'a> {
        agent: usize,
        #[serde(flatten)]
        report: &'a SaturationReport,
    }
    #[derive(Serialize)]
    struct Team<'a> {
        #[serde(flatten)]
        summary: &'a SaturationSummary,
        agents: Vec<Agent<'a>>,
    }
    let team = Team {
        summary,
        agents: reports
            .iter()
            .enumerate()
            .map(|(agent, report)| Agent { agent, report })
            .collect(),
    };
    serde_json::to_string_pretty(&team).unwrap_or_default() + "\n"
}

/// The team's saturation report as CSV: one row per agent and actuator, then one per agent and
/// wrench axis.
pub fn saturation_csv(reports: &[SaturationReport]) -> Result<String, SimError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut buf = ryu::Buffer::new();
    w.write_record([
        "agent",
        "actuator",
        "time_at_lower_s",
        "time_at_upper_s",
        "min_demand_fraction",
        "max_demand_fraction",
    ])
    .map_err(csv_error)?;
    for (i, r) in reports.iter().enumerate() {
        for a in &r.actuators {
            w.write_field(i.to_string()).map_err(csv_error)?;
            w.write_field(a.index.to_string()).map_err(csv_error)?;
            for x in [
                a.time_at_lower,
                a.time_at_upper,
                a.min_demand_fraction,
                a.max_demand_fraction,
            ] {
                w.write_field(buf.format(x)).map_err(csv_error)?;
            }
            w.write_record(None::<&[u8]>).map_err(csv_error)?;
        }
    }
    let mut text = String::from_utf8(w.into_inner().map_err(csv_error)?).map_err(csv_error)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["agent", "axis", "rms", "worst", "worst_time_s"])
        .map_err(csv_error)?;
    for (i, r) in reports.iter().enumerate() {
        for a in &r.axes {
            w.write_field(i.to_string()).map_err(csv_error)?;
            w.write_field(a.axis).map_err(csv_error)?;
            for x in [a.rms, a.worst, a.worst_time] {
                w.write_field(buf.format(x)).map_err(csv_error)?;
            }
            w.write_record(None::<&[u8]>).map_err(csv_error)?;
        }
    }
    text.push('\n');
    text.push_str(&String::from_utf8(w.into_inner().map_err(csv_error)?).map_err(csv_error)?);
    Ok(text)
}

/// The files of a run, in the order they are written.
pub const FILES: [&str; 11] = [
    "scenario.toml",
    "trajectory.csv",
    "summary.json",
    "saturation.json",
    "saturation.csv",
    "path.svg",
    "error.svg",
    "estimates.svg",
    "grasp.svg",
    "lyapunov.svg",
    "commands.svg",
];

/// Writes every deterministic output of a run ([`FILES`]) into `dir` (created if missing),
/// formatting the trajectory CSV on a second thread meanwhile unless `csv` already holds it.
/// Returns the paths written.
pub fn write(
    dir: &Path,
    scenario: &Scenario,
    summary: &Summary,
    outcome: &Outcome,
    csv: Option<Vec<u8>>,
) -> Result<Vec<PathBuf>, SimError> {
    let fail = |e: cotransport_alloc::AllocError| SimError::Invalid {
        field: "--out".into(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| SimError::Invalid {
        field: "--out".into(),
        reason: format!("{} cannot be created: {e}", dir.display()),
    })?;
    let (csv, files) = match csv {
        Some(csv) => (Ok(csv), other_files(scenario, summary, outcome)),
        None => std::thread::scope(|scope| {
            let csv = scope.spawn(|| trajectory_csv(outcome));
            let rest = other_files(scenario, summary, outcome);
            let csv = csv
                .join()
                .unwrap_or_else(|_| Err(csv_error("the CSV writer panicked")));
            (csv, rest)
        }),
    };
    let mut files = files?;
    files.insert(1, ("trajectory.csv", csv?));
    let mut written = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(name);
        write_atomic(&path, &bytes).map_err(fail)?;
        written.push(path);
    }
    Ok(written)
}

/// Every output but the trajectory CSV, in [`FILES`] order.
fn other_files(
    scenario: &Scenario,
    summary: &Summary,
    outcome: &Outcome,
) -> Result<Vec<(&'static str, Vec<u8>)>, SimError> {
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        ("scenario.toml", scenario.to_toml()?.into_bytes()),
        ("summary.json", json(summary)?.into_bytes()),
        (
            "saturation.json",
            saturation_json(&summary.saturation, &outcome.saturation).into_bytes(),
        ),
        (
            "saturation.csv",
            saturation_csv(&outcome.saturation)?.into_bytes(),
        ),
    ];
    for (name, svg) in plot::figures(scenario, outcome)? {
        files.push((name, svg.into_bytes()));
    }
    Ok(files)
}

/// Writes `timing.json` into `dir`; returns its path.
pub fn write_timing(dir: &Path, timing: &Timing) -> Result<PathBuf, SimError> {
    let path = dir.join("timing.json");
    write_atomic(&path, json(timing)?.as_bytes()).map_err(|e| SimError::Invalid {
        field: "--out".into(),
        reason: e.to_string(),
    })?;
    Ok(path)
}

/// Pretty JSON with a final newline.
fn json<T: Serialize>(value: &T) -> Result<String, SimError> {
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| SimError::Invalid {
            field: "summary".into(),
            reason: e.to_string(),
        })
}
