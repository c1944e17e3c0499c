//! Effectiveness matrices of standard layouts against hand-computed columns: a rotor's column is
//! `[k_f z ; k_f p × z + σ k_m z]`, a thruster's `[n ; p × n]`, a wheel's `[0 ; a]`. Layouts that
//! are not fully actuated (a quadrotor, an untilted hexarotor) are refused with their rank.

use cotransport_alloc::presets::{self, HEXAROTOR, HexarotorGeometry, tilted_hexarotor};
use cotransport_alloc::{ActiveSet, AllocError, AllocationProblem, Allocator, Weights};
use nalgebra::Vector6;

fn close(a: &Vector6<f64>, b: &Vector6<f64>) -> bool {
    (a - b).norm() <= 1e-15 * (1.0 + b.norm())
}

#[test]
fn tilted_hexarotor_rotor_columns() {
    let g = HEXAROTOR;
    let e = presets::hexarotor().effectiveness().unwrap();
    let (s, c, l, kf, km) = (g.tilt.sin(), g.tilt.cos(), g.arm, g.k_f, g.k_m);
    // Rotor 0: hub (L, 0, 0), axis Rx(α) e_z = (0, −sin α, cos α), spin +1:
    // force k_f (0, −s, c); torque (L,0,0) × k_f (0, −s, c) + k_m (0, −s, c) = k_f (0, −L c, −L s) + k_m (0, −s, c).
    let col0 = Vector6::new(
        0.0,
        -kf * s,
        kf * c,
        0.0,
        -kf * l * c - km * s,
        -kf * l * s + km * c,
    );
    assert!(
        close(&e.matrix.column(0).into_owned(), &col0),
        "{}",
        e.matrix.column(0)
    );
    // Rotor 3: hub (−L, 0, 0), yaw π, tilt −α: axis Rz(π) Rx(−α) e_z = (0, −sin α, cos α)… rotated: (0, −s, c) → Rz(π): (0, s, c)·…
    // Rz(π) Rx(−α) e_z = Rz(π) (0, s, c) = (0, −s, c); spin −1; p × z = (−L,0,0) × (0,−s,c) = (0, L c, L s).
    let col3 = Vector6::new(
        0.0,
        -kf * s,
        kf * c,
        0.0,
        kf * l * c + km * s,
        kf * l * s - km * c,
    );
    assert!(
        close(&e.matrix.column(3).into_owned(), &col3),
        "{}",
        e.matrix.column(3)
    );
    assert_eq!(e.rank, 6);
    // bounds are squared speeds
    assert_eq!(e.lower[0], 100.0 * 100.0);
    assert_eq!(e.upper[0], 500.0 * 500.0);
}

#[test]
fn space_tug_columns() {
    let e = presets::space_tug().effectiveness().unwrap();
    let c = 30f64.to_radians().cos();
    // T1 at (−0.2160, −0.1137, 0) thrusting n = (c, ½, 0): p × n = (0, 0, −0.2160·½ + 0.1137 c).
    let t1 = Vector6::new(c, 0.5, 0.0, 0.0, 0.0, -0.2160 * 0.5 + 0.1137 * c);
    assert!(
        close(&e.matrix.column(0).into_owned(), &t1),
        "{}",
        e.matrix.column(0)
    );
    // T5 at (−0.0805, 0.2250, 0) thrusting (0, −1, 0): p × n = (0, 0, 0.0805).
    let t5 = Vector6::new(0.0, -1.0, 0.0, 0.0, 0.0, 0.0805);
    assert!(
        close(&e.matrix.column(4).into_owned(), &t5),
        "{}",
        e.matrix.column(4)
    );
    for k in 0..3 {
        let mut wheel = Vector6::zeros();
        wheel[3 + k] = 1.0;
        assert_eq!(e.matrix.column(6 + k).into_owned(), wheel);
    }
    assert_eq!(
        (e.lower[0], e.upper[0]),
        (0.0, presets::SPACE_TUG_NOZZLE_THRUST)
    );
    assert_eq!(
        (e.lower[6], e.upper[6]),
        (
            -presets::SPACE_TUG_WHEEL_TORQUE,
            presets::SPACE_TUG_WHEEL_TORQUE
        )
    );
}

