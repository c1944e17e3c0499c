//! `cotransport.Scenario`: a mission scenario, built in, from a file or TOML text, and changed
//! field by field by path (`{"events[0].agent": 2}`), refused with the CLI's one-line messages.

use std::path::PathBuf;

use cotransport_sim::Scenario;
use cotransport_sim::scenario::{self, BUILTIN};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{self, refused};
use crate::guard::guarded;

/// A mission scenario, validated.
#[pyclass(module = "cotransport", name = "Scenario", frozen)]
pub struct PyScenario {
    pub(crate) scenario: Scenario,
}

impl PyScenario {
    /// A scenario from what `run` takes: a `Scenario`, or a built-in name or TOML file path.
    pub(crate) fn from_spec(spec: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        if let Ok(s) = spec.cast::<PyScenario>() {
            return Ok(s.get().scenario.clone());
        }
        if let Ok(s) = spec.cast::<PyString>() {
            let s = s.to_cow()?;
            return guarded(|| Scenario::load(&s).map_err(|e| refused("", e)));
        }
        if let Ok(path) = spec.extract::<PathBuf>() {
            return guarded(|| Scenario::from_file(&path).map_err(|e| refused("", e)));
        }
        Err(refused(
            "scenario",
            format!(
                "expected a Scenario, a built-in name or a TOML file path, got a Python {}",
                convert::type_name(spec)
            ),
        ))
    }

    /// [`Self::from_spec`], or the default mission when `spec` is absent or `None`.
    pub(crate) fn from_optional(spec: Option<&Bound<'_, PyAny>>) -> PyResult<Scenario> {
        match spec {
            Some(s) if !s.is_none() => Self::from_spec(s),
            _ => guarded(|| Scenario::builtin(scenario::DEFAULT).map_err(|e| refused("", e))),
        }
    }
}

#[pymethods]
impl PyScenario {
    /// Scenario(spec="paper-hexarotor"): a built-in name (see `SCENARIOS`) or a TOML file path.
    #[new]
    #[pyo3(signature = (spec = None))]
    fn new(spec: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self {
            scenario: Self::from_optional(spec)?,
        })
    }

    /// A built-in scenario by name.
    #[staticmethod]
    fn builtin(name: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name = convert::string(name, "name")?;
        let scenario = guarded(|| Scenario::builtin(&name).map_err(|e| refused("", e)))?;
        Ok(Self { scenario })
    }

    /// A scenario TOML file (errors: `PATH: <field> (line n): <why>`).
    #[staticmethod]
    fn from_file(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = convert::path(path, "path")?;
        let scenario = guarded(|| Scenario::from_file(&path).map_err(|e| refused("", e)))?;
        Ok(Self { scenario })
    }

    /// A scenario from TOML text (errors: `<field> (line n): <why>`).
    #[staticmethod]
    fn from_toml(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = convert::string(text, "text")?;
        let scenario = guarded(|| Scenario::from_toml(&text).map_err(|e| refused("", e)))?;
        Ok(Self { scenario })
    }

    /// The commented TOML text of a built-in scenario (what `cotransport scenario show NAME`
    /// prints).
    #[staticmethod]
    fn builtin_text(name: &Bound<'_, PyAny>) -> PyResult<&'static str> {
        scenario::builtin_text(&convert::string(name, "name")?).map_err(|e| refused("", e))
    }

    /// This scenario with each field path set to its value, validated as the same edit to the
    /// file would be: `s.with_overrides({"events[0].agent": 2, "controller.k[3]": 99.0})`.
    /// Values: bool, int, float, str, list, dict (numpy arrays and scalars as their Python
    /// equivalents). Errors name the path: `events[0].agent: no agent 7 (the team has 4)`.
    fn with_overrides(&self, overrides: &Bound<'_, PyAny>) -> PyResult<Self> {
        let overrides = overrides.cast::<PyDict>().map_err(|_| {
            refused(
                "overrides",
                format!(
                    "expected a dict of field paths, got a Python {}",
                    convert::type_name(overrides)
                ),
            )
        })?;
        let mut pairs: Vec<(String, toml::Value)> = Vec::with_capacity(overrides.len());
        for (k, v) in overrides.iter() {
            let Ok(path) = k.cast::<PyString>() else {
                return Err(refused(
                    "overrides",
                    format!(
                        "field paths must be strings, got a Python {}",
                        convert::type_name(&k)
                    ),
                ));
            };
            let path = path.to_cow()?.into_owned();
            let value = convert::tree(&v, &path)?.into_toml(&path)?;
            pairs.push((path, value));
        }
        let base = &self.scenario;
        let scenario = guarded(|| {
            base.with_overrides(pairs.iter().map(|(p, v)| (p.as_str(), v.clone())))
                .map_err(|e| refused("", e))
        })?;
        Ok(Self { scenario })
    }

    /// The scenario's name (the default output folder's).
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// Simulated duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration
    }

    /// Number of agents.
    #[getter]
    fn agents(&self) -> usize {
        self.scenario.agents.len()
    }

    /// The scenario as TOML (parses back to the same scenario).
    fn to_toml(&self) -> PyResult<String> {
        self.scenario.to_toml().map_err(|e| refused("", e))
    }

    /// The scenario as a MuJoCo scene (MJCF text, `cotransport export-mjcf`'s): the payload's
    /// free body, one welded body per agent, and one actuator `agent<i>_u<j>` per actuator whose
    /// control is the allocator's command `j` of agent `i` (rotor: squared speed, rad²/s²;
    /// thruster: N; reaction wheel: N m); the keyframe `initial` is the initial state.
    fn to_mjcf(&self) -> PyResult<String> {
        cotransport_sim::mjcf::scene(&self.scenario).map_err(|e| refused("", e))
    }

    /// The scenario as a dict (the TOML's tables and values).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.scenario)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}: {} agents, {} s)",
            self.scenario.name,
            self.scenario.agents.len(),
            self.scenario.duration
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().scenario == self.scenario)
    }
}

/// The built-in scenarios' names.
pub fn names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}
