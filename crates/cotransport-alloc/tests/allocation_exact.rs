//! The active-set allocator is exact on every input, checked against references independent of
//! it: the KKT conditions of the QP evaluated here from `A = [W_w B; √ε W_u]` and `b`, with each
//! multiplier against its own round-off scale, and, for up to eight actuators, the optimum found
//! by enumerating every active set (each a least-squares solve by nalgebra's QR; the optimum is
//! the feasible subspace minimizer of least objective).
//!
//! Inputs are drawn where active-set methods break: redundant vehicles (7–12 actuators, one- and
//! two-way, random geometry), wrenches on, just inside and just outside vertices and edges of the
//! attainable set as well as inside and far out, regularization `ε` from 1e-14 to 1e-2 and axis
//! weights from 1e-2 to 1e3. A solver that accepts wrong-signed multipliers (a loose optimality
//! tolerance, as the old multiplier test was) must fail.

use cotransport_alloc::{
    ActiveSet, AllocationProblem, Allocator, ClarabelQp, Effectiveness, Status, Weights,
};
use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use cotransport_model::strategies::cases;

use super::qp_case::{Case, column, least_squares, objective, unit6};

/// Where on the attainable set the wrench sits.
#[derive(Debug, Clone, Copy)]
enum Spot {
    /// `c + (1 + δ)(v − c)` with `v` the vertex maximizing `n · B u`, `c` the centre.
    Vertex(f64),
    /// The same on the edge from that vertex to a neighbour (one actuator's bound flipped).
    Edge(f64, f64),
    /// A random point inside (`δ < 0`) or far outside.
    Anywhere(f64),
}

fn spot() -> impl Strategy<Value = Spot> {
    let delta = prop_oneof![
        Just(0.0),
        Just(1e-9),
        Just(-1e-9),
        Just(1e-6),
        Just(-1e-6),
        Just(1e-3),
        Just(-1e-3),
        Just(0.1),
        Just(-0.3),
    ];
    prop_oneof![
        delta.clone().prop_map(Spot::Vertex),
        (delta, 0.0..1.0f64).prop_map(|(d, t)| Spot::Edge(d, t)),
        prop_oneof![Just(-0.9), Just(-0.5), Just(0.5), Just(3.0)].prop_map(Spot::Anywhere),
    ]
}

