//! Can the presets carry the paper's payload (MODEL.md §6) with one agent lost?
//!
//! With equal shares (identical estimates), agent `i` must apply `f = m a / n` and
//! `τ_i = (c − r_i) × f` about its own centre of mass. For rotors in one plane at radius `L`
//! with one-way thrust, `|τ_roll,pitch| ≤ L f_z`, so hovering needs `L ≥ |(c − r_i)_horizontal|`
//! — 1.1 to 1.5 m with the paper's grasp points, whatever the thrust. These tests pin down, with
//! the real allocator, that the realistic `hexarotor` (0.9 m arms) cannot, that `hexarotor-wide`
//! (3.5 m arms) holds it at rest with every agent and after agent 1 is lost but falls short on
//! the path's acceleration peaks, and what the space tugs can do at those peaks.

use cotransport_alloc::presets::{self, share_wrenches};
use cotransport_alloc::{ActiveSet, AllocationProblem, Allocator, Vehicle, Weights};
use nalgebra::Vector3;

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
