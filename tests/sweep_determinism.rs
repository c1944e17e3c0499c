//! A sweep's table depends on the sweep alone: `--jobs 1`, `--jobs 2`, two shards merged, and a
//! sweep interrupted and resumed give byte-identical Parquet and CSV (and summaries), through
//! the real binary. Merging refuses a shard of another sweep and an incomplete set of shards;
//! resuming refuses a journal of another sweep.

use std::path::{Path, PathBuf};
use std::process::Output;

use cotransport::sim::Scenario;

use crate::common;

fn cotransport(args: &[&str]) -> Output {
    common::cotransport(args, None)
}

/// Files that must be byte-identical between two folders of the same sweep.
const SAME: [&str; 5] = [
    "runs.parquet",
    "runs.csv",
    "columns.json",
    "summary.json",
    "summary.md",
];

/// A 2 s version of the default mission (agent 0 lost at 1 s) as `base.toml`, and a sweep of
/// it in `sweep.toml`: the loss time drawn, three lost-agent cases, two draws: 6 runs.
fn small_sweep(dir: &Path, seed: u64) -> PathBuf {
    let mut base = Scenario::builtin("paper-hexarotor").unwrap();
    base.duration = 2.0;
    base.events[0].at = 1.0;
    std::fs::write(dir.join("base.toml"), base.to_toml().unwrap()).unwrap();
    let sweep = format!(
        r#"
name = "small"
description = "test sweep"
base = "base.toml"
seed = {seed}
draws = 2

[[vary]]
name = "loss_time_s"
path = "events[0].at"
kind = "uniform"
low = 0.5
high = 1.5

[[vary]]
name = "lost_agent"
kind = "cases"
cases = [
  {{ label = "none", set = {{ events = [] }} }},
  {{ label = "0", set = {{ "events[0].agent" = 0 }} }},
  {{ label = "2", set = {{ "events[0].agent" = 2 }} }},
]
"#
    );
    let path = dir.join(format!("sweep-{seed}.toml"));
    std::fs::write(&path, sweep).unwrap();
    path
}

