//! The controller as a component, for a caller's own loop (another simulator, hardware): each
//! robot's onboard controller — its adaptive law with its estimates (docs/model.md §4) and its own
//! allocator (§5) — stepped on the measured payload state, with no communication between robots.
//!
//! A [`Robot`] takes the measured pose and twist of the payload (`P_s`, world frame) and the
//! reference, and returns the wrench it wants about its own centre of mass, that wrench in its
//! vehicle frame, the actuator commands its allocator found for it (with the allocation status
//! and what was left unrealised; [`Robot::speeds`] gives the rotor speeds when asked), and its
//! estimates after the tick's update.
//! A [`Team`] holds a scenario's robots and steps the living ones. The plant, losing a robot,
//! actuator faults and the reference's clock are the caller's; [`crate::Mission`] steps the same
//! robots on its own plant.
//!
//! ```
//! use cotransport_sim::component::Team;
//! use cotransport_sim::Scenario;
//!
//! let scenario = Scenario::builtin("paper-hexarotor")?; // the default mission
//! let mut team = Team::from_scenario(&scenario)?;
//! let state = scenario.initial_state();
//! let steps = team.step(&state, &team.reference(0.0))?;
//! let first = steps[0].as_ref().expect("alive");
//! assert_eq!(first.allocation.commands.len(), 6); // a hexarotor's six rotors
//! let speeds = team.robots()[0].speeds(&first.allocation.commands); // √u, rad/s
//! assert!(speeds.iter().zip(first.allocation.commands.iter()).all(|(w, u)| *w == Some(u.sqrt())));
//! team.lose(0);
//! assert!(team.step(&state, &team.reference(0.01))?[0].is_none());
//! # Ok::<(), cotransport_sim::SimError>(())
//! ```

use cotransport_alloc::{
    Actuator, Allocation, AllocationProblem, Allocator, SaturationLog, Vehicle, saturation,
};
use cotransport_control::{
    Agent, AgentOptions, EstimateBounds, Estimates, Gains, LawOutput, Trajectory,
};
use cotransport_model::dynamics::twist_rotation;
use cotransport_model::{BodyState, ParamVector, Reference};
use nalgebra::{DVector, SMatrix, Vector3, Vector6};

use crate::error::SimError;
use crate::plant::Mount;
use crate::scenario::Scenario;

/// Builds agent `i`'s allocator from its vehicle's allocation problem (effectiveness, bounds and
/// the scenario's weights): a caller's method in place of the scenario's `[allocation] method`.
/// The allocator must be for the problem's actuators; its [`Allocator::name`] names the method
/// in reports.
pub type AllocatorFactory<'a> =
    &'a (dyn Fn(usize, AllocationProblem) -> Result<Box<dyn Allocator + Send>, SimError> + Sync);

/// One robot's onboard controller: its adaptive law and estimates, its allocator, and how it is
/// mounted on the payload.
pub struct Robot {
    agent: Agent,
    allocator: Box<dyn Allocator + Send>,
    mount: Mount,
    /// Whether each actuator is a rotor (its command is ω², rad²/s²).
    rotor: Vec<bool>,
    /// Control period, s.
    period: f64,
}

/// What one robot's tick gives back.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotStep {
    /// The wrench it asks for about its own centre of mass, world frame, N and N m.
    pub desired: Vector6<f64>,
    /// The same wrench in its vehicle frame (what its allocator was given), N and N m.
    pub vehicle_wrench: Vector6<f64>,
    /// Its allocator's answer: commands (rotor: ω², rad²/s²; thruster: N; wheel: N m), the
    /// realised and unrealised wrench (vehicle frame), bounds, status and iterations. The rotor
    /// speeds are [`Robot::speeds`] of the commands.
    pub allocation: Allocation,
    /// The fraction `κ` of `K`'s torque block its damping used (1 but under margin-aware
    /// feedback).
    pub kappa: f64,
    /// Its estimates after this tick's update (the next tick's law uses them).
    pub estimates: Estimates,
}

