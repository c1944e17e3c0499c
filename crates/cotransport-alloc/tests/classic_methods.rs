//! The classic allocation methods do what their published definitions say, checked against
//! references independent of them, and their known failure modes are measured:
//!
//! - the redistributed pseudo-inverse (= cascaded generalized inverse): its free commands are
//!   the weighted least-squares solution given the fixed ones (an independent QR solve here),
//!   every command is within bounds, and where the pseudo-inverse is in range the answer is the
//!   QP optimum; it misses attainable wrenches the active set realises (measured);
//! - direct allocation: its scale `a` and boundary point agree with the linear program
//!   `analysis::lp::line_extent` and with `Zonotope::ray_from_facets`; outside the attainable
//!   set its direction-preserving answer has a larger `J` than the QP optimum (measured);
//! - the fixed-point iteration: its objective gap to the optimum found by enumerating every
//!   active set shrinks with the iterations and reaches 1e-9 relative on well-conditioned
//!   problems; the iterations it needs grow as `ε` falls (measured).
//!
//! Deliberately broken variants fail the checks: a pseudo-inverse clipped without re-solving,
//! direct allocation with the fixed generators on the opposite bounds, a fixed point mapping
//! `u_pref` as QCAT's `fxp_alloc` does. Figures: `COTRANSPORT_BLESS=1 cargo test -p
//! cotransport-alloc --test integration classic_methods::figures` writes
//! `docs/figures/classic-*.svg`; without it the test checks they are current. Measured figures
//! print with `-- --nocapture`.

use cotransport_alloc::analysis::{Zonotope, lp, section2};
use cotransport_alloc::{
    ActiveSet, AllocationProblem, Allocator, ClippedPseudoInverse, DirectAllocation, Effectiveness,
    FixedPoint, Method, RedistributedPseudoInverse, Status, Weights, presets,
};
use nalgebra::{DVector, Matrix6xX, Vector6};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestError, TestRunner};

use cotransport_model::strategies::cases;

use super::qp_case::{Case, column, least_squares, objective, unit6};

/// A random redundant vehicle (`actuators` columns), `ε` 10^[log_eps], axis weights 1e-1 … 1e2,
/// and a wrench `c + s n ‖v − c‖` (`c` the centre of the set, `v` its vertex along `n`): inside
/// for `s < 1`, near the boundary around 1, outside beyond.
fn case(
    actuators: std::ops::RangeInclusive<usize>,
    log_eps: std::ops::Range<f64>,
) -> impl Strategy<Value = Case> {
    (
        proptest::collection::vec(column(), actuators),
        log_eps,
        proptest::collection::vec(-1.0..2.0f64, 6),
        unit6(),
        prop_oneof![0.0..1.0f64, 0.9..1.1f64, 1.0..3.0f64],
    )
        .prop_filter_map(
            "fully actuated, well posed",
            |(cols, log_eps, log_w, n, s)| {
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
                let centre = &b * ((&lower + &upper) * 0.5);
                let vertex_u = DVector::from_fn(k, |j, _| {
                    if n.dot(&b.column(j)) > 0.0 {
                        upper[j]
                    } else {
                        lower[j]
                    }
                });
                let vertex = &b * vertex_u;
                let wrench = centre + n * (s * (vertex - centre).norm());
                AllocationProblem::new(effectiveness.clone(), &weights).ok()?;
                Some(Case {
                    effectiveness,
                    weights,
                    wrench,
                })
            },
        )
}

/// A preset with default weights and a wrench `B u` with `u` from `from` to `to` of each range.
fn preset_case(name: &'static str, from: f64, to: f64) -> impl Strategy<Value = Case> {
    let e = presets::by_name(name).unwrap().effectiveness().unwrap();
    proptest::collection::vec(from..to, e.len()).prop_map(move |t| {
        let u = DVector::from_fn(e.len(), |i, _| {
            e.lower[i] + t[i] * (e.upper[i] - e.lower[i])
        });
        Case {
            wrench: e.wrench(&u),
            effectiveness: e.clone(),
            weights: Weights::default(),
        }
    })
}

fn presets_case(from: f64, to: f64) -> impl Strategy<Value = Case> {
    prop_oneof![
        preset_case("hexarotor", from, to),
        preset_case("hexarotor-wide", from, to),
        preset_case("space-tug", from, to),
        preset_case("space-tug-12", from, to),
    ]
}

fn problem(c: &Case) -> AllocationProblem {
    AllocationProblem::new(c.effectiveness.clone(), &c.weights).expect("the strategies' weights")
}

/// What round-off leaves undecided in `J` near `u`: each gradient entry is known to about
/// `δg_j = 2⁻⁵² (6 + k) ‖a_j‖ (‖A‖‖u‖ + ‖b‖)`, so `J` to `Σ_j 16 δg_j range_j`.
fn objective_floor(c: &Case, u: &DVector<f64>) -> f64 {
    let (a, b) = least_squares(c);
    let e = &c.effectiveness;
    let unit = f64::EPSILON * (6 + u.len()) as f64 * (a.norm() * u.norm() + b.norm());
    (0..u.len())
        .map(|j| 16.0 * unit * a.column(j).norm() * (e.upper[j] - e.lower[j]))
        .sum()
}

fn within_bounds(c: &Case, u: &DVector<f64>) -> Result<(), TestCaseError> {
    let e = &c.effectiveness;
    for j in 0..u.len() {
        prop_assert!(
            u[j] >= e.lower[j] && u[j] <= e.upper[j],
            "command {j} = {} outside [{}, {}]",
            u[j],
            e.lower[j],
            e.upper[j]
        );
    }
    Ok(())
}

