//! Per-tick cost of the payload model: the pieces one agent's control step evaluates
//! (composite error, regressor) and the dynamics terms a simulator evaluates.
//!
//! Inputs are drawn once, before timing, from the verification crate's seeded sampler; each
//! iteration cycles through 64 of them so the branch predictor cannot learn one input.
//! Run: `cargo bench --bench model`.

use std::hint::black_box;

use cotransport::model::{
    BodyState, Gravity, Reference, RigidBody, TrackingError, paper, regressor,
};
use cotransport::verify::sample_motions;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;

/// Cycles through a fixed set of inputs.
struct Cycle<'a, T> {
    items: &'a [T],
    at: usize,
}

impl<'a, T> Cycle<'a, T> {
    fn new(items: &'a [T]) -> Self {
        Self { items, at: 0 }
    }
    fn next(&mut self) -> &'a T {
        self.at = (self.at + 1) % self.items.len();
        &self.items[self.at]
    }
}

fn model(c: &mut Criterion) {
    let motions = sample_motions(64, 2024).expect("seeded draw");
    let body = RigidBody::new(&paper::payload().expect("physical"), Gravity::EARTH);
    let reference = Reference {
        position: Vector3::new(0.3, 0.9, 0.0),
        rotation: nalgebra::Rotation3::identity(),
        velocity: Vector3::new(0.8, -0.2, 0.0),
        angular_velocity: Vector3::zeros(),
        acceleration: Vector3::new(-0.3, -0.9, 0.0),
        angular_acceleration: Vector3::zeros(),
    };
    let mut cycle = Cycle::new(&motions);

    c.bench_function("tracking_error", |b| {
        b.iter(|| {
            let m = cycle.next();
            let state = BodyState {
                position: Vector3::new(0.1, 0.2, 0.3),
                rotation: m.rotation,
                twist: m.twist,
            };
            black_box(TrackingError::new(black_box(&state), &reference, 1.0))
        })
    });
    let mut cycle = Cycle::new(&motions);
    c.bench_function("regressor", |b| {
        b.iter(|| {
            let m = cycle.next();
            black_box(regressor(
                black_box(&m.rotation),
                &m.twist,
                &m.reference_twist,
                &m.reference_twist_rate,
                Gravity::EARTH,
            ))
        })
    });
    let mut cycle = Cycle::new(&motions);
    c.bench_function("inverse_dynamics_via_m_c_g", |b| {
        b.iter(|| {
            let m = cycle.next();
            black_box(body.inverse_dynamics(black_box(&m.rotation), &m.twist, &m.twist_rate))
        })
    });
    let mut cycle = Cycle::new(&motions);
    c.bench_function("forward_dynamics", |b| {
        b.iter(|| {
            let m = cycle.next();
            black_box(body.forward_dynamics(
                black_box(&m.rotation),
                &m.twist,
                &m.reference_twist_rate,
            ))
        })
    });
}

criterion_group!(benches, model);
criterion_main!(benches);
