//! `cotransport.Allocator`, `Allocation` and `AllocationBatch`: one vehicle's allocation QP,
//! built once, solving one wrench or an `(N, 6)` batch (no Python work per row).

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use cotransport_alloc::request::{self, Reply};
use cotransport_alloc::{
    Actuator, Allocation, AllocationProblem, Allocator, BoundState, Method, Status, Weights,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;

use crate::convert::{self, refused};
use crate::guard::guarded;
use crate::vehicle::PyVehicle;

/// The names of the status codes of [`PyAllocationBatch::status`], by code.
pub const STATUS_NAMES: [&str; 4] = ["solved", "solved_inexactly", "iteration_limit", "fell_back"];

fn status_code(s: &Status) -> u8 {
    match s {
        Status::Solved => 0,
        Status::SolvedInexactly => 1,
        Status::IterationLimit => 2,
        Status::FellBack(_) => 3,
    }
}

fn bound_code(b: BoundState) -> i8 {
    match b {
        BoundState::Lower => -1,
        BoundState::Free => 0,
        BoundState::Upper => 1,
    }
}

/// What the allocator needs of the vehicle for its answers.
struct Shape {
    name: String,
    /// Whether each actuator is a rotor (its speed is `√u`).
    rotor: Vec<bool>,
}

/// An allocator for one vehicle: the QP `min ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖²`,
/// `u_min ≤ u ≤ u_max`, set up once; each call solves for a new wrench, warm-started from the
/// last (the active set).
#[pyclass(module = "cotransport", name = "Allocator", frozen)]
pub struct PyAllocator {
    /// Locked per call: the solver keeps its warm start between calls.
    allocator: Mutex<Box<dyn Allocator + Send>>,
    method: Method,
    shape: Arc<Shape>,
    weights: Weights,
}

impl PyAllocator {
    /// The solver, for one call (a panic inside an earlier call, caught by [`guarded`], leaves
    /// the lock poisoned; the solver's state is still usable: every solve starts from bounds
    /// it checks).
    fn lock(&self) -> MutexGuard<'_, Box<dyn Allocator + Send>> {
        self.allocator
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
    }
}

#[pymethods]
impl PyAllocator {
    /// Allocator(vehicle, method="active-set", weights=None): vehicle is a `Vehicle` or anything
    /// `Vehicle(...)` takes; method one of `METHODS` ("active-set", "clarabel", "pseudo-inverse", the classic
    /// "redistributed-pseudo-inverse", "direct", "fixed-point"); weights a
    /// dict with any of "axis" (6), "regularization", "actuator" (k), "preferred" (k), as in
    /// `allocate --stdin`.
    #[new]
    #[pyo3(signature = (vehicle, method = None, weights = None))]
    fn new(
        vehicle: &Bound<'_, PyAny>,
        method: Option<&Bound<'_, PyAny>>,
        weights: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let vehicle = PyVehicle::from_spec(vehicle)?;
        let method: Method = match method {
            Some(m) if !m.is_none() => convert::string(m, "method")?
                .parse()
                .map_err(|e: String| refused("method", e))?,
            _ => Method::default(),
        };
        let weights: Weights = match weights {
            None => Weights::default(),
            Some(w) if w.is_none() => Weights::default(),
            Some(w) => {
                let json = convert::tree(w, "weights")?.into_json("weights")?;
                guarded(|| request::from_value(json, "weights").map_err(|e| refused("", e)))?
            }
        };
        let (allocator, weights) = guarded(|| {
            let problem = AllocationProblem::new(vehicle.effectiveness.clone(), &weights)
                .map_err(|e| refused("", e))?;
            let in_use = problem.weights.clone();
            Ok((method.build(problem).map_err(|e| refused("", e))?, in_use))
        })?;
        let shape = Shape {
            name: vehicle.vehicle.name.clone(),
            rotor: vehicle
                .vehicle
                .actuators
                .iter()
                .map(|a| matches!(a, Actuator::Rotor { .. }))
                .collect(),
        };
        Ok(Self {
            allocator: Mutex::new(allocator),
            method,
            shape: Arc::new(shape),
            weights,
        })
    }