/// The optimum by enumerating all `3^k` active sets (each a least-squares solve by nalgebra's
/// QR; the answer is the subspace minimizer inside the box of least objective): `(J*, u*)`.
fn enumerate(c: &Case) -> (f64, DVector<f64>) {
    let (a, b) = least_squares(c);
    let e = &c.effectiveness;
    let k = e.len();
    let mut best = (f64::INFINITY, DVector::zeros(k));
    for code in 0..3usize.pow(k as u32) {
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
        if !free.is_empty() {
            let d = &b - &a * &u;
            let qr = a.select_columns(&free).qr();
            let Some(z) = qr.r().solve_upper_triangular(&(qr.q().transpose() * &d)) else {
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
        let value = (&a * &u - &b).norm_squared();
        if value < best.0 {
            best = (value, u);
        }
    }
    best
}

fn allocate(
    allocator: &mut dyn Allocator,
    w: &Vector6<f64>,
) -> Result<DVector<f64>, TestCaseError> {
    allocator
        .allocate(w)
        .map(|a| a.commands)
        .map_err(|e| TestCaseError::fail(e.to_string()))
}

/// Runs `check` on `cases` inputs of `strategy` from a fixed seed and expects a failure whose
/// message contains `expect`.
fn must_fail<S: Strategy>(
    cases: u32,
    strategy: S,
    expect: &str,
    check: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20),
        ..Config::default()
    });
    match runner.run(&strategy, check) {
        Err(TestError::Fail(reason, _)) => {
            assert!(reason.message().contains(expect), "{}", reason.message())
        }
        other => panic!("the broken variant was not caught: {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------------
// The redistributed pseudo-inverse (= cascaded generalized inverse).

/// RPI's definition on `u`: within bounds, and the commands strictly inside their ranges are
/// the least-squares solution of `min ‖A_F u_F − (b − A_X u_X)‖` given the others (solved here
/// by nalgebra's QR of the free columns): the objective with them replaced by that solution is
/// the same to round-off.
fn check_redistributed(c: &Case, u: &DVector<f64>) -> Result<(), TestCaseError> {
    within_bounds(c, u)?;
    let e = &c.effectiveness;
    let (a, b) = least_squares(c);
    let free: Vec<usize> = (0..u.len())
        .filter(|&j| u[j] > e.lower[j] && u[j] < e.upper[j])
        .collect();
    if free.is_empty() {
        return Ok(());
    }
    let mut fixed = u.clone();
    for &j in &free {
        fixed[j] = 0.0;
    }
    let rhs = &b - &a * &fixed;
    let qr = a.select_columns(&free).qr();
    let z = qr
        .r()
        .solve_upper_triangular(&(qr.q().transpose() * &rhs))
        .ok_or_else(|| TestCaseError::fail("dependent free columns"))?;
    let mut reference = fixed;
    for (i, &j) in free.iter().enumerate() {
        reference[j] = z[i];
    }
    let (j_u, j_ref) = (objective(c, u), objective(c, &reference));
    let floor = objective_floor(c, u);
    prop_assert!(
        (j_u - j_ref).abs() <= 1e-9 * j_ref + floor,
        "free commands are not the least-squares solution given the fixed ones: J {j_u:e} vs \
         {j_ref:e} (floor {floor:.1e}; u {u}, reference {reference})"
    );
    Ok(())
}

proptest! {
    #![proptest_config(Config { source_file: Some(file!()), ..cases(400) })]

    /// RPI's free commands are the least-squares solution given the fixed ones, on random
    /// redundant vehicles (ε 1e-8 … 1e-2) and the presets, wrenches inside and out.
    #[test]
    fn redistributed_free_commands_solve_the_rest(
        c in prop_oneof![case(7..=12, -8.0..-2.0), presets_case(-0.5, 1.5)]
    ) {
        let mut rpi = RedistributedPseudoInverse::new(problem(&c)).unwrap();
        let a = rpi.allocate(&c.wrench).unwrap();
        prop_assert_eq!(a.status, Status::Solved);
        prop_assert!(a.iterations as usize <= c.effectiveness.len() + 1);
        check_redistributed(&c, &a.commands)?;
    }

}

/// Where the pseudo-inverse `A⁺b` is in range, RPI returns it after one solve, and it is the
/// QP optimum (the active set's objective to round-off). Wrenches well inside the presets' sets
/// and random vehicles' (the cases whose `A⁺b` leaves the box are counted out).
#[test]
fn redistributed_is_the_optimum_where_the_pseudo_inverse_is_in_range() {
    let mut runner = TestRunner::new(Config {
        source_file: Some(file!()),
        ..cases(400)
    });
    let in_range = std::cell::Cell::new(0u32);
    runner
        .run(
            &prop_oneof![case(7..=12, -8.0..-2.0), presets_case(0.05, 0.95)],
            |c| {
                let p = problem(&c);
                let star = p.unconstrained(&c.wrench);
                let e = &c.effectiveness;
                if !(0..star.len()).all(|j| star[j] >= e.lower[j] && star[j] <= e.upper[j]) {
                    return Ok(());
                }
                in_range.set(in_range.get() + 1);
                let mut rpi = RedistributedPseudoInverse::new(p.clone()).unwrap();
                let a = rpi.allocate(&c.wrench).unwrap();
                prop_assert_eq!(a.iterations, 1);
                let mut exact = ActiveSet::new(p).unwrap();
                let u_opt = allocate(&mut exact, &c.wrench)?;
                let (j, j_opt) = (objective(&c, &a.commands), objective(&c, &u_opt));
                prop_assert!(
                    (j - j_opt).abs() <= 1e-9 * j_opt + objective_floor(&c, &u_opt),
                    "{j:e} vs the optimum {j_opt:e}"
                );
                Ok(())
            },
        )
        .unwrap();
    assert!(
        in_range.get() > 50,
        "only {} cases in range",
        in_range.get()
    );
}

/// The clipped pseudo-inverse is RPI without the re-solve after clipping: the definition's
/// check catches it.
#[test]
fn a_pseudo_inverse_that_does_not_re_solve_fails_the_redistribution_check() {
    must_fail(
        400,
        case(7..=12, -8.0..-2.0),
        "not the least-squares solution",
        |c| {
            let mut clipped = ClippedPseudoInverse::new(problem(&c)).unwrap();
            let u = allocate(&mut clipped, &c.wrench)?;
            check_redistributed(&c, &u)
        },
    );
}

/// The cascaded generalized inverse is the same algorithm under its other name: both names
/// give the one method, in files (serde) and on the command line (`FromStr`).
#[test]
fn the_cascaded_generalized_inverse_is_the_redistributed_pseudo_inverse() {
    let m: Method = "cascaded-generalized-inverse".parse().unwrap();
    assert_eq!(m, Method::RedistributedPseudoInverse);
    let m: Method = serde_json::from_str("\"cascaded-generalized-inverse\"").unwrap();
    assert_eq!(m, Method::RedistributedPseudoInverse);
    assert_eq!(m.name(), "redistributed-pseudo-inverse");
    let e = "nope".parse::<Method>().unwrap_err();
    for name in Method::ALL.map(Method::name) {
        assert!(e.contains(name), "{e}");
    }
}

/// A wrench `B u` with `u` uniform in the box of a preset (`name`), or of a random redundant
/// vehicle (7–12 actuators, default weights) for `"random"`: attainable by construction.
fn attainable(name: &'static str) -> BoxedStrategy<Case> {
    if name != "random" {
        return preset_case(name, 0.0, 1.0).boxed();
    }
    (
        proptest::collection::vec(column(), 7..=12),
        proptest::collection::vec(0.0..1.0f64, 12),
    )
        .prop_filter_map("fully actuated", |(cols, t)| {
            let k = cols.len();
            let b = Matrix6xX::from_fn(k, |i, j| cols[j].0[i]);
            let lower = DVector::from_fn(k, |j, _| if cols[j].2 { -cols[j].1 } else { 0.0 });
            let upper = DVector::from_fn(k, |j, _| cols[j].1);
            let u = DVector::from_fn(k, |j, _| lower[j] + t[j] * (upper[j] - lower[j]));
            let effectiveness = Effectiveness::new("random", b, lower, upper).ok()?;
            AllocationProblem::new(effectiveness.clone(), &Weights::default()).ok()?;
            Some(Case {
                wrench: effectiveness.wrench(&u),
                effectiveness,
                weights: Weights::default(),
            })
        })
        .boxed()
}

/// `Σ_j ‖b_j‖ max(|u_min,j|, |u_max,j|)`: the size of the attainable set (N and N m).
fn set_size(e: &Effectiveness) -> f64 {
    (0..e.len())
        .map(|j| e.matrix.column(j).norm() * e.lower[j].abs().max(e.upper[j].abs()))
        .sum()
}

/// Counts the attainable wrenches of `strategy` (`n` of them, fixed seed) that `method` leaves
/// unrealised (`‖B u − w‖ > 1e-4` of the set's size, [`set_size`]: the QP itself trades up to
/// about 1e-5 of it for the regularization at the default `ε = 1e-6`).
fn missed(n: u32, strategy: impl Strategy<Value = Case>, method: Method) -> u32 {
    let mut runner = TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(7),
        ..Config::default()
    });
    let count = std::cell::Cell::new(0);
    runner
        .run(&strategy, |c| {
            let mut s = method.build(problem(&c)).unwrap();
            let a = s.allocate(&c.wrench).unwrap();
            let short = a.residual.norm() > 1e-4 * set_size(&c.effectiveness);

            count.set(count.get() + u32::from(short));
            Ok(())
        })
        .unwrap();
    count.get()
}

