//! The closed loop of a mission: plant, events, noise, and per agent its controller and allocator
//! at the control rate.
//!
//! Each control tick at `t = k T_c`:
//! 1. events due at this tick happen (agent loss, actuator stuck or lost, payload mass);
//! 2. the sensor samples the true state at its rate, with seeded noise, and each sample reaches
//!    the agents its latency later ([`crate::sensor`]); each living agent's estimator takes
//!    the sample that arrived, if one did, and gives its state estimate at `t`
//!    ([`cotransport_control::Estimator`]; without one the agent reads the last sample);
//! 3. `V` is evaluated on the true state with the current estimates (re-based on the survivors);
//! 4. each living agent computes its wrench from its own estimate ([`cotransport_control::Agent::step`]:
//!    the law, then a forward-Euler step of its estimates over `T_c`), rotates it into its vehicle
//!    frame with the measured attitude, and allocates it; faults override the commands (a stuck
//!    actuator holds its output, a lost one gives nothing, a dead agent's give nothing);
//! 5. the plant is given each vehicle's commands (a plant with its own actuator model flies on
//!    those) and advances `T_c` in physics steps, the actuator outputs following their targets
//!    through the first-order lag, if any (each step holding the wrench of the outputs' mean
//!    over it: exact impulses, second order in the step), and each vehicle's wrench held over each step.
//!
//! The tick's record holds the true state, reference, errors, `V`, and per agent the estimates,
//! the desired and the realised wrench (mean over the tick) and the commands.

use cotransport_alloc::saturation::SaturationReport;
use cotransport_alloc::{Allocation, SaturationLog, Status};
use cotransport_control::{
    Agent, Centralized, Estimates, Estimator, Gains, Lyapunov, Matrix10, Measurement, ProcessNoise,
    SensorNoise, Sharing, TeamMember, TeamMetric, Trajectory,
};
use cotransport_model::dynamics::twist_rotation;
use cotransport_model::{BodyState, InertialParams, ParamVector, Reference, TrackingError};
use nalgebra::{DVector, Matrix6xX, Rotation3, Vector3, Vector6};

use crate::component::{AllocatorFactory, Robot, RobotStep, diag};
use crate::error::SimError;
use crate::oracle::{TeamAllocation, TeamCheck, TeamOracle, TeamVehicle, relative_shortfall};
use crate::plant::{Mount, Plant, RigidPlant, composite, reweighed};
use crate::scenario::{EstimatorKind, EventKind, Scenario};
use crate::sensor::Sensor;

/// How each agent turns its sensor's samples into the state its law reads.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Perception {
    kind: EstimatorKind,
    noise: SensorNoise,
    process: ProcessNoise,
}

impl Perception {
    fn new(scenario: &Scenario) -> Result<Self, SimError> {
        Ok(Self {
            kind: scenario.estimator(),
            noise: scenario.noise.sensor_noise(),
            process: scenario.process_noise()?,
        })
    }

    /// The state at `t` from `sample` (taken at `taken`, new this tick if `arrived`) through
    /// `filter`: the filter's prediction at `t` after it takes the sample (started on the
    /// first), or without an estimator the sample as it is.
    fn perceive(
        &self,
        filter: &mut Option<Estimator>,
        sample: &Measurement,
        taken: f64,
        arrived: bool,
        t: f64,
    ) -> Result<BodyState, cotransport_control::ControlError> {
        if self.kind == EstimatorKind::None {
            return Ok(BodyState {
                position: sample.position,
                rotation: sample.rotation,
                twist: sample.twist.unwrap_or_else(Vector6::zeros),
            });
        }
        match filter.as_mut() {
            Some(f) => {
                if arrived {
                    f.update(sample, taken)?;
                }
                Ok(f.state_at(t))
            }
            None => {
                let f = Estimator::new(self.noise, self.process, sample, taken)?;
                let state = f.state_at(t);
                *filter = Some(f);
                Ok(state)
            }
        }
    }
}

/// One agent's part of a tick.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentTick {
    /// Whether it was alive.
    pub alive: bool,
    /// Its estimates at the tick's start (before this tick's update).
    pub estimates: Estimates,
    /// The wrench it asked for about its own centre of mass, world frame, N and N m.
    pub desired: Vector6<f64>,
    /// The wrench its actuators produced, mean over the tick, same frame and point.
    pub realised: Vector6<f64>,
    /// The allocator's commands (rotor: ω², rad²/s²; thruster: N; wheel: N m).
    pub commands: DVector<f64>,
    /// The shortfall `|w − B u| / max(|w|, 1)` of the commands held over the tick (vehicle
    /// frame, N and N m together, as [`cotransport_alloc::saturation::realised`] measures it;
    /// 0 for a dead agent).
    pub shortfall: f64,
    /// The allocator's status.
    pub status: Status,
    /// The fraction `κ_i` of `K`'s torque block its damping used (1 but under margin-aware
    /// feedback; 1 for a dead agent).
    pub kappa: f64,
    /// What its estimator handed the law, under `controller.estimator = "kalman"` (a dead
    /// agent's last; under centralized sharing the central filter's, the same for every
    /// agent).
    pub perceived: Option<Perceived>,
}

