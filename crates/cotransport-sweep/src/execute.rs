//! Running a sweep (or one shard of it) into a folder on every core, resuming from the
//! folder's journal, and joining shard folders.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rayon::prelude::*;

use crate::error::SweepError;
use crate::journal::{self, Header, Journal};
use crate::output;
use crate::row::{Method, Row, run_one_with};
use crate::shard::Shard;
use crate::spec::Sweep;
use crate::stats::Counts;

/// How to execute a sweep.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Worker threads (`None`: one per core, rayon's default).
    pub jobs: Option<usize>,
    /// Only this shard's runs.
    pub shard: Option<Shard>,
}

/// What an execution did.
#[derive(Debug, Clone)]
pub struct Report {
    /// Rows in the folder (this shard's, or all).
    pub counts: Counts,
    /// Of those, rows found in the journal and not run again.
    pub resumed: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// Checks that `dir` can be created and written.
fn prepare(dir: &Path) -> Result<(), SweepError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        SweepError::invalid("--out", format!("{} cannot be created: {e}", dir.display()))
    })?;
    let probe = dir.join(".cotransport-write-check");
    std::fs::write(&probe, b"").map_err(|e| {
        SweepError::invalid("--out", format!("{} cannot be written: {e}", dir.display()))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Runs `sweep` (or `options.shard` of it) into `dir`: rows already in `dir`'s journal are
/// kept, the others run in parallel and are appended as they finish, then every output is
/// written ([`output::write_all`]). `progress(done, total)` is called after each run, from the
/// worker threads.
pub fn execute(
    sweep: &Sweep,
    dir: &Path,
    options: &Options,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Report, SweepError> {
    execute_with(sweep, dir, options, None, progress)
}

/// [`execute`] with every run's allocators built by the caller's `method` (`None`: each
/// scenario's `[allocation] method`). The journal records the method's name, so a folder of
/// another method's runs is refused, and `sweep.json` and `summary.md` name it.
pub fn execute_with(
    sweep: &Sweep,
    dir: &Path,
    options: &Options,
    method: Option<Method<'_>>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Report, SweepError> {
    let allocator = method.map(|m| m.name);
    if options.jobs == Some(0) {
        return Err(SweepError::invalid("--jobs", "must be at least 1"));
    }
    prepare(dir)?;
    let wanted: Vec<usize> = match options.shard {
        Some(s) => s.indices(sweep.len()),
        None => (0..sweep.len()).collect(),
    };
    let header = Header::new(sweep.hash(), sweep.len(), options.shard).with_allocator(allocator);
    let (journal, mut rows) = Journal::open(dir, &header)?;
    let mut done = BTreeSet::new();
    for r in &rows {
        let i = r.run as usize;
        if !done.insert(i) || !options.shard.is_none_or(|s| s.contains(i)) || i >= sweep.len() {
            return Err(SweepError::invalid(
                dir.join(journal::FILE).display().to_string(),
                format!("run {i} is out of place (given twice, or not of this shard)"),
            ));
        }
    }
    let resumed = rows.len();
    let todo: Vec<usize> = wanted
        .iter()
        .copied()
        .filter(|i| !done.contains(i))
        .collect();
    let total = wanted.len();
    let journal = Mutex::new(journal);
    let fresh = Mutex::new(Vec::with_capacity(todo.len()));
    let work = || {
        todo.par_iter().try_for_each(|&i| {
            let row = run_one_with(sweep, i, method);
            journal
                .lock()
                .map_err(|_| SweepError::invalid(journal::FILE, "a worker panicked"))?
                .append(&row)?;
            let mut fresh = fresh
                .lock()
                .map_err(|_| SweepError::invalid(journal::FILE, "a worker panicked"))?;
            fresh.push(row);
            progress(resumed + fresh.len(), total);
            Ok::<(), SweepError>(())
        })
    };
    match options.jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SweepError::invalid("--jobs", e.to_string()))?
            .install(work)?,
        None => work()?,
    }
    rows.extend(fresh.into_inner().unwrap_or_default());
    let counts = Counts::of(&rows);
    let files = output::write_all(dir, sweep, rows, options.shard, allocator)?;
    Ok(Report {
        counts,
        resumed,
        files,
    })
}

/// Joins shard folders (each written by [`execute`] with a shard, or whole) into `out`: one
/// table of every run, with every output and a journal of its own. Refuses folders of different
/// sweeps, a run in two folders, and runs in none.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Report, SweepError> {
    let Some(first) = dirs.first() else {
        return Err(SweepError::invalid("merge", "no folders to merge"));
    };
    let (sweep, _) = output::read_sweep(first)?;
    let mut rows: Vec<Row> = Vec::new();
    let mut owner: Vec<Option<usize>> = vec![None; sweep.len()];
    let mut allocator: Option<Option<String>> = None;
    for (d, dir) in dirs.iter().enumerate() {
        let (other, _) = output::read_sweep(dir)?;
        if other.hash() != sweep.hash() {
            return Err(SweepError::invalid(
                dir.display().to_string(),
                format!(
                    "is a shard of another sweep ({} {}; {} is {} {})",
                    other.name(),
                    other.hash(),
                    first.display(),
                    sweep.name(),
                    sweep.hash()
                ),
            ));
        }
        let path = dir.join(journal::FILE);
        let (header, found) = journal::read(&path)?;
        if header.sweep_hash != sweep.hash() {
            return Err(SweepError::invalid(
                path.display().to_string(),
                format!("holds runs of another sweep ({})", header.sweep_hash),
            ));
        }
        match &allocator {
            Some(a) if *a != header.allocator => {
                let name =
                    |a: &Option<String>| a.clone().unwrap_or_else(|| "the scenario's".into());
                return Err(SweepError::invalid(
                    path.display().to_string(),
                    format!(
                        "holds runs flown by allocator {}, the first folder's by {}",
                        name(&header.allocator),
                        name(a)
                    ),
                ));
            }
            Some(_) => {}
            None => allocator = Some(header.allocator.clone()),
        }
        for r in found {
            let i = r.run as usize;
            let Some(slot) = owner.get_mut(i) else {
                return Err(SweepError::invalid(
                    path.display().to_string(),
                    format!("run {i} is not in the sweep ({} runs)", sweep.len()),
                ));
            };
            if let Some(o) = *slot {
                return Err(SweepError::invalid(
                    dir.display().to_string(),
                    format!("run {i} is also in {}: shards overlap", dirs[o].display()),
                ));
            }
            *slot = Some(d);
            rows.push(r);
        }
    }
    let missing: Vec<usize> = (0..sweep.len()).filter(|i| owner[*i].is_none()).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(8).map(|i| i.to_string()).collect();
        return Err(SweepError::invalid(
            "merge",
            format!(
                "{} of {} runs are in no folder (runs {}{}): a shard is missing or unfinished",
                missing.len(),
                sweep.len(),
                shown.join(", "),
                if missing.len() > 8 { ", …" } else { "" }
            ),
        ));
    }
    prepare(out)?;
    rows.sort_by_key(|r| r.run);
    let allocator = allocator.flatten();
    let mut files = vec![journal::write(
        out,
        &Header::new(sweep.hash(), sweep.len(), None).with_allocator(allocator.as_deref()),
        &rows,
    )?];
    let counts = Counts::of(&rows);
    files.extend(output::write_all(
        out,
        &sweep,
        rows,
        None,
        allocator.as_deref(),
    )?);
    Ok(Report {
        counts,
        resumed: 0,
        files,
    })
}
