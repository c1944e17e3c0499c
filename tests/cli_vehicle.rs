//! `cotransport vehicle` reports a vehicle's actuation (conditioning, hover margin, per-axis
//! limits, torque authority against thrust, facet counts) as a table or as JSON, the same
//! figures for a preset and for the same vehicle read from a file, deterministically; writes the
//! attainable-torque SVG through a temporary file; and refuses bad input (a malformed or
//! invalid vehicle file, an unknown preset, an under-actuated vehicle, a bad option, an SVG of a
//! vehicle that cannot hover) with a one-line error naming the cause, exit code 2, no panic.

use crate::common;

use common::cotransport as run;
use std::process::Output;

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// Exit code 2, one line on stderr starting `error:` and containing every `needle`.
fn refused(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].starts_with("error: "), "{stderr}");
    for n in needles {
        assert!(lines[0].contains(n), "{n:?} not in {stderr}");
    }
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn preset_table_shows_the_hexarotor_figures() {
    let text = ok(&run(&["vehicle", "hexarotor", "--thrust", "91,121"], None));
    for needle in [
        "hexarotor: 6 actuators",
        "condition σ_max/σ_min",
        "hover at 78.480 N: best margin 13.96 %",
        "│ 91.000  ┆ 38.155",
        "33.043",
        "53.844",
        "46.631",
        "wrench set 12 facets",
    ] {
        assert!(text.contains(needle), "{needle:?} not in\n{text}");
    }
}

#[test]
fn json_is_deterministic_and_matches_the_file_form() {
    let args = ["vehicle", "space-tug-12", "--gravity", "0", "--json"];
    let a = ok(&run(&args, None));
    assert_eq!(a, ok(&run(&args, None)), "two runs differ");
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["actuators"], 12);
    assert_eq!(v["conditioning"]["rank"], 6);
    assert!((v["conditioning"]["condition"].as_f64().unwrap() - 5.0).abs() < 1e-9);
    // 2 a T = 0.52 N m about every axis at zero force.
    let limits = v["axis_limits"].as_array().unwrap();
    assert_eq!(limits.len(), 12);
    assert_eq!(limits[6]["axis"], "+τ_x");
    assert!((limits[6]["free"].as_f64().unwrap() - 0.52).abs() < 1e-12);
    assert!((v["hover"]["best"]["margin"].as_f64().unwrap() - 0.5).abs() < 1e-9);

    // The same vehicle from a file gives the same analysis.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tug.json");
    let vehicle = cotransport::alloc::presets::space_tug_12();
    std::fs::write(&file, serde_json::to_string(&vehicle).unwrap()).unwrap();
    let from_file = ok(&run(
        &[
            "vehicle",
            file.to_str().unwrap(),
            "--gravity",
            "0",
            "--json",
        ],
        None,
    ));
    assert_eq!(from_file, a);
}

#[test]
fn svg_is_written_through_a_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torque.svg");
    ok(&run(
        &["vehicle", "hexarotor", "--svg", path.to_str().unwrap()],
        None,
    ));
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("[N m]"));
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["torque.svg"], "a temporary file was left behind");

    // A vehicle that cannot hover has no section at hover: refused, nothing written.
    let tug = dir.path().join("tug.svg");
    refused(
        &run(
            &["vehicle", "space-tug", "--svg", tug.to_str().unwrap()],
            None,
        ),
        &["--svg", "cannot hover"],
    );
    assert!(!tug.exists());
}

#[test]
fn bad_vehicle_files_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let mut vehicle = serde_json::to_value(cotransport::alloc::presets::hexarotor()).unwrap();
    // A misspelt key.
    let mut misspelt = vehicle.clone();
    let rotor = misspelt["actuators"][2].as_object_mut().unwrap();
    let k_f = rotor.remove("k_f").unwrap();
    rotor.insert("kf".into(), k_f);
    let file = dir.path().join("misspelt.json");
    std::fs::write(&file, misspelt.to_string()).unwrap();
    refused(
        &run(&["vehicle", file.to_str().unwrap()], None),
        &["misspelt.json", "kf"],
    );
    // A value out of range.
    vehicle["actuators"][4]["k_f"] = serde_json::json!(-1.0);
    let file = dir.path().join("negative.json");
    std::fs::write(&file, vehicle.to_string()).unwrap();
    refused(
        &run(&["vehicle", file.to_str().unwrap()], None),
        &["actuators[4]", "k_f"],
    );
    // Not JSON at all.
    let file = dir.path().join("garbage.json");
    std::fs::write(&file, "{ not json").unwrap();
    refused(
        &run(&["vehicle", file.to_str().unwrap()], None),
        &["garbage.json"],
    );
}

#[test]
fn unknown_presets_and_bad_options_are_refused() {
    refused(
        &run(&["vehicle", "octocopter"], None),
        &[
            "unknown vehicle preset \"octocopter\"",
            "no file of that name exists",
        ],
    );
    refused(
        &run(&["vehicle", "quadrotor"], None),
        &["not fully actuated", "rank 4"],
    );
    refused(
        &run(&["vehicle", "hexarotor", "--gravity=-1"], None),
        &["--gravity"],
    );
    refused(
        &run(&["vehicle", "hexarotor", "--thrust", "91,NaN"], None),
        &["--thrust[1]"],
    );
}