fn ok(out: Output) -> String {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn refused(out: Output) -> String {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    stderr
}

fn sweep_into(sweep: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "sweep",
        sweep.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(cotransport(&args))
}

fn assert_same(a: &Path, b: &Path, names: &[&str]) {
    for name in names {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty(), "{name} is empty");
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn jobs_shards_and_resume_give_byte_identical_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = small_sweep(tmp.path(), 1);
    let d = |n: &str| tmp.path().join(n);
    let stdout = sweep_into(&sweep, &d("one"), &["--jobs", "1"]);
    assert!(stdout.contains("6 runs:"), "{stdout}");
    sweep_into(&sweep, &d("two"), &["--jobs", "2"]);
    assert_same(&d("one"), &d("two"), &SAME);
    assert_same(&d("one"), &d("two"), &["sweep.json"]);

    // Two shards, merged.
    sweep_into(&sweep, &d("s1"), &["--shard", "1/2", "--jobs", "2"]);
    sweep_into(&sweep, &d("s2"), &["--shard", "2/2"]);
    let csv = std::fs::read_to_string(d("s1").join("runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "shard 1/2 holds runs 0, 2, 4");
    let (s1, s2, m) = (d("s1"), d("s2"), d("merged"));
    let (s1, s2, m) = (
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
        m.to_str().unwrap(),
    );
    ok(cotransport(&["sweep", "merge", s1, s2, "--out", m]));
    assert_same(&d("one"), &d("merged"), &SAME);
    assert_same(&d("one"), &d("merged"), &["sweep.json"]);

    // An interrupted sweep: the journal's header, two whole rows and half of a third.
    let journal = std::fs::read_to_string(d("one").join("journal.jsonl")).unwrap();
    let lines: Vec<&str> = journal.lines().collect();
    assert_eq!(lines.len(), 7);
    std::fs::create_dir_all(d("resumed")).unwrap();
    let partial = format!(
        "{}\n{}\n{}\n{}",
        lines[0],
        lines[3],
        lines[1],
        &lines[2][..lines[2].len() / 2]
    );
    std::fs::write(d("resumed").join("journal.jsonl"), partial).unwrap();
    let stdout = sweep_into(&sweep, &d("resumed"), &["--jobs", "2"]);
    assert!(stdout.contains("resumed: 2 runs"), "{stdout}");
    assert_same(&d("one"), &d("resumed"), &SAME);
    let journal = std::fs::read_to_string(d("resumed").join("journal.jsonl")).unwrap();
    assert_eq!(journal.lines().count(), 7, "the half line was dropped");
    // Nothing left to run: a rerun resumes all six and writes the same table.
    let stdout = sweep_into(&sweep, &d("resumed"), &[]);
    assert!(stdout.contains("resumed: 6 runs"), "{stdout}");
    assert_same(&d("one"), &d("resumed"), &SAME);

    // No temporary file is left behind.
    for entry in std::fs::read_dir(d("one")).unwrap() {
        let name = entry.unwrap().file_name();
        assert!(!name.to_string_lossy().ends_with(".tmp"), "{name:?}");
    }

    // The table says what it holds: the dictionary names every CSV column with a unit.
    let header = csv.lines().next().unwrap().to_owned();
    let dict: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d("one").join("columns.json")).unwrap()).unwrap();
    let names: Vec<&str> = dict
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(header.split(',').collect::<Vec<_>>(), names);
    assert!(names.contains(&"loss_time_s") && names.contains(&"end_position_final_m"));
    assert!(
        !names.contains(&"wall_s"),
        "wall time is kept out of the table"
    );
    let timing = std::fs::read_to_string(d("one").join("timing.csv")).unwrap();
    assert_eq!(timing.lines().count(), 7);

    // Parquet: magic bytes at both ends, the hash in the footer's metadata.
    let pq = std::fs::read(d("one").join("runs.parquet")).unwrap();
    assert!(pq.starts_with(b"PAR1") && pq.ends_with(b"PAR1"));
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d("one").join("sweep.json")).unwrap()).unwrap();
    let hash = info["hash"].as_str().unwrap();
    assert!(hash.starts_with("sha256:"), "{hash}");
    assert!(pq.windows(hash.len()).any(|w| w == hash.as_bytes()));
    assert_eq!(info["counts"]["runs"], 6);
    // "none" holds; the rows of one lost-agent case share the same drawn loss times.
    let rows: Vec<Vec<String>> = csv_rows(&d("one").join("runs.csv"));
    assert_eq!(rows.len(), 6);
    let col = |n: &str| names.iter().position(|c| *c == n).unwrap();
    assert_eq!(rows[0][col("lost_agent")], "none");
    assert_eq!(rows[0][col("phases")], "1");
    assert_eq!(rows[2][col("phases")], "2");
    assert_eq!(rows[0][col("loss_time_s")], rows[2][col("loss_time_s")]);
    assert_ne!(rows[0][col("loss_time_s")], rows[1][col("loss_time_s")]);
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn merge_and_resume_refuse_another_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let a = small_sweep(tmp.path(), 1);
    let b = small_sweep(tmp.path(), 2);
    let d = |n: &str| tmp.path().join(n);
    sweep_into(&a, &d("a1"), &["--shard", "1/2"]);
    sweep_into(&b, &d("b2"), &["--shard", "2/2"]);
    let s = |p: PathBuf| p.to_str().unwrap().to_owned();
    let e = refused(cotransport(&[
        "sweep",
        "merge",
        &s(d("a1")),
        &s(d("b2")),
        "--out",
        &s(d("m")),
    ]));
    assert!(e.contains("b2") && e.contains("another sweep"), "{e}");
    assert!(!d("m").join("runs.csv").exists(), "nothing written");
    // A missing shard.
    let e = refused(cotransport(&[
        "sweep",
        "merge",
        &s(d("a1")),
        "--out",
        &s(d("m")),
    ]));
    assert!(e.contains("3 of 6 runs are in no folder"), "{e}");
    // The same shard twice.
    let e = refused(cotransport(&[
        "sweep",
        "merge",
        &s(d("a1")),
        &s(d("a1")),
        "--out",
        &s(d("m")),
    ]));
    assert!(e.contains("shards overlap"), "{e}");
    // An unfinished shard: its journal, but not yet its sweep.json.
    std::fs::create_dir(d("u")).unwrap();
    std::fs::copy(d("a1").join("journal.jsonl"), d("u").join("journal.jsonl")).unwrap();
    let e = refused(cotransport(&[
        "sweep",
        "merge",
        &s(d("a1")),
        &s(d("u")),
        "--out",
        &s(d("m")),
    ]));
    assert!(
        e.contains("is unfinished") && e.contains("resumes it"),
        "{e}"
    );
    // Resuming into a folder of another sweep, or of another shard.
    let e = refused(cotransport(&[
        "sweep",
        &s(b.clone()),
        "--quiet",
        "--shard",
        "1/2",
        "--out",
        &s(d("a1")),
    ]));
    assert!(e.contains("another sweep"), "{e}");
    let e = refused(cotransport(&[
        "sweep",
        &s(a),
        "--quiet",
        "--shard",
        "2/2",
        "--out",
        &s(d("a1")),
    ]));
    assert!(e.contains("was written for shard 1/2, not 2/2"), "{e}");
}

