//! Can the presets carry the paper's payload (docs/model.md §6) with one agent lost?
//!
//! With equal shares (identical estimates), agent `i` must apply `f = m a / n` and
//! `τ_i = (c − r_i) × f` about its own centre of mass. For rotors in one plane at radius `L`
//! with one-way thrust, `|τ_roll,pitch| ≤ L f_z`, so hovering needs `L ≥ |(c − r_i)_horizontal|`
//! — 1.1 to 1.5 m with the paper's grasp points, whatever the thrust. These tests pin down, with
//! the real allocator, that the realistic `hexarotor` (0.9 m arms) cannot, that `hexarotor-wide`
//! (3.5 m arms) holds it at rest with every agent and after agent 1 is lost but falls short on
//! the path's acceleration peaks, and what the space tugs can do at those peaks.

use cotransport_alloc::presets::{self, paper_team, share_wrenches};
use cotransport_alloc::{ActiveSet, AllocationProblem, Allocator, Vehicle, Weights, analysis};
use nalgebra::{Vector2, Vector3, Vector6};

const LOST_ONE: [bool; 4] = [false, true, true, true];
const ALL: [bool; 4] = [true; 4];

/// The largest residual, relative to the demanded wrench, over the living agents.
fn worst_shortfall(v: &Vehicle, a: &Vector3<f64>, alive: &[bool; 4]) -> f64 {
    let p = AllocationProblem::new(v.effectiveness().unwrap(), &Weights::default()).unwrap();
    let mut alloc = ActiveSet::new(p).unwrap();
    share_wrenches(v, a, alive)
        .unwrap()
        .into_iter()
        .flatten()
        .map(|w| alloc.allocate(&w).unwrap().residual.norm() / w.norm())
        .fold(0.0, f64::max)
}

/// `|τ_xy| / f_z` for each living agent in hover: the arm length a planar rotor layout needs.
fn needed_arm(v: &Vehicle, alive: &[bool; 4]) -> f64 {
    share_wrenches(v, &Vector3::new(0.0, 0.0, 9.81), alive)
        .unwrap()
        .into_iter()
        .flatten()
        .map(|w| w[3].hypot(w[4]) / w[2])
        .fold(0.0, f64::max)
}

#[test]
fn realistic_hexarotor_lacks_torque_for_the_paper_geometry() {
    let v = presets::hexarotor();
    let need = needed_arm(&v, &ALL);
    assert!(need > presets::HEXAROTOR.arm, "needed arm {need} m");
    assert!(
        (need - needed_arm(&v, &LOST_ONE)).abs() < 1e-12,
        "the ratio does not depend on n"
    );
    let hover = Vector3::new(0.0, 0.0, 9.81);
    assert!(worst_shortfall(&v, &hover, &ALL) > 0.1);
    assert!(worst_shortfall(&v, &hover, &LOST_ONE) > 0.1);
}

#[test]
fn wide_hexarotor_holds_the_payload_after_a_loss_but_not_the_path() {
    let v = presets::by_name("hexarotor-wide").unwrap();
    assert!(
        needed_arm(&v, &ALL) < presets::HEXAROTOR_WIDE.arm / 2.0,
        "needed {}",
        needed_arm(&v, &ALL)
    );
    let hover = Vector3::new(0.0, 0.0, 9.81);
    for alive in [ALL, LOST_ONE] {
        let s = worst_shortfall(&v, &hover, &alive);
        assert!(s < 1e-6, "{alive:?}: {s}");
    }
    // The path's 0.25 m/s² horizontal peaks on top of hover: a small but real shortfall.
    let worst = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()]
        .iter()
        .map(|d| worst_shortfall(&v, &(hover + d * 0.25), &LOST_ONE))
        .fold(0.0, f64::max);
    assert!(worst > 1e-4 && worst < 2e-2, "{worst}");
}

#[test]
fn space_tugs_at_the_paths_peak_acceleration() {
    // |p̈_d| ≤ A ω² = 0.25 m/s² for the paper's path with amplitude 1 m at 0.5 rad/s.
    let dirs = [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ];
    let tug = presets::space_tug();
    for d in dirs {
        assert!(
            worst_shortfall(&tug, &(d * 0.25), &LOST_ONE) < 1e-6,
            "space-tug, direction {d}"
        );
    }
    // The twelve-thruster tug has the force but not the torque (0.52 N m per axis).
    let tug12 = presets::space_tug_12();
    let worst = dirs
        .iter()
        .map(|d| worst_shortfall(&tug12, &(d * 0.25), &LOST_ONE))
        .fold(0.0, f64::max);
    assert!(worst > 0.01, "{worst}");
}

