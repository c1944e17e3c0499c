//! The joint allocator over a team's stacked actuators is exact, checked against references
//! independent of it:
//!
//! - the KKT conditions of its regularized problem, evaluated here from the matrix, bounds,
//!   weights and `ε` alone, each multiplier against its own round-off scale;
//! - for the least residual (the team oracle's figure), a dual certificate: for any unit `λ`,
//!   `λᵀ W_w w − Σ_j max(λᵀ W_w a_j u_min,j, λᵀ W_w a_j u_max,j)` is a lower bound on
//!   `min ‖W_w (A u − w)‖` over the box (weak duality). With `λ` along the solver's residual the
//!   bound must meet the residual to within what `ε` can explain: the regularized minimizer has
//!   `‖r‖² + ε‖t − t_pref‖² ≤ d² + ε‖t_d − t_pref‖²`, so `‖r‖ − d ≤ ε N / (‖r‖ + d)`.
//!
//! Inputs are drawn where active-set methods break: 7–30 columns of random geometry and
//! magnitude across decades, one- and two-way bounds (some far from zero, as rotors' squared
//! speeds are), wrenches on a facet of the attainable zonotope (five generators free, the others
//! on the bound the facet's normal picks), just inside and just outside it, inside and far out;
//! `ε` from 1e-12 to 1e-3. A solver that stops with wrong-signed multipliers must fail.

use cotransport_alloc::joint::JointAllocator;
use cotransport_model::strategies::cases;
use nalgebra::{DMatrix, DVector, Matrix5, Vector6};
use proptest::prelude::*;
use proptest::test_runner::{TestCaseError, TestRunner};

#[derive(Debug, Clone)]
struct Case {
    matrix: DMatrix<f64>,
    lower: DVector<f64>,
    upper: DVector<f64>,
    axis: [f64; 6],
    eps: f64,
    preferred: DVector<f64>,
    wrench: Vector6<f64>,
    /// The least weighted residual `min ‖W_w (A u − w)‖` where the construction knows it: 0
    /// inside, `δ s` on a facet moved outward (the facet's point is then the projection).
    distance: Option<f64>,
}

/// Where the wrench sits.
#[derive(Debug, Clone, Copy)]
enum Spot {
    /// On the facet spanned by five generators, moved by `δ` (relative) along its normal.
    Facet([usize; 5], f64),
    /// `A u` for commands `u` drawn inside the box (attainable).
    Inside,
    /// Far outside along a random direction.
    Far,
}

/// The normal of the hyperplane through the origin spanned by five columns: the six signed
/// 5×5 minors (a generalized cross product), or `None` if they are (nearly) dependent.
fn normal(a: &DMatrix<f64>, cols: &[usize; 5]) -> Option<Vector6<f64>> {
    let mut n = Vector6::zeros();
    for r in 0..6 {
        let minor = Matrix5::from_fn(|i, j| {
            let row = if i < r { i } else { i + 1 };
            a[(row, cols[j])]
        });
        n[r] = if r % 2 == 0 { 1.0 } else { -1.0 } * minor.determinant();
    }
    let scale: f64 = cols.iter().map(|&j| a.column(j).norm()).product();
    (n.norm() > 1e-6 * scale).then_some(n)
}

