//! Per-agent allocation cost on the allocation benchmark suite's rows (`cotransport-alloc-bench`,
//! docs/allocation.md): every preset (`hexarotor`, `hexarotor-wide`, `octorotor`, `space-tug`,
//! `space-tug-12`), each as it is and with actuator 0 lost and stuck, in every wrench class
//! (`interior`, `facet`, `outside`, `far`, `ticks`: a mission's consecutive control ticks), with
//! the suite's seed 1 and 256 wrenches per class (the first 256 of the 1000 `cotransport
//! alloc-bench` draws), for the active set and the two peers on the same QP: `wls-alloc` (f32,
//! normalised commands) and DAQP (C, normalised commands, after `scripts/setup-daqp.sh`), both as
//! `cotransport_alloc_bench::peers` runs them. Clarabel (updated and polished) and the clipped
//! pseudo-inverse run on each preset's `interior` and `far` rows.
//!
//! Each iteration solves the class's next wrench in order through `solve_into`, so a method
//! carries its warm start from one wrench to the next (tick to tick on `ticks`; from an
//! unrelated wrench on the others), as `cotransport alloc-bench` times it. Before timing, every
//! answer of the active set is checked against the suite's exact reference (closed form,
//! enumeration or KKT certificate) and the peers' exact shares are printed to stderr.
//! Group names are `{case}/{class}` (`space-tug-12/lost-0/ticks`); a filter picks rows:
//! `cargo bench --bench allocation -- 'hexarotor/(interior|ticks)'`.
//!
//! `hexarotor/allocate_many_10k` times `allocate_many` on the 10,000-wrench batch the Python
//! package's benchmark uses (`crates/cotransport-py/python/bench.py`).
//!
//! Run: `cargo bench --bench allocation -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use cotransport::alloc::{
    ActiveSet, AllocationProblem, Allocator, ClarabelQp, ClippedPseudoInverse, Weights, presets,
};
use cotransport::alloc_bench::peers::{DaqpAllocator, WlsAlloc};
use cotransport::alloc_bench::wrenches::{self, Class};
use cotransport::alloc_bench::{Case, LeastSquares, cases};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DVector, Vector6};

/// Wrenches per row: enough for a stable mean over the class's mix, few enough to set up fast.
const WRENCHES: usize = 256;

/// The suite's seed.
const SEED: u64 = 1;

/// The share of `inputs` that `allocator`, solving them in order, answers exactly (the suite's
/// tolerances).
fn exact_share(case: &Case, inputs: &[Vector6<f64>], allocator: &mut dyn Allocator) -> f64 {
    let ls = LeastSquares::new(&case.problem);
    let mut ours = ActiveSet::new(case.problem.clone()).expect("setup");
    let mut u = DVector::zeros(case.problem.len());
    let exact = inputs
        .iter()
        .filter(|w| {
            let (x, ..) = ours.solve(w);
            allocator.solve_into(w, &mut u);
            let r = ls.solve(w, &[&x]).expect("a reference");
            let j = ls.objective(&u, w);
            j - r.objective <= 1e-9 * r.objective + ls.objective_roundoff(&r.commands, w)
                && ls.violation(&u) <= 1e-9
        })
        .count();
    exact as f64 / inputs.len() as f64
}

/// Times `allocator` on `inputs` in order, cycling.
fn bench_method(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    inputs: &[Vector6<f64>],
    mut allocator: Box<dyn Allocator>,
) {
    let mut u = DVector::zeros(allocator.problem().len());
    let mut at = 0usize;
    group.bench_function(name, |b| {
        b.iter(|| {
            at = (at + 1) % inputs.len();
            black_box(allocator.solve_into(black_box(&inputs[at]), &mut u))
        })
    });
}

