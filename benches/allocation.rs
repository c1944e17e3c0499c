//! Per-agent allocation cost: the hexarotor and the two tug presets, unsaturated and saturated,
//! for Clarabel fresh setup plus solve, Clarabel update plus solve, the active-set solver and
//! the clipped pseudo-inverse.
//!
//! Inputs: 64 wrenches per case, `B u` with `u` drawn (seeded, proptest's deterministic runner)
//! inside the middle of each range and kept if the wrench is realised exactly ("unsaturated";
//! for the hexarotor no bound is active, so the closed form applies; the tugs' redundant
//! one-way thrusters often idle at zero), or drawn from one range below to one above each range
//! and kept if the wrench is out of reach ("saturated": a non-zero residual). Each iteration takes
//! the next wrench, so the active set is warm-started from an unrelated wrench every time (harder
//! than a control loop); `saturated_ticks` times the active set on a smooth sequence between two
//! out-of-reach wrenches (one jump back per 64 ticks), warm-started tick to tick. Setup stays out
//! of the timed loop. Run: `cargo bench --bench allocation`.

use std::hint::black_box;

use cotransport::alloc::{
    ActiveSet, AllocationProblem, Allocator, ClarabelQp, ClippedPseudoInverse, Weights, presets,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Vector6};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;

/// 64 wrenches `B u`, `u` from `[lo, hi]` of each range, kept when `keep(residual / |w|)`.
fn wrenches(
    problem: &AllocationProblem,
    lo: f64,
    hi: f64,
    keep: fn(f64) -> bool,
) -> Vec<Vector6<f64>> {
    let e = &problem.effectiveness;
    let k = e.len();
    let mut runner = TestRunner::deterministic();
    let strategy = proptest::collection::vec(lo..hi, k);
    let mut exact = ActiveSet::new(problem.clone()).expect("setup");
    let mut out = Vec::with_capacity(64);
    while out.len() < 64 {
        let t = strategy.new_tree(&mut runner).expect("draw").current();
        let u = DVector::from_fn(k, |i, _| e.lower[i] + t[i] * (e.upper[i] - e.lower[i]));
        let w = &e.matrix * u;
        let a = exact.allocate(&w).expect("finite");
        if keep(a.residual.norm() / w.norm()) {
            out.push(w);
        }
    }
    out
}

fn bench_case(c: &mut Criterion, name: &str, problem: &AllocationProblem, inputs: &[Vector6<f64>]) {
    let mut group = c.benchmark_group(name);
    let mut at = 0usize;
    let mut next = move || {
        at = (at + 1) % inputs.len();
        &inputs[at]
    };
    let mut fast = ActiveSet::new(problem.clone()).expect("setup");
    group.bench_function("active_set", |b| {
        b.iter(|| black_box(fast.solve(black_box(next()))))
    });
    let mut pinv = ClippedPseudoInverse::new(problem.clone()).expect("setup");
    group.bench_function("pseudo_inverse", |b| {
        b.iter(|| black_box(pinv.solve(black_box(next()))))
    });
    let mut qp = ClarabelQp::new(problem.clone()).expect("setup");
    group.bench_function("clarabel_update_solve", |b| {
        b.iter(|| black_box(qp.solve(black_box(next()))))
    });
    group.bench_function("clarabel_fresh_setup_solve", |b| {
        b.iter(|| {
            let mut fresh = ClarabelQp::new(problem.clone()).expect("setup");
            black_box(fresh.solve(black_box(next())))
        })
    });
    group.finish();
}

fn allocation(c: &mut Criterion) {
    for vehicle in ["hexarotor", "space-tug", "space-tug-12"] {
        let v = presets::by_name(vehicle).expect("preset");
        let problem = AllocationProblem::new(
            v.effectiveness().expect("fully actuated"),
            &Weights::default(),
        )
        .expect("valid weights");
        let unsaturated = wrenches(&problem, 0.3, 0.7, |r| r < 1e-6);
        let saturated = wrenches(&problem, -1.0, 2.0, |r| r > 1e-2);
        bench_case(c, &format!("{vehicle}/unsaturated"), &problem, &unsaturated);
        bench_case(c, &format!("{vehicle}/saturated"), &problem, &saturated);
        // A tick sequence: 64 small steps from one out-of-reach wrench to another, so each warm
        // start comes from the previous tick, as in a control loop.
        let ticks: Vec<Vector6<f64>> = (0..64)
            .map(|k| saturated[0].lerp(&saturated[1], k as f64 / 63.0))
            .collect();
        let mut fast = ActiveSet::new(problem.clone()).expect("setup");
        let mut at = 0usize;
        c.bench_function(&format!("{vehicle}/saturated_ticks/active_set"), |b| {
            b.iter(|| {
                at = (at + 1) % ticks.len();
                black_box(fast.solve(black_box(&ticks[at])))
            })
        });
    }
}

criterion_group!(benches, allocation);
criterion_main!(benches);
