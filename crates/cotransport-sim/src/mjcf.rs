//! A scenario as a MuJoCo scene (MJCF), for MuJoCo's viewer and for the `mujoco` plant.
//!
//! One free body `payload` whose frame origin is `P_s` (so MuJoCo's free-joint position is `p`)
//! carries the payload's inertia about its centre of mass; each vehicle is a child body
//! `agent<i>` welded to it (no joint) at its mount, with its own inertia, a marker geom and one
//! site per actuator (`agent<i>_u<j>`, z axis along the thrust or spin axis). Geoms have no
//! contact and no mass (the `<inertial>` elements set the masses). RK4 at the scenario's
//! physics step; gravity from the scenario. The keyframe `initial` holds the scenario's initial
//! state (`qpos`: position and quaternion; `qvel`: velocity in the world frame and angular
//! velocity in the payload frame, MuJoCo's free-joint convention), so MuJoCo's viewer starts
//! where the mission starts (a spinning client spins). Numbers are written in shortest
//! round-trip form.

use std::fmt::Write;

use cotransport_alloc::Actuator;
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

/// The MJCF text of `scenario`, starting at its initial pose, with its initial state as the
/// keyframe `initial`.
pub fn scene(scenario: &Scenario) -> Result<String, SimError> {
    scenario.validate()?;
    let team = scenario.team()?;
    let initial = scenario.initial_state();
    let mut x = String::new();
    let w = &mut x;
    let fail = |e: std::fmt::Error| SimError::invalid("mjcf", e.to_string());
    // Half sizes of the payload's marker box: the extent of the grasp points.
    let half = team.iter().fold(Vector3::repeat(0.05), |h, (_, m)| {
        h.zip_map(&m.centre.abs(), |a: f64, b: f64| a.max(b * 0.8))
    });
    writeln!(w, "<mujoco model=\"{}\">", scenario.name).map_err(fail)?;
    writeln!(
        w,
        "  <!-- cotransport scene: {}. P_s is the payload body's frame origin. -->",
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
    writeln!(
        w,
        "      <geom type=\"box\" size=\"{} {} 0.02\" contype=\"0\" conaffinity=\"0\" mass=\"0\" rgba=\"0.7 0.7 0.75 0.6\"/>",
        half.x, half.y
    )
    .map_err(fail)?;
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
        writeln!(
            w,
            "        <geom type=\"sphere\" size=\"0.08\" contype=\"0\" conaffinity=\"0\" mass=\"0\" rgba=\"0.2 0.4 0.9 1\"/>"
        )
        .map_err(fail)?;
        for (j, a) in vehicle.actuators.iter().enumerate() {
            let (position, axis) = match *a {
                Actuator::Rotor { position, axis, .. } => (position, axis.into_inner()),
                Actuator::Thruster {
                    position,
                    direction,
                    ..
                } => (position, direction.into_inner()),
                Actuator::ReactionWheel { axis, .. } => (Vector3::zeros(), axis.into_inner()),
            };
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