/// What an agent's estimator handed its law at a tick, and how sure the filter was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perceived {
    /// The state the law read: the filter's prediction at the tick (`P_s`, world frame).
    pub state: BodyState,
    /// The filter's standard deviations at its last sample (square roots of its covariance's
    /// diagonal): position (m) and velocity (m/s), the same on every axis, then the attitude
    /// error `δθ` (`R = exp(δθ) R̂`, rad) and the angular velocity (rad/s) per world axis.
    pub deviations: [f64; 8],
}

impl Perceived {
    fn of(state: &BodyState, filter: &Estimator) -> Self {
        let t = filter.translation_covariance();
        let r = filter.attitude_covariance();
        let mut deviations = [0.0; 8];
        deviations[0] = t[(0, 0)].sqrt();
        deviations[1] = t[(1, 1)].sqrt();
        for k in 0..6 {
            deviations[2 + k] = r[(k, k)].sqrt();
        }
        Self {
            state: *state,
            deviations,
        }
    }
}

impl AgentTick {
    /// The record of a dead agent with `k` actuators: it asks for and produces nothing.
    fn dead(estimates: Estimates, k: usize) -> Self {
        Self {
            alive: false,
            estimates,
            desired: Vector6::zeros(),
            realised: Vector6::zeros(),
            commands: DVector::zeros(k),
            shortfall: 0.0,
            status: Status::Solved,
            kappa: 1.0,
            perceived: None,
        }
    }

    /// Makes this the record of a dead agent (as [`Self::dead`]), reusing its commands.
    fn set_dead(&mut self, estimates: Estimates, k: usize) {
        self.alive = false;
        self.estimates = estimates;
        self.desired = Vector6::zeros();
        self.realised = Vector6::zeros();
        set_commands(&mut self.commands, k, |_| 0.0);
        self.shortfall = 0.0;
        self.status = Status::Solved;
        self.kappa = 1.0;
    }

    /// Whether the desired wrench was realised, faults counted: the shortfall within
    /// [`cotransport_alloc::saturation::REALISED_RTOL`], the test
    /// [`cotransport_alloc::saturation::realised`] makes.
    pub fn exact(&self) -> bool {
        self.shortfall <= cotransport_alloc::saturation::REALISED_RTOL
    }
}

/// Sets `commands` to `k` entries `value(j)`, in place when it has `k` already.
fn set_commands(commands: &mut DVector<f64>, k: usize, value: impl Fn(usize) -> f64) {
    if commands.len() != k {
        *commands = DVector::zeros(k);
    }
    for (j, c) in commands.iter_mut().enumerate() {
        *c = value(j);
    }
}

/// One control tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// Time, s.
    pub t: f64,
    /// The true state of `P_s`.
    pub state: BodyState,
    /// The reference.
    pub reference: Reference,
    /// Errors of the true state (the team's common `β`).
    pub tracking: TrackingError,
    /// `V` on the true state, re-based on the agents alive.
    pub lyapunov: Lyapunov,
    /// The true composite's 10-vector `a`.
    pub truth: ParamVector,
    /// Per agent.
    pub agents: Vec<AgentTick>,
    /// The team oracle's answer for this tick's total demand (`None` when the scenario turns
    /// the oracle off): the least shortfall any split over every living actuator could reach.
    pub team: Option<TeamCheck>,
    /// The total realised actuator wrench on the body about `P_s`, payload frame, N and N m;
    /// mean over the tick. Without actuator lag it is constant over the tick (body-fixed
    /// actuators under a zero-order hold), so holding it replays the tick exactly. (A world-frame
    /// mean is not kept: the body turns during the tick, so no constant world wrench replays it.)
    pub total_body: Vector6<f64>,
}

impl Tick {
    /// A record with no agents, at rest at the origin on a held reference: the buffer
    /// [`Mission::step_into`] fills (it sizes the agents' records on its first tick).
    pub fn empty() -> Self {
        let state = BodyState {
            position: Vector3::zeros(),
            rotation: Rotation3::identity(),
            twist: Vector6::zeros(),
        };
        let reference = Reference::hold(Vector3::zeros(), Rotation3::identity());
        Self {
            t: 0.0,
            state,
            reference,
            tracking: TrackingError::new(&state, &reference, 1.0),
            lyapunov: Lyapunov {
                kinetic: 0.0,
                parameters: 0.0,
                grasp: 0.0,
            },
            truth: ParamVector::zeros(),
            agents: Vec::new(),
            team: None,
            total_body: Vector6::zeros(),
        }
    }
}

/// What each actuator is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Health {
    Healthy,
    Stuck(f64),
    Lost,
}

struct AgentRun {
    robot: Robot,
    matrix: Matrix6xX<f64>,
    health: Vec<Health>,
    alive: bool,
    target: DVector<f64>,
    output: DVector<f64>,
    log: SaturationLog,
    /// Its robot's record of the tick, reused tick after tick.
    step: RobotStep,
    /// The unconstrained minimizer of the tick's allocation (the saturation log's demand).
    demand: DVector<f64>,
    /// The wrench its actuators give, summed over the tick's physics steps (vehicle frame, N
    /// and N m).
    sum: Vector6<f64>,
    /// Its own state estimator (started on its first sample), under `estimator = "kalman"`.
    filter: Option<Estimator>,
    /// The state of `P_s` its law reads this tick: its estimate at `t`, or its last sample.
    perceived: BodyState,
}