fn case() -> impl Strategy<Value = Case> {
    (7usize..=30)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec(
                    (
                        proptest::collection::vec(-1.0..1.0f64, 6),
                        -2.0..2.0f64, // log10 of the column's magnitude
                        prop_oneof![Just(0u8), Just(1), Just(2)], // one-way, two-way, offset
                        0.1..10.0f64,
                        0.0..=1.0f64,
                        0.0..=1.0f64,
                    ),
                    n,
                ),
                proptest::collection::vec(0.1..3.0f64, 6),
                -12.0..-3.0f64,
                proptest::sample::subsequence((0..n).collect::<Vec<_>>(), 5),
                prop_oneof![
                    Just(0.0),
                    Just(1e-9),
                    Just(-1e-9),
                    Just(1e-6),
                    Just(-1e-6),
                    Just(1e-3),
                    Just(-1e-3),
                    Just(0.2),
                    Just(-0.2),
                ],
                0u8..4,
                proptest::collection::vec(-1.0..1.0f64, 6),
            )
        })
        .prop_filter_map(
            "independent facet generators",
            |(columns, axis, log_eps, subset, delta, kind, direction)| {
                let n = columns.len();
                let matrix = DMatrix::from_fn(6, n, |i, j| {
                    let (v, mag, ..) = &columns[j];
                    v[i] * 10f64.powf(*mag)
                });
                let (mut lower, mut upper) = (DVector::zeros(n), DVector::zeros(n));
                let mut preferred = DVector::zeros(n);
                let mut inside = DVector::zeros(n);
                for (j, (_, _, kind, max, p, u)) in columns.iter().enumerate() {
                    let (lo, hi) = match kind {
                        0 => (0.0, *max),
                        1 => (-*max, *max),
                        _ => (*max * 100.0, *max * 900.0),
                    };
                    lower[j] = lo;
                    upper[j] = hi;
                    preferred[j] = *p;
                    inside[j] = lo + (hi - lo) * u;
                }
                let subset: [usize; 5] = subset.try_into().ok()?;
                let spot = match kind {
                    0 | 1 => Spot::Facet(subset, delta),
                    2 => Spot::Inside,
                    _ => Spot::Far,
                };
                let w_w = Vector6::from_column_slice(&axis);
                let weighted = DMatrix::from_fn(6, n, |i, j| w_w[i] * matrix[(i, j)]);
                let (wrench, distance) = match spot {
                    Spot::Facet(cols, delta) => {
                        // A facet of the weighted zonotope W_w A [u_min, u_max]: normal ⊥ five
                        // generators, the others on the bound the normal picks.
                        let nrm = normal(&weighted, &cols)?;
                        let nrm = nrm / nrm.norm();
                        let mut u = inside.clone();
                        for j in 0..n {
                            if !cols.contains(&j) {
                                let up = nrm.dot(&weighted.column(j).into_owned()) > 0.0;
                                u[j] = if up { upper[j] } else { lower[j] };
                            }
                        }
                        let scale = (0..n)
                            .map(|j| weighted.column(j).norm() * (upper[j] - lower[j]))
                            .sum::<f64>();
                        let w = Vector6::from_column_slice((&weighted * &u).as_slice())
                            + nrm * (delta * scale);
                        (
                            w.component_div(&w_w),
                            (delta >= 0.0).then_some(delta * scale),
                        )
                    }
                    Spot::Inside => (
                        Vector6::from_column_slice((&matrix * &inside).as_slice()),
                        Some(0.0),
                    ),
                    Spot::Far => {
                        let d = Vector6::from_column_slice(&direction);
                        let scale = (0..n)
                            .map(|j| matrix.column(j).norm() * upper[j].abs().max(lower[j].abs()))
                            .sum::<f64>();
                        (d * (10.0 * scale / d.norm().max(1e-3)), None)
                    }
                };
                Some(Case {
                    matrix,
                    lower,
                    upper,
                    axis: std::array::from_fn(|i| axis[i]),
                    eps: 10f64.powf(log_eps),
                    preferred,
                    wrench,
                    distance,
                })
            },
        )
}

/// `‖W_w (A u − w)‖² + ε ‖t − t_pref‖²` at commands `u`.
fn objective(c: &Case, u: &DVector<f64>, w: &Vector6<f64>) -> f64 {
    let w_w = Vector6::from_column_slice(&c.axis);
    let r = (Vector6::from_column_slice((&c.matrix * u).as_slice()) - w).component_mul(&w_w);
    let range = &c.upper - &c.lower;
    let t = (u - &c.lower).component_div(&range);
    r.norm_squared() + c.eps * (t - &c.preferred).norm_squared()
}

