//! Vehicle presets, each with its parameters and their source or reasoning next to it.
//!
//! | preset | actuators | fully actuated | source |
//! |---|---|---|---|
//! | `hexarotor` | 6 tilted rotors | yes | a heavy-lift airframe, see [`HEXAROTOR`]; holds the paper's payload under agent-frame sharing, not under equal shares (torque) |
//! | `hexarotor-wide` | 6 tilted rotors | yes | arms long enough to hold the paper's payload at rest under equal shares, see [`HEXAROTOR_WIDE`]; not a realistic airframe |
//! | `octorotor` | 8 tilted rotors | yes, redundant (8 for 6 axes) | the hexarotor's rotors and tilt on eight 0.9 m arms, see [`OCTOROTOR`] |
//! | `space-tug` | 6 nozzles + 3 reaction wheels | yes (wheels give the torques) | gaolongsen/spacetug_mujoco ALGORITHM.md, scaled, see [`space_tug`] |
//! | `space-tug-12` | 12 one-way thrusters | yes | see [`space_tug_12`] |
//! | `quadrotor` | 4 parallel rotors | no (rank 4): refused | a generic 1.5 kg quadrotor |

use cotransport_model::InertialParams;
use nalgebra::{Rotation3, Unit, Vector3, Vector6};

use crate::{Actuator, AllocError, Vehicle};

/// The preset names.
pub const NAMES: [&str; 6] = [
    "hexarotor",
    "hexarotor-wide",
    "octorotor",
    "space-tug",
    "space-tug-12",
    "quadrotor",
];

/// A preset by name.
pub fn by_name(name: &str) -> Result<Vehicle, AllocError> {
    match name {
        "hexarotor" => Ok(tilted_hexarotor("hexarotor", &HEXAROTOR)),
        "hexarotor-wide" => Ok(tilted_hexarotor("hexarotor-wide", &HEXAROTOR_WIDE)),
        "octorotor" => Ok(octorotor()),
        "space-tug" => Ok(space_tug()),
        "space-tug-12" => Ok(space_tug_12()),
        "quadrotor" => Ok(quadrotor()),
        other => Err(AllocError::UnknownPreset(other.to_owned())),
    }
}

fn body(mass: f64, inertia: [f64; 3]) -> InertialParams {
    InertialParams::with_principal_inertia(mass, Vector3::zeros(), Vector3::from(inertia))
        .expect("preset bodies are physical")
}

/// The paper's gripper rod `l_g`, m.
fn gripper() -> Vector3<f64> {
    Vector3::from(cotransport_model::paper::GRIPPER_ROD)
}

/// Parameters of a tilted hexarotor (rotor frame `Rz(jπ/3) Rx(±α)`, docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HexarotorGeometry {
    /// Arm length (centre of mass to rotor hub), m.
    pub arm: f64,
    /// Tilt `α` of each rotor about its arm, alternating in sign, rad.
    pub tilt: f64,
    /// Thrust coefficient, N s²/rad².
    pub k_f: f64,
    /// Drag-torque coefficient, N m s²/rad².
    pub k_m: f64,
    /// Speed range, rad/s.
    pub speed: [f64; 2],
    /// Mass, kg.
    pub mass: f64,
    /// Principal inertia, kg m².
    pub inertia: [f64; 3],
}

/// Builds a tilted hexarotor: rotor `j` on the arm at angle `jπ/3`, its axis
/// `Rz(jπ/3) Rx((−1)^j α) e_z`, spin `(−1)^j`.
pub fn tilted_hexarotor(name: &str, g: &HexarotorGeometry) -> Vehicle {
    tilted_multirotor(name, 6, g)
}

