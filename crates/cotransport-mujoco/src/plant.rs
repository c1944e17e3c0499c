//! The [`Plant`] on MuJoCo 3.17 (crate `mujoco-rs`): the scene of [`mjcf::scene`], stepped by
//! MuJoCo's RK4, driven one of two ways ([`Drive`]).
//!
//! **Actuators** (`mujoco-actuated`): each vehicle's commands go to `data.ctrl` of the scene's
//! actuators once per control tick and MuJoCo computes the forces (its site transmissions, gears
//! and, with an actuator lag, its first-order filters). The forces are body-fixed, as on the
//! rigid plant, and the scene's moment arms are the effectiveness matrices, so without lag the two
//! plants differ only by their integrators. MuJoCo's clamp of controls to `ctrlrange` is switched
//! off in the plant: the allocator's commands are within the range by construction, and a lost
//! actuator's 0 (below a rotor's idle speed) must stay 0, not become idle thrust. On the first
//! tick the filters start at their commands, as the rigid plant's lag does.
//!
//! **Wrenches** (`mujoco`): each vehicle's wrench (after the scenario's own lag model) goes into
//! `xfrc_applied` of its body (world frame, about the body's centre of mass) before every physics
//! step, for callers who drive the plant with wrenches rather than commands (the open-loop
//! replays). MuJoCo holds that world-frame wrench over the step while body-fixed actuators (and
//! our plant) hold it in the body frame; rotating it with the attitude predicted for the step's
//! midpoint makes the difference second order in the step (from the step's start it was first
//! order: 2.9 cm over 10 s of the hexarotor mission).
//!
//! The plants compile the scene without its drawing geoms, and the wrench-driven one without
//! actuators ([`mjcf::Parts`]): MuJoCo places every geom and computes every actuator's
//! transmission at each RK4 stage, which took the 9-thruster tugs' mission from 0.34 s to 0.9 s.
//!
//! State mapping: the payload body's frame origin is `P_s`, so the free joint's `qpos[0..3]` is
//! `p` and `qvel[0..3]` is `ṗ` (world); `qpos[3..7]` is `R` as a quaternion `(w, x, y, z)` and
//! `qvel[3..6]` is the angular velocity in the body frame.

use cotransport_model::dynamics::{angular, linear, stack};
use cotransport_model::{BodyState, InertialParams, RigidBody};
use cotransport_sim::{Mount, Plant, Scenario, SimError, mjcf};
use mujoco_rs::prelude::{MjData, MjModel, MjtDisableBit, MjtObjBase};
use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3, Vector6};

/// What moves the vehicles (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// The scene's actuators, from [`Plant::command`]'s commands (`mujoco-actuated`).
    Actuators,
    /// Each vehicle's wrench from [`Plant::step`] through `xfrc_applied` (`mujoco`).
    Wrenches,
}

/// The MuJoCo plant of a scenario.
pub struct MujocoPlant {
    data: MjData<Box<MjModel>>,
    drive: Drive,
    /// Per vehicle, its actuators' ids in the model (`ctrl` indices), in the allocator's order
    /// (none when driven by wrenches).
    actuators: Vec<Vec<usize>>,
    /// Whether a step has been taken (before it, commands also set the filters' states).
    stepped: bool,
    mounts: Vec<Mount>,
    /// Each vehicle's centre of mass in its own frame, m.
    vehicle_com: Vec<Vector3<f64>>,
    body: RigidBody,
    step: f64,
}

impl std::fmt::Debug for MujocoPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MujocoPlant")
            .field("drive", &self.drive)
            .field("mounts", &self.mounts)
            .field("step", &self.step)
            .finish_non_exhaustive()
    }
}

