//! The team oracle (docs/model.md §8) says a total wrench is out of the team's reach exactly when no
//! split over the living actuators realises it, checked against an exact reference independent
//! of its solver: the facets of the team's attainable set.
//!
//! The attainable set about `P_s` is the zonotope `Z = c + Σ_j [−1, 1] g_j` of the lifted
//! actuator columns (`g_j` = half a column's range). Every facet is spanned by five generators;
//! its unit normal `n` is the generalized cross product of the five, and `w ∈ Z` iff
//! `|nᵀ(w − c)| ≤ Σ_j |nᵀ g_j|` for every such `n`. The largest violation over the facets is a
//! lower bound on the distance from `w` to `Z` (and the distance itself when the nearest point
//! lies inside a facet); inside, the smallest slack is the distance to the boundary. Teams of
//! two real vehicles (12–18 columns, up to 8568 facets) with random mounts are drawn, with
//! demands on a facet (moved out by a known distance, or in), inside, and far out.

use cotransport::alloc::presets;
use cotransport::alloc::saturation::REALISED_RTOL;
use cotransport::model::Gravity;
use cotransport::model::strategies::{cases, rotation, vector3};
use cotransport::sim::mission::Mission;
use cotransport::sim::oracle::{
    HOVER_MARGIN_HALVINGS, HOVER_MARGIN_MAX, ORACLE_REGULARIZATION, REFERENCE_STEP, TeamAllocation,
    TeamVehicle, along_reference, hover, hover_margin, hover_split, single_loss_margins,
};
use cotransport::sim::report::summarise;
use cotransport::sim::scenario::ReferenceSpec;

use crate::common::with_payload_mass;
use cotransport::sim::{Mount, Scenario};
use nalgebra::{DMatrix, DVector, Matrix5, Matrix6xX, Vector6};
use proptest::prelude::*;

/// A team's lifted columns and bounds, as the oracle sees them.
#[derive(Debug, Clone)]
struct Team {
    matrices: Vec<Matrix6xX<f64>>,
    bounds: Vec<(DVector<f64>, DVector<f64>)>,
    mounts: Vec<Mount>,
}

impl Team {
    fn vehicles(&self) -> Vec<TeamVehicle<'_>> {
        self.matrices
            .iter()
            .zip(&self.bounds)
            .zip(&self.mounts)
            .map(|((m, (lo, hi)), mount)| TeamVehicle {
                matrix: m,
                mount: *mount,
                lower: lo,
                upper: hi,
                fixed: vec![None; m.ncols()],
                alive: true,
            })
            .collect()
    }

    /// The lifted 6×N matrix and the stacked bounds.
    fn stacked(&self) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let mut cols = Vec::new();
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for ((m, (l, h)), mount) in self.matrices.iter().zip(&self.bounds).zip(&self.mounts) {
            for (j, c) in m.column_iter().enumerate() {
                cols.push(mount.lift(&c.into_owned()));
                lo.push(l[j]);
                hi.push(h[j]);
            }
        }
        let a = DMatrix::from_fn(6, cols.len(), |r, c| cols[c][r]);
        (a, DVector::from_vec(lo), DVector::from_vec(hi))
    }
}

fn team() -> impl Strategy<Value = Team> {
    let names = prop_oneof![
        Just("hexarotor"),
        Just("hexarotor-wide"),
        Just("space-tug"),
        Just("space-tug-12")
    ];
    proptest::collection::vec((names, vector3(1.5), rotation()), 2).prop_map(|picks| {
        let mut t = Team {
            matrices: Vec::new(),
            bounds: Vec::new(),
            mounts: Vec::new(),
        };
        for (name, centre, r) in picks {
            let e = presets::by_name(name)
                .and_then(|v| v.effectiveness())
                .expect("a preset");
            t.matrices.push(e.matrix.clone());
            t.bounds.push((e.lower.clone(), e.upper.clone()));
            t.mounts.push(Mount {
                centre,
                rotation: r,
            });
        }
        t
    })
}