/// Builds a tilted multirotor of `n` (even) rotors: rotor `j` on the arm at angle `2πj/n`, its
/// axis `Rz(2πj/n) Rx((−1)^j α) e_z`, spin `(−1)^j`.
pub fn tilted_multirotor(name: &str, n: usize, g: &HexarotorGeometry) -> Vehicle {
    // The correctly rounded constants where there is one, so that the hexarotor's columns are
    // bit for bit the ones built from `jπ/3` (`2π/6` rounds differently).
    let step = match n {
        6 => std::f64::consts::FRAC_PI_3,
        8 => std::f64::consts::FRAC_PI_4,
        _ => std::f64::consts::TAU / n as f64,
    };
    let actuators = (0..n)
        .map(|j| {
            let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), j as f64 * step);
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            let frame = yaw * Rotation3::from_axis_angle(&Vector3::x_axis(), sign * g.tilt);
            Actuator::Rotor {
                position: yaw * Vector3::new(g.arm, 0.0, 0.0),
                axis: Unit::new_normalize(frame * Vector3::z()),
                k_f: g.k_f,
                k_m: g.k_m,
                spin: sign,
                speed: g.speed,
            }
        })
        .collect();
    Vehicle {
        name: name.to_owned(),
        body: body(g.mass, g.inertia),
        actuators,
        gripper_offset: gripper(),
        mounting: Rotation3::identity(),
    }
}

/// A heavy-lift tilted hexarotor: 8 kg, 0.9 m arms (1.8 m span, 28-inch propellers), 80 N per
/// rotor at 500 rad/s (`k_f = 3.2e-4`, drag/thrust ratio 0.016 m), idle at 100 rad/s, rotors
/// tilted ±20° about their arms (lateral force authority ≈ 6·80·sin 20° ≈ 160 N in any
/// horizontal direction combined with yaw).
///
/// Thrust is ample for the paper's scenario (composite 37 kg, 121 N per agent after a loss
/// against 451 N). Its realised roll / pitch authority is 38.2 / 33.0 N m at 91 N of thrust and
/// 53.8 / 46.6 N m at 121 N, about half the planar bound `L f_z` (`tests/paper_sizing.rs`). An
/// agent sharing the load equally must apply `τ = (c − r) × f` about its centre of mass, 137 N m
/// and more on the paper's geometry: the allocator reports the shortfall. Under agent-frame
/// sharing (the `paper-hexarotor` scenario) the same airframe carries the payload.
pub const HEXAROTOR: HexarotorGeometry = HexarotorGeometry {
    arm: 0.9,
    tilt: 0.349,
    k_f: 3.2e-4,
    k_m: 5.12e-6,
    speed: [100.0, 500.0],
    mass: 8.0,
    inertia: [1.2, 1.2, 2.2],
};

/// The same rotors on arms long enough to hold the paper's payload at rest with one agent lost:
/// 3.5 m arms, 12 kg. The bound `|τ| ≤ L f_z` is only necessary: with 80 N per rotor the thrust
/// cannot all sit on the rotors nearest the needed torque, and 2.2 m or 3.0 m arms still left
/// 1–5 % of the hover wrench unrealised. Even at 3.5 m, tracking the paper path's 0.25 m/s²
/// horizontal peaks leaves up to about 1 % unrealised (`tests/paper_sizing.rs`). Not a realistic
/// airframe: it shows how far the equal-share law is from what hexarotors can do.
pub const HEXAROTOR_WIDE: HexarotorGeometry = HexarotorGeometry {
    arm: 3.5,
    tilt: 0.349,
    k_f: 3.2e-4,
    k_m: 5.12e-6,
    speed: [100.0, 500.0],
    mass: 12.0,
    inertia: [40.0, 40.0, 75.0],
};

/// A redundant tilted octorotor: the [`HEXAROTOR`]'s rotors (80 N at 500 rad/s, idle at
/// 100 rad/s) and ±20° tilts on eight 0.9 m arms, 10 kg. Eight actuators for six wrench axes:
/// the allocation has a two-dimensional null space to spend on the regularization, and the
/// vehicle keeps full rank with any one rotor lost.
pub const OCTOROTOR: HexarotorGeometry = HexarotorGeometry {
    arm: 0.9,
    tilt: 0.349,
    k_f: 3.2e-4,
    k_m: 5.12e-6,
    speed: [100.0, 500.0],
    mass: 10.0,
    inertia: [1.6, 1.6, 3.0],
};

/// The `octorotor` preset ([`OCTOROTOR`]).
pub fn octorotor() -> Vehicle {
    tilted_multirotor("octorotor", 8, &OCTOROTOR)
}

