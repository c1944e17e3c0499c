//! A Python callable as an allocation method: `allocator(desired, problem) -> commands`, numpy in
//! and out, flown by `run(..., allocator=)` and `Team(..., allocator=)` in place of the
//! scenario's `[allocation] method`. `desired` is the wrench the agent asks of its vehicle (6,
//! vehicle frame, about its centre of mass, N and N m), `problem` the agent's
//! [`PyProblem`]. Every answer is checked: the wrong number of commands, a non-finite command or
//! one outside its bounds (by more than [`ON_BOUND_RTOL`] of its range) is refused, not clipped,
//! and so is an exception raised inside the callable; the run or the team's tick then stops
//! with an error naming the agent and the tick.

use std::collections::HashSet;
use std::sync::{Mutex, OnceLock};

use cotransport_alloc::allocator::{ON_BOUND_RTOL, check_desired};
use cotransport_alloc::{AllocError, Allocation, AllocationProblem, Allocator, Status};
use cotransport_sim::SimError;
use nalgebra::{DVector, Vector6};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::convert;

/// `cotransport.AllocationProblem`: one agent's allocation problem, as a Python allocator is
/// handed it with each wrench.
#[pyclass(module = "cotransport", name = "AllocationProblem", frozen)]
pub struct PyProblem {
    problem: AllocationProblem,
    agent: usize,
}

#[pymethods]
impl PyProblem {
    /// The agent's index in the scenario.
    #[getter]
    fn agent(&self) -> usize {
        self.agent
    }

    /// Number of actuators.
    fn __len__(&self) -> usize {
        self.problem.len()
    }

    /// The effectiveness matrix `B` (6 × k, vehicle frame, about its centre of mass): the
    /// wrench per unit of each command.
    fn effectiveness<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = &self.problem.effectiveness.matrix;
        let flat = (0..6)
            .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
            .collect();
        convert::matrix(py, flat, 6, m.ncols())
    }

    /// The command bounds `(lower, upper)`, each of k entries (rotor: ω², rad²/s²; thruster:
    /// N; wheel: N m).
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let e = &self.problem.effectiveness;
        (
            PyArray1::from_slice(py, e.lower.as_slice()),
            PyArray1::from_slice(py, e.upper.as_slice()),
        )
    }

    /// The scenario's allocation weights (`axis`, `regularization`, `actuator`, `preferred`).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.problem.weights)
    }

    /// The unconstrained minimizer `A⁺ b` of the weighted problem for `desired` (what each
    /// actuator would be asked for without limits).
    fn unconstrained<'py>(
        &self,
        py: Python<'py>,
        desired: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let w = convert::wrench(desired, "desired")?;
        Ok(PyArray1::from_slice(
            py,
            self.problem.unconstrained(&w).as_slice(),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "AllocationProblem(agent={}, actuators={})",
            self.agent,
            self.problem.len()
        )
    }
}

