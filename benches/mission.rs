//! Whole missions (issue 5).
//!
//! - `paper_hexarotor_end_to_end/<allocator>`: the default scenario through [`sim::run`], every
//!   output file written into a temporary folder. Targets: ≥ 300× real time with the active
//!   set, ≥ 10× with Clarabel (real-time factor = 30 s / median).
//! - `closed_loop/<n>`: 2 s of a team of `n` space tugs around the paper's payload (grasp points
//!   on a 1.2 m circle), no outputs: the cost per simulated second should grow linearly in `n`.
//! - `plant/<rigid|mujoco>` (feature `mujoco`): the `paper-tug` closed loop on each plant.
//!
//! Run: `cargo bench --bench mission` (add `--features mujoco` for the plants).

use std::hint::black_box;

use cotransport::alloc::Method;
use cotransport::sim::{self, AgentSpec, Mission, Scenario};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn end_to_end(c: &mut Criterion) {
    let mut group = c.benchmark_group("paper_hexarotor_end_to_end");
    group.sample_size(10);
    let dir = tempfile::tempdir().expect("a temporary folder");
    for method in [Method::ActiveSet, Method::Clarabel] {
        let mut scenario = Scenario::builtin("paper-hexarotor").expect("built-in");
        scenario.allocation.method = method;
        group.bench_function(method.name(), |b| {
            b.iter(|| {
                let run = sim::run(black_box(&scenario), Some(dir.path()), &mut |_, _| {})
                    .expect("the mission runs");
                black_box(run.summary.ticks)
            })
        });
    }
    group.finish();
}

/// `n` space tugs evenly around a 1.2 m circle on the paper's payload.
fn ring(n: usize) -> Scenario {
    let mut s = Scenario::builtin("paper-tug").expect("built-in");
    s.duration = 2.0;
    s.events.clear();
    s.agents = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let grasp = [1.2 * a.cos(), 1.2 * a.sin(), 0.1];
            AgentSpec {
                vehicle: "space-tug".into(),
                grasp,
                initial_d: grasp,
            }
        })
        .collect();
    s
}

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop");
    group.sample_size(10);
    for n in [4, 16, 64] {
        let scenario = ring(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &scenario, |b, s| {
            b.iter(|| {
                let outcome = Mission::new(s)
                    .expect("valid")
                    .run(&mut |_, _| {})
                    .expect("the mission runs");
                black_box(outcome.ticks.len())
            })
        });
    }
    group.finish();
}

/// `paper-tug` closed loop (30 s, no outputs) on each plant, side by side (feature `mujoco`).
#[cfg(feature = "mujoco")]
fn plants(c: &mut Criterion) {
    use cotransport::sim::mujoco_plant::MujocoPlant;
    let mut group = c.benchmark_group("plant");
    group.sample_size(10);
    let scenario = Scenario::builtin("paper-tug").expect("built-in");
    group.bench_function("rigid", |b| {
        b.iter(|| {
            let o = Mission::new(&scenario).expect("valid").run(&mut |_, _| {});
            black_box(o.expect("runs").ticks.len())
        })
    });
    let factory = MujocoPlant::factory(&scenario);
    group.bench_function("mujoco", |b| {
        b.iter(|| {
            let o = Mission::with_plant(&scenario, &factory)
                .expect("valid")
                .run(&mut |_, _| {});
            black_box(o.expect("runs").ticks.len())
        })
    });
    group.finish();
}

#[cfg(not(feature = "mujoco"))]
fn plants(_: &mut Criterion) {}

criterion_group!(benches, end_to_end, closed_loop, plants);
criterion_main!(benches);
