//! The benchmark suite checked from outside: its references are the optimum (they meet the KKT
//! conditions written here, no box point beats them, a certificate refuses a wrong bound
//! pattern, a reference that enumerates too few active sets is caught), its wrench classes lie
//! where they say relative to the attainable set's facets, its scores tell a wrong answer from a
//! right one, its performance profiles are what Dolan and Moré define, and two runs write the
//! same table apart from the timing columns.

use cotransport_alloc::{AllocationProblem, Allocator, ClippedPseudoInverse, Status, presets};
use cotransport_alloc_bench::output::TIMING_COLUMNS;
use cotransport_alloc_bench::wrenches::{self, Class};
use cotransport_alloc_bench::{
    Case, Contender, Fault, How, LeastSquares, Suite, builtin_contenders,
};
use nalgebra::{DMatrix, DVector, Vector6};
use proptest::prelude::*;

const VEHICLES: [&str; 5] = [
    "hexarotor",
    "hexarotor-wide",
    "octorotor",
    "space-tug",
    "space-tug-12",
];

fn case_strategy() -> impl Strategy<Value = Case> {
    (
        prop::sample::select(VEHICLES.to_vec()),
        prop::sample::select(vec![Fault::None, Fault::Lost(0), Fault::Stuck(0)]),
    )
        .prop_map(|(v, f)| Case::new(&presets::by_name(v).unwrap(), f).unwrap())
}

/// `A`, `b` of the case's QP, formed here from the effectiveness and the weights in use.
fn stacked(case: &Case, w: &Vector6<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let e = &case.problem.effectiveness;
    let wt = &case.problem.weights;
    let k = e.len();
    let se = wt.regularization.sqrt();
    let a = DMatrix::from_fn(6 + k, k, |i, j| {
        if i < 6 {
            wt.axis[i] * e.matrix[(i, j)]
        } else if i - 6 == j {
            se * wt.actuator[j]
        } else {
            0.0
        }
    });
    let b = DVector::from_fn(6 + k, |i, _| {
        if i < 6 {
            wt.axis[i] * w[i]
        } else {
            se * wt.actuator[i - 6] * wt.preferred[i - 6]
        }
    });
    (a, b)
}

/// The largest violation of the KKT conditions at `u`, relative to the gradient's scale
/// `‖a_j‖ (‖A‖‖u‖ + ‖b‖)`: a free command's gradient, a bound's wrong-signed one; infinite
/// outside the box.
fn kkt_violation(case: &Case, w: &Vector6<f64>, u: &DVector<f64>) -> f64 {
    let (a, b) = stacked(case, w);
    let e = &case.problem.effectiveness;
    let r = &a * u - &b;
    let scale = a.norm() * u.norm() + b.norm();
    (0..u.len())
        .map(|j| {
            if u[j] < e.lower[j] || u[j] > e.upper[j] {
                return f64::INFINITY;
            }
            let g = a.column(j).dot(&r) / (a.column(j).norm() * scale);
            let range = e.upper[j] - e.lower[j];
            if u[j] <= e.lower[j] + 1e-12 * range {
                (-g).max(0.0)
            } else if u[j] >= e.upper[j] - 1e-12 * range {
                g.max(0.0)
            } else {
                g.abs()
            }
        })
        .fold(0.0, f64::max)
}

/// Box points `u_min + t (u_max − u_min)` for a set of `t`.
fn box_point(case: &Case, t: &[f64]) -> DVector<f64> {
    let e = &case.problem.effectiveness;
    DVector::from_fn(e.len(), |j, _| {
        e.lower[j] + t[j % t.len()] * (e.upper[j] - e.lower[j])
    })
}

