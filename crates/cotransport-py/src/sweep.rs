//! `cotransport.Sweep`: a Monte-Carlo sweep (crates/cotransport-sweep) from Python. Each run's
//! row depends on the sweep and its index alone, so rows may be computed anywhere — on every
//! core here (`run`), or one by one on a Dask cluster (`run_one` in the workers, from the
//! sweep's canonical text) — and gathered into the same table and folder (`table`, `write`)
//! as `cotransport sweep` writes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use cotransport_alloc::AllocationProblem;
use cotransport_sweep::journal::{self, Header};
use cotransport_sweep::table::Data;
use cotransport_sweep::{Method, Options, Row, Shard, Sweep, Table, output, run_one_with};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rayon::prelude::*;

use crate::callable::Factory;
use crate::convert::{self, refused};
use crate::guard::guarded;
use crate::scenario::PyScenario;

/// The factory of a Python `allocator` argument (`None` or absent: the scenarios' methods).
fn factory(allocator: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Factory>> {
    match allocator {
        Some(a) if !a.is_none() => Factory::new(a).map(Some),
        _ => Ok(None),
    }
}

/// `f` given the sweep method of `factory` (`None`: the scenarios').
fn with_method<R>(factory: Option<&Factory>, f: impl FnOnce(Option<Method<'_>>) -> R) -> R {
    match factory {
        Some(factory) => {
            let build = |i: usize, problem: AllocationProblem| factory.build(i, problem);
            f(Some(Method {
                name: factory.name(),
                factory: &build,
            }))
        }
        None => f(None),
    }
}

/// A sweep, validated: its file, its base scenario, canonical text and hash.
#[pyclass(module = "cotransport", name = "Sweep", frozen)]
pub struct PySweep {
    sweep: Sweep,
}

/// An optional argument given as `None` counts as not given.
fn given<'a, 'py>(value: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    value.filter(|v| !v.is_none())
}

/// A worker count: an integer ≥ 1.
fn jobs(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(v) = given(value) else {
        return Ok(None);
    };
    let n = convert::integer(v, "jobs")?;
    if n < 1 {
        return Err(refused("jobs", format!("must be at least 1, got {n}")));
    }
    Ok(Some(usize::try_from(n).map_err(|_| {
        refused("jobs", format!("{n} is too many"))
    })?))
}

/// A shard, `"K/N"` (1-based).
fn shard(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Shard>> {
    given(value)
        .map(|s| {
            let s = convert::string(s, "shard")?;
            Shard::parse(&s).map_err(|e| refused("", e))
        })
        .transpose()
}

/// A file read as a sweep file, its relative `base` resolved beside it (errors: `PATH: …`).
fn from_file(path: &Path) -> Result<Sweep, cotransport_sweep::SweepError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| cotransport_sweep::SweepError::io(path, "read", e))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Sweep::from_toml_in(&text, dir).map_err(|e| {
        cotransport_sweep::SweepError::invalid(path.display().to_string(), e.to_string())
    })
}

impl PySweep {
    /// A run index of this sweep; others are refused as `what: no run i (the sweep has n)`.
    fn index(&self, value: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
        let i = convert::integer(value, what)?;
        match usize::try_from(i) {
            Ok(i) if i < self.sweep.len() => Ok(i),
            _ => Err(refused(
                what,
                format!("no run {i} (the sweep has {})", self.sweep.len()),
            )),
        }
    }

    /// Rows given as a list of dicts (what `run_one` returns), read back into [`Row`]s through
    /// JSON and checked against this sweep: each row's `sweep` hash (when it has one) and its
    /// parameters (which follow from the sweep and the run index alone) must be this sweep's,
    /// and no run may be given twice. Errors name the row: `rows[3]: …`.
    fn rows(&self, rows: &Bound<'_, PyAny>) -> PyResult<Vec<Row>> {
        let list = rows.cast::<PyList>().map_err(|_| {
            refused(
                "rows",
                format!(
                    "expected a list of row dicts, got a Python {}",
                    convert::type_name(rows)
                ),
            )
        })?;
        let mut out = Vec::with_capacity(list.len());
        let mut seen = BTreeSet::new();
        for (k, item) in list.iter().enumerate() {
            let at = format!("rows[{k}]");
            let Ok(dict) = item.cast::<PyDict>() else {
                return Err(refused(
                    &at,
                    format!(
                        "expected a row dict, got a Python {}",
                        convert::type_name(&item)
                    ),
                ));
            };
            if let Some(h) = dict.get_item("sweep")? {
                let h = convert::string(&h, &format!("{at}.sweep"))?;
                if h != self.sweep.hash() {
                    return Err(refused(
                        &format!("{at}.sweep"),
                        format!(
                            "the row is of another sweep ({h}; this one is {} {})",
                            self.sweep.name(),
                            self.sweep.hash()
                        ),
                    ));
                }
            }
            let json = convert::tree(&item, &at)?.into_json(&at)?;
            let row: Row = serde_json::from_value(json).map_err(|e| refused(&at, e))?;
            let i = usize::try_from(row.run).unwrap_or(usize::MAX);
            if i >= self.sweep.len() {
                return Err(refused(
                    &format!("{at}.run"),
                    format!(
                        "no run {} in this sweep ({} has {} runs): a row of another sweep",
                        row.run,
                        self.sweep.name(),
                        self.sweep.len()
                    ),
                ));
            }
            if !seen.insert(i) {
                return Err(refused(
                    &format!("{at}.run"),
                    format!("run {i} is given twice"),
                ));
            }
            let sweep = &self.sweep;
            let expected = guarded(|| sweep.parameters(i).map_err(|e| refused(&at, e)))?;
            if row.parameters != expected {
                return Err(refused(
                    &format!("{at}.parameters"),
                    format!(
                        "run {i} of this sweep ({}) has parameters {}, the row {}: a row of \
                         another sweep",
                        sweep.name(),
                        serde_json::to_string(&expected).unwrap_or_default(),
                        serde_json::to_string(&row.parameters).unwrap_or_default()
                    ),
                ));
            }
            out.push(row);
        }
        out.sort_by_key(|r| r.run);
        Ok(out)
    }

    /// Rows as a list of dicts, each with this sweep's hash under `sweep`.
    fn rows_to_python<'py>(&self, py: Python<'py>, rows: &[Row]) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for r in rows {
            list.append(self.row_to_python(py, r)?)?;
        }
        Ok(list)
    }

    /// A row as a dict (its JSON, as `journal.jsonl` holds it) with this sweep's hash under
    /// `sweep`.
    fn row_to_python<'py>(&self, py: Python<'py>, row: &Row) -> PyResult<Bound<'py, PyAny>> {
        let d = convert::to_python(py, row)?;
        d.set_item("sweep", self.sweep.hash())?;
        Ok(d)
    }
}

