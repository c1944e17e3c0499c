//! `cotransport alloc-bench` rates a vehicle file a user gives with one command: its three
//! cases (as it is, actuator 0 lost, actuator 0 stuck) in every class, each method's row, the
//! files with their column dictionary, exact answers for the active set; and refuses bad input
//! (no wrenches, an unknown method or class, a vehicle file that is not one, a name given twice)
//! with a one-line error naming it, exit code 2, and no file written.

use crate::common;

use common::cotransport as run;

#[test]
fn a_user_vehicle_file_is_rated_with_one_command() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("my-octo.json");
    let mut vehicle = cotransport::alloc::presets::octorotor();
    vehicle.name = "my-octo".into();
    std::fs::write(&file, serde_json::to_string(&vehicle).unwrap()).unwrap();
    let out_dir = dir.path().join("bench");
    let out = run(
        &[
            "alloc-bench",
            "--no-presets",
            "--vehicle",
            file.to_str().unwrap(),
            "--wrenches",
            "30",
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(stdout.contains("| my-octo/lost-0 | ticks |"), "{stdout}");
    let csv = std::fs::read_to_string(out_dir.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let methods = cotransport::alloc_bench::builtin_contenders().len();
    assert_eq!(rows.len(), 3 * 5 * methods);
    for r in rows.iter().filter(|r| r[col("method")] == "active-set") {
        assert_eq!(r[col("exact")], "30", "{r:?}");
        assert_eq!(r[col("wrenches")], "30", "{r:?}");
    }
    let dictionary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("columns.json")).unwrap())
            .unwrap();
    assert_eq!(dictionary.as_array().unwrap().len(), header.len());
    for f in [
        "results.parquet",
        "suite.json",
        "summary.md",
        "profiles.svg",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn bad_input_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.json");
    std::fs::write(&garbage, "{ not json").unwrap();
    let out_dir = dir.path().join("bench");
    let out = out_dir.to_str().unwrap();
    for (args, needle) in [
        (vec!["--wrenches", "0"], "wrenches"),
        (
            vec!["--methods", "simplex"],
            "--methods: unknown method \"simplex\"",
        ),
        (
            vec!["--classes", "edge"],
            "--classes: unknown class \"edge\"",
        ),
        (vec!["--vehicle", garbage.to_str().unwrap()], "--vehicle[0]"),
        (vec!["--vehicle", "hexarotor"], "already in the suite"),
        (
            vec!["--vehicle", "quadrotor", "--no-presets"],
            "not fully actuated",
        ),
    ] {
        let mut all = vec!["alloc-bench", "--quiet", "--out", out];
        all.extend(args);
        let o = run(&all, None);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(needle),
            "{all:?}: {stderr}"
        );
        common::assert_tidy(&stderr);
        assert!(!out_dir.exists(), "{all:?} wrote {out}");
    }
}
