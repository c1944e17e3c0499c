//! Missions end to end (MODEL.md §6): the truth plant, scenarios with events, the closed loop of
//! controllers and allocators at their own rate, and the outputs a user reads.
//!
//! - [`plant`]: the [`Plant`] trait and our rigid-body plant (RKMK4 on SO(3));
//! - [`scenario`]: scenario files (TOML) and the built-in missions;
//! - [`mission`]: the closed loop, events and the per-tick record;
//! - [`output`]: trajectory CSV, summary JSON, saturation report, SVG plots.

pub mod mission;
pub mod mjcf;
#[cfg(feature = "mujoco")]
pub mod mujoco_plant;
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

    /// The field the error names.
    pub fn field(&self) -> &str {
        match self {
            Self::Invalid { field, .. } => field,
        }
    }

    /// Why.
    pub fn reason(&self) -> &str {
        match self {
            Self::Invalid { reason, .. } => reason,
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
    /// Every tick and the saturation reports, for callers that want the data without files.
    pub outcome: Outcome,
}

/// Files a failed run leaves in its output folder instead of the complete set.
pub const INCOMPLETE_FILES: [&str; 2] = ["error.json", "trajectory.incomplete.csv"];

/// Makes `dir` ready for a run: creates it, checks that it can be written, and removes the
/// outputs of an earlier run, so that a run that fails leaves nothing complete-looking.
fn prepare(dir: &std::path::Path) -> Result<(), SimError> {
    let field = "--out";
    std::fs::create_dir_all(dir).map_err(|e| {
        SimError::invalid(field, format!("{} cannot be created: {e}", dir.display()))
    })?;
    let probe = dir.join(".cotransport-write-check");
    std::fs::write(&probe, b"").map_err(|e| {
        SimError::invalid(field, format!("{} cannot be written: {e}", dir.display()))
    })?;
    let _ = std::fs::remove_file(&probe);
    for name in output::FILES
        .iter()
        .chain(&["timing.json"])
        .chain(&INCOMPLETE_FILES)
    {
        let path = dir.join(name);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| {
                SimError::invalid(field, format!("{} cannot be replaced: {e}", path.display()))
            })?;
        }
    }
    Ok(())
}

/// After a fault: the rows so far as `trajectory.incomplete.csv` and the reason as
/// `error.json`, so the partial outputs cannot pass for a complete run.
fn write_incomplete(dir: &std::path::Path, error: &SimError, csv: &[u8], ticks: usize) {
    #[derive(serde::Serialize)]
    struct Failure<'a> {
        complete: bool,
        error: String,
        ticks_completed: usize,
        files: &'a [&'a str],
    }
    let failure = Failure {
        complete: false,
        error: error.to_string(),
        ticks_completed: ticks,
        files: &INCOMPLETE_FILES,
    };
    let json = serde_json::to_string_pretty(&failure).unwrap_or_default() + "\n";
    // Best effort: the run's own error is what the caller reports.
    let _ =
        cotransport_alloc::saturation::write_atomic(&dir.join("trajectory.incomplete.csv"), csv);
    let _ = cotransport_alloc::saturation::write_atomic(&dir.join("error.json"), json.as_bytes());
}

/// Runs `scenario` on our rigid plant end to end and, if `out` is given, writes every output
/// there ([`output::write`]); the trajectory CSV is formatted on a second thread while the
/// mission runs. `progress(done, total)` is called every control tick.
///
/// The folder is checked and cleared of an earlier run's outputs first. If the run fails (a
/// non-finite state, an agent refusing its input), the folder holds only
/// [`INCOMPLETE_FILES`]: the rows computed so far and the error.
pub fn run(
    scenario: &Scenario,
    out: Option<&std::path::Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Run, SimError> {
    run_on(scenario, None, out, progress)
}

/// [`run`] on the plant `make_plant` builds (`None`: our rigid plant).
pub fn run_on(
    scenario: &Scenario,
    make_plant: Option<mission::PlantFactory<'_>>,
    out: Option<&std::path::Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Run, SimError> {
    let start = std::time::Instant::now();
    let mut mission = match make_plant {
        Some(f) => Mission::with_plant(scenario, f)?,
        None => Mission::new(scenario)?,
    };
    let plant = mission.plant().name().to_owned();
    let total = mission.total_ticks();
    let mut ticks = Vec::with_capacity(total);
    let csv = if let Some(dir) = out {
        prepare(dir)?;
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
                Err(SimError::invalid(
                    "trajectory.csv",
                    "the CSV writer panicked",
                ))
            });
            (csv, result)
        });
        if let Err(e) = result {
            write_incomplete(dir, &e, csv.as_deref().unwrap_or_default(), ticks.len());
            return Err(SimError::invalid(
                e.field(),
                format!(
                    "{}; the run stopped after {} of {total} ticks and {} holds only {}",
                    e.reason(),
                    ticks.len(),
                    dir.display(),
                    INCOMPLETE_FILES.join(" and ")
                ),
            ));
        }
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
        outcome,
    })
}
