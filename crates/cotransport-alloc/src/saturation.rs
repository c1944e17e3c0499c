//! Saturation accounting (docs/model.md §4–5): what the actuators could not deliver, tick by tick.
//!
//! The proof's `V̇ = −n sᵀKs` needs every agent's wrench realised exactly; with limits
//! `V̇ = −n sᵀKs + sᵀ Σ Δw_i`. This log keeps, per actuator, the time spent on each bound and the
//! largest demand (the unconstrained minimizer, as a fraction of the range measured from the
//! lower bound: outside `[0, 1]` means the actuator was asked for more than it has), and per
//! wrench axis the unrealised wrench (RMS and worst, with the time of the worst).

use std::path::Path;

use nalgebra::DVector;
use serde::Serialize;

use crate::files::write_atomic;
use crate::{AllocError, Allocation, AllocationProblem, BoundState};

/// A residual at most this fraction of the demanded wrench's norm (or, below 1 N or N m of
/// demand, this many N or N m) counts as realised: the QP's regularization `ε` leaves residuals
/// of order `ε` times the demand (measured: about 5e-7 N on the space tug at ε = 1e-6).
pub const REALISED_RTOL: f64 = 1e-5;

/// Whether `residual` is within [`REALISED_RTOL`] of the demanded wrench `desired`.
pub fn realised(residual: &nalgebra::Vector6<f64>, desired: &nalgebra::Vector6<f64>) -> bool {
    residual.norm() <= REALISED_RTOL * desired.norm().max(1.0)
}

/// Names of the wrench axes, in order.
pub const AXES: [&str; 6] = ["f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"];

/// How many degraded solves a report lists one by one.
pub const MAX_DEGRADED_LISTED: usize = 1000;

/// A solve that did not end [`crate::Status::Solved`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Degraded {
    /// Tick time, s.
    pub t: f64,
    /// How it ended.
    pub status: crate::Status,
}

/// Per-actuator figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActuatorSaturation {
    /// Actuator index in the vehicle.
    pub index: usize,
    /// Time on the lower bound, s.
    pub time_at_lower: f64,
    /// Time on the upper bound, s.
    pub time_at_upper: f64,
    /// Smallest demand as a fraction of the range (`< 0`: asked below the lower bound).
    pub min_demand_fraction: f64,
    /// Largest demand as a fraction of the range (`> 1`: asked above the upper bound).
    pub max_demand_fraction: f64,
}

/// Per-axis figures, N or N m.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisShortfall {
    /// Axis name (`f_x` … `tau_z`).
    pub axis: &'static str,
    /// RMS of the unrealised wrench over the recorded time.
    pub rms: f64,
    /// Largest magnitude of the unrealised wrench.
    pub worst: f64,
    /// When the worst occurred, s.
    pub worst_time: f64,
}

/// The saturation report of one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SaturationReport {
    /// Recorded ticks.
    pub ticks: usize,
    /// Recorded time, s.
    pub duration: f64,
    /// Ticks on which at least one actuator sat on a bound (for one-way thrusters, sitting at
    /// zero is their ordinary state: see `unrealised_ticks`).
    pub saturated_ticks: usize,
    /// Ticks on which the wrench was not realised (residual beyond [`REALISED_RTOL`]).
    pub unrealised_ticks: usize,
    /// Ticks on which the solver fell back or stopped early.
    pub degraded_ticks: usize,
    /// When and how each of those solves ended (the first [`MAX_DEGRADED_LISTED`]).
    pub degraded: Vec<Degraded>,
    /// Per actuator.
    pub actuators: Vec<ActuatorSaturation>,
    /// Per wrench axis.
    pub axes: Vec<AxisShortfall>,
}

/// Accumulates a [`SaturationReport`] tick by tick.
#[derive(Debug, Clone)]
pub struct SaturationLog {
    lower: DVector<f64>,
    upper: DVector<f64>,
    report: SaturationReport,
    sum_sq: [f64; 6],
}

