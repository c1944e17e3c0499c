//! Whole missions.
//!
//! - `paper_hexarotor_end_to_end/<allocator>`: the default scenario through [`sim::run`], every
//!   output file written into a temporary folder. Targets: ≥ 300× real time with the active
//!   set, ≥ 10× with Clarabel (real-time factor = 30 s / median).
//! - `closed_loop/<n>`: 2 s of a team of `n` space tugs around the paper's payload (grasp points
//!   on a 1.2 m circle), no outputs, team oracle off, n = 4, 16, 64, 256, 1000: the cost per simulated second
//!   should grow linearly in `n`, and 1000 agents run at least in real time.
//! - `mission_throughput/paper-hexarotor`: the default 30 s mission's closed loop as a sweep
//!   runs it (no files, oracle off): the target is ≥ 30 runs/s per core (≤ 33 ms).
//! - `plant/<rigid|mujoco|mujoco-actuated>/<scenario>` (feature `mujoco`): the `paper-tug` and
//!   `paper-hexarotor` closed loops (30 s, no outputs) on each plant; MuJoCo flying the scene's
//!   actuators should take at most twice the wall time of MuJoCo pushed by wrenches.
//! - `decentralization/<law>/<oracle>`: the default mission's 30 s closed loop (no files) under
//!   own-point feedback and margin-aware damping, each with the team oracle off and on; agent 1
//!   lost at 10 s (the loss the full damping goes short on), and agent 0 (the default's). The
//!   oracle is an analysis: the target is ≤ 2× the wall time without it.
//! - `team_oracle/<inside|outside>`: one oracle check of the default team (24 rotors) at a
//!   demand inside its attainable set (the closed form) and out of reach (the active set, warm
//!   from the last one), seeded, setup out of the timed loop.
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
    // The controllers' cost, not the team oracle's: the oracle's joint allocation over every
    // living actuator (9 n of them) grows faster than linearly in n.
    s.analysis.oracle = false;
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
    for n in [4, 16, 64, 256, 1000] {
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

fn mission_throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("mission_throughput");
    group.sample_size(10);
    let mut scenario = Scenario::builtin("paper-hexarotor").expect("built-in");
    scenario.analysis.oracle = false;
    group.bench_function("paper-hexarotor", |b| {
        b.iter(|| {
            let outcome = Mission::new(black_box(&scenario))
                .expect("valid")
                .run(&mut |_, _| {})
                .expect("the mission runs");
            black_box(outcome.ticks.len())
        })
    });
    group.finish();
}

/// The paper missions' closed loops (30 s, no outputs) on each plant, side by side (feature
/// `mujoco`).
#[cfg(feature = "mujoco")]
fn plants(c: &mut Criterion) {
    use cotransport::mujoco::{Drive, MujocoPlant};
    let mut group = c.benchmark_group("plant");
    group.sample_size(10);
    for name in ["paper-tug", "paper-hexarotor"] {
        let scenario = Scenario::builtin(name).expect("built-in");
        group.bench_function(BenchmarkId::new("rigid", name), |b| {
            b.iter(|| {
                let o = Mission::new(&scenario).expect("valid").run(&mut |_, _| {});
                black_box(o.expect("runs").ticks.len())
            })
        });
        for (plant, drive) in [
            ("mujoco", Drive::Wrenches),
            ("mujoco-actuated", Drive::Actuators),
        ] {
            let factory = MujocoPlant::factory(&scenario, drive);
            group.bench_function(BenchmarkId::new(plant, name), |b| {
                b.iter(|| {
                    let o = Mission::with_plant(&scenario, &factory)
                        .expect("valid")
                        .run(&mut |_, _| {});
                    black_box(o.expect("runs").ticks.len())
                })
            });
        }
    }
    group.finish();
}

#[cfg(not(feature = "mujoco"))]
fn plants(_: &mut Criterion) {}

fn decentralization(c: &mut Criterion) {
    use cotransport::control::Feedback;
    let mut group = c.benchmark_group("decentralization");
    group.sample_size(10);
    for lost in [0, 1] {
        for (law, feedback) in [
            ("own-point", Feedback::OwnPoint),
            ("margin-aware", Feedback::MarginAware),
        ] {
            for oracle in [false, true] {
                let mut s = Scenario::builtin("paper-hexarotor").expect("built-in");
                s.controller.feedback = feedback;
                s.analysis.oracle = oracle;
                if let Some(sim::EventKind::AgentLoss { agent }) =
                    s.events.first_mut().map(|e| &mut e.kind)
                {
                    *agent = lost;
                }
                let name = format!(
                    "{law}/oracle-{}/agent-{lost}-lost",
                    if oracle { "on" } else { "off" }
                );
                group.bench_function(name, |b| {
                    b.iter(|| {
                        let o = Mission::new(black_box(&s))
                            .expect("valid")
                            .run(&mut |_, _| {});
                        black_box(o.expect("runs").ticks.len())
                    })
                });
            }
        }
    }
    group.finish();
}

fn team_oracle(c: &mut Criterion) {
    use cotransport::sim::oracle::{TeamAllocation, TeamVehicle};
    use nalgebra::Vector6;
    let s = Scenario::builtin("paper-hexarotor").expect("built-in");
    let team = s.team().expect("a team");
    let effectiveness: Vec<_> = team
        .iter()
        .map(|(v, _)| v.effectiveness().expect("full rank"))
        .collect();
    let vehicles: Vec<TeamVehicle<'_>> = effectiveness
        .iter()
        .zip(&team)
        .map(|(e, (_, mount))| TeamVehicle::healthy(e, *mount))
        .collect();
    let mut oracle = TeamAllocation::oracle(&vehicles).expect("an oracle");
    let mut group = c.benchmark_group("team_oracle");
    // Hover of the composite plus a small torque: inside; ten times the weight: out of reach.
    let inside = Vector6::new(0.0, 0.0, 363.0, 20.0, -30.0, 5.0);
    let outside: Vec<Vector6<f64>> = (0..64)
        .map(|k| {
            let a = k as f64 * 0.1;
            Vector6::new(
                400.0 * a.cos(),
                400.0 * a.sin(),
                3000.0,
                300.0,
                -200.0,
                50.0 * a.sin(),
            )
        })
        .collect();
    group.bench_function("inside", |b| {
        b.iter(|| black_box(oracle.check(black_box(&inside))))
    });
    let mut k = 0;
    group.bench_function("outside", |b| {
        b.iter(|| {
            k = (k + 1) % outside.len();
            black_box(oracle.check(black_box(&outside[k])))
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    end_to_end,
    closed_loop,
    mission_throughput,
    plants,
    decentralization,
    team_oracle
);
criterion_main!(benches);