/// The `hexarotor` preset.
pub fn hexarotor() -> Vehicle {
    tilted_hexarotor("hexarotor", &HEXAROTOR)
}

/// The 6-nozzle space tug of gaolongsen/spacetug_mujoco (ALGORITHM.md, as quoted in docs/model.md
/// §5: nozzle positions and directions, 30° cant, 0.26 N per nozzle, 1 kg, isotropic inertia
/// 0.03 kg m², attitude by reaction wheels) with three reaction wheels along the body axes.
///
/// Six one-way nozzles cannot span the wrench space, and their positive span covers the forces
/// only; the wheels supply the torques. Scaling (documented with the preset's figures): the
/// published thrust is kept per nozzle but the wheels are sized for the paper's payload, see
/// [`SPACE_TUG_WHEEL_TORQUE`].
pub fn space_tug() -> Vehicle {
    let c = 30f64.to_radians().cos();
    let nozzles: [([f64; 3], [f64; 3]); 6] = [
        ([-0.2160, -0.1137, 0.0], [c, 0.5, 0.0]),
        ([0.2164, -0.1294, 0.0], [-c, 0.5, 0.0]),
        ([0.0136, 0.0062, -0.2029], [0.0, 0.5, c]),
        ([0.0056, -0.0027, 0.2032], [0.0, 0.5, -c]),
        ([-0.0805, 0.2250, 0.0], [0.0, -1.0, 0.0]),
        ([0.0855, 0.2250, 0.0], [0.0, -1.0, 0.0]),
    ];
    let mut actuators: Vec<Actuator> = nozzles
        .iter()
        .map(|(p, n)| Actuator::Thruster {
            position: Vector3::from(*p),
            direction: Unit::new_normalize(Vector3::from(*n)),
            max_thrust: SPACE_TUG_NOZZLE_THRUST,
            two_way: false,
        })
        .collect();
    for axis in [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()] {
        actuators.push(Actuator::ReactionWheel {
            axis,
            max_torque: SPACE_TUG_WHEEL_TORQUE,
        });
    }
    Vehicle {
        name: "space-tug".into(),
        body: body(1.0, [0.03; 3]),
        actuators,
        gripper_offset: gripper(),
        mounting: Rotation3::identity(),
    }
}

/// Thrust per nozzle, N: the published 0.26 N scaled by 5. The published nozzles give at most
/// `0.26 cos 30° = 0.23 N` along +x (one nozzle), below the 0.75 N per agent the paper's 5 kg
/// payload needs after a loss (see [`SPACE_TUG_WHEEL_TORQUE`]); five times the thrust, with the
/// layout unchanged, gives 1.13 N.
pub const SPACE_TUG_NOZZLE_THRUST: f64 = 1.3;

/// Reaction-wheel torque limit, N m. Sized for the paper's space scenario: with the path's
/// peak acceleration 0.25 m/s² (amplitude 1 m at 0.5 rad/s) the 9 kg composite needs 0.75 N per
/// agent after a loss, applied 1.1–1.5 m from the composite's centre of mass, so each agent
/// must make up to about 1.1 N m about its own centre of mass.
pub const SPACE_TUG_WHEEL_TORQUE: f64 = 1.5;

/// A tug fully actuated by twelve one-way thrusters: for each body axis, two thrusters pushing
/// each way, offset `±a` along the next axis, so that pairs give pure forces and crossed pairs
/// pure torques about the third axis. Mass, inertia and thrust match [`space_tug`]'s class
/// (1 kg, 0.03 kg m²), with `a = 0.2 m` and 1.3 N per thruster (as the scaled 6-nozzle tug).
/// Its torque authority is `2 a T = 0.52 N m` per axis, below the ≈1.1 N m the paper's space
/// scenario asks of an agent at peak acceleration.
pub fn space_tug_12() -> Vehicle {
    let a = 0.2;
    let mut actuators = Vec::with_capacity(12);
    for i in 0..3 {
        let e = Vector3::ith(i, 1.0);
        let offset = Vector3::ith((i + 1) % 3, a);
        for sign in [1.0, -1.0] {
            for side in [1.0, -1.0] {
                actuators.push(Actuator::Thruster {
                    position: offset * side,
                    direction: Unit::new_normalize(e * sign),
                    max_thrust: SPACE_TUG_NOZZLE_THRUST,
                    two_way: false,
                });
            }
        }
    }
    Vehicle {
        name: "space-tug-12".into(),
        body: body(1.0, [0.03; 3]),
        actuators,
        gripper_offset: gripper(),
        mounting: Rotation3::identity(),
    }
}

