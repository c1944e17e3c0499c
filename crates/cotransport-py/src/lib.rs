//! The Python extension module `cotransport._cotransport` (re-exported as `cotransport`): the
//! allocators, vehicles and their analyses, the allocation benchmark, scenarios, missions, the robots' controllers as a
//! component to step (`Team`), Monte-Carlo sweeps and the proof-property checks a function call
//! away, numpy arrays in and out.
//!
//! Built by maturin (`crates/cotransport-py/pyproject.toml`; `scripts/setup-python.sh`), abi3
//! for CPython ≥ 3.9. A workspace member that builds without a Python interpreter (see
//! `README.md` beside this crate); its tests are Python's (`python/tests`, pytest).
//!
//! Every refusal is a `ValueError` carrying the library's one-line message (the CLI's, without
//! its `error: ` prefix); no Rust panic reaches Python ([`guard`]).

mod alloc_bench;
mod allocator;
mod callable;
mod convert;
pub mod guard;
mod mission;
mod scenario;
mod sweep;
mod team;
mod vehicle;
mod verify;

use pyo3::prelude::*;

/// The module: classes, functions and the name lists.
#[pymodule]
fn _cotransport(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<vehicle::PyVehicle>()?;
    m.add_class::<allocator::PyAllocator>()?;
    m.add_class::<callable::PyProblem>()?;
    m.add_class::<allocator::PyAllocation>()?;
    m.add_class::<allocator::PyAllocationBatch>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<mission::PyRun>()?;
    m.add_class::<sweep::PySweep>()?;
    m.add_class::<team::PyTeam>()?;
    m.add_class::<team::PyTeamStep>()?;
    m.add_function(wrap_pyfunction!(mission::run, m)?)?;
    m.add_function(wrap_pyfunction!(verify::verify, m)?)?;
    m.add_function(wrap_pyfunction!(alloc_bench::alloc_bench, m)?)?;
    m.add("PRESETS", cotransport_alloc::presets::NAMES.to_vec())?;
    m.add("SCENARIOS", scenario::names())?;
    m.add("SWEEPS", cotransport_sweep::builtin::NAMES.to_vec())?;
    m.add(
        "METHODS",
        cotransport_alloc::Method::ALL
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>(),
    )?;
    m.add("STATUS_NAMES", allocator::STATUS_NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