/// The largest torque about `axis` (vehicle frame) a six-actuator vehicle realises while it
/// produces the force `[0, 0, f_z]` and no other torque. With six actuators `B` is square and
/// invertible, so the commands are `u(τ) = B⁻¹ [0, 0, f_z, τ axis]`, affine in `τ`, and the
/// authority is where the first command meets a bound: the library's closed form
/// (`analysis::ray_closed_form`), no solver involved.
fn realised_authority(v: &Vehicle, f_z: f64, axis: &Vector3<f64>) -> f64 {
    let e = v.effectiveness().unwrap();
    let (origin, direction) = analysis::authority::authority_ray(f_z, axis).unwrap();
    analysis::ray_closed_form(&e, &origin, &direction)
        .unwrap()
        .unwrap_or_else(|| panic!("f_z = {f_z} N out of reach"))
}

/// The planar bound `L f_z` is about twice what the 0.9 m hexarotor realises: its ±20° tilts
/// and one-way rotors leave about 38 / 33 N m of roll / pitch at 91 N (a quarter of the
/// composite's weight), 54 / 47 N m at 121 N (a third). The active-set allocator agrees at the
/// boundary: just inside is realised, just outside is not.
#[test]
fn hexarotor_realised_roll_and_pitch_authority() {
    let v = presets::hexarotor();
    let roll = |f| realised_authority(&v, f, &Vector3::x());
    let pitch = |f| realised_authority(&v, f, &Vector3::y());
    let (r91, p91, r121, p121) = (roll(91.0), pitch(91.0), roll(121.0), pitch(121.0));
    assert!(
        (r91 - 38.0).abs() < 1.5 && (p91 - 33.0).abs() < 1.5,
        "{r91} {p91}"
    );
    assert!(
        (r121 - 54.0).abs() < 1.5 && (p121 - 47.0).abs() < 1.5,
        "{r121} {p121}"
    );
    assert!(
        r91 < 0.5 * presets::HEXAROTOR.arm * 91.0,
        "L f_z = {}",
        0.9 * 91.0
    );
    eprintln!(
        "roll / pitch authority: {r91:.1} / {p91:.1} N m at 91 N, {r121:.1} / {p121:.1} N m at 121 N"
    );
    let p = AllocationProblem::new(v.effectiveness().unwrap(), &Weights::default()).unwrap();
    let mut alloc = ActiveSet::new(p).unwrap();
    for (scale, realised) in [(0.999, true), (1.01, false)] {
        let w = Vector6::new(0.0, 0.0, 91.0, r91 * scale, 0.0, 0.0);
        let r = alloc.allocate(&w).unwrap().residual.norm() / w.norm();
        assert_eq!(r < 1e-9, realised, "scale {scale}: residual {r}");
    }
}

/// Distance (m) of the point `c` outside the convex polygon `pts` (counter-clockwise or not;
/// 0 inside), in the horizontal plane.
fn outside(c: &Vector2<f64>, pts: &[Vector2<f64>]) -> f64 {
    let n = pts.len();
    let area: f64 = (0..n).map(|i| pts[i].perp(&pts[(i + 1) % n])).sum::<f64>();
    let inside = (0..n).all(|i| {
        let (a, b) = (pts[i], pts[(i + 1) % n]);
        (b - a).perp(&(c - a)) * area.signum() >= 0.0
    });
    if inside {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            let t = ((c - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - c).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Where physics forbids a torque-free hover after a loss: vertical forces at the survivors'
/// centres of mass can balance the composite's weight only if its centre of mass lies inside
/// their triangle. With the realistic hexarotors it lies 3.9 cm outside when agent 0 is lost
/// (a floor of about 14 N m of local torque in hover, for any law), 1.5 cm outside (5.4 N m)
/// when agent 3 is lost, and inside when agent 1 or 2 is.
#[test]
fn composite_centre_of_mass_against_the_survivors_support() {
    let v = presets::hexarotor();
    let (composite, centres) = paper_team(&v).unwrap();
    let body = composite.params().unwrap();
    let c = body.com().xy();
    let weight = body.mass() * 9.81;
    let floors: Vec<f64> = (0..4)
        .map(|lost| {
            let pts: Vec<Vector2<f64>> = (0..4)
                .filter(|i| *i != lost)
                .map(|i| centres[i].xy())
                .collect();
            outside(&c, &pts)
        })
        .collect();
    assert!((floors[0] - 0.039).abs() < 0.002, "{floors:?}");
    assert!(
        (floors[0] * weight - 14.0).abs() < 1.0,
        "{}",
        floors[0] * weight
    );
    assert!((floors[3] - 0.015).abs() < 0.002, "{floors:?}");
    assert!(floors[1] == 0.0 && floors[2] == 0.0, "{floors:?}");
    assert!(outside(&c, &centres.iter().map(|r| r.xy()).collect::<Vec<_>>()) == 0.0);
    // the figures for the README's table
    for (lost, d) in floors.iter().enumerate() {
        eprintln!(
            "agent {lost} lost: centre of mass {:.1} cm outside, torque floor {:.1} N m",
            d * 100.0,
            d * weight
        );
    }
}
