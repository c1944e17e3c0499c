//! The bad-input corpus: every kind of bad input a researcher can hand the tool,
//! each run through the real binary. Each must exit with code 2, print one line naming the field
//! (its path in the file) and the reason, never say "panicked", and leave no output behind.

use std::path::Path;
use std::process::Output;

use crate::common;
use common::cotransport;

use cotransport::alloc::{Actuator, presets};
use cotransport::sim::Scenario;
use cotransport::sim::scenario::builtin_text;

/// Asserts the refusal: exit 2, one line on stderr containing every `expect`, no panic.
fn refused(case: &str, out: &Output, expect: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{case}: {err}");
    assert!(!err.contains("panicked"), "{case}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{case}: {err}");
    common::assert_tidy(&err);
    for e in expect {
        assert!(err.contains(e), "{case}: expected {e:?} in {err}");
    }
}

/// Writes `text` as a scenario file, runs it, and checks the refusal and that no output appeared.
fn run_refused(dir: &Path, case: &str, text: &str, expect: &[&str]) {
    let file = dir.join(format!("{case}.toml"));
    std::fs::write(&file, text).unwrap();
    let out_dir = dir.join(format!("{case}-out"));
    let out = cotransport(
        &[
            "run",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    refused(case, &out, expect);
    assert!(
        !out_dir.exists(),
        "{case}: a refused scenario wrote {}",
        out_dir.display()
    );
}

/// Text edits of the `paper-tug` built-in: (case, old, new, what the error must contain).
const EDITS: &[(&str, &str, &str, &[&str])] = &[
    (
        "malformed-toml",
        "[initial]",
        "[initial",
        &["line", "unclosed table"],
    ),
    (
        "unknown-key",
        "duration = 30.0",
        "duration = 30.0\nspeed = 1.0",
        &["speed", "unknown field"],
    ),
    (
        "unknown-nested-key",
        "beta = 1.0",
        "beta = 1.0\nkappa = 2.0",
        &["controller", "kappa"],
    ),
    (
        "unknown-event-key",
        "agent = 0",
        "agent = 0\ncolor = 1",
        &["events[0]", "color"],
    ),
    (
        "unknown-event-kind",
        "kind = \"agent-loss\"",
        "kind = \"agent-lost\"",
        &["events[0].kind", "agent-lost"],
    ),
    (
        "wrong-type",
        "beta = 1.0",
        "beta = \"fast\"",
        &["controller.beta", "invalid type"],
    ),
    (
        "wrong-type-vehicle",
        "vehicle = \"space-tug\"",
        "vehicle = 3",
        &["agents[0].vehicle", "invalid type"],
    ),
    (
        "wrong-length",
        "grasp = [1.0, 1.0, 0.1]",
        "grasp = [1.0, 1.0]",
        &["agents[1].grasp", "length"],
    ),
    (
        "nan-grasp",
        "grasp = [1.0, 1.0, 0.1]",
        "grasp = [1.0, nan, 0.1]",
        &["agents[1].grasp[1]", "NaN"],
    ),
    (
        "inf-gain",
        "k = [10.0",
        "k = [inf",
        &["controller.k[0]", "inf"],
    ),
    (
        "nan-initial",
        "position = [0.15, 0.85, -0.05]",
        "position = [0.15, nan, -0.05]",
        &["initial.position[1]"],
    ),
    (
        "nan-reference",
        "height = 0.0",
        "height = nan",
        &["reference.height"],
    ),
    (
        "absurd-payload-mass",
        "\nmass = 5.0\n",
        "\nmass = 1e308\n",
        &["payload.mass", "is 1e308", "at most 1e6 kg"],
    ),
    (
        "absurd-first-point",
        "initial_d = [-0.8, 1.2, 0.1]",
        "initial_d = [1e300, 1e300, 1e300]",
        &["agents[0].initial_d[0]", "is 1e300", "at most 10000 m"],
    ),
    (
        "huge-attitude",
        "attitude = [0.05, -0.05, 0.07]",
        "attitude = [1e308, 1e308, 0.0]",
        &["initial.attitude", "beyond any mission"],
    ),
    (
        "nan-payload",
        "com = [0.74, 0.1, -0.2]",
        "com = [0.74, nan, -0.2]",
        &["payload"],
    ),
    (
        "zero-mass",
        "mass = 5.0",
        "mass = 0.0",
        &["payload", "mass"],
    ),
    (
        "negative-mass",
        "mass = 5.0",
        "mass = -5.0",
        &["payload", "mass"],
    ),
    (
        "inertia-not-pd",
        "[[1.4255, 0.0, 0.0], [0.0, 1.4255, 0.0], [0.0, 0.0, 0.8411]]",
        "[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]",
        &["payload", "positive definite"],
    ),
    (
        "inertia-triangle",
        "[[1.4255, 0.0, 0.0], [0.0, 1.4255, 0.0], [0.0, 0.0, 0.8411]]",
        "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]",
        &["payload", "triangle"],
    ),
    (
        "bad-gravity",
        "gravity = \"zero\"",
        "gravity = \"jupiter\"",
        &["gravity", "jupiter"],
    ),
    (
        "negative-gravity",
        "gravity = \"zero\"",
        "gravity = -9.81",
        &["gravity"],
    ),
    (
        "event-unknown-agent",
        "agent = 0",
        "agent = 9",
        &["events[0].agent", "no agent 9"],
    ),
    (
        "event-unknown-actuator",
        "kind = \"agent-loss\"\nagent = 0",
        "kind = \"actuator-stuck\"\nagent = 0\nactuator = 99",
        &["events[0].actuator", "no 99"],
    ),
    (
        "event-after-end",
        "at = 10.0",
        "at = 100.0",
        &["events[0].at", "outside the run"],
    ),
    (
        "event-bad-mass",
        "kind = \"agent-loss\"\nagent = 0",
        "kind = \"payload-mass\"\nmass = -1.0",
        &["events[0].mass"],
    ),
    (
        "not-fully-actuated",
        "vehicle = \"space-tug\"",
        "vehicle = \"quadrotor\"",
        &["agents[0].vehicle", "rank"],
    ),
    (
        "unknown-vehicle",
        "vehicle = \"space-tug\"",
        "vehicle = \"blimp\"",
        &["agents[0].vehicle", "blimp"],
    ),
    (
        "zero-physics-step",
        "physics_step = 0.001",
        "physics_step = 0.0",
        &["physics_step", "> 0"],
    ),
    (
        "negative-control-period",
        "control_period = 0.01",
        "control_period = -0.01",
        &["control_period", "> 0"],
    ),
    (
        "zero-duration",
        "duration = 30.0",
        "duration = 0.0",
        &["duration", "> 0"],
    ),
    (
        "period-not-multiple",
        "control_period = 0.01",
        "control_period = 0.0125",
        &["control_period", "whole multiple"],
    ),
    (
        "too-many-ticks",
        "duration = 30.0",
        "duration = 1e9",
        &["duration", "at most"],
    ),
    (
        "too-many-substeps",
        "physics_step = 0.001",
        "physics_step = 1e-9",
        &["physics_step", "at most"],
    ),
    (
        "zero-gain",
        "gamma_a = [50.0",
        "gamma_a = [0.0",
        &["controller.gamma_a[0]", "> 0"],
    ),
    (
        "negative-gain",
        "beta = 1.0",
        "beta = -1.0",
        &["controller.beta", "> 0"],
    ),
    (
        "unknown-sharing",
        "sharing = \"equal\"",
        "sharing = \"ownpoint\"",
        &["controller.sharing", "ownpoint", "own-point"],
    ),
    (
        "wrong-type-feedback",
        "feedback = \"p_s\"",
        "feedback = 3",
        &["controller.feedback"],
    ),
    (
        "kappa-min-out-of-range",
        "feedback = \"p_s\"",
        "feedback = \"margin-aware\"\nkappa_min = 1.5",
        &["controller.kappa_min", "(0, 1]", "1.5"],
    ),
    (
        "negative-lag",
        "[allocation]",
        "[actuators]\nlag = -0.1\n\n[allocation]",
        &["actuators.lag"],
    ),
    (
        "negative-noise",
        "[allocation]",
        "[noise]\nposition = -1.0\n\n[allocation]",
        &["noise.position"],
    ),
    (
        "negative-compensated-noise",
        "feedback = \"p_s\"",
        "feedback = \"p_s\"\nnoise = { velocity = -0.005 }",
        &["controller.noise", "velocity", "-0.005"],
    ),
    (
        "unknown-compensated-noise-key",
        "feedback = \"p_s\"",
        "feedback = \"p_s\"\nnoise = { speed = 0.005 }",
        &["controller.noise.speed", "unknown field"],
    ),
    (
        "unknown-method",
        "method = \"active-set\"",
        "method = \"simplex\"",
        &["allocation.method", "simplex"],
    ),
];

#[test]
fn scenario_text_edits_are_refused_naming_the_field() {
    let base = builtin_text("paper-tug").unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (case, old, new, expect) in EDITS {
        assert!(base.contains(old), "{case}: {old:?} not in the base");
        run_refused(dir.path(), case, &base.replacen(old, new, 1), expect);
    }
}

/// A scenario flying a custom vehicle `v` (the hexarotor preset, then `edit`ed).
fn with_vehicle(edit: impl Fn(&mut cotransport::alloc::Vehicle)) -> String {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    let mut v = presets::hexarotor();
    edit(&mut v);
    s.vehicles.insert("v".into(), v);
    for a in &mut s.agents {
        a.vehicle = "v".into();
    }
    s.to_toml().unwrap()
}

#[test]
fn bad_vehicles_are_refused_naming_the_actuator_field() {
    let dir = tempfile::tempdir().unwrap();
    let set_rotor = |i: usize, f: fn(&mut Actuator)| with_vehicle(move |v| f(&mut v.actuators[i]));
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "rotor-bounds-inverted",
            set_rotor(4, |a| {
                if let Actuator::Rotor { speed, .. } = a {
                    *speed = [500.0, 100.0];
                }
            }),
            &["vehicles.v.actuators[4].speed", "min < max"],
        ),
        (
            "rotor-zero-kf",
            set_rotor(2, |a| {
                if let Actuator::Rotor { k_f, .. } = a {
                    *k_f = 0.0;
                }
            }),
            &["vehicles.v.actuators[2].k_f", "positive"],
        ),
        (
            "actuator-wrong-type",
            with_vehicle(|_| {}).replacen("k_f = ", "k_f = \"a\" # ", 1),
            &["vehicles.v.actuators[0].k_f", "invalid type"],
        ),
        (
            "actuator-field-of-another-kind",
            with_vehicle(|_| {}).replacen("k_f = ", "max_thrust = 3.0\nk_f = ", 1),
            &[
                "vehicles.v.actuators[0].max_thrust",
                "unknown field",
                "a rotor",
            ],
        ),
        (
            "actuator-missing-field",
            with_vehicle(|_| {}).replacen("k_f = ", "k_ff = ", 1),
            &["vehicles.v.actuators[0].k_ff", "unknown field"],
        ),
        (
            "vehicle-negative-mass",
            with_vehicle(|_| {}).replacen("mass = 8.0", "mass = -8.0", 1),
            &["vehicles.v", "mass"],
        ),
        (
            "vehicle-no-actuators",
            with_vehicle(|v| v.actuators.truncate(4)),
            &["vehicles.v", "rank"],
        ),
        (
            "vehicle-mounting-not-rotation",
            with_vehicle(|v| {
                v.mounting =
                    nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::identity() * 2.0)
            }),
            &["vehicles.v.mounting", "not a rotation"],
        ),
    ];
    for (case, text, expect) in cases {
        run_refused(dir.path(), case, &text, expect);
    }
}

