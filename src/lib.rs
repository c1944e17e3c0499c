//! cotransport: decentralized adaptive cooperative transport of an unknown rigid payload by a team
//! of fully actuated robots (hexarotors under gravity, space tugs in orbit).
//!
//! This facade re-exports the component crates:
//!
//! - [`model`] (`cotransport-model`): SO(3) helpers, inertial parameters, the composite body, the
//!   world-frame dynamics `M`, `C`, `g` about the measurement point, the regressor and the
//!   composite tracking error (docs/model.md §1–3);
//! - [`alloc`] (`cotransport-alloc`): vehicles, effectiveness, the allocation QP and its solvers,
//!   saturation accounting (docs/model.md §5);
//! - [`control`] (`cotransport-control`): reference trajectories, the per-agent adaptive law and
//!   the Lyapunov function of the proof (docs/model.md §4);
//! - [`sim`] (`cotransport-sim`): the truth plant, scenarios and events, the mission loop and its
//!   outputs (trajectory CSV, summary, saturation report, SVG plots);
//! - [`sweep`] (`cotransport-sweep`): Monte-Carlo sweeps of missions, one row per run, Parquet
//!   and CSV tables, shards and merge, success rates with Wilson intervals;
//! - [`alloc_bench`] (`cotransport-alloc-bench`): the control-allocation benchmark with an exact
//!   answer per problem (problem sets with faults, wrench classes, peers, performance profiles);
//! - [`verify`] (`cotransport-verify`): numerical checks of the properties the stability proof
//!   relies on, returning serializable evidence;
//! - `mujoco` (`cotransport-mujoco`, feature `mujoco`): the MuJoCo plant.

pub use cotransport_alloc as alloc;
pub use cotransport_alloc_bench as alloc_bench;
pub use cotransport_control as control;
pub use cotransport_model as model;
#[cfg(feature = "mujoco")]
pub use cotransport_mujoco as mujoco;
pub use cotransport_sim as sim;
pub use cotransport_sweep as sweep;
pub use cotransport_verify as verify;
