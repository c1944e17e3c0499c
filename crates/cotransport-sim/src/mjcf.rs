//! A scenario as a MuJoCo scene (MJCF), for MuJoCo's viewer, for a caller's own MuJoCo loop and
//! for the `mujoco` plants.
//!
//! One free body `payload` whose frame origin is `P_s` (so MuJoCo's free-joint position is `p`)
//! carries the payload's inertia about its centre of mass; each vehicle is a child body
//! `agent<i>` welded to it (no joint) at its mount, with its own inertia and one site per
//! actuator (`agent<i>_u<j>`, z axis along the thrust or spin axis).
//!
//! **Actuators.** Each site drives one MuJoCo `general` actuator of the same name, `agent<i>_u<j>`
//! (agent `i`'s actuator `j` in the scenario's order, the allocator's column `j`), whose control is
//! the allocator's command in the scenario's units and whose `gear` makes MuJoCo's wrench per unit
//! control the allocation crate's effectiveness column ([`Actuator::column`]):
//! - rotor: control `ω²` (rad²/s²), `gear = [0 0 k_f 0 0 σ k_m]` in the site frame (thrust along
//!   the axis, the drag torque about it), `ctrlrange = [ω_min², ω_max²]`;
//! - thruster: control the thrust (N), `gear = [0 0 1 0 0 0]`, `ctrlrange = [0, T_max]`
//!   (`[−T_max, T_max]` two-way);
//! - reaction wheel: control the torque on the vehicle (N m), `gear = [0 0 0 0 0 1]`,
//!   `ctrlrange = [−τ_max, τ_max]`.
//!
//! With an actuator lag `τ_l > 0` each actuator is a first-order filter (`dyntype="filter"`,
//! `dynprm = τ_l`), its activation integrated with the state by RK4; the rigid plant's lag (each
//! step holding the outputs' mean over it) agrees with it to second order in the physics step.
//! Controls are clamped to `ctrlrange` (MuJoCo's default).
//!
//! **Geoms** only draw: the payload as the box with its mass and inertia (the principal-axes box
//! MuJoCo's `inertiabox` would draw), rotorcraft as a hub, arms and tilted rotor discs, other
//! vehicles as their own inertia box with thruster nozzles and wheel discs, and every vehicle's
//! gripper rod to its grasp point. They have no contact and no mass (the `<inertial>` elements
//! set the masses). RK4 at the scenario's physics step; gravity from the scenario. The keyframe
//! `initial` holds the scenario's initial state (`qpos`: position and quaternion; `qvel`: velocity
//! in the world frame and angular velocity in the payload frame, MuJoCo's free-joint convention),
//! so MuJoCo's viewer starts where the mission starts (a spinning client spins). Numbers are
//! written in shortest round-trip form.

use std::fmt::Write;

use cotransport_alloc::{Actuator, Vehicle};
use cotransport_model::InertialParams;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::error::SimError;
use crate::scenario::Scenario;

fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn quat(r: &Rotation3<f64>) -> String {
    let q = UnitQuaternion::from_rotation_matrix(r);
    format!("{} {} {} {}", q.w, q.i, q.j, q.k)
}

/// `fullinertia="Ixx Iyy Izz Ixy Ixz Iyz"` of an inertia about the centre of mass.
fn inertial(p: &InertialParams) -> String {
    let j: Matrix3<f64> = p.inertia_com();
    format!(
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        v3(&p.com()),
        p.mass(),
        j[(0, 0)],
        j[(1, 1)],
        j[(2, 2)],
        j[(0, 1)],
        j[(0, 2)],
        j[(1, 2)]
    )
}

/// Thinnest side drawn for a box, m (a plate's inertia box has no thickness).
const THINNEST: f64 = 0.005;

/// A geom drawing `p`'s [`inertia_box`] in colour `rgba`.
fn box_geom(p: &InertialParams, rgba: &str) -> String {
    let (centre, axes, half) = inertia_box(p);
    let placement = format!(
        "pos=\"{}\" quat=\"{}\" size=\"{}\"",
        v3(&centre),
        quat(&axes),
        v3(&half)
    );
    geom("box", &placement, rgba)
}