impl Robot {
    /// A robot of `vehicle` mounted as `mount`, with its `agent` (gains, estimates, options) and
    /// `allocator`, run every `period` seconds. Refuses a non-positive or non-finite period and
    /// an allocator for another number of actuators.
    pub fn new(
        agent: Agent,
        allocator: Box<dyn Allocator + Send>,
        vehicle: &Vehicle,
        mount: Mount,
        period: f64,
    ) -> Result<Self, SimError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(SimError::invalid(
                "period",
                format!("must be a positive number of seconds, not {period}"),
            ));
        }
        let k = allocator.problem().len();
        if k != vehicle.actuators.len() {
            return Err(SimError::invalid(
                "allocator",
                format!(
                    "is for {k} actuators; the vehicle has {}",
                    vehicle.actuators.len()
                ),
            ));
        }
        let rotor = vehicle
            .actuators
            .iter()
            .map(|a| matches!(a, Actuator::Rotor { .. }))
            .collect();
        Ok(Self {
            agent,
            allocator,
            mount,
            rotor,
            period,
        })
    }

    /// Robot `i` of `scenario`, as its missions build it: the agent's gains and first estimates
    /// from `[controller]` (shared per `controller.sharing`), the allocation weights from
    /// `[allocation]` and the allocator from its `method`, or from `allocators` if given. Also
    /// returns the saturation log its allocation problem starts.
    pub(crate) fn of_scenario(
        scenario: &Scenario,
        i: usize,
        vehicle: &Vehicle,
        mount: Mount,
        allocators: Option<AllocatorFactory<'_>>,
    ) -> Result<(Self, SaturationLog), SimError> {
        let c = &scenario.controller;
        let spec = &scenario.agents[i];
        let field = |f: &str| format!("agents[{i}].{f}");
        let effectiveness = vehicle
            .effectiveness()
            .map_err(|e| SimError::invalid(field("vehicle"), e.to_string()))?;
        let problem = AllocationProblem::new(effectiveness, &scenario.allocation.weights)
            .map_err(|e| SimError::invalid("allocation.weights", e.to_string()))?;
        let log = SaturationLog::new(&problem);
        let allocator = match allocators {
            Some(make) => make(i, problem)
                .map_err(|e| SimError::invalid(format!("agents[{i}].allocator"), e.reason()))?,
            None => scenario
                .allocation
                .method
                .build(problem)
                .map_err(|e| SimError::invalid("allocation.method", e.to_string()))?,
        };
        let d0 = Vector3::from(spec.initial_d);
        let (gamma_a, a0) = c.sharing.agent_start(
            &diag(&c.gamma_a),
            &ParamVector::from_column_slice(&c.initial_a),
            &d0,
        );
        let gains = Gains {
            beta: c.beta,
            k: diag(&c.k),
            feedback: c.feedback,
            gamma_a,
            gamma_d: diag(&c.gamma_d),
            kappa_min: c.kappa_min,
        };
        let options = AgentOptions {
            bounds: Some(EstimateBounds {
                mass_max: c.mass_max,
                grasp_centre: d0,
                grasp_radius: c.grasp_error_max,
            }),
            deadband: c.deadband,
            noise: scenario.compensated_noise(),
        };
        let agent = Agent::new(gains, scenario.gravity, Estimates { a: a0, d: d0 }, options)
            .map_err(|e| SimError::invalid("controller", e.to_string()))?;
        let robot = Self::new(agent, allocator, vehicle, mount, scenario.control_period)?;
        Ok((robot, log))
    }

    /// Its adaptive law and estimates.
    pub fn agent(&self) -> &Agent {
        &self.agent
    }

    /// Its allocator.
    pub fn allocator(&self) -> &dyn Allocator {
        self.allocator.as_ref()
    }

    /// How it is mounted on the payload.
    pub fn mount(&self) -> &Mount {
        &self.mount
    }

    /// Control period, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Each rotor's speed `√u` for its command `u` in `commands` (this robot's allocator's
    /// order), rad/s; `None` for thrusters and wheels. Computed when asked, not every tick.
    pub fn speeds(&self, commands: &DVector<f64>) -> Vec<Option<f64>> {
        self.rotor
            .iter()
            .zip(commands.iter())
            .map(|(&rotor, &u)| rotor.then(|| u.max(0.0).sqrt()))
            .collect()
    }

    /// One control tick on the measured payload state (`P_s`, world frame) and the reference:
    /// the law at the current estimates (under margin-aware feedback, the largest `κ` its own
    /// allocator realises), the wrench turned into the vehicle frame with the measured
    /// attitude and allocated, and the estimates' update. Errors name the field and the reason
    /// (a non-finite state, say).
    pub fn step(
        &mut self,
        measured: &BodyState,
        reference: &Reference,
    ) -> Result<RobotStep, SimError> {
        let to_world = twist_rotation(&(measured.rotation * self.mount.rotation));
        let allocator = &mut self.allocator;
        // The last allocation margin-aware feedback accepted is the one of the κ it settles on.
        let mut accepted: Option<Allocation> = None;
        let mut realisable = |out: &LawOutput| {
            let w = to_world.transpose() * out.applied;
            match allocator.allocate(&w) {
                Ok(x) if saturation::realised(&x.residual, &w) => {
                    accepted = Some(x);
                    true
                }
                _ => false,
            }
        };
        let out = self
            .agent
            .step_with(measured, reference, self.period, &mut realisable)
            .map_err(|e| SimError::invalid("controller", e.to_string()))?;
        let vehicle_wrench = to_world.transpose() * out.applied;
        let allocation = match accepted {
            Some(x) => x,
            None => self
                .allocator
                .allocate(&vehicle_wrench)
                .map_err(|e| SimError::invalid("allocation", e.to_string()))?,
        };
        Ok(RobotStep {
            desired: out.applied,
            vehicle_wrench,
            allocation,
            kappa: out.kappa,
            estimates: *self.agent.estimates(),
        })
    }
}

