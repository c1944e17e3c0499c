//! The package's integration tests as one test binary: one module per file of `tests/`, each
//! named after the invariant it checks (a binary per file re-monomorphized the generic code and
//! linked the whole dependency graph once per file). One file's tests:
//! `cargo test --test integration cli_run::`. `cli_mujoco.rs` (feature `mujoco`) is its own
//! target.
//!
//! Not `main.rs` or `lib.rs`: with either in this folder proptest would read and write each
//! file's regressions in `proptest-regressions/<file>.txt`, not the `<file>.proptest-regressions`
//! beside it.

mod common;

mod bad_input_corpus;
mod centralized_baseline;
mod cli_alloc_bench;
mod cli_allocate;
mod cli_run;
mod cli_vehicle;
mod cli_verify;
mod closed_loop_linearization;
mod component_replays_mission;
mod lyapunov_decrease;
mod lyapunov_from_files;
mod mass_matrix_positive_definite;
mod mission_outcomes;
mod module_imports_flow_one_way;
mod newton_euler_consistency;
mod no_communication;
mod noise_compensation;
mod outputs_doc;
mod physical_consistency;
mod reference_twist_rate;
mod regressor_consistency;
mod request_fuzz;
mod scenario_fuzz;
mod sensors;
mod skew_symmetry;
mod sweep_determinism;
mod sweep_refusals;
mod team_oracle;
mod user_allocator;
mod user_docs_stand_alone;
