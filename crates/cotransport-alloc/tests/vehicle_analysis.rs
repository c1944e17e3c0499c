//! A vehicle's attainable wrench set `{B u : u_min ≤ u ≤ u_max}` is the image of a box under a
//! linear map, a zonotope: its extreme points are images of the box's 2^k corners, its facets
//! are spanned by five independent columns of `B`, and any point of it is realised exactly by
//! some commands. The analyses of `cotransport_alloc::analysis` are checked here against what
//! does not depend on them: brute-force enumeration of the box's corners, the exact allocator
//! (a wrench just inside is realised, just outside is not), and each other (closed form for six
//! actuators, Clarabel linear programs for any number, exact formulas over the facets). The
//! checks are shown to fail on deliberately broken facet lists.

use cotransport_alloc::analysis::zonotope::FACET_RTOL;
use cotransport_alloc::analysis::{self, AnalysisError, Facet, Zonotope};
use cotransport_alloc::{
    ActiveSet, AllocationProblem, Allocator, Effectiveness, Vehicle, Weights, presets,
};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

use cotransport_model::strategies::cases;

/// Random fully actuated effectiveness: `k` in `ks` actuators, entries in [−1, 1], one-way
/// (lower bound 0) and two-way ranges.
fn effectiveness(ks: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Effectiveness> {
    ks.prop_flat_map(|k| {
        (
            proptest::collection::vec(-1.0..1.0f64, 6 * k),
            proptest::collection::vec((prop_oneof![Just(0.0), -2.0..0.0f64], 0.5..3.0f64), k),
        )
            .prop_filter_map("full rank", move |(b, ranges)| {
                let lower = DVector::from_iterator(k, ranges.iter().map(|r| r.0));
                let upper = DVector::from_iterator(k, ranges.iter().map(|r| r.0 + r.1));
                let e =
                    Effectiveness::new("random", Matrix6xX::from_column_slice(&b), lower, upper)
                        .ok()?;
                (e.condition < 1e4).then_some(e)
            })
    })
}

/// A direction in `R^d`, not too short.
fn direction(d: usize) -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-1.0..1.0f64, d).prop_filter("not too short", |v| {
        v.iter().map(|x| x * x).sum::<f64>() > 0.01
    })
}

/// The fully actuated presets.
fn preset_vehicles() -> Vec<Vehicle> {
    ["hexarotor", "hexarotor-wide", "space-tug", "space-tug-12"]
        .iter()
        .map(|n| presets::by_name(n).unwrap())
        .collect()
}

