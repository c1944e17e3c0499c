//! One run of a sweep → one [`Row`]: its parameters, its status by the sweep's criterion, and
//! what its summary says. A run that is refused or fails on the way is a row with its error.

use std::time::Instant;

use cotransport_sim::component::AllocatorFactory;
use cotransport_sim::oracle::{self, REFERENCE_STEP};
use cotransport_sim::{SimError, Summary};
use serde::{Deserialize, Serialize};

use crate::param::Param;
use crate::spec::{Held, Sweep};

/// What became of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// It finished and meets the sweep's criterion ([`Held`]).
    Held,
    /// It finished and misses the criterion.
    Lost,
    /// It stopped on the way (a non-finite state, an agent refusing its input).
    Diverged,
    /// Its scenario was refused before it ran (a drawn value out of range, say).
    Refused,
    /// Never flown: no split of the living actuators can hold the composite still, at the
    /// start or after a scheduled agent loss (the team oracle's hover test,
    /// [`cotransport_sim::oracle::hover`]), or realise the wrench the reference itself needs at
    /// some instant ([`cotransport_sim::oracle::along_reference`]): physics, not the law. (A
    /// reference no controller follows exactly may still end within a loose criterion.)
    Uncarriable,
}

impl Status {
    /// `held`, `lost`, `diverged`, `refused`, `uncarriable`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Held => "held",
            Self::Lost => "lost",
            Self::Diverged => "diverged",
            Self::Refused => "refused",
            Self::Uncarriable => "uncarriable",
        }
    }
}

/// What a finished run's summary says, in SI units. "start" is the first phase (up to the
/// first event), "end" the last one (from the last event to the end of the mission); with no
/// events they are the same phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Whether the saturation verdict is feasible.
    pub feasible: bool,
    /// Phases (1 + events that happened).
    pub phases: u64,
    /// Control ticks.
    pub ticks: u64,
    /// Ticks on which some living agent's wrench was not realised, all ticks.
    pub ticks_short_total: u64,
    /// The same after the start's first second.
    pub ticks_short: u64,
    /// Largest relative shortfall `|Δw| / max(|w|, 1)` after the first second.
    pub worst_shortfall: f64,
    /// Largest unrealised force of any agent, N.
    pub worst_force_n: f64,
    /// Largest unrealised torque of any agent, N m.
    pub worst_torque_nm: f64,
    /// Ticks after the first second on which no split of the living actuators could realise
    /// the team's total demand (short by physics); `None` without the oracle.
    pub ticks_short_physics: Option<u64>,
    /// Ticks after the first second on which some agent went short though a split of the
    /// team's total existed (short because of the split); `None` without the oracle.
    pub ticks_short_split: Option<u64>,
    /// Of those, the ticks more than 0.5 s after every event; `None` without the oracle.
    pub ticks_short_split_late: Option<u64>,
    /// Largest team shortfall (the least over every split) after the first second; `None`
    /// without the oracle.
    pub worst_team_shortfall: Option<f64>,
    /// RMS `|p − p_d|` over the start phase, m.
    pub start_position_rms_m: f64,
    /// `|p − p_d|` at the end of the start phase, m.
    pub start_position_final_m: f64,
    /// RMS `|e_R|` over the start phase, rad.
    pub start_attitude_rms_rad: f64,
    /// `|e_R|` at the end of the start phase, rad.
    pub start_attitude_final_rad: f64,
    /// When the end phase starts, s.
    pub end_from_s: f64,
    /// RMS `|p − p_d|` over the end phase, m.
    pub end_position_rms_m: f64,
    /// `|p − p_d|` at the end of the mission, m.
    pub end_position_final_m: f64,
    /// RMS `|e_R|` over the end phase, rad.
    pub end_attitude_rms_rad: f64,
    /// `|e_R|` at the end of the mission, rad.
    pub end_attitude_final_rad: f64,
    /// Largest `|p − p_d|` over the second half of the end phase, m.
    pub end_position_max_late_m: f64,
    /// Largest `|p − p_d|` over the end phase, m (after a loss: the peak error it caused).
    pub end_position_max_m: f64,
    /// Largest `|p − p_d|` from 2 s into the end phase to its end, m.
    pub end_position_max_after_2s_m: f64,
    /// Seconds into the end phase after which `|p − p_d| ≤ 1 cm` and `|e_R| ≤ 10 mrad` hold to
    /// the end; `None` if they never do.
    pub end_settle_s: Option<f64>,
    /// `Σ m̂_i` over the agents alive at the end, kg.
    pub mass_sum_kg: f64,
    /// `Σ m̂_i − m`, kg (m: the true composite mass).
    pub mass_error_kg: f64,
    /// `V` at the end, J.
    pub final_v_j: f64,
}

