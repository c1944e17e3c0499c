//! A run's files: which there are, writing them atomically, clearing an earlier run's, and what
//! a failed run leaves instead.

use std::path::{Path, PathBuf};

use cotransport_alloc::files::write_atomic;
use serde::Serialize;

use super::summary::{Summary, Timing};
use super::trajectory::{csv_error, trajectory_csv};
use super::{columns, figures, saturation};
use crate::error::SimError;
use crate::mission::Outcome;
use crate::scenario::Scenario;

/// The files of a run, in the order they are written.
pub const FILES: [&str; 12] = [
    "scenario.toml",
    "trajectory.csv",
    "trajectory.columns.json",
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

/// Every deterministic output of a run ([`FILES`], in that order) as name and bytes, written
/// nowhere; the trajectory CSV is formatted on a second thread meanwhile unless `csv` already
/// holds it.
pub fn render(
    scenario: &Scenario,
    summary: &Summary,
    outcome: &Outcome,
    csv: Option<Vec<u8>>,
) -> Result<Vec<(&'static str, Vec<u8>)>, SimError> {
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
    Ok(files)
}

/// Writes every deterministic output of a run ([`render`]) into `dir` (created if missing).
/// Returns the paths written.
pub fn write(
    dir: &Path,
    scenario: &Scenario,
    summary: &Summary,
    outcome: &Outcome,
    csv: Option<Vec<u8>>,
) -> Result<Vec<PathBuf>, SimError> {
    let files = render(scenario, summary, outcome, csv)?;
    std::fs::create_dir_all(dir).map_err(|e| {
        SimError::invalid("--out", format!("{} cannot be created: {e}", dir.display()))
    })?;
    let mut written = Vec::with_capacity(files.len());
    for (name, bytes) in files {
        let path = dir.join(name);
        write_atomic(&path, &bytes).map_err(|e| SimError::invalid("--out", e.to_string()))?;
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
    let first = outcome
        .ticks
        .first()
        .ok_or_else(|| csv_error("no ticks to write"))?;
    let dictionary = columns::dictionary_json(&columns::columns(first, &outcome.command_units));
    let mut files: Vec<(&str, Vec<u8>)> = vec![
        ("scenario.toml", scenario.to_toml()?.into_bytes()),
        ("trajectory.columns.json", dictionary.into_bytes()),
        ("summary.json", json(summary)?.into_bytes()),
        (
            "saturation.json",
            saturation::json(&summary.saturation, &outcome.saturation).into_bytes(),
        ),
        (
            "saturation.csv",
            saturation::csv(&outcome.saturation)?.into_bytes(),
        ),
    ];
    for (name, svg) in figures::figures(scenario, outcome)? {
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

/// Files a failed run leaves in its output folder instead of the complete set.
pub const INCOMPLETE_FILES: [&str; 2] = ["error.json", "trajectory.incomplete.csv"];

/// Makes `dir` ready for a run: creates it, checks that it can be written, and removes the
/// outputs of an earlier run, so that a run that fails leaves nothing complete-looking.
pub(crate) fn prepare(dir: &Path) -> Result<(), SimError> {
    let field = "--out";
    std::fs::create_dir_all(dir).map_err(|e| {
        SimError::invalid(field, format!("{} cannot be created: {e}", dir.display()))
    })?;
    let probe = dir.join(".cotransport-write-check");
    std::fs::write(&probe, b"").map_err(|e| {
        SimError::invalid(field, format!("{} cannot be written: {e}", dir.display()))
    })?;
    let _ = std::fs::remove_file(&probe);
    for name in FILES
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
/// `error.json`, so the partial outputs cannot pass for a complete run. A run that stopped
/// before its first row has no columns to write: then `error.json` alone. Returns the files
/// written.
pub(crate) fn write_incomplete(
    dir: &Path,
    error: &SimError,
    csv: &[u8],
    ticks: usize,
) -> &'static [&'static str] {
    #[derive(serde::Serialize)]
    struct Failure<'a> {
        complete: bool,
        error: String,
        ticks_completed: usize,
        files: &'a [&'a str],
    }
    let files: &'static [&'static str] = if ticks == 0 {
        &INCOMPLETE_FILES[..1]
    } else {
        &INCOMPLETE_FILES
    };
    let failure = Failure {
        complete: false,
        error: error.to_string(),
        ticks_completed: ticks,
        files,
    };
    let json = serde_json::to_string_pretty(&failure).unwrap_or_default() + "\n";
    // Best effort: the run's own error is what the caller reports.
    if ticks > 0 {
        let _ = write_atomic(&dir.join("trajectory.incomplete.csv"), csv);
    }
    let _ = write_atomic(&dir.join("error.json"), json.as_bytes());
    files
}