impl SaturationLog {
    /// An empty log for the vehicle of `problem`.
    pub fn new(problem: &AllocationProblem) -> Self {
        let e = &problem.effectiveness;
        let k = e.len();
        Self {
            lower: e.lower.clone(),
            upper: e.upper.clone(),
            report: SaturationReport {
                ticks: 0,
                duration: 0.0,
                saturated_ticks: 0,
                unrealised_ticks: 0,
                degraded_ticks: 0,
                degraded: Vec::new(),
                actuators: (0..k)
                    .map(|index| ActuatorSaturation {
                        index,
                        time_at_lower: 0.0,
                        time_at_upper: 0.0,
                        min_demand_fraction: f64::INFINITY,
                        max_demand_fraction: f64::NEG_INFINITY,
                    })
                    .collect(),
                axes: AXES
                    .iter()
                    .map(|&axis| AxisShortfall {
                        axis,
                        rms: 0.0,
                        worst: 0.0,
                        worst_time: 0.0,
                    })
                    .collect(),
            },
            sum_sq: [0.0; 6],
        }
    }

    /// Records one tick at time `t` (s) lasting `dt` (s): the allocation and the unconstrained
    /// demand (from [`AllocationProblem::unconstrained`]).
    pub fn record(&mut self, t: f64, dt: f64, allocation: &Allocation, demand: &DVector<f64>) {
        let r = &mut self.report;
        r.ticks += 1;
        r.duration += dt;
        r.saturated_ticks += usize::from(allocation.bounds.iter().any(|b| *b != BoundState::Free));
        let desired = allocation.realised + allocation.residual;
        r.unrealised_ticks += usize::from(!realised(&allocation.residual, &desired));
        if allocation.status != crate::Status::Solved {
            r.degraded_ticks += 1;
            if r.degraded.len() < MAX_DEGRADED_LISTED {
                r.degraded.push(Degraded {
                    t,
                    status: allocation.status.clone(),
                });
            }
        }
        for (a, (state, d)) in r
            .actuators
            .iter_mut()
            .zip(allocation.bounds.iter().zip(demand.iter()))
        {
            match state {
                BoundState::Lower => a.time_at_lower += dt,
                BoundState::Upper => a.time_at_upper += dt,
                BoundState::Free => {}
            }
            let f = (d - self.lower[a.index]) / (self.upper[a.index] - self.lower[a.index]);
            a.min_demand_fraction = a.min_demand_fraction.min(f);
            a.max_demand_fraction = a.max_demand_fraction.max(f);
        }
        for (i, axis) in r.axes.iter_mut().enumerate() {
            let v = allocation.residual[i];
            self.sum_sq[i] += v * v * dt;
            if v.abs() > axis.worst {
                axis.worst = v.abs();
                axis.worst_time = t;
            }
        }
    }

    /// The report so far.
    pub fn report(&self) -> SaturationReport {
        let mut r = self.report.clone();
        for (axis, sq) in r.axes.iter_mut().zip(self.sum_sq) {
            axis.rms = if r.duration > 0.0 {
                (sq / r.duration).sqrt()
            } else {
                0.0
            };
        }
        r
    }
}