/// The images of the box's 2^k corners.
fn corners(z: &Zonotope) -> Vec<DVector<f64>> {
    let k = z.len();
    (0..1usize << k)
        .map(|mask| {
            let u = DVector::from_fn(k, |j, _| {
                if mask >> j & 1 == 1 {
                    z.upper[j]
                } else {
                    z.lower[j]
                }
            });
            &z.generators * u
        })
        .collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// The support value by brute force: the best corner.
fn brute_support(corners: &[DVector<f64>], n: &[f64]) -> f64 {
    corners
        .iter()
        .map(|v| dot(v.as_slice(), n))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Every corner lies inside every facet, and every facet is a true facet: the corners on it span
/// its hyperplane (`d` affinely independent ones).
fn check_facets(z: &Zonotope, facets: &[Facet]) -> Result<(), String> {
    let d = z.dim();
    let corners = corners(z);
    for (i, f) in facets.iter().enumerate() {
        let tol = FACET_RTOL * z.scale(&f.normal);
        let mut on = Vec::new();
        for v in &corners {
            let slack = f.slack(v.as_slice());
            if slack < -tol {
                return Err(format!(
                    "facet {i} (normal {:?}, offset {}) cuts off a corner by {:.3e}",
                    f.normal, f.offset, -slack
                ));
            }
            if slack <= tol {
                on.push(v);
            }
        }
        let spanned = if on.len() < d {
            on.len().saturating_sub(1)
        } else {
            let diffs = DMatrix::from_fn(d, on.len() - 1, |r, c| on[c + 1][r] - on[0][r]);
            let scale = diffs.amax().max(1e-300);
            diffs.svd(false, false).rank(1e-9 * scale)
        };
        if spanned < d - 1 {
            return Err(format!(
                "facet {i} (normal {:?}, offset {}) touches corners spanning only {spanned} of {} dimensions",
                f.normal,
                f.offset,
                d - 1
            ));
        }
    }
    Ok(())
}

/// Realised exactly by the exact allocator (tiny regularization, so that an attainable wrench
/// leaves no residual to speak of).
fn realised(e: &Effectiveness, w: &Vector6<f64>) -> bool {
    let weights = Weights {
        regularization: 1e-12,
        ..Weights::default()
    };
    let mut a = ActiveSet::new(AllocationProblem::new(e.clone(), &weights).unwrap()).unwrap();
    let r = a.allocate(w).unwrap().residual.norm();
    r <= 1e-9 * w.norm().max(1e-3)
}

/// The largest `t` with `origin + t d` realised, by bisection on [`realised`].
fn bisect(e: &Effectiveness, origin: &Vector6<f64>, d: &Vector6<f64>, hi: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, hi);
    assert!(realised(e, origin), "origin {origin:?} is not realised");
    assert!(!realised(e, &(origin + d * hi)), "upper end realised");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if realised(e, &(origin + d * mid)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn close(a: f64, b: f64, rtol: f64, scale: f64) -> bool {
    a.is_finite() && b.is_finite() && (a - b).abs() <= rtol * scale.max(a.abs()).max(b.abs())
}

proptest! {
    #![proptest_config(cases(256))]

    /// `h(n) = Σ max(n·b_j u_min, n·b_j u_max)` is the best corner in the direction, for the
    /// 6-D wrench set and the 3-D torque projection.
    #[test]
    fn support_value_equals_the_best_box_corner(
        e in effectiveness(6..=12), n6 in direction(6), n3 in direction(3)
    ) {
        let z = Zonotope::wrench_set(&e);
        let brute = brute_support(&corners(&z), &n6);
        prop_assert!(close(z.support(&n6), brute, 1e-12, z.scale(&n6)), "{} vs {brute}", z.support(&n6));
        let u = z.support_commands(&n6);
        prop_assert!(close(dot((&z.generators * u).as_slice(), &n6), brute, 1e-12, z.scale(&n6)));
        let t = Zonotope::torque_projection(&e);
        let brute = brute_support(&corners(&t), &n3);
        prop_assert!(close(t.support(&n3), brute, 1e-12, t.scale(&n3)));
    }
}

proptest! {
    #![proptest_config(cases(48))]

    /// The facet list holds every corner and each facet is touched by a full face of corners,
    /// in 6-D and for the 3-D torque projection.
    #[test]
    fn facets_hold_every_corner_and_each_is_a_full_face(e in effectiveness(6..=10)) {
        for z in [Zonotope::wrench_set(&e), Zonotope::torque_projection(&e)] {
            let facets = z.facets().unwrap();
            prop_assert!(!facets.is_empty());
            check_facets(&z, &facets).map_err(TestCaseError::fail)?;
        }
    }
}

#[test]
fn preset_facets_hold_every_corner_and_each_is_a_full_face() {
    for v in preset_vehicles() {
        let e = v.effectiveness().unwrap();
        for z in [Zonotope::wrench_set(&e), Zonotope::torque_projection(&e)] {
            let facets = z.facets().unwrap();
            check_facets(&z, &facets).unwrap_or_else(|m| panic!("{}: {m}", v.name));
        }
    }
}

/// The ray from the box's centre image (an interior point) through the facets must meet the
/// boundary where the linear program does: a facet missing from the list would let the facet
/// ray run past the boundary.
fn check_rays_agree(e: &Effectiveness, facets: &[Facet], d: &Vector6<f64>) -> Result<(), String> {
    let z = Zonotope::wrench_set(e);
    let centre = e.wrench(&((&e.lower + &e.upper) * 0.5));
    let by_facets = z
        .ray_from_facets(facets, centre.as_slice(), d.as_slice())
        .map_err(|e| e.to_string())?
        .ok_or("centre outside by facets")?;
    let by_lp = analysis::ray_lp(e, &centre, d)
        .map_err(|e| e.to_string())?
        .ok_or("centre outside by the LP")?;
    if !close(by_facets, by_lp, 1e-7, 0.0) {
        return Err(format!("facets {by_facets} vs LP {by_lp}"));
    }
    if e.len() == 6 {
        let closed = analysis::ray_closed_form(e, &centre, d)
            .map_err(|e| e.to_string())?
            .ok_or("centre outside by the closed form")?;
        if !close(closed, by_facets, 1e-9, 0.0) {
            return Err(format!("closed form {closed} vs facets {by_facets}"));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(128))]

    /// Facet ray casts, the linear program and (six actuators) the closed form agree.
    #[test]
    fn facet_ray_casts_agree_with_the_linear_program(e in effectiveness(6..=12), d in direction(6)) {
        let facets = Zonotope::wrench_set(&e).facets().unwrap();
        check_rays_agree(&e, &facets, &Vector6::from_column_slice(&d)).map_err(TestCaseError::fail)?;
    }

    /// The margin over the facets (offsets lowered as the box shrinks) equals the linear
    /// program's, inside and outside the set; commands realising it keep that fraction of every
    /// range.
    #[test]
    fn command_margin_equals_the_shrunk_box_over_facets(
        e in effectiveness(6..=12), t in proptest::collection::vec(-0.5..1.5f64, 12)
    ) {
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        let u = DVector::from_fn(e.len(), |j, _| e.lower[j] + t[j] * (e.upper[j] - e.lower[j]));
        let w = e.wrench(&u);
        let by_facets = z.margin_from_facets(&facets, w.as_slice());
        let best = analysis::hover::best_margin(&e, &w).unwrap();
        prop_assert!((best.margin - by_facets).abs() < 1e-7, "{} vs {by_facets}", best.margin);
        if best.margin >= 0.0 {
            let c = DVector::from_column_slice(&best.commands);
            let residual = (e.wrench(&c) - w).norm();
            prop_assert!(residual < 1e-7 * (1.0 + w.norm()), "residual {residual}");
            for j in 0..e.len() {
                let f = (c[j] - e.lower[j]) / (e.upper[j] - e.lower[j]);
                prop_assert!(f.min(1.0 - f) >= best.margin - 1e-7, "command {j}: {f}");
            }
            let mn = analysis::hover::minimum_norm_margin(&e, &w).unwrap();
            prop_assert!(mn.margin <= best.margin + 1e-9, "{} > {}", mn.margin, best.margin);
        }
    }
}

/// `tests/paper_sizing.rs`'s figures for the 0.9 m hexarotor (38.2 / 33.0 N m of roll / pitch
/// at 91 N, 53.8 / 46.6 N m at 121 N) by the closed form, the linear program and the facets,
/// and the exact allocator stops realising the torque just beyond them.
#[test]
fn hexarotor_roll_and_pitch_authority_by_three_methods() {
    let e = presets::hexarotor().effectiveness().unwrap();
    let facets = Zonotope::wrench_set(&e).facets().unwrap();
    let z = Zonotope::wrench_set(&e);
    for (f_z, roll, pitch) in [(91.0, 38.2, 33.0), (121.0, 53.8, 46.6)] {
        for (axis, expected) in [(Vector3::x(), roll), (Vector3::y(), pitch)] {
            let (origin, d) = analysis::authority::authority_ray(f_z, &axis).unwrap();
            let closed = analysis::ray_closed_form(&e, &origin, &d).unwrap().unwrap();
            let lp = analysis::ray_lp(&e, &origin, &d).unwrap().unwrap();
            let by_facets = z
                .ray_from_facets(&facets, origin.as_slice(), d.as_slice())
                .unwrap()
                .unwrap();
            assert!(
                (closed - expected).abs() < 0.05,
                "{f_z} N: {closed} vs {expected}"
            );
            assert!(close(lp, closed, 1e-7, 0.0), "LP {lp} vs {closed}");
            assert!(
                close(by_facets, closed, 1e-9, 0.0),
                "facets {by_facets} vs {closed}"
            );
            assert!(realised(&e, &(origin + d * (closed * 0.999))));
            assert!(!realised(&e, &(origin + d * (closed * 1.001))));
        }
    }
}

/// On the redundant tugs (9 and 12 actuators) the linear program's authority, at zero force
/// and at a small thrust, agrees with the facets and with bisection on the exact allocator.
#[test]
fn redundant_tug_authority_agrees_with_facets_and_bisection() {
    for name in ["space-tug", "space-tug-12"] {
        let e = presets::by_name(name).unwrap().effectiveness().unwrap();
        assert!(e.len() > 6);
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        for f_z in [0.0, 0.5] {
            for k in 0..3 {
                for sign in [1.0, -1.0] {
                    let axis = Vector3::ith(k, sign);
                    let lp = analysis::torque_authority(&e, f_z, &axis).unwrap().unwrap();
                    let (origin, d) = analysis::authority::authority_ray(f_z, &axis).unwrap();
                    let by_facets = z
                        .ray_from_facets(&facets, origin.as_slice(), d.as_slice())
                        .unwrap()
                        .unwrap();
                    let bisected = bisect(&e, &origin, &d, 10.0);
                    assert!(
                        close(lp, by_facets, 1e-7, 0.0),
                        "{name} {f_z} {axis:?}: LP {lp} vs facets {by_facets}"
                    );
                    assert!(
                        close(lp, bisected, 1e-6, 0.0),
                        "{name} {f_z} {axis:?}: LP {lp} vs bisection {bisected}"
                    );
                }
            }
        }
    }
}

/// The hover margin of the six-rotor presets is that of `B⁻¹ w_h` (unique commands) and equals
/// the facets' figure; the tugs cannot hover under Earth gravity and the refusal names the
/// actuator and how far beyond its range it would have to go; in orbit (g = 0) their margin at
/// rest comes from the linear program and matches the facets.
#[test]
fn hover_margin_matches_the_facets_and_refuses_the_tugs_on_earth() {
    for v in preset_vehicles() {
        let e = v.effectiveness().unwrap();
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        let earth = v.name.starts_with("hexarotor");
        let g = if earth { 9.81 } else { 0.0 };
        let h = analysis::hover_margin(&v, g).unwrap();
        let w = [0.0, 0.0, v.body.mass() * g, 0.0, 0.0, 0.0];
        let by_facets = z.margin_from_facets(&facets, &w);
        assert!(
            (h.best.margin - by_facets).abs() < 1e-8,
            "{}: {} vs {by_facets}",
            v.name,
            h.best.margin
        );
        assert!(h.best.margin > 0.0 && h.best.margin <= 0.5);
        if e.len() == 6 {
            assert!((h.minimum_norm.margin - h.best.margin).abs() < 1e-12);
        }
        if !earth {
            match analysis::hover_margin(&v, 9.81) {
                Err(AnalysisError::CannotHover {
                    actuator, excess, ..
                }) => {
                    assert!(actuator < e.len());
                    let by_facets = -z.margin_from_facets(
                        &facets,
                        &[0.0, 0.0, 9.81 * v.body.mass(), 0.0, 0.0, 0.0],
                    );
                    assert!((excess - by_facets).abs() < 1e-7, "{excess} vs {by_facets}");
                }
                other => panic!("{}: {other:?}", v.name),
            }
        }
    }
    let hex = presets::hexarotor();
    let e = hex.effectiveness().unwrap();
    // 0.9 m hexarotor: 78.5 N of weight leaves 14 % of the speed² range above idle.
    let h = analysis::hover_margin(&hex, 9.81).unwrap();
    let u = DVector::from_column_slice(&h.best.commands);
    assert!((e.wrench(&u) - Vector6::new(0.0, 0.0, 78.48, 0.0, 0.0, 0.0)).norm() < 1e-9);
    assert!((h.best.margin - 0.1396).abs() < 1e-4, "{}", h.best.margin);
}

/// The 3-D torque set at a force: each vertex `[f; τ]` is realised by the exact allocator and
/// the vertex pushed 1 % out from the centre is not; each facet carries at least three
/// vertices and the linear program's ray from the centre along its normal ends on it.
#[test]
fn torque_set_at_force_is_the_slice_of_the_wrench_set() {
    for (name, f) in [
        ("hexarotor", Vector3::new(0.0, 0.0, 91.0)),
        ("hexarotor-wide", Vector3::new(10.0, -5.0, 150.0)),
        ("space-tug", Vector3::new(0.0, 0.0, 0.5)),
        ("space-tug-12", Vector3::new(0.3, 0.0, 0.5)),
    ] {
        let e = presets::by_name(name).unwrap().effectiveness().unwrap();
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        let set = analysis::torque_set_at_force(&z, &facets, &f).unwrap();
        assert!(set.facets.len() >= 4 && set.vertices.len() >= 4, "{name}");
        let centre = set
            .vertices
            .iter()
            .map(|v| Vector3::from(*v))
            .sum::<Vector3<f64>>()
            / set.vertices.len() as f64;
        let wrench = |t: &Vector3<f64>| Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
        for v in &set.vertices {
            let v = Vector3::from(*v);
            assert!(realised(&e, &wrench(&v)), "{name}: vertex {v:?}");
            assert!(
                !realised(&e, &wrench(&(centre + (v - centre) * 1.01))),
                "{name}: beyond {v:?}"
            );
        }
        for facet in &set.facets {
            assert!(facet.vertices.len() >= 3);
            let n = Vector3::from(facet.normal);
            for v in &facet.vertices {
                assert!(
                    (n.dot(&Vector3::from(*v)) - facet.offset).abs()
                        < 1e-9 * (1.0 + facet.offset.abs())
                );
            }
            // The ray from the centre through the facet's middle leaves the set there.
            let middle = facet
                .vertices
                .iter()
                .map(|v| Vector3::from(*v))
                .sum::<Vector3<f64>>()
                / facet.vertices.len() as f64;
            let towards = middle - centre;
            let d = Vector6::new(0.0, 0.0, 0.0, towards.x, towards.y, towards.z);
            let t = analysis::ray_lp(&e, &wrench(&centre), &d).unwrap().unwrap();
            assert!(
                close(t, 1.0, 1e-7, 1.0),
                "{name}: LP leaves at {t} of the way to facet {n:?}"
            );
        }
    }
}

/// The roll–pitch section at hover thrust and zero yaw torque crosses the roll and pitch axes
/// at the torque authority.
#[test]
fn roll_pitch_section_crosses_the_axes_at_the_authority() {
    for (name, g) in [
        ("hexarotor", 9.81),
        ("space-tug", 0.0),
        ("space-tug-12", 0.0),
    ] {
        let v = presets::by_name(name).unwrap();
        let e = v.effectiveness().unwrap();
        let z = Zonotope::wrench_set(&e);
        let facets = z.facets().unwrap();
        let f_z = v.body.mass() * g;
        let s = analysis::section2(&z, &facets, &[0.0, 0.0, f_z, 0.0, 0.0, 0.0], [3, 4]).unwrap();
        assert!(s.area() > 0.0, "counter-clockwise");
        for (k, sign) in [(0usize, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
            let axis = Vector3::ith(k, sign);
            let authority = analysis::torque_authority(&e, f_z, &axis).unwrap().unwrap();
            // Where the ray from the origin along the axis leaves the polygon.
            let n = s.vertices.len();
            let exit = (0..n)
                .filter_map(|i| {
                    let (a, b) = (s.vertices[i], s.vertices[(i + 1) % n]);
                    let (ax, bx) = ([a[0], a[1]], [b[0], b[1]]);
                    let d = [axis.x, axis.y];
                    // Solve t d = a + λ (b − a).
                    let e1 = [bx[0] - ax[0], bx[1] - ax[1]];
                    let det = d[0] * (-e1[1]) - d[1] * (-e1[0]);
                    if det.abs() < 1e-15 {
                        return None;
                    }
                    let t = (ax[0] * (-e1[1]) - ax[1] * (-e1[0])) / det;
                    let lambda = (d[0] * ax[1] - d[1] * ax[0]) / det;
                    ((-1e-12..=1.0 + 1e-12).contains(&lambda) && t > 0.0).then_some(t)
                })
                .fold(0.0, f64::max);
            assert!(
                close(exit, authority, 1e-7, 0.0),
                "{name} {axis:?}: section {exit} vs {authority}"
            );
        }
    }
}

/// Every check must be able to fail: facet offsets computed with the bounds swapped (the
/// corner chosen against the normal, `Σ min` instead of `Σ max`) cut off corners, and a list
/// with a facet left out lets a facet ray run past the boundary.
#[test]
fn checks_fail_on_broken_facet_lists() {
    let mut runner = TestRunner::new(Config {
        cases: 64,
        failure_persistence: None,
        // A fixed seed: the cases that must fail are the same on every run.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..Config::default()
    });
    let swapped = runner.run(&effectiveness(6..=9), |e| {
        let z = Zonotope::wrench_set(&e);
        let broken: Vec<Facet> = z
            .facets()
            .unwrap()
            .into_iter()
            .map(|f| {
                let offset = z
                    .generators
                    .column_iter()
                    .enumerate()
                    .map(|(j, g)| {
                        let a = dot(g.as_slice(), &f.normal);
                        (a * z.lower[j]).min(a * z.upper[j])
                    })
                    .sum();
                Facet { offset, ..f }
            })
            .collect();
        check_facets(&z, &broken).map_err(TestCaseError::fail)
    });
    assert!(swapped.is_err(), "swapped bounds went unnoticed");

    let hex = presets::hexarotor().effectiveness().unwrap();
    let mut facets = Zonotope::wrench_set(&hex).facets().unwrap();
    let dropped = facets.remove(3);
    check_facets(&Zonotope::wrench_set(&hex), &facets).expect("a subset still holds the corners");
    // Towards the middle of the dropped facet the facet ray now runs past the boundary.
    let z = Zonotope::wrench_set(&hex);
    let on: Vec<DVector<f64>> = corners(&z)
        .into_iter()
        .filter(|v| dropped.slack(v.as_slice()).abs() <= FACET_RTOL * z.scale(&dropped.normal))
        .collect();
    let middle = on.iter().sum::<DVector<f64>>() / on.len() as f64;
    let centre = hex.wrench(&((&hex.lower + &hex.upper) * 0.5));
    let d = Vector6::from_column_slice(middle.as_slice()) - centre;
    assert!(check_rays_agree(&hex, &[facets.clone(), vec![dropped]].concat(), &d).is_ok());
    assert!(
        check_rays_agree(&hex, &facets, &d).is_err(),
        "a missing facet went unnoticed"
    );
    let mut runner = TestRunner::new(Config {
        cases: 64,
        failure_persistence: None,
        // A fixed seed: the cases that must fail are the same on every run.
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..Config::default()
    });
    let missing = runner.run(&direction(6), |d| {
        check_rays_agree(&hex, &facets, &Vector6::from_column_slice(&d))
            .map_err(TestCaseError::fail)
    });
    assert!(missing.is_err(), "random rays missed the dropped facet");
}

/// Rank and conditioning: the squared singular values are the eigenvalues of `B Bᵀ`, the rank
/// and condition number are those the vehicle was built with, and a rank-4 quadrotor shows
/// `σ_min = 0`.
#[test]
fn singular_values_are_the_roots_of_b_bt_eigenvalues() {
    for v in preset_vehicles() {
        let e = v.effectiveness().unwrap();
        let c = analysis::Conditioning::raw(&e);
        let gram = &e.matrix * e.matrix.transpose();
        let mut eig: Vec<f64> = gram.symmetric_eigenvalues().iter().copied().collect();
        eig.sort_by(|a, b| b.total_cmp(a));
        for (s, l) in c.singular_values.iter().zip(&eig) {
            assert!(
                (s * s - l).abs() <= 1e-12 * eig[0],
                "{}: {s}² vs {l}",
                v.name
            );
        }
        assert_eq!(c.rank, e.rank);
        assert!((c.condition - e.condition).abs() <= 1e-9 * e.condition);
        assert!(c.sigma_min > 0.0 && c.sigma_max >= c.sigma_min);
    }
    let quad = presets::quadrotor();
    let m = Matrix6xX::from_fn(4, |r, c| quad.actuators[c].column()[r]);
    let c = analysis::Conditioning::of(&m);
    assert_eq!((c.rank, c.sigma_min), (4, 0.0));
    assert!(c.condition.is_infinite());
}

/// The roll–pitch figure: deterministic, an SVG with the sections drawn and its axes in N m.
#[test]
fn torque_svg_is_deterministic_and_labelled() {
    let v = presets::hexarotor();
    let a = analysis::analyse(&v, &analysis::AnalysisOptions::default()).unwrap();
    let svg = a.torque_svg().unwrap();
    assert_eq!(svg, a.torque_svg().unwrap());
    assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
    assert!(svg.contains("[N m]"));
    assert!(svg.contains("<polygon"), "the filled section");
    let space =
        analysis::analyse(&presets::space_tug(), &analysis::AnalysisOptions::default()).unwrap();
    assert!(space.hover.is_none() && !space.notes.is_empty());
    assert!(matches!(
        space.torque_svg(),
        Err(AnalysisError::Unattainable { .. })
    ));
}