fn some_wrench(case: &Case, class: Class, seed: u64, pick: usize) -> Vector6<f64> {
    wrenches::draw(case, class, pick + 1, seed)[pick]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The reference meets the KKT conditions and no box point has a lower objective.
    #[test]
    fn the_reference_is_the_optimum(
        case in case_strategy(),
        class in prop::sample::select(vec![Class::Interior, Class::Facet, Class::Outside, Class::Far]),
        seed in 0u64..1000,
        pick in 0usize..8,
        probes in prop::collection::vec(prop::collection::vec(0.0f64..=1.0, 12), 16),
    ) {
        let w = some_wrench(&case, class, seed, pick);
        let ls = LeastSquares::new(&case.problem);
        let mut ours = cotransport_alloc::ActiveSet::new(case.problem.clone()).unwrap();
        let (u, ..) = ours.solve(&w);
        let Some(r) = ls.solve(&w, &[&u]) else {
            return Err(TestCaseError::fail(format!("no reference for {} {class:?}: ours {u:?} ({:?})", case.name, ours.allocate(&w).unwrap().bounds)));
        };
        prop_assert!(kkt_violation(&case, &w, &r.commands) < 1e-11,
            "KKT violated by {:e} ({:?})", kkt_violation(&case, &w, &r.commands), r.how);
        for t in &probes {
            let p = box_point(&case, t);
            prop_assert!(ls.objective(&p, &w) >= r.objective * (1.0 - 1e-12));
        }
    }

    /// Wrenches lie where their class says: interior strictly inside every facet, facet points
    /// on one and inside the others, outside points beyond one, far points well beyond.
    #[test]
    fn the_classes_lie_where_they_say(
        case in case_strategy(),
        seed in 0u64..1000,
        pick in 0usize..8,
    ) {
        let slack = |w: &Vector6<f64>| {
            case.faces.iter().map(|f| f.normal.dot(w) - f.offset).fold(f64::NEG_INFINITY, f64::max)
        };
        let size = case.faces.iter().map(|f| f.offset.abs()).fold(0.0, f64::max);
        let off_span = |w: &Vector6<f64>| {
            let d = w - &case.span * (case.span.transpose() * w);
            d.norm()
        };
        let w = some_wrench(&case, Class::Interior, seed, pick);
        prop_assert!(slack(&w) < -1e-6 * size && off_span(&w) < 1e-9 * size);
        let w = some_wrench(&case, Class::Facet, seed, pick);
        prop_assert!(slack(&w).abs() < 1e-9 * size, "facet slack {:e}", slack(&w));
        let w = some_wrench(&case, Class::Outside, seed, pick);
        prop_assert!(slack(&w) > 0.0 && slack(&w) < 2.1e-3 * size, "outside slack {:e}", slack(&w));
        let w = some_wrench(&case, Class::Far, seed, pick);
        prop_assert!(slack(&w) > 0.0 || off_span(&w) > 1e-6 * size);
    }

    /// A bound pattern other than the optimum's is not certified.
    #[test]
    fn a_wrong_pattern_is_not_certified(
        case in case_strategy().prop_filter("too many actuators to enumerate",
            |c| c.problem.len() > cotransport_alloc_bench::reference::ENUMERATE_MAX),
        seed in 0u64..1000,
        pick in 0usize..8,
        flip in 0usize..12,
    ) {
        let w = some_wrench(&case, Class::Far, seed, pick);
        let ls = LeastSquares::new(&case.problem);
        let mut ours = cotransport_alloc::ActiveSet::new(case.problem.clone()).unwrap();
        let (u, ..) = ours.solve(&w);
        let exact = ls.solve(&w, &[&u]).expect("certified");
        // Move one command to the other end of its range (a free one to its lower bound).
        let e = &case.problem.effectiveness;
        let j = flip % u.len();
        let mut wrong = u.clone();
        wrong[j] = if u[j] <= e.lower[j] { e.upper[j] } else { e.lower[j] };
        if let Some(r) = ls.solve(&w, &[&wrong]) {
            prop_assert!((&r.commands - &exact.commands).norm() <= 1e-9 * (1.0 + exact.commands.norm()),
                "certified another point: J {:e} against {:e}", r.objective, exact.objective);
        }
    }
}