/// A scenario's robots, each stepped on its own (no communication); the caller loses them.
pub struct Team {
    robots: Vec<Robot>,
    alive: Vec<bool>,
    trajectory: Box<dyn Trajectory + Send>,
}

impl Team {
    /// The robots of `scenario`, as its missions build them, and its reference. Refuses
    /// `controller.sharing = "centralized"`: that baseline needs communication (one estimate of
    /// the whole composite, one joint allocation) and flies only as a [`crate::Mission`].
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, SimError> {
        Self::build(scenario, None)
    }

    /// The robots of `scenario` with each allocator built by `allocators` (agent index, its
    /// allocation problem) instead of by `[allocation] method`.
    pub fn with_allocators(
        scenario: &Scenario,
        allocators: AllocatorFactory<'_>,
    ) -> Result<Self, SimError> {
        Self::build(scenario, Some(allocators))
    }

    fn build(
        scenario: &Scenario,
        allocators: Option<AllocatorFactory<'_>>,
    ) -> Result<Self, SimError> {
        scenario.validate()?;
        let sharing = scenario.controller.sharing;
        if sharing.needs_communication() {
            return Err(SimError::invalid(
                "controller.sharing",
                format!(
                    "\"{}\" needs communication (one estimate, one joint allocation): a team \
                     steps each robot on its own; fly it as a Mission",
                    sharing.name()
                ),
            ));
        }
        let mut robots = Vec::with_capacity(scenario.agents.len());
        for (i, (vehicle, mount)) in scenario.team()?.into_iter().enumerate() {
            robots.push(Robot::of_scenario(scenario, i, &vehicle, mount, allocators)?.0);
        }
        Ok(Self {
            alive: vec![true; robots.len()],
            robots,
            trajectory: scenario.trajectory()?,
        })
    }

    /// The scenario's reference at `t` seconds.
    pub fn reference(&self, t: f64) -> Reference {
        self.trajectory.reference(t)
    }

    /// The robots, alive or not.
    pub fn robots(&self) -> &[Robot] {
        &self.robots
    }

    /// The robots, to step one on its own measurement ([`Robot::step`]): each robot holds only
    /// its own law, estimates and allocator, so what one is given never reaches another.
    pub fn robots_mut(&mut self) -> &mut [Robot] {
        &mut self.robots
    }

    /// Whether each robot is alive.
    pub fn alive(&self) -> &[bool] {
        &self.alive
    }

    /// Robot `i` stops for good (it is stepped no more; an index past the team is ignored).
    pub fn lose(&mut self, i: usize) {
        if let Some(a) = self.alive.get_mut(i) {
            *a = false;
        }
    }

    /// One tick of every living robot on the same measurement and reference; `None` for the
    /// lost. Errors name the robot (`agents[2].controller: …`).
    pub fn step(
        &mut self,
        measured: &BodyState,
        reference: &Reference,
    ) -> Result<Vec<Option<RobotStep>>, SimError> {
        self.robots
            .iter_mut()
            .zip(&self.alive)
            .enumerate()
            .map(|(i, (r, &alive))| {
                alive
                    .then(|| {
                        r.step(measured, reference).map_err(|e| {
                            SimError::invalid(format!("agents[{i}].{}", e.field()), e.reason())
                        })
                    })
                    .transpose()
            })
            .collect()
    }
}

/// The diagonal matrix of `d`.
pub(crate) fn diag<const N: usize>(d: &[f64; N]) -> SMatrix<f64, N, N> {
    SMatrix::<f64, N, N>::from_diagonal(&SMatrix::<f64, N, 1>::from_column_slice(d))
}
