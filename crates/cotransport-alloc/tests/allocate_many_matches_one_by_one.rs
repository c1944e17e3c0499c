//! `Allocator::allocate_many` is the batch form of `allocate`: on a fresh allocator it returns
//! exactly what calling `allocate` row after row on another fresh allocator returns (warm starts
//! included, as tick after tick), for every method and preset, and it stops at the first row it
//! refuses with an error naming that row.

use cotransport_alloc::{AllocError, AllocationProblem, Method, Weights, presets};
use nalgebra::{DVector, Vector6};
use proptest::prelude::*;

const VEHICLES: [&str; 4] = ["hexarotor", "hexarotor-wide", "space-tug", "space-tug-12"];

/// A preset and wrenches `B u₀` with `u₀` from half a range below to half a range above the
/// box: attainable and saturated rows mixed.
fn case() -> impl Strategy<Value = (&'static str, Vec<Vector6<f64>>)> {
    (
        proptest::sample::select(VEHICLES.as_slice()),
        proptest::collection::vec(proptest::collection::vec(-0.5..1.5f64, 12), 1..12),
    )
        .prop_map(|(name, draws)| {
            let e = presets::by_name(name).unwrap().effectiveness().unwrap();
            let rows = draws
                .iter()
                .map(|t| {
                    let u = DVector::from_fn(e.len(), |j, _| {
                        e.lower[j] + t[j] * (e.upper[j] - e.lower[j])
                    });
                    e.wrench(&u)
                })
                .collect();
            (name, rows)
        })
}

fn problem(name: &str) -> AllocationProblem {
    let e = presets::by_name(name).unwrap().effectiveness().unwrap();
    AllocationProblem::new(e, &Weights::default()).unwrap()
}

proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 128, ..Default::default() })]

    #[test]
    fn batch_equals_one_by_one((name, rows) in case()) {
        for method in Method::ALL {
            let mut batch = method.build(problem(name)).unwrap();
            let mut single = method.build(problem(name)).unwrap();
            let many = batch.allocate_many(&rows).unwrap();
            prop_assert_eq!(many.len(), rows.len());
            for (i, w) in rows.iter().enumerate() {
                let one = single.allocate(w).unwrap();
                prop_assert_eq!(&many[i], &one, "{} {} row {}", name, method, i);
            }
        }
    }

    #[test]
    fn first_refused_row_is_named((name, mut rows) in case(), bad in 0usize..12, axis in 0usize..6) {
        let bad = bad % rows.len();
        rows[bad][axis] = f64::NAN;
        if bad + 1 < rows.len() {
            rows[bad + 1][axis] = f64::INFINITY;
        }
        for method in Method::ALL {
            let mut a = method.build(problem(name)).unwrap();
            match a.allocate_many(&rows) {
                Err(AllocError::Invalid { field, reason }) => {
                    prop_assert_eq!(field, format!("rows[{bad}]: desired wrench[{axis}]"));
                    prop_assert!(reason.contains("NaN"), "{}", reason);
                }
                other => prop_assert!(false, "{method}: {other:?}"),
            }
        }
    }
}

#[test]
fn empty_batch_gives_no_allocations() {
    let mut a = Method::ActiveSet.build(problem("hexarotor")).unwrap();
    assert!(a.allocate_many(&[]).unwrap().is_empty());
}
