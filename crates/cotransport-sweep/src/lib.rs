//! Monte-Carlo sweeps of cotransport missions: many runs of one base scenario with
//! fields varied by grid and by seeded random draws, one row per run, tables in Parquet and CSV,
//! success rates with confidence intervals, shards for job arrays, and a merge.
//!
//! Kept apart from the core crates so that parquet and rayon stay out of them.
//!
//! # The sweep file
//!
//! ```toml
//! name = "mass-and-loss"
//! description = "How often is the panel held as its mass and the loss time vary?"
//! base = "paper-hexarotor"   # a built-in scenario, or a scenario file relative to this file
//! seed = 7                   # seed of the random draws (default 0)
//! draws = 20                 # random draws per grid point (default 1)
//!
//! [held]                     # the criterion (these are the defaults)
//! position = 0.01            # m: largest final |p − p_d|
//! attitude = 0.01            # rad: largest final |e_R|
//! feasible = true            # the saturation verdict must be feasible
//!
//! [[vary]]                   # applied to the base in this order
//! path = "events[0].at"      # a scenario field path, as Scenario::with_overrides takes it
//! kind = "uniform"           # grid | cases | uniform | normal | choice
//! low = 5.0
//! high = 25.0
//! bins = 4                   # bins of the success table (uniform, normal; default 5)
//!
//! [[vary]]
//! path = "payload.mass"
//! kind = "grid"
//! values = [4.0, 5.0, 6.0]
//!
//! [[vary]]
//! name = "lost agent"        # the column's name (default: the path)
//! kind = "cases"             # labelled sets of overrides, a grid axis
//! cases = [
//!   { label = "none", set = { events = [] } },
//!   { label = "1", set = { "events[0].agent" = 1 } },
//! ]
//! ```
//!
//! `normal` takes `mean` and `sd`; `choice` takes `values` and draws one uniformly. Runs =
//! (product of the grid sizes: `grid` values, `cases`) × `draws`.
//!
//! Refused before anything runs, naming the field: unknown keys (at every level), a field that
//! does not belong to the entry's kind, `low ≥ high`, `sd ≤ 0`, empty `values` or `cases`,
//! duplicate column names, and impossible paths or values — every grid, choice and case value
//! is applied alone to the base scenario, a draw's `low` / `mean` likewise, and then run 0's
//! overrides together, all as dry checks through `Scenario::with_overrides`
//! (`vary[2].values[1]: events[0].agent: no agent 7 (the team has 4)`). A run whose
//! combination of values is refused anyway (a normal draw below a bound, say) is a row with
//! status `refused` and its error; a run that diverges is a row with status `diverged`.
//!
//! "No event" is a case setting `events = []`; list the entries that set `events[0].…` before
//! it, so that the empty list is what remains (overrides apply in `vary` order, a case's own
//! overrides in key order).
//!
//! # Determinism
//!
//! Run `index` is numbered `grid point × draws + draw` (grid entries in file order, the last
//! fastest). Its random values come from ChaCha8 seeded with `seed` on stream `draw`, the
//! entries drawing in file order: every grid point sees the same draws (common random numbers:
//! the sharing modes of the built-in sweep are compared on the same loss times), and a run's
//! scenario depends on the sweep and its index alone — not on `--jobs`, `--shard` or the order
//! runs finish in. The tables are byte-identical across executions; wall time, which is not,
//! is kept out of them and written to `timing.csv`.
//!
//! # The criterion
//!
//! A run is `held` when it finishes, at the end of the mission `|p − p_d| ≤ held.position` and
//! `|e_R| ≤ held.attitude`, and (if `held.feasible`) the summary's saturation verdict is
//! feasible: every wrench realised after the start's first second, apart from an event's
//! transient (≤ 1 % short within 2 s of it). Otherwise `lost`, `diverged` or `refused`. Held
//! rates are `held / (runs − refused)` with 95 % Wilson score intervals ([`stats::wilson`]).
//!
//! # The library API (what the Python package binds, for Dask too)
//!
//! ```no_run
//! use cotransport_sweep::{Sweep, Table, run_one};
//! let sweep = Sweep::load("paper-hexarotor-losses")?;   // or Sweep::from_toml(text)
//! // Any process, any order: each row depends on (sweep, index) alone.
//! let rows: Vec<_> = (0..sweep.len()).map(|i| run_one(&sweep, i)).collect();
//! let table = Table::from_rows(&sweep, rows.clone())?;
//! let (parquet, csv) = (table.to_parquet()?, table.to_csv()?);
//! // Or every output of a folder at once:
//! cotransport_sweep::output::write_all(std::path::Path::new("out"), &sweep, rows, None, None)?;
//! # Ok::<(), cotransport_sweep::SweepError>(())
//! ```
//!
//! - [`Sweep::from_toml`], [`Sweep::load`] (built-in name or file), [`Sweep::from_canonical`]
//!   (from `sweep.json`'s `canonical`), [`Sweep::len`], [`Sweep::hash`],
//!   [`Sweep::scenario`]`(index)`, [`Sweep::overrides`]`(index)`;
//! - [`run_one`]`(&sweep, index) -> Row`: never fails (errors are in the row); [`Row`] is
//!   serde (JSON), so rows can cross process boundaries;
//! - [`Table::from_rows`], [`Table::to_parquet`], [`Table::to_csv`], [`Table::dictionary_json`];
//!   [`output::write_all`] writes a folder;
//! - [`execute()`] runs a sweep or shard on a rayon pool with a journal, [`merge`] joins shard
//!   folders.
//!
//! # From Python, and over a Dask cluster
//!
//! The Python package (`crates/cotransport-py`) binds this API as `cotransport.Sweep`
//! (`Sweep(name or path)`, `from_toml`, `from_canonical`, `len`, `hash`, `canonical`,
//! `scenario(i)`, `run_one(i)` → the [`Row`] as a dict, `run(out, jobs, shard)` through
//! [`execute()`], `table(rows)`, `write(out, rows)` through [`output::write_all`]), and
//! `cotransport.sweep(spec, out=None, client=None, jobs=None)` runs a sweep on every core, or,
//! given a `dask.distributed` client, maps the run indices over its workers — each worker
//! process rebuilds the sweep once from [`Sweep::canonical`] and returns rows, which cross
//! process boundaries as JSON — and writes the gathered rows as one folder. Its tables equal
//! `cotransport sweep --jobs 1`'s byte for byte (`python/tests/test_sweep_dask.py`, with a
//! two-process `LocalCluster`).
//!
//! # A sweep folder
//!
//! `runs.parquet`, `runs.csv` (the table), `columns.json` (its dictionary: name, type, unit,
//! meaning), `sweep.json` (the sweep as given, its canonical text and `sha256` hash, the shard,
//! counts), `summary.json` and `summary.md` (held rate per value or bin), `success-<column>.svg`
//! per varied entry, `final-errors.svg`, `timing.csv` (wall time per run) and `journal.jsonl`
//! (the rows as they finish: what resuming and merging read).
//!
//! # Parquet's cost
//!
//! `parquet` is used with `default-features = false` and its low-level column writer (no
//! `arrow`, no codecs, tables uncompressed). Built alone from cold at `opt-level = 2`: 121
//! CPU-seconds over 42 crates; with the `arrow` feature 638 (README, "Sweeps").

pub mod builtin;
pub mod error;
pub mod execute;
pub mod figures;
pub mod journal;
pub mod output;
pub mod param;
pub mod random;
pub mod row;
pub mod shard;
pub mod spec;
pub mod stats;
pub mod table;

pub use error::SweepError;
pub use execute::{Options, Report, execute, execute_with, merge};
pub use param::Param;
pub use row::{Method, Metrics, Row, Status, run_one, run_one_with};
pub use shard::Shard;
pub use spec::{Sweep, SweepFile};
pub use table::Table;
