//! Missions end to end (MODEL.md §6): the truth plant, scenarios with events, the closed loop of
//! controllers and allocators at their own rate, and the outputs a user reads.
//!
//! - [`plant`]: the [`Plant`] trait and our rigid-body plant (RKMK4 on SO(3));
//! - [`scenario`]: scenario files (TOML) and the built-in missions;
//! - [`mission`]: the closed loop, events and the per-tick record;
//! - [`output`]: trajectory CSV, summary JSON, saturation report, SVG plots.

pub mod plant;
pub mod mission;
pub mod scenario;

pub use plant::{Mount, Plant, RigidPlant};
pub use mission::{AgentTick, Mission, Outcome, Tick};
pub use scenario::{Event, EventKind, Scenario};

/// Errors from setting up or running a mission.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A field has a bad value; `field` is its path (`agents[2].vehicle`).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the field.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
}