#[pymethods]
impl PySweep {
    /// Sweep(spec): a built-in sweep's name or a sweep TOML file's path (a relative `base`
    /// scenario file is read beside it), or a Sweep.
    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(s) = spec.cast::<PySweep>() {
            return Ok(Self {
                sweep: s.get().sweep.clone(),
            });
        }
        if let Ok(s) = spec.cast::<PyString>() {
            let s = s.to_cow()?;
            return guarded(|| Sweep::load(&s).map_err(|e| refused("", e)))
                .map(|sweep| Self { sweep });
        }
        if let Ok(path) = spec.extract::<PathBuf>() {
            return guarded(|| from_file(&path).map_err(|e| refused("", e)))
                .map(|sweep| Self { sweep });
        }
        Err(refused(
            "sweep",
            format!(
                "expected a Sweep, a built-in sweep's name or a sweep file's path, got a Python {}",
                convert::type_name(spec)
            ),
        ))
    }

    /// A built-in sweep by name (see `SWEEPS`).
    #[staticmethod]
    fn builtin(name: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name = convert::string(name, "name")?;
        let Some(text) = cotransport_sweep::builtin::text(&name) else {
            return Err(refused(
                "sweep",
                format!(
                    "no built-in {name:?} (one of {})",
                    cotransport_sweep::builtin::NAMES.join(", ")
                ),
            ));
        };
        guarded(|| Sweep::from_toml(text).map_err(|e| refused("", e))).map(|sweep| Self { sweep })
    }

    /// A sweep TOML file; a relative `base` scenario file is read beside it (errors:
    /// `PATH: <field>: <why>`).
    #[staticmethod]
    fn from_file(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = convert::path(path, "path")?;
        guarded(|| from_file(&path).map_err(|e| refused("", e))).map(|sweep| Self { sweep })
    }

    /// A sweep from TOML text; a relative `base` scenario file is read from `dir` (default: the
    /// current folder). Errors: `<field>: <why>` (`vary[0].low: …`).
    #[staticmethod]
    #[pyo3(signature = (text, dir = None))]
    fn from_toml(text: &Bound<'_, PyAny>, dir: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let text = convert::string(text, "text")?;
        let dir = match given(dir) {
            Some(d) => convert::path(d, "dir")?,
            None => PathBuf::from("."),
        };
        guarded(|| Sweep::from_toml_in(&text, &dir).map_err(|e| refused("", e)))
            .map(|sweep| Self { sweep })
    }

    /// A sweep rebuilt from its `canonical` text (what `sweep.json` keeps): the sweep file and
    /// its base scenario, without reading any file. What each Dask worker builds its sweep from.
    #[staticmethod]
    fn from_canonical(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = convert::string(text, "text")?;
        guarded(|| Sweep::from_canonical(&text).map_err(|e| refused("", e)))
            .map(|sweep| Self { sweep })
    }

    /// The sweep's name.
    #[getter]
    fn name(&self) -> &str {
        self.sweep.name()
    }

    /// The sweep's sha256 hash (of its canonical text), as `sweep.json` gives it.
    #[getter]
    fn hash(&self) -> &str {
        self.sweep.hash()
    }

    /// The canonical text: the sweep file and its base scenario as TOML. `from_canonical` gives
    /// the same sweep back, with the same hash.
    #[getter]
    fn canonical(&self) -> &str {
        self.sweep.canonical()
    }

    /// The table's parameter columns, one per `vary` entry, in order.
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.sweep.param_columns()
    }

    /// Number of runs.
    fn __len__(&self) -> usize {
        self.sweep.len()
    }

    /// Run `index`'s scenario: the base with the run's overrides applied (its name is
    /// `<sweep>#<index>`); refused as the run would be.
    fn scenario(&self, index: &Bound<'_, PyAny>) -> PyResult<PyScenario> {
        let i = self.index(index, "index")?;
        let sweep = &self.sweep;
        let scenario = guarded(|| sweep.scenario(i).map_err(|e| refused("", e)))?;
        Ok(PyScenario { scenario })
    }

    /// Runs run `index` (no files), without the GIL, and returns its row as a dict: `run`,
    /// `parameters`, `status`, `metrics` (None if it did not finish), `error`, `wall_s`, and
    /// the sweep's hash under `sweep`. Never raises for what the run does (a refused or
    /// diverged run is a row saying so); an index out of the sweep is refused.
    /// With `allocator` (a callable `allocator(desired, problem) -> commands`), every agent
    /// allocates through it.
    #[pyo3(signature = (index, allocator = None))]
    fn run_one<'py>(
        &self,
        py: Python<'py>,
        index: &Bound<'py, PyAny>,
        allocator: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let i = self.index(index, "index")?;
        let factory = factory(allocator)?;
        let sweep = &self.sweep;
        let row = py.detach(|| {
            guarded(|| Ok(with_method(factory.as_ref(), |m| run_one_with(sweep, i, m))))
        })?;
        self.row_to_python(py, &row)
    }

    /// Runs the runs `start, start + 1, …, stop − 1` one after another on this thread (no
    /// files), without the GIL, and returns their rows as `run_one` does: one task's batch
    /// when the runs are spread over a cluster. A range outside the sweep is refused.
    #[pyo3(signature = (start, stop, allocator = None))]
    fn run_batch<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'py, PyAny>,
        stop: &Bound<'py, PyAny>,
        allocator: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyList>> {
        let factory = factory(allocator)?;
        let a = self.index(start, "start")?;
        let b: usize = stop
            .extract()
            .map_err(|_| refused("stop", "must be a whole number"))?;
        if b <= a || b > self.sweep.len() {
            return Err(refused(
                "stop",
                format!(
                    "must be in ({a}, {}] (the sweep has {} runs), got {b}",
                    self.sweep.len(),
                    self.sweep.len()
                ),
            ));
        }
        let sweep = &self.sweep;
        let rows = py.detach(|| {
            guarded(|| {
                Ok(with_method(factory.as_ref(), |m| {
                    (a..b)
                        .map(|i| run_one_with(sweep, i, m))
                        .collect::<Vec<_>>()
                }))
            })
        })?;
        self.rows_to_python(py, &rows)
    }

    /// Runs the sweep here on `jobs` threads (default: every core), without the GIL, and
    /// returns its rows (dicts, in run order). With `shard="K/N"` only that shard's runs. With
    /// `out`, runs into that folder as `cotransport sweep --out` does — journal, resuming,
    /// every output file — and returns the folder's rows. With `allocator` (a callable
    /// `allocator(desired, problem) -> commands`) every agent of every run allocates through it
    /// (the runs' threads take turns holding the GIL for its calls); the folder records it.
    #[pyo3(signature = (out = None, jobs = None, shard = None, allocator = None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        out: Option<&Bound<'py, PyAny>>,
        jobs: Option<&Bound<'py, PyAny>>,
        shard: Option<&Bound<'py, PyAny>>,
        allocator: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyList>> {
        let factory = factory(allocator)?;
        let out = given(out).map(|o| convert::path(o, "out")).transpose()?;
        let jobs = self::jobs(jobs)?;
        let shard = self::shard(shard)?;
        let sweep = &self.sweep;
        let rows = py.detach(|| {
            guarded(|| match &out {
                Some(dir) => {
                    let options = Options { jobs, shard };
                    with_method(factory.as_ref(), |m| {
                        cotransport_sweep::execute_with(sweep, dir, &options, m, &|_, _| {})
                    })
                    .map_err(|e| refused("", e))?;
                    let (_, mut rows) =
                        journal::read(&dir.join(journal::FILE)).map_err(|e| refused("", e))?;
                    rows.sort_by_key(|r| r.run);
                    Ok(rows)
                }
                None => {
                    let wanted: Vec<usize> = match shard {
                        Some(s) => s.indices(sweep.len()),
                        None => (0..sweep.len()).collect(),
                    };
                    let work = || -> Vec<Row> {
                        with_method(factory.as_ref(), |m| {
                            wanted
                                .par_iter()
                                .map(|&i| run_one_with(sweep, i, m))
                                .collect()
                        })
                    };
                    match jobs {
                        Some(n) => Ok(rayon::ThreadPoolBuilder::new()
                            .num_threads(n)
                            .build()
                            .map_err(|e| refused("jobs", e))?
                            .install(work)),
                        None => Ok(work()),
                    }
                }
            })
        })?;
        self.rows_to_python(py, &rows)
    }

    /// Writes the folder of `rows` (row dicts from `run_one` or `run`, gathered in any order)
    /// into `out`, as `cotransport sweep --out` would for the same runs: `runs.parquet`,
    /// `runs.csv`, `columns.json`, `sweep.json`, the summary and figures, `timing.csv`, and a
    /// `journal.jsonl` (so `cotransport sweep merge` can join it). With `shard="K/N"` the rows
    /// are that shard's. Refuses rows of another sweep, runs out of it or given twice, naming
    /// the row. Returns the files written.
    /// With `allocator`, the callable the rows were flown by: the folder records its name.
    #[pyo3(signature = (out, rows, shard = None, allocator = None))]
    fn write(
        &self,
        py: Python<'_>,
        out: &Bound<'_, PyAny>,
        rows: &Bound<'_, PyAny>,
        shard: Option<&Bound<'_, PyAny>>,
        allocator: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<PathBuf>> {
        let name = factory(allocator)?.map(|f| f.name());
        let out = convert::path(out, "out")?;
        let shard = self::shard(shard)?;
        let rows = self.rows(rows)?;
        if let Some(s) = shard
            && let Some(r) = rows.iter().find(|r| !s.contains(r.run as usize))
        {
            return Err(refused(
                "rows",
                format!("run {} is not in shard {s}", r.run),
            ));
        }
        let sweep = &self.sweep;
        py.detach(|| {
            guarded(|| {
                std::fs::create_dir_all(&out).map_err(|e| {
                    refused("out", format!("{} cannot be created: {e}", out.display()))
                })?;
                let mut files = vec![
                    journal::write(
                        &out,
                        &Header::new(sweep.hash(), sweep.len(), shard).with_allocator(name),
                        &rows,
                    )
                    .map_err(|e| refused("", e))?,
                ];
                files.extend(
                    output::write_all(&out, sweep, rows, shard, name)
                        .map_err(|e| refused("", e))?,
                );
                Ok(files)
            })
        })
    }

    /// The table of `rows` (row dicts, any order; checked as `write` checks them): a dict from
    /// each column's name, in the table's order, to its values — numbers (int and float
    /// columns) as float64 arrays with NaN where a run has no value, booleans and text as lists
    /// (None where missing). The same values `runs.parquet` and `runs.csv` hold.
    fn table<'py>(
        &self,
        py: Python<'py>,
        rows: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rows = self.rows(rows)?;
        let sweep = &self.sweep;
        let table = guarded(|| Table::from_rows(sweep, rows).map_err(|e| refused("", e)))?;
        let out = PyDict::new(py);
        for c in table.columns {
            match c.data {
                Data::Int(v) => out.set_item(
                    &c.name,
                    PyArray1::from_vec(
                        py,
                        v.into_iter()
                            .map(|x| x.map_or(f64::NAN, |x| x as f64))
                            .collect(),
                    ),
                )?,
                Data::Float(v) => out.set_item(
                    &c.name,
                    PyArray1::from_vec(py, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()),
                )?,
                Data::Bool(v) => out.set_item(&c.name, v)?,
                Data::Text(v) => out.set_item(&c.name, v)?,
            }
        }
        Ok(out)
    }

    /// The table's data dictionary (what `columns.json` holds): one dict per column with its
    /// `name`, `type`, `unit`, `nullable` and `description`.
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sweep = &self.sweep;
        let text = guarded(|| {
            Table::from_rows(sweep, Vec::new())
                .map(|t| t.dictionary_json())
                .map_err(|e| refused("", e))
        })?;
        py.import("json")?.getattr("loads")?.call1((text,))
    }

    fn __repr__(&self) -> String {
        format!(
            "Sweep({:?}: {} runs, {})",
            self.sweep.name(),
            self.sweep.len(),
            self.sweep.hash().get(..19).unwrap_or(self.sweep.hash())
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PySweep>()
            .is_ok_and(|o| o.get().sweep.hash() == self.sweep.hash())
    }

    /// Pickled as its canonical text (so a Sweep can be sent to another process).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from = slf.get_type().getattr("from_canonical")?;
        Ok((from, (slf.get().sweep.canonical().to_owned(),)))
    }
}
