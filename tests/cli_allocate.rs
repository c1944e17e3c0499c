//! `cotransport allocate` realises an attainable wrench exactly with every solver, reports the
//! shortfall and the saturated actuators when the wrench is out of reach, and refuses bad input
//! (unknown preset, an under-actuated vehicle, a non-finite or short wrench, unknown JSON keys)
//! with a one-line error naming the cause, a non-zero exit code, and no panic.

use crate::common;

use common::cotransport as run;
use std::process::Output;

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn attainable_wrench_is_realised_by_every_solver() {
    for solver in ["active-set", "clarabel", "pseudo-inverse"] {
        let out = run(
            &[
                "allocate",
                "--vehicle",
                "hexarotor-wide",
                "--wrench",
                "0,0,300,-100,50,0",
                "--solver",
                solver,
                "--json",
            ],
            None,
        );
        let v = json(&out);
        let residual: f64 = v["residual"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().abs())
            .sum();
        assert!(residual < 1e-3, "{solver}: residual {residual}");
        assert_eq!(v["speeds"].as_array().unwrap().len(), 6);
        let speed = v["speeds"][0].as_f64().unwrap();
        let command = v["commands"][0].as_f64().unwrap();
        assert!(
            (speed * speed - command).abs() <= 1e-9 * command,
            "speeds are √u"
        );
    }
}

#[test]
fn out_of_reach_wrench_reports_saturation() {
    let v = json(&run(
        &[
            "allocate",
            "--vehicle",
            "hexarotor",
            "--wrench",
            "0,0,300,-200,0,0",
            "--json",
        ],
        None,
    ));
    let bounds: Vec<&str> = v["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    assert!(bounds.iter().any(|b| *b != "free"), "{bounds:?}");
    assert!(v["residual"][3].as_f64().unwrap().abs() > 1.0);
    let table = run(
        &[
            "allocate",
            "--vehicle",
            "hexarotor",
            "--wrench",
            "0,0,300,-200,0,0",
        ],
        None,
    );
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.contains("at max") || text.contains("at min"), "{text}");
}