impl SaturationReport {
    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The per-actuator table as CSV (one row per actuator), then the per-axis table.
    pub fn to_csv(&self) -> Result<String, AllocError> {
        let err = |e: csv::Error| AllocError::Invalid {
            field: "report".into(),
            reason: e.to_string(),
        };
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "actuator",
            "time_at_lower_s",
            "time_at_upper_s",
            "min_demand_fraction",
            "max_demand_fraction",
        ])
        .map_err(err)?;
        for a in &self.actuators {
            w.write_record([
                a.index.to_string(),
                a.time_at_lower.to_string(),
                a.time_at_upper.to_string(),
                a.min_demand_fraction.to_string(),
                a.max_demand_fraction.to_string(),
            ])
            .map_err(err)?;
        }
        let mut text = String::from_utf8(w.into_inner().map_err(|e| err(e.into_error().into()))?)
            .unwrap_or_default();
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(["axis", "rms", "worst", "worst_time_s"])
            .map_err(err)?;
        for a in &self.axes {
            w.write_record([
                a.axis.to_string(),
                a.rms.to_string(),
                a.worst.to_string(),
                a.worst_time.to_string(),
            ])
            .map_err(err)?;
        }
        text.push('\n');
        text.push_str(
            &String::from_utf8(w.into_inner().map_err(|e| err(e.into_error().into()))?)
                .unwrap_or_default(),
        );
        Ok(text)
    }

    /// Writes `saturation.json` and `saturation.csv` into `dir`, each atomically (a temporary
    /// file renamed into place), so a failure never leaves a truncated report.
    pub fn write(&self, dir: &Path) -> Result<(), AllocError> {
        write_atomic(&dir.join("saturation.json"), self.to_json().as_bytes())?;
        write_atomic(&dir.join("saturation.csv"), self.to_csv()?.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActiveSet, Allocator, Weights, presets};
    use nalgebra::Vector6;

    fn problem() -> AllocationProblem {
        AllocationProblem::new(
            presets::hexarotor().effectiveness().unwrap(),
            &Weights::default(),
        )
        .unwrap()
    }

    /// A fallback is counted and listed with its tick's time.
    #[test]
    fn lists_degraded_solves_with_their_time() {
        let p = problem();
        let mut a = ActiveSet::new(p.clone()).unwrap();
        let mut log = SaturationLog::new(&p);
        let w = Vector6::new(0.0, 0.0, 150.0, 0.0, 0.0, 0.0);
        let mut r = a.allocate(&w).unwrap();
        log.record(0.0, 0.01, &r, &p.unconstrained(&w));
        r.status = crate::Status::FellBack("NumericalError".into());
        log.record(0.01, 0.01, &r, &p.unconstrained(&w));
        let rep = log.report();
        assert_eq!(rep.degraded_ticks, 1);
        assert_eq!(
            rep.degraded,
            vec![Degraded {
                t: 0.01,
                status: crate::Status::FellBack("NumericalError".into())
            }]
        );
        assert_eq!(rep.unrealised_ticks, 0);
    }

    #[test]
    fn accounts_time_on_bounds_and_unrealised_wrench() {
        let p = problem();
        let mut a = ActiveSet::new(p.clone()).unwrap();
        let mut log = SaturationLog::new(&p);
        let ok = Vector6::new(0.0, 0.0, 150.0, 0.0, 0.0, 0.0);
        let too_much = Vector6::new(0.0, 0.0, 150.0, 200.0, 0.0, 0.0);
        for (i, w) in [ok, ok, too_much, ok].iter().enumerate() {
            let r = a.allocate(w).unwrap();
            log.record(i as f64 * 0.01, 0.01, &r, &p.unconstrained(w));
        }
        let rep = log.report();
        assert_eq!(
            (rep.ticks, rep.saturated_ticks, rep.degraded_ticks),
            (4, 1, 0)
        );
        assert!((rep.duration - 0.04).abs() < 1e-15);
        let on_bound: f64 = rep
            .actuators
            .iter()
            .map(|a| a.time_at_lower + a.time_at_upper)
            .sum();
        assert!(on_bound >= 0.01 - 1e-15);
        let tau_x = &rep.axes[3];
        assert_eq!(tau_x.worst_time, 0.02);
        // one tick of four carries the whole shortfall: RMS = worst / 2
        assert!(
            (tau_x.rms - tau_x.worst / 2.0).abs() <= 1e-9 * tau_x.worst,
            "{tau_x:?}"
        );
        assert!(
            rep.actuators
                .iter()
                .any(|a| a.max_demand_fraction > 1.0 || a.min_demand_fraction < 0.0)
        );
        let csv = rep.to_csv().unwrap();
        assert!(csv.starts_with("actuator,time_at_lower_s"));
        assert_eq!(csv.lines().filter(|l| l.starts_with("tau_x,")).count(), 1);
        let json: serde_json::Value = serde_json::from_str(&rep.to_json()).unwrap();
        assert_eq!(json["ticks"], 4);
    }

    #[test]
    fn writes_both_files_atomically_or_names_the_failure() {
        let dir =
            std::env::temp_dir().join(format!("cotransport-saturation-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let rep = SaturationLog::new(&problem()).report();
        rep.write(&dir).unwrap();
        assert!(dir.join("saturation.json").exists() && dir.join("saturation.csv").exists());
        assert!(!dir.join("saturation.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
        let e = rep.write(&dir.join("missing")).unwrap_err();
        assert!(e.to_string().contains("cannot be written"), "{e}");
    }
}