/// The unit normal of the hyperplane spanned by five columns, or `None` if they are dependent.
fn normal(g: &DMatrix<f64>, cols: &[usize]) -> Option<Vector6<f64>> {
    let mut n = Vector6::zeros();
    for r in 0..6 {
        let minor = Matrix5::from_fn(|i, j| g[(if i < r { i } else { i + 1 }, cols[j])]);
        n[r] = if r % 2 == 0 { 1.0 } else { -1.0 } * minor.determinant();
    }
    let scale: f64 = cols.iter().map(|&j| g.column(j).norm()).product();
    (n.norm() > 1e-9 * scale).then(|| n / n.norm())
}

/// Every 5-subset of `0..n`.
fn subsets(n: usize) -> Vec<[usize; 5]> {
    let mut out = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            for c in b + 1..n {
                for d in c + 1..n {
                    for e in d + 1..n {
                        out.push([a, b, c, d, e]);
                    }
                }
            }
        }
    }
    out
}

/// The largest facet violation `max_n |nᵀ(w − c)| − Σ_j |nᵀ g_j|` (N and N m): > 0 outside
/// (a lower bound on the distance to the set), ≤ 0 inside (minus the distance to the boundary).
fn facet_violation(
    a: &DMatrix<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
    w: &Vector6<f64>,
) -> f64 {
    let n = a.ncols();
    let g = DMatrix::from_fn(6, n, |r, c| a[(r, c)] * 0.5 * (hi[c] - lo[c]));
    let centre = a * ((lo + hi) * 0.5);
    let d = w - Vector6::from_column_slice(centre.as_slice());
    subsets(n)
        .iter()
        .filter_map(|s| normal(&g, s))
        .map(|nrm| {
            let support: f64 = (0..n)
                .map(|j| nrm.dot(&g.column(j).into_owned()).abs())
                .sum();
            nrm.dot(&d).abs() - support
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[derive(Debug, Clone, Copy)]
enum Spot {
    /// On the facet of generators `cols` (chosen by index into the subsets), moved by `δ` of
    /// the set's size along its outward normal.
    Facet(usize, f64),
    /// `A u` for `u` drawn in the box.
    Inside,
    /// Far out along a random direction.
    Far,
}

fn spot() -> impl Strategy<Value = Spot> {
    prop_oneof![
        3 => (any::<usize>(), prop_oneof![Just(1e-2), Just(1e-3), Just(-1e-3), Just(-1e-2), Just(0.0)])
            .prop_map(|(k, d)| Spot::Facet(k, d)),
        1 => Just(Spot::Inside),
        1 => Just(Spot::Far),
    ]
}

proptest! {
    #![proptest_config(cases(300))]

    /// The oracle's verdict and least residual agree with the facets of the attainable set.
    #[test]
    fn oracle_agrees_with_the_attainable_sets_facets(
        t in team(), where_ in spot(), u in proptest::collection::vec(0.0..=1.0f64, 24),
        dir in proptest::collection::vec(-1.0..1.0f64, 6),
    ) {
        let (a, lo, hi) = t.stacked();
        let n = a.ncols();
        let size: f64 = (0..n).map(|j| a.column(j).norm() * (hi[j] - lo[j])).sum();
        let inside = DVector::from_fn(n, |j, _| lo[j] + (hi[j] - lo[j]) * u[j % u.len()]);
        let (w, known) = match where_ {
            Spot::Facet(k, delta) => {
                let all = subsets(n);
                let cols = all[k % all.len()];
                let Some(nrm) = normal(&a, &cols) else { return Ok(()) };
                let mut v = inside.clone();
                for j in 0..n {
                    if !cols.contains(&j) {
                        v[j] = if nrm.dot(&a.column(j).into_owned()) > 0.0 { hi[j] } else { lo[j] };
                    }
                }
                let w = Vector6::from_column_slice((&a * &v).as_slice()) + nrm * (delta * size);
                (w, (delta >= 0.0).then_some(delta * size))
            }
            Spot::Inside => (Vector6::from_column_slice((&a * &inside).as_slice()), Some(0.0)),
            Spot::Far => {
                let d = Vector6::from_column_slice(&dir);
                (d * (5.0 * size / d.norm().max(1e-3)), None)
            }
        };
        let mut oracle = TeamAllocation::oracle(&t.vehicles()).unwrap();
        let check = oracle.check(&w);
        let residual = check.residual.norm();
        let violation = facet_violation(&a, &lo, &hi, &w);
        let scale = w.norm().max(1.0);
        // The least residual is at least the facets' lower bound, and equals a known distance.
        prop_assert!(residual >= violation - 1e-9 * size, "residual {residual} below the facet bound {violation}");
        if let Some(d) = known {
            prop_assert!((residual - d).abs() <= 1e-6 * size + 1e-9 * scale,
                "residual {residual} against the known distance {d}");
        }
        // Clear cases: the verdict follows the facets.
        if violation > 2.0 * REALISED_RTOL * scale {
            prop_assert!(check.short, "outside by {violation} N but not short (shortfall {})", check.shortfall);
        }
        if violation < -1e-6 * size {
            prop_assert!(!check.short, "inside by {} N but short (shortfall {})", -violation, check.shortfall);
            // The regularization's bound: ‖r‖² + ε‖t − ½‖² ≤ 0 + ε N / 4 (t normalised).
            let bound = 0.5 * (ORACLE_REGULARIZATION * n as f64).sqrt() + 1e-9 * size;
            prop_assert!(residual <= bound, "inside, yet residual {residual} > {bound}");
        }
    }
}

/// The factors `λ` with `λ h` in the attainable set, from its facets: each facet's
/// `|nᵀ(λ h − c)| ≤ Σ_j |nᵀ g_j|` bounds `λ` on both sides; `[lo, hi]` is their intersection
/// (empty if `lo > hi`).
fn facet_factors(
    a: &DMatrix<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
    h: &Vector6<f64>,
) -> [f64; 2] {
    let n = a.ncols();
    let g = DMatrix::from_fn(6, n, |r, c| a[(r, c)] * 0.5 * (hi[c] - lo[c]));
    let centre = Vector6::from_column_slice((a * ((lo + hi) * 0.5)).as_slice());
    let mut range = [f64::NEG_INFINITY, f64::INFINITY];
    for nrm in subsets(n).iter().filter_map(|s| normal(&g, s)) {
        let support: f64 = (0..n)
            .map(|j| nrm.dot(&g.column(j).into_owned()).abs())
            .sum();
        let (along, at) = (nrm.dot(h), nrm.dot(&centre));
        if along.abs() <= 1e-12 * h.norm() {
            continue;
        }
        let (x, y) = ((at - support) / along, (at + support) / along);
        range[0] = range[0].max(x.min(y));
        range[1] = range[1].min(x.max(y));
    }
    range
}

/// The bracket [`TeamAllocation::largest_factor`] ends within: its halvings' width, and the
/// oracle's tolerance on "realised" ([`REALISED_RTOL`] and the regularization's pull).
fn factor_tolerance(lambda: f64) -> f64 {
    (HOVER_MARGIN_MAX - 1.0) / 2f64.powi(HOVER_MARGIN_HALVINGS as i32) + 2e-4 * lambda
}

/// Checks `oracle`'s largest factor on `h` against the facets of `t`'s attainable set.
fn check_factor(
    oracle: &mut TeamAllocation,
    t: &Team,
    h: &Vector6<f64>,
) -> Result<(), TestCaseError> {
    let (a, lo, hi) = t.stacked();
    let [low, high] = facet_factors(&a, &lo, &hi, h);
    let got = oracle.largest_factor(h);
    let tol = factor_tolerance(high);
    if low > 1.0 + tol || high < 1.0 - tol {
        prop_assert!(
            got.is_none(),
            "facets [{low}, {high}] leave out 1, oracle {got:?}"
        );
    } else if low < 1.0 - tol && high > 1.0 + tol {
        let got =
            got.ok_or_else(|| TestCaseError::fail(format!("facets [{low}, {high}], oracle none")))?;
        let want = high.min(HOVER_MARGIN_MAX);
        prop_assert!(
            (got - want).abs() <= factor_tolerance(want),
            "oracle {got}, facets {want}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(48))]

    /// The largest factor on a wrench the team realises is the facets' largest factor, for
    /// demands scaled so that the facets' factor is `target` (up to past the cap).
    #[test]
    fn largest_factor_agrees_with_the_attainable_sets_facets(
        t in team(), u in proptest::collection::vec(0.0..=1.0f64, 24), target in 1.02..20.0f64,
    ) {
        let (a, lo, hi) = t.stacked();
        let n = a.ncols();
        let inside = DVector::from_fn(n, |j, _| lo[j] + (hi[j] - lo[j]) * u[j % u.len()]);
        let w = Vector6::from_column_slice((&a * &inside).as_slice());
        let [_, high] = facet_factors(&a, &lo, &hi, &w);
        prop_assume!(high.is_finite() && high > 0.0);
        let h = w * (high / target);
        check_factor(&mut TeamAllocation::oracle(&t.vehicles()).unwrap(), &t, &h)?;
    }
}

/// The factor check can fail: an oracle that lost one of the pair's vehicles gives a smaller
/// factor on the pair's mid-range wrench at half size than the pair's facets allow.
#[test]
fn a_factor_from_a_team_missing_a_vehicle_is_caught() {
    let e = presets::by_name("hexarotor")
        .and_then(|v| v.effectiveness())
        .unwrap();
    let mount = |x: f64| Mount {
        centre: nalgebra::Vector3::new(x, 0.0, 0.0),
        rotation: nalgebra::Rotation3::identity(),
    };
    let t = Team {
        matrices: vec![e.matrix.clone(), e.matrix.clone()],
        bounds: vec![(e.lower.clone(), e.upper.clone()); 2],
        mounts: vec![mount(1.0), mount(-1.0)],
    };
    let (a, lo, hi) = t.stacked();
    let h = Vector6::from_column_slice((&a * ((&lo + &hi) * 0.5)).as_slice()) * 0.5;
    check_factor(&mut TeamAllocation::oracle(&t.vehicles()).unwrap(), &t, &h).unwrap();
    let mut vehicles = t.vehicles();
    vehicles[1].alive = false;
    let broken = check_factor(&mut TeamAllocation::oracle(&vehicles).unwrap(), &t, &h);
    assert!(
        broken.is_err(),
        "one vehicle's factor passed for the pair's"
    );
}

/// The hover margin of the default mission is the gravity factor at which the hover test turns:
/// the team holds the composite at `λ g` and not beyond (the hover wrench is linear in `g`);
/// the agent loss lowers it below the whole team's; zero gravity has none, and a payload
/// the team cannot hold has none.
#[test]
fn the_hover_margin_is_where_the_hover_test_turns() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let with_gravity = |s: &Scenario, g: f64| {
        let mut s = s.clone();
        s.gravity = Gravity(g);
        s
    };
    let lambda = hover_margin(&s)
        .unwrap()
        .expect("the default team holds its panel");
    assert!(lambda > 1.0 && lambda < HOVER_MARGIN_MAX, "{lambda}");
    let tol = factor_tolerance(lambda);
    assert!(
        hover(&with_gravity(&s, 9.81 * lambda)).unwrap().carriable,
        "{lambda}"
    );
    assert!(
        !hover(&with_gravity(&s, 9.81 * (lambda + 2.0 * tol)))
            .unwrap()
            .carriable,
        "{lambda}"
    );
    let mut whole = s.clone();
    whole.events.clear();
    let whole = hover_margin(&whole).unwrap().unwrap();
    assert!(
        whole > lambda + tol,
        "the loss must lower it: {whole} against {lambda}"
    );
    assert_eq!(hover_margin(&with_gravity(&s, 0.0)).unwrap(), None);
    assert_eq!(hover_margin(&with_payload_mass(&s, 500.0)).unwrap(), None);
}

/// The oracle's hover split: lifted to `P_s`, the vehicles' forces and local torques sum to the
/// hover wrench of `hover` (one agent mounted tilted, so the mount's rotation counts), a lost
/// agent gives nothing, every command lies in its range; none in zero gravity or where no split
/// holds the composite, and an agent the team lacks is refused by name.
#[test]
fn the_hover_split_sums_to_the_hover_wrench() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    let mut tilted = presets::hexarotor();
    tilted.mounting = nalgebra::Rotation3::from_euler_angles(0.2, -0.1, 0.7);
    s.vehicles.insert("tilted".into(), tilted);
    s.agents[1].vehicle = "tilted".into();
    s.events.clear();
    let demand = Vector6::from_column_slice(&hover(&s).unwrap().demand);
    let team = s.team().unwrap();
    for lost in [None, Some(0), Some(1)] {
        let split = hover_split(&s, lost)
            .unwrap()
            .expect("the team holds its panel");
        let mut sum = Vector6::zeros();
        for (part, (_, mount)) in split.iter().zip(&team) {
            let (f, t) = (
                nalgebra::Vector3::from(part.force),
                nalgebra::Vector3::from(part.torque),
            );
            // Back to the vehicle frame, then lifted as the plant lifts a vehicle's wrench.
            let (fv, tv) = (mount.rotation.inverse() * f, mount.rotation.inverse() * t);
            sum += mount.lift(&Vector6::new(fv.x, fv.y, fv.z, tv.x, tv.y, tv.z));
            assert_eq!(part.alive, Some(part.agent) != lost, "{part:?}");
            if !part.alive {
                assert_eq!((f.norm(), t.norm(), part.command_fraction), (0.0, 0.0, 0.0));
            }
            assert!(
                (0.0..=1.0 + 1e-12).contains(&part.command_fraction),
                "{part:?}"
            );
        }
        assert!(
            (sum - demand).norm() <= 1e-6 * demand.norm(),
            "lost {lost:?}: {sum} against {demand}"
        );
    }
    let mut zero = s.clone();
    zero.gravity = Gravity(0.0);
    assert_eq!(hover_split(&zero, None).unwrap(), None);
    assert_eq!(
        hover_split(&with_payload_mass(&s, 500.0), None).unwrap(),
        None
    );
    assert_eq!(
        hover_split(&s, Some(4)).unwrap_err().to_string(),
        "lost: no agent 4 (the team has 4)"
    );
}

/// A mission's summary carries the hover load of its weakest phase, `1/λ` for the scenario's
/// hover margin (after the scheduled loss on the default mission, above the whole team's), and
/// none with the oracle off or in zero gravity.
#[test]
fn the_summary_reports_the_hover_load_of_the_weakest_phase() {
    // Short missions, the default's loss moved into them.
    let load = |s: &Scenario| {
        let out = Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap();
        summarise(s, "rigid", &out).hover_load
    };
    let short = |name: &str| {
        let mut s = Scenario::builtin(name).unwrap();
        s.duration = 0.05;
        for e in &mut s.events {
            e.at = 0.02;
        }
        s
    };
    let s = short("paper-hexarotor");
    let after_loss = load(&s).expect("the default team holds its panel");
    assert_eq!(after_loss, 1.0 / hover_margin(&s).unwrap().unwrap());
    let mut whole = s.clone();
    whole.events.clear();
    let whole = load(&whole).unwrap();
    assert!(whole < after_loss, "{whole} against {after_loss}");
    let mut off = s.clone();
    off.analysis.oracle = false;
    assert_eq!(load(&off), None);
    assert_eq!(load(&short("paper-tug")), None);
}

/// The margins after each single loss: none exceeds the whole team's (losing actuators shrinks
/// the attainable set, and the lost vehicle's mass stays on), the one for the scheduled loss is
/// the scheduled mission's hover margin, and the worst is their least.
#[test]
fn single_loss_margins_are_below_the_whole_teams_and_match_the_scheduled_loss() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let m = single_loss_margins(&s)
        .unwrap()
        .expect("the default team holds its panel");
    let mut whole = s.clone();
    whole.events.clear();
    assert_eq!(Some(m.whole), hover_margin(&whole).unwrap());
    assert_eq!(m.after_loss.len(), s.agents.len());
    for after in &m.after_loss {
        let after = after.expect("the default team survives any single loss");
        assert!(
            after <= m.whole + factor_tolerance(m.whole),
            "{after} > {}",
            m.whole
        );
    }
    let Some(cotransport::sim::EventKind::AgentLoss { agent }) = s.events.first().map(|e| e.kind)
    else {
        panic!("the default mission loses an agent");
    };
    assert_eq!(m.after_loss[agent], hover_margin(&s).unwrap());
    let (worst, margin) = m.worst().unwrap();
    let least = m
        .after_loss
        .iter()
        .map(|l| l.unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(margin, Some(least));
    assert_eq!(m.after_loss[worst], Some(least));
    let mut space = s.clone();
    space.gravity = Gravity(0.0);
    assert_eq!(single_loss_margins(&space).unwrap(), None);
}

/// The facet reference can fail: an oracle that lost one vehicle's columns says a demand on the
/// whole team's facet is short where the facets say it is inside.
#[test]
fn a_team_missing_a_vehicle_is_caught_by_the_facets() {
    let t = {
        let e = presets::by_name("hexarotor")
            .and_then(|v| v.effectiveness())
            .unwrap();
        Team {
            matrices: vec![e.matrix.clone(), e.matrix.clone()],
            bounds: vec![(e.lower.clone(), e.upper.clone()); 2],
            mounts: vec![
                Mount {
                    centre: nalgebra::Vector3::new(1.0, 0.0, 0.0),
                    rotation: nalgebra::Rotation3::identity(),
                },
                Mount {
                    centre: nalgebra::Vector3::new(-1.0, 0.0, 0.0),
                    rotation: nalgebra::Rotation3::identity(),
                },
            ],
        }
    };
    let (a, lo, hi) = t.stacked();
    // Hover of a load both must lift: inside the pair's set, beyond either one's.
    let w = Vector6::from_column_slice((&a * ((&lo + &hi) * 0.5)).as_slice());
    assert!(facet_violation(&a, &lo, &hi, &w) < 0.0);
    let mut vehicles = t.vehicles();
    vehicles[1].alive = false;
    let mut broken = TeamAllocation::oracle(&vehicles).unwrap();
    assert!(
        broken.check(&w).short,
        "one vehicle cannot give the pair's mid-range wrench"
    );
    assert!(
        !TeamAllocation::oracle(&t.vehicles())
            .unwrap()
            .check(&w)
            .short
    );
}

/// The hover test: the default mission's team can carry its panel; the same team cannot carry
/// a 500 kg one, and the test says by how much.
#[test]
fn the_hover_test_tells_a_carriable_payload_from_one_that_is_not() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let h = hover(&s).unwrap();
    assert!(h.carriable, "{h:?}");
    let weight = 9.81 * 37.0;
    assert!((h.demand[2] - weight).abs() <= 1e-9 * weight, "{h:?}");
    let h = hover(&with_payload_mass(&s, 500.0)).unwrap();
    assert!(!h.carriable && h.shortfall > 0.1, "{h:?}");
}

/// The reference test on a hold reference is the hover test at every instant: the same demand,
/// the same survivors after the loss, the same least shortfall; on the 500 kg payload both say
/// no (the hover test stops at the whole team's shortfall, the reference test goes on to the
/// survivors' larger one).
#[test]
fn the_reference_test_on_a_hold_is_the_hover_test() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.reference = ReferenceSpec::Hold {
        position: [0.0; 3],
        attitude: [0.0, 0.0, 0.3],
    };
    for payload in [37.0_f64, 500.0] {
        let s = with_payload_mass(&s, payload);
        let h = hover(&s).unwrap();
        let r = along_reference(&s, REFERENCE_STEP).unwrap();
        assert_eq!(r.carriable, h.carriable, "{h:?} {r:?}");
        if h.carriable {
            assert!((r.shortfall - h.shortfall).abs() <= 1e-9, "{h:?} {r:?}");
        } else {
            assert!(r.shortfall >= h.shortfall, "{h:?} {r:?}");
        }
        for (a, b) in r.worst_demand.iter().zip(&h.demand) {
            assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{h:?} {r:?}");
        }
    }
}

/// A path too fast for the team, checked against closed forms the oracle does not use. At a
/// constant attitude the force the composite needs on the path is `m (p̈_d − g)`, and no split
/// can give more force than `Σ_j |f_j|max` (the sum of the rotors' largest thrusts), so
/// `‖r‖ ≥ m |p̈_d − g| − Σ_j |f_j|max`. The default mission's path is within reach; the same
/// path at 2.5× its frequencies (beyond the rotors' tilt) and at 16× (beyond their sum) passes
/// the hover test and is refused by the reference test, whose worst demand is the closed form's
/// and, at 16×, whose shortfall is at least the bound's.
#[test]
fn the_reference_test_refuses_a_path_faster_than_the_team_can_push() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let r = along_reference(&s, REFERENCE_STEP).unwrap();
    assert!(r.carriable, "{r:?}");
    assert_eq!(r.samples, 601);
    // The largest force any split gives.
    let largest: f64 = s
        .team()
        .unwrap()
        .iter()
        .map(|(v, _)| {
            let e = v.effectiveness().unwrap();
            (0..e.len())
                .map(|j| {
                    let f = e.matrix.fixed_view::<3, 1>(0, j).norm();
                    f * e.upper[j].abs().max(e.lower[j].abs())
                })
                .sum::<f64>()
        })
        .sum();
    for factor in [2.5, 16.0] {
        let mut fast = s.clone();
        let ReferenceSpec::Lissajous {
            amplitude,
            frequency,
            ..
        } = &mut fast.reference
        else {
            panic!("the default mission flies a Lissajous path");
        };
        *frequency = frequency.map(|w| factor * w);
        let (a, w) = (*amplitude, *frequency);
        assert!(hover(&fast).unwrap().carriable);
        let r = along_reference(&fast, REFERENCE_STEP).unwrap();
        assert!(!r.carriable, "{factor}: {r:?}");
        // The force at the worst instant: p_d = (A_x sin ω_x t, A_y cos ω_y t, z₀), R_d = I.
        let t = r.worst_at;
        let mass: f64 = 37.0;
        let accel = nalgebra::Vector3::new(
            -a[0] * w[0] * w[0] * (w[0] * t).sin(),
            -a[1] * w[1] * w[1] * (w[1] * t).cos(),
            9.81,
        );
        let force = accel * mass;
        for k in 0..3 {
            assert!(
                (r.worst_demand[k] - force[k]).abs() <= 1e-9 * force.norm(),
                "{factor}, {k}: {r:?} against {force:?}"
            );
        }
        let demand = Vector6::from_column_slice(&r.worst_demand);
        let bound = (force.norm() - largest) / demand.norm();
        if factor > 10.0 {
            assert!(bound > 0.0, "the path must outrun the closed form: {bound}");
            assert!(r.shortfall >= bound * (1.0 - 1e-9), "{r:?} below {bound}");
        }
    }
}

