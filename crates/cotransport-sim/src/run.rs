//! Running a scenario end to end: the mission, its report as data, and (if asked) its files.

use crate::error::SimError;
use crate::mission::{self, Mission, Outcome, Tick};
use crate::report::files::{prepare, write_incomplete};
use crate::report::{self, Summary, Timing};
use crate::scenario::Scenario;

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

/// Runs `scenario` on our rigid plant end to end and, if `out` is given, writes every output
/// there ([`report::files::write`]); the trajectory CSV is formatted on a second thread while the
/// mission runs. `progress(done, total)` is called every control tick.
///
/// The folder is checked and cleared of an earlier run's outputs first. If the run fails (a
/// non-finite state, an agent refusing its input), the folder holds only
/// [`INCOMPLETE_FILES`](crate::report::files::INCOMPLETE_FILES): the rows computed so far and
/// the error (the error alone if it stopped before its first row).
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
    run_with(scenario, make_plant, None, out, progress)
}

/// [`run_on`] with each agent's allocator built by `allocators` (agent index, its allocation
/// problem) instead of by the scenario's `[allocation] method` (`None`: the scenario's). The
/// summary and the printout name the allocators' methods.
pub fn run_with(
    scenario: &Scenario,
    make_plant: Option<mission::PlantFactory<'_>>,
    allocators: Option<crate::component::AllocatorFactory<'_>>,
    out: Option<&std::path::Path>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Run, SimError> {
    let start = std::time::Instant::now();
    let mut mission = Mission::with_options(scenario, make_plant, allocators)?;
    let plant = mission.plant().name().to_owned();
    let total = mission.total_ticks();
    let units = mission.command_units().to_vec();
    let mut ticks = Vec::with_capacity(total);
    let csv = if let Some(dir) = out {
        prepare(dir)?;
        let (send, receive) = std::sync::mpsc::channel::<Tick>();
        let (csv, result) = std::thread::scope(|scope| {
            let writer = scope.spawn(move || -> Result<Vec<u8>, SimError> {
                let Ok(first) = receive.recv() else {
                    return Ok(Vec::new());
                };
                let mut csv = report::trajectory::TrajectoryCsv::new(&first, &units, total)?;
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
            let files = write_incomplete(dir, &e, csv.as_deref().unwrap_or_default(), ticks.len());
            return Err(SimError::invalid(
                e.field(),
                format!(
                    "{}; the run stopped after {} of {total} ticks and {} holds only {}",
                    e.reason(),
                    ticks.len(),
                    dir.display(),
                    files.join(" and ")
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
    let summary = report::summarise(scenario, &plant, &outcome);
    let timing = |start: std::time::Instant| {
        let wall = start.elapsed().as_secs_f64();
        Timing {
            wall,
            real_time_factor: scenario.duration / wall.max(1e-12),
        }
    };
    let mut files = Vec::new();
    if let Some(dir) = out {
        files = report::files::write(dir, scenario, &summary, &outcome, csv)?;
        files.push(report::files::write_timing(dir, &timing(start))?);
    }
    Ok(Run {
        summary,
        timing: timing(start),
        files,
        outcome,
    })
}