/// The failure mode, measured: RPI fixes a command at a bound and never frees it, so it misses
/// attainable wrenches that the active set realises. Measured on wrenches `B u`, `u` uniform in
/// the box: on the square hexarotor (six rotors, six axes) the pseudo-inverse of an attainable
/// wrench is `B⁻¹w` to `O(ε)`, in range, so neither pseudo-inverse misses any; on the 9-actuator
/// tug RPI misses about half; on the 12-thruster tug, whose opposed pairs let the free thrusters
/// make up for the fixed ones, none (where the clipped pseudo-inverse misses all); on random
/// redundant vehicles (7–12 one- and two-way actuators) a share the test prints.
#[test]
fn redistribution_misses_attainable_wrenches_the_active_set_realises() {
    let n = 2000;
    for name in ["hexarotor", "space-tug", "space-tug-12", "random"] {
        let exact = missed(n, attainable(name), Method::ActiveSet);
        let rpi = missed(n, attainable(name), Method::RedistributedPseudoInverse);
        let clipped = missed(n, attainable(name), Method::PseudoInverse);
        eprintln!(
            "{name}: of {n} attainable wrenches the active set misses {exact}, the \
             redistributed pseudo-inverse {rpi} ({:.1} %), the clipped pseudo-inverse {clipped} \
             ({:.1} %)",
            100.0 * f64::from(rpi) / f64::from(n),
            100.0 * f64::from(clipped) / f64::from(n),
        );
        assert_eq!(exact, 0, "{name}");
        assert!(rpi <= clipped, "{name}: {rpi} > {clipped}");
        let expected = match name {
            "space-tug" => n / 4,
            "random" => n / 100,
            _ => 0,
        };
        assert!(rpi >= expected, "{name}: only {rpi} missed");
    }
}

