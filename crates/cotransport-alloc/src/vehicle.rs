//! A vehicle: its body, its actuators and how it is mounted, and the effectiveness matrix built
//! from that geometry (PX4's split: geometry → matrix here; matrix + setpoint → commands in the
//! allocators).

use cotransport_model::InertialParams;
use nalgebra::{DVector, Matrix6xX, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::{Actuator, AllocError};

/// Singular values below this fraction of the largest count as zero in the rank.
pub const RANK_RTOL: f64 = 1e-9;

/// A rigidly attached vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Name for reports.
    pub name: String,
    /// Mass and inertia about the centre of mass, in the vehicle frame `U` (centre of mass at
    /// the origin of `U`).
    pub body: InertialParams,
    /// The actuators.
    pub actuators: Vec<Actuator>,
    /// Gripper rod `l_g`: the grasp point relative to the centre of mass, in `U`, m.
    pub gripper_offset: Vector3<f64>,
    /// Rotation from `U` to the payload frame B.
    pub mounting: Rotation3<f64>,
}

/// A vehicle's effectiveness: `w_U = B u` with `u_min ≤ u ≤ u_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct Effectiveness {
    /// `B`, 6×k: columns `[force; torque]` per unit command, about the centre of mass, in `U`.
    pub matrix: Matrix6xX<f64>,
    /// `u_min`.
    pub lower: DVector<f64>,
    /// `u_max`.
    pub upper: DVector<f64>,
    /// The rank of `B` (6 for a fully actuated vehicle).
    pub rank: usize,
    /// `σ_max / σ_min` of `B` (in SI units as built).
    pub condition: f64,
}

impl Effectiveness {
    /// Checks a matrix and its bounds: finite entries, `min < max`, rank 6 (else
    /// [`AllocError::NotFullyActuated`] naming `vehicle`).
    pub fn new(
        vehicle: &str,
        matrix: Matrix6xX<f64>,
        lower: DVector<f64>,
        upper: DVector<f64>,
    ) -> Result<Self, AllocError> {
        let e = Self::allowing_rank_loss(matrix, lower, upper)?;
        if e.rank < 6 {
            return Err(AllocError::NotFullyActuated {
                vehicle: vehicle.to_owned(),
                rank: e.rank,
                actuators: e.len(),
            });
        }
        Ok(e)
    }

    /// As [`Self::new`] without the rank test: the effectiveness of a vehicle that lost
    /// actuators and no longer spans every wrench axis (`rank` then says how many it spans;
    /// `condition` is the ratio of the extreme non-zero singular values). The allocation QP is
    /// still well posed (its regularization keeps `A` of full column rank); what a solver needs
    /// the full-dimensional attainable set for (its facets in 6-D) it refuses by name.
    pub fn allowing_rank_loss(
        matrix: Matrix6xX<f64>,
        lower: DVector<f64>,
        upper: DVector<f64>,
    ) -> Result<Self, AllocError> {
        let k = matrix.ncols();
        if lower.len() != k || upper.len() != k {
            return Err(AllocError::Invalid {
                field: "bounds".into(),
                reason: format!("need {k} entries each"),
            });
        }
        if let Some(v) = matrix.iter().find(|v| !v.is_finite()) {
            return Err(AllocError::Invalid {
                field: "effectiveness".into(),
                reason: format!("has a non-finite entry ({v})"),
            });
        }
        for i in 0..k {
            if !(lower[i].is_finite() && upper[i].is_finite() && lower[i] < upper[i]) {
                return Err(AllocError::Invalid {
                    field: format!("actuators[{i}]"),
                    reason: format!(
                        "bounds need finite min < max, got [{}, {}]",
                        lower[i], upper[i]
                    ),
                });
            }
        }
        let sv = matrix.clone().svd(false, false).singular_values;
        let smax = sv.max();
        let rank = sv.iter().filter(|&&s| s > RANK_RTOL * smax).count();
        let smin = sv
            .iter()
            .copied()
            .filter(|&s| s > RANK_RTOL * smax)
            .fold(f64::INFINITY, f64::min);
        let condition = smax / smin;
        Ok(Self {
            matrix,
            lower,
            upper,
            rank,
            condition,
        })
    }

    /// Number of actuators `k`.
    pub fn len(&self) -> usize {
        self.matrix.ncols()
    }

    /// Whether there are no actuators.
    pub fn is_empty(&self) -> bool {
        self.matrix.ncols() == 0
    }

    /// The wrench `B u`.
    pub fn wrench(&self, u: &DVector<f64>) -> Vector6<f64> {
        &self.matrix * u
    }
}

impl Vehicle {
    /// For a vehicle that hovers: checks that its own weight in gravity `g` (m/s²), the wrench
    /// `[0, 0, m g, 0, 0, 0]` in its frame, lies inside its attainable set (realised by the exact
    /// allocator to 1e-9 of the weight). Returns the effectiveness on success.
    pub fn check_hover(&self, g: f64) -> Result<Effectiveness, AllocError> {
        use crate::{ActiveSet, AllocationProblem, Allocator, Weights};
        let e = self.effectiveness()?;
        let weight = self.body.mass() * g;
        let w = Vector6::new(0.0, 0.0, weight, 0.0, 0.0, 0.0);
        let mut a = ActiveSet::new(AllocationProblem::new(e.clone(), &Weights::default())?)?;
        let shortfall = a.allocate(&w)?.residual.norm();
        if shortfall > 1e-9 * weight.max(1e-300) {
            return Err(AllocError::CannotHover {
                vehicle: self.name.clone(),
                weight,
                shortfall,
            });
        }
        Ok(e)
    }

    /// Builds and checks the effectiveness matrix: every actuator valid, `B` of rank 6. A vehicle
    /// that is not fully actuated is refused with its rank.
    pub fn effectiveness(&self) -> Result<Effectiveness, AllocError> {
        if self.actuators.is_empty() {
            return Err(AllocError::Invalid {
                field: "actuators".into(),
                reason: "is empty".into(),
            });
        }
        for (i, a) in self.actuators.iter().enumerate() {
            a.validate(&format!("actuators[{i}]"))?;
        }
        if let Some(v) = self.gripper_offset.iter().find(|v| !v.is_finite()) {
            return Err(AllocError::Invalid {
                field: "gripper_offset".into(),
                reason: format!("is not finite ({v})"),
            });
        }
        let m = self.mounting.matrix();
        if let Some(v) = m.iter().find(|v| !v.is_finite()) {
            return Err(AllocError::Invalid {
                field: "mounting".into(),
                reason: format!("is not finite ({v})"),
            });
        }
        let error = (m * m.transpose() - nalgebra::Matrix3::identity()).norm();
        if error > 1e-9 || m.determinant() < 0.0 {
            return Err(AllocError::Invalid {
                field: "mounting".into(),
                reason: format!(
                    "is not a rotation (|R Rᵀ − I| = {error:.2e}, det = {:.3})",
                    m.determinant()
                ),
            });
        }
        let k = self.actuators.len();
        let matrix = Matrix6xX::from_fn(k, |r, c| self.actuators[c].column()[r]);
        let lower = DVector::from_iterator(k, self.actuators.iter().map(|a| a.bounds()[0]));
        let upper = DVector::from_iterator(k, self.actuators.iter().map(|a| a.bounds()[1]));
        Effectiveness::new(&self.name, matrix, lower, upper)
    }
}