/// An ordinary quadrotor (X layout, 0.25 m arms, vertical rotors): four parallel thrust axes
/// span only thrust and three torques, so the construction check must refuse it.
pub fn quadrotor() -> Vehicle {
    let actuators = (0..4)
        .map(|j| {
            let angle = std::f64::consts::FRAC_PI_4 + j as f64 * std::f64::consts::FRAC_PI_2;
            Actuator::Rotor {
                position: Vector3::new(angle.cos(), angle.sin(), 0.0) * 0.25,
                axis: Vector3::z_axis(),
                k_f: 8.5e-6,
                k_m: 1.4e-7,
                spin: if j % 2 == 0 { 1.0 } else { -1.0 },
                speed: [100.0, 1100.0],
            }
        })
        .collect();
    Vehicle {
        name: "quadrotor".into(),
        body: body(1.5, [0.02, 0.02, 0.04]),
        actuators,
        gripper_offset: gripper(),
        mounting: Rotation3::identity(),
    }
}

/// The paper's team (docs/model.md §6): the payload with four of `vehicle` attached at the grasp
/// points, each vehicle's centre of mass `r_i = d_i − R_BU l_g`. Returns the composite and the
/// `r_i` (payload frame, relative to `P_s`, m).
pub fn paper_team(
    vehicle: &Vehicle,
) -> Result<(cotransport_model::Composite, Vec<Vector3<f64>>), AllocError> {
    use cotransport_model::{Composite, Part, Placement, paper};
    let bad = |e: cotransport_model::InertiaError| AllocError::Invalid {
        field: "payload".into(),
        reason: e.to_string(),
    };
    let mut composite = Composite::new(paper::payload().map_err(bad)?);
    let rb = vehicle.mounting;
    let centres: Vec<Vector3<f64>> = paper::GRASP_POINTS
        .iter()
        .map(|d| Vector3::from(*d) - rb * vehicle.gripper_offset)
        .collect();
    for (i, r) in centres.iter().enumerate() {
        composite.attach(Part {
            name: format!("vehicle {}", i + 1),
            params: vehicle.body,
            placement: Placement {
                position: *r,
                rotation: rb,
            },
        });
    }
    Ok((composite, centres))
}

/// The wrenches (vehicle frame, about each vehicle's centre of mass, N and N m) that `alive`
/// agents must realise when four of `vehicle` carry the paper's payload (docs/model.md §6, grasp
/// points and gripper rod) and share the load equally, as agents with identical estimates do:
/// to give the composite (mass `m`, centre of mass `c`) the specific force `a` (m/s², world =
/// payload frame; `[0, 0, g]` to hover), agent `i` applies `f = m a / n` and
/// `τ_i = (c − r_i) × f` about its centre of mass `r_i`. Dead agents stay attached (`None`).
pub fn share_wrenches(
    vehicle: &Vehicle,
    a: &Vector3<f64>,
    alive: &[bool; 4],
) -> Result<Vec<Option<Vector6<f64>>>, AllocError> {
    let (composite, centres) = paper_team(vehicle)?;
    let rb = vehicle.mounting;
    let total = composite.params().map_err(|e| AllocError::Invalid {
        field: "composite".into(),
        reason: e.to_string(),
    })?;
    let n = alive.iter().filter(|a| **a).count();
    if n == 0 {
        return Err(AllocError::Invalid {
            field: "alive".into(),
            reason: "has no living agent".into(),
        });
    }
    let f = a * (total.mass() / n as f64);
    Ok(centres
        .iter()
        .zip(alive)
        .map(|(r, alive)| {
            alive.then(|| {
                let (fu, tu) = (rb.inverse() * f, rb.inverse() * (total.com() - r).cross(&f));
                Vector6::new(fu.x, fu.y, fu.z, tu.x, tu.y, tu.z)
            })
        })
        .collect())
}
