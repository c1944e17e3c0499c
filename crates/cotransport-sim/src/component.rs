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
//! let first = steps[0].clone().expect("alive"); // the team's record, kept until its next tick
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
    /// The allocation buffer margin-aware feedback probes each `κ` into (its allocator's
    /// actuators), kept from tick to tick so a tick allocates nothing.
    probe: Allocation,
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

impl RobotStep {
    /// A record for `k` actuators, zeroed: the buffer [`Robot::step_into`] fills.
    pub fn empty(k: usize) -> Self {
        Self {
            desired: Vector6::zeros(),
            vehicle_wrench: Vector6::zeros(),
            allocation: Allocation::empty(k),
            kappa: 1.0,
            estimates: Estimates {
                a: ParamVector::zeros(),
                d: Vector3::zeros(),
            },
        }
    }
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
            probe: Allocation::empty(k),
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
            noise: scenario.compensated_noise()?,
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
    /// (a non-finite state, say). [`Self::step_into`] without the record to reuse.
    pub fn step(
        &mut self,
        measured: &BodyState,
        reference: &Reference,
    ) -> Result<RobotStep, SimError> {
        let mut out = RobotStep::empty(self.allocator.problem().len());
        self.step_into(measured, reference, &mut out)?;
        Ok(out)
    }

    /// [`Self::step`] into `out`, reusing its buffers: with the built-in active-set allocator
    /// and `out` sized for this robot's actuators ([`RobotStep::empty`] or the last tick's
    /// record), a tick allocates nothing on the heap. On an error `out` holds nothing of
    /// meaning.
    pub fn step_into(
        &mut self,
        measured: &BodyState,
        reference: &Reference,
        out: &mut RobotStep,
    ) -> Result<(), SimError> {
        let to_world = twist_rotation(&(measured.rotation * self.mount.rotation));
        let allocator = &mut self.allocator;
        let probe = &mut self.probe;
        let kept = &mut out.allocation;
        // The last allocation margin-aware feedback accepted is the one of the κ it settles on;
        // each accepted probe is swapped into `out`.
        // An allocator that refuses a probe's wrench (a user's method answering out of bounds,
        // say) stops the tick: its error is not taken for an unrealisable κ.
        let mut accepted = false;
        let mut refusal = None;
        let mut realisable = |o: &LawOutput| {
            let w = to_world.transpose() * o.applied;
            match allocator.allocate_into(&w, probe) {
                Ok(()) if saturation::realised(&probe.residual, &w) => {
                    std::mem::swap(probe, kept);
                    accepted = true;
                    true
                }
                Ok(()) => false,
                Err(e) => {
                    refusal.get_or_insert(e);
                    false
                }
            }
        };
        let law = self
            .agent
            .step_with(measured, reference, self.period, &mut realisable)
            .map_err(|e| SimError::invalid("controller", e.to_string()))?;
        if let Some(e) = refusal {
            return Err(SimError::invalid("allocation", e.to_string()));
        }
        let vehicle_wrench = to_world.transpose() * law.applied;
        if !accepted {
            self.allocator
                .allocate_into(&vehicle_wrench, &mut out.allocation)
                .map_err(|e| SimError::invalid("allocation", e.to_string()))?;
        }
        out.desired = law.applied;
        out.vehicle_wrench = vehicle_wrench;
        out.kappa = law.kappa;
        out.estimates = *self.agent.estimates();
        Ok(())
    }
}

/// A scenario's robots, each stepped on its own (no communication); the caller loses them.
pub struct Team {
    robots: Vec<Robot>,
    alive: Vec<bool>,
    trajectory: Box<dyn Trajectory + Send>,
    /// The last tick's records, reused tick after tick.
    steps: Vec<Option<RobotStep>>,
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
            steps: robots
                .iter()
                .map(|r| Some(RobotStep::empty(r.allocator().problem().len())))
                .collect(),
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

    /// One tick of every living robot on the same measurement and reference ([`Robot::step_into`]
    /// into the team's own records, kept until the next tick: no heap allocation with the
    /// built-in active-set allocators); `None` for the lost. Errors name the robot
    /// (`agents[2].controller: …`).
    pub fn step(
        &mut self,
        measured: &BodyState,
        reference: &Reference,
    ) -> Result<&[Option<RobotStep>], SimError> {
        for (i, ((robot, &alive), slot)) in self
            .robots
            .iter_mut()
            .zip(&self.alive)
            .zip(self.steps.iter_mut())
            .enumerate()
        {
            if !alive {
                *slot = None;
                continue;
            }
            let k = robot.allocator().problem().len();
            let record = slot.get_or_insert_with(|| RobotStep::empty(k));
            robot
                .step_into(measured, reference, record)
                .map_err(|e| SimError::invalid(format!("agents[{i}].{}", e.field()), e.reason()))?;
        }
        Ok(&self.steps)
    }
}

/// The diagonal matrix of `d`.
pub(crate) fn diag<const N: usize>(d: &[f64; N]) -> SMatrix<f64, N, N> {
    SMatrix::<f64, N, N>::from_diagonal(&SMatrix::<f64, N, 1>::from_column_slice(d))
}