impl AgentRun {
    /// The actuators' targets from the allocated `commands` (the robot's own allocation's, if
    /// `None`), faults overriding them (a stuck actuator holds its output, a lost one gives
    /// nothing); on the first tick the outputs start at their targets.
    fn set_targets(&mut self, commands: Option<&DVector<f64>>, first: bool) {
        let commands = commands.unwrap_or(&self.step.allocation.commands);
        for (j, h) in self.health.iter().enumerate() {
            self.target[j] = match *h {
                Health::Healthy => commands[j],
                Health::Stuck(u) => u,
                Health::Lost => 0.0,
            };
        }
        if first {
            self.output.copy_from(&self.target);
        }
    }

    /// The vehicle wrench `B u` (vehicle frame, about its centre of mass), without allocating.
    fn wrench(&self, u: &DVector<f64>) -> Vector6<f64> {
        let mut w = Vector6::zeros();
        for (column, u) in self.matrix.column_iter().zip(u.iter()) {
            w += column * *u;
        }
        w
    }
}

/// A first-order actuator lag `τ u̇ = T − u` over one physics step `h` under a constant target
/// `T`: the output moves exactly, `u ← T + (u − T) e^{−h/τ}`, and the step holds the output's
/// mean over it, `T + (u − T) φ` with `φ = (τ/h)(1 − e^{−h/τ})` (the mean of `e^{−t/τ}` over
/// `[0, h]`). Each step then delivers the continuous response's exact impulse, and the held
/// wrench differs from the continuous one at second order in `h` (holding the step's end value
/// instead is first order).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Lag {
    /// `e^{−h/τ}`.
    decay: f64,
    /// `φ`.
    mean: f64,
}

impl Lag {
    /// The lag of time constant `tau` (s) over steps of `h` (s).
    fn new(tau: f64, h: f64) -> Self {
        let x = h / tau;
        Self {
            decay: (-x).exp(),
            mean: -(-x).exp_m1() / x,
        }
    }
}

/// Builds a plant from the composite's parameters (about `P_s`, payload frame), the vehicles'
/// mounts and the initial state.
pub type PlantFactory<'a> =
    &'a dyn Fn(&InertialParams, &[Mount], &BodyState) -> Result<Box<dyn Plant>, SimError>;

/// A mission ready to run.
pub struct Mission {
    scenario: Scenario,
    plant: Box<dyn Plant>,
    trajectory: Box<dyn Trajectory>,
    agents: Vec<AgentRun>,
    payload: InertialParams,
    vehicles: Vec<(InertialParams, Mount)>,
    /// Events with the tick they happen at, in time order.
    events: Vec<(usize, EventKind)>,
    next_event: usize,
    sensor: Sensor,
    perception: Perception,
    tick: usize,
    /// The actuators' first-order lag over a physics step, if they lag.
    lag: Option<Lag>,
    command_units: Vec<Vec<&'static str>>,
    /// The team oracle of the current living set and actuator health, if the scenario asks.
    oracle: Option<TeamOracle>,
    /// `V`'s metric for the current living set (formed at its first tick; the gains are
    /// constant).
    metric: Option<TeamMetric>,
    /// Under centralized sharing (which needs communication): the one controller and the joint
    /// allocation over every living actuator.
    central: Option<Central>,
    /// Each vehicle's wrench over the current physics step (vehicle frame), reused.
    wrenches: Vec<Vector6<f64>>,
}

/// The centralized baseline's state ([`Sharing::Centralized`]).
struct Central {
    controller: Centralized,
    /// Its state estimator, on the broadcast's (agent 0's sensor's) samples.
    filter: Option<Estimator>,
    /// Rebuilt whenever an event changes the living set or an actuator's health.
    allocation: TeamAllocation,
}

/// What a finished mission gives back.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every control tick.
    pub ticks: Vec<Tick>,
    /// The saturation report of each agent.
    pub saturation: Vec<SaturationReport>,
    /// The events that happened: time (s) and label.
    pub events: Vec<(f64, String)>,
    /// Each agent's true point `d_i` (its centre of mass relative to `P_s`, payload frame), m.
    pub points: Vec<Vector3<f64>>,
    /// Each agent's actuator bounds `(lower, upper)`.
    pub bounds: Vec<(DVector<f64>, DVector<f64>)>,
    /// Each agent's actuators' command units (rotor `rad²/s²`, thruster `N`, wheel `N m`).
    pub command_units: Vec<Vec<&'static str>>,
    /// The true state at `t = duration`, after the last tick.
    pub final_state: BodyState,
    /// Each agent's gains as formed for its sharing (under own-point sharing
    /// `Γ_{a,i} = T(d̂_i(0)) Γ_θ T(d̂_i(0))ᵀ`, docs/model.md §7).
    pub gains: Vec<Gains>,
    /// Each agent's allocation method ([`cotransport_alloc::Allocator::name`]).
    pub allocators: Vec<&'static str>,
}

