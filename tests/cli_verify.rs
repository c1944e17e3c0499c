//! `cotransport verify` runs every check (including the paper team's closed loop linearized at a
//! hold), exits 0 only when the model passes and the paper's printed matrices are caught, gives byte-identical output for the same seed, and refuses bad
//! arguments with a one-line error and a non-zero exit code.

use crate::common;

use std::process::Output;

fn run(args: &[&str]) -> Output {
    common::cotransport(args, None)
}

#[test]
fn verify_passes_and_prints_the_evidence_table() {
    let out = run(&["verify", "--samples", "300", "--bodies", "30"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{text}");
    assert!(text.contains("Ṁ − 2C skew-symmetric"), "{text}");
    assert!(text.contains("every property holds"), "{text}");
    assert!(text.contains("every check reports the violation"), "{text}");
}

#[test]
fn verify_json_is_complete_and_deterministic() {
    let args = [
        "verify",
        "--samples",
        "200",
        "--bodies",
        "20",
        "--seed",
        "42",
        "--json",
    ];
    let a = run(&args);
    let b = run(&args);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout, "same seed, same bytes");
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!(v["passed"], true);
    assert_eq!(v["model"].as_array().unwrap().len(), 2);
    for e in v["paper_printed"]["evidence"].as_array().unwrap() {
        assert_eq!(e["passed"], false, "{e}");
    }
    let worst = &v["model"][0]["evidence"][1];
    assert_eq!(worst["check"], "skew_symmetry");
    assert!(worst["worst"].as_f64().unwrap() <= 1e-9);
    assert!(worst["worst_case"]["motion"]["twist"].is_array());
    // the paper team's closed loop, linearized at a hold
    let laws = v["closed_loop"].as_array().unwrap();
    assert_eq!(
        laws.len(),
        2,
        "the paper's law and own-point sharing with own-point feedback"
    );
    for law in laws {
        assert_eq!(law["passed"], true, "{law}");
        let cl = &law["evidence"];
        assert!(cl["tracking_max_real"].as_f64().unwrap() < 0.0, "{cl}");
        assert_eq!(cl["dimension"], 12 + 13 * 4);
    }
    assert_eq!(laws[1]["sharing"], "own-point");
    assert_eq!(laws[1]["feedback"], "own-point");
}

#[test]
fn bad_arguments_are_refused_without_a_panic() {
    for args in [
        &["verify", "--samples", "0"][..],
        &["verify", "--gravity", "jupiter"],
        &["verify", "--gravity", "-3"],
        &["verify", "--seed", "x"],
        &["frobnicate"],
    ] {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.contains("error"), "{args:?}: {err}");
    }
    let err = String::from_utf8(run(&["verify", "--gravity", "-3"]).stderr).unwrap();
    assert!(
        err.contains("--gravity") && err.contains("gravity must be"),
        "{err}"
    );
}