/// The box of uniform density with `p`'s mass and inertia: its centre (the centre of mass), its
/// orientation (the principal axes, right-handed) and half sizes. With principal moments
/// `I₁, I₂, I₃` a box of sides `a, b, c` has `I₁ = m (b² + c²)/12`, so `a/2 = √(1.5 (I₂ + I₃ − I₁)/m)`.
fn inertia_box(p: &InertialParams) -> (Vector3<f64>, Rotation3<f64>, Vector3<f64>) {
    let eigen = p.inertia_com().symmetric_eigen();
    let mut axes = eigen.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let i = eigen.eigenvalues;
    let sum = i.sum();
    let half = i.map(|ik| {
        (1.5 * (sum - 2.0 * ik) / p.mass())
            .max(0.0)
            .sqrt()
            .max(THINNEST / 2.0)
    });
    (p.com(), Rotation3::from_matrix_unchecked(axes), half)
}

/// An `<geom>` that draws only: no contact, no mass.
fn geom(kind: &str, attributes: &str, rgba: &str) -> String {
    format!(
        "<geom type=\"{kind}\" {attributes} contype=\"0\" conaffinity=\"0\" mass=\"0\" rgba=\"{rgba}\"/>"
    )
}

const PAYLOAD_RGBA: &str = "0.72 0.72 0.76 0.85";
const BODY_RGBA: &str = "0.2 0.4 0.9 1";
const ROTOR_RGBA: &str = "0.35 0.35 0.38 0.35";
const GRIPPER_RGBA: &str = "0.1 0.1 0.1 1";

/// A cylinder centred at `pos` along `axis` (vehicle frame), radius and half length in m.
fn cylinder(pos: &Vector3<f64>, axis: &Vector3<f64>, radius: f64, half: f64, rgba: &str) -> String {
    geom(
        "cylinder",
        &format!(
            "pos=\"{}\" zaxis=\"{}\" size=\"{radius} {half}\"",
            v3(pos),
            v3(axis)
        ),
        rgba,
    )
}

/// A rod from the vehicle's origin to `to` (none for a point), radius in m.
fn rod(to: &Vector3<f64>, radius: f64, rgba: &str) -> Option<String> {
    (to.norm() > 1e-9).then(|| {
        geom(
            "capsule",
            &format!("fromto=\"0 0 0 {}\" size=\"{radius}\"", v3(to)),
            rgba,
        )
    })
}

/// Where an actuator's site is and its z axis (thrust or spin axis), vehicle frame.
fn site(a: &Actuator) -> (Vector3<f64>, Vector3<f64>) {
    match *a {
        Actuator::Rotor { position, axis, .. } => (position, axis.into_inner()),
        Actuator::Thruster {
            position,
            direction,
            ..
        } => (position, direction.into_inner()),
        Actuator::ReactionWheel { axis, .. } => (Vector3::zeros(), axis.into_inner()),
    }
}

/// The geoms that draw a vehicle (in its frame, centre of mass at the origin).
fn vehicle_geoms(vehicle: &Vehicle) -> Vec<String> {
    let rotors: Vec<Vector3<f64>> = vehicle
        .actuators
        .iter()
        .filter_map(|a| match a {
            Actuator::Rotor { position, .. } => Some(*position),
            _ => None,
        })
        .collect();
    let mut geoms = Vec::new();
    if rotors.is_empty() {
        geoms.push(box_geom(&vehicle.body, BODY_RGBA));
    } else {
        let reach = rotors.iter().map(|p| p.norm()).sum::<f64>() / rotors.len() as f64;
        geoms.push(geom(
            "cylinder",
            &format!("size=\"{} {}\"", 0.2 * reach, 0.02 * reach.max(1.0)),
            BODY_RGBA,
        ));
    }
    // A rotor disc as wide as its neighbours allow.
    let gap = rotors
        .iter()
        .enumerate()
        .flat_map(|(k, p)| rotors[k + 1..].iter().map(move |q| (p - q).norm()))
        .fold(f64::INFINITY, f64::min);
    let disc = if gap.is_finite() { 0.35 * gap } else { 0.1 };
    for a in &vehicle.actuators {
        let (position, axis) = site(a);
        match a {
            Actuator::Rotor { .. } => {
                geoms.extend(rod(&position, 0.01, BODY_RGBA));
                geoms.push(cylinder(&position, &axis, disc, 0.004, ROTOR_RGBA));
            }
            // The nozzle behind the thrust point, opening against the thrust.
            Actuator::Thruster { .. } => geoms.push(cylinder(
                &(position - axis * 0.03),
                &axis,
                0.02,
                0.03,
                GRIPPER_RGBA,
            )),
            Actuator::ReactionWheel { .. } => {
                geoms.push(cylinder(&position, &axis, 0.05, 0.01, ROTOR_RGBA))
            }
        }
    }
    let grasp = vehicle.gripper_offset;
    geoms.extend(rod(&grasp, 0.008, GRIPPER_RGBA));
    geoms.push(geom(
        "box",
        &format!("pos=\"{}\" size=\"0.02 0.02 0.02\"", v3(&grasp)),
        GRIPPER_RGBA,
    ));
    geoms
}