impl Metrics {
    /// From a finished run's summary; `None` if it has no phases (no ticks).
    pub fn from_summary(s: &Summary) -> Option<Self> {
        let (start, end) = (s.phases.first()?, s.phases.last()?);
        let sat = &s.saturation;
        let (mass_sum, mass_truth) = s
            .team_estimate
            .first()
            .map_or((f64::NAN, f64::NAN), |(_, e, t)| (*e, *t));
        Some(Self {
            feasible: sat.feasible,
            phases: s.phases.len() as u64,
            ticks: s.ticks as u64,
            ticks_short_total: sat.unrealised_ticks[0] as u64,
            ticks_short: sat.unrealised_ticks_after_transient as u64,
            worst_shortfall: sat.worst_shortfall_after_transient[0],
            worst_force_n: sat.worst_force[0],
            worst_torque_nm: sat.worst_torque[0],
            ticks_short_physics: sat.cause.as_ref().map(|c| c.physics_ticks[1] as u64),
            ticks_short_split: sat.cause.as_ref().map(|c| c.split_ticks[1] as u64),
            ticks_short_split_late: sat
                .cause
                .as_ref()
                .map(|c| c.split_ticks_beyond_grace as u64),
            worst_team_shortfall: sat
                .cause
                .as_ref()
                .map(|c| c.worst_team_shortfall_after_transient[0]),
            start_position_rms_m: start.position_rms,
            start_position_final_m: start.position_final,
            start_attitude_rms_rad: start.attitude_rms,
            start_attitude_final_rad: start.attitude_final,
            end_from_s: end.from,
            end_position_rms_m: end.position_rms,
            end_position_final_m: end.position_final,
            end_attitude_rms_rad: end.attitude_rms,
            end_attitude_final_rad: end.attitude_final,
            end_position_max_late_m: end.position_max_late,
            end_position_max_m: end.position_max,
            end_position_max_after_2s_m: end.position_max_after_recovery,
            end_settle_s: end.settle_time,
            mass_sum_kg: mass_sum,
            mass_error_kg: mass_sum - mass_truth,
            final_v_j: end.lyapunov[1],
        })
    }

    /// Whether these metrics meet `held`.
    pub fn holds(&self, held: &Held) -> bool {
        self.end_position_final_m <= held.position
            && self.end_attitude_final_rad <= held.attitude
            && (self.feasible || !held.feasible)
    }
}

/// One run's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The run's index, 0-based.
    pub run: u64,
    /// One value per `vary` entry.
    pub parameters: Vec<Param>,
    /// What became of it.
    pub status: Status,
    /// The summary's figures; `None` for a run that did not finish.
    pub metrics: Option<Metrics>,
    /// Why it was refused or stopped.
    pub error: Option<String>,
    /// Wall time of the run, s (not deterministic: kept out of the tables, written to
    /// `timing.csv`).
    pub wall_s: f64,
}

impl Row {
    /// Whether the run held the payload.
    pub fn held(&self) -> bool {
        self.status == Status::Held
    }
}