#[test]
fn empty_team_is_refused() {
    let mut s = Scenario::builtin("paper-tug").unwrap();
    s.agents.clear();
    s.events.clear();
    let dir = tempfile::tempdir().unwrap();
    run_refused(
        dir.path(),
        "empty-team",
        &s.to_toml().unwrap(),
        &["agents", "empty"],
    );
}

#[test]
fn an_output_folder_that_cannot_be_written_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "").unwrap();
    let out = cotransport(
        &[
            "run",
            "paper-tug",
            "--quiet",
            "--out",
            file.join("sub").to_str().unwrap(),
        ],
        None,
    );
    refused("out-under-a-file", &out, &["--out", "cannot be created"]);
}

#[test]
fn bad_json_for_allocate_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut v = presets::hexarotor();
    if let Actuator::Rotor { k_f, .. } = &mut v.actuators[2] {
        *k_f = -1.0;
    }
    let file = dir.path().join("v.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let out = cotransport(
        &[
            "allocate",
            "--vehicle",
            file.to_str().unwrap(),
            "--wrench",
            "0,0,100,0,0,0",
        ],
        None,
    );
    refused("allocate-bad-vehicle", &out, &["actuators[2].k_f"]);
    // A value of the wrong type inside an actuator is named at its field.
    let mut tug = serde_json::to_value(presets::space_tug()).unwrap();
    tug["actuators"][1]["max_thrust"] = serde_json::json!("a");
    std::fs::write(&file, tug.to_string()).unwrap();
    let out = cotransport(
        &[
            "allocate",
            "--vehicle",
            file.to_str().unwrap(),
            "--wrench",
            "0,0,1,0,0,0",
        ],
        None,
    );
    refused(
        "allocate-actuator-wrong-type",
        &out,
        &["actuators[1].max_thrust", "invalid type"],
    );
    let out = cotransport(
        &["allocate", "--stdin"],
        Some("{\"vehicle\": \"hexarotor\", "),
    );
    refused("allocate-malformed-json", &out, &["request"]);
    let out = cotransport(
        &["allocate", "--stdin"],
        Some("{\"vehicle\": \"hexarotor\", \"wrench\": [0, 0, 1, 0, 0, 0], \"speed\": 1}"),
    );
    refused("allocate-unknown-key", &out, &["speed"]);
}