/// The largest multiplier round-off scale of the case at wrench `w` (the KKT check's tolerance
/// with ‖t‖ at its largest, √N).
fn kkt_scale(c: &Case, w: &Vector6<f64>) -> f64 {
    let w_w = Vector6::from_column_slice(&c.axis);
    let n = c.matrix.ncols();
    let range = &c.upper - &c.lower;
    let m = DMatrix::from_fn(6, n, |i, j| w_w[i] * c.matrix[(i, j)] * range[j]);
    let b = (w - Vector6::from_column_slice((&c.matrix * &c.lower).as_slice())).component_mul(&w_w);
    let stacked = (m.norm_squared() + n as f64 * c.eps).sqrt();
    let rhs = (b.norm_squared() + c.eps * c.preferred.norm_squared()).sqrt();
    let aj = (0..n)
        .map(|j| (m.column(j).norm_squared() + c.eps).sqrt())
        .fold(0.0, f64::max);
    f64::EPSILON * (6 + n) as f64 * 64.0 * aj * (stacked * (n as f64).sqrt() + rhs)
}

/// The KKT conditions and the least residual, from the case's data alone.
fn check(c: &Case, tolerance: f64) -> Result<(), TestCaseError> {
    let mut solver = JointAllocator::new(
        c.matrix.clone(),
        c.lower.clone(),
        c.upper.clone(),
        c.axis,
        c.eps,
        c.preferred.clone(),
    )
    .map_err(|e| TestCaseError::fail(e.to_string()))?;
    solver.optimality_tolerance = tolerance;
    let sol = solver.solve(&c.wrench);
    let n = c.matrix.ncols();
    let u = &sol.commands;
    for j in 0..n {
        prop_assert!(
            c.lower[j] <= u[j] && u[j] <= c.upper[j],
            "u[{j}] = {} outside [{}, {}]",
            u[j],
            c.lower[j],
            c.upper[j]
        );
    }
    let w_w = Vector6::from_column_slice(&c.axis);
    let range = &c.upper - &c.lower;
    let t = DVector::from_fn(n, |j, _| (u[j] - c.lower[j]) / range[j]);
    let m = DMatrix::from_fn(6, n, |i, j| w_w[i] * c.matrix[(i, j)] * range[j]);
    let au = Vector6::from_column_slice((&c.matrix * u).as_slice());
    let r = (au - c.wrench).component_mul(&w_w);
    let b = (c.wrench - Vector6::from_column_slice((&c.matrix * &c.lower).as_slice()))
        .component_mul(&w_w);
    let g = m.transpose() * r + (&t - &c.preferred) * c.eps;
    // Each multiplier's round-off scale, from the stacked least-squares form [M; √ε I] t ≈
    // [b; √ε t_pref] of the same objective.
    let unit = f64::EPSILON * (6 + n) as f64 * 64.0;
    let stacked = (m.norm_squared() + n as f64 * c.eps).sqrt();
    let rhs = (b.norm_squared() + c.eps * c.preferred.norm_squared()).sqrt();
    // Σ_j tol_j: how far from optimal the KKT tolerances allow the objective (× 2).
    let mut kkt_slack = 0.0;
    for j in 0..n {
        let aj = (m.column(j).norm_squared() + c.eps).sqrt();
        let tol = unit * aj * (stacked * t.norm() + rhs);
        kkt_slack += 2.0 * tol;
        let at_lower = u[j] == c.lower[j];
        let at_upper = u[j] == c.upper[j];
        if at_lower {
            prop_assert!(
                g[j] >= -tol,
                "lower bound {j}: multiplier {} < −{tol}",
                g[j]
            );
        } else if at_upper {
            prop_assert!(g[j] <= tol, "upper bound {j}: multiplier {} > {tol}", g[j]);
        } else {
            prop_assert!(
                g[j].abs() <= tol,
                "free {j}: gradient {} beyond {tol} ({:?}, {} iterations, n {}, eps {}, t {})",
                g[j],
                sol.status,
                sol.iterations,
                n,
                c.eps,
                t[j]
            );
        }
    }
    // The least residual d. The regularized minimizer has ‖r‖² + ε‖t − t_pref‖² ≤ d² + ε‖t_d −
    // t_pref‖² ≤ d² + ε N and ‖r‖ ≥ d. Where the construction knows d, check both. Elsewhere,
    // weak duality with λ = −r/‖r‖ gives d ≥ L(λ) = λᵀb − max_box λᵀM t; the KKT conditions
    // give min_box rᵀM t ≥ rᵀM t* − ε N, hence ‖r‖ (‖r‖ − L) ≤ ε N: the residual is the least
    // to within ε N / ‖r‖, certified without knowing d.
    let dist = r.norm();
    let scale = 1e-10 * ((0..n).map(|j| m.column(j).norm()).sum::<f64>() + b.norm());
    let slack = c.eps * n as f64 + kkt_slack + scale * scale + 2.0 * scale * dist;
    match c.distance {
        Some(d) => {
            prop_assert!(
                dist >= d - scale - 1e-9 * d,
                "residual {dist} below the least one {d}"
            );
            prop_assert!(
                dist * dist - d * d <= slack,
                "residual {dist} above the least {d}: ‖r‖² − d² = {} > {slack}",
                dist * dist - d * d
            );
        }
        None if dist > 0.0 => {
            let lambda = -r / dist;
            let support: f64 = (0..n)
                .map(|j| {
                    let s = lambda.dot(&m.column(j).into_owned());
                    s.max(0.0)
                })
                .sum();
            let bound = lambda.dot(&b) - support;
            prop_assert!(
                dist * (dist - bound) <= slack,
                "residual {dist} above the dual bound {bound}: ‖r‖ (‖r‖ − L) = {} > {slack}",
                dist * (dist - bound)
            );
        }
        None => {}
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(4000))]

    /// The joint allocator meets its KKT conditions, and its residual is the least over the box
    /// to within what `ε` explains.
    #[test]
    fn joint_allocation_is_exact(c in case()) {
        check(&c, cotransport_alloc::joint::OPTIMALITY_TOLERANCE)?;
    }

    /// Warm starts do not change the answer: solving a sequence of wrenches gives each one the
    /// answer a fresh solver gives it.
    #[test]
    fn warm_starts_give_the_fresh_answer(
        a in case(), d in proptest::collection::vec(-1.0..1.0f64, 6), k in 0.0..3.0f64,
    ) {
        let b = a.wrench * k + Vector6::from_column_slice(&d) * (0.5 * a.wrench.norm());
        let new = || JointAllocator::new(
            a.matrix.clone(), a.lower.clone(), a.upper.clone(), a.axis, a.eps, a.preferred.clone(),
        ).unwrap();
        let mut warm = new();
        for w in [a.wrench, b, a.wrench, b * 0.5] {
            let x = warm.solve(&w);
            let y = new().solve(&w);
            // Both meet the KKT conditions to their tolerance, so by convexity their objectives
            // differ by at most 2 Σ_j |multiplier error| (normalised commands lie in [0, 1]);
            // the commands themselves are not resolved in floating point where ε is below the
            // round-off of ‖M t − b‖² (a tiny ε leaves the null space's split undetermined).
            let (jx, jy) = (objective(&a, &x.commands, &w), objective(&a, &y.commands, &w));
            let bound = 4.0 * a.matrix.ncols() as f64 * kkt_scale(&a, &w);
            prop_assert!((jx - jy).abs() <= bound, "objectives {jx} and {jy} differ by more than {bound}");
        }
    }
}

/// The check can fail: a solver that stops as soon as its multipliers are within a huge
/// tolerance leaves wrong-signed multipliers that the KKT check catches.
#[test]
fn a_premature_stop_fails_the_check() {
    let mut runner = TestRunner::new(cases(400));
    let result = runner.run(&case(), |c| check(&c, 1e12));
    assert!(result.is_err(), "a loose multiplier test went unnoticed");
}