/// Any run of a random-missions sweep, printed by `cotransport sweep scenario`, flies again
/// through `cotransport run` to the final errors its row holds, bit for bit; a run out of range
/// is refused in one line naming it.
#[test]
fn a_runs_printed_scenario_flies_as_its_row() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mut base = Scenario::builtin("paper-hexarotor").unwrap();
    base.duration = 2.0;
    base.events.clear();
    base.analysis.oracle = false;
    std::fs::write(dir.join("base.toml"), base.to_toml().unwrap()).unwrap();
    let sweep = dir.join("random.toml");
    std::fs::write(
        &sweep,
        "name = \"random-small\"\ndescription = \"test\"\nbase = \"base.toml\"\nseed = 3\n\
         draws = 4\n\n[random]\nteam_sizes = [3, 4]\nloss_window = [0.3, 0.6]\n",
    )
    .unwrap();
    let out = dir.join("out");
    sweep_into(&sweep, &out, &["--jobs", "1"]);
    // No field of these rows holds a comma (no run failed, so `error` is empty).
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows = csv_rows(&out.join("runs.csv"));
    assert_eq!(rows.len(), 4);
    let flown: Vec<_> = rows
        .iter()
        .filter(|r| r[col("status")] != "uncarriable")
        .collect();
    assert!(!flown.is_empty());
    for row in flown {
        let run = &row[col("run")];
        let text = ok(cotransport(&[
            "sweep",
            "scenario",
            sweep.to_str().unwrap(),
            run,
        ]));
        let file = dir.join(format!("run-{run}.toml"));
        std::fs::write(&file, text).unwrap();
        let flown = dir.join(format!("flown-{run}"));
        ok(cotransport(&[
            "run",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            flown.to_str().unwrap(),
        ]));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(flown.join("summary.json")).unwrap())
                .unwrap();
        let last = summary["phases"].as_array().unwrap().last().unwrap();
        for (column, key) in [
            ("end_position_final_m", "position_final"),
            ("end_attitude_final_rad", "attitude_final"),
        ] {
            let in_row: f64 = row[col(column)].parse().unwrap();
            assert_eq!(in_row, last[key].as_f64().unwrap(), "run {run}: {column}");
        }
    }
    let e = refused(cotransport(&[
        "sweep",
        "scenario",
        sweep.to_str().unwrap(),
        "4",
    ]));
    assert!(e.contains("run: 4 is out of range"), "{e}");
}