fn case(actuators: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Case> {
    (
        proptest::collection::vec(column(), actuators),
        -14.0..-2.0f64,
        proptest::collection::vec(-2.0..3.0f64, 6),
        unit6(),
        spot(),
    )
        .prop_filter_map(
            "fully actuated, well posed",
            |(cols, log_eps, log_w, n, spot)| {
                let k = cols.len();
                let b = Matrix6xX::from_fn(k, |i, j| cols[j].0[i]);
                let lower = DVector::from_fn(k, |j, _| if cols[j].2 { -cols[j].1 } else { 0.0 });
                let upper = DVector::from_fn(k, |j, _| cols[j].1);
                let effectiveness =
                    Effectiveness::new("random", b.clone(), lower.clone(), upper.clone()).ok()?;
                let weights = Weights {
                    axis: std::array::from_fn(|i| 10f64.powf(log_w[i])),
                    regularization: 10f64.powf(log_eps),
                    ..Weights::default()
                };
                let mid = (&lower + &upper) * 0.5;
                let centre = &b * &mid;
                let vertex_u = DVector::from_fn(k, |j, _| {
                    if n.dot(&b.column(j)) > 0.0 {
                        upper[j]
                    } else {
                        lower[j]
                    }
                });
                let vertex = &b * &vertex_u;
                let wrench = match spot {
                    Spot::Vertex(d) => centre + (vertex - centre) * (1.0 + d),
                    Spot::Edge(d, t) => {
                        let j = (0..k)
                            .min_by(|&x, &y| {
                                n.dot(&b.column(x))
                                    .abs()
                                    .total_cmp(&n.dot(&b.column(y)).abs())
                            })
                            .unwrap_or(0);
                        let mut other = vertex_u.clone();
                        other[j] = lower[j] + upper[j] - other[j];
                        let p = vertex * (1.0 - t) + (&b * &other) * t;
                        centre + (p - centre) * (1.0 + d)
                    }
                    Spot::Anywhere(s) => centre + n * (s + 1.0) * (vertex - centre).norm(),
                };
                AllocationProblem::new(effectiveness.clone(), &weights).ok()?;
                Some(Case {
                    effectiveness,
                    weights,
                    wrench,
                })
            },
        )
}

/// The flat class: redundant vehicles (`actuators` columns) whose effective regularization
/// `ε w_u²` is tiny — `ε` 1e-9 … 1e-7 with actuator weights 1e-3 … 1e-1 — under axis weights
/// spread 0.1 … 3, wrenches inside, on and near vertices and edges. The objective is nearly
/// flat along some directions there, so a multiplier whose sign round-off hides can still be
/// worth a visible part of `J`.
fn flat_case(actuators: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Case> {
    (
        case(actuators),
        -9.0..-7.0f64,
        proptest::collection::vec(-3.0..-1.0f64, 12),
        proptest::collection::vec(-1.0..0.5f64, 6),
    )
        .prop_filter_map("well posed", |(mut c, log_eps, log_wu, log_w)| {
            c.weights.regularization = 10f64.powf(log_eps);
            c.weights.actuator = (0..c.effectiveness.len())
                .map(|j| 10f64.powf(log_wu[j]))
                .collect();
            c.weights.axis = std::array::from_fn(|i| 10f64.powf(log_w[i]));
            AllocationProblem::new(c.effectiveness.clone(), &c.weights).ok()?;
            Some(c)
        })
}

/// How far `u` is from satisfying the KKT conditions, in units of each multiplier's round-off
/// scale `2⁻⁵² (6 + k) ‖a_j‖ (‖A‖ ‖u‖ + ‖b‖)`: the largest gradient of a command strictly inside
/// its range, or wrong-signed gradient of one on a bound. Infinite if `u` leaves the box.
fn kkt_ratio(c: &Case, u: &DVector<f64>) -> f64 {
    let (a, b) = least_squares(c);
    let e = &c.effectiveness;
    let k = e.len();
    if (0..k).any(|j| u[j] < e.lower[j] || u[j] > e.upper[j]) {
        return f64::INFINITY;
    }
    let r = &a * u - &b;
    let floor = f64::EPSILON * (6 + k) as f64 * (a.norm() * u.norm() + b.norm());
    (0..k)
        .map(|j| {
            let g = a.column(j).dot(&r);
            let scale = floor * a.column(j).norm();
            let violation = if u[j] <= e.lower[j] {
                -g
            } else if u[j] >= e.upper[j] {
                g
            } else {
                g.abs()
            };
            violation.max(0.0) / scale
        })
        .fold(0.0, f64::max)
}

fn kkt_detail(c: &Case, u: &DVector<f64>) -> String {
    let (a, b) = least_squares(c);
    let e = &c.effectiveness;
    let r = &a * u - &b;
    let floor = f64::EPSILON * (6 + e.len()) as f64 * (a.norm() * u.norm() + b.norm());
    (0..e.len())
        .map(|j| {
            let g = a.column(j).dot(&r) / (floor * a.column(j).norm());
            let s = if u[j] <= e.lower[j] {
                "L"
            } else if u[j] >= e.upper[j] {
                "U"
            } else {
                "F"
            };
            format!("{s}{g:.1}")
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The optimum by enumerating all `3^k` active sets: each fixes some commands at a bound and
/// solves the rest by least squares (nalgebra QR); the answer is the subspace minimizer inside
/// the box with the least objective. Returns `(J*, u*)`.
fn enumerate(c: &Case) -> (f64, DVector<f64>) {
    let (a, b) = least_squares(c);
    let e = &c.effectiveness;
    let k = e.len();
    let mut best = (f64::INFINITY, DVector::zeros(k));
    let total = 3usize.pow(k as u32);
    for code in 0..total {
        let mut u = DVector::zeros(k);
        let mut free = Vec::with_capacity(k);
        let mut rest = code;
        for j in 0..k {
            match rest % 3 {
                0 => free.push(j),
                1 => u[j] = e.lower[j],
                _ => u[j] = e.upper[j],
            }
            rest /= 3;
        }
        let d = &b - &a * &u;
        if !free.is_empty() {
            // least squares by a thin QR of A_F: R z = Qᵀ d
            let qr = a.select_columns(&free).qr();
            let qtd = qr.q().transpose() * &d;
            let Some(z) = qr.r().solve_upper_triangular(&qtd) else {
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
        let r = &a * &u - &b;
        let j_value = r.norm_squared();
        if j_value < best.0 {
            best = (j_value, u);
        }
    }
    best
}

/// A deliberate break of the solver, for the checks that must catch it.
#[derive(Debug, Clone, Copy)]
enum Broken {
    /// Wrong-signed multipliers accepted up to this many round-off units.
    Tolerance(f64),
    /// The active-set loop stopped after this many iterations.
    Iterations(u32),
}

/// The active set's answer to the case, its status, and whether its dual method's answer was
/// handed to the primal method ([`ActiveSet::fallbacks`]).
fn solve(c: &Case, broken: Option<Broken>) -> Result<(DVector<f64>, Status, bool), TestCaseError> {
    let p = AllocationProblem::new(c.effectiveness.clone(), &c.weights)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut s = ActiveSet::new(p).map_err(|e| TestCaseError::fail(e.to_string()))?;
    match broken {
        Some(Broken::Tolerance(t)) => s.optimality_tolerance = t,
        Some(Broken::Iterations(n)) => s.max_iterations = n,
        None => {}
    }
    let a = s
        .allocate(&c.wrench)
        .map_err(|e| TestCaseError::fail(e.to_string()))?;
    Ok((a.commands, a.status, s.fallbacks() > 0))
}

/// Largest KKT ratio accepted, in round-off units: the solver's own test stops at 4 of them.
const KKT_RATIO: f64 = 8.0;

/// The KKT check; returns the case's ratio and whether the primal method finished it.
fn kkt(c: &Case, broken: Option<Broken>) -> Result<(f64, bool), TestCaseError> {
    let (u, status, fell_back) = solve(c, broken)?;
    prop_assert_eq!(status, Status::Solved);
    let ratio = kkt_ratio(c, &u);
    prop_assert!(
        ratio <= KKT_RATIO,
        "KKT violated: {ratio:.3e} round-off units ({}), u = {u}",
        kkt_detail(c, &u)
    );
    Ok((ratio, fell_back))
}

fn check_kkt(c: &Case, broken: Option<Broken>) -> Result<(), TestCaseError> {
    kkt(c, broken).map(|_| ())
}

fn check_enumerated(c: &Case, broken: Option<Broken>) -> Result<(), TestCaseError> {
    let (u, ..) = solve(c, broken)?;
    let (best, u_best) = enumerate(c);
    let j = objective(c, &u);
    let (a, b) = least_squares(c);
    // What round-off leaves undecided: each gradient is known to about
    // δg_j = 2⁻⁵² (6 + k) ‖a_j‖ (‖A‖‖u‖ + ‖b‖), so J to first order to Σ_j 2 δg_j (range_j).
    let e = &c.effectiveness;
    let unit = f64::EPSILON * (6 + u.len()) as f64 * (a.norm() * u.norm() + b.norm());
    let floor: f64 = (0..u.len())
        .map(|j| 2.0 * KKT_RATIO * unit * a.column(j).norm() * (e.upper[j] - e.lower[j]))
        .sum();
    prop_assert!(
        j - best <= 1e-9 * best + floor,
        "objective {j:e} above the enumerated optimum {best:e} (u {u}, u* {u_best}; KKT ratio {:e} and {:e}; eps {:e} cond {:e})",
        kkt_ratio(c, &u),
        kkt_ratio(c, &u_best),
        c.weights.regularization,
        AllocationProblem::new(c.effectiveness.clone(), &c.weights)
            .unwrap()
            .condition
    );
    Ok(())
}

/// KKT holds to round-off on redundant vehicles, boundary wrenches, small ε, large weights
/// (the worst ratio, and how many cases the primal method finished after the dual method's
/// answer failed its KKT test, are printed with `--nocapture`).
#[test]
fn active_set_satisfies_kkt_everywhere() {
    let worst = std::cell::Cell::new(0.0f64);
    let tiny = std::cell::Cell::new(0usize);
    let fell_back = std::cell::Cell::new(0usize);
    let mut runner = TestRunner::new(Config {
        source_file: Some(file!()),
        ..cases(10_000)
    });
    runner
        .run(&case(7..=12), |c| {
            let (ratio, primal) = kkt(&c, None)?;
            worst.set(worst.get().max(ratio));
            tiny.set(tiny.get() + usize::from(c.weights.regularization < 1e-12));
            fell_back.set(fell_back.get() + usize::from(primal));
            Ok(())
        })
        .unwrap();
    eprintln!(
        "worst KKT ratio over the cases: {:.3} round-off units; {} cases with ε < 1e-12; {} \
         finished by the primal method",
        worst.get(),
        tiny.get(),
        fell_back.get()
    );
    assert!(tiny.get() > 500, "too few small-ε cases reached the solver");
}

/// A wrench `B u` of a preset with `u` from one range below to one above each range.
fn preset_wrench(name: &'static str) -> impl Strategy<Value = (AllocationProblem, Vector6<f64>)> {
    let vehicle = cotransport_alloc::presets::by_name(name).expect("preset");
    let problem = AllocationProblem::new(vehicle.effectiveness().unwrap(), &Weights::default())
        .expect("default weights");
    let k = problem.len();
    proptest::collection::vec(-1.0..2.0f64, k).prop_map(move |t| {
        let e = &problem.effectiveness;
        let u = DVector::from_fn(k, |i, _| e.lower[i] + t[i] * (e.upper[i] - e.lower[i]));
        let w = &e.matrix * u;
        (problem.clone(), w)
    })
}

proptest! {
    #![proptest_config(cases(500))]

    /// The presets' cold solves are the dual method's (no hand-over to the primal method), and
    /// they satisfy the KKT conditions: its accuracy is enough wherever `H = AᵀA` is as well
    /// conditioned as these vehicles' with the default weights.
    #[test]
    fn the_presets_cold_solves_need_no_primal_method(
        (problem, w) in prop_oneof![
            preset_wrench("hexarotor"),
            preset_wrench("space-tug"),
            preset_wrench("space-tug-12"),
        ]
    ) {
        let mut s = ActiveSet::new(problem.clone()).unwrap();
        let a = s.allocate(&w).unwrap();
        prop_assert_eq!(a.status, Status::Solved);
        prop_assert_eq!(s.fallbacks(), 0, "handed to the primal method: {}", w);
        let c = Case {
            effectiveness: problem.effectiveness.clone(),
            weights: Weights::default(),
            wrench: w,
        };
        let ratio = kkt_ratio(&c, &a.commands);
        prop_assert!(ratio <= KKT_RATIO, "KKT ratio {ratio:.2} ({})", kkt_detail(&c, &a.commands));
    }
}

proptest! {
    #![proptest_config(cases(300))]

    /// The objective equals the optimum of every active set enumerated (up to eight actuators).
    #[test]
    fn active_set_matches_enumeration(c in case(6..=8)) {
        check_enumerated(&c, None)?;
    }
}

/// The objective against the enumerated optimum with only `J`'s own round-off as slack:
/// `J − J* ≤ 1e-12 J* + 8 (2 ‖r‖ √n δr + n δr²)`, `δr = 2⁻⁵² (6 + k)(‖A‖‖u‖ + ‖b‖)` the
/// round-off of a residual entry, `n` rows.
fn check_enumerated_tightly(c: &Case) -> Result<(), TestCaseError> {
    let (u, status, _) = solve(c, None)?;
    prop_assert_eq!(status, Status::Solved);
    let (best, u_best) = enumerate(c);
    let (a, b) = least_squares(c);
    let r = &a * &u - &b;
    let j = r.norm_squared();
    let n = a.nrows() as f64;
    let dr = f64::EPSILON * (6 + u.len()) as f64 * (a.norm() * u.norm() + b.norm());
    let floor = 8.0 * (2.0 * r.norm() * n.sqrt() * dr + n * dr * dr);
    prop_assert!(
        j - best <= 1e-12 * best + floor,
        "objective {j:e} above the enumerated optimum {best:e} by {:.2e} relative (floor {floor:.1e}; u {u}, u* {u_best}; KKT {} / {})",
        (j - best) / best,
        kkt_detail(c, &u),
        kkt_detail(c, &u_best),
    );
    Ok(())
}

proptest! {
    // About 1 s a case at 12 actuators (3^12 active sets); PROPTEST_CASES raises it for a soak.
    #![proptest_config(cases(12))]

    /// The flat class against the enumeration, with no slack beyond the objective's round-off.
    #[test]
    fn flat_problems_match_the_enumeration(c in flat_case(10..=12)) {
        check_enumerated_tightly(&c)?;
    }
}

/// Runs `check` on `cases` inputs with a solver `broken` so and expects a failure.
fn must_fail(
    cases: u32,
    actuators: std::ops::RangeInclusive<usize>,
    broken: Broken,
    check: fn(&Case, Option<Broken>) -> Result<(), TestCaseError>,
) {
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        // A fixed seed: the cases that must fail are the same on every run.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..Config::default()
    });
    match runner.run(&case(actuators), |c| check(&c, Some(broken))) {
        Err(proptest::test_runner::TestError::Fail(reason, _)) => {
            let m = reason.message();
            assert!(
                m.contains("KKT") || m.contains("above the enumerated"),
                "{m}"
            );
        }
        other => panic!("the broken solver ({broken:?}) was not caught: {other:?}"),
    }
}

/// Wrong-signed multipliers up to 10,000 round-off units accepted (the old test's `1e-11 max|c|`
/// was of that order): the KKT check catches it.
#[test]
fn a_loose_multiplier_test_fails_the_kkt_check() {
    must_fail(2_000, 7..=12, Broken::Tolerance(1e4), check_kkt);
}

/// A solver stopped after one step of its active-set loop (a bound added, none released): the
/// enumerated optimum catches it.
#[test]
fn a_solver_stopped_early_fails_the_enumeration() {
    must_fail(300, 6..=8, Broken::Iterations(1), check_enumerated);
}

/// A solver whose multiplier test never fires (`τ` = 1e300) still reaches the optimum: the
/// objective's drop decides each release that round-off leaves unsigned, and every multiplier
/// is unsigned at that `τ`. The release rule does not rest on the tolerance alone.
#[test]
fn an_infinite_multiplier_tolerance_still_reaches_the_optimum() {
    let mut runner = TestRunner::new(Config {
        cases: 300,
        failure_persistence: None,
        // A fixed seed: the cases that must fail are the same on every run.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..Config::default()
    });
    runner
        .run(&case(6..=8), |c| {
            check_enumerated(&c, Some(Broken::Tolerance(1e300)))
        })
        .unwrap();
}

/// A case found from outside (a 9-thruster tug, default weights): the optimum is 9.44176e-7;
/// an earlier solver stopped at 9.44213e-7 with an actuator held on a bound by a wrong-signed
/// multiplier.
#[test]
fn the_reported_tug_is_solved_to_its_optimum() {
    let request: serde_json::Value =
        serde_json::from_str(include_str!("data/tug9_boundary.json")).unwrap();
    let vehicle: cotransport_alloc::Vehicle =
        serde_json::from_value(request["vehicle"].clone()).unwrap();
    let w: Vec<f64> = serde_json::from_value(request["wrench"].clone()).unwrap();
    let p = AllocationProblem::new(vehicle.effectiveness().unwrap(), &Weights::default()).unwrap();
    let mut s = ActiveSet::new(p).unwrap();
    let a = s.allocate(&Vector6::from_column_slice(&w)).unwrap();
    assert!(
        (a.objective - 9.441762e-7).abs() < 1e-12,
        "{:e}",
        a.objective
    );
}

/// Clarabel with its polish is exact too (KKT to round-off on the same inputs); without it, its
/// answers are as accurate as an interior point gets. Both are measured (`--nocapture`).
#[test]
fn clarabel_polished_satisfies_kkt() {
    let mut runner = TestRunner::new(Config {
        source_file: Some(file!()),
        ..cases(2_000)
    });
    let raw_worst = std::cell::Cell::new((0.0f64, 0.0f64));
    let steps = std::cell::Cell::new((0u64, 0u64));
    let failures = std::cell::Cell::new(0u64);
    runner
        .run(&case(7..=12), |c| {
            let p = AllocationProblem::new(c.effectiveness.clone(), &c.weights)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let mut qp = ClarabelQp::new(p).map_err(|e| TestCaseError::fail(e.to_string()))?;
            qp.polish = false;
            let raw = qp
                .allocate(&c.wrench)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            qp.polish = true;
            let a = qp
                .allocate(&c.wrench)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let rescued = matches!(&a.status, Status::FellBack(r) if r.contains("polished"));
            prop_assert!(
                a.status == Status::Solved || rescued,
                "polish failed: {:?}",
                a.status
            );
            failures.set(failures.get() + u64::from(rescued));
            let ratio = kkt_ratio(&c, &a.commands);
            prop_assert!(
                ratio <= KKT_RATIO,
                "KKT violated after the polish: {ratio:.3e}"
            );
            let j = objective(&c, &a.commands);
            // relative to ‖b‖², the objective at u = 0 without regularization
            let (_, b) = least_squares(&c);
            let excess = (objective(&c, &raw.commands) - j) / b.norm_squared();
            let (w0, w1) = raw_worst.get();
            raw_worst.set((w0.max(excess), w1.max(kkt_ratio(&c, &raw.commands))));
            let (n, s) = steps.get();
            steps.set((n + 1, s + qp.polish_steps));
            Ok(())
        })
        .unwrap();
    let ((excess, ratio), (n, s)) = (raw_worst.get(), steps.get());
    eprintln!(
        "Clarabel alone: objective up to {excess:.2e} ‖b‖² above the polished, KKT up to \
         {ratio:.2e} round-off units; polished: {n} solves, {s} extra active-set steps in all, \
         {} Clarabel failures polished from the fallback",
        failures.get()
    );
}
