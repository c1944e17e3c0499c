//! `cotransport run` and `cotransport scenario` through the real binary: every output file,
//! byte-identical reruns, built-ins printed as TOML that parses back, one-line errors.

use std::path::Path;
use std::process::Output;

use cotransport::sim::Scenario;
use cotransport::sim::report::files::FILES;

use crate::common;

fn cotransport(args: &[&str]) -> Output {
    common::cotransport(args, None)
}

fn run_into(dir: &Path, scenario: &str) -> Output {
    let out = cotransport(&["run", scenario, "--quiet", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn run_writes_every_output_and_reruns_byte_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let out = run_into(&a, "paper-tug");
    run_into(&b, "paper-tug");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("paper-tug on the rigid plant"), "{stdout}");
    assert!(stdout.contains("agent 0 lost"), "{stdout}");
    assert!(
        !stdout.contains("hover load"),
        "zero gravity has none: {stdout}"
    );
    for name in FILES {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty(), "{name} is empty");
        assert!(x == y, "{name} differs between two runs");
    }
    assert!(a.join("timing.json").exists());
    // No temporary file is left behind.
    for entry in std::fs::read_dir(&a).unwrap() {
        let name = entry.unwrap().file_name();
        assert!(!name.to_string_lossy().ends_with(".tmp"), "{name:?}");
    }
    // The trajectory has one row per control tick and the promised columns.
    let csv = std::fs::read_to_string(a.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(lines.count(), 3000);
    for column in [
        "t",
        "q_w",
        "s_w_z",
        "V",
        "a3_J_zz",
        "a3_d_z",
        "a0_desired_tau_z",
        "a0_realised_f_x",
        "a0_u8",
        "a0_wrench_realised",
        "a0_shortfall",
        "ref_a_x",
        "ref_alpha_z",
        "true_m",
        "total_body_tau_z",
    ] {
        assert!(header.contains(&column), "no column {column}");
    }
    // The data dictionary describes exactly the header's columns, in order.
    let dictionary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("trajectory.columns.json")).unwrap())
            .unwrap();
    let described: Vec<&str> = dictionary["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(described, header);
    let u8_unit = dictionary["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "a0_u8")
        .map(|c| c["unit"].as_str().unwrap().to_owned());
    assert_eq!(
        u8_unit.as_deref(),
        Some("N m"),
        "the tug's wheels give torque"
    );
    // The copy of the scenario runs as the original.
    let copy = std::fs::read_to_string(a.join("scenario.toml")).unwrap();
    assert_eq!(
        Scenario::from_toml(&copy).unwrap(),
        Scenario::builtin("paper-tug").unwrap()
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["phases"].as_array().unwrap().len(), 2);
    let saturation: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("saturation.json")).unwrap()).unwrap();
    assert_eq!(saturation["agents"].as_array().unwrap().len(), 4);
}

#[test]
fn scenario_show_prints_toml_that_runs_as_the_built_in() {
    let list = cotransport(&["scenario", "list"]);
    let text = String::from_utf8_lossy(&list.stdout);
    for (name, _) in cotransport::sim::scenario::BUILTIN {
        assert!(text.contains(name), "{text}");
        let out = cotransport(&["scenario", "show", name]);
        assert!(out.status.success());
        let shown = Scenario::from_toml(&String::from_utf8_lossy(&out.stdout)).unwrap();
        assert_eq!(shown, Scenario::builtin(name).unwrap());
    }
}

