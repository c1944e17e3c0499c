//! Rank, singular values and condition number of the effectiveness matrix `B` (nalgebra SVD).

use nalgebra::{DMatrix, Matrix6xX};
use serde::Serialize;

use crate::Effectiveness;
use crate::vehicle::RANK_RTOL;

/// The singular values of a 6×k matrix and what they say about full actuation.
///
/// `B`'s entries mix units: its force rows are in N and its torque rows in N m per command unit
/// (rotor: per rad²/s², thruster: per N, wheel: per N m), so the singular values and the
/// condition number are figures of `B` as built in SI units, not invariants of the vehicle.
/// [`Conditioning::normalised`] takes them per full command range instead.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Conditioning {
    /// All `min(6, k)` singular values, largest first (N or N m per command unit; mixed).
    pub singular_values: Vec<f64>,
    /// Singular values above [`RANK_RTOL`] times the largest (6 for full actuation).
    pub rank: usize,
    /// The largest singular value (same units as [`Self::singular_values`]).
    pub sigma_max: f64,
    /// The sixth singular value: 0 when `k < 6` (same units as [`Self::singular_values`]).
    pub sigma_min: f64,
    /// `σ_max / σ_min` (dimensionless; infinite when `σ_min = 0`, written as `null` in JSON).
    pub condition: f64,
}

impl Conditioning {
    /// Of any 6×k matrix.
    pub fn of(matrix: &Matrix6xX<f64>) -> Self {
        let dynamic = DMatrix::from_column_slice(6, matrix.ncols(), matrix.as_slice());
        let mut singular_values: Vec<f64> = dynamic
            .svd(false, false)
            .singular_values
            .iter()
            .copied()
            .collect();
        singular_values.sort_by(|a, b| b.total_cmp(a));
        let sigma_max = singular_values.first().copied().unwrap_or(0.0);
        let rank = singular_values
            .iter()
            .filter(|&&s| s > RANK_RTOL * sigma_max)
            .count();
        let sigma_min = singular_values.get(5).copied().unwrap_or(0.0);
        Self {
            rank,
            sigma_max,
            sigma_min,
            condition: sigma_max / sigma_min,
            singular_values,
        }
    }

    /// Of `B` as built (SI units per command unit).
    pub fn raw(e: &Effectiveness) -> Self {
        Self::of(&e.matrix)
    }

    /// Of `B diag(u_max − u_min)`: each column is the wrench of one actuator's full range (N and
    /// N m), so rotors with `u = ω²` near 1e5 rad²/s² and wheels in N m compare on one scale.
    pub fn normalised(e: &Effectiveness) -> Self {
        let mut m = e.matrix.clone();
        for (j, mut c) in m.column_iter_mut().enumerate() {
            c *= e.upper[j] - e.lower[j];
        }
        Self::of(&m)
    }
}
