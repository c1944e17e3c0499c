//! The team's saturation verdict and report: which wrenches the actuators could not deliver,
//! when and by how much, as data ([`SaturationSummary`]) and as JSON and CSV text.

use cotransport_alloc::saturation::{REALISED_RTOL, SaturationReport};
use cotransport_model::dynamics::{angular, linear};
use serde::Serialize;

use crate::error::SimError;
use crate::mission::{Outcome, Tick};

/// The start's transient, s: shortfalls before it do not make a mission infeasible.
pub const TRANSIENT: f64 = 1.0;

/// After an event (an agent lost, say), s: shortfalls within this window that stay within
/// [`EVENT_SHORTFALL`] are reported as the event's transient, not as infeasibility.
pub const EVENT_WINDOW: f64 = 2.0;

/// Largest relative shortfall (`|Δw| / max(|w|, 1)`) an event's transient may have and the
/// mission still count as feasible.
pub const EVENT_SHORTFALL: f64 = 0.01;

/// After an event, s: ticks short because of the split within this window are counted apart
/// ([`ShortCause::split_ticks_beyond_grace`] counts the others).
pub const SPLIT_GRACE: f64 = 0.5;

/// Why the short ticks were short, by the team oracle ([`crate::oracle`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShortCause {
    /// Ticks on which no split of the living actuators could have realised the team's total
    /// demand (short by physics): all ticks, and after the first [`TRANSIENT`] seconds.
    pub physics_ticks: [usize; 2],
    /// Ticks on which some agent's wrench went unrealised though a split of the team's total
    /// existed (short because of the split): all ticks, and after the first [`TRANSIENT`]
    /// seconds.
    pub split_ticks: [usize; 2],
    /// Of the split's ticks after the first [`TRANSIENT`] seconds, those more than
    /// [`SPLIT_GRACE`] after every event.
    pub split_ticks_beyond_grace: usize,
    /// Largest team shortfall (the least over every split, `|ΔW| / max(|W*|, 1)`) after the
    /// first [`TRANSIENT`] seconds, and when (s).
    pub worst_team_shortfall_after_transient: [f64; 2],
}

/// How a tick went, by its agents and the team oracle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickCause {
    /// Every living agent's wrench was realised.
    Realised,
    /// Some agent went short, and the oracle is off.
    Short,
    /// Some agent went short, though a split of the team's total existed.
    Split,
    /// No split of the living actuators could realise the team's total.
    Physics,
}

/// The cause of `tick`'s shortfall, if any.
pub fn cause(tick: &Tick) -> TickCause {
    // Every agent realised: their own split realised the team's total, whatever round-off the
    // oracle's relative test sees in a total much smaller than its parts.
    if !tick.agents.iter().any(|a| a.alive && !a.exact()) {
        return TickCause::Realised;
    }
    match &tick.team {
        None => TickCause::Short,
        Some(team) if team.short => TickCause::Physics,
        Some(_) => TickCause::Split,
    }
}

fn csv_error(e: impl std::fmt::Display) -> SimError {
    SimError::invalid("saturation.csv", e.to_string())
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
    /// Why the short ticks were short, by the team oracle (`None` when it was off).
    pub cause: Option<ShortCause>,
}

fn short_cause(outcome: &Outcome) -> Option<ShortCause> {
    if outcome.ticks.iter().any(|t| t.team.is_none()) {
        return None;
    }
    let mut c = ShortCause {
        physics_ticks: [0, 0],
        split_ticks: [0, 0],
        split_ticks_beyond_grace: 0,
        worst_team_shortfall_after_transient: [0.0, 0.0],
    };
    for t in &outcome.ticks {
        let late = t.t >= TRANSIENT;
        let team = t.team.as_ref().map_or(0.0, |x| x.shortfall);
        if late && team > c.worst_team_shortfall_after_transient[0] {
            c.worst_team_shortfall_after_transient = [team, t.t];
        }
        let counts = match cause(t) {
            TickCause::Physics => &mut c.physics_ticks,
            TickCause::Split => {
                let graced = outcome
                    .events
                    .iter()
                    .any(|(at, _)| t.t >= *at - 1e-9 && t.t < *at + SPLIT_GRACE - 1e-9);
                if late && !graced {
                    c.split_ticks_beyond_grace += 1;
                }
                &mut c.split_ticks
            }
            TickCause::Realised | TickCause::Short => continue,
        };
        counts[0] += 1;
        if late {
            counts[1] += 1;
        }
    }
    Some(c)
}

/// The oracle's sentence for the verdict: how many of the short ticks physics forced.
fn cause_sentence(c: &ShortCause) -> String {
    let [physics, split] = [c.physics_ticks[0], c.split_ticks[0]];
    if physics + split == 0 {
        return String::new();
    }
    let after = |late: usize| {
        if late == 0 {
            format!("all within the first {TRANSIENT} s")
        } else {
            format!("{late} after the first {TRANSIENT} s")
        }
    };
    let physics_part = if physics == 0 {
        "none was short by physics (a split of the team's total existed on every one)".to_owned()
    } else {
        let worst = if c.physics_ticks[1] == 0 {
            String::new()
        } else {
            format!(
                ", worst team shortfall {:.2} % at t = {:.2} s",
                100.0 * c.worst_team_shortfall_after_transient[0],
                c.worst_team_shortfall_after_transient[1]
            )
        };
        format!(
            "{physics} {} short by physics (no split of the living actuators could realise the \
             team's total; {}{worst})",
            if physics == 1 { "was" } else { "were" },
            after(c.physics_ticks[1]),
        )
    };
    let split_part = if split == 0 {
        String::new()
    } else {
        format!(
            "; {split} {} short because of the split (the team could have realised its total, \
             an agent could not; {}, {} of them more than {SPLIT_GRACE} s after an event)",
            if split == 1 { "was" } else { "were" },
            after(c.split_ticks[1]),
            c.split_ticks_beyond_grace
        )
    };
    format!(
        ". Of the {} short ticks, {physics_part}{split_part}",
        physics + split
    )
}

pub(crate) fn saturation(outcome: &Outcome) -> SaturationSummary {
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
    // Short ticks but no agent's own allocation short: the shortfall is the team's joint
    // allocation's (the centralized baseline), measured by the oracle's residual for the same
    // demand, about P_s.
    let joint = total > 0 && outcome.saturation.iter().all(|r| r.unrealised_ticks == 0);
    if joint {
        for t in outcome.ticks.iter().filter(|t| short(t)) {
            if let Some(c) = &t.team {
                let (f, tau) = (linear(&c.residual).norm(), angular(&c.residual).norm());
                if f > worst_force[0] {
                    worst_force = [f, t.t];
                }
                if tau > worst_torque[0] {
                    worst_torque = [tau, t.t];
                }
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
        if joint {
            who.push(format!(
                "the team's joint allocation on {total} ticks (its residual about P_s)"
            ));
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
    let cause = short_cause(outcome);
    let verdict = match &cause {
        Some(c) => verdict + &cause_sentence(c),
        None => verdict,
    };
    SaturationSummary {
        feasible: beyond == 0,
        verdict,
        cause,
        unrealised_ticks: [total, n],
        unrealised_ticks_after_transient: late.len(),
        event_transient_ticks: event_ticks,
        worst_shortfall_after_transient: worst_late,
        worst_force,
        worst_torque,
        tolerance: REALISED_RTOL,
    }
}

/// The team's saturation report as JSON: the verdict, then each agent's report.
pub fn json(summary: &SaturationSummary, reports: &[SaturationReport]) -> String {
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
pub fn csv(reports: &[SaturationReport]) -> Result<String, SimError> {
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
