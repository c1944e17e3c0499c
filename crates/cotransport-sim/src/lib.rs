//! Missions end to end (docs/model.md §6): the truth plant, scenarios with events, the closed loop of
//! controllers and allocators at their own rate, and the outputs a user reads.
//!
//! - [`component`]: each robot's onboard controller (law, estimates, allocator) as a component
//!   a caller steps in its own loop, one robot or a team;
//! - [`plant`]: the [`Plant`] trait and our rigid-body plant (RKMK4 on SO(3));
//! - [`scenario`]: scenario files (TOML), the built-in missions, changes by field path;
//! - [`mission`]: the closed loop, events and the per-tick record;
//! - [`oracle`]: the team oracle: could any split over every living actuator have realised the
//!   team's total demand, tick by tick and at hover;
//! - [`report`]: a finished mission as data (summary, saturation verdict, trajectory columns
//!   with their data dictionary, figures) and as files;
//! - [`run`](mod@run): all of it in one call;
//! - [`mjcf`]: a scenario as a MuJoCo scene (the MuJoCo plant that steps it is the crate
//!   `cotransport-mujoco`).

pub mod component;
mod error;
mod load;
pub mod mission;
pub mod mjcf;
pub mod oracle;
pub mod plant;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod tuning;

pub use error::SimError;
pub use mission::{AgentTick, Mission, Outcome, Tick};
pub use plant::{Mount, Plant, RigidPlant};
pub use report::{Summary, Timing};
pub use run::{Run, run, run_on, run_with};
pub use scenario::{AgentSpec, Event, EventKind, Scenario};
