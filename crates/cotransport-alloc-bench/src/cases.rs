//! The problem set: vehicles, each as it is and with one actuator lost or stuck.
//!
//! A fault holds one actuator's command fixed: **lost** at zero (a stopped rotor, a dead
//! thruster or wheel: it gives no force or torque), **stuck** at the middle of its range. Either
//! way its column leaves the allocation problem and its fixed wrench `b_j u_j` is taken off every
//! desired wrench before allocation, which is what a flight stack that knows of the fault does:
//! every method solves the same reduced QP (its default weights, over the remaining actuators).
//! A hexarotor that loses a rotor no longer spans all six axes (rank 5): its attainable set is
//! five-dimensional, and the wrench classes are drawn relative to its facets within that
//! subspace.

use cotransport_alloc::analysis::zonotope::Zonotope;
use cotransport_alloc::{AllocationProblem, Effectiveness, Vehicle, Weights};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector6};

use crate::BenchError;

/// A fault of one actuator (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// Every actuator works.
    None,
    /// Actuator `j` gives nothing (command held at zero).
    Lost(usize),
    /// Actuator `j` is held at the middle of its range.
    Stuck(usize),
}

impl Fault {
    /// The fault's name in tables: `none`, `lost-3`, `stuck-3`.
    pub fn label(&self) -> String {
        match self {
            Self::None => "none".into(),
            Self::Lost(j) => format!("lost-{j}"),
            Self::Stuck(j) => format!("stuck-{j}"),
        }
    }
}

/// A facet of the attainable set: `normal · w ≤ offset` (6-D, unit normal within the set's span;
/// N and N m).
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    /// Unit outward normal (in the span of `B`).
    pub normal: Vector6<f64>,
    /// `max normal · B u` over the box.
    pub offset: f64,
}

/// One problem of the suite: a vehicle, a fault, and the allocation QP every method solves.
#[derive(Debug, Clone)]
pub struct Case {
    /// `vehicle` or `vehicle/lost-j` or `vehicle/stuck-j`.
    pub name: String,
    /// The vehicle as it is (missions fly it whole).
    pub vehicle: Vehicle,
    /// The fault.
    pub fault: Fault,
    /// The QP over the working actuators (default weights).
    pub problem: AllocationProblem,
    /// The faulted actuator's fixed wrench, taken off every desired wrench (N, N m; zero
    /// without a fault or for a lost actuator).
    pub fixed_wrench: Vector6<f64>,
    /// Orthonormal basis of the span of `B` (6 × rank).
    pub span: DMatrix<f64>,
    /// The attainable set's facets within that span.
    pub faces: Vec<Face>,
    /// The wrench of the box's centre `B (u_min + u_max)/2` (N, N m).
    pub centre: Vector6<f64>,
}

impl Case {
    /// The case of `vehicle` with `fault`; refused (naming the case) when its effectiveness or
    /// QP cannot be set up, or its attainable set's facets cannot be listed.
    pub fn new(vehicle: &Vehicle, fault: Fault) -> Result<Self, BenchError> {
        let name = match fault {
            Fault::None => vehicle.name.clone(),
            f => format!("{}/{}", vehicle.name, f.label()),
        };
        let bad = |reason: String| BenchError::Invalid {
            field: format!("cases[{name}]"),
            reason,
        };
        let full = vehicle.effectiveness().map_err(|e| bad(e.to_string()))?;
        let k = full.len();
        let (drop, value) = match fault {
            Fault::None => (None, 0.0),
            Fault::Lost(j) => (Some(j), 0.0),
            Fault::Stuck(j) => (Some(j), 0.5 * (full.lower[j] + full.upper[j])),
        };
        if let Some(j) = drop
            && j >= k
        {
            return Err(bad(format!("actuator {j} does not exist ({k} actuators)")));
        }
        let keep: Vec<usize> = (0..k).filter(|j| Some(*j) != drop).collect();
        let matrix = Matrix6xX::from_fn(keep.len(), |i, c| full.matrix[(i, keep[c])]);
        let lower = DVector::from_iterator(keep.len(), keep.iter().map(|&j| full.lower[j]));
        let upper = DVector::from_iterator(keep.len(), keep.iter().map(|&j| full.upper[j]));
        let fixed_wrench = match drop {
            Some(j) => full.matrix.column(j) * value,
            None => Vector6::zeros(),
        };
        let e = Effectiveness::allowing_rank_loss(matrix, lower, upper)
            .map_err(|e| bad(e.to_string()))?;
        let span = span_basis(&e);
        let faces = faces(&e, &span).map_err(bad)?;
        let centre = &e.matrix * (&e.lower + &e.upper) * 0.5;
        let problem =
            AllocationProblem::new(e, &Weights::default()).map_err(|e| bad(e.to_string()))?;
        Ok(Self {
            name,
            vehicle: vehicle.clone(),
            fault,
            problem,
            fixed_wrench,
            span,
            faces,
            centre,
        })
    }

    /// The rank of the working actuators' `B`.
    pub fn rank(&self) -> usize {
        self.span.ncols()
    }
}

/// The vehicle as it is, with actuator 0 lost, and with actuator 0 stuck: the suite's three
/// cases of each vehicle.
pub fn cases_of(vehicle: &Vehicle) -> Result<Vec<Case>, BenchError> {
    [Fault::None, Fault::Lost(0), Fault::Stuck(0)]
        .into_iter()
        .map(|f| Case::new(vehicle, f))
        .collect()
}

/// An orthonormal basis of the span of `B`: the identity when `B` has rank 6 (no rotation, so
/// full-rank cases keep the facets' own coordinates), else the left singular vectors above the
/// rank tolerance.
fn span_basis(e: &Effectiveness) -> DMatrix<f64> {
    if e.rank == 6 {
        return DMatrix::identity(6, 6);
    }
    let b = DMatrix::from_column_slice(6, e.len(), e.matrix.as_slice());
    let svd = b.svd(true, false);
    let u = svd.u.expect("requested");
    let smax = svd.singular_values.max();
    let cols: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > cotransport_alloc::vehicle::RANK_RTOL * smax)
        .collect();
    u.select_columns(&cols)
}

/// The facets of the attainable set in the span's coordinates, mapped back to 6-D.
fn faces(e: &Effectiveness, span: &DMatrix<f64>) -> Result<Vec<Face>, String> {
    let generators = span.transpose() * DMatrix::from_column_slice(6, e.len(), e.matrix.as_slice());
    let z = Zonotope::new(generators, e.lower.clone(), e.upper.clone())
        .map_err(|e| format!("attainable set: {e}"))?;
    let facets = z.facets().map_err(|e| format!("attainable set: {e}"))?;
    Ok(facets
        .into_iter()
        .map(|f| {
            let n = span * DVector::from_column_slice(&f.normal);
            Face {
                normal: Vector6::from_iterator(n.iter().copied()),
                offset: f.offset,
            }
        })
        .collect())
}