/// The callable's name for reports (`__qualname__`, else `__name__`, else `python`), kept for
/// the life of the process (each distinct name once: `Allocator::name` is `&'static str`).
fn method_name(callable: &Bound<'_, PyAny>) -> &'static str {
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let name: String = ["__qualname__", "__name__"]
        .iter()
        .find_map(|a| callable.getattr(*a).ok()?.extract().ok())
        .unwrap_or_else(|| "python".to_owned());
    let mut names = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    match names.get(name.as_str()) {
        Some(n) => n,
        None => {
            let leaked: &'static str = Box::leak(name.into_boxed_str());
            names.insert(leaked);
            leaked
        }
    }
}

/// One agent's allocator calling the Python callable.
pub struct Callable {
    callable: Py<PyAny>,
    problem: AllocationProblem,
    handed: Py<PyProblem>,
    name: &'static str,
}

impl Callable {
    /// The callable's answer for `desired`, checked (length, finite, bounds).
    fn call(&self, desired: &Vector6<f64>) -> Result<DVector<f64>, AllocError> {
        let bad = |reason: String| AllocError::Invalid {
            field: format!("allocator {:?}", self.name),
            reason,
        };
        let k = self.problem.len();
        let commands = Python::attach(|py| -> Result<Vec<f64>, AllocError> {
            let w = PyArray1::from_slice(py, desired.as_slice());
            let answer = self
                .callable
                .call1(py, (w, self.handed.clone_ref(py)))
                .map_err(|e| bad(format!("raised {e}")))?;
            let answer = answer.bind(py);
            if let Ok(a) = answer.extract::<PyReadonlyArray1<'_, f64>>() {
                return Ok(a.as_array().to_vec());
            }
            answer.extract::<Vec<f64>>().map_err(|_| {
                bad(format!(
                    "returned {}, not {k} commands (a 1-D float array or a sequence of numbers)",
                    convert::type_name(answer)
                ))
            })
        })?;
        if commands.len() != k {
            return Err(bad(format!(
                "returned {} commands for the vehicle's {k} actuators",
                commands.len()
            )));
        }
        let e = &self.problem.effectiveness;
        for (j, &u) in commands.iter().enumerate() {
            if !u.is_finite() {
                return Err(bad(format!("returned command {j} = {u}")));
            }
            let tol = ON_BOUND_RTOL * (e.upper[j] - e.lower[j]);
            if u < e.lower[j] - tol || u > e.upper[j] + tol {
                return Err(bad(format!(
                    "returned command {j} = {u:e} outside its bounds [{:e}, {:e}] (refused, \
                     not clipped)",
                    e.lower[j], e.upper[j]
                )));
            }
        }
        Ok(DVector::from_vec(commands))
    }
}

impl Allocator for Callable {
    fn name(&self) -> &'static str {
        self.name
    }

    fn problem(&self) -> &AllocationProblem {
        &self.problem
    }

    /// The callable's answer; one it refuses ([`Self::allocate_into`] says why) falls back to
    /// the clipped pseudo-inverse (`Status::FellBack`). Missions and teams call
    /// `allocate_into`, which stops instead.
    fn solve(&mut self, desired: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        match self.call(desired) {
            Ok(u) => (u, Status::Solved, 0),
            Err(e) => (
                self.problem.clipped_unconstrained(desired),
                Status::FellBack(e.to_string()),
                0,
            ),
        }
    }

    fn allocate_into(
        &mut self,
        desired: &Vector6<f64>,
        out: &mut Allocation,
    ) -> Result<(), AllocError> {
        check_desired(desired)?;
        out.commands = self.call(desired)?;
        out.record(&self.problem, desired, Status::Solved, 0);
        Ok(())
    }
}

/// The factory of [`Callable`]s for `callable` (checked to be callable), one per agent.
pub struct Factory {
    callable: Py<PyAny>,
    name: &'static str,
}

impl Factory {
    /// Refuses a value that is not callable, as `allocator: …`.
    pub fn new(callable: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !callable.is_callable() {
            return Err(convert::refused(
                "allocator",
                format!(
                    "expected a callable allocator(desired, problem) -> commands, got {}",
                    convert::type_name(callable)
                ),
            ));
        }
        Ok(Self {
            callable: callable.clone().unbind(),
            name: method_name(callable),
        })
    }

    /// The method's name in reports (the callable's `__qualname__`).
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Agent `agent`'s allocator for `problem`.
    pub fn build(
        &self,
        agent: usize,
        problem: AllocationProblem,
    ) -> Result<Box<dyn Allocator + Send>, SimError> {
        Python::attach(|py| {
            let handed = Py::new(
                py,
                PyProblem {
                    problem: problem.clone(),
                    agent,
                },
            )
            .map_err(|e| SimError::invalid("allocator", e.to_string()))?;
            Ok(Box::new(Callable {
                callable: self.callable.clone_ref(py),
                problem,
                handed,
                name: self.name,
            }) as Box<dyn Allocator + Send>)
        })
    }
}
