//! Control allocation for cooperative transport (docs/model.md §5): from an agent's desired wrench to
//! actuator commands under actuator limits, and accounting of what the actuators could not
//! deliver.
//!
//! - [`actuator`]: rotors, thrusters, reaction wheels, and their effectiveness columns;
//! - [`vehicle`]: a vehicle's geometry and its effectiveness matrix, checked for full actuation;
//! - [`presets`]: a tilted hexarotor, space tugs, and a quadrotor (the refused case);
//! - [`problem`]: the allocation QP `min ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖²`, `u_min ≤ u ≤ u_max`;
//! - [`allocator`]: the [`Allocator`] trait and its result;
//! - [`active_set`], [`clarabel_qp`], [`pseudo_inverse`]: the exact allocators and the clipped
//!   pseudo-inverse;
//! - [`classic`]: the classic methods as baselines — the redistributed pseudo-inverse (also
//!   called the cascaded generalized inverse), Durham's direct allocation, and the fixed-point
//!   iteration of Burken et al.;
//! - [`joint`]: one allocation over the stacked actuators of a whole team (the team oracle's and
//!   the centralized allocator's);
//! - [`request`]: vehicles and allocation requests from names, files and JSON, refused in one
//!   line naming the field (what the CLI and the Python package read);
//! - [`saturation`]: per-actuator and per-axis saturation accounting, written as JSON and CSV;
//! - [`files`]: atomic file writes, for every file the project writes;
//! - [`analysis`]: what allocation researchers compute about a vehicle: rank and conditioning,
//!   hover margin, the attainable wrench and torque sets (facets, sections, SVG), per-axis limits
//!   and the torque authority against thrust.
//!
//! ```
//! use cotransport_alloc::{ActiveSet, AllocationProblem, Allocator, BoundState, Weights, presets};
//! use nalgebra::Vector6;
//!
//! let vehicle = presets::by_name("hexarotor")?;
//! let problem = AllocationProblem::new(vehicle.effectiveness()?, &Weights::default())?;
//! let mut allocator = ActiveSet::new(problem)?;
//! // Hover thrust with a roll torque: attainable, so it is realised exactly.
//! let a = allocator.allocate(&Vector6::new(0.0, 0.0, 150.0, 20.0, 0.0, 0.0))?;
//! assert!(a.residual.norm() < 1e-6);
//! // Ten times the torque is not: the shortfall and the saturated rotors are reported.
//! let b = allocator.allocate(&Vector6::new(0.0, 0.0, 150.0, 200.0, 0.0, 0.0))?;
//! assert!(b.residual[3] > 1.0);
//! assert!(b.bounds.iter().any(|s| *s != BoundState::Free));
//! # Ok::<(), cotransport_alloc::AllocError>(())
//! ```

pub mod active_set;
pub mod actuator;
pub mod allocator;
pub mod analysis;
pub mod clarabel_qp;
pub mod classic;
pub mod files;
pub mod joint;
pub mod presets;
pub mod problem;
pub mod pseudo_inverse;
pub mod request;
pub mod saturation;
pub mod vehicle;

pub use active_set::ActiveSet;
pub use actuator::Actuator;
pub use allocator::{Allocation, Allocator, BoundState, Method, Status};
pub use clarabel_qp::ClarabelQp;
pub use classic::{
    CascadedGeneralizedInverse, DirectAllocation, FixedPoint, RedistributedPseudoInverse,
};
pub use problem::{AllocationProblem, Weights};
pub use pseudo_inverse::ClippedPseudoInverse;
pub use saturation::SaturationLog;
pub use vehicle::{Effectiveness, Vehicle};

/// Why an allocation setup or input was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AllocError {
    /// A field has a bad value.
    #[error("{field} {reason}")]
    Invalid {
        /// The field's path, e.g. `actuators[4].k_f`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The effectiveness matrix does not span all six wrench axes.
    #[error(
        "vehicle {vehicle:?} is not fully actuated: its {actuators} actuators span rank {rank} < 6"
    )]
    NotFullyActuated {
        /// The vehicle's name.
        vehicle: String,
        /// The rank found.
        rank: usize,
        /// Number of actuators.
        actuators: usize,
    },
    /// A vehicle that must hover cannot realise its own weight.
    #[error(
        "vehicle {vehicle:?} cannot hover: of its {weight} N weight, {shortfall} N (wrench norm) is out of reach"
    )]
    CannotHover {
        /// The vehicle's name.
        vehicle: String,
        /// Its weight, N.
        weight: f64,
        /// Norm of the unrealised wrench, N and N m.
        shortfall: f64,
    },
    /// No preset of that name.
    #[error("unknown vehicle preset {0:?} (known: {known})", known = crate::presets::NAMES.join(", "))]
    UnknownPreset(String),
    /// The solver could not be set up.
    #[error("solver setup: {0}")]
    Solver(String),
}