/// `scenario keys` prints the library's keys reference, and it flies as the example it
/// documents.
#[test]
fn scenario_keys_prints_every_key_with_its_default() {
    let out = cotransport(&["scenario", "keys"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        text.trim_end(),
        Scenario::keys_reference().unwrap().trim_end()
    );
    let mut shown = Scenario::from_toml(&text).unwrap();
    let example = Scenario::from_toml(cotransport::sim::scenario::KEYS_EXAMPLE).unwrap();
    // The same scenario, its derived gains written out as numbers.
    shown.controller.derived = example.controller.derived.clone();
    assert_eq!(shown, example);
}

#[test]
fn bad_scenarios_fail_with_one_line_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let base = cotransport::sim::scenario::builtin_text("paper-tug").unwrap();
    let cases = [
        ("duration = 30.0", "duration = 30.0\nspeed = 2.0", "speed"),
        (
            "control_period = 0.01",
            "control_period = 0.0125",
            "control_period",
        ),
        ("agent = 0", "agent = 9", "events[0].agent"),
        ("mass = 5.0", "mass = -5.0", "mass"),
    ];
    for (old, new, field) in cases {
        assert!(base.contains(old));
        let path = tmp.path().join("bad.toml");
        std::fs::write(&path, base.replacen(old, new, 1)).unwrap();
        let out = cotransport(&[
            "run",
            path.to_str().unwrap(),
            "--quiet",
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(field), "{field}: {err}");
        assert!(!err.contains("panicked"));
        assert!(
            !tmp.path().join("o").exists(),
            "no output for a refused scenario"
        );
    }
    let out = cotransport(&["run", "no-such-scenario"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("neither a built-in"));
}

/// The figure in the README is the default run's `error.svg`, byte for byte (regenerate with
/// `cargo run --release -- run && cp runs/paper-hexarotor/error.svg docs/figures/paper-hexarotor-error.svg`),
/// and the hover load line of its printout is the one the README shows.
#[test]
fn readme_figure_is_the_default_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let out = cotransport(&["run", "--quiet", "--out", tmp.path().to_str().unwrap()]);
    assert!(out.status.success());
    // Its printout carries the oracle's hover load after the loss, as the README shows.
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let load = 1.0 / cotransport::sim::oracle::hover_margin(&s).unwrap().unwrap();
    let line = format!("hover load (team oracle, weakest phase): {load:.2}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains(&line), "{stdout}");
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"));
    assert!(
        readme.unwrap().contains(&line),
        "README.md does not show {line:?}"
    );
    let fresh = std::fs::read(tmp.path().join("error.svg")).unwrap();
    let docs = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures/paper-hexarotor-error.svg"),
    )
    .unwrap();
    assert!(
        fresh == docs,
        "docs/figures/paper-hexarotor-error.svg is stale"
    );
}

/// A run stopped by a fault leaves nothing that looks complete: the earlier run's files in the
/// same folder are gone, and only the rows so far and the error remain, under names that say so
/// (the error alone when the run stopped before its first row: no header-less CSV).
#[test]
fn a_fault_leaves_no_complete_looking_output() {
    let tmp = tempfile::tempdir().unwrap();
    let base = cotransport::sim::scenario::builtin_text("paper-tug").unwrap();
    let old = "[initial]\n";
    assert!(base.contains(old));
    // Spins far beyond what Runge–Kutta resolves at the 1 ms physics step (the bounded
    // actuators and estimates cannot blow the plant up): 7 rad per step overflows in the
    // second tick, after one row; 37 rad per step in the first.
    for (spin, rows, files) in [
        (
            "[4e3, 6e3, 2e3]",
            1,
            &["error.json", "trajectory.incomplete.csv"][..],
        ),
        ("[2e4, 3e4, 1e4]", 0, &["error.json"][..]),
    ] {
        let dir = tmp.path().join(format!("out-{rows}"));
        run_into(&dir, "paper-tug");
        assert!(dir.join("summary.json").exists());
        let file = tmp.path().join("diverges.toml");
        let set = format!("[initial]\nangular_velocity = {spin}\n");
        std::fs::write(&file, base.replacen(old, &set, 1)).unwrap();
        let out = cotransport(&[
            "run",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            dir.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains("non-finite between t = ")
                && err.contains(&format!("holds only {}", files.join(" and "))),
            "{err}"
        );
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, files, "{spin}");
        let error: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("error.json")).unwrap())
                .unwrap();
        assert_eq!(error["complete"], false);
        assert_eq!(error["ticks_completed"], rows);
        assert_eq!(error["files"], serde_json::json!(files));
        if rows > 0 {
            let csv = std::fs::read_to_string(dir.join("trajectory.incomplete.csv")).unwrap();
            assert_eq!(csv.lines().count(), 1 + rows, "{spin}");
        }
    }
}

