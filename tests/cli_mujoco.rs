//! `cotransport run --plant mujoco` with the feature `mujoco` (run `scripts/setup-mujoco.sh`
//! first): the binary flies a mission on MuJoCo and says so. The plant's cross-validation against
//! the rigid plant is `crates/cotransport-mujoco/tests/cross_validation.rs`.

use cotransport::sim::Scenario;

/// The CLI flies a mission on MuJoCo with the feature: `--plant mujoco` and
/// `--plant mujoco-actuated` run and say so.
#[test]
fn the_cli_runs_a_mission_on_mujoco() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = Scenario::builtin("paper-tug").unwrap();
    s.duration = 2.0;
    s.events.clear();
    let file = tmp.path().join("short.toml");
    std::fs::write(&file, s.to_toml().unwrap()).unwrap();
    for plant in ["mujoco", "mujoco-actuated"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_cotransport"))
            .args([
                "run",
                file.to_str().unwrap(),
                "--plant",
                plant,
                "--quiet",
                "--out",
            ])
            .arg(tmp.path().join(plant))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary: serde_json::Value = serde_json::from_slice(
            &std::fs::read(tmp.path().join(plant).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(summary["plant"], plant);
    }
}
