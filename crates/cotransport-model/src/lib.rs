//! The payload model of cooperative transport (docs/model.md §1–3).
//!
//! - [`so3`]: hat, vee, `Pa`, exponential and logarithm;
//! - [`inertia`]: inertial parameters and their 10-vector `a`, validated for physical consistency,
//!   and `T(d)`, the change of the point they are taken about ([`point_shift`]);
//! - [`composite`]: a payload with rigidly attached vehicles, combined by parallel axes;
//! - [`dynamics`]: the world-frame `M(R)`, `C(R, ξ)`, `g(R)` about the body point `P_s`;
//! - [`mod@regressor`]: `Y(R, ξ, ξ_r, ξ̇_r)` with `Y a = M ξ̇_r + C ξ_r + g`;
//! - [`tracking`]: the reference twist, attitude error and composite error `s`;
//! - [`paper`]: the paper's scenario data;
//! - `strategies` (feature `proptest`): proptest strategies for property tests.
//!
//! Units are SI throughout (kg, m, s, rad, N, N·m).

pub mod composite;
pub mod dynamics;
pub mod inertia;
pub mod paper;
pub mod regressor;
pub mod so3;
#[cfg(any(test, feature = "proptest"))]
pub mod strategies;
pub mod tracking;

pub use composite::{Composite, Part, Placement};
pub use dynamics::{Gravity, RigidBody};
pub use inertia::{
    InertiaError, InertialParams, ParamMatrix, ParamVector, point_shift, point_shift_inverse,
    shift_point,
};
pub use regressor::{Regressor, regressor};
pub use tracking::{BodyState, Reference, TrackingError};
