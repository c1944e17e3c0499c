//! Sweep throughput on the default 30 s mission (the targets: ≥ 30 runs/s per core,
//! ≥ 1.8× on 2 jobs, per-run overhead ≤ 5 %). Prints, for `RUNS` runs each (median of
//! `REPEATS` interleaved repeats):
//!
//! - bare: `cotransport_sim::run(&scenario, None, …)` in a loop on one thread;
//! - sweep, jobs 1 and 2: [`execute`] of a sweep of `RUNS` identical runs of the same mission
//!   (no vary entries, `draws = RUNS`) into a temporary folder: scenario building, the run, its
//!   row, the journal and every output file included;
//!
//! and derives runs/s per core, the scaling from 1 to 2 jobs and the overhead per run against
//! bare. Run: `cargo bench -p cotransport-sweep --bench throughput` (`RUNS=…` to change).

use std::io::Write;
use std::time::Instant;

use cotransport_sim::Scenario;
use cotransport_sweep::{Options, Sweep, execute};

const REPEATS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let scenario = Scenario::builtin("paper-hexarotor").expect("built-in");
    let sweep = Sweep::from_toml(&format!(
        "name = \"throughput\"\nbase = \"paper-hexarotor\"\ndraws = {runs}\n"
    ))
    .expect("a valid sweep");
    let bare_once = || {
        let t = Instant::now();
        for _ in 0..runs {
            let run = cotransport_sim::run(&scenario, None, &mut |_, _| {})
                .expect("the default mission runs");
            std::hint::black_box(run.summary.ticks);
        }
        t.elapsed().as_secs_f64()
    };
    let swept_once = |jobs: usize| {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let options = Options {
            jobs: Some(jobs),
            shard: None,
        };
        let t = Instant::now();
        let report = execute(&sweep, dir.path(), &options, &|_, _| {}).expect("the sweep runs");
        assert_eq!(report.counts.runs as usize, runs);
        t.elapsed().as_secs_f64()
    };
    // Interleaved, so that a load that comes and goes (other builds) spreads over all three.
    let (mut b, mut j1, mut j2) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..REPEATS {
        b.push(bare_once());
        j1.push(swept_once(1));
        j2.push(swept_once(2));
    }
    let (bare, one, two) = (median(b), median(j1), median(j2));
    let rate = |wall: f64, cores: f64| runs as f64 / wall / cores;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "default 30 s mission, {runs} runs, median of {REPEATS}, {} cores available\n\
         bare (cotransport_sim::run, no files, 1 thread): {:.2} s, {:.1} runs/s, {:.0}x real time\n\
         sweep --jobs 1: {:.2} s, {:.1} runs/s per core; overhead against bare {:+.1} % per run\n\
         sweep --jobs 2: {:.2} s, {:.1} runs/s per core, {:.1} runs/s in all; scaling {:.2}x",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        bare,
        rate(bare, 1.0),
        30.0 * rate(bare, 1.0),
        one,
        rate(one, 1.0),
        100.0 * (one / bare - 1.0),
        two,
        rate(two, 2.0),
        rate(two, 1.0),
        one / two
    );
}
