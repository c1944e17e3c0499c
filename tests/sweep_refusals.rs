//! A sweep is refused before anything runs when its file is wrong, naming the field; a run that
//! is refused or diverges on the way is a row with its error, never a crash of the sweep.

use cotransport::sweep::{Status, Sweep, Table, run_one};

use crate::common;

/// A sweep over the default mission shortened to 2 s, with `vary` appended.
fn sweep(vary: &str) -> String {
    format!(
        r#"
name = "t"
base = "paper-hexarotor"
draws = 2

[[vary]]
path = "duration"
kind = "grid"
values = [2.0]

[[vary]]
path = "events[0].at"
kind = "grid"
values = [1.0]
{vary}
"#
    )
}

fn refusal(vary: &str) -> String {
    Sweep::from_toml(&sweep(vary)).unwrap_err().to_string()
}

#[test]
fn bad_sweep_files_are_refused_naming_the_field() {
    // The control: the same file without a mistake is accepted.
    let ok = Sweep::from_toml(&sweep(
        "[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlow = 200.0\nhigh = 300.0",
    ))
    .unwrap();
    assert_eq!(ok.len(), 2);

    let cases: [(&str, &str); 12] = [
        // must fail: a deliberately wrong path.
        (
            "[[vary]]\npath = \"events[0].agnet\"\nkind = \"grid\"\nvalues = [1]",
            "vary[2].values[0]: events[0]: unknown field `agnet`",
        ),
        (
            "[[vary]]\npath = \"events[3].agent\"\nkind = \"grid\"\nvalues = [1]",
            "vary[2].values[0]: events[3]: events has 1 entry",
        ),
        (
            "[[vary]]\npath = \"events[0].agent\"\nkind = \"grid\"\nvalues = [1, 7]",
            "vary[2].values[1]: events[0].agent: no agent 7",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlow = 3.0\nhigh = 3.0",
            "vary[2].low: needs low < high",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"normal\"\nmean = 3.0\nsd = 0.0",
            "vary[2].sd: must be a positive",
        ),
        (
            "[[vary]]\npath = \"allocation.method\"\nkind = \"choice\"\nvalues = []",
            "vary[2].values: must not be empty",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlow = 1.0\nhigh = 3.0\nmean = 2.0",
            "vary[2].mean: not a field of a uniform draw",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlow = 1.0",
            "vary[2].high: missing",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlo = 1.0\nhigh = 3.0",
            "vary[2]",
        ),
        (
            "[[vary]]\npath = \"controller.k[0]\"\nkind = \"gaussian\"\nmean = 1.0",
            "vary[2].kind",
        ),
        (
            "[[vary]]\nname = \"c\"\nkind = \"cases\"\ncases = [{ label = \"a\", set = { \"controller.kk\" = 1 } }]",
            "vary[2].cases[0].set: controller",
        ),
        (
            "[[vary]]\npath = \"controller.sharing\"\nkind = \"choice\"\nvalues = [\"equal\", \"shared\"]",
            "vary[2].values[1]: controller.sharing",
        ),
    ];
    for (vary, expected) in cases {
        let e = refusal(vary);
        assert!(e.starts_with(expected), "{vary}\n→ {e}");
        common::assert_tidy(&e);
    }
    // Top-level and [held] mistakes.
    let e = Sweep::from_toml(&(sweep("") + "\nseeed = 3"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("seeed"), "{e}");
    let e = Sweep::from_toml(&sweep("").replace("draws = 2", "draws = 2\n[held]\nposition = -1.0"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("held.position"), "{e}");
    let e = Sweep::from_toml(&sweep("").replace("paper-hexarotor", "no-such-scenario"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("base:"), "{e}");
    // Run 0's overrides together: events emptied, then an event's field set.
    let e = refusal(
        "[[vary]]\nname = \"c\"\nkind = \"cases\"\ncases = [{ label = \"none\", set = { events = [] } }]\n\
         [[vary]]\npath = \"events[0].agent\"\nkind = \"grid\"\nvalues = [1]",
    );
    assert!(
        e.starts_with("vary[3].values[0]: events[0]") && e.contains("run 0"),
        "{e}"
    );
    // A typo in one entry's path, hidden in run 0 by a later case that empties the events: the
    // entry with the typo is blamed, not the case that reveals it.
    let e = refusal(
        "[[vary]]\npath = \"events[0].att\"\nkind = \"uniform\"\nlow = 1.0\nhigh = 2.0\n\
         [[vary]]\nname = \"c\"\nkind = \"cases\"\ncases = [{ label = \"none\", set = { events = [] } }, \
         { label = \"2\", set = { \"events[0].agent\" = 2 } }]",
    );
    assert!(
        e.starts_with("vary[2]: events[0]: unknown field `att`")
            && e.contains("vary[3].cases[1].set"),
        "{e}"
    );
}

#[test]
fn the_binary_refuses_in_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("bad.toml");
    std::fs::write(
        &file,
        sweep("[[vary]]\npath = \"controller.k[0]\"\nkind = \"uniform\"\nlow = 5.0\nhigh = 1.0"),
    )
    .unwrap();
    let out_dir = tmp.path().join("out");
    let out = common::cotransport(
        &[
            "sweep",
            file.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("vary[2].low: needs low < high"), "{stderr}");
    assert!(!out_dir.exists(), "nothing ran");
    for (args, expected) in [
        (vec!["sweep", "no-such-sweep"], "neither a built-in sweep"),
        (
            vec!["sweep", "paper-hexarotor-losses", "--shard", "3/2"],
            "--shard",
        ),
        (
            vec!["sweep", "paper-hexarotor-losses", "--jobs", "0"],
            "--jobs",
        ),
    ] {
        let out = common::cotransport(&args, None);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
}

#[test]
fn refused_and_diverging_runs_are_rows_with_their_error() {
    // Normal draws of the payload mass around 0.5 kg with σ = 2 kg: some are negative, and
    // those runs' scenarios are refused; the others fly.
    let text = sweep("[[vary]]\npath = \"payload.mass\"\nkind = \"normal\"\nmean = 0.5\nsd = 2.0");
    let s = Sweep::from_toml(&text.replace("draws = 2", "draws = 6")).unwrap();
    let rows: Vec<_> = (0..s.len()).map(|i| run_one(&s, i)).collect();
    let refused: Vec<_> = rows
        .iter()
        .filter(|r| r.status == Status::Refused)
        .collect();
    assert!(
        !refused.is_empty() && refused.len() < rows.len(),
        "{rows:?}"
    );
    for r in &refused {
        let e = r.error.as_deref().unwrap();
        assert!(e.starts_with("payload: mass must be positive"), "{e}");
        assert!(r.metrics.is_none());
    }

    // A spin of thousands of rad/s, far beyond what the physics step resolves: the plant
    // overflows in the second tick, and the run is a `diverged` row with the mission's error.
    let s = Sweep::from_toml(&sweep(
        "[[vary]]\npath = \"initial.angular_velocity\"\nkind = \"grid\"\nvalues = [[0.0, 0.0, 0.0], [4e3, 6e3, 2e3]]",
    ))
    .unwrap();
    let rows: Vec<_> = (0..s.len()).map(|i| run_one(&s, i)).collect();
    assert_eq!(rows.len(), 4);
    assert!(
        rows[..2].iter().all(|r| r.status != Status::Diverged),
        "{rows:?}"
    );
    for r in &rows[2..] {
        assert_eq!(r.status, Status::Diverged, "{r:?}");
        assert!(r.error.as_deref().unwrap().contains("non-finite"), "{r:?}");
    }
    // And the table holds them.
    let table = Table::from_rows(&s, rows).unwrap();
    let csv = String::from_utf8(table.to_csv().unwrap()).unwrap();
    assert_eq!(csv.matches(",diverged,").count(), 2, "{csv}");
    table.to_parquet().unwrap();
}

/// A draw the team oracle refuses is an `uncarriable` row, not flown, its error naming the test:
/// the default path at 1× flies, at 16× its frequencies (beyond the rotors' summed thrust) the
/// reference test refuses it, and a 500 kg payload the hover test refuses first.
#[test]
fn uncarriable_draws_are_rows_naming_the_oracles_test() {
    let s = Sweep::from_toml(&sweep(
        "[[vary]]\npath = \"reference.frequency\"\nkind = \"grid\"\nvalues = [[0.5, 0.5], [8.0, 8.0]]",
    ))
    .unwrap();
    let rows: Vec<_> = (0..s.len()).map(|i| run_one(&s, i)).collect();
    assert_eq!(rows.len(), 4);
    for r in &rows[..2] {
        assert_ne!(r.status, Status::Uncarriable, "{r:?}");
        assert!(r.metrics.is_some(), "{r:?}");
    }
    for r in &rows[2..] {
        assert_eq!(r.status, Status::Uncarriable, "{r:?}");
        assert!(r.metrics.is_none(), "{r:?}");
        let e = r.error.as_deref().unwrap();
        assert!(
            e.starts_with("uncarriable: the reference needs more than the living actuators give"),
            "{e}"
        );
    }
    let s = Sweep::from_toml(&sweep(
        "[[vary]]\npath = \"payload.mass\"\nkind = \"grid\"\nvalues = [500.0]",
    ))
    .unwrap();
    let r = run_one(&s, 0);
    assert_eq!(r.status, Status::Uncarriable, "{r:?}");
    let e = r.error.as_deref().unwrap();
    assert!(
        e.starts_with("uncarriable: the team's least relative shortfall at hover"),
        "{e}"
    );
}
