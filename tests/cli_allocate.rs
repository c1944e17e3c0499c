//! `cotransport allocate` realises an attainable wrench exactly with every solver, reports the
//! shortfall and the saturated actuators when the wrench is out of reach, and refuses bad input
//! (unknown preset, an under-actuated vehicle, a non-finite or short wrench, unknown JSON keys)
//! with a one-line error naming the cause, a non-zero exit code, and no panic.

mod common;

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
