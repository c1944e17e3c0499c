//! The trajectory CSV: one row per control tick, the columns of [`super::columns`].

use super::columns::{self, Column};
use crate::error::SimError;
use crate::mission::{Outcome, Tick};

pub(crate) fn csv_error(e: impl std::fmt::Display) -> SimError {
    SimError::Invalid {
        field: "trajectory.csv".into(),
        reason: e.to_string(),
    }
}

/// The trajectory CSV, built row by row (so it can be formatted while the mission runs): one
/// row per control tick, the columns of [`columns::columns`] (their dictionary is
/// `trajectory.columns.json`). Numbers are written in their shortest round-trip form (ryu).
pub struct TrajectoryCsv {
    columns: Vec<Column>,
    command_units: Vec<Vec<&'static str>>,
    bytes: Vec<u8>,
    row: Vec<f64>,
    buf: ryu::Buffer,
}

impl TrajectoryCsv {
    /// A writer for ticks shaped like `first` (its agents and their actuators, whose command
    /// units `command_units` gives), room reserved for `ticks` rows.
    pub fn new(
        first: &Tick,
        command_units: &[Vec<&'static str>],
        ticks: usize,
    ) -> Result<Self, SimError> {
        let columns = columns::columns(first, command_units);
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(columns.iter().map(|c| &c.name))
            .map_err(csv_error)?;
        // The rows hold only finite numbers, which never need quoting: they go straight into
        // the buffer (csv's per-field quoting scan doubled the cost).
        let mut bytes = w.into_inner().map_err(csv_error)?;
        bytes.reserve(ticks * columns.len() * 20);
        Ok(Self {
            row: Vec::with_capacity(columns.len()),
            columns,
            command_units: command_units.to_vec(),
            bytes,
            buf: ryu::Buffer::new(),
        })
    }

    /// The columns, with their descriptions.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Appends one tick's row; refuses a non-finite value or a tick of another shape.
    pub fn push(&mut self, tick: &Tick) -> Result<(), SimError> {
        columns::row(tick, &self.command_units, &mut self.row);
        let row = &self.row;
        if row.len() != self.columns.len() {
            return Err(csv_error(format!(
                "row at t = {} has {} fields for {} columns",
                tick.t,
                row.len(),
                self.columns.len()
            )));
        }
        for (j, x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(csv_error(format!(
                    "{} is {x} at t = {}",
                    self.columns[j].name, tick.t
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
    let mut csv = TrajectoryCsv::new(first, &outcome.command_units, outcome.ticks.len())?;
    for tick in &outcome.ticks {
        csv.push(tick)?;
    }
    Ok(csv.finish())
}
