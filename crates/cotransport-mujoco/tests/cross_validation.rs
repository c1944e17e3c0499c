//! Our rigid plant against MuJoCo 3.17 (feature `mujoco`; run `scripts/setup-mujoco.sh` first).
//!
//! 1. Open loop: the vehicle wrenches of a recorded mission (10 s) replayed on both plants from
//!    the same initial state give the same motion. MuJoCo holds `xfrc_applied` fixed in the world
//!    frame over a step while the actuators (and our plant) hold it in the body frame; the MuJoCo
//!    plant applies it at the step's predicted mid-point attitude, which leaves a difference of
//!    second order in the step (MuJoCo's RK4 itself converges at second order on a free body).
//!    So the test checks both size and order: at 1 ms the largest differences must be below
//!    1e-5 m and 1e-6 rad (measured 4.8e-6 m, 3.2e-8 rad on the hexarotor mission), and halving
//!    the step must divide them by 4 ± 0.5 (measured 4.0). Without the mid-point the difference
//!    was 2.9 cm and first order (ratio 2.0).
//! 2. Closed loop: both paper missions on MuJoCo track, survive the loss and estimate the mass as
//!    on our plant.
//! 3. Every built-in's exported scene compiles with our masses, and its keyframe is our initial
//!    state.

use cotransport_model::BodyState;
use cotransport_model::dynamics::twist_rotation;
use cotransport_model::so3::log;
use cotransport_mujoco::{Drive, MujocoPlant};
use cotransport_sim::mission::{Mission, Outcome};
use cotransport_sim::report::summarise;
use cotransport_sim::{Plant, RigidPlant, Scenario};
use nalgebra::Vector6;

/// The largest position (m) and attitude (rad) difference between two state sequences.
fn difference(a: &[BodyState], b: &[BodyState]) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(p, r), (x, y)| {
        (
            f64::max(p, (x.position - y.position).norm()),
            f64::max(r, log(&(x.rotation.inverse() * y.rotation)).norm()),
        )
    })
}

fn replay(
    plant: &mut dyn Plant,
    wrenches: &[Vec<Vector6<f64>>],
    substeps: usize,
    h: f64,
) -> Vec<BodyState> {
    let mut states = vec![plant.state()];
    for tick in wrenches {
        for _ in 0..substeps {
            plant.step(tick, h).unwrap();
        }
        states.push(plant.state());
    }
    states
}

#[test]
fn open_loop_replay_agrees() {
    for name in ["paper-tug", "paper-hexarotor"] {
        let mut s = Scenario::builtin(name).unwrap();
        s.duration = 10.0;
        s.events.clear();
        let outcome = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        let team = s.team().unwrap();
        // Each tick's vehicle wrenches (constant over the tick without lag).
        let wrenches: Vec<Vec<Vector6<f64>>> = outcome
            .ticks
            .iter()
            .map(|t| {
                t.agents
                    .iter()
                    .zip(&team)
                    .map(|(a, (_, m))| {
                        twist_rotation(&(t.state.rotation * m.rotation)).transpose() * a.realised
                    })
                    .collect()
            })
            .collect();
        let mission = Mission::new(&s).unwrap();
        let params = mission.plant().body();
        let params =
            cotransport_model::InertialParams::from_vector(&params.parameter_vector()).unwrap();
        let initial = s.initial_state();
        let mounts: Vec<_> = team.iter().map(|(_, m)| *m).collect();
        let at_step = |h: f64| {
            let mut fine = s.clone();
            fine.physics_step = h;
            let n = fine.substeps();
            let mut rigid = RigidPlant::new(&params, s.gravity, mounts.clone(), &initial).unwrap();
            let mut mujoco = MujocoPlant::new(&fine, &params, &initial, Drive::Wrenches).unwrap();
            let a = replay(&mut rigid, &wrenches, n, h);
            let b = replay(&mut mujoco, &wrenches, n, h);
            let d = difference(&a, &b);
            (a, d)
        };
        let (a, (dp, dr)) = at_step(s.physics_step);
        let (_, (dp2, dr2)) = at_step(s.physics_step / 2.0);
        eprintln!(
            "{name}: open loop over 10 s, largest difference {dp:.3e} m, {dr:.3e} rad at {} s; {dp2:.3e} m, {dr2:.3e} rad at half the step",
            s.physics_step
        );
        assert!(dp <= 1e-5 && dr <= 1e-6, "{name}: {dp} m, {dr} rad");
        for ratio in [dp / dp2, dr / dr2] {
            assert!(
                (3.5..=4.5).contains(&ratio),
                "{name}: halving the step divided the difference by {ratio}"
            );
        }
        // Against the recorded mission itself, our replay is the same computation.
        let recorded: Vec<BodyState> = outcome.ticks.iter().map(|t| t.state).collect();
        let (dp, dr) = difference(&a, &recorded);
        assert!(
            dp <= 1e-12 && dr <= 1e-12,
            "{name}: replay drifted {dp} m, {dr} rad"
        );
    }
}