/// The published tug's six nozzles alone span only rank 5 (four of them and their torques lie
/// in one plane): its attitude needs the reaction wheels. The twelve-thruster tug reaches every
/// wrench direction with one-way thrusters.
#[test]
fn six_nozzles_need_the_wheels_and_twelve_thrusters_span_every_direction() {
    let mut tug = presets::space_tug();
    tug.actuators.truncate(6);
    let e = tug.effectiveness().unwrap_err();
    assert!(
        matches!(
            e,
            AllocError::NotFullyActuated {
                rank: 5,
                actuators: 6,
                ..
            }
        ),
        "{e}"
    );
    let p = AllocationProblem::new(
        presets::space_tug_12().effectiveness().unwrap(),
        &Weights::default(),
    )
    .unwrap();
    let mut twelve = ActiveSet::new(p).unwrap();
    for axis in 0..6 {
        for sign in [1.0, -1.0] {
            let mut w = Vector6::zeros();
            w[axis] = 0.01 * sign;
            let r = twelve.allocate(&w).unwrap();
            assert!(
                r.residual.norm() <= 1e-4 * 0.01,
                "axis {axis} sign {sign}: {}",
                r.residual
            );
        }
    }
}

#[test]
fn under_actuated_layouts_are_refused_with_their_rank() {
    let e = presets::quadrotor().effectiveness().unwrap_err();
    assert_eq!(
        e,
        AllocError::NotFullyActuated {
            vehicle: "quadrotor".into(),
            rank: 4,
            actuators: 4
        }
    );
    assert!(e.to_string().contains("not fully actuated"), "{e}");
    let flat = HexarotorGeometry {
        tilt: 0.0,
        ..HEXAROTOR
    };
    let e = tilted_hexarotor("flat hexarotor", &flat)
        .effectiveness()
        .unwrap_err();
    assert!(
        matches!(e, AllocError::NotFullyActuated { rank: 4, .. }),
        "{e}"
    );
}

#[test]
fn bad_input_names_the_cause() {
    assert_eq!(
        presets::by_name("octocopter").unwrap_err().to_string(),
        "unknown vehicle preset \"octocopter\" (known: hexarotor, hexarotor-wide, octorotor, space-tug, space-tug-12, quadrotor)"
    );
    let mut v = presets::hexarotor();
    if let cotransport_alloc::Actuator::Rotor { speed, .. } = &mut v.actuators[4] {
        *speed = [600.0, 500.0];
    }
    let e = v.effectiveness().unwrap_err();
    assert!(
        e.to_string()
            .starts_with("actuators[4].speed needs 0 <= min < max"),
        "{e}"
    );
    let mut v = presets::hexarotor();
    if let cotransport_alloc::Actuator::Rotor { k_f, .. } = &mut v.actuators[2] {
        *k_f = f64::NAN;
    }
    assert_eq!(
        v.effectiveness().unwrap_err().to_string(),
        "actuators[2].k_f is not finite (NaN)"
    );
    let p = AllocationProblem::new(
        presets::hexarotor().effectiveness().unwrap(),
        &Weights::default(),
    )
    .unwrap();
    let mut a = ActiveSet::new(p).unwrap();
    let mut w = Vector6::zeros();
    w[3] = f64::INFINITY;
    assert_eq!(
        a.allocate(&w).unwrap_err().to_string(),
        "desired wrench[3] is not finite (inf)"
    );
}

#[test]
fn hovering_presets_hover_and_a_weak_one_is_refused() {
    for name in ["hexarotor", "hexarotor-wide"] {
        assert!(
            presets::by_name(name).unwrap().check_hover(9.81).is_ok(),
            "{name}"
        );
    }
    let weak = HexarotorGeometry {
        k_f: 1e-6,
        ..HEXAROTOR
    };
    let e = tilted_hexarotor("weak", &weak)
        .check_hover(9.81)
        .unwrap_err();
    assert!(matches!(e, AllocError::CannotHover { .. }), "{e}");
    assert!(
        e.to_string().starts_with("vehicle \"weak\" cannot hover"),
        "{e}"
    );
}

/// The octorotor spans every axis with eight rotors and keeps full rank with any one lost, as its
/// preset says; its columns are the hexarotor's rotor columns at arm angles `2πj/8`.
#[test]
fn the_octorotor_is_redundant() {
    let v = presets::octorotor();
    let e = v.effectiveness().unwrap();
    assert_eq!((e.len(), e.rank), (8, 6));
    for lost in 0..8 {
        let keep: Vec<usize> = (0..8).filter(|j| *j != lost).collect();
        let m = nalgebra::Matrix6xX::from_fn(7, |i, c| e.matrix[(i, keep[c])]);
        let sv = m.svd(false, false).singular_values;
        assert!(sv.min() > 1e-6 * sv.max(), "rotor {lost} lost: σ {sv:?}");
    }
    // Rotor 2 sits on the +y arm (angle π/2) and tilts toward +x (about its arm, +α):
    // its thrust direction is Rz(π/2) Rx(α) e_z.
    let (s, c) = presets::OCTOROTOR.tilt.sin_cos();
    let k_f = presets::OCTOROTOR.k_f;
    let col = e.matrix.column(2);
    assert!(
        (col[0] - k_f * s).abs() < 1e-15
            && col[1].abs() < 1e-15
            && (col[2] - k_f * c).abs() < 1e-15,
        "{col}"
    );
}