    /// The method's name (one of `METHODS`).
    #[getter]
    fn method(&self) -> &'static str {
        self.method.name()
    }

    /// The vehicle's name.
    #[getter]
    fn vehicle(&self) -> &str {
        &self.shape.name
    }

    /// The weights in use, as a dict: `axis` (W_w), `regularization` (ε), and the lists in use
    /// even where the given weights left them empty: `actuator` (W_u, by default
    /// 1/(u_max − u_min)) and `preferred` (u_pref, by default the command nearest zero in range).
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_python(py, &self.weights)
    }

    /// cond([W_w B; √ε W_u]), the stacked least-squares matrix the exact solvers factor.
    #[getter]
    fn condition(&self) -> f64 {
        self.lock().problem().condition
    }

    /// Number of actuators k.
    fn __len__(&self) -> usize {
        self.shape.rotor.len()
    }

    /// Allocates one desired wrench [f_x, f_y, f_z, τ_x, τ_y, τ_z] (vehicle frame, about its
    /// centre of mass, N and N m). Refuses a non-finite component or one whose objective
    /// overflows, as the CLI does.
    fn allocate(&self, wrench: &Bound<'_, PyAny>) -> PyResult<PyAllocation> {
        let w = convert::wrench(wrench, "wrench")?;
        let mut allocator = self.lock();
        let allocation = guarded(|| {
            let a = allocator.allocate(&w).map_err(|e| refused("", e))?;
            request::check_objective(&a, &w).map_err(|e| refused("", e))?;
            Ok(a)
        })?;
        Ok(PyAllocation {
            allocation,
            method: self.method,
            shape: Arc::clone(&self.shape),
        })
    }

    /// Allocates each row of an (N, 6) array in order (warm-started row to row, as tick after
    /// tick), without the GIL and without Python work per row. Refuses the batch at its first
    /// bad row, naming it: `rows[7]: desired wrench[2] is not finite (NaN)`.
    fn allocate_many(
        &self,
        py: Python<'_>,
        wrenches: &Bound<'_, PyAny>,
    ) -> PyResult<PyAllocationBatch> {
        let rows = convert::wrenches(wrenches, "wrenches")?;
        let k = self.shape.rotor.len();
        let rotor = &self.shape.rotor;
        let flat = py.detach(|| {
            let mut allocator = self.lock();
            guarded(|| {
                let all = allocator.allocate_many(&rows).map_err(|e| refused("", e))?;
                Flat::gather(&all, &rows, k, rotor)
            })
        })?;
        flat.into_python(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Allocator({:?}, method={:?})",
            self.shape.name,
            self.method.name()
        )
    }
}

/// A batch's answers in flat row-major buffers, filled without the GIL.
struct Flat {
    n: usize,
    k: usize,
    commands: Vec<f64>,
    realised: Vec<f64>,
    residual: Vec<f64>,
    bounds: Vec<i8>,
    status: Vec<u8>,
    iterations: Vec<u32>,
    objective: Vec<f64>,
    speeds: Vec<f64>,
    reasons: Vec<(usize, String)>,
}

impl Flat {
    fn gather(
        all: &[Allocation],
        rows: &[nalgebra::Vector6<f64>],
        k: usize,
        rotor: &[bool],
    ) -> PyResult<Self> {
        let n = all.len();
        let mut f = Self {
            n,
            k,
            commands: Vec::with_capacity(n * k),
            realised: Vec::with_capacity(n * 6),
            residual: Vec::with_capacity(n * 6),
            bounds: Vec::with_capacity(n * k),
            status: Vec::with_capacity(n),
            iterations: Vec::with_capacity(n),
            objective: Vec::with_capacity(n),
            speeds: Vec::with_capacity(n * k),
            reasons: Vec::new(),
        };
        for (row, (a, w)) in all.iter().zip(rows).enumerate() {
            request::check_objective(a, w).map_err(|e| refused(&format!("rows[{row}]"), e))?;
            f.commands.extend(a.commands.iter());
            f.realised.extend(a.realised.iter());
            f.residual.extend(a.residual.iter());
            f.bounds.extend(a.bounds.iter().map(|b| bound_code(*b)));
            f.status.push(status_code(&a.status));
            if let Status::FellBack(reason) = &a.status {
                f.reasons.push((row, reason.clone()));
            }
            f.iterations.push(a.iterations);
            f.objective.push(a.objective);
            f.speeds.extend(
                a.commands
                    .iter()
                    .zip(rotor)
                    .map(|(u, r)| if *r { u.max(0.0).sqrt() } else { f64::NAN }),
            );
        }
        Ok(f)
    }

    fn into_python(self, py: Python<'_>) -> PyResult<PyAllocationBatch> {
        let (n, k) = (self.n, self.k);
        let int8 = |v: Vec<i8>| -> PyResult<Py<PyAny>> {
            Ok(PyArray1::from_vec(py, v)
                .reshape([n, k])?
                .into_any()
                .unbind())
        };
        Ok(PyAllocationBatch {
            commands: convert::matrix(py, self.commands, n, k)?
                .into_any()
                .unbind(),
            realised: convert::matrix(py, self.realised, n, 6)?
                .into_any()
                .unbind(),
            residual: convert::matrix(py, self.residual, n, 6)?
                .into_any()
                .unbind(),
            bounds: int8(self.bounds)?,
            status: PyArray1::from_vec(py, self.status).into_any().unbind(),
            iterations: PyArray1::from_vec(py, self.iterations).into_any().unbind(),
            objective: PyArray1::from_vec(py, self.objective).into_any().unbind(),
            speeds: convert::matrix(py, self.speeds, n, k)?.into_any().unbind(),
            reasons: self.reasons,
            n,
        })
    }
}