fn closed_loop(s: &Scenario, drive: Drive) -> (Outcome, Outcome) {
    let rigid = Mission::new(s).unwrap().run(&mut |_, _| {}).unwrap();
    let factory = MujocoPlant::factory(s, drive);
    let mujoco = Mission::with_plant(s, &factory)
        .unwrap()
        .run(&mut |_, _| {})
        .unwrap();
    (rigid, mujoco)
}

fn states(o: &Outcome) -> Vec<BodyState> {
    o.ticks.iter().map(|t| t.state).collect()
}

#[test]
fn paper_missions_reach_the_same_outcomes_on_mujoco() {
    for name in ["paper-tug", "paper-hexarotor"] {
        let s = Scenario::builtin(name).unwrap();
        let (rigid, mujoco) = closed_loop(&s, Drive::Wrenches);
        let (a, b) = (
            summarise(&s, "rigid", &rigid),
            summarise(&s, "mujoco", &mujoco),
        );
        let (dp, dr) = difference(&states(&rigid), &states(&mujoco));
        eprintln!(
            "{name}: closed loop over {} s, largest difference {dp:.3e} m, {dr:.3e} rad",
            s.duration
        );
        for (pa, pb) in a.phases.iter().zip(&b.phases) {
            assert!(
                pb.position_final <= 0.02 && pb.attitude_final <= 0.02,
                "{name} on mujoco: {pb:?}"
            );
            assert!(
                (pa.position_final - pb.position_final).abs() <= 1e-3,
                "{name}: {pa:?} vs {pb:?}"
            );
        }
        let mass = |x: &cotransport_sim::Summary| x.team_estimate[0].1;
        assert!(
            (mass(&a) - mass(&b)).abs() <= 0.01 * mass(&a),
            "{name}: Σm̂ {} vs {}",
            mass(&a),
            mass(&b)
        );
        assert_eq!(a.saturation.feasible, b.saturation.feasible, "{name}");
        assert!(dp <= 1e-5 && dr <= 1e-6, "{name}: {dp} m, {dr} rad");
    }
}

/// MuJoCo's own actuators fly the paper missions (30 s, the loss at 10 s) as the rigid plant
/// does: body-fixed forces through the scene's moment arms leave only the integrators'
/// difference.
#[test]
fn mujocos_actuators_fly_the_paper_missions_as_the_rigid_plant() {
    for name in ["paper-tug", "paper-hexarotor"] {
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(s.actuators.lag, 0.0, "{name}");
        let (rigid, mujoco) = closed_loop(&s, Drive::Actuators);
        let (dp, dr) = difference(&states(&rigid), &states(&mujoco));
        eprintln!(
            "{name}: closed loop on MuJoCo's actuators over {} s, largest difference {dp:.3e} m, {dr:.3e} rad",
            s.duration
        );
        assert!(s.duration >= 30.0);
        assert!(dp <= 1e-6 && dr <= 1e-6, "{name}: {dp} m, {dr} rad");
    }
}

/// With an actuator lag MuJoCo's filters and the rigid plant's lag agree to second order in the
/// physics step: the difference shrinks about fourfold when the step halves.
#[test]
fn lagged_actuators_agree_to_second_order_in_the_step() {
    let mut s = Scenario::builtin("paper-hexarotor").unwrap();
    s.duration = 12.0;
    s.actuators.lag = 0.03;
    let gap = |h: f64| {
        let mut fine = s.clone();
        fine.physics_step = h;
        let (rigid, mujoco) = closed_loop(&fine, Drive::Actuators);
        difference(&states(&rigid), &states(&mujoco))
    };
    let (dp, dr) = gap(s.physics_step);
    let (dp2, dr2) = gap(s.physics_step / 2.0);
    eprintln!(
        "lag 30 ms: largest difference {dp:.3e} m, {dr:.3e} rad at {} s; {dp2:.3e} m, {dr2:.3e} rad at half the step",
        s.physics_step
    );
    for ratio in [dp / dp2, dr / dr2] {
        assert!(
            (3.5..=4.5).contains(&ratio),
            "halving the step divided the difference by {ratio}"
        );
    }
}

/// Every built-in's exported scene compiles in MuJoCo with the payload, one body per agent, and
/// the masses of our composite.
#[test]
fn exported_scenes_compile_with_our_masses() {
    use cotransport_mujoco::mujoco_rs::prelude::MjModel;
    for (name, _) in cotransport_sim::scenario::BUILTIN {
        let s = Scenario::builtin(name).unwrap();
        let xml = cotransport_sim::mjcf::scene(&s).unwrap();
        let model = MjModel::from_xml_string(&xml).unwrap();
        let masses = model.body_mass();
        assert_eq!(
            masses.len(),
            2 + s.agents.len(),
            "{name}: world, payload, agents"
        );
        let total: f64 = masses.iter().sum();
        let ours = Mission::new(&s).unwrap().plant().body().mass;
        assert!(
            (total - ours).abs() <= 1e-12 * ours,
            "{name}: {total} vs {ours}"
        );
    }
}