/// The survivors meet the reference after a loss, not the whole team: on a payload four
/// hexarotors can carry and three cannot, the reference test refuses the mission, and every
/// sample before the loss is within reach (the same mission cut short of the loss passes); the
/// same mission without the loss passes.
#[test]
fn the_reference_test_counts_only_the_living_after_a_loss() {
    let base = Scenario::builtin("paper-hexarotor").unwrap();
    let mut mass = 37.0_f64;
    while hover(&with_payload_mass(&base, mass)).unwrap().carriable {
        mass += 2.0;
    }
    let s = with_payload_mass(&base, mass);
    let at = hover(&s)
        .unwrap()
        .short_after
        .expect("the survivors cannot, the team can");
    let r = along_reference(&s, REFERENCE_STEP).unwrap();
    assert!(
        !r.carriable && r.worst_at >= at,
        "{r:?} against the loss at {at} s"
    );
    let mut before = s.clone();
    before.duration = at - 1e-3;
    let b = along_reference(&before, REFERENCE_STEP).unwrap();
    assert!(b.carriable, "{b:?}");
    let mut whole = s.clone();
    whole.events.clear();
    let w = along_reference(&whole, REFERENCE_STEP).unwrap();
    assert!(w.carriable, "{w:?}");
}

/// A swinging reference (the attitude and angular velocity change, so `R_dᵀ` and the Coriolis
/// term matter): the worst demand equals the direct Newton–Euler equations of the composite,
/// built here from its parts, at the reference's pose, twist and acceleration then; and the
/// test samples the duration itself, not only multiples of the step.
#[test]
fn the_reference_tests_demand_is_newton_euler_on_a_swinging_reference() {
    use cotransport::model::dynamics::{RigidBody, angular, linear, stack};
    use cotransport::model::{Composite, Part, Placement};
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.reference = ReferenceSpec::SwingingLissajous {
        amplitude: [1.0, 1.0],
        frequency: [0.5, 0.5],
        height: 0.0,
        attitude: [0.0; 3],
        swing_axis: [0.6, 0.8, 0.0],
        swing_amplitude: 0.6,
        swing_frequency: 2.0,
    };
    s.duration = 7.33;
    let r = along_reference(&s, REFERENCE_STEP).unwrap();
    assert_eq!(r.samples, 148, "0, 0.05, …, 7.30 and 7.33");
    let mut c = Composite::new(s.payload);
    for (i, (v, m)) in s.team().unwrap().iter().enumerate() {
        c.attach(Part {
            name: format!("{i}"),
            params: v.body,
            placement: Placement {
                position: m.centre,
                rotation: m.rotation,
            },
        });
    }
    let body = RigidBody::new(&c.params().unwrap(), s.gravity);
    let q = s.trajectory().unwrap().reference(r.worst_at);
    assert!(q.angular_velocity.norm() > 0.1 || q.angular_acceleration.norm() > 0.1);
    let world = body.newton_euler(
        &q.rotation,
        &stack(&q.velocity, &q.angular_velocity),
        &stack(&q.acceleration, &q.angular_acceleration),
    );
    let expected = stack(
        &(q.rotation.inverse() * linear(&world)),
        &(q.rotation.inverse() * angular(&world)),
    );
    let got = Vector6::from_column_slice(&r.worst_demand);
    assert!(
        (got - expected).norm() <= 1e-9 * expected.norm(),
        "{got} against {expected}"
    );
}

/// A payload-mass event changes the demand from its instant on: a payload the team carries,
/// made heavier than the team can hold at 20 s, is refused at or after 20 s.
#[test]
fn the_reference_test_follows_the_payloads_mass() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.events.clear();
    assert!(along_reference(&s, REFERENCE_STEP).unwrap().carriable);
    s.events.push(cotransport::sim::Event {
        at: 20.0,
        kind: cotransport::sim::EventKind::PayloadMass { mass: 500.0 },
    });
    let r = along_reference(&s, REFERENCE_STEP).unwrap();
    assert!(!r.carriable && r.worst_at >= 20.0, "{r:?}");
    assert!(
        hover(&s).unwrap().carriable,
        "the hover test looks at the start only"
    );
}

/// A step that is not finite and positive, or that would take more than a million samples, is
/// refused in one line naming `step`.
#[test]
fn a_bad_reference_step_is_refused_naming_it() {
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    for step in [0.0, -0.05, f64::NAN, f64::INFINITY, 1e-6] {
        let e = along_reference(&s, step).unwrap_err().to_string();
        assert!(e.starts_with("step: ") && !e.contains('\n'), "{step}: {e}");
    }
    assert!(along_reference(&s, 1e-3).is_ok());
}