fn row(c: &mut Criterion, case: &Case, class: Class, inputs: &[Vector6<f64>]) {
    let p = || case.problem.clone();
    let mut ours = ActiveSet::new(p()).expect("setup");
    let share = exact_share(case, inputs, &mut ours);
    assert_eq!(
        share,
        1.0,
        "{}/{}: the active set inexact",
        case.name,
        class.name()
    );
    let mut group = c.benchmark_group(format!("{}/{}", case.name, class.name()));
    bench_method(
        &mut group,
        "active_set",
        inputs,
        Box::new(ActiveSet::new(p()).expect("setup")),
    );
    let wls = WlsAlloc::new(p()).expect("wls-alloc for this size");
    let mut check = WlsAlloc::new(p()).expect("wls-alloc for this size");
    eprintln!(
        "{}/{}: wls-alloc exact on {:.1} %",
        case.name,
        class.name(),
        100.0 * exact_share(case, inputs, &mut check)
    );
    bench_method(&mut group, "wls_alloc", inputs, Box::new(wls));
    match (DaqpAllocator::new(p()), DaqpAllocator::new(p())) {
        (Ok(daqp), Ok(mut check)) => {
            eprintln!(
                "{}/{}: daqp exact on {:.1} %",
                case.name,
                class.name(),
                100.0 * exact_share(case, inputs, &mut check)
            );
            bench_method(&mut group, "daqp", inputs, Box::new(daqp));
        }
        (Err(e), _) | (_, Err(e)) => eprintln!("daqp rows left out: {e}"),
    }
    if case.fault == cotransport::alloc_bench::Fault::None
        && matches!(class, Class::Interior | Class::Far)
    {
        bench_method(
            &mut group,
            "pseudo_inverse",
            inputs,
            Box::new(ClippedPseudoInverse::new(p()).expect("setup")),
        );
        bench_method(
            &mut group,
            "clarabel_update_solve",
            inputs,
            Box::new(ClarabelQp::new(p()).expect("setup")),
        );
    }
    group.finish();
}

fn allocation(c: &mut Criterion) {
    for vehicle in cotransport::alloc_bench::preset_vehicles() {
        let (_, ticks) = wrenches::record_ticks(&vehicle, WRENCHES).expect("the mission's ticks");
        for case in cases::cases_of(&vehicle).expect("the suite's cases") {
            for class in Class::ALL {
                let inputs: Vec<Vector6<f64>> = match class {
                    Class::Ticks => ticks.iter().map(|w| w - case.fixed_wrench).collect(),
                    _ => wrenches::draw(&case, class, WRENCHES, SEED),
                };
                row(c, &case, class, &inputs);
            }
        }
    }
}

/// The 10,000-wrench batch of `crates/cotransport-py/python/bench.py`, by the same formula
/// (row `i`, `t = i`): `[20 sin 0.37t, 20 sin(0.59t + 1), 120 + 80 sin 0.11t, 45 sin 0.23t,
/// 45 cos 0.31t, 25 sin 0.47t]` (N, N m); 8,191 of the rows are out of the hexarotor's
/// reach (its roll / pitch authority is 30–50 N m), so most solves run the active set.
fn batch_wrenches() -> Vec<Vector6<f64>> {
    (0..10_000)
        .map(|i| {
            let t = i as f64;
            Vector6::new(
                20.0 * (0.37 * t).sin(),
                20.0 * (0.59 * t + 1.0).sin(),
                120.0 + 80.0 * (0.11 * t).sin(),
                45.0 * (0.23 * t).sin(),
                45.0 * (0.31 * t).cos(),
                25.0 * (0.47 * t).sin(),
            )
        })
        .collect()
}

/// `allocate_many` on the 10,000-wrench batch (the Python benchmark's), hexarotor, active set,
/// warm-started row to row: the Rust side of the Python package's per-solve comparison.
fn batch(c: &mut Criterion) {
    let v = presets::hexarotor();
    let problem = AllocationProblem::new(
        v.effectiveness().expect("fully actuated"),
        &Weights::default(),
    )
    .expect("valid weights");
    let rows = batch_wrenches();
    let mut solver = ActiveSet::new(problem).expect("setup");
    let saturated = solver
        .allocate_many(&rows)
        .expect("finite")
        .iter()
        .filter(|a| a.residual.norm() > 1e-6)
        .count();
    eprintln!(
        "hexarotor/allocate_many_10k: {saturated} of {} rows out of reach",
        rows.len()
    );
    let mut group = c.benchmark_group("hexarotor/allocate_many_10k");
    group.sample_size(20);
    group.bench_function("active_set", |b| {
        b.iter(|| black_box(solver.allocate_many(black_box(&rows)).expect("finite")))
    });
    group.finish();
}

criterion_group!(benches, allocation, batch);
criterion_main!(benches);
