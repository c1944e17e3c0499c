//! `cotransport.Team` and `TeamStep`: a scenario's robots' onboard controllers as a component a
//! caller steps in its own loop (its own simulator, MuJoCo, hardware), numpy in and out.

use std::sync::{Mutex, MutexGuard, PoisonError};

use cotransport_alloc::Status;
use cotransport_model::{BodyState, Reference};
use cotransport_sim::component::{RobotStep, Team};
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3, Vector6};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::allocator::STATUS_NAMES;
use crate::callable;
use crate::convert::{self, refused};
use crate::guard::guarded;
use crate::scenario::PyScenario;

/// How far from orthonormal (`‖RᵀR − I‖_max`) or from unit norm an attitude may be.
const ORTHONORMAL: f64 = 1e-6;

/// `n` numbers from a sequence or 1-D array, refused as `what: …` otherwise.
fn exactly(value: &Bound<'_, PyAny>, what: &str, n: usize, unit: &str) -> PyResult<Vec<f64>> {
    let v = convert::floats(value, what)?;
    if v.len() != n {
        return Err(refused(
            what,
            format!("expected {n} numbers ({unit}), got {}", v.len()),
        ));
    }
    Ok(v)
}

/// The payload's attitude (body to world): a 3×3 rotation matrix, or a unit quaternion
/// `[w, x, y, z]` (MuJoCo's order).
fn attitude(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Rotation3<f64>> {
    // float64 arrays are read in place; anything else goes through numpy.asarray first.
    let owned;
    let array = if value.cast::<PyArray1<f64>>().is_ok() || value.cast::<PyArray2<f64>>().is_ok() {
        value
    } else {
        owned = convert::as_float_array(value, what)?;
        &owned
    };
    let (shape, flat): (Vec<usize>, Vec<f64>) = if let Ok(a) = array.cast::<PyArray1<f64>>() {
        let a = a.try_readonly().map_err(|e| refused(what, e))?;
        let v = a.as_array();
        (vec![v.len()], v.iter().copied().collect())
    } else if let Ok(a) = array.cast::<PyArray2<f64>>() {
        let a = a.try_readonly().map_err(|e| refused(what, e))?;
        let v = a.as_array();
        (v.shape().to_vec(), v.iter().copied().collect())
    } else {
        let shape: Vec<usize> = array.getattr("shape")?.extract()?;
        (shape, Vec::new())
    };
    if flat.iter().any(|v| !v.is_finite()) {
        return Err(refused(what, "is not finite"));
    }
    match shape.as_slice() {
        [4] => {
            let q = Quaternion::new(flat[0], flat[1], flat[2], flat[3]);
            if (q.norm() - 1.0).abs() > ORTHONORMAL {
                return Err(refused(
                    what,
                    format!(
                        "a quaternion [w, x, y, z] must have norm 1, not {}",
                        q.norm()
                    ),
                ));
            }
            Ok(UnitQuaternion::new_normalize(q).to_rotation_matrix())
        }
        [3, 3] => {
            let m = Matrix3::from_row_slice(&flat);
            let off = (m.transpose() * m - Matrix3::identity()).amax();
            if off > ORTHONORMAL || m.determinant() <= 0.0 {
                return Err(refused(
                    what,
                    format!(
                        "a rotation matrix must be orthonormal with determinant +1 (RᵀR − I \
                         is {off:.1e} off, determinant {:.3})",
                        m.determinant()
                    ),
                ));
            }
            Ok(Rotation3::from_matrix_unchecked(m))
        }
        _ => Err(refused(
            what,
            format!(
                "expected a 3×3 rotation matrix or a quaternion [w, x, y, z], got an array of \
                 shape {}",
                convert::shape_text(&shape)
            ),
        )),
    }
}

/// A scenario's robots, each running its own law, estimates and allocator on the measured
/// payload state (no communication); the plant, losses and faults are the caller's.
#[pyclass(module = "cotransport", name = "Team", frozen)]
pub struct PyTeam {
    team: Mutex<Team>,
}

impl PyTeam {
    fn lock(&self) -> MutexGuard<'_, Team> {
        self.team.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The reference as a dict of arrays.
fn reference_dict<'py>(py: Python<'py>, r: &Reference) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v3 = |v: &Vector3<f64>| PyArray1::from_slice(py, v.as_slice());
    d.set_item("position", v3(&r.position))?;
    d.set_item("rotation", rotation_array(py, &r.rotation)?)?;
    d.set_item("velocity", v3(&r.velocity))?;
    d.set_item("angular_velocity", v3(&r.angular_velocity))?;
    d.set_item("acceleration", v3(&r.acceleration))?;
    d.set_item("angular_acceleration", v3(&r.angular_acceleration))?;
    Ok(d)
}