/// One allocation: what was commanded and what it realises.
#[pyclass(module = "cotransport", name = "Allocation", frozen)]
pub struct PyAllocation {
    allocation: Allocation,
    method: Method,
    shape: Arc<Shape>,
}

#[pymethods]
impl PyAllocation {
    /// Commands u, shape (k,): rotor ω² (rad²/s²), thruster N, wheel N m; within their bounds.
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.allocation.commands.as_slice())
    }

    /// The realised wrench B u, shape (6,), N and N m.
    #[getter]
    fn realised<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.allocation.realised.as_slice())
    }

    /// The unrealised wrench w − B u, shape (6,), N and N m.
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.allocation.residual.as_slice())
    }

    /// Where each command sits, shape (k,) int8: -1 on its lower bound, 0 free, +1 on its upper.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let codes: Vec<i8> = self
            .allocation
            .bounds
            .iter()
            .map(|b| bound_code(*b))
            .collect();
        PyArray1::from_vec(py, codes)
    }

    /// How the solve ended: "solved", "solved_inexactly", "iteration_limit" or "fell_back".
    #[getter]
    fn status(&self) -> &'static str {
        STATUS_NAMES[status_code(&self.allocation.status) as usize]
    }

    /// Why the solver fell back (its own status), or None.
    #[getter]
    fn reason(&self) -> Option<&str> {
        match &self.allocation.status {
            Status::FellBack(r) => Some(r),
            _ => None,
        }
    }

    /// Solver iterations (active-set changes, interior-point iterations; 0 for closed forms).
    #[getter]
    fn iterations(&self) -> u32 {
        self.allocation.iterations
    }

    /// The objective J(u).
    #[getter]
    fn objective(&self) -> f64 {
        self.allocation.objective
    }

    /// Rotor speeds √u (rad/s), shape (k,); NaN for actuators that are not rotors.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .allocation
            .commands
            .iter()
            .zip(&self.shape.rotor)
            .map(|(u, r)| if *r { u.max(0.0).sqrt() } else { f64::NAN })
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// The answer as `cotransport allocate --json` prints it (vehicle, solver, commands,
    /// realised, residual, bounds, status, iterations, objective, speeds with None for
    /// non-rotors).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let speeds = self
            .allocation
            .commands
            .iter()
            .zip(&self.shape.rotor)
            .map(|(u, r)| r.then(|| u.max(0.0).sqrt()))
            .collect();
        convert::to_python(
            py,
            &Reply {
                vehicle: &self.shape.name,
                solver: self.method,
                allocation: &self.allocation,
                speeds,
            },
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Allocation({}, {} iterations, objective {:e}, |residual| {:e})",
            self.status(),
            self.allocation.iterations,
            self.allocation.objective,
            self.allocation.residual.norm()
        )
    }
}

/// The answers to a batch of N wrenches, one row each, as arrays.
#[pyclass(module = "cotransport", name = "AllocationBatch", frozen)]
pub struct PyAllocationBatch {
    /// Commands, shape (N, k).
    #[pyo3(get)]
    commands: Py<PyAny>,
    /// Realised wrenches B u, shape (N, 6).
    #[pyo3(get)]
    realised: Py<PyAny>,
    /// Unrealised wrenches w − B u, shape (N, 6).
    #[pyo3(get)]
    residual: Py<PyAny>,
    /// Bound codes, shape (N, k) int8: -1 lower, 0 free, +1 upper.
    #[pyo3(get)]
    bounds: Py<PyAny>,
    /// Status codes, shape (N,) uint8: indices into STATUS_NAMES.
    #[pyo3(get)]
    status: Py<PyAny>,
    /// Iterations, shape (N,) uint32.
    #[pyo3(get)]
    iterations: Py<PyAny>,
    /// Objectives J(u), shape (N,).
    #[pyo3(get)]
    objective: Py<PyAny>,
    /// Rotor speeds √u (rad/s), shape (N, k); NaN for non-rotors.
    #[pyo3(get)]
    speeds: Py<PyAny>,
    /// (row, reason) of each row whose solver fell back.
    #[pyo3(get)]
    reasons: Vec<(usize, String)>,
    n: usize,
}

#[pymethods]
impl PyAllocationBatch {
    /// Number of rows N.
    fn __len__(&self) -> usize {
        self.n
    }

    fn __repr__(&self) -> String {
        format!("AllocationBatch({} rows)", self.n)
    }
}
