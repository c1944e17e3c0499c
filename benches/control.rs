//! One agent's control step: the composite error, the regressor, the law and the adaptation
//! update (`Agent::step`), under the paper's law (`agent_step`) and under agent-frame sharing
//! with own-point feedback (`agent_step_own_point`, docs/model.md §7: its `Γ_a` is a full 10×10
//! `T Γ_θ Tᵀ` formed once, and the damping acts at the agent's point). Target: median ≤ 1 µs
//! on the project machine. `agent_step_own_point_noise_compensated`: the same with the rates'
//! noise bias removed (motion capture's attitude, velocity and angular-velocity noise: 18 more
//! evaluations of the law, docs/noise.md).
//!
//! `estimator_update_pose_and_twist`, `estimator_update_pose`: one agent's state estimator
//! taking one sample and predicting to the tick (`Estimator::update` then `state_at`: the
//! Kalman filter on position and velocity and the multiplicative EKF on attitude and angular
//! velocity, docs/noise.md), on motion capture's noise at 100 Hz. Target: median ≤ 1 µs.
//!
//! `team_step_default_64_ticks`: 64 ticks (divide by 64 for one) of the default mission's whole team (four hexarotors under
//! agent-frame sharing with margin-aware damping: law, allocation — several when the damping is
//! scaled — and update each), `cotransport_sim::component::Team::step`, the Rust figure beside
//! the Python package's `Team.step` (`crates/cotransport-py/python/bench.py`).
//!
//! Inputs (64 states along the paper's hexarotor reference; for the team, the default mission's
//! first 64 ticks, as its control loop sees them, stepped by a team built afresh for each pass,
//! its setup untimed, so its estimates are the mission's) are built before timing.
//! Run: `cargo bench --bench control`.

use std::hint::black_box;

use cotransport::control::{
    Agent, AgentOptions, Estimates, Estimator, Feedback, Gains, Lissajous, Measurement,
    MeasurementNoise, Measures, ProcessNoise, SensorNoise, Sharing, Trajectory,
};
use cotransport::model::{BodyState, Gravity, ParamVector, Reference};
use cotransport::sim::component::Team;
use cotransport::sim::{Mission, Scenario};
use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use nalgebra::{Rotation3, Vector3, Vector6};

fn control(c: &mut Criterion) {
    let path = Lissajous {
        amplitude: [1.0, 1.0],
        frequency: [0.5, 0.5],
        height: 0.0,
        rotation: Rotation3::identity(),
    };
    let inputs: Vec<(BodyState, Reference)> = (0..64)
        .map(|i| {
            let t = i as f64 * 0.05;
            let r = path.reference(t);
            let state = BodyState {
                position: r.position + Vector3::new(0.05, -0.02, 0.01),
                rotation: Rotation3::from_euler_angles(0.02, -0.01, 0.03),
                twist: Vector6::new(r.velocity.x, r.velocity.y, 0.01, 0.01, -0.02, 0.0),
            };
            (state, r)
        })
        .collect();
    let initial = Estimates {
        a: ParamVector::repeat(0.1),
        d: Vector3::new(0.5, 0.5, 0.1),
    };
    let paper = Agent::new(
        Gains::default(),
        Gravity::EARTH,
        initial,
        AgentOptions::default(),
    )
    .expect("valid agent");
    let base = Gains::default();
    let (gamma_a, a) = Sharing::OwnPoint.agent_start(&base.gamma_a, &initial.a, &initial.d);
    let own_point = |options| {
        Agent::new(
            Gains {
                feedback: Feedback::OwnPoint,
                gamma_a,
                ..base
            },
            Gravity::EARTH,
            Estimates { a, ..initial },
            options,
        )
        .expect("valid agent")
    };
    let motion_capture = AgentOptions {
        noise: MeasurementNoise {
            attitude: 0.5f64.to_radians(),
            velocity: 5e-3,
            angular_velocity: 0.5f64.to_radians(),
        },
        ..AgentOptions::default()
    };
    for (name, mut agent) in [
        ("agent_step", paper),
        ("agent_step_own_point", own_point(AgentOptions::default())),
        (
            "agent_step_own_point_noise_compensated",
            own_point(motion_capture),
        ),
    ] {
        let mut at = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                at = (at + 1) % inputs.len();
                let (s, r) = &inputs[at];
                black_box(agent.step(black_box(s), black_box(r), 1e-3)).expect("finite inputs")
            })
        });
    }
}

fn estimator(c: &mut Criterion) {
    let path = Lissajous {
        amplitude: [1.0, 1.0],
        frequency: [0.5, 0.5],
        height: 0.0,
        rotation: Rotation3::identity(),
    };
    let noise = SensorNoise {
        position: 1e-3,
        attitude: 0.5f64.to_radians(),
        velocity: 5e-3,
        angular_velocity: 0.5f64.to_radians(),
    };
    let period = 0.01;
    let process = ProcessNoise::for_bandwidth(10.0, &noise, period);
    for (name, measures) in [
        ("estimator_update_pose_and_twist", Measures::PoseAndTwist),
        ("estimator_update_pose", Measures::Pose),
    ] {
        // 64 samples along the path, a little off it (as noise would put them).
        let samples: Vec<Measurement> = (0..64)
            .map(|i| {
                let r = path.reference(i as f64 * period);
                let wobble = 1e-3 * ((i % 7) as f64 - 3.0);
                Measurement::of(
                    &BodyState {
                        position: r.position + Vector3::repeat(wobble),
                        rotation: Rotation3::from_euler_angles(wobble, -wobble, 0.0),
                        twist: Vector6::new(r.velocity.x, r.velocity.y, wobble, 0.0, 0.0, wobble),
                    },
                    measures,
                )
            })
            .collect();
        let mut filter = Estimator::new(noise, process, &samples[0], 0.0).expect("valid estimator");
        let mut k = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * period;
                filter
                    .update(black_box(&samples[k % samples.len()]), t)
                    .expect("finite sample");
                black_box(filter.state_at(t))
            })
        });
    }
}

fn team(c: &mut Criterion) {
    let scenario = Scenario::builtin("paper-hexarotor").expect("default mission");
    let outcome = Mission::new(&scenario)
        .expect("mission")
        .run(&mut |_, _| {})
        .expect("run");
    // The first 64 ticks (all four robots alive).
    let states: Vec<(f64, BodyState)> = outcome
        .ticks
        .iter()
        .take(64)
        .map(|t| (t.t, t.state))
        .collect();
    // A fresh team for each pass over the 64 ticks (its setup untimed), so its estimates are the
    // mission's instead of drifting over millions of repeats of the same ticks.
    c.bench_function("team_step_default_64_ticks", |b| {
        b.iter_batched(
            || Team::from_scenario(&scenario).expect("team"),
            |mut team| {
                for (t, s) in &states {
                    let r = team.reference(*t);
                    black_box(team.step(black_box(s), &r).expect("finite inputs"));
                }
                team
            },
            BatchSize::PerIteration,
        )
    });
}

criterion_group!(benches, control, estimator, team);
criterion_main!(benches);