/// Why no controller could fly `scenario`, or `None` if the team oracle finds it carriable: the
/// hover test (can the team, and the survivors of each loss, hold the composite still) and then
/// the reference test (can the agents alive at each instant realise the wrench the reference
/// itself needs, every [`REFERENCE_STEP`] s).
fn carriable(scenario: &cotransport_sim::Scenario) -> Result<Option<String>, SimError> {
    let h = oracle::hover(scenario)?;
    if !h.carriable {
        return Ok(Some(format!(
            "uncarriable: the team's least relative shortfall at hover is {:.4}{}",
            h.shortfall,
            h.short_after
                .map(|t| format!(" (after the loss at {t} s)"))
                .unwrap_or_default()
        )));
    }
    let r = oracle::along_reference(scenario, REFERENCE_STEP)?;
    Ok((!r.carriable).then(|| {
        format!(
            "uncarriable: the reference needs more than the living actuators give; least \
             relative shortfall {:.4} at t = {:.2} s",
            r.shortfall, r.worst_at
        )
    }))
}

/// Runs run `index` of `sweep` (no files) and returns its row. Never fails: a scenario the
/// overrides make invalid is a `refused` row, one the team oracle says no split could hold or
/// keep on its reference an `uncarriable` one (not flown), a mission that stops on the way a
/// `diverged` one, each with its error; a panic inside the mission is caught and reported as
/// `diverged` too.
pub fn run_one(sweep: &Sweep, index: usize) -> Row {
    run_one_with(sweep, index, None)
}

/// A caller's allocation method for every run of a sweep, in place of each scenario's
/// `[allocation] method` ([`crate::execute::execute_with`]).
#[derive(Clone, Copy)]
pub struct Method<'a> {
    /// Its name: [`cotransport_alloc::Allocator::name`] of every allocator `factory` builds.
    /// The journal, `sweep.json` and `summary.md` record it; a run whose allocators are named
    /// otherwise is a `refused` row saying so.
    pub name: &'a str,
    /// Builds agent `i`'s allocator of each run from its allocation problem (called from the
    /// worker threads, hence `Sync`).
    pub factory: AllocatorFactory<'a>,
}

/// [`run_one`] with every agent's allocator built by `method` (`None`: the scenario's).
pub fn run_one_with(sweep: &Sweep, index: usize, method: Option<Method<'_>>) -> Row {
    let start = Instant::now();
    let (parameters, scenario) = match sweep.parameters_and_scenario(index) {
        Ok(both) => both,
        Err(e) => (Vec::new(), Err(e)),
    };
    let row = |status, metrics, error| Row {
        run: index as u64,
        parameters: parameters.clone(),
        status,
        metrics,
        error,
        wall_s: start.elapsed().as_secs_f64(),
    };
    let scenario = match scenario {
        Ok(s) => s,
        Err(e) => return row(Status::Refused, None, Some(e.to_string())),
    };
    match carriable(&scenario) {
        Ok(None) => {}
        Ok(Some(why)) => return row(Status::Uncarriable, None, Some(why)),
        Err(e) => return row(Status::Refused, None, Some(e.to_string())),
    }
    // A caller's factory that panics is caught like a mission that does; nothing it holds is
    // used after.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        cotransport_sim::run_with(
            &scenario,
            None,
            method.map(|m| m.factory),
            None,
            &mut |_, _| {},
        )
    }));
    match result {
        Ok(Ok(run)) if method.is_some_and(|m| m.name != run.summary.allocator) => row(
            Status::Refused,
            None,
            Some(format!(
                "allocator: the factory built {:?}, not the {:?} the sweep was given",
                run.summary.allocator,
                method.map_or("", |m| m.name)
            )),
        ),
        Ok(Ok(run)) => match Metrics::from_summary(&run.summary) {
            Some(m) => {
                let status = if m.holds(&sweep.file().held) {
                    Status::Held
                } else {
                    Status::Lost
                };
                row(status, Some(m), None)
            }
            None => row(
                Status::Diverged,
                None,
                Some("the run produced no ticks".to_owned()),
            ),
        },
        Ok(Err(e)) => row(Status::Diverged, None, Some(e.to_string())),
        Err(_) => row(
            Status::Diverged,
            None,
            Some("the mission panicked".to_owned()),
        ),
    }
}
