//! One agent's control step: the composite error, the regressor, the law and the adaptation
//! update (`Agent::step`), under the paper's law (`agent_step`) and under agent-frame sharing
//! with own-point feedback (`agent_step_own_point`, MODEL.md §7: its `Γ_a` is a full 10×10
//! `T Γ_θ Tᵀ` formed once, and the damping acts at the agent's point). Target: median ≤ 1 µs
//! on the project machine.
//!
//! Inputs (64 states along the paper's hexarotor reference) are built before timing.
//! Run: `cargo bench --bench control`.

use std::hint::black_box;

use cotransport::control::{
    Agent, AgentOptions, Estimates, Feedback, Gains, Lissajous, Sharing, Trajectory,
};
use cotransport::model::{BodyState, Gravity, ParamVector, Reference};
use criterion::{Criterion, criterion_group, criterion_main};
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
    let own_point = Agent::new(
        Gains {
            feedback: Feedback::OwnPoint,
            gamma_a,
            ..base
        },
        Gravity::EARTH,
        Estimates { a, ..initial },
        AgentOptions::default(),
    )
    .expect("valid agent");
    for (name, mut agent) in [("agent_step", paper), ("agent_step_own_point", own_point)] {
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

criterion_group!(benches, control);
criterion_main!(benches);