/// MuJoCo reads the exported keyframe as the scenario's initial state: after a reset to key 0
/// its own kinematics give our initial position and world angular velocity.
#[test]
fn the_keyframe_starts_mujoco_in_the_initial_state() {
    use cotransport_mujoco::mujoco_rs::prelude::{MjData, MjModel};
    for (name, _) in cotransport_sim::scenario::BUILTIN {
        // Tilted and turning about an axis off the tilt's, so a twist in the wrong frame shows.
        let mut s = Scenario::builtin(name).unwrap();
        s.initial.attitude = [0.3, -0.2, 0.5];
        s.initial.angular_velocity = [0.1, 0.2, -0.15];
        s.initial.velocity = [0.05, -0.02, 0.01];
        let xml = cotransport_sim::mjcf::scene(&s).unwrap();
        let model = MjModel::from_xml_string(&xml).unwrap();
        let mut data = MjData::new(&model);
        data.reset_keyframe(0).unwrap();
        data.forward();
        let initial = s.initial_state();
        let xpos = data.xpos()[1];
        let dp = (nalgebra::Vector3::from(xpos) - initial.position).norm();
        // cvel: world-frame (angular; linear at the subtree's centre of mass).
        let w = nalgebra::Vector3::new(data.cvel()[1][0], data.cvel()[1][1], data.cvel()[1][2]);
        let dw = (w - initial.twist.fixed_rows::<3>(3)).norm();
        assert!(dp <= 1e-12 && dw <= 1e-12, "{name}: {dp} m, {dw} rad/s");
    }
}

/// The largest gap, relative to the column's size, between MuJoCo's wrench per unit control of
/// each actuator (its moment arms on the free joint after `mj_forward`: force in the world frame,
/// torque about `P_s` in the payload frame) and the allocation crate's effectiveness column
/// carried to `P_s` by the vehicle's mount; and whether every `ctrlrange` is the command range.
fn moment_arm_gap(s: &Scenario, xml: &str) -> (f64, bool) {
    use cotransport_mujoco::mujoco_rs::prelude::{MjData, MjModel, MjtObjBase};
    let model = MjModel::from_xml_string(xml).unwrap();
    let mut data = MjData::new(&model);
    data.reset_keyframe(0).unwrap();
    data.forward();
    let r = s.initial_state().rotation;
    let (rownnz, rowadr, colind, moment) = (
        data.moment_rownnz(),
        data.moment_rowadr(),
        data.moment_colind(),
        data.actuator_moment(),
    );
    let (mut gap, mut ranges) = (0.0f64, true);
    for (i, (vehicle, mount)) in s.team().unwrap().iter().enumerate() {
        for (j, a) in vehicle.actuators.iter().enumerate() {
            let id = model
                .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &format!("agent{i}_u{j}"))
                .unwrap();
            let mut arm = Vector6::zeros();
            for k in rowadr[id] as usize..(rowadr[id] + rownnz[id]) as usize {
                arm[colind[k] as usize] = moment[k];
            }
            let force = r.inverse() * arm.fixed_rows::<3>(0).into_owned();
            let torque = arm.fixed_rows::<3>(3).into_owned();
            let column = a.column();
            let f = mount.rotation * column.fixed_rows::<3>(0).into_owned();
            let t =
                mount.rotation * column.fixed_rows::<3>(3).into_owned() + mount.centre.cross(&f);
            let expected = Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
            let ours = Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z);
            gap = gap.max((ours - expected).norm() / expected.norm());
            ranges &= model.actuator_ctrlrange()[id] == a.bounds();
        }
    }
    (gap, ranges)
}

/// MuJoCo's actuator moment arms in every built-in's scene are the allocation crate's
/// effectiveness matrix (each column carried to `P_s`), and its control ranges the command
/// ranges; a scene with one rotor's drag torque reversed is caught.
#[test]
fn the_scenes_actuators_are_the_effectiveness_matrix() {
    for (name, _) in cotransport_sim::scenario::BUILTIN {
        let mut s = Scenario::builtin(name).unwrap();
        s.initial.attitude = [0.3, -0.2, 0.5];
        let xml = cotransport_sim::mjcf::scene(&s).unwrap();
        let (gap, ranges) = moment_arm_gap(&s, &xml);
        eprintln!("{name}: moment arms against B, largest relative gap {gap:.2e}");
        assert!(gap <= 1e-12, "{name}: {gap}");
        assert!(ranges, "{name}: a ctrlrange is not the command range");
    }
    let s = Scenario::builtin("paper-hexarotor").unwrap();
    let xml = cotransport_sim::mjcf::scene(&s).unwrap();
    let start = xml.find("gear=\"0 0 ").unwrap();
    let gear: Vec<f64> = xml[start + 6..]
        .split('"')
        .next()
        .unwrap()
        .split(' ')
        .map(|x| x.parse().unwrap())
        .collect();
    let original = format!(
        "gear=\"{}\"",
        gear.iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    );
    let reversed = format!("gear=\"0 0 {} 0 0 {}\"", gear[2], -gear[5]);
    let broken = xml.replacen(&original, &reversed, 1);
    assert_ne!(broken, xml);
    let (gap, _) = moment_arm_gap(&s, &broken);
    assert!(gap > 1e-3, "the reversed drag torque was not caught: {gap}");
}
