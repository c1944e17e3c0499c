//! The one error type of the crate: a field (or file) and what is wrong with it.
//!
//! It is the missions' own [`SimError`]: a sweep's refusals are a scenario's refusals with the
//! sweep file's path in front (`vary[2].values[1]: events[0].agent: no agent 7`), an option
//! (`--shard`) or a file's path, so one type serves both and a mission's error needs no
//! conversion.

pub use cotransport_sim::SimError;

/// Errors from reading a sweep, running it, or writing and merging its outputs; `field` is the
/// field's path in the sweep file (`vary[2].low`), an option (`--shard`) or a file's path.
pub type SweepError = SimError;
