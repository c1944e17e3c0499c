//! `cotransport.run`: a mission end to end on the rigid plant, without the GIL; its summary and
//! saturation report as dicts and its trajectory as numpy arrays, one per CSV column, with the
//! columns' data dictionary.

use std::path::PathBuf;

use cotransport_alloc::AllocationProblem;
use cotransport_sim::component::AllocatorFactory;
use cotransport_sim::report::{columns, saturation};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::callable;
use crate::convert::{self, refused};
use crate::guard::guarded;
use crate::scenario::PyScenario;

/// A finished mission.
#[pyclass(module = "cotransport", name = "Run", frozen)]
pub struct PyRun {
    /// The summary (what `summary.json` holds), a dict.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The saturation report (what `saturation.json` holds), a dict.
    #[pyo3(get)]
    saturation: Py<PyAny>,
    /// The trajectory: a dict from each `trajectory.csv` column name to a float64 array with
    /// one value per control tick, in the CSV's column order.
    #[pyo3(get)]
    trajectory: Py<PyAny>,
    /// The trajectory's data dictionary: one dict per column, in order, with its `name`,
    /// `quantity`, `unit`, `frame` and `point` (what `trajectory.columns.json` lists).
    #[pyo3(get)]
    columns: Py<PyAny>,
    /// Wall time and real-time factor (what `timing.json` holds), a dict.
    #[pyo3(get)]
    timing: Py<PyAny>,
    /// The files written (empty without `out`).
    #[pyo3(get)]
    files: Vec<PathBuf>,
}

#[pymethods]
impl PyRun {
    fn __repr__(&self, py: Python<'_>) -> String {
        let n = self
            .trajectory
            .bind(py)
            .cast::<PyDict>()
            .map(|d| d.len())
            .unwrap_or(0);
        format!("Run({n} trajectory columns, {} files)", self.files.len())
    }
}

/// run(scenario="paper-hexarotor", plant="rigid", out=None): simulates the scenario (a
/// `Scenario`, a built-in name or a TOML file path) end to end without holding the GIL, and,
/// with `out`, writes the run's files there as `cotransport run --out` does. Only our rigid
/// plant is available from Python (the MuJoCo plant needs the CLI built with the `mujoco`
/// feature).
/// With `allocator`, a callable `allocator(desired, problem) -> commands`, every agent's
/// wrench goes through it instead of the scenario's `[allocation] method` (refused answers
/// stop the run, naming the agent and the tick).
#[pyfunction]
#[pyo3(signature = (scenario = None, plant = None, out = None, allocator = None))]
pub fn run(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    plant: Option<&Bound<'_, PyAny>>,
    out: Option<&Bound<'_, PyAny>>,
    allocator: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRun> {
    let factory = match allocator {
        Some(a) if !a.is_none() => Some(callable::Factory::new(a)?),
        _ => None,
    };
    let plant = match plant {
        Some(p) if !p.is_none() => convert::string(p, "plant")?,
        _ => "rigid".to_owned(),
    };
    let out: Option<PathBuf> = match out {
        Some(o) if !o.is_none() => Some(convert::path(o, "out")?),
        _ => None,
    };
    let scenario = PyScenario::from_optional(scenario)?;
    match plant.as_str() {
        "rigid" => {}
        "mujoco" | "mujoco-actuated" => {
            return Err(refused(
                "plant",
                format!(
                    "{plant} is not available from Python: the package is built without the \
                     mujoco feature (use `cargo run --release --features mujoco -- run SCENARIO \
                     --plant {plant}`, or step the exported scene with MuJoCo's own Python \
                     package and cotransport.Team)"
                ),
            ));
        }
        other => {
            return Err(refused(
                "plant",
                format!(
                    "unknown plant {other:?} (rigid; mujoco and mujoco-actuated from the CLI only)"
                ),
            ));
        }
    }
    let (run, table, report) = py.detach(|| {
        guarded(|| {
            let build = factory
                .as_ref()
                .map(|f| move |i: usize, problem: AllocationProblem| f.build(i, problem));
            let allocators: Option<AllocatorFactory<'_>> = build.as_ref().map(|b| b as _);
            let run = cotransport_sim::run_with(
                &scenario,
                None,
                allocators,
                out.as_deref(),
                &mut |_, _| {},
            )
            .map_err(|e| refused("", e))?;
            let table = columns::table(&run.outcome).map_err(|e| refused("", e))?;
            let report: serde_json::Value = serde_json::from_str(&saturation::json(
                &run.summary.saturation,
                &run.outcome.saturation,
            ))
            .map_err(|e| refused("saturation.json", e))?;
            Ok((run, table, report))
        })
    })?;
    let trajectory = PyDict::new(py);
    let dictionary = convert::to_python(py, &table.columns)?.unbind();
    for (column, values) in table.columns.iter().zip(table.values) {
        trajectory.set_item(&column.name, PyArray1::from_vec(py, values))?;
    }
    Ok(PyRun {
        summary: convert::to_python(py, &run.summary)?.unbind(),
        saturation: convert::to_python(py, &report)?.unbind(),
        trajectory: trajectory.into_any().unbind(),
        columns: dictionary,
        timing: convert::to_python(py, &run.timing)?.unbind(),
        files: run.files,
    })
}