// ---------------------------------------------------------------------------------------------
// Direct allocation.

/// Direct allocation's `a` and boundary commands `u_b` (from `boundary`, the allocator's own or
/// a broken variant's) against the linear program `max s: B u = p₀ + s d` and against
/// `Zonotope::ray_from_facets`; `B u_b` is the boundary point, every command is in bounds, and
/// the commands are `u₀ + (u_b − u₀)/a` when `a ≥ 1`, else `u_b`.
fn check_direct(
    c: &Case,
    boundary: impl Fn(&DirectAllocation) -> DVector<f64>,
) -> Result<(), TestCaseError> {
    let e = &c.effectiveness;
    let mut direct =
        DirectAllocation::new(problem(c)).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let a = direct.allocate(&c.wrench).unwrap();
    prop_assert_eq!(&a.status, &Status::Solved);
    within_bounds(c, &a.commands)?;
    let scale = direct.scale();
    let u_b = boundary(&direct);
    within_bounds(c, &u_b)?;
    let p0 = *direct.origin_wrench();
    let d = c.wrench - p0;
    prop_assume!(d.norm() > 1e-9 * (1.0 + p0.norm()));
    let size = set_size(e);
    // Against the LP (an interior point, exact to about 1e-9 of the problem's scale).
    let lp = lp::line_extent(e, &p0, &d)
        .map_err(|err| TestCaseError::fail(err.to_string()))?
        .ok_or_else(|| TestCaseError::fail("the LP finds no point on the line"))?;
    prop_assert!(
        (lp.value - scale).abs() * d.norm() <= 1e-7 * size,
        "a = {scale} but the LP gives {} (|d| {})",
        lp.value,
        d.norm()
    );
    // Against the ray cast over the facets.
    let z = Zonotope::wrench_set(e);
    let facets = z.facets().unwrap();
    let t = z
        .ray_from_facets(&facets, p0.as_slice(), d.as_slice())
        .unwrap()
        .unwrap();
    prop_assert!(
        (t - scale).abs() <= 1e-9 * t.max(1e-12 * size / d.norm()),
        "a = {scale} but the facets' ray gives {t}"
    );
    // The boundary commands realise the boundary point.
    let point = p0 + d * scale;
    let miss = (e.wrench(&u_b) - point).norm();
    prop_assert!(
        miss <= 1e-8 * size,
        "the boundary commands miss the boundary point by {miss:e} (scale {size:e})"
    );
    let expected = if scale >= 1.0 {
        direct.origin() + (&u_b - direct.origin()) / scale
    } else {
        u_b.clone()
    };
    prop_assert!(
        (&a.commands - &expected).amax() <= 1e-12 * (e.upper.amax() + e.lower.amax()),
        "commands {} are not the scaled boundary {expected}",
        a.commands
    );
    if scale >= 1.0 {
        prop_assert!(
            a.residual.norm() <= 1e-8 * size,
            "attainable but {}",
            a.residual
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { source_file: Some(file!()), ..cases(300) })]

    /// Direct allocation against the LP and the facets' ray cast: random redundant vehicles (6
    /// to 10 actuators, one- and two-way) and the presets, inside and outside the set.
    #[test]
    fn direct_allocation_matches_the_lp_and_the_facets(
        c in prop_oneof![case(6..=10, -6.0..-2.0), presets_case(-1.0, 2.0)]
    ) {
        check_direct(&c, |d| d.boundary().clone())?;
    }
}

/// The boundary commands with every generator the facet fixes put on its other bound (a sign
/// convention flipped): the boundary-point check catches it.
#[test]
fn direct_allocation_with_bounds_swapped_fails_the_boundary_check() {
    must_fail(
        100,
        presets_case(-1.0, 2.0),
        "miss the boundary point",
        |c| {
            let e = c.effectiveness.clone();
            check_direct(&c, move |d| {
                let mut u = d.boundary().clone();
                for j in 0..u.len() {
                    if u[j] == e.lower[j] || u[j] == e.upper[j] {
                        u[j] = e.lower[j] + e.upper[j] - u[j];
                    }
                }
                u
            })
        },
    );
}

