//! Missions end to end (MODEL.md §6): the truth plant, scenarios with events, the closed loop of
//! controllers and allocators at their own rate, and the outputs a user reads.
//!
//! - [`plant`]: the [`Plant`] trait and our rigid-body plant (RKMK4 on SO(3));
//! - [`scenario`]: scenario files (TOML) and the built-in missions;
//! - [`mission`]: the closed loop, events and the per-tick record;
//! - [`output`]: trajectory CSV, summary JSON, saturation report, SVG plots.

pub mod mission;
pub mod output;
pub mod plant;
pub mod plot;
pub mod scenario;

pub use mission::{AgentTick, Mission, Outcome, Tick};
pub use output::{Summary, Timing};
pub use plant::{Mount, Plant, RigidPlant};
pub use scenario::{AgentSpec, Event, EventKind, Scenario};

/// Errors from setting up or running a mission.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A field has a bad value; `field` is its path (`agents[2].vehicle`).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl SimError {
    /// An [`SimError::Invalid`] for `field`.
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// A finished run: its summary, wall time, and the files written.
#[derive(Debug, Clone)]
pub struct Run {
    /// The summary (also in `summary.json`).
    pub summary: Summary,
    /// Wall time (also in `timing.json`).
    pub timing: Timing,
    /// The files written, if an output folder was given.
    pub files: Vec<std::path::PathBuf>,
}

/// Runs `scenario` on our rigid plant end to end and, if `out` is given, writes every output
/// there ([`output::write`]); the trajectory CSV is formatted on a second thread while the
/// mission runs. `progress(done, total)` is called every control tick.
pub fn run(
    scenario: &Scenario,
    out: Option<&std::path::Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Run, SimError> {
    let start = std::time::Instant::now();
    let mut mission = Mission::new(scenario)?;
    let plant = mission.plant().name().to_owned();
    let total = mission.total_ticks();
    let mut ticks = Vec::with_capacity(total);
    let csv = if out.is_some() {
        let (send, receive) = std::sync::mpsc::channel::<Tick>();
        let (csv, result) = std::thread::scope(|scope| {
            let writer = scope.spawn(move || -> Result<Vec<u8>, SimError> {
                let Ok(first) = receive.recv() else {
                    return Ok(Vec::new());
                };
                let mut csv = output::TrajectoryCsv::new(&first, total)?;
                csv.push(&first)?;
                for tick in receive {
                    csv.push(&tick)?;
                }
                Ok(csv.finish())
            });
            let result = (|| {
                while !mission.finished() {
                    let tick = mission.step()?;
                    // A send fails only if the writer stopped on an error, reported below.
                    let _ = send.send(tick.clone());
                    ticks.push(tick);
                    progress(ticks.len(), total);
                }
                Ok::<(), SimError>(())
            })();
            drop(send);
            let csv = writer.join().unwrap_or_else(|_| {
                Err(SimError::Invalid {
                    field: "trajectory.csv".into(),
                    reason: "the CSV writer panicked".into(),
                })
            });
            (csv, result)
        });
        result?;
        Some(csv?)
    } else {
        while !mission.finished() {
            ticks.push(mission.step()?);
            progress(ticks.len(), total);
        }
        None
    };
    let outcome = mission.finish(ticks);
    let summary = output::summarise(scenario, &plant, &outcome);
    let timing = |start: std::time::Instant| {
        let wall = start.elapsed().as_secs_f64();
        Timing {
            wall,
            real_time_factor: scenario.duration / wall.max(1e-12),
        }
    };
    let mut files = Vec::new();
    if let Some(dir) = out {
        files = output::write(dir, scenario, &summary, &outcome, csv)?;
        files.push(output::write_timing(dir, &timing(start))?);
    }
    Ok(Run {
        summary,
        timing: timing(start),
        files,
    })
}
