//! `journal.jsonl`: the rows of a sweep folder as they finish, one JSON line each after a header
//! naming the sweep's hash and the shard. It is what makes a sweep resumable (rows already there
//! are not run again) and what `merge` joins; the tables are written from it at the end.
//!
//! An interrupted sweep may leave a last line half written: it is dropped (and the file cut
//! back to the last whole line) on reading. A journal of another sweep, or another shard, is
//! refused rather than mixed in.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::SweepError;
use crate::row::Row;
use crate::shard::Shard;

/// The journal's file name in a sweep folder.
pub const FILE: &str = "journal.jsonl";

/// The journal's first line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Always `cotransport-sweep journal`.
    pub journal: String,
    /// The sweep's hash.
    pub sweep_hash: String,
    /// Runs in the whole sweep.
    pub runs: usize,
    /// The shard (`K/N`), or `None` for the whole sweep.
    pub shard: Option<String>,
    /// The caller's allocation method every run flew ([`crate::row::Method`]), or `None` for
    /// each run's `[allocation] method`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub allocator: Option<String>,
}

const MAGIC: &str = "cotransport-sweep journal";

impl Header {
    /// The header of a journal of `hash` (with `runs` runs), shard `shard`.
    pub fn new(hash: &str, runs: usize, shard: Option<Shard>) -> Self {
        Self {
            journal: MAGIC.to_owned(),
            sweep_hash: hash.to_owned(),
            runs,
            shard: shard.map(|s| s.to_string()),
            allocator: None,
        }
    }

    /// The same header for runs flown by the caller's method `allocator` (`None`: the
    /// scenarios').
    pub fn with_allocator(mut self, allocator: Option<&str>) -> Self {
        self.allocator = allocator.map(str::to_owned);
        self
    }
}

/// How a journal names the method its runs flew.
fn method_name(allocator: &Option<String>) -> String {
    match allocator {
        Some(name) => format!("the caller's {name:?}"),
        None => "each scenario's [allocation] method".to_owned(),
    }
}

/// Reads the journal at `path`: its header and its whole rows. A half-written last line is
/// dropped and the file cut back to the whole lines before it.
pub fn read(path: &Path) -> Result<(Header, Vec<Row>), SweepError> {
    let bytes = std::fs::read(path).map_err(|e| SweepError::io(path, "read", e))?;
    let whole = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
    if whole < bytes.len() {
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| SweepError::io(path, "opened for writing", e))?;
        f.set_len(whole as u64)
            .map_err(|e| SweepError::io(path, "cut back to its last whole line", e))?;
    }
    let text = std::str::from_utf8(&bytes[..whole])
        .map_err(|e| SweepError::invalid(path.display().to_string(), e.to_string()))?;
    let mut lines = text.lines();
    let bad =
        |n: usize, e: String| SweepError::invalid(format!("{} (line {n})", path.display()), e);
    let header: Header = lines
        .next()
        .ok_or_else(|| bad(1, "empty: no header".into()))
        .and_then(|l| serde_json::from_str(l).map_err(|e| bad(1, e.to_string())))?;
    if header.journal != MAGIC {
        return Err(bad(1, "not a cotransport-sweep journal".into()));
    }
    let rows = lines
        .enumerate()
        .map(|(n, l)| serde_json::from_str(l).map_err(|e| bad(n + 2, e.to_string())))
        .collect::<Result<Vec<Row>, _>>()?;
    Ok((header, rows))
}

/// A journal open for appending rows.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Opens the journal in `dir` for `header`'s sweep and shard, and returns it with the rows
    /// it already holds. A new journal starts with the header; an existing one must have the
    /// same hash and shard.
    pub fn open(dir: &Path, header: &Header) -> Result<(Self, Vec<Row>), SweepError> {
        let path = dir.join(FILE);
        let rows = if path.exists() {
            let (found, rows) = read(&path)?;
            if found.sweep_hash != header.sweep_hash {
                return Err(SweepError::invalid(
                    path.display().to_string(),
                    format!(
                        "holds runs of another sweep ({}; this one is {}): choose another \
                         --out, or remove the folder to start again",
                        found.sweep_hash, header.sweep_hash
                    ),
                ));
            }
            if found.allocator != header.allocator {
                return Err(SweepError::invalid(
                    path.display().to_string(),
                    format!(
                        "holds runs flown by {}, not by {}: choose another --out, or remove the \
                         folder to start again",
                        method_name(&found.allocator),
                        method_name(&header.allocator)
                    ),
                ));
            }
            if found.shard != header.shard || found.runs != header.runs {
                let show = |s: &Option<String>| s.clone().unwrap_or_else(|| "none".into());
                return Err(SweepError::invalid(
                    path.display().to_string(),
                    format!(
                        "was written for shard {}, not {}",
                        show(&found.shard),
                        show(&header.shard)
                    ),
                ));
            }
            rows
        } else {
            let line = serde_json::to_string(header)
                .map_err(|e| SweepError::invalid(FILE, e.to_string()))?
                + "\n";
            cotransport_alloc::files::write_atomic(&path, line.as_bytes())
                .map_err(|e| SweepError::invalid(FILE, e.to_string()))?;
            Vec::new()
        };
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| SweepError::io(&path, "opened for appending", e))?;
        Ok((Self { path, file }, rows))
    }

    /// Appends `row` as one line, flushed, so an interrupted sweep keeps it.
    pub fn append(&mut self, row: &Row) -> Result<(), SweepError> {
        let line = serde_json::to_string(row)
            .map_err(|e| SweepError::invalid(FILE, e.to_string()))?
            + "\n";
        self.file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(|e| SweepError::io(&self.path, "appended to", e))
    }
}

/// Writes a whole journal (header and rows, in run order) atomically: a merged folder's.
pub fn write(dir: &Path, header: &Header, rows: &[Row]) -> Result<PathBuf, SweepError> {
    let mut text =
        serde_json::to_string(header).map_err(|e| SweepError::invalid(FILE, e.to_string()))? + "\n";
    for r in rows {
        text += &serde_json::to_string(r).map_err(|e| SweepError::invalid(FILE, e.to_string()))?;
        text.push('\n');
    }
    let path = dir.join(FILE);
    cotransport_alloc::files::write_atomic(&path, text.as_bytes())
        .map_err(|e| SweepError::invalid(FILE, e.to_string()))?;
    Ok(path)
}
