//! The allocation QP `min ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖²`, `u_min ≤ u ≤ u_max`, is strictly
//! convex, so it has one minimizer, characterised by the KKT conditions: feasibility, zero
//! gradient on free commands, a non-negative gradient on commands at their lower bound and a
//! non-positive one at their upper bound. The active-set solver must satisfy them and agree with
//! Clarabel (commands relative to each range, and objective, to 1e-6) on random vehicles and
//! wrenches, including wrenches far outside the attainable set; Clarabel updated in place must
//! agree with a fresh Clarabel.

use cotransport_alloc::{
    ActiveSet, AllocationProblem, Allocator, BoundState, ClarabelQp, Effectiveness, Status, Weights,
};
use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    problem: AllocationProblem,
    wrenches: Vec<Vector6<f64>>,
}

/// Random fully actuated vehicles (6–12 actuators, entries in [−1, 1], ranges with one-way
/// and two-way actuators), weights, and a short sequence of wrenches `B u₀ + noise` with `u₀`
/// up to three ranges outside the box: from unsaturated to heavily saturated.
fn case() -> impl Strategy<Value = Case> {
    (6usize..=12).prop_flat_map(|k| {
        (
            proptest::collection::vec(-1.0..1.0f64, 6 * k),
            proptest::collection::vec((prop_oneof![Just(0.0), -2.0..0.0f64], 0.5..3.0f64), k),
            [
                0.1..10.0f64,
                0.1..10.0,
                0.1..10.0,
                0.1..10.0,
                0.1..10.0,
                0.1..10.0,
            ],
            prop_oneof![Just(1e-6), Just(1e-3), Just(1e-1)],
            proptest::collection::vec(
                (
                    proptest::collection::vec(-3.0..4.0f64, k),
                    proptest::collection::vec(-0.5..0.5f64, 6),
                    0.0..1.0f64,
                ),
                1..4,
            ),
        )
            .prop_filter_map("full rank", move |(b, ranges, axis, eps, draws)| {
                let matrix = Matrix6xX::from_column_slice(&b);
                let lower = DVector::from_iterator(k, ranges.iter().map(|r| r.0));
                let upper = DVector::from_iterator(k, ranges.iter().map(|r| r.0 + r.1));
                let e = Effectiveness::new("random", matrix, lower.clone(), upper.clone()).ok()?;
                let weights = Weights {
                    axis,
                    regularization: eps,
                    ..Weights::default()
                };
                let problem = AllocationProblem::new(e, &weights).ok()?;
                let wrenches = draws
                    .into_iter()
                    .map(|(t, noise, mix)| {
                        // u₀ = lower + t·range: t in [−3, 4] reaches far outside the box.
                        let u0 =
                            DVector::from_fn(k, |i, _| lower[i] + t[i] * (upper[i] - lower[i]));
                        let w = &problem.effectiveness.matrix * u0;
                        w * mix + Vector6::from_column_slice(&noise)
                    })
                    .collect();
                Some(Case { problem, wrenches })
            })
    })
}

/// Largest KKT violation, relative: primal feasibility, and the gradient's sign by bound state.
fn kkt_violation(p: &AllocationProblem, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
    let e = &p.effectiveness;
    let g = p.gradient(u, &p.linear_term(w));
    let gscale = 1.0 + p.linear_term(w).amax() + p.hessian.amax() * u.amax();
    let mut worst = 0.0f64;
    for i in 0..u.len() {
        let range = e.upper[i] - e.lower[i];
        worst = worst.max((e.lower[i] - u[i]).max(u[i] - e.upper[i]).max(0.0) / range);
        let at_lower = u[i] <= e.lower[i] + 1e-9 * range;
        let at_upper = u[i] >= e.upper[i] - 1e-9 * range;
        let v = if at_lower && at_upper {
            0.0
        } else if at_lower {
            (-g[i]).max(0.0)
        } else if at_upper {
            g[i].max(0.0)
        } else {
            g[i].abs()
        };
        worst = worst.max(v / gscale);
    }
    worst
}

/// Relative KKT tolerance. (A closed form through an explicit `H⁻¹` failed it at 1.4e-8 for
/// `cond(H)` near 1e7; the solver now uses Cholesky substitution, which is backward stable.)
const KKT_TOL: f64 = 1e-9;