/// The `<general>` actuator of agent `i`'s actuator `j` (module docs), with the lag `lag` (s).
fn actuator(i: usize, j: usize, a: &Actuator, lag: f64) -> String {
    let gear = match *a {
        Actuator::Rotor { k_f, k_m, spin, .. } => format!("0 0 {k_f} 0 0 {}", spin * k_m),
        Actuator::Thruster { .. } => "0 0 1 0 0 0".to_string(),
        Actuator::ReactionWheel { .. } => "0 0 0 0 0 1".to_string(),
    };
    let [lo, hi] = a.bounds();
    let dynamics = if lag > 0.0 {
        format!(" dyntype=\"filter\" dynprm=\"{lag}\"")
    } else {
        String::new()
    };
    format!(
        "<general name=\"agent{i}_u{j}\" site=\"agent{i}_u{j}\" gear=\"{gear}\" \
         ctrllimited=\"true\" ctrlrange=\"{lo} {hi}\"{dynamics}/>"
    )
}

/// Body ids in the compiled model: the world is 0, the payload 1, agent `i` is `2 + i`.
pub fn agent_body(i: usize) -> usize {
    2 + i
}

/// The free joint's `qpos` (7) and `qvel` (6) for a state: `[p, q_w, q_x, q_y, q_z]` and
/// `[v (world), Rᵀω (payload frame)]`.
pub fn free_joint(state: &cotransport_model::BodyState) -> ([f64; 7], [f64; 6]) {
    let q = UnitQuaternion::from_rotation_matrix(&state.rotation);
    let p = state.position;
    let v = state.twist.fixed_rows::<3>(0);
    let w = state.rotation.inverse() * state.twist.fixed_rows::<3>(3).into_owned();
    (
        [p.x, p.y, p.z, q.w, q.i, q.j, q.k],
        [v[0], v[1], v[2], w.x, w.y, w.z],
    )
}

fn numbers(x: &[f64]) -> String {
    x.iter().map(f64::to_string).collect::<Vec<_>>().join(" ")
}

/// What a scene holds beside its bodies, sites and keyframe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parts {
    /// The actuators (one per rotor, thruster and wheel). MuJoCo computes every actuator's
    /// transmission at every RK4 stage, so a plant pushed by wrenches leaves them out.
    pub actuators: bool,
    /// The geoms that draw the vehicles and the payload (no physics; MuJoCo still places each at
    /// every stage).
    pub drawing: bool,
}

impl Parts {
    /// Everything: the scene a user opens, renders or flies with MuJoCo's actuators.
    pub const ALL: Self = Self {
        actuators: true,
        drawing: true,
    };
}

/// The MJCF text of `scenario`, starting at its initial pose, with its initial state as the
/// keyframe `initial`: the whole scene ([`Parts::ALL`]).
pub fn scene(scenario: &Scenario) -> Result<String, SimError> {
    scene_with(scenario, Parts::ALL)
}

