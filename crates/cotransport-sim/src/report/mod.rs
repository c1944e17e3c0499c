//! A finished mission's records turned into data first and files second, so a caller can have
//! the summary, the saturation verdict or the trajectory columns without writing anything.
//!
//! - [`summary`]: tracking per phase, estimates against the truth, margins ([`Summary`]);
//! - [`saturation`]: the team's saturation verdict and report (JSON, CSV);
//! - [`columns`]: the trajectory's columns with their data dictionary (quantity, unit, frame,
//!   point), and the trajectory as a table of numbers;
//! - [`trajectory`]: the trajectory CSV, written row by row while a mission runs;
//! - [`figures`]: the SVG figures;
//! - [`files`]: a run's files, written atomically.
//!
//! Everything but `timing.json` is a pure function of the scenario, so two runs give
//! byte-identical files.

pub mod columns;
pub mod figures;
pub mod files;
pub mod saturation;
pub mod summary;
pub mod trajectory;

pub use summary::{Summary, Timing, summarise};