/// Refused at construction, in one line naming the reason: an effectiveness of rank 5 (the
/// attainable set has no facets in 6-D) and 17 actuators (too many facets to list).
#[test]
fn direct_allocation_refuses_what_has_no_facets_to_list() {
    let q = presets::quadrotor();
    let columns: Vec<Vector6<f64>> = q.actuators.iter().map(|a| a.column()).collect();
    let k = columns.len() + 2;
    let mut matrix = Matrix6xX::from_fn(k, |i, j| if j < 4 { columns[j][i] } else { 0.0 });
    // Two more columns in the span of the first: rank 4 < 6.
    matrix.set_column(4, &(columns[0] + columns[1]));
    matrix.set_column(5, &(columns[2] - columns[3]));
    let e = Effectiveness {
        matrix,
        lower: DVector::zeros(k),
        upper: DVector::from_element(k, 1.0),
        rank: 4,
        condition: f64::INFINITY,
    };
    let p = AllocationProblem::new(e, &Weights::default()).unwrap();
    let err = DirectAllocation::new(p).unwrap_err().to_string();
    assert!(err.contains("rank 4 < 6") && !err.contains('\n'), "{err}");

    let c = case(17..=17, -4.0..-3.0);
    let mut runner = TestRunner::deterministic();
    let big = c.new_tree(&mut runner).unwrap().current();
    let err = DirectAllocation::new(problem(&big))
        .unwrap_err()
        .to_string();
    assert!(err.contains("6188") && !err.contains('\n'), "{err}");
}