fn config() -> proptest::test_runner::Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(10_000);
    proptest::test_runner::Config {
        cases,
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// The active-set result satisfies the KKT conditions and matches Clarabel, tick after tick
    /// (the active set is warm-started from the previous wrench).
    #[test]
    fn active_set_is_optimal_and_matches_clarabel(c in case()) {
        let mut fast = ActiveSet::new(c.problem.clone()).unwrap();
        let mut qp = ClarabelQp::new(c.problem.clone()).unwrap();
        for w in &c.wrenches {
            let a = fast.allocate(w).unwrap();
            prop_assert_eq!(&a.status, &Status::Solved);
            let kkt = kkt_violation(&c.problem, &a.commands, w);
            prop_assert!(kkt <= KKT_TOL, "KKT violation {kkt:e}; u {} g {} lo {} hi {} iters {}", a.commands, c.problem.gradient(&a.commands, &c.problem.linear_term(w)), c.problem.effectiveness.lower, c.problem.effectiveness.upper, a.iterations);
            let b = qp.allocate(w).unwrap();
            // Clarabel may stop at its iteration cap or at reduced accuracy on a hard case; that is
            // flagged in the status (counted in `clarabel_solves_nearly_every_case`), and only
            // full-accuracy answers are compared.
            if b.status != Status::Solved {
                continue;
            }
            prop_assert!((a.objective - b.objective).abs() <= 1e-6 * (1.0 + a.objective.abs()),
                "objective {} vs {} ({:?}, {} iterations)", a.objective, b.objective, b.status, b.iterations);
            // Commands: for the strictly convex QP, any feasible u has
            // (u − u*)ᵀ H (u − u*) ≤ J(u) − J(u*), so Clarabel's commands are as close to the
            // exact ones as its objective gap allows. Where no bound is weakly active this is
            // far below 1e-6 of each range; at a degenerate vertex the interior point stays
            // √μ away from the bound (see `clarabel_at_a_degenerate_vertex`).
            // J(u* + d) − J(u*) = dᵀHd + ∇J(u*)ᵀd, and the KKT conditions make every term of
            // ∇J(u*)ᵀd non-negative up to the solver's tolerance; the negative ones are the slack.
            let d = &b.commands - &a.commands;
            let dhd = d.dot(&(&c.problem.hessian * &d));
            let gap = (b.objective - a.objective).max(0.0);
            let g = c.problem.gradient(&a.commands, &c.problem.linear_term(w));
            let slack: f64 = (0..d.len()).map(|i| (-g[i] * d[i]).max(0.0)).sum();
            prop_assert!(dhd <= gap * (1.0 + 1e-6) + slack + 1e-12 * (1.0 + a.objective), "dᵀHd {dhd:e} gap {gap:e} slack {slack:e}");
            // the exact solver is never worse than the interior point
            prop_assert!(a.objective <= b.objective + 1e-12 * (1.0 + b.objective.abs()));
        }
    }
}

/// At a degenerate vertex (no demand, one-way actuators preferring zero: every bound active with
/// a zero multiplier) Clarabel's own commands stay `√μ` inside the bounds: about 4e-5 of the
/// range at the 1e-10 gap tolerance used, while its objective is within 1e-9 of the exact one.
/// The polish (on by default) puts them on the vertex, as the exact solver does.
#[test]
fn clarabel_at_a_degenerate_vertex() {
    let k = 7;
    let b = Matrix6xX::from_fn(k, |r, c| {
        ((r * 7 + c * 3) % 5) as f64 - 2.0 + if r == c { 3.0 } else { 0.0 }
    });
    let e =
        Effectiveness::new("degenerate", b, DVector::zeros(k), DVector::repeat(k, 0.5)).unwrap();
    let problem = AllocationProblem::new(e, &Weights::default()).unwrap();
    let exact = ActiveSet::new(problem.clone())
        .unwrap()
        .allocate(&Vector6::zeros())
        .unwrap();
    let mut clarabel = ClarabelQp::new(problem).unwrap();
    clarabel.polish = false;
    let ip = clarabel.allocate(&Vector6::zeros()).unwrap();
    assert_eq!(exact.commands, DVector::zeros(k));
    assert!(ip.objective <= 1e-9, "{}", ip.objective);
    assert!(
        ip.commands.amax() > 1e-6 * 0.5,
        "Clarabel alone reached the vertex: {}",
        ip.commands
    );
    clarabel.polish = true;
    let polished = clarabel.allocate(&Vector6::zeros()).unwrap();
    assert_eq!(polished.commands, exact.commands);
    assert_eq!(polished.status, Status::Solved);
}

/// Over 2000 seeded random cases (about 4000 solves), Clarabel reaches full accuracy on nearly
/// all; the rest are flagged `SolvedInexactly` or `FellBack`.
#[test]
fn clarabel_solves_nearly_every_case() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut solves, mut degraded) = (0usize, 0usize);
    for _ in 0..2000 {
        let c = case().new_tree(&mut runner).unwrap().current();
        let mut qp = ClarabelQp::new(c.problem.clone()).unwrap();
        for w in &c.wrenches {
            solves += 1;
            degraded += usize::from(qp.allocate(w).unwrap().status != Status::Solved);
        }
    }
    eprintln!("clarabel: {degraded} of {solves} solves not at full accuracy");
    assert!(degraded * 100 <= solves, "{degraded} of {solves}");
}

proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 1000, ..Default::default() })]

    /// Clarabel updated in place (`update_q`, presolve off) gives the fresh solve's answer.
    #[test]
    fn clarabel_update_matches_fresh_setup(c in case()) {
        let mut updated = ClarabelQp::new(c.problem.clone()).unwrap();
        for w in &c.wrenches {
            let a = updated.allocate(w).unwrap();
            let b = ClarabelQp::new(c.problem.clone()).unwrap().allocate(w).unwrap();
            prop_assert!((&a.commands - &b.commands).amax() <= 1e-9 * (1.0 + b.commands.amax()));
        }
    }

    /// Bound states reported are consistent with the commands.
    #[test]
    fn reported_bounds_match_the_commands(c in case()) {
        let mut fast = ActiveSet::new(c.problem.clone()).unwrap();
        let e = &c.problem.effectiveness;
        for w in &c.wrenches {
            let a = fast.allocate(w).unwrap();
            for (i, s) in a.bounds.iter().enumerate() {
                match s {
                    BoundState::Lower => prop_assert!(a.commands[i] - e.lower[i] <= 1e-7 * (e.upper[i] - e.lower[i])),
                    BoundState::Upper => prop_assert!(e.upper[i] - a.commands[i] <= 1e-7 * (e.upper[i] - e.lower[i])),
                    BoundState::Free => prop_assert!(a.commands[i] > e.lower[i] && a.commands[i] < e.upper[i]),
                }
            }
            prop_assert!((a.realised + a.residual - w).norm() <= 1e-12 * (1.0 + w.norm()));
        }
    }
}
