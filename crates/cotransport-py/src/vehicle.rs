//! `cotransport.Vehicle`: a vehicle from a preset, a dict (the JSON shape `allocate --stdin`
//! reads), JSON text or a file; its effectiveness, bounds and analyses.

use std::path::PathBuf;

use cotransport_alloc::analysis::{self, AnalysisOptions};
use cotransport_alloc::request;
use cotransport_alloc::{Actuator, Effectiveness, Vehicle, presets};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyString;

use crate::convert::{self, refused};
use crate::guard::guarded;

/// A vehicle: its body, actuators and mounting, checked (every actuator valid, `B` of rank 6)
/// when it is made.
#[pyclass(module = "cotransport", name = "Vehicle", frozen)]
pub struct PyVehicle {
    pub(crate) vehicle: Vehicle,
    pub(crate) effectiveness: Effectiveness,
}

impl PyVehicle {
    /// Checks `vehicle` and keeps its effectiveness.
    pub(crate) fn checked(vehicle: Vehicle) -> PyResult<Self> {
        guarded(|| {
            let effectiveness = vehicle.effectiveness().map_err(|e| refused("", e))?;
            Ok(Self {
                vehicle,
                effectiveness,
            })
        })
    }

    /// A vehicle from a JSON file.
    fn from_path(path: PathBuf) -> PyResult<Self> {
        let vehicle = guarded(|| request::vehicle_file(&path).map_err(|e| refused("", e)))?;
        Self::checked(vehicle)
    }

    /// A vehicle from what `Vehicle(spec)` takes: a `Vehicle`, a preset name or JSON file path
    /// (`str` or path-like), or a dict.
    pub(crate) fn from_spec(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(v) = spec.cast::<PyVehicle>() {
            let v = v.get();
            return Ok(Self {
                vehicle: v.vehicle.clone(),
                effectiveness: v.effectiveness.clone(),
            });
        }
        if let Ok(s) = spec.cast::<PyString>() {
            let s = s.to_cow()?;
            let vehicle = guarded(|| request::load_vehicle(&s).map_err(|e| refused("", e)))?;
            return Self::checked(vehicle);
        }
        if spec.cast::<pyo3::types::PyDict>().is_ok() {
            return Self::from_dict(spec);
        }
        if let Ok(path) = spec.extract::<PathBuf>() {
            return Self::from_path(path);
        }
        Err(refused(
            "vehicle",
            format!(
                "expected a preset name, a file path or a dict, got a Python {}",
                convert::type_name(spec)
            ),
        ))
    }
}

