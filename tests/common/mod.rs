//! Shared strategies and settings of the integration tests.

#![allow(dead_code)]

use cotransport::model::strategies::inertial_params;
use cotransport::model::{Gravity, RigidBody, paper};
use proptest::prelude::*;
use proptest::test_runner::Config;

/// Cases per property for the identity checks of docs/model.md §1–3: the bar is at least 1000 random
/// states per property and body family. `PROPTEST_CASES` overrides it (e.g. for a soak).
pub fn config() -> Config {
    cases(1000)
}

pub use cotransport::model::strategies::cases;

/// A runner for showing that a property fails on a deliberately broken input: `cases` cases,
/// no failure persistence (the broken input is not a regression to replay).
pub fn must_fail_runner(cases: u32) -> proptest::test_runner::TestRunner {
    proptest::test_runner::TestRunner::new(Config {
        cases,
        failure_persistence: None,
        // A fixed seed: the cases that must fail are the same on every run.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..Config::default()
    })
}

/// Earth, Moon, Mars or zero gravity.
pub fn gravity() -> impl Strategy<Value = Gravity> {
    prop_oneof![
        Just(Gravity::EARTH),
        Just(Gravity::MOON),
        Just(Gravity::MARS),
        Just(Gravity::ZERO)
    ]
}

/// The paper's payload (docs/model.md §6) under a gravity from [`gravity`].
pub fn paper_body() -> impl Strategy<Value = RigidBody> {
    let payload = paper::payload().expect("the paper's payload is physical");
    gravity().prop_map(move |g| RigidBody::new(&payload, g))
}

/// A random physically consistent body under a gravity from [`gravity`].
pub fn random_body() -> impl Strategy<Value = RigidBody> {
    (inertial_params(), gravity()).prop_map(|(b, g)| RigidBody::new(&b, g))
}

pub mod team;

/// Runs the `cotransport` binary with `args`, feeding `stdin` (or nothing) to it.
pub fn cotransport(args: &[&str], stdin: Option<&str>) -> std::process::Output {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_cotransport"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .expect("piped stdin")
            .write_all(text.as_bytes())
            .expect("stdin written");
    }
    drop(child.stdin.take());
    child.wait_with_output().expect("the binary ends")
}

/// Asserts that a refusal message is tidy: one line, no doubled spaces, no space before its end.
pub fn assert_tidy(message: &str) {
    let line = message.strip_suffix('\n').unwrap_or(message);
    assert!(!line.contains('\n'), "more than one line: {message:?}");
    assert!(!line.contains("  "), "doubled spaces: {message:?}");
    assert!(
        !line.ends_with(' ') && !line.starts_with(' '),
        "stray space: {message:?}"
    );
}

/// `s` with its payload's mass set to `mass` (kg): inertia scaled with it, the centre of mass
/// kept.
pub fn with_payload_mass(s: &cotransport::sim::Scenario, mass: f64) -> cotransport::sim::Scenario {
    let mut s = s.clone();
    let p = s.payload;
    s.payload =
        cotransport::model::InertialParams::new(mass, p.com(), p.inertia_com() * (mass / p.mass()))
            .unwrap();
    s
}