fn rotation_array<'py>(py: Python<'py>, r: &Rotation3<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = r.matrix();
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| m[(i, j)]).collect())
        .collect();
    Ok(PyArray2::from_vec2(py, &rows)?)
}

#[pymethods]
impl PyTeam {
    /// Team(scenario="paper-hexarotor"): the robots of a `Scenario`, a built-in name or a TOML
    /// file path, as its missions build them (gains, first estimates, sharing, allocator, control
    /// period), and its reference.
    ///
    /// With `allocator`, a callable `allocator(desired, problem) -> commands`, each robot
    /// allocates through it instead of the scenario's `[allocation] method`; a refused answer
    /// fails the step, naming the robot.
    #[new]
    #[pyo3(signature = (scenario = None, allocator = None))]
    fn new(
        scenario: Option<&Bound<'_, PyAny>>,
        allocator: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let scenario = PyScenario::from_optional(scenario)?;
        let factory = match allocator {
            Some(a) if !a.is_none() => Some(callable::Factory::new(a)?),
            _ => None,
        };
        let team = guarded(|| {
            match &factory {
                Some(f) => Team::with_allocators(&scenario, &|i, problem| f.build(i, problem)),
                None => Team::from_scenario(&scenario),
            }
            .map_err(|e| refused("", e))
        })?;
        Ok(Self {
            team: Mutex::new(team),
        })
    }

    /// Number of robots, alive or not.
    fn __len__(&self) -> usize {
        self.lock().robots().len()
    }

    /// Control period of the robots, s.
    #[getter]
    fn period(&self) -> f64 {
        self.lock().robots().first().map_or(0.0, |r| r.period())
    }

    /// Whether each robot is alive, a list of bools.
    #[getter]
    fn alive(&self) -> Vec<bool> {
        self.lock().alive().to_vec()
    }

    /// Robot `index` stops for good: `step` leaves it out from now on.
    fn lose(&self, index: &Bound<'_, PyAny>) -> PyResult<()> {
        let i = convert::integer(index, "index")?;
        let n = self.__len__();
        let i = usize::try_from(i)
            .ok()
            .filter(|&i| i < n)
            .ok_or_else(|| refused("index", format!("no robot {i} (the team has {n})")))?;
        self.lock().lose(i);
        Ok(())
    }

    /// The scenario's reference at `t` seconds, a dict: `position` (3, m), `rotation` (3×3,
    /// body to world), `velocity` (m/s), `angular_velocity` (rad/s, world), `acceleration`
    /// (m/s²), `angular_acceleration` (rad/s²).
    fn reference<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = convert::float(t, "t")?;
        if !t.is_finite() {
            return Err(refused("t", "is not finite"));
        }
        let r = self.lock().reference(t);
        reference_dict(py, &r)
    }

    /// One control tick of every living robot at time `t` (s; the reference is the scenario's
    /// at `t`) on the measured state of the payload's point `P_s`: `position` (3, m, world),
    /// `rotation` (3×3 body to world, or a quaternion `[w, x, y, z]`), `twist` (6: `[v; ω]`, m/s
    /// and rad/s, world frame). Runs without the GIL. Returns a `TeamStep`.
    fn step(
        &self,
        py: Python<'_>,
        t: &Bound<'_, PyAny>,
        position: &Bound<'_, PyAny>,
        rotation: &Bound<'_, PyAny>,
        twist: &Bound<'_, PyAny>,
    ) -> PyResult<PyTeamStep> {
        let t = convert::float(t, "t")?;
        if !t.is_finite() {
            return Err(refused("t", "is not finite"));
        }
        let position = Vector3::from_column_slice(&exactly(position, "position", 3, "m")?);
        let rotation = attitude(rotation, "rotation")?;
        let twist = Vector6::from_column_slice(&exactly(twist, "twist", 6, "m/s, rad/s")?);
        let state = BodyState {
            position,
            rotation,
            twist,
        };
        let (steps, speeds) = py.detach(|| {
            let mut team = self.lock();
            guarded(|| {
                let reference = team.reference(t);
                // Python keeps its own copy of the team's records.
                let steps = team
                    .step(&state, &reference)
                    .map_err(|e| refused("", e))?
                    .to_vec();
                let speeds = steps
                    .iter()
                    .zip(team.robots())
                    .map(|(s, r)| {
                        s.as_ref().map(|s| {
                            r.speeds(&s.allocation.commands)
                                .iter()
                                .map(|v| v.unwrap_or(f64::NAN))
                                .collect()
                        })
                    })
                    .collect();
                Ok((steps, speeds))
            })
        })?;
        Ok(PyTeamStep { steps, speeds })
    }

    fn __repr__(&self) -> String {
        format!("Team({} robots)", self.__len__())
    }
}

