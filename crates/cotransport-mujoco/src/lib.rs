//! The MuJoCo plant of cotransport (feature `mujoco`; run `scripts/setup-mujoco.sh` first):
//! `MujocoPlant` steps the scene [`cotransport_sim::mjcf::scene`] exports with MuJoCo 3.17's
//! RK4, behind the same [`cotransport_sim::Plant`] trait as the rigid plant, so a mission flies
//! on it through [`cotransport_sim::Mission::with_plant`]. `tests/cross_validation.rs` checks it
//! against the rigid plant (open loop to second order in the step, closed loop to 1e-5 m).
//!
//! Without the feature the crate is empty: MuJoCo's shared library is needed to link, and the
//! workspace builds and tests on a machine without it.

#[cfg(feature = "mujoco")]
mod plant;

/// The MuJoCo bindings the plant is built on (crate `mujoco-rs`), for a caller's own use of the
/// scene's model and data.
#[cfg(feature = "mujoco")]
pub use mujoco_rs;
#[cfg(feature = "mujoco")]
pub use plant::{Drive, MujocoPlant};