/// A tick's time for messages: `k T_c` rounded to the nanosecond, so that tick 2274 of a 10 ms
/// period reads 22.74 s, not 22.740000000000002 s.
fn seconds(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

impl Mission {
    /// A mission on our rigid plant.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        Self::build(scenario, None, None)
    }

    /// A mission on another plant, built by `make_plant` from the composite's parameters, the
    /// vehicles' mounts and the initial state.
    pub fn with_plant(scenario: &Scenario, make_plant: PlantFactory<'_>) -> Result<Self, SimError> {
        Self::build(scenario, Some(make_plant), None)
    }

    /// A mission whose robots allocate with the caller's method: `allocators` builds each
    /// agent's allocator from its allocation problem (`None`: the scenario's `[allocation]
    /// method`), on the plant `make_plant` builds (`None`: our rigid plant). Under centralized
    /// sharing the team's joint allocation commands the actuators, not these.
    pub fn with_options(
        scenario: &Scenario,
        make_plant: Option<PlantFactory<'_>>,
        allocators: Option<AllocatorFactory<'_>>,
    ) -> Result<Self, SimError> {
        Self::build(scenario, make_plant, allocators)
    }

    fn build(
        scenario: &Scenario,
        make_plant: Option<PlantFactory<'_>>,
        allocators: Option<AllocatorFactory<'_>>,
    ) -> Result<Self, SimError> {
        scenario.validate()?;
        let c = &scenario.controller;
        let mut agents = Vec::with_capacity(scenario.agents.len());
        let mut vehicles = Vec::with_capacity(scenario.agents.len());
        let mut command_units = Vec::with_capacity(scenario.agents.len());
        for (i, (vehicle, mount)) in scenario.team()?.into_iter().enumerate() {
            let (robot, log) = Robot::of_scenario(scenario, i, &vehicle, mount, allocators)?;
            let matrix = robot.allocator().problem().effectiveness.matrix.clone();
            let k = matrix.ncols();
            command_units.push(vehicle.actuators.iter().map(|a| a.command_unit()).collect());
            vehicles.push((vehicle.body, mount));
            agents.push(AgentRun {
                robot,
                matrix,
                health: vec![Health::Healthy; k],
                alive: true,
                target: DVector::zeros(k),
                output: DVector::zeros(k),
                log,
                step: RobotStep::empty(k),
                demand: DVector::zeros(k),
                sum: Vector6::zeros(),
                filter: None,
                perceived: scenario.initial_state(),
            });
        }
        // The centralized controller's first metric and estimate: the robots' summed.
        let (team_gamma, team_first) =
            agents
                .iter()
                .fold((Matrix10::zeros(), ParamVector::zeros()), |(g, a), r| {
                    let agent = r.robot.agent();
                    (g + agent.gains().gamma_a, a + agent.estimates().a)
                });
        let params = composite(&scenario.payload, &vehicles)?;
        let mounts: Vec<Mount> = vehicles.iter().map(|(_, m)| *m).collect();
        let initial = scenario.initial_state();
        let plant = match make_plant {
            Some(f) => f(&params, &mounts, &initial)?,
            None => Box::new(RigidPlant::new(
                &params,
                scenario.gravity,
                mounts,
                &initial,
            )?),
        };
        let period = scenario.control_period;
        let mut events: Vec<(usize, EventKind)> = scenario
            .events
            .iter()
            .map(|e| (((e.at / period) - 1e-9).ceil().max(0.0) as usize, e.kind))
            .collect();
        events.sort_by_key(|(k, _)| *k);
        let lag = scenario.actuators.lag;
        Ok(Self {
            scenario: scenario.clone(),
            plant,
            trajectory: scenario.trajectory()?,
            agents,
            payload: scenario.payload,
            vehicles,
            events,
            next_event: 0,
            sensor: Sensor::new(scenario),
            perception: Perception::new(scenario)?,
            tick: 0,
            lag: (lag > 0.0).then(|| Lag::new(lag, scenario.physics_step)),
            command_units,
            oracle: None,
            metric: None,
            central: None,
            wrenches: vec![Vector6::zeros(); scenario.agents.len()],
        })
        .and_then(|mut m| {
            if c.sharing == Sharing::Centralized {
                let gains = Gains {
                    beta: c.beta,
                    k: diag(&c.k),
                    feedback: c.feedback,
                    gamma_a: (team_gamma + team_gamma.transpose()) * 0.5,
                    gamma_d: diag(&c.gamma_d),
                    kappa_min: c.kappa_min,
                };
                let noise = scenario.compensated_noise()?;
                let controller = Centralized::new(gains, scenario.gravity, m.points(), team_first)
                    .and_then(|c| c.with_noise(noise))
                    .map_err(|e| SimError::invalid("controller", e.to_string()))?;
                let allocation = m.team_allocation()?;
                m.central = Some(Central {
                    controller,
                    filter: None,
                    allocation,
                });
            }
            m.rebuild_oracle()?;
            Ok(m)
        })
    }

    /// The living vehicles and their actuators' health, as the team allocations see them.
    fn team_vehicles(&self) -> Vec<TeamVehicle<'_>> {
        self.agents
            .iter()
            .map(|a| {
                let e = &a.robot.allocator().problem().effectiveness;
                TeamVehicle {
                    matrix: &a.matrix,
                    mount: *a.robot.mount(),
                    lower: &e.lower,
                    upper: &e.upper,
                    fixed: a
                        .health
                        .iter()
                        .map(|h| match *h {
                            Health::Healthy => None,
                            Health::Stuck(u) => Some(u),
                            Health::Lost => Some(0.0),
                        })
                        .collect(),
                    alive: a.alive,
                }
            })
            .collect()
    }

    /// The centralized joint allocation with the scenario's axis weights and regularization.
    fn team_allocation(&self) -> Result<TeamAllocation, SimError> {
        let w = &self.scenario.allocation.weights;
        TeamAllocation::new(&self.team_vehicles(), w.axis, w.regularization)
    }

    /// The team oracle of the living set and actuator health as they are now (events change
    /// both), if the scenario asks for it.
    fn rebuild_oracle(&mut self) -> Result<(), SimError> {
        if self.central.is_some() {
            let allocation = self.team_allocation()?;
            if let Some(c) = self.central.as_mut() {
                c.allocation = allocation;
            }
        }
        if self.scenario.analysis.oracle {
            self.oracle = Some(TeamOracle::oracle(&self.team_vehicles())?);
        }
        Ok(())
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The plant.
    pub fn plant(&self) -> &dyn Plant {
        self.plant.as_ref()
    }

    /// Each agent's controller: its gains (formed for its sharing) and current estimates.
    pub fn agents(&self) -> impl Iterator<Item = &Agent> {
        self.agents.iter().map(|a| a.robot.agent())
    }

    /// Each agent's true point (its centre of mass relative to `P_s`, payload frame), m.
    pub fn points(&self) -> Vec<Vector3<f64>> {
        self.agents.iter().map(|a| a.robot.mount().centre).collect()
    }

    fn apply(&mut self, kind: EventKind) -> Result<(), SimError> {
        match kind {
            EventKind::AgentLoss { agent } => {
                let a = &mut self.agents[agent];
                a.alive = false;
                a.target.fill(0.0);
            }
            EventKind::ActuatorStuck { agent, actuator } => {
                let a = &mut self.agents[agent];
                a.health[actuator] = Health::Stuck(a.output[actuator]);
            }
            EventKind::ActuatorLost { agent, actuator } => {
                self.agents[agent].health[actuator] = Health::Lost;
            }
            EventKind::PayloadMass { mass } => {
                self.payload = reweighed(&self.payload, mass)?;
                let params = composite(&self.payload, &self.vehicles)?;
                self.plant.set_body(&params)?;
            }
        }
        Ok(())
    }

    /// Each agent's actuators' command units, in actuator order.
    pub fn command_units(&self) -> &[Vec<&'static str>] {
        &self.command_units
    }

    /// Whether the mission has run to its end.
    pub fn finished(&self) -> bool {
        self.tick >= self.scenario.ticks()
    }

    /// Runs one control tick and returns its record ([`Self::step_into`] into a new one).
    pub fn step(&mut self) -> Result<Tick, SimError> {
        let mut tick = Tick::empty();
        self.step_into(&mut tick)?;
        Ok(tick)
    }

    /// Runs one control tick into `tick`, reusing its buffers: once `tick` holds a record of
    /// this mission (the last tick's), a tick under decentralized sharing with the built-in
    /// active-set allocators makes no heap allocation while every allocation problem and the
    /// team oracle's stay inside their attainable sets (their active-set paths allocate, as
    /// the centralized baseline does every tick). On an error `tick` holds nothing of meaning.
    pub fn step_into(&mut self, tick: &mut Tick) -> Result<(), SimError> {
        let t = self.tick as f64 * self.scenario.control_period;
        self.apply_due_events()?;
        let truth = self.plant.state();
        let arrived = self.sensor.tick(self.tick, &truth);
        let reference = self.trajectory.reference(t);
        let body = self.plant.body();
        let v = self.lyapunov(&body, &truth, &reference)?;
        let tracking = TrackingError::new(&truth, &reference, self.scenario.controller.beta);
        let demand = self.control(t, arrived, &reference, &mut tick.agents)?;
        let team = self.oracle.as_mut().map(|o| o.check(&demand));
        self.advance()?;
        let substeps = self.scenario.substeps() as f64;
        let mut total_body = Vector6::zeros();
        for (a, r) in self.agents.iter().zip(tick.agents.iter_mut()) {
            let mean = a.sum / substeps;
            total_body += a.robot.mount().lift(&mean);
            r.realised = twist_rotation(&(truth.rotation * a.robot.mount().rotation)) * mean;
        }
        self.check_finite(t)?;
        self.tick += 1;
        tick.t = t;
        tick.state = truth;
        tick.reference = reference;
        tick.tracking = tracking;
        tick.lyapunov = v;
        tick.truth = body.parameter_vector();
        tick.team = team;
        tick.total_body = total_body;
        Ok(())
    }

    /// Step 1: the events due at this tick.
    fn apply_due_events(&mut self) -> Result<(), SimError> {
        let mut any = false;
        while let Some(&(k, kind)) = self.events.get(self.next_event) {
            if k > self.tick {
                break;
            }
            self.apply(kind)?;
            self.next_event += 1;
            any = true;
        }
        if any {
            self.metric = None;
            self.rebuild_oracle()?;
        }
        Ok(())
    }

    /// Step 3: `V` on the true state with the current estimates, re-based on the survivors
    /// (0 once every agent is dead).
    fn lyapunov(
        &mut self,
        body: &cotransport_model::RigidBody,
        truth: &BodyState,
        reference: &Reference,
    ) -> Result<Lyapunov, SimError> {
        if let Some(c) = &self.central {
            return c
                .controller
                .lyapunov(body, truth, reference)
                .map_err(|e| SimError::invalid("lyapunov", e.to_string()));
        }
        let team = self.agents.iter().map(|a| TeamMember {
            agent: a.robot.agent(),
            point: a.robot.mount().centre,
            alive: a.alive,
        });
        if !self.agents.iter().any(|a| a.alive) {
            return Ok(Lyapunov {
                kinetic: 0.0,
                parameters: 0.0,
                grasp: 0.0,
            });
        }
        let invalid =
            |e: cotransport_control::ControlError| SimError::invalid("lyapunov", e.to_string());
        let metric = match &mut self.metric {
            Some(m) => m,
            slot => {
                slot.insert(TeamMetric::new(&team.clone().collect::<Vec<_>>()).map_err(invalid)?)
            }
        };
        metric
            .lyapunov_of(body, truth, reference, team)
            .map_err(invalid)
    }

    /// Step 4: each living agent's wrench from the measurement, rotated into its vehicle frame
    /// with the measured attitude and allocated; faults override the commands' targets. Fills
    /// `records` (one per agent) and returns the team's total demand: each living agent's
    /// desired wrench (vehicle frame) lifted to `P_s` in the payload frame, for the oracle.
    fn control(
        &mut self,
        t: f64,
        arrived: bool,
        reference: &Reference,
        records: &mut Vec<AgentTick>,
    ) -> Result<Vector6<f64>, SimError> {
        if records.len() != self.agents.len() {
            *records = self
                .agents
                .iter()
                .map(|a| AgentTick::dead(*a.robot.agent().estimates(), a.target.len()))
                .collect();
        }
        if self.central.is_some() {
            return self.control_centralized(t, arrived, reference, records);
        }
        let mut demand = Vector6::zeros();
        let period = self.scenario.control_period;
        let first = self.tick == 0;
        for (i, (a, r)) in self.agents.iter_mut().zip(records.iter_mut()).enumerate() {
            let estimates = *a.robot.agent().estimates();
            let k = a.target.len();
            if !a.alive {
                r.set_dead(estimates, k);
                r.perceived = a.filter.as_ref().map(|f| Perceived::of(&a.perceived, f));
                continue;
            }
            let at = || format!("agents[{i}] at t = {} s", seconds(t));
            a.perceived = self
                .perception
                .perceive(
                    &mut a.filter,
                    self.sensor.latest(i),
                    self.sensor.taken(),
                    arrived,
                    t,
                )
                .map_err(|e| SimError::invalid(at(), e.to_string()))?;
            a.robot
                .step_into(&a.perceived, reference, &mut a.step)
                .map_err(|e| {
                    SimError::invalid(
                        format!("agents[{i}] at t = {} s", seconds(t)),
                        e.to_string(),
                    )
                })?;
            let w_u = a.step.vehicle_wrench;
            demand += a.robot.mount().lift(&w_u);
            a.set_targets(None, first);
            let delivered = a.wrench(&a.target);
            let residual = w_u - delivered;
            a.robot
                .allocator()
                .problem()
                .unconstrained_into(&w_u, &mut a.demand);
            // What the actuators' targets deliver (faults included), not what was allocated.
            let allocation = &mut a.step.allocation;
            allocation.realised = delivered;
            allocation.residual = residual;
            a.log.record(t, period, allocation, &a.demand);
            r.alive = true;
            r.estimates = estimates;
            r.desired = a.step.desired;
            r.realised = Vector6::zeros();
            set_commands(&mut r.commands, k, |j| allocation.commands[j]);
            r.shortfall = relative_shortfall(&residual, &w_u);
            r.status.clone_from(&allocation.status);
            r.kappa = a.step.kappa;
            r.perceived = a.filter.as_ref().map(|f| Perceived::of(&a.perceived, f));
        }
        Ok(demand)
    }

    /// Step 4 under centralized sharing: the one controller's total wrench about `P_s`, turned
    /// into the payload frame with the measured attitude and allocated jointly over every
    /// living actuator; each vehicle's record holds what it was assigned, the team's shortfall
    /// and, as its estimate, the central one shared equally among the living.
    fn control_centralized(
        &mut self,
        t: f64,
        arrived: bool,
        reference: &Reference,
        records: &mut Vec<AgentTick>,
    ) -> Result<Vector6<f64>, SimError> {
        let period = self.scenario.control_period;
        let first = self.tick == 0;
        let Some(central) = self.central.as_mut() else {
            return Ok(Vector6::zeros());
        };
        let perceived = self
            .perception
            .perceive(
                &mut central.filter,
                self.sensor.latest(0),
                self.sensor.taken(),
                arrived,
                t,
            )
            .map_err(|e| {
                SimError::invalid(format!("controller at t = {} s", seconds(t)), e.to_string())
            })?;
        let measured = &perceived;
        let estimate = *central.controller.estimate();
        let out = central
            .controller
            .step(measured, reference, period)
            .map_err(|e| {
                SimError::invalid(format!("controller at t = {} s", seconds(t)), e.to_string())
            })?;
        let demand = twist_rotation(&measured.rotation).transpose() * out.wrench;
        let (solution, check) = central.allocation.allocate(&demand);
        let status = solution
            .as_ref()
            .map_or(Status::Solved, |s| s.status.clone());
        let mut assigned: Vec<DVector<f64>> = self
            .agents
            .iter()
            .map(|a| DVector::zeros(a.target.len()))
            .collect();
        if let Some(sol) = &solution {
            for (k, &(i, j)) in central.allocation.columns().iter().enumerate() {
                assigned[i][j] = sol.commands[k];
            }
        }
        let living = self.agents.iter().filter(|a| a.alive).count().max(1) as f64;
        let seen = central
            .filter
            .as_ref()
            .map(|f| Perceived::of(&perceived, f));
        records.clear();
        for (a, commands) in self.agents.iter_mut().zip(assigned) {
            let estimates = Estimates {
                a: estimate / living,
                d: a.robot.mount().centre,
            };
            if !a.alive {
                records.push(AgentTick {
                    perceived: seen,
                    ..AgentTick::dead(estimates, a.target.len())
                });
                continue;
            }
            a.set_targets(Some(&commands), first);
            let w_u = a.wrench(&a.target);
            let to_world = twist_rotation(&(measured.rotation * a.robot.mount().rotation));
            let allocation = Allocation {
                commands: commands.clone(),
                realised: w_u,
                residual: Vector6::zeros(),
                bounds: a.robot.allocator().problem().bound_states(&commands),
                status: status.clone(),
                iterations: 0,
                objective: 0.0,
            };
            let demand_u = a.robot.allocator().problem().unconstrained(&w_u);
            a.log.record(t, period, &allocation, &demand_u);
            records.push(AgentTick {
                alive: true,
                estimates,
                desired: to_world * w_u,
                realised: Vector6::zeros(),
                commands,
                shortfall: check.shortfall,
                status: status.clone(),
                kappa: 1.0,
                perceived: seen,
            });
        }
        Ok(demand)
    }

    /// Step 5: the plant over one control period at its own step, the actuator outputs
    /// following their targets; returns each vehicle's wrench summed over the physics steps
    /// (vehicle frame).
    fn advance(&mut self) -> Result<(), SimError> {
        let h = self.scenario.physics_step;
        for (i, a) in self.agents.iter_mut().enumerate() {
            self.plant.command(i, a.target.as_slice())?;
            a.sum = Vector6::zeros();
        }
        for step in 0..self.scenario.substeps() {
            let wrenches = self.agents.iter_mut().zip(self.wrenches.iter_mut());
            match &self.lag {
                // Without lag the outputs equal the targets all tick.
                None if step == 0 => {
                    for (a, w) in wrenches {
                        a.output.copy_from(&a.target);
                        *w = a.wrench(&a.target);
                    }
                }
                None => {}
                Some(lag) => {
                    for (a, w) in wrenches {
                        // The targets' wrench, constant over the tick.
                        let held = a.wrench(&a.target);
                        *w = held + (a.wrench(&a.output) - held) * lag.mean;
                        a.output.zip_apply(&a.target, |u, target| {
                            *u = target + (*u - target) * lag.decay
                        });
                    }
                }
            }
            for (a, w) in self.agents.iter_mut().zip(&self.wrenches) {
                a.sum += w;
            }
            self.plant.step(&self.wrenches, h)?;
        }
        Ok(())
    }

    /// A non-finite state after the tick stops the run, saying what and when.
    fn check_finite(&self, t: f64) -> Result<(), SimError> {
        let after = self.plant.state();
        let bad = [
            ("position", after.position.iter().all(|x| x.is_finite())),
            (
                "attitude",
                after.rotation.matrix().iter().all(|x| x.is_finite()),
            ),
            (
                "velocity",
                after.twist.iter().take(3).all(|x| x.is_finite()),
            ),
            (
                "angular velocity",
                after.twist.iter().skip(3).all(|x| x.is_finite()),
            ),
        ];
        match bad.iter().find(|(_, ok)| !ok) {
            None => Ok(()),
            Some((what, _)) => Err(SimError::invalid(
                "state",
                format!(
                    "the {what} of P_s became non-finite between t = {} s and t = {} s \
                     (the plant diverged: check the gains, the physics step and the masses)",
                    seconds(t),
                    seconds(t + self.scenario.control_period)
                ),
            )),
        }
    }

    /// Runs to the end, calling `progress(done, total)` every tick.
    pub fn run(mut self, progress: &mut dyn FnMut(usize, usize)) -> Result<Outcome, SimError> {
        let total = self.scenario.ticks();
        let mut ticks = Vec::with_capacity(total);
        while !self.finished() {
            ticks.push(self.step()?);
            progress(self.tick, total);
        }
        Ok(self.finish(ticks))
    }

    /// The control ticks this mission runs.
    pub fn total_ticks(&self) -> usize {
        self.scenario.ticks()
    }

    /// The outcome, given the ticks [`Self::step`] returned (for callers that drive the loop).
    pub fn finish(self, ticks: Vec<Tick>) -> Outcome {
        let period = self.scenario.control_period;
        Outcome {
            saturation: self.agents.iter().map(|a| a.log.report()).collect(),
            events: self
                .events
                .iter()
                .map(|(k, e)| (*k as f64 * period, e.label()))
                .collect(),
            points: self.points(),
            bounds: self
                .agents
                .iter()
                .map(|a| {
                    let p = a.robot.allocator().problem();
                    (p.effectiveness.lower.clone(), p.effectiveness.upper.clone())
                })
                .collect(),
            final_state: self.plant.state(),
            gains: self
                .agents
                .iter()
                .map(|a| *a.robot.agent().gains())
                .collect(),
            allocators: self
                .agents
                .iter()
                .map(|a| a.robot.allocator().name())
                .collect(),
            command_units: self.command_units,
            ticks,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    proptest::proptest! {
        #![proptest_config(cotransport_model::strategies::cases(256))]

        /// `Lag`'s factors are the first-order response's: its decay over a step and its mean
        /// over the step (against composite Simpson quadrature of `e^{−t/τ}` over `[0, h]`),
        /// down to steps a millionth of the time constant (where `1 − e^{−h/τ}` cancels).
        #[test]
        fn the_lag_holds_the_responses_mean_over_a_step(
            tau in 1e-3f64..1.0,
            ratio in 1e-6f64..3.0,
        ) {
            let h = ratio * tau;
            let lag = Lag::new(tau, h);
            let n = 2000;
            let f = |k: usize| (-(k as f64 * h / n as f64) / tau).exp();
            let simpson = (1..n).map(|k| f(k) * if k % 2 == 1 { 4.0 } else { 2.0 }).sum::<f64>()
                + f(0)
                + f(n);
            let mean = simpson / (3.0 * n as f64);
            proptest::prop_assert!((lag.mean - mean).abs() <= 1e-12, "{} vs {mean}", lag.mean);
            proptest::prop_assert!((lag.decay - f(n)).abs() <= 1e-15);
        }
    }

    fn short(name: &str, duration: f64) -> Scenario {
        let mut s = Scenario::builtin(name).unwrap();
        s.duration = duration;
        s.events.retain(|e| e.at <= duration);
        s
    }

    /// Exact realisation and no events: the plant integrates the wrench the agents asked for,
    /// so the body-frame total equals the sum of the lifted desired wrenches.
    #[test]
    fn realised_equals_desired_when_exact() {
        let mut s = short("paper-tug", 0.5);
        // Start on the path at its velocity so that no wrench exceeds the nozzles.
        s.initial.position = [0.0, 1.0, 0.0];
        s.initial.attitude = [0.0; 3];
        s.initial.velocity = [0.5, 0.0, 0.0];
        let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        for tick in &out.ticks {
            for a in &tick.agents {
                assert!(a.exact(), "t = {}", tick.t);
                assert!((a.realised - a.desired).norm() <= 1e-5 * (1.0 + a.desired.norm()));
            }
        }
    }

    /// A plant that diverges on its third step.
    struct Diverging {
        inner: RigidPlant,
        steps: usize,
    }

    impl Plant for Diverging {
        fn name(&self) -> &'static str {
            "diverging"
        }
        fn state(&self) -> BodyState {
            self.inner.state()
        }
        fn body(&self) -> cotransport_model::RigidBody {
            self.inner.body()
        }
        fn set_body(&mut self, params: &InertialParams) -> Result<(), SimError> {
            self.inner.set_body(params)
        }
        fn step(&mut self, w: &[Vector6<f64>], dt: f64) -> Result<(), SimError> {
            self.steps += 1;
            let nan = vec![Vector6::repeat(f64::NAN); w.len()];
            self.inner.step(if self.steps == 3 { &nan } else { w }, dt)
        }
    }

    /// Another plant plugs in through `with_plant`; a non-finite state stops the run with an
    /// error that says what and when.
    #[test]
    fn a_diverging_plant_stops_the_run_saying_when() {
        let s = short("paper-tug", 1.0);
        let factory = |p: &InertialParams, m: &[Mount], i: &BodyState| {
            let inner = RigidPlant::new(p, s.gravity, m.to_vec(), i)?;
            Ok(Box::new(Diverging { inner, steps: 0 }) as Box<dyn Plant>)
        };
        let mut mission = Mission::with_plant(&s, &factory).unwrap();
        assert_eq!(mission.plant().name(), "diverging");
        let e = mission.step().unwrap_err().to_string();
        assert!(
            e.starts_with(
                "state: the position of P_s became non-finite between t = 0 s and t = 0.01 s"
            ),
            "{e}"
        );
    }

    /// A dead agent produces nothing and keeps its estimates.
    #[test]
    fn agent_loss_silences_the_agent() {
        let mut s = Scenario::builtin("paper-tug").unwrap();
        s.duration = 0.3;
        s.events[0].at = 0.1;
        let out = Mission::new(&s).unwrap().run(&mut |_, _| {}).unwrap();
        let after: Vec<&Tick> = out.ticks.iter().filter(|t| t.t >= 0.1 - 1e-12).collect();
        assert!(!after.is_empty());
        let first = after[0].agents[0].estimates;
        for t in after {
            assert!(!t.agents[0].alive);
            assert_eq!(t.agents[0].realised, Vector6::zeros());
            assert_eq!(t.agents[0].estimates, first);
        }
    }
}