#[pymethods]
impl PyVehicle {
    /// Vehicle(spec): a preset name (see `PRESETS`), a path to a JSON vehicle file, or a dict in
    /// the JSON shape `cotransport allocate --stdin` reads under "vehicle".
    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_spec(spec)
    }

    /// A preset by name.
    #[staticmethod]
    fn preset(name: &Bound<'_, PyAny>) -> PyResult<Self> {
        let name = convert::string(name, "name")?;
        let vehicle = guarded(|| presets::by_name(&name).map_err(|e| refused("", e)))?;
        Self::checked(vehicle)
    }

    /// A vehicle from a JSON file (errors: `vehicle file PATH: <field>: <why>`).
    #[staticmethod]
    fn from_file(path: &Bound<'_, PyAny>) -> PyResult<Self> {
        let path = convert::path(path, "path")?;
        Self::from_path(path)
    }

    /// A vehicle from JSON text (errors name the field, line and column).
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = convert::string(text, "text")?;
        let vehicle = guarded(|| request::parse_json(&text, "", true).map_err(|e| refused("", e)))?;
        Self::checked(vehicle)
    }

    /// A vehicle from a dict (errors name the field: `actuators[3].k_f: …`).
    #[staticmethod]
    fn from_dict(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let json = convert::tree(value, "")?.into_json("")?;
        let vehicle = guarded(|| request::from_value(json, "").map_err(|e| refused("", e)))?;
        Self::checked(vehicle)
    }

    /// The vehicle's name.
    #[getter]
    fn name(&self) -> &str {
        &self.vehicle.name
    }

    /// Mass, kg.
    #[getter]
    fn mass(&self) -> f64 {
        self.vehicle.body.mass()
    }

    /// Each actuator's kind: "rotor", "thruster" or "wheel".
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        self.vehicle
            .actuators
            .iter()
            .map(|a| match a {
                Actuator::Rotor { .. } => "rotor",
                Actuator::Thruster { .. } => "thruster",
                Actuator::ReactionWheel { .. } => "wheel",
            })
            .collect()
    }

    /// Each actuator's command unit ("rad²/s²", "N", "N m").
    #[getter]
    fn units(&self) -> Vec<&'static str> {
        self.vehicle
            .actuators
            .iter()
            .map(Actuator::command_unit)
            .collect()
    }

    /// Number of actuators k.
    fn __len__(&self) -> usize {
        self.effectiveness.len()
    }

    /// B, the (6, k) effectiveness: wrench [f; τ] (vehicle frame, about its centre of mass, N and
    /// N m) per unit command.
    fn effectiveness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = &self.effectiveness.matrix;
        let k = m.ncols();
        let flat: Vec<f64> = (0..6)
            .flat_map(|r| (0..k).map(move |c| m[(r, c)]))
            .collect();
        Ok(convert::matrix(py, flat, 6, k)?.into_any())
    }

    /// (u_min, u_max): the command bounds, each of shape (k,).
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        (
            PyArray1::from_slice(py, self.effectiveness.lower.as_slice()),
            PyArray1::from_slice(py, self.effectiveness.upper.as_slice()),
        )
    }

    /// The vehicle as a dict (the JSON shape `Vehicle.from_dict` reads back).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.vehicle)
    }

    /// The vehicle as JSON text (what a vehicle file holds).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.vehicle).map_err(|e| refused("vehicle", e))
    }

    /// What `cotransport vehicle NAME --json` computes, as a dict: rank and conditioning of B,
    /// hover margin, per-axis limits, roll / pitch / yaw authority at the thrusts (N; default the
    /// hover thrust and 25, 50, 75 % of the largest +f_z), the attainable sets' facets and
    /// sections. gravity in m/s² (0 for a space vehicle at rest).
    #[pyo3(signature = (gravity = None, thrusts = None))]
    fn analyse<'py>(
        &self,
        py: Python<'py>,
        gravity: Option<&Bound<'py, PyAny>>,
        thrusts: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let gravity = gravity_arg(gravity)?;
        let thrusts = match thrusts {
            Some(t) if !t.is_none() => Some(convert::floats(t, "thrusts")?),
            _ => None,
        };
        let options = AnalysisOptions { gravity, thrusts };
        let vehicle = &self.vehicle;
        let a = py.detach(|| {
            guarded(|| analysis::analyse(vehicle, &options).map_err(|e| refused("", e)))
        })?;
        convert::to_python(py, &a)
    }

    /// The attainable roll–pitch torque at hover thrust and zero yaw torque as SVG text (what
    /// `cotransport vehicle NAME --svg FILE` writes).
    #[pyo3(signature = (gravity = None))]
    fn torque_svg(&self, py: Python<'_>, gravity: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
        let options = AnalysisOptions {
            gravity: gravity_arg(gravity)?,
            thrusts: None,
        };
        let vehicle = &self.vehicle;
        py.detach(|| {
            guarded(|| {
                analysis::analyse(vehicle, &options)
                    .and_then(|a| a.torque_svg())
                    .map_err(|e| refused("", e))
            })
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle({:?}: {} actuators, {} kg)",
            self.vehicle.name,
            self.effectiveness.len(),
            self.vehicle.body.mass()
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyVehicle>()
            .is_ok_and(|o| o.get().vehicle == self.vehicle)
    }
}

/// Gravity in m/s² (default standard gravity).
fn gravity_arg(g: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
    match g {
        Some(g) if !g.is_none() => convert::float(g, "gravity"),
        _ => Ok(analysis::STANDARD_GRAVITY),
    }
}
