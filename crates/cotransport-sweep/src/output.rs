//! What a sweep folder holds once its runs are done, each file written atomically (a temporary
//! file renamed into place). Everything but `timing.csv` is a function of the sweep and its
//! rows, so two executions give byte-identical files whatever `--jobs`, `--shard` or order.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::SweepError;
use crate::figures;
use crate::row::{Row, Status};
use crate::shard::Shard;
use crate::spec::{Sweep, SweepFile};
use crate::stats::{self, Breakdown, Counts, Group};
use crate::table::Table;

/// The deterministic files of a sweep folder, with what each holds (figures aside: one
/// `success-<column>.svg` per varied entry and `final-errors.svg`).
pub const FILES: [(&str, &str); 7] = [
    (
        "runs.parquet",
        "the table: one row per run (Parquet, uncompressed)",
    ),
    ("runs.csv", "the same table as CSV"),
    ("columns.json", "each column's name, type, unit and meaning"),
    (
        "sweep.json",
        "the sweep as given, its canonical text and hash, the shard, counts",
    ),
    (
        "summary.json",
        "held rate per parameter value or bin, 95 % Wilson intervals",
    ),
    ("summary.md", "the same as Markdown tables"),
    (
        "journal.jsonl",
        "the rows as they finished (resume and merge read it; not deterministic: it holds wall times, in finishing order)",
    ),
];

/// The one non-deterministic table: wall time per run.
pub const TIMING: &str = "timing.csv";

/// `sweep.json`.
#[derive(Serialize)]
struct SweepJson<'a> {
    name: &'a str,
    description: &'a str,
    hash: &'a str,
    /// Runs in the whole sweep.
    sweep_runs: usize,
    shard: Option<String>,
    counts: Counts,
    errors: u64,
    criterion: String,
    run_numbering: &'static str,
    random_draws: &'static str,
    files: Vec<(&'static str, &'static str)>,
    sweep: &'a SweepFile,
    canonical: &'a str,
    /// The caller's allocation method every run flew, if not each scenario's own.
    #[serde(skip_serializing_if = "Option::is_none")]
    allocator: Option<&'a str>,
}

/// What `sweep.json` must give back to rebuild its sweep.
#[derive(serde::Deserialize)]
struct SweepJsonRead {
    hash: String,
    shard: Option<String>,
    canonical: String,
}

/// Reads `dir/sweep.json`: the sweep (rebuilt from its canonical text, its hash checked) and
/// the shard the folder holds.
pub fn read_sweep(dir: &Path) -> Result<(Sweep, Option<Shard>), SweepError> {
    let path = dir.join("sweep.json");
    if !path.exists() && dir.join(crate::journal::FILE).exists() {
        // `sweep.json` is written last: a journal without it is a sweep still running or
        // interrupted.
        return Err(SweepError::invalid(
            dir.display().to_string(),
            format!(
                "is unfinished: it has a {} but no sweep.json; finish it first (running the same \
                 sweep and shard with --out {} again resumes it)",
                crate::journal::FILE,
                dir.display()
            ),
        ));
    }
    let text = std::fs::read_to_string(&path).map_err(|e| SweepError::io(&path, "read", e))?;
    let j: SweepJsonRead = serde_json::from_str(&text)
        .map_err(|e| SweepError::invalid(path.display().to_string(), e.to_string()))?;
    let sweep = Sweep::from_canonical(&j.canonical)
        .map_err(|e| SweepError::invalid(path.display().to_string(), e.to_string()))?;
    if sweep.hash() != j.hash {
        return Err(SweepError::invalid(
            path.display().to_string(),
            format!(
                "its canonical text hashes to {}, not {}",
                sweep.hash(),
                j.hash
            ),
        ));
    }
    let shard = j.shard.as_deref().map(Shard::parse).transpose()?;
    Ok((sweep, shard))
}