/// The failure mode, measured: outside the attainable set direct allocation keeps the
/// direction of `w − p₀` and gives up the rest; the QP gives up some of the direction to
/// realise more, so `J` of the direct answer is above the optimum (how far: printed).
#[test]
fn direct_allocation_costs_more_than_the_optimum_outside_the_set() {
    for name in ["hexarotor", "space-tug-12"] {
        let mut runner = TestRunner::new(Config {
            cases: 500,
            failure_persistence: None,
            rng_seed: RngSeed::Fixed(11),
            ..Config::default()
        });
        let ratios = std::cell::RefCell::new(Vec::new());
        runner
            .run(&preset_case(name, -1.0, 2.0), |c| {
                let p = problem(&c);
                let mut direct = DirectAllocation::new(p.clone()).unwrap();
                let u = allocate(&mut direct, &c.wrench)?;
                if direct.scale() >= 1.0 {
                    return Ok(());
                }
                let mut exact = ActiveSet::new(p).unwrap();
                let u_opt = allocate(&mut exact, &c.wrench)?;
                let (j, j_opt) = (objective(&c, &u), objective(&c, &u_opt));
                prop_assert!(
                    j >= j_opt * (1.0 - 1e-9),
                    "direct {j:e} below the optimum {j_opt:e}"
                );
                ratios.borrow_mut().push(j / j_opt);
                Ok(())
            })
            .unwrap();
        let mut r = ratios.into_inner();
        r.sort_by(f64::total_cmp);
        let q = |f: f64| r[((r.len() - 1) as f64 * f) as usize];
        eprintln!(
            "{name}: over {} wrenches outside the set, J(direct)/J(optimum) has median {:.2}, \
             90th percentile {:.2}, worst {:.2}",
            r.len(),
            q(0.5),
            q(0.9),
            q(1.0)
        );
        assert!(
            r.len() > 100 && q(0.5) > 1.05,
            "{name}: {:?}",
            (r.len(), q(0.5))
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The fixed-point iteration.

/// Well conditioned: `‖H‖_F / λ_min(H)` at most 300, so that 10⁴ iterations contract the
/// error by `e^(−33)`.
fn well_conditioned(actuators: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Case> {
    case(actuators, -1.0..2.0).prop_filter("well conditioned", |c| {
        let h = &problem(c).hessian;
        let lambda = h.clone().symmetric_eigenvalues().min();
        h.norm() / lambda <= 300.0
    })
}

/// Which fixed point [`check_fixed_point`] runs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Variant {
    /// Burken et al.'s, as `FixedPoint` implements it.
    Published,
    /// QCAT's `fxp_alloc`: `x = u − u_pref` with the target kept, i.e. `J` for `w + B u_pref`.
    QcatShift,
    /// The step set to this many times `1/λ_max(H)` (`1/‖H‖_F` is at most 1 of them).
    Step(f64),
}

/// The fixed point's gap to the enumerated optimum after 10, 100, 1000 and 10⁴ iterations:
/// it never grows, and ends within 1e-9 of `J*` relative (plus round-off).
fn check_fixed_point(c: &Case, variant: Variant) -> Result<(), TestCaseError> {
    let (best, u_best) = enumerate(c);
    let p = problem(c);
    let run = |n: u32| {
        let mut fxp = FixedPoint::new(p.clone()).unwrap();
        fxp.iterations = n;
        let target = match variant {
            Variant::QcatShift => c.wrench + p.effectiveness.wrench(&p.preferred),
            _ => c.wrench,
        };
        if let Variant::Step(f) = variant {
            fxp.step = f / p.hessian.clone().symmetric_eigenvalues().max();
        }
        objective(c, &fxp.allocate(&target).unwrap().commands)
    };
    let gaps: Vec<f64> = [10, 100, 1000, 10_000].map(|n| run(n) - best).into();
    let floor = objective_floor(c, &u_best);
    for w in gaps.windows(2) {
        prop_assert!(w[1] <= w[0] + floor, "the gap grew: {gaps:?}");
    }
    prop_assert!(
        gaps[3] <= 1e-9 * best + floor,
        "the gap after 10⁴ iterations is {:e} of J* = {best:e} ({gaps:?})",
        gaps[3] / best
    );
    Ok(())
}

proptest! {
    #![proptest_config(Config { source_file: Some(file!()), ..cases(60) })]

    /// The fixed point reaches the enumerated optimum on well-conditioned redundant vehicles
    /// (6–8 actuators), its gap shrinking with the iterations.
    #[test]
    fn fixed_point_reaches_the_enumerated_optimum(c in well_conditioned(6..=8)) {
        check_fixed_point(&c, Variant::Published)?;
    }
}

/// A well-conditioned hexarotor: `ε` 1e-1 … 1e1 (with the default `W_u`, which makes the
/// rotors' regularization comparable to their thrust).
fn hexarotor_well_conditioned() -> impl Strategy<Value = Case> {
    (preset_case("hexarotor", -0.5, 1.5), -1.0..1.0f64).prop_map(|(mut c, log_eps)| {
        c.weights.regularization = 10f64.powf(log_eps);
        c
    })
}

/// QCAT's `fxp_alloc` shifts to `x = u − u_d` but keeps the target, so with `u_pref ≠ 0` (the
/// hexarotor's idle speed) it converges to another problem's optimum: the check catches it.
#[test]
fn a_fixed_point_with_qcats_preferred_shift_misses_the_optimum() {
    must_fail(30, hexarotor_well_conditioned(), "the gap after", |c| {
        check_fixed_point(&c, Variant::QcatShift)
    });
    // …while the same cases pass unshifted.
    let mut runner = TestRunner::new(Config {
        cases: 30,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20),
        ..Config::default()
    });
    runner
        .run(&hexarotor_well_conditioned(), |c| {
            check_fixed_point(&c, Variant::Published)
        })
        .unwrap();
}

/// A step twice `1/‖H‖_F` is not a bug the optimum can see: `‖H‖_F ≥ λ_max`, so it is at
/// most `2/λ_max`, where a gradient step still contracts, and the fixed point of
/// `sat(u − η∇)` is the optimum for every `η > 0`. Up to `1.9/λ_max` the check passes.
#[test]
fn a_fixed_point_step_below_two_over_the_largest_eigenvalue_still_converges() {
    let mut runner = TestRunner::new(Config {
        cases: 30,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20),
        ..Config::default()
    });
    runner
        .run(&well_conditioned(6..=8), |c| {
            check_fixed_point(&c, Variant::Step(1.9))
        })
        .unwrap();
}

/// A step beyond `2/λ_max(H)` (2.5 of them) oscillates in the stiffest direction (the
/// saturation keeps it bounded): the check catches it.
#[test]
fn a_fixed_point_step_beyond_two_over_the_largest_eigenvalue_fails() {
    must_fail(30, well_conditioned(6..=8), "the gap", |c| {
        check_fixed_point(&c, Variant::Step(2.5))
    });
}

/// Iterations from the box centre until `J` is within `1e-6 J*` of the optimum (the active
/// set's), on a grid of counts growing by a quarter (so the figure is at most 25 % above the
/// first count that converges), up to `cap`; `None` beyond it.
fn iterations_to_converge(c: &Case, cap: u32) -> Option<u32> {
    let p = problem(c);
    let mut exact = ActiveSet::new(p.clone()).unwrap();
    let best = objective(c, &exact.allocate(&c.wrench).unwrap().commands);
    let mut fxp = FixedPoint::new(p).unwrap();
    fxp.iterations = 1;
    let mut n = 0u32;
    let mut u = fxp.allocate(&c.wrench).unwrap().commands;
    n += 1;
    while objective(c, &u) - best > 1e-6 * best {
        if n >= cap {
            return None;
        }
        // Warm-started chunks of a quarter of the count so far: the iterate is the same as
        // one long run.
        fxp.iterations = (n / 4).max(1).min(cap - n);
        u = fxp.allocate(&c.wrench).unwrap().commands;
        n += fxp.iterations;
    }
    Some(n)
}

/// The failure mode, measured: the iterations to reach a gap of 1e-6 relative grow as `ε`
/// falls on the redundant tug (the null space of `B` is only curved by `ε W_u²`), and on the
/// square hexarotor they are set by `cond(B)²` instead.
#[test]
fn fixed_point_slows_down_as_the_regularization_falls() {
    let cap = 1 << 24;
    for name in ["hexarotor", "space-tug-12"] {
        let e = presets::by_name(name).unwrap().effectiveness().unwrap();
        // A saturating wrench: the vertex along a fixed direction, times 1.2 from the centre.
        let n = Vector6::new(0.3, -0.2, 0.5, 0.6, -0.4, 0.3).normalize();
        let vertex = DVector::from_fn(e.len(), |j, _| {
            if n.dot(&e.matrix.column(j)) > 0.0 {
                e.upper[j]
            } else {
                e.lower[j]
            }
        });
        let centre = e.wrench(&((&e.lower + &e.upper) * 0.5));
        let inside = centre + (e.wrench(&vertex) - centre) * 0.5;
        let outside = centre + (e.wrench(&vertex) - centre) * 1.2;
        let mut row = Vec::new();
        for log_eps in [-2, -4, -6] {
            for (which, w) in [("inside", inside), ("outside", outside)] {
                let c = Case {
                    effectiveness: e.clone(),
                    weights: Weights {
                        regularization: 10f64.powi(log_eps),
                        ..Weights::default()
                    },
                    wrench: w,
                };
                let it = iterations_to_converge(&c, cap);
                eprintln!(
                    "{name}, ε = 1e{log_eps}, wrench {which} the set: {}",
                    it.map_or(format!("more than {cap} iterations"), |n| format!(
                        "{n} iterations"
                    ))
                );
                row.push(it.unwrap_or(cap));
            }
        }
        if name == "space-tug-12" {
            assert!(row[4] > 10 * row[0], "{name}: {row:?}");
        }
    }
}

/// The default count in the loop it is made for: warm-started tick after tick on a smooth
/// demand (hover thrust plus a roll–pitch torque turning at 0.5 Hz, half the section's reach in
/// that direction, 100 Hz ticks for 4 s). The relative gap `(J − J*)/J*` after each tick's 100
/// iterations, over the ticks after the first second, against the active set's, and the
/// unrealised share of the wrench (printed).
#[test]
fn fixed_point_warm_started_tracks_a_smooth_demand() {
    for name in ["hexarotor", "space-tug-12"] {
        let vehicle = presets::by_name(name).unwrap();
        let e = vehicle.effectiveness().unwrap();
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        // The hexarotor hovers; the tug holds zero force.
        let force = if name == "hexarotor" {
            vehicle.body.mass() * cotransport_alloc::analysis::STANDARD_GRAVITY
        } else {
            0.0
        };
        let base = [0.0, 0.0, force, 0.0, 0.0, 0.0];
        let p = AllocationProblem::new(e.clone(), &Weights::default()).unwrap();
        let mut fxp = FixedPoint::new(p.clone()).unwrap();
        let mut exact = ActiveSet::new(p).unwrap();
        let mut gaps = Vec::new();
        let mut worst_residual = 0.0;
        for tick in 0..400 {
            let th = std::f64::consts::TAU * 0.5 * f64::from(tick) / 100.0;
            let dir = [0.0, 0.0, 0.0, th.cos(), th.sin(), 0.0];
            let reach = z.ray_from_facets(&facets, &base, &dir).unwrap().unwrap();
            let w = Vector6::new(
                0.0,
                0.0,
                force,
                0.5 * reach * th.cos(),
                0.5 * reach * th.sin(),
                0.0,
            );
            let c = Case {
                effectiveness: e.clone(),
                weights: Weights::default(),
                wrench: w,
            };
            let a = fxp.allocate(&w).unwrap();
            let j = objective(&c, &a.commands);
            let best = objective(&c, &exact.allocate(&w).unwrap().commands);
            if tick >= 100 {
                gaps.push((j - best) / best);
                worst_residual = f64::max(worst_residual, a.residual.norm() / w.norm());
            }
        }
        gaps.sort_by(f64::total_cmp);
        eprintln!(
            "{name}: fixed point warm-started, 100 iterations a tick, over 300 ticks: relative gap \
             median {:.1e}, worst {:.1e}; unrealised wrench up to {worst_residual:.1e} of ‖w‖",
            gaps[gaps.len() / 2],
            gaps[gaps.len() - 1]
        );
        // The hexarotor's 100 iterations a tick keep it at the optimum; the tug's leave a
        // visible share of the wrench unrealised.
        if name == "hexarotor" {
            assert!(gaps[gaps.len() - 1] < 1e-9, "{name}: {gaps:?}");
        } else {
            assert!(worst_residual > 1e-3, "{name}: {worst_residual}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The figures.

const SECTION_SVG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/figures/classic-section.svg"
);
const GAP_SVG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../docs/figures/classic-fixed-point.svg"
);

/// The hexarotor's roll–pitch section at hover thrust: the attainable region, a ring of desired
/// torques at 1.5 times its boundary, and where each method's realised torque lands (left); the
/// thrust each method realises for the same ring (right).
fn section_figure() -> String {
    use cotransport_plot::{Axis, Mark, Panel, color, plotters::style::RGBColor, svg};
    let vehicle = presets::hexarotor();
    let e = vehicle.effectiveness().unwrap();
    let weight = vehicle.body.mass() * cotransport_alloc::analysis::STANDARD_GRAVITY;
    let z = Zonotope::wrench_set(&e);
    let facets = z.facets().unwrap();
    let hover = [0.0, 0.0, weight, 0.0, 0.0, 0.0];
    let section = section2(&z, &facets, &hover, [3, 4]).unwrap();
    let angles: Vec<f64> = (0..=120).map(|i| 3.0 * f64::from(i)).collect();
    let ring: Vec<Vector6<f64>> = angles
        .iter()
        .map(|deg| {
            let th = deg.to_radians();
            let dir = [0.0, 0.0, 0.0, th.cos(), th.sin(), 0.0];
            let t = z.ray_from_facets(&facets, &hover, &dir).unwrap().unwrap();
            Vector6::new(
                0.0,
                0.0,
                weight,
                1.5 * t * th.cos(),
                1.5 * t * th.sin(),
                0.0,
            )
        })
        .collect();
    let mut extent = ring
        .iter()
        .map(|w| w[3].abs().max(w[4].abs()))
        .fold(0.0, f64::max);
    let p = AllocationProblem::new(e.clone(), &Weights::default()).unwrap();
    let mut outline: Vec<(f64, f64)> = section.vertices.iter().map(|v| (v[0], v[1])).collect();
    outline.push(outline[0]);
    let grey = RGBColor(170, 170, 170);
    let mut torque = Panel::new(format!(
        "realised torque for a desired torque 1.5× the section's boundary, f = (0, 0, {weight:.1} N)"
    ))
    .mark(Mark::rule(Axis::X, 0.0, grey))
    .mark(Mark::rule(Axis::Y, 0.0, grey))
    .mark(Mark::Fill {
        points: outline.clone(),
        color: color(0),
        opacity: 0.15,
    })
    .mark(Mark::line(outline, color(0)).label("attainable at f = (0, 0, m g), τ_z = 0"))
    .mark(Mark::dashed(ring.iter().map(|w| (w[3], w[4])).collect(), grey).label("desired"));
    let mut thrust = Panel::new("realised thrust for the same desired wrenches")
        .mark(Mark::rule(Axis::Y, weight, grey))
        .mark(Mark::dashed(vec![(0.0, weight), (360.0, weight)], grey).label("desired (m g)"));
    for (i, (label, method, width)) in [
        ("active set (QP optimum)", Method::ActiveSet, 6),
        ("clipped pseudo-inverse", Method::PseudoInverse, 2),
        (
            "redistributed pseudo-inverse",
            Method::RedistributedPseudoInverse,
            4,
        ),
        ("direct (about the box centre)", Method::Direct, 2),
        ("fixed point, 100 iterations", Method::FixedPoint, 1),
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = method.build(p.clone()).unwrap();
        let realised: Vec<Vector6<f64>> = ring
            .iter()
            .map(|w| s.allocate(w).unwrap().realised)
            .collect();
        extent = realised
            .iter()
            .map(|q| q[3].abs().max(q[4].abs()))
            .fold(extent, f64::max);
        let points = realised.iter().map(|q| (q[3], q[4])).collect();
        torque = torque.mark(Mark::line(points, color(i + 1)).width(width).label(label));
        let points = angles
            .iter()
            .zip(&realised)
            .map(|(a, q)| (*a, q[2]))
            .collect();
        thrust = thrust.mark(Mark::line(points, color(i + 1)).width(width).label(label));
    }
    let half = 1.05 * extent;
    torque = torque
        .x_axis("roll torque τ_x [N m]", (-half, half))
        .y_axis("pitch torque τ_y [N m]", (-half, half));
    thrust = thrust
        .x_axis(
            "direction of the desired torque, atan2(τ_y, τ_x) [deg]",
            (0.0, 360.0),
        )
        .y_axis_desc("realised thrust f_z [N]");
    svg(
        (1500, 750),
        Some("hexarotor, default weights: what each method realises outside the attainable set"),
        (1, 2),
        &[torque, thrust],
    )
    .unwrap()
}

/// The fixed point's relative gap `(J − J*)/J*` against the iterations, from the box centre, on
/// the 12-thruster tug for three `ε` and on the hexarotor, for a wrench inside the set (halfway
/// from the centre to a vertex; outside, both converge in a few dozen iterations).
fn gap_figure() -> String {
    use cotransport_plot::{Mark, Panel, color, svg};
    let mut panel = Panel::new(
        "fixed point from the box centre, a wrench halfway to a vertex: gap to the QP optimum",
    );
    for (k, (name, log_eps)) in [
        ("space-tug-12", -2),
        ("space-tug-12", -4),
        ("space-tug-12", -6),
        ("hexarotor", -6),
    ]
    .into_iter()
    .enumerate()
    {
        let e = presets::by_name(name).unwrap().effectiveness().unwrap();
        let n = Vector6::new(0.3, -0.2, 0.5, 0.6, -0.4, 0.3).normalize();
        let vertex = DVector::from_fn(e.len(), |j, _| {
            if n.dot(&e.matrix.column(j)) > 0.0 {
                e.upper[j]
            } else {
                e.lower[j]
            }
        });
        let centre = e.wrench(&((&e.lower + &e.upper) * 0.5));
        let c = Case {
            effectiveness: e.clone(),
            weights: Weights {
                regularization: 10f64.powi(log_eps),
                ..Weights::default()
            },
            wrench: centre + (e.wrench(&vertex) - centre) * 0.5,
        };
        let p = problem(&c);
        let best = objective(
            &c,
            &ActiveSet::new(p.clone())
                .unwrap()
                .allocate(&c.wrench)
                .unwrap()
                .commands,
        );
        let mut fxp = FixedPoint::new(p).unwrap();
        let mut points = Vec::new();
        let mut done = 0u32;
        for i in 0..=70 {
            let target = 10f64.powf(f64::from(i) / 10.0).round() as u32;
            fxp.iterations = target - done;
            let u = fxp.allocate(&c.wrench).unwrap().commands;
            done = target;
            let gap = ((objective(&c, &u) - best) / best).max(1e-16);
            points.push((f64::from(done).log10(), gap.log10()));
        }
        panel = panel.mark(Mark::line(points, color(k)).label(format!("{name}, ε = 1e{log_eps}")));
    }
    panel = panel
        .x_axis("log₁₀ iterations", (0.0, 7.0))
        .y_axis("log₁₀ (J − J*) / J*", (-16.5, 1.0));
    svg((800, 600), None, (1, 1), &[panel]).unwrap()
}

/// The figures of docs/allocation.md's "The classic methods" are what this code draws:
/// `COTRANSPORT_BLESS=1` rewrites them.
#[test]
fn figures_are_current() {
    for (path, fresh) in [(SECTION_SVG, section_figure()), (GAP_SVG, gap_figure())] {
        let current = std::fs::read_to_string(path).unwrap_or_default();
        if current != fresh {
            if std::env::var_os("COTRANSPORT_BLESS").is_some() {
                std::fs::write(path, fresh).unwrap();
            } else {
                panic!(
                    "{path} is stale: regenerate it with COTRANSPORT_BLESS=1 cargo test -p \
                     cotransport-alloc --test integration classic_methods::figures"
                );
            }
        }
    }
}