impl MujocoPlant {
    /// Compiles the scenario's scene and sets the initial state.
    pub fn new(
        scenario: &Scenario,
        params: &InertialParams,
        initial: &BodyState,
        drive: Drive,
    ) -> Result<Self, SimError> {
        let parts = mjcf::Parts {
            actuators: drive == Drive::Actuators,
            drawing: false,
        };
        let xml = mjcf::scene_with(scenario, parts)?;
        let mut model = MjModel::from_xml_string(&xml)
            .map_err(|e| SimError::invalid("mujoco", format!("the scene does not compile: {e}")))?;
        model.opt_mut().disableflags |= MjtDisableBit::mjDSBL_CLAMPCTRL as i32;
        let team = scenario.team()?;
        let actuators = team
            .iter()
            .enumerate()
            .filter(|_| parts.actuators)
            .map(|(i, (v, _))| {
                (0..v.actuators.len())
                    .map(|j| {
                        model
                            .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &format!("agent{i}_u{j}"))
                            .ok_or_else(|| {
                                SimError::invalid(
                                    "mujoco",
                                    format!("the scene has no actuator agent{i}_u{j}"),
                                )
                            })
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut data = MjData::new(Box::new(model));
        let (qpos, qvel) = mjcf::free_joint(initial);
        data.qpos_mut()[..7].copy_from_slice(&qpos);
        data.qvel_mut()[..6].copy_from_slice(&qvel);
        data.forward();
        Ok(Self {
            data,
            drive,
            actuators,
            stepped: false,
            vehicle_com: team.iter().map(|(v, _)| v.body.com()).collect(),
            mounts: team.into_iter().map(|(_, m)| m).collect(),
            body: RigidBody::new(params, scenario.gravity),
            step: scenario.physics_step,
        })
    }

    /// A factory for [`cotransport_sim::Mission::with_plant`].
    pub fn factory(
        scenario: &Scenario,
        drive: Drive,
    ) -> impl Fn(&InertialParams, &[Mount], &BodyState) -> Result<Box<dyn Plant>, SimError> + '_
    {
        move |params, _, initial| {
            Ok(Box::new(Self::new(scenario, params, initial, drive)?) as Box<dyn Plant>)
        }
    }

    fn rotation(&self) -> Rotation3<f64> {
        let q = &self.data.qpos()[3..7];
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
            .to_rotation_matrix()
    }
}

impl Plant for MujocoPlant {
    fn name(&self) -> &'static str {
        match self.drive {
            Drive::Actuators => "mujoco-actuated",
            Drive::Wrenches => "mujoco",
        }
    }

    fn state(&self) -> BodyState {
        let r = self.rotation();
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        BodyState {
            position: Vector3::new(qpos[0], qpos[1], qpos[2]),
            rotation: r,
            twist: stack(
                &Vector3::new(qvel[0], qvel[1], qvel[2]),
                &(r * Vector3::new(qvel[3], qvel[4], qvel[5])),
            ),
        }
    }

    fn body(&self) -> RigidBody {
        self.body
    }

    fn set_body(&mut self, _params: &InertialParams) -> Result<(), SimError> {
        Err(SimError::invalid(
            "events",
            "payload-mass events are not supported on the MuJoCo plant",
        ))
    }

    fn step(&mut self, vehicle_wrenches: &[Vector6<f64>], dt: f64) -> Result<(), SimError> {
        if vehicle_wrenches.len() != self.mounts.len() {
            return Err(SimError::invalid(
                "vehicle_wrenches",
                format!(
                    "has {} entries for {} vehicles",
                    vehicle_wrenches.len(),
                    self.mounts.len()
                ),
            ));
        }
        if (dt - self.step).abs() > 1e-12 * self.step {
            return Err(SimError::invalid(
                "dt",
                format!("{dt} s differs from the scene's timestep {} s", self.step),
            ));
        }
        if self.drive == Drive::Actuators {
            self.data.step();
            self.stepped = true;
            return Ok(());
        }
        // Hold the wrench at the attitude of the step's midpoint (predicted from the current
        // angular velocity): MuJoCo keeps `xfrc_applied` fixed in the world frame over the step,
        // the actuators keep it fixed in the body frame; the midpoint makes the difference second
        // order in the step instead of first.
        let r = cotransport_model::so3::exp(&(angular(&self.state().twist) * (0.5 * dt)))
            * self.rotation();
        let xfrc = self.data.xfrc_applied_mut();
        for (i, ((w, m), com)) in vehicle_wrenches
            .iter()
            .zip(&self.mounts)
            .zip(&self.vehicle_com)
            .enumerate()
        {
            let to_world = r * m.rotation;
            let f = to_world * linear(w);
            // The wrench is about the vehicle frame's origin; MuJoCo applies it at the body's
            // centre of mass, `com` from that origin: τ_C = τ_O + (O − C) × f.
            let tau = to_world * angular(w) + (to_world * -com).cross(&f);
            xfrc[mjcf::agent_body(i)] = [f.x, f.y, f.z, tau.x, tau.y, tau.z];
        }
        self.data.step();
        Ok(())
    }

    fn command(&mut self, vehicle: usize, commands: &[f64]) -> Result<(), SimError> {
        if self.drive != Drive::Actuators {
            return Ok(());
        }
        let ids = self.actuators.get(vehicle).ok_or_else(|| {
            SimError::invalid(
                "vehicle",
                format!(
                    "{vehicle} is not one of the {} vehicles",
                    self.actuators.len()
                ),
            )
        })?;
        if commands.len() != ids.len() {
            return Err(SimError::invalid(
                "commands",
                format!(
                    "has {} entries for vehicle {vehicle}'s {} actuators",
                    commands.len(),
                    ids.len()
                ),
            ));
        }
        let ctrl = self.data.ctrl_mut();
        for (&id, &u) in ids.iter().zip(commands) {
            ctrl[id] = u;
        }
        if !self.stepped {
            let actadr: Vec<i32> = ids
                .iter()
                .map(|&id| self.data.model().actuator_actadr()[id])
                .collect();
            let act = self.data.act_mut();
            for (&adr, &u) in actadr.iter().zip(commands) {
                if adr >= 0 {
                    act[adr as usize] = u;
                }
            }
        }
        Ok(())
    }
}