/// The criterion in words.
pub fn criterion(sweep: &Sweep) -> String {
    let h = &sweep.file().held;
    format!(
        "held: the run finished, and at the end of the mission |p - p_d| <= {} m and |e_R| <= \
         {} rad{}; lost: finished otherwise; diverged: stopped on the way; refused: scenario \
         refused before it ran; uncarriable: not flown, the team oracle says no split of the \
         living actuators can hold the composite still (at the start or after a scheduled \
         loss) or realise the wrench the reference itself needs at some instant (the error \
         column says which). Held rate = held / (runs - refused - uncarriable).",
        h.position,
        h.attitude,
        if h.feasible {
            ", and the saturation verdict is feasible (every wrench realised after the first 1 s, \
             apart from an event's transient within 1 % for 2 s)"
        } else {
            ""
        }
    )
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<PathBuf, SweepError> {
    let path = dir.join(name);
    cotransport_alloc::files::write_atomic(&path, bytes)
        .map_err(|e| SweepError::invalid(name, e.to_string()))?;
    Ok(path)
}

/// How many of the worst runs a sweep folder holds as scenario files (`worst/run-<i>.toml`).
pub const WORST: usize = 10;

/// Writes `worst/run-<i>.toml`, the scenario of each of the [`WORST`] worst runs that flew
/// (diverged first, then by final position error over the criterion's, plus attitude over its),
/// with a comment saying what became of it: `cotransport run worst/run-<i>.toml` flies it again.
fn write_worst(dir: &Path, sweep: &Sweep, rows: &[Row]) -> Result<Vec<PathBuf>, SweepError> {
    let h = &sweep.file().held;
    let badness = |r: &Row| match (&r.status, &r.metrics) {
        (Status::Diverged, _) => f64::INFINITY,
        (_, Some(m)) => {
            let x = m.end_position_final_m / h.position + m.end_attitude_final_rad / h.attitude;
            if x.is_finite() { x } else { f64::INFINITY }
        }
        _ => f64::NEG_INFINITY,
    };
    let mut flown: Vec<&Row> = rows
        .iter()
        .filter(|r| matches!(r.status, Status::Held | Status::Lost | Status::Diverged))
        .collect();
    flown.sort_by(|a, b| badness(b).total_cmp(&badness(a)).then(a.run.cmp(&b.run)));
    let worst = dir.join("worst");
    if flown.is_empty() {
        return Ok(Vec::new());
    }
    std::fs::create_dir_all(&worst).map_err(|e| SweepError::io(&worst, "create", e))?;
    let mut files = Vec::new();
    for r in flown.into_iter().take(WORST) {
        let scenario = sweep.scenario(r.run as usize)?;
        let what = match &r.metrics {
            Some(m) => format!(
                "{}: final |p - p_d| = {:.4} m, |e_R| = {:.4} rad, {} ticks short after the first second",
                r.status.name(),
                m.end_position_final_m,
                m.end_attitude_final_rad,
                m.ticks_short
            ),
            None => format!(
                "{}: {}",
                r.status.name(),
                r.error.as_deref().unwrap_or_default()
            ),
        };
        let text = format!(
            "# Run {} of sweep {} ({}), one of its {WORST} worst.\n# {what}\n# Fly it again: cotransport run worst/run-{}.toml\n{}",
            r.run,
            sweep.name(),
            sweep.hash(),
            r.run,
            scenario
                .to_toml()
                .map_err(|e| SweepError::invalid("worst", e.to_string()))?
        );
        files.push(write(
            &worst,
            &format!("run-{}.toml", r.run),
            text.as_bytes(),
        )?);
    }
    Ok(files)
}

/// `summary.json`.
#[derive(Serialize)]
struct SummaryJson<'a> {
    hash: &'a str,
    criterion: String,
    confidence: &'static str,
    all: &'a Group,
    by_parameter: &'a [Breakdown],
}

/// Writes every output of a folder holding `rows` of `sweep` (shard `shard`, or all): the
/// tables, the dictionary, `sweep.json`, the summary and figures, and `timing.csv`. Returns the
/// files written.
pub fn write_all(
    dir: &Path,
    sweep: &Sweep,
    mut rows: Vec<Row>,
    shard: Option<Shard>,
    allocator: Option<&str>,
) -> Result<Vec<PathBuf>, SweepError> {
    rows.sort_by_key(|r| r.run);
    let table = Table::from_rows(sweep, rows.clone())?;
    let mut files = vec![
        write(dir, "runs.parquet", &table.to_parquet()?)?,
        write(dir, "runs.csv", &table.to_csv()?)?,
        write(dir, "columns.json", table.dictionary_json().as_bytes())?,
    ];
    let counts = Counts::of(&rows);
    let json = SweepJson {
        name: sweep.name(),
        description: &sweep.file().description,
        hash: sweep.hash(),
        sweep_runs: sweep.len(),
        shard: shard.map(|s| s.to_string()),
        counts,
        errors: counts.errors(),
        criterion: criterion(sweep),
        run_numbering: "run = grid point x draws + draw, 0-based; grid entries in file order, \
                        the last fastest; shard K/N (1-based) holds the runs with run mod N = K - 1",
        random_draws: "ChaCha8 seeded with the sweep's seed, stream = draw (run mod draws): \
                       every grid point sees the same draws; entries draw in file order",
        files: FILES.to_vec(),
        sweep: sweep.file(),
        canonical: sweep.canonical(),
        allocator,
    };
    let text = serde_json::to_string_pretty(&json)
        .map_err(|e| SweepError::invalid("sweep.json", e.to_string()))?;
    files.push(write(dir, "sweep.json", (text + "\n").as_bytes())?);
    let (all, by) = stats::breakdowns(sweep, &rows);
    let summary = SummaryJson {
        hash: sweep.hash(),
        criterion: criterion(sweep),
        confidence: "95 % Wilson score interval of held / (runs - refused - uncarriable)",
        all: &all,
        by_parameter: &by,
    };
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| SweepError::invalid("summary.json", e.to_string()))?;
    files.push(write(dir, "summary.json", (text + "\n").as_bytes())?);
    let mut md = stats::markdown(sweep, &all, &by) + &stats::grid_markdown(sweep, &rows);
    if let Some(name) = allocator {
        md += &format!(
            "\nEvery run's allocators: the caller's method `{name}`, not the scenarios' \
             `[allocation] method`.\n"
        );
    }
    files.push(write(dir, "summary.md", md.as_bytes())?);
    for b in &by {
        let name = format!("success-{}.svg", figures::slug(&b.parameter));
        files.push(write(
            dir,
            &name,
            figures::success_svg(sweep, b)?.as_bytes(),
        )?);
    }
    files.push(write(
        dir,
        "final-errors.svg",
        figures::final_errors_svg(sweep, &rows)?.as_bytes(),
    )?);
    files.extend(write_worst(dir, sweep, &rows)?);
    let mut timing = String::from("run,wall_s\n");
    for r in &rows {
        timing += &format!("{},{}\n", r.run, ryu::Buffer::new().format(r.wall_s));
    }
    files.push(write(dir, TIMING, timing.as_bytes())?);
    Ok(files)
}