/// One tick of a team: per robot, what it asked for and what its allocator commanded (`None`
/// for a lost robot where a per-robot value is listed; zeros in the stacked arrays).
#[pyclass(module = "cotransport", name = "TeamStep", frozen)]
pub struct PyTeamStep {
    steps: Vec<Option<RobotStep>>,
    /// Per robot, each rotor's speed `√u` (rad/s, NaN for thrusters and wheels).
    speeds: Vec<Option<Vec<f64>>>,
}

impl PyTeamStep {
    /// An `(n, m)` array of `f(step)` per robot, zeros for the lost.
    fn stacked<'py, const M: usize>(
        &self,
        py: Python<'py>,
        f: impl Fn(&RobotStep) -> [f64; M],
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .steps
            .iter()
            .map(|s| s.as_ref().map_or(vec![0.0; M], |s| f(s).to_vec()))
            .collect();
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// Per robot, `f(step)` as an array, `None` for the lost.
    fn listed<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&RobotStep) -> Vec<f64>,
    ) -> Vec<Option<Bound<'py, PyArray1<f64>>>> {
        self.steps
            .iter()
            .map(|s| s.as_ref().map(|s| PyArray1::from_vec(py, f(s))))
            .collect()
    }
}

fn six(v: &Vector6<f64>) -> [f64; 6] {
    std::array::from_fn(|i| v[i])
}

#[pymethods]
impl PyTeamStep {
    /// Whether each robot was stepped (alive).
    #[getter]
    fn alive(&self) -> Vec<bool> {
        self.steps.iter().map(Option::is_some).collect()
    }

    /// `(n, 6)`: the wrench each robot asks for about its own centre of mass, world frame,
    /// `[f; τ]` in N and N m.
    #[getter]
    fn desired<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| six(&s.desired))
    }

    /// `(n, 6)`: the same wrench in each robot's vehicle frame (what its allocator was given).
    #[getter]
    fn vehicle_wrench<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| six(&s.vehicle_wrench))
    }

    /// `(n, 6)`: the wrench each robot's commands realise, vehicle frame, N and N m.
    #[getter]
    fn realised<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| six(&s.allocation.realised))
    }

    /// `(n, 6)`: what each robot's actuators could not deliver, `vehicle_wrench − realised`.
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| six(&s.allocation.residual))
    }

    /// Per robot, its actuator commands (rotor: ω², rad²/s²; thruster: N; wheel: N m), in
    /// actuator order; `None` for a lost robot.
    #[getter]
    fn commands<'py>(&self, py: Python<'py>) -> Vec<Option<Bound<'py, PyArray1<f64>>>> {
        self.listed(py, |s| s.allocation.commands.iter().copied().collect())
    }

    /// Per robot, each rotor's speed `√u` in rad/s (NaN for thrusters and wheels); `None` for
    /// a lost robot.
    #[getter]
    fn speeds<'py>(&self, py: Python<'py>) -> Vec<Option<Bound<'py, PyArray1<f64>>>> {
        self.speeds
            .iter()
            .map(|s| s.as_ref().map(|s| PyArray1::from_vec(py, s.clone())))
            .collect()
    }

    /// Per robot, its allocation status (one of `STATUS_NAMES`), `None` for a lost robot.
    #[getter]
    fn status(&self) -> Vec<Option<&'static str>> {
        self.steps
            .iter()
            .map(|s| {
                s.as_ref().map(|s| match s.allocation.status {
                    Status::Solved => STATUS_NAMES[0],
                    Status::SolvedInexactly => STATUS_NAMES[1],
                    Status::IterationLimit => STATUS_NAMES[2],
                    Status::FellBack(_) => STATUS_NAMES[3],
                })
            })
            .collect()
    }

    /// `(n,)`: the fraction κ of the torque damping each robot used (1 but under margin-aware
    /// feedback; 0 for a lost robot).
    #[getter]
    fn kappa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .steps
            .iter()
            .map(|s| s.as_ref().map_or(0.0, |s| s.kappa))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// `(n, 10)`: each robot's mass-parameter estimate `a` after this tick's update, about its
    /// grasp-point estimate, payload frame (kg, kg m, kg m²: docs/model.md §2's order).
    #[getter]
    fn estimates_a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| {
            std::array::from_fn::<f64, 10, _>(|i| s.estimates.a[i])
        })
    }

    /// `(n, 3)`: each robot's estimate `d` of its vehicle's centre of mass relative to `P_s`
    /// after this tick's update, payload frame, m.
    #[getter]
    fn estimates_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.stacked(py, |s| {
            std::array::from_fn::<f64, 3, _>(|i| s.estimates.d[i])
        })
    }

    fn __repr__(&self) -> String {
        let alive = self.steps.iter().filter(|s| s.is_some()).count();
        format!("TeamStep({} robots, {alive} alive)", self.steps.len())
    }
}