/// A reference that enumerates only "free or at the lower bound" misses the optimum where an
/// upper bound is active: the KKT check above catches it.
#[test]
fn a_reference_enumerating_too_few_sets_fails_the_kkt_check() {
    let case = Case::new(&presets::hexarotor(), Fault::None).unwrap();
    let ls = LeastSquares::new(&case.problem);
    let e = &case.problem.effectiveness;
    let k = e.len();
    let mut caught = 0;
    for pick in 0..20 {
        let w = some_wrench(&case, Class::Far, 3, pick);
        // 2^k patterns, never an upper bound.
        let mut best: Option<(f64, DVector<f64>)> = None;
        for code in 0..(1usize << k) {
            let free: Vec<usize> = (0..k).filter(|j| code & (1 << j) == 0).collect();
            let mut u = e.lower.clone();
            if !free.is_empty() {
                let (a, b) = stacked(&case, &w);
                let d = &b - &a * &u;
                let qr = a.select_columns(&free).qr();
                let Some(z) = qr.r().solve_upper_triangular(&(qr.q().transpose() * d)) else {
                    continue;
                };
                if free
                    .iter()
                    .enumerate()
                    .any(|(i, &j)| z[i] < e.lower[j] || z[i] > e.upper[j])
                {
                    continue;
                }
                for (i, &j) in free.iter().enumerate() {
                    u[j] = z[i];
                }
            }
            let jv = ls.objective(&u, &w);
            if best.as_ref().is_none_or(|(b, _)| jv < *b) {
                best = Some((jv, u));
            }
        }
        let (_, u) = best.unwrap();
        if kkt_violation(&case, &w, &u) > 1e-11 {
            caught += 1;
        }
        // And the suite's own reference passes where the broken one fails.
        let r = ls.solve(&w, &[]).unwrap();
        assert!(kkt_violation(&case, &w, &r.commands) < 1e-11);
        assert_eq!(r.how, How::Enumerated);
    }
    assert!(caught > 0, "the broken enumeration was never caught");
}

/// A method that returns the clipped pseudo-inverse plus a fixed offset: wrong on every problem.
struct Shifted(ClippedPseudoInverse, f64);

impl Allocator for Shifted {
    fn name(&self) -> &'static str {
        "shifted"
    }
    fn problem(&self) -> &AllocationProblem {
        self.0.problem()
    }
    fn solve(&mut self, w: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let (u, s, i) = self.0.solve(w);
        let e = &self.0.problem().effectiveness;
        let shift = self.1;
        let u = u.zip_zip_map(&e.lower, &e.upper, |u, lo, hi| {
            (u + shift * (hi - lo)).clamp(lo, hi)
        });
        (u, s, i)
    }
}

/// A method whose commands leave their range by 1 % of it.
struct Outside(ClippedPseudoInverse);

impl Allocator for Outside {
    fn name(&self) -> &'static str {
        "outside"
    }
    fn problem(&self) -> &AllocationProblem {
        self.0.problem()
    }
    fn solve(&mut self, _: &Vector6<f64>) -> (DVector<f64>, Status, u32) {
        let e = &self.0.problem().effectiveness;
        let u = e.upper.zip_map(&e.lower, |hi, lo| hi + 0.01 * (hi - lo));
        (u, Status::Solved, 0)
    }
}

fn small_suite() -> Suite {
    Suite {
        wrenches: 24,
        vehicles: vec![presets::hexarotor(), presets::space_tug_12()],
        classes: vec![Class::Interior, Class::Outside, Class::Far, Class::Ticks],
        ..Suite::default()
    }
}