#[test]
fn export_mjcf_writes_the_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("scene.xml");
    let out = cotransport(&[
        "export-mjcf",
        "paper-hexarotor",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let xml = std::fs::read_to_string(&file).unwrap();
    assert!(xml.starts_with("<mujoco model=\"paper-hexarotor\">"));
    assert_eq!(xml.matches("<body name=\"agent").count(), 4);
    let stdout = cotransport(&["export-mjcf", "paper-hexarotor"]);
    assert_eq!(
        String::from_utf8_lossy(&stdout.stdout).trim_end(),
        xml.trim_end()
    );
}

/// Without the feature, the MuJoCo plants are refused in one line saying how to get them.
#[cfg(not(feature = "mujoco"))]
#[test]
fn plant_mujoco_needs_the_feature() {
    for plant in ["mujoco", "mujoco-actuated"] {
        let out = cotransport(&["run", "paper-tug", "--plant", plant, "--quiet"]);
        assert_eq!(out.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(&format!("{plant} needs a build with --features mujoco")),
            "{stderr}"
        );
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    }
}

/// `tune` gives the hover load with the whole team and after the worst single loss, the team
/// oracle's figures (`1/λ`), above `[controller]`; the printed scenario still parses.
#[test]
fn tune_prints_the_hover_load_before_and_after_the_worst_single_loss() {
    let out = cotransport(&["tune", "paper-hexarotor"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let m = cotransport::sim::oracle::single_loss_margins(&s)
        .unwrap()
        .unwrap();
    let (agent, Some(after)) = m.worst().unwrap() else {
        panic!("the default team survives any single loss")
    };
    let whole = format!("{:.2} with the whole team,", 1.0 / m.whole);
    let worst = format!(
        "# {:.2} after losing agent {agent} (the worst single loss)",
        1.0 / after
    );
    let at = text.find("# Hover load").expect(&text);
    let controller = text.find("[controller]").unwrap();
    assert!(at < controller, "{text}");
    assert!(text[at..controller].contains(&whole), "{text}");
    assert!(text[at..controller].contains(&worst), "{text}");
    assert_ne!(whole, worst);
    // Then the oracle's split after that loss, one line per survivor.
    let split = cotransport::sim::oracle::hover_split(&s, Some(agent))
        .unwrap()
        .unwrap();
    let head = format!("# The oracle's hover split after losing agent {agent} ");
    let from = text.find(&head).expect(&text);
    assert!(at < from && from < controller, "{text}");
    for p in &split {
        let line = format!("#   agent {}: force (", p.agent);
        assert_eq!(text[from..controller].contains(&line), p.alive, "{text}");
        if p.alive {
            let up = format!("{:.0}) N, local torque", p.force[2]);
            assert!(text[from..controller].contains(&up), "{up} in {text}");
        }
    }
    Scenario::from_toml(&text).unwrap();
    // A payload the team cannot hold: said so; in zero gravity: nothing.
    let tmp = tempfile::tempdir().unwrap();
    let heavy = common::with_payload_mass(&s, 500.0);
    let file = tmp.path().join("heavy.toml");
    std::fs::write(&file, heavy.to_toml().unwrap()).unwrap();
    let out = cotransport(&["tune", file.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("the whole team cannot hold the composite still"),
        "{text}"
    );
    let out = cotransport(&["tune", "paper-tug"]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stdout).contains("Hover load"));
}
