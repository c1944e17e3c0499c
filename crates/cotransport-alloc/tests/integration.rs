//! The crate's integration tests as one test binary: one module per file of `tests/`, each named
//! after the invariant it checks (a binary per file re-monomorphized the generic code and linked
//! the whole dependency graph once per file). One file's tests:
//! `cargo test -p cotransport-alloc --test integration allocation_exact::`.
//!
//! Not `main.rs` or `lib.rs`: with either in this folder proptest would read and write each
//! file's regressions in `proptest-regressions/<file>.txt`, not the `<file>.proptest-regressions`
//! beside it.

mod allocate_many_matches_one_by_one;
mod allocation_exact;
mod allocation_matches_clarabel;
mod classic_methods;
mod effectiveness_golden;
mod joint_allocation_exact;
mod paper_sizing;
mod qp_case;
mod vehicle_analysis;