/// The MJCF text of `scenario` with only the `parts` asked for (the MuJoCo plants compile the
/// scene without drawing; the bodies, inertias, sites and keyframe are always the same).
pub fn scene_with(scenario: &Scenario, parts: Parts) -> Result<String, SimError> {
    scenario.validate()?;
    let team = scenario.team()?;
    let initial = scenario.initial_state();
    let mut x = String::new();
    let w = &mut x;
    let fail = |e: std::fmt::Error| SimError::invalid("mjcf", e.to_string());
    writeln!(w, "<mujoco model=\"{}\">", scenario.name).map_err(fail)?;
    writeln!(
        w,
        "  <!-- cotransport scene: {}. P_s is the payload body's frame origin. Actuator \
         agent<i>_u<j> is agent i's actuator j; its control is the allocator's command (rotor: \
         squared speed, rad^2/s^2; thruster: thrust, N; reaction wheel: torque, N m). -->",
        scenario
            .description
            .replace("--", "-")
            .trim_end_matches('.')
    )
    .map_err(fail)?;
    writeln!(
        w,
        "  <option timestep=\"{}\" integrator=\"RK4\" gravity=\"0 0 {}\">\n    <flag contact=\"disable\"/>\n  </option>",
        scenario.physics_step,
        if scenario.gravity.0 == 0.0 { 0.0 } else { -scenario.gravity.0 }
    )
    .map_err(fail)?;
    writeln!(w, "  <worldbody>").map_err(fail)?;
    writeln!(
        w,
        "    <light pos=\"0 0 6\" dir=\"0 0 -1\"/>\n    <body name=\"payload\" pos=\"{}\" quat=\"{}\">",
        v3(&initial.position),
        quat(&initial.rotation)
    )
    .map_err(fail)?;
    writeln!(w, "      <freejoint name=\"payload\"/>").map_err(fail)?;
    writeln!(w, "      {}", inertial(&scenario.payload)).map_err(fail)?;
    if parts.drawing {
        let payload = box_geom(&scenario.payload, PAYLOAD_RGBA);
        writeln!(w, "      {payload}").map_err(fail)?;
    }
    writeln!(
        w,
        "      <site name=\"P_s\" size=\"0.03\" rgba=\"1 0 0 1\"/>"
    )
    .map_err(fail)?;
    for (i, (vehicle, mount)) in team.iter().enumerate() {
        writeln!(
            w,
            "      <body name=\"agent{i}\" pos=\"{}\" quat=\"{}\">",
            v3(&mount.centre),
            quat(&mount.rotation)
        )
        .map_err(fail)?;
        writeln!(w, "        {}", inertial(&vehicle.body)).map_err(fail)?;
        if parts.drawing {
            for g in vehicle_geoms(vehicle) {
                writeln!(w, "        {g}").map_err(fail)?;
            }
        }
        for (j, a) in vehicle.actuators.iter().enumerate() {
            let (position, axis) = site(a);
            writeln!(
                w,
                "        <site name=\"agent{i}_u{j}\" pos=\"{}\" zaxis=\"{}\" size=\"0.02\"/>",
                v3(&position),
                v3(&axis)
            )
            .map_err(fail)?;
        }
        writeln!(w, "      </body>").map_err(fail)?;
    }
    writeln!(w, "    </body>\n  </worldbody>").map_err(fail)?;
    if parts.actuators {
        writeln!(w, "  <actuator>").map_err(fail)?;
        for (i, (vehicle, _)) in team.iter().enumerate() {
            for (j, a) in vehicle.actuators.iter().enumerate() {
                writeln!(w, "    {}", actuator(i, j, a, scenario.actuators.lag)).map_err(fail)?;
            }
        }
        writeln!(w, "  </actuator>").map_err(fail)?;
    }
    let (qpos, qvel) = free_joint(&initial);
    writeln!(
        w,
        "  <keyframe>\n    <key name=\"initial\" qpos=\"{}\" qvel=\"{}\"/>\n  </keyframe>\n</mujoco>",
        numbers(&qpos),
        numbers(&qvel)
    )
    .map_err(fail)?;
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cotransport_model::strategies::{cases, rotation, vector3};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(cases(256))]

        /// The payload's drawn box is the box with its inertia: a uniform box of any sides,
        /// orientation and centre gives back its own centre, sides and inertia
        /// `R diag(m (b² + c²)/12, …) Rᵀ`.
        #[test]
        fn the_inertia_box_of_a_box_is_the_box(
            mass in 0.1f64..50.0,
            half in proptest::array::uniform3(0.01f64..2.0),
            r in rotation(),
            com in vector3(1.0),
        ) {
            let [a, b, c] = half.map(|h| 2.0 * h);
            let principal = Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (mass / 12.0);
            let j = r.matrix() * Matrix3::from_diagonal(&principal) * r.matrix().transpose();
            let p = InertialParams::new(mass, com, j).unwrap();
            let (centre, axes, h) = inertia_box(&p);
            prop_assert!((centre - com).norm() < 1e-15);
            prop_assert!(axes.matrix().determinant() > 0.0);
            let back = Vector3::new(
                h.y * h.y + h.z * h.z,
                h.x * h.x + h.z * h.z,
                h.x * h.x + h.y * h.y,
            ) * (mass / 3.0);
            let j_back = axes.matrix() * Matrix3::from_diagonal(&back) * axes.matrix().transpose();
            prop_assert!((j_back - j).norm() <= 1e-9 * j.norm(), "{j_back} vs {j}");
            let mut sorted = [h.x, h.y, h.z];
            let mut given = half;
            sorted.sort_by(f64::total_cmp);
            given.sort_by(f64::total_cmp);
            for (x, y) in sorted.iter().zip(&given) {
                prop_assert!((x - y).abs() <= 1e-6 * y.max(1.0), "{sorted:?} vs {given:?}");
            }
        }
    }

    #[test]
    fn every_builtin_has_a_body_per_agent_and_a_site_per_actuator() {
        for (name, _) in crate::scenario::BUILTIN {
            let s = Scenario::builtin(name).unwrap();
            let xml = scene(&s).unwrap();
            assert_eq!(xml.matches("<body ").count(), 1 + s.agents.len(), "{name}");
            assert_eq!(xml.matches("<freejoint").count(), 1);
            let actuators: usize = s
                .team()
                .unwrap()
                .iter()
                .map(|(v, _)| v.actuators.len())
                .sum();
            assert_eq!(xml.matches("<site name=\"agent").count(), actuators);
            assert_eq!(xml.matches("<general name=\"agent").count(), actuators);
            assert_eq!(
                xml.matches("dyntype=\"filter\"").count(),
                if s.actuators.lag > 0.0 { actuators } else { 0 },
                "{name}"
            );
            assert!(xml.contains(&format!("timestep=\"{}\"", s.physics_step)));
            let (qpos, qvel) = free_joint(&s.initial_state());
            assert!(
                xml.contains(&format!(
                    "<key name=\"initial\" qpos=\"{}\" qvel=\"{}\"/>",
                    numbers(&qpos),
                    numbers(&qvel)
                )),
                "{name}"
            );
        }
    }

    /// Leaving parts out removes their lines and nothing else: the bodies, inertias, sites and
    /// keyframe are the whole scene's.
    #[test]
    fn a_scene_without_parts_is_the_whole_scene_without_their_lines() {
        for (name, _) in crate::scenario::BUILTIN {
            let s = Scenario::builtin(name).unwrap();
            let whole = scene(&s).unwrap();
            let bare = scene_with(
                &s,
                Parts {
                    actuators: false,
                    drawing: false,
                },
            )
            .unwrap();
            let kept: Vec<&str> = whole
                .lines()
                .filter(|l| {
                    let l = l.trim_start();
                    !(l.starts_with("<geom ")
                        || l.starts_with("<general ")
                        || l.contains("actuator>"))
                })
                .collect();
            assert_eq!(kept, bare.lines().collect::<Vec<_>>(), "{name}");
            assert!(!bare.contains("<geom ") && !bare.contains("<actuator>"));
        }
    }

    /// The keyframe's twist is the scenario's: the detumble's client spins in it.
    #[test]
    fn the_keyframe_carries_the_initial_twist() {
        let s = Scenario::builtin("tug-detumble").unwrap();
        let initial = s.initial_state();
        let (_, qvel) = free_joint(&initial);
        let w_body = Vector3::new(qvel[3], qvel[4], qvel[5]);
        let w_world = initial.rotation * w_body;
        assert!((w_world - initial.twist.fixed_rows::<3>(3)).norm() < 1e-15);
        assert!(
            w_body.norm() > 0.1,
            "the client spins at {} rad/s",
            w_body.norm()
        );
    }
}
