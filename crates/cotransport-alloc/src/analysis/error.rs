//! Why an analysis was refused.

use crate::AllocError;

/// Why a vehicle analysis could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// The vehicle or its effectiveness was refused (bad field, not fully actuated, …).
    #[error(transparent)]
    Alloc(#[from] AllocError),
    /// An argument has a bad value.
    #[error("{field} {reason}")]
    Invalid {
        /// The argument, e.g. `gravity` or `thrusts[2]`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The hover wrench `[0, 0, m g, 0, 0, 0]` lies outside the attainable set.
    #[error(
        "vehicle {vehicle:?} cannot hover at g = {gravity} m/s²: its weight {weight} N needs \
         actuator {actuator} {excess:.4} of its range beyond a bound, at best"
    )]
    CannotHover {
        /// The vehicle's name.
        vehicle: String,
        /// The gravity asked for, m/s².
        gravity: f64,
        /// The weight `m g`, N.
        weight: f64,
        /// The actuator furthest beyond its bounds in the best exact hover commands.
        actuator: usize,
        /// How far beyond, as a fraction of that actuator's range (`−margin`, > 0).
        excess: f64,
    },
    /// A point of the wrench space is outside the attainable set where the analysis needs it
    /// inside (e.g. a force at which the torque set is asked for).
    #[error("{what} is not attainable: {reason}")]
    Unattainable {
        /// What was asked for.
        what: String,
        /// Why, with the figure.
        reason: String,
    },
    /// Facet enumeration would visit too many generator subsets.
    #[error(
        "{what}: {generators} generators in {dim} dimensions give {subsets} subsets to enumerate \
         (at most {max})"
    )]
    TooManyGenerators {
        /// Which set.
        what: String,
        /// Number of generators `k`.
        generators: usize,
        /// Dimension `d` of the set.
        dim: usize,
        /// `C(k, d − 1)`.
        subsets: u128,
        /// The limit, [`crate::analysis::zonotope::MAX_SUBSETS`].
        max: u128,
    },
    /// A linear program ended without an answer.
    #[error("linear program for {what}: Clarabel ended with {status}")]
    LinearProgram {
        /// What the program computes.
        what: String,
        /// Clarabel's status.
        status: String,
    },
    /// The figure could not be drawn.
    #[error("figure: {0}")]
    Figure(String),
}