#[test]
fn scores_tell_wrong_answers_from_right_ones() {
    let mut contenders = builtin_contenders();
    contenders.push(Contender::new("shifted", |p| {
        Ok(Box::new(Shifted(
            ClippedPseudoInverse::new(p).map_err(|e| e.to_string())?,
            1e-3,
        )) as Box<dyn Allocator>)
    }));
    contenders.push(Contender::new("outside", |p| {
        Ok(Box::new(Outside(
            ClippedPseudoInverse::new(p).map_err(|e| e.to_string())?,
        )) as Box<dyn Allocator>)
    }));
    contenders.push(Contender::new("refuses", |_| {
        Err("not for this vehicle".to_owned())
    }));
    let report = small_suite().run(&contenders, &mut |_| {}).unwrap();
    for r in &report.rows {
        match r.method.as_str() {
            "active-set" | "clarabel" => {
                assert_eq!(r.exact(), r.referenced(), "{} {:?}", r.case, r.class)
            }
            "shifted" => assert!(
                r.exact() < r.referenced(),
                "{} {:?}: shifted answers counted exact",
                r.case,
                r.class
            ),
            "outside" => {
                assert_eq!(r.exact(), 0);
                assert!((r.max_of(|s| s.violation) - 0.01).abs() < 1e-9);
            }
            "refuses" => {
                assert_eq!(r.refused, "not for this vehicle");
                assert!(r.scores.is_empty());
            }
            _ => {}
        }
        assert_eq!(
            r.referenced(),
            r.references.len(),
            "{} {:?}: unreferenced problems",
            r.case,
            r.class
        );
    }
    // The ticks were recorded from the missions each vehicle flies.
    assert!(
        report
            .rows
            .iter()
            .any(|r| r.class == Class::Ticks && r.source == "paper-hexarotor")
    );
    assert!(
        report
            .rows
            .iter()
            .any(|r| r.class == Class::Ticks && r.source == "paper-tug")
    );
    assert!(report.notes.is_empty(), "{:?}", report.notes);

    // Performance profiles: non-decreasing, ρ(∞) the exact share, and every problem solved
    // exactly by some method has ρ(1) = 1 for at least one method.
    let taus: Vec<f64> = vec![1.0, 2.0, 4.0, 1e300];
    let profiles = report.profile(&report.suite.classes, &taus);
    let sum_at_one: f64 = profiles.iter().map(|(_, rho)| rho[0]).sum();
    assert!(
        sum_at_one >= 1.0 - 1e-12,
        "no method is fastest on some problems: {sum_at_one}"
    );
    for (m, rho) in &profiles {
        assert!(rho.windows(2).all(|w| w[0] <= w[1]), "{m}: {rho:?}");
        if m == "outside" || m == "refuses" {
            assert_eq!(rho[3], 0.0, "{m}");
        }
        if m == "active-set" {
            assert_eq!(rho[3], 1.0);
        }
    }
}

/// Two runs: the same table apart from the timing columns, as CSV and as Parquet.
#[test]
fn two_runs_write_the_same_table_but_for_timings() {
    let contenders = builtin_contenders();
    let suite = Suite {
        classes: vec![Class::Facet, Class::Ticks],
        ..small_suite()
    };
    let strip = |mut t: cotransport_sweep::Table| {
        t.columns
            .retain(|c| !TIMING_COLUMNS.contains(&c.name.as_str()));
        (t.to_csv().unwrap(), t.to_parquet().unwrap())
    };
    let a = suite.run(&contenders, &mut |_| {}).unwrap();
    let b = suite.run(&contenders, &mut |_| {}).unwrap();
    assert_eq!(strip(a.table()), strip(b.table()));
    assert_eq!(a.suite_json(), b.suite_json());
    // A different seed draws other wrenches (the facet class), so the check can fail.
    let c = Suite {
        seed: 2,
        ..suite.clone()
    }
    .run(&contenders, &mut |_| {})
    .unwrap();
    assert_ne!(strip(a.table()).0, strip(c.table()).0);
}

#[test]
fn bad_settings_are_refused_by_name() {
    let contenders = builtin_contenders();
    for (suite, field) in [
        (
            Suite {
                wrenches: 0,
                ..Suite::default()
            },
            "wrenches",
        ),
        (
            Suite {
                vehicles: vec![],
                ..Suite::default()
            },
            "vehicles",
        ),
        (
            Suite {
                classes: vec![],
                ..Suite::default()
            },
            "classes",
        ),
        (
            Suite {
                gap_rtol: f64::NAN,
                ..Suite::default()
            },
            "gap_rtol",
        ),
    ] {
        let e = suite.run(&contenders, &mut |_| {}).unwrap_err().to_string();
        assert!(e.starts_with(field), "{e}");
    }
    let twice = vec![
        Contender::new("x", |p| {
            Ok(Box::new(ClippedPseudoInverse::new(p).unwrap()) as Box<dyn Allocator>)
        }),
        Contender::new("x", |p| {
            Ok(Box::new(ClippedPseudoInverse::new(p).unwrap()) as Box<dyn Allocator>)
        }),
    ];
    let e = small_suite()
        .run(&twice, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("twice"), "{e}");
    let e = Case::new(&presets::hexarotor(), Fault::Lost(9))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("cases[hexarotor/lost-9]") && e.contains("does not exist"),
        "{e}"
    );
}