#[test]
fn json_request_on_stdin() {
    let v = json(&run(
        &["allocate", "--stdin", "--json"],
        Some(r#"{"vehicle": "space-tug", "wrench": [0.5, 0, 0, 0, 0, 0.2], "solver": "clarabel"}"#),
    ));
    assert_eq!(v["vehicle"], "space-tug");
    assert_eq!(v["speeds"][0], serde_json::Value::Null);
}

#[test]
fn bad_input_is_refused_with_the_cause() {
    let cases: [(&[&str], Option<&str>, &str); 6] = [
        (
            &[
                "allocate",
                "--vehicle",
                "octocopter",
                "--wrench",
                "0,0,1,0,0,0",
            ],
            None,
            "unknown vehicle preset \"octocopter\"",
        ),
        (
            &[
                "allocate",
                "--vehicle",
                "quadrotor",
                "--wrench",
                "0,0,1,0,0,0",
            ],
            None,
            "not fully actuated",
        ),
        (
            &["allocate", "--wrench", "0,0,NaN,0,0,0"],
            None,
            "desired wrench[2] is not finite",
        ),
        (&["allocate", "--wrench", "0,0,1"], None, "--wrench needs 6"),
        (
            &[
                "allocate",
                "--wrench",
                "0,0,1,0,0,0",
                "--regularization",
                "0",
            ],
            None,
            "weights.regularization must be finite and > 0",
        ),
        (
            &["allocate", "--stdin"],
            Some(r#"{"vehicle": "space-tug", "wrench": [0,0,0,0,0,0], "solvr": "x"}"#),
            "unknown field `solvr`",
        ),
    ];
    for (args, stdin, expected) in cases {
        let out = run(args, stdin);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    }
}

/// A `--stdin` request for the hexarotor given in full, edited by `edit`.
fn full_request(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut request = serde_json::json!({
        "vehicle": serde_json::to_value(cotransport::alloc::presets::hexarotor()).unwrap(),
        "wrench": [0.0, 0.0, 150.0, 1.0, -2.0, 0.5],
    });
    edit(&mut request);
    request.to_string()
}

/// Asserts a refusal: exit 2, one line on stderr containing every `expect`, nothing on stdout.
fn refused(case: &str, out: &Output, expect: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{case}: {err}");
    assert!(!err.contains("panicked"), "{case}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{case}: one line: {err}");
    assert!(out.stdout.is_empty(), "{case}: printed output");
    for e in expect {
        assert!(err.contains(e), "{case}: expected {e:?} in {err}");
    }
}

#[test]
fn unknown_key_in_a_vehicle_is_refused_with_its_path() {
    let key = |path: &'static str, key: &'static str| {
        move |r: &mut serde_json::Value| {
            r.pointer_mut(path).unwrap()[key] = 1.into();
        }
    };
    let cases: [(&str, String, &[&str]); 4] = [
        (
            "actuator",
            full_request(key("/vehicle/actuators/3", "thrustt")),
            &["vehicle.actuators[3].thrustt: unknown field `thrustt`"],
        ),
        (
            "vehicle",
            full_request(key("/vehicle", "colour")),
            &["vehicle.colour: unknown field `colour`"],
        ),
        (
            "body",
            full_request(key("/vehicle/body", "masss")),
            &["vehicle.body", "masss", "unknown field"],
        ),
        (
            // Kept refused although the vehicle is no longer read through an untagged enum.
            "duplicate",
            full_request(|_| {}).replacen("\"name\":", "\"name\":\"x\",\"name\":", 1),
            &["vehicle", "duplicate field `name`"],
        ),
    ];
    for (case, request, expect) in cases {
        let out = run(&["allocate", "--stdin", "--json"], Some(&request));
        refused(case, &out, expect);
    }
    // The same key in a vehicle file.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("v.json");
    let mut v = serde_json::to_value(cotransport::alloc::presets::hexarotor()).unwrap();
    v["actuators"][3]["thrustt"] = 1.into();
    std::fs::write(&file, v.to_string()).unwrap();
    let out = run(
        &[
            "allocate",
            "--vehicle",
            file.to_str().unwrap(),
            "--wrench",
            "0,0,150,0,0,0",
        ],
        None,
    );
    refused("file", &out, &["actuators[3].thrustt: unknown field"]);
}

#[test]
fn vehicle_by_name_in_full_and_as_a_sequence_are_accepted_alike() {
    let by_name = json(&run(
        &["allocate", "--stdin", "--json"],
        Some(&full_request(|r| r["vehicle"] = "hexarotor".into())),
    ));
    let in_full = json(&run(
        &["allocate", "--stdin", "--json"],
        Some(&full_request(|_| {})),
    ));
    // serde also reads a struct from its fields in order.
    let sequence = full_request(|r| {
        let v = r["vehicle"].as_object().unwrap();
        let fields = ["name", "body", "actuators", "gripper_offset", "mounting"];
        assert_eq!(v.len(), fields.len(), "{v:?}");
        r["vehicle"] = fields.iter().map(|f| v[*f].clone()).collect();
    });
    let as_sequence = json(&run(&["allocate", "--stdin", "--json"], Some(&sequence)));
    assert_eq!(by_name["commands"], in_full["commands"]);
    assert_eq!(by_name["commands"], as_sequence["commands"]);
    let out = run(
        &["allocate", "--stdin"],
        Some(&full_request(|r| r["vehicle"] = 3.into())),
    );
    refused(
        "number",
        &out,
        &["vehicle: expected a preset name or a vehicle object"],
    );
}

#[test]
fn help_lists_the_solver_once() {
    let out = run(&["allocate", "--help"], None);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.matches("The allocation method").count(), 1, "{text}");
    for m in cotransport::alloc::Method::ALL {
        assert!(text.contains(m.name()), "{} not in {text}", m.name());
    }
}

#[test]
fn wrench_whose_objective_overflows_is_refused() {
    let out = run(&["allocate", "--wrench", "0,0,1e200,0,0,0", "--json"], None);
    refused("flag", &out, &["wrench", "too large", "not finite"]);
    let out = run(
        &["allocate", "--stdin", "--json"],
        Some(&full_request(|r| r["wrench"][3] = (-1e160).into())),
    );
    refused("stdin", &out, &["wrench", "too large", "not finite"]);
    // Large but finite is still allocated.
    let v = json(&run(
        &["allocate", "--wrench", "0,0,1e100,0,0,0", "--json"],
        None,
    ));
    assert!(v["objective"].as_f64().unwrap().is_finite(), "{v}");
}
