//! Scenarios: everything a mission needs, in one TOML file (unknown keys refused).
//!
//! The built-in scenarios live as commented TOML under `crates/cotransport-sim/scenarios/`, so
//! `cotransport scenario show NAME` prints the very text that runs, with every choice the paper
//! leaves open stated beside its value. Indices (agents, actuators) count from 0; the paper's
//! "UAV-1" is `agents[0]`.

use cotransport_alloc::{Method, Vehicle, Weights, presets};
use cotransport_control::reference::Detumble;
use cotransport_control::{Feedback, Hold, Lissajous, Sharing, SwingingLissajous, Trajectory};
use cotransport_model::so3::exp;
use cotransport_model::{BodyState, Gravity, InertialParams};
use nalgebra::{Rotation3, Unit, Vector3, Vector6};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::BTreeMap;

use crate::error::SimError;

pub mod overrides;
pub mod units;
mod validate;

use validate::positive;

/// The built-in scenarios: name and TOML text.
pub const BUILTIN: [(&str, &str); 4] = [
    (
        "paper-hexarotor",
        include_str!("../../scenarios/paper-hexarotor.toml"),
    ),
    ("paper-tug", include_str!("../../scenarios/paper-tug.toml")),
    (
        "tug-detumble",
        include_str!("../../scenarios/tug-detumble.toml"),
    ),
    (
        "paper-hexarotor-equal-share",
        include_str!("../../scenarios/paper-hexarotor-equal-share.toml"),
    ),
];

/// Most control ticks a run may have (memory: every tick is kept for the summary and plots).
pub const MAX_TICKS: usize = 1_000_000;
/// Most physics steps per control tick.
pub const MAX_SUBSTEPS: usize = 10_000;
/// Most agents in a team.
pub const MAX_AGENTS: usize = 1024;

/// The scenario `cotransport run` runs when given none.
pub const DEFAULT: &str = "paper-hexarotor";

/// A mission: payload, team, controller, reference, timing, events.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for the output folder.
    pub name: String,
    /// What the mission is and which choices it makes.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Physics step of the plant, s.
    pub physics_step: f64,
    /// Control period, s: a whole multiple of `physics_step`. Controllers, estimates and
    /// allocators update once per period (zero-order hold in between).
    pub control_period: f64,
    /// Gravity: `"earth"`, `"moon"`, `"mars"`, `"zero"`, or a value in m/s² (as a string or a
    /// number).
    #[serde(deserialize_with = "gravity")]
    pub gravity: Gravity,
    /// The payload about `P_s`, payload frame: `mass` (kg), `com` (m, the paper's `d̄`) and
    /// `inertia_com` (kg m², rows).
    pub payload: InertialParams,
    /// Custom vehicles by name (the same fields as a vehicle JSON file); agents may name these or
    /// a preset.
    #[serde(default)]
    pub vehicles: BTreeMap<String, Vehicle>,
    /// The team.
    pub agents: Vec<AgentSpec>,
    /// Gains and initial estimates, the same for every agent; left out, the default law with
    /// every gain derived.
    #[serde(default)]
    pub controller: ControllerSpec,
    /// The allocation QP.
    #[serde(default)]
    pub allocation: AllocationSpec,
    /// Actuator response.
    #[serde(default)]
    pub actuators: ActuatorSpec,
    /// The desired motion of `P_s`.
    pub reference: ReferenceSpec,
    /// The initial state of `P_s`.
    pub initial: InitialSpec,
    /// Measurement noise (off unless given).
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Scheduled events.
    #[serde(default)]
    pub events: Vec<Event>,
    /// Analyses computed beside the mission (they never change what the agents do).
    #[serde(default)]
    pub analysis: AnalysisSpec,
}

fn kappa_min() -> f64 {
    cotransport_control::gains::DEFAULT_KAPPA_MIN
}

fn gravity<'de, D: Deserializer<'de>>(d: D) -> Result<Gravity, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Raw {
        Number(f64),
        Name(String),
    }
    match Raw::deserialize(d)? {
        Raw::Number(g) if g.is_finite() && g >= 0.0 => Ok(Gravity(g)),
        Raw::Number(g) => Err(serde::de::Error::custom(format!(
            "gravity {g} must be finite and ≥ 0 (m/s²)"
        ))),
        Raw::Name(s) => s
            .parse::<Gravity>()
            .map_err(|e| serde::de::Error::custom(e.0)),
    }
}

/// The controller keys a file may leave out, to be derived from its team (docs/tuning.md), in
/// file order.
pub const DERIVED_KEYS: [&str; 7] = [
    "beta",
    "k",
    "gamma_a",
    "gamma_d",
    "initial_a",
    "mass_max",
    "grasp_error_max",
];

/// The keys of [`DERIVED_KEYS`] that bound the estimates rather than set a gain: derived
/// without the rule's loop rate, so even for a team that has no spare authority.
pub const BOUND_KEYS: [&str; 2] = ["mass_max", "grasp_error_max"];

/// The smallest scenario file: only the keys no file may leave out.
pub const KEYS_EXAMPLE: &str = r#"name = "example"
duration = 10.0
physics_step = 0.001
control_period = 0.01
gravity = "earth"

[payload]
mass = 5.0
com = [0.1, 0.0, -0.05]
inertia_com = [[0.5, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, 0.0, 1.2]]

[[agents]]
vehicle = "hexarotor"
grasp = [1.0, 0.0, 0.1]
initial_d = [1.0, 0.0, 0.1]

[[agents]]
vehicle = "hexarotor"
grasp = [-0.5, 0.9, 0.1]
initial_d = [-0.5, 0.9, 0.1]

[[agents]]
vehicle = "hexarotor"
grasp = [-0.5, -0.9, 0.1]
initial_d = [-0.5, -0.9, 0.1]

[reference]
kind = "hold"
position = [0.0, 0.0, 0.0]
attitude = [0.0, 0.0, 0.0]

[initial]
position = [0.0, 0.0, 0.0]
attitude = [0.0, 0.0, 0.0]
"#;

/// One agent: which vehicle, where it grasps, what it first believes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// A preset name or a key of `[vehicles]`.
    pub vehicle: String,
    /// The grasp point relative to `P_s`, payload frame, m (the paper's `d_i`... of the gripper;
    /// the vehicle's centre of mass sits at `grasp − R_BU l_g`).
    pub grasp: [f64; 3],
    /// `d̂_i(0)`: the agent's first estimate of its centre of mass relative to `P_s`, m.
    pub initial_d: [f64; 3],
}

/// Gains (diagonals) and the initial parameter estimate, shared by the team, and the two
/// choices of docs/model.md §7: how the parameters are shared and where the damping acts.
///
/// Any of [`DERIVED_KEYS`] left out of the file is derived from the team by
/// the tuning rule (`tuning::derive`, `tuning::mass_max` and
/// `tuning::grasp_error_max`, docs/tuning.md); [`ControllerSpec::derived`] lists
/// which, and the scenario written back holds the numbers with a comment saying so.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawController")]
pub struct ControllerSpec {
    /// How the team's parameters are split: `"own-point"` (the default: each agent's `gamma_a`
    /// and `initial_a` are read about its own `initial_d` and moved to `P_s` once), `"equal"`
    /// (the paper's), or `"centralized"` — a baseline that **needs communication**:
    /// one estimate (the sum of the own-point starts, with the sum of their gains) and the
    /// team's total wrench allocated jointly over every living actuator (docs/model.md §8).
    pub sharing: Sharing,
    /// Where `K` acts: `"margin-aware"` (the default: own-point, with each agent's torque
    /// damping weighed each tick by what its own actuators can realise, down to `kappa_min` of
    /// it; docs/load-sharing.md), `"own-point"` (`−G_i K G_iᵀ s`), or `"p_s"` (the paper's
    /// `−K s`).
    pub feedback: Feedback,
    /// `κ_min` ∈ (0, 1] under `feedback = "margin-aware"`: the smallest fraction of `k`'s torque
    /// entries an agent keeps (default 0.05).
    pub kappa_min: f64,
    /// `β`, 1/s.
    pub beta: f64,
    /// Diagonal of `K`: N s/m (first three), N m s/rad (last three).
    pub k: [f64; 6],
    /// Diagonal of `Γ_a` (`Γ_θ` under own-point sharing), in the units of `a` squared per
    /// joule (kg²/J, kg²m²/J, kg²m⁴/J).
    pub gamma_a: [f64; 10],
    /// Diagonal of `Γ_d`, m²/J.
    pub gamma_d: [f64; 3],
    /// `â_i(0)` (`θ_i(0)`, about the agent's `initial_d`, under own-point sharing), the same for
    /// every agent: `[m, m c_x, m c_y, m c_z, J_xx, J_xy, J_xz, J_yy, J_yz, J_zz]` (kg, kg m,
    /// kg m²).
    pub initial_a: [f64; 10],
    /// The largest mass share an agent's estimate may hold, kg: after each step its estimate
    /// is projected onto `0 ≤ m̂_i ≤ mass_max` in the Lyapunov function's metric, which keeps
    /// the proof while `mass_max` bounds the composite's mass (docs/model.md §8; derived: the team's
    /// vehicles plus the payload mass bound). It stops the mass estimate winding up while the
    /// actuators cannot deliver. Not used under centralized sharing.
    pub mass_max: f64,
    /// How far an agent's point may lie from its `initial_d`, m: its estimate `d̂_i` is projected
    /// onto that ball (in `Γ_d⁻¹`'s metric), which keeps the proof while the true point lies
    /// in it (derived: the team's mean grasp distance from `P_s`).
    pub grasp_error_max: f64,
    /// Adaptation deadband on `|s|` (0: off; a departure from the proof).
    pub deadband: f64,
    /// The measurement noise whose bias the adaptation removes (docs/noise.md), an inline
    /// table `{ attitude = rad, velocity = m/s, angular_velocity = rad/s }` of standard
    /// deviations per axis per sample; zeros leave the paper's rates. Left out, the `[noise]`
    /// section's: the controller knows its sensor's specification.
    /// [`Scenario::compensated_noise`] gives the one in use.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<cotransport_control::MeasurementNoise>,
    /// The heaviest payload the derived gains are designed for, kg; only read when gains are
    /// derived (default: the team's capacity, `tuning::capacity`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub payload_mass_bound: Option<f64>,
    /// Each agent's state estimator: `"kalman"` (each agent filters its own sensor's samples,
    /// [`cotransport_control::Estimator`]) or `"none"` (the law reads the last sample as it
    /// is). Left out: `"kalman"` where the `[noise]` section has noise or measures the pose
    /// only, else `"none"` ([`Scenario::estimator`] gives the one in use).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorKind>,
    /// The estimator's natural frequency, rad/s, from which its process noise is formed
    /// ([`cotransport_control::ProcessNoise::for_bandwidth`]). Left out where the gains are
    /// derived (`k` left out), the tuning rule designs it with the loop and writes it back
    /// marked derived; else [`Scenario::estimator_bandwidth`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimator_bandwidth: Option<f64>,
    /// Which of [`DERIVED_KEYS`] the file left out, so were derived from the team (in
    /// [`DERIVED_KEYS`] order), then `"estimator_bandwidth"` where the rule designed the
    /// filter with the gains. Not a key of the file.
    #[serde(skip)]
    pub derived: Vec<&'static str>,
}

/// [`ControllerSpec`] as written: every key may be left out.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    #[serde(default)]
    sharing: Sharing,
    #[serde(default)]
    feedback: Feedback,
    #[serde(default = "kappa_min")]
    kappa_min: f64,
    beta: Option<f64>,
    k: Option<[f64; 6]>,
    gamma_a: Option<[f64; 10]>,
    gamma_d: Option<[f64; 3]>,
    initial_a: Option<[f64; 10]>,
    mass_max: Option<f64>,
    grasp_error_max: Option<f64>,
    #[serde(default)]
    deadband: f64,
    noise: Option<cotransport_control::MeasurementNoise>,
    payload_mass_bound: Option<f64>,
    estimator: Option<EstimatorKind>,
    estimator_bandwidth: Option<f64>,
}

/// Which state estimator each agent runs (`controller.estimator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// The law reads the last sample as it is.
    None,
    /// A Kalman filter on position and velocity and a multiplicative EKF on attitude and
    /// angular velocity, on the agent's own samples ([`cotransport_control::Estimator`]).
    Kalman,
}

impl Default for ControllerSpec {
    /// The section left out: the default law, every gain derived.
    fn default() -> Self {
        RawController {
            sharing: Sharing::default(),
            feedback: Feedback::default(),
            kappa_min: kappa_min(),
            beta: None,
            k: None,
            gamma_a: None,
            gamma_d: None,
            initial_a: None,
            mass_max: None,
            grasp_error_max: None,
            deadband: 0.0,
            noise: None,
            payload_mass_bound: None,
            estimator: None,
            estimator_bandwidth: None,
        }
        .into()
    }
}

impl From<RawController> for ControllerSpec {
    fn from(raw: RawController) -> Self {
        let given = [
            raw.beta.is_some(),
            raw.k.is_some(),
            raw.gamma_a.is_some(),
            raw.gamma_d.is_some(),
            raw.initial_a.is_some(),
            raw.mass_max.is_some(),
            raw.grasp_error_max.is_some(),
        ];
        let derived = DERIVED_KEYS
            .iter()
            .zip(given)
            .filter(|(_, g)| !g)
            .map(|(k, _)| *k)
            .collect();
        // Placeholders until `Scenario::derive_gains` fills them.
        Self {
            sharing: raw.sharing,
            feedback: raw.feedback,
            kappa_min: raw.kappa_min,
            beta: raw.beta.unwrap_or(0.0),
            k: raw.k.unwrap_or([0.0; 6]),
            gamma_a: raw.gamma_a.unwrap_or([0.0; 10]),
            gamma_d: raw.gamma_d.unwrap_or([0.0; 3]),
            initial_a: raw.initial_a.unwrap_or([0.0; 10]),
            mass_max: raw.mass_max.unwrap_or(0.0),
            grasp_error_max: raw.grasp_error_max.unwrap_or(0.0),
            deadband: raw.deadband,
            noise: raw.noise,
            payload_mass_bound: raw.payload_mass_bound,
            estimator: raw.estimator,
            estimator_bandwidth: raw.estimator_bandwidth,
            derived,
        }
    }
}

/// The allocation method and weights, the same for every agent.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AllocationSpec {
    /// `active-set` (default), `clarabel` or `pseudo-inverse`.
    pub method: Method,
    /// QP weights.
    pub weights: Weights,
}

/// How actuators follow their commands.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// First-order lag time constant, s (0: outputs follow commands at once).
    pub lag: f64,
}

/// Analyses computed beside the mission, off the control path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSpec {
    /// The team oracle ([`crate::oracle`]): on every tick, whether any split of the team's total
    /// demand over every living actuator could have realised it. On by default; sweeps turn it
    /// off unless their file asks for it.
    pub oracle: bool,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self { oracle: true }
    }
}

/// The desired motion of `P_s`. Attitudes are rotation vectors (axis × angle, rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// Hold a pose.
    Hold {
        /// m.
        position: [f64; 3],
        /// Rotation vector, rad.
        attitude: [f64; 3],
    },
    /// `p_d = [A_x sin(ω_x t), A_y cos(ω_y t), z₀]` at a constant attitude (the paper's path).
    Lissajous {
        /// `[A_x, A_y]`, m.
        amplitude: [f64; 2],
        /// `[ω_x, ω_y]`, rad/s.
        frequency: [f64; 2],
        /// `z₀`, m.
        height: f64,
        /// Rotation vector, rad.
        attitude: [f64; 3],
    },
    /// The Lissajous path while swinging `Θ sin(Ω t)` about a world axis.
    SwingingLissajous {
        /// `[A_x, A_y]`, m.
        amplitude: [f64; 2],
        /// `[ω_x, ω_y]`, rad/s.
        frequency: [f64; 2],
        /// `z₀`, m.
        height: f64,
        /// Rotation vector, rad.
        attitude: [f64; 3],
        /// Swing axis, world frame (normalised).
        swing_axis: [f64; 3],
        /// `Θ`, rad.
        swing_amplitude: f64,
        /// `Ω`, rad/s.
        swing_frequency: f64,
    },
    /// Hold a position and bring a spin about a world axis to rest (see [`Detumble`]).
    Detumble {
        /// m.
        position: [f64; 3],
        /// Attitude at `t = 0`, rotation vector, rad.
        attitude: [f64; 3],
        /// Spin axis, world frame (normalised).
        axis: [f64; 3],
        /// Initial spin rate, rad/s.
        rate: f64,
        /// Time to rest, s.
        duration: f64,
    },
}

/// The initial state of `P_s` (world frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// m.
    pub position: [f64; 3],
    /// Rotation vector, rad.
    pub attitude: [f64; 3],
    /// m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// rad/s.
    #[serde(default)]
    pub angular_velocity: [f64; 3],
}

/// The agents' sensor: what it measures, how often, how late, and its Gaussian noise
/// (standard deviations per axis per sample, seeded). Left out: every agent reads the true pose
/// and twist every control tick.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseSpec {
    /// Seed of the generator (ChaCha8): the same seed gives the same noise.
    pub seed: u64,
    /// Position, m.
    pub position: f64,
    /// Attitude (a random rotation vector applied on the left), rad.
    pub attitude: f64,
    /// Velocity, m/s.
    pub velocity: f64,
    /// Angular velocity, rad/s.
    pub angular_velocity: f64,
    /// What each sample holds: `"pose-and-twist"` (the default) or `"pose"` (the twist is the
    /// agent's estimator's; needs `controller.estimator = "kalman"`).
    #[serde(skip_serializing_if = "is_default")]
    pub measures: cotransport_control::Measures,
    /// Samples per second, Hz, at most the control rate (default: the control rate). Samples
    /// are taken on the control ticks: at the first tick at or after each sensor instant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    /// How long after it is taken a sample reaches the agents, s: a whole number of control
    /// periods (default 0).
    #[serde(skip_serializing_if = "is_default")]
    pub latency: f64,
    /// `false` (the default): one sensor whose samples every agent reads (a broadcast);
    /// `true`: each agent its own sensor, its noise drawn on its own.
    #[serde(skip_serializing_if = "is_default")]
    pub per_agent: bool,
}

impl Default for NoiseSpec {
    fn default() -> Self {
        Self {
            seed: 0,
            position: 0.0,
            attitude: 0.0,
            velocity: 0.0,
            angular_velocity: 0.0,
            measures: cotransport_control::Measures::PoseAndTwist,
            rate: None,
            latency: 0.0,
            per_agent: false,
        }
    }
}

fn is_default<T: Default + PartialEq>(x: &T) -> bool {
    *x == T::default()
}

impl NoiseSpec {
    /// The deviations, as the estimator takes them.
    pub fn sensor_noise(&self) -> cotransport_control::SensorNoise {
        cotransport_control::SensorNoise {
            position: self.position,
            attitude: self.attitude,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
        }
    }

    /// Whether any noise is on.
    pub fn is_on(&self) -> bool {
        [
            self.position,
            self.attitude,
            self.velocity,
            self.angular_velocity,
        ]
        .iter()
        .any(|s| *s > 0.0)
    }
}

/// A scheduled event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "RawEvent", into = "RawEvent")]
pub struct Event {
    /// When, s.
    pub at: f64,
    /// What.
    pub kind: EventKind,
}

/// What happens at an event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// The agent stops: its actuators go to zero output and its controller halts; its mass stays.
    AgentLoss {
        /// Agent index.
        agent: usize,
    },
    /// One actuator freezes at its output at that instant; the agent does not know.
    ActuatorStuck {
        /// Agent index.
        agent: usize,
        /// Actuator index within the vehicle.
        actuator: usize,
    },
    /// One actuator stops producing anything (zero output); the agent does not know.
    ActuatorLost {
        /// Agent index.
        agent: usize,
        /// Actuator index within the vehicle.
        actuator: usize,
    },
    /// The payload's mass becomes `mass` (kg): its inertia scales by the same ratio and its
    /// centre of mass stays (losing or taking on uniformly spread material).
    PayloadMass {
        /// New payload mass, kg.
        mass: f64,
    },
}

/// An event as written in a file: `{ at = 10.0, kind = "agent-loss", agent = 0 }`.
#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
enum RawEvent {
    AgentLoss {
        at: f64,
        agent: usize,
    },
    ActuatorStuck {
        at: f64,
        agent: usize,
        actuator: usize,
    },
    ActuatorLost {
        at: f64,
        agent: usize,
        actuator: usize,
    },
    PayloadMass {
        at: f64,
        mass: f64,
    },
}

impl From<RawEvent> for Event {
    fn from(raw: RawEvent) -> Self {
        let (at, kind) = match raw {
            RawEvent::AgentLoss { at, agent } => (at, EventKind::AgentLoss { agent }),
            RawEvent::ActuatorStuck {
                at,
                agent,
                actuator,
            } => (at, EventKind::ActuatorStuck { agent, actuator }),
            RawEvent::ActuatorLost {
                at,
                agent,
                actuator,
            } => (at, EventKind::ActuatorLost { agent, actuator }),
            RawEvent::PayloadMass { at, mass } => (at, EventKind::PayloadMass { mass }),
        };
        Self { at, kind }
    }
}

impl From<Event> for RawEvent {
    fn from(e: Event) -> Self {
        let at = e.at;
        match e.kind {
            EventKind::AgentLoss { agent } => Self::AgentLoss { at, agent },
            EventKind::ActuatorStuck { agent, actuator } => Self::ActuatorStuck {
                at,
                agent,
                actuator,
            },
            EventKind::ActuatorLost { agent, actuator } => Self::ActuatorLost {
                at,
                agent,
                actuator,
            },
            EventKind::PayloadMass { mass } => Self::PayloadMass { at, mass },
        }
    }
}

impl EventKind {
    /// A short label for reports ("agent 0 lost").
    pub fn label(&self) -> String {
        match *self {
            Self::AgentLoss { agent } => format!("agent {agent} lost"),
            Self::ActuatorStuck { agent, actuator } => {
                format!("agent {agent} actuator {actuator} stuck")
            }
            Self::ActuatorLost { agent, actuator } => {
                format!("agent {agent} actuator {actuator} lost")
            }
            Self::PayloadMass { mass } => format!("payload mass {mass} kg"),
        }
    }
}

fn rotation(v: &[f64; 3]) -> Rotation3<f64> {
    exp(&Vector3::from(*v))
}

fn unit(field: &str, v: &[f64; 3]) -> Result<Unit<Vector3<f64>>, SimError> {
    Unit::try_new(Vector3::from(*v), 1e-9)
        .ok_or_else(|| SimError::invalid(field, "must not be zero"))
}

/// The estimator's natural frequency as a multiple of the damping rate `K_f / m_v` of the
/// team's mean vehicle ([`Scenario::estimator_bandwidth`]).
pub const ESTIMATOR_BANDWIDTH_RATIO: f64 = 2.0;

impl Scenario {
    /// The estimator each agent runs: `controller.estimator` if given, else `"kalman"` where
    /// the sensor has noise or measures the pose only, else `"none"`.
    pub fn estimator(&self) -> EstimatorKind {
        self.controller
            .estimator
            .unwrap_or(if self.noise.is_on() || !self.noise.measures.twist() {
                EstimatorKind::Kalman
            } else {
                EstimatorKind::None
            })
    }

    /// The estimator's natural frequency, rad/s: `controller.estimator_bandwidth` if given (or
    /// derived with the gains),
    /// else [`ESTIMATOR_BANDWIDTH_RATIO`] times the damping rate `K_f / m_v` of the team's
    /// mean vehicle (the least of `k`'s force entries over the mean vehicle mass).
    pub fn estimator_bandwidth(&self) -> Result<f64, SimError> {
        if let Some(w) = self.controller.estimator_bandwidth {
            return Ok(w);
        }
        let team = self.team()?;
        let mean_mass =
            team.iter().map(|(v, _)| v.body.mass()).sum::<f64>() / team.len().max(1) as f64;
        let k = &self.controller.k;
        Ok(ESTIMATOR_BANDWIDTH_RATIO * k[0].min(k[1]).min(k[2]) / mean_mass)
    }

    /// The process noise each agent's estimator assumes: the one that gives it
    /// [`Self::estimator_bandwidth`] on the sensor's noise and sample period
    /// ([`cotransport_control::ProcessNoise::for_bandwidth`]).
    pub fn process_noise(&self) -> Result<cotransport_control::ProcessNoise, SimError> {
        Ok(cotransport_control::ProcessNoise::for_bandwidth(
            self.estimator_bandwidth()?,
            &self.noise.sensor_noise(),
            self.sample_period(),
        ))
    }

    /// The sensor's sample period, s (`1 / noise.rate`, or the control period).
    pub fn sample_period(&self) -> f64 {
        self.noise.rate.map_or(self.control_period, |r| 1.0 / r)
    }

    /// How late the state the law reads is, on average, behind the sample it comes from, s:
    /// the sensor's latency plus its mean hold `(T_s − T) / 2` (0 for a sensor at the control
    /// rate on time).
    pub fn sensor_delay(&self) -> f64 {
        self.noise.latency + 0.5 * (self.sample_period() - self.control_period).max(0.0)
    }

    /// The sensor's latency in control ticks.
    pub fn latency_ticks(&self) -> usize {
        (self.noise.latency / self.control_period).round() as usize
    }

    /// The measurement noise the adaptation compensates: `controller.noise` if given; else,
    /// with an estimator, the deviations of the part of its settled error the sensor's noise
    /// makes, where the law reads it ([`Self::sensor_delay`] after its sample;
    /// [`cotransport_control::estimator::noise_deviations`]); else the `[noise]` section's
    /// attitude, velocity and angular velocity deviations.
    pub fn compensated_noise(&self) -> Result<cotransport_control::MeasurementNoise, SimError> {
        if let Some(n) = self.controller.noise {
            return Ok(n);
        }
        let n = match self.estimator() {
            EstimatorKind::None => self.noise.sensor_noise(),
            EstimatorKind::Kalman => cotransport_control::estimator::noise_deviations(
                self.noise.sensor_noise(),
                self.process_noise()?,
                self.noise.measures,
                self.sample_period(),
                self.sensor_delay(),
            ),
        };
        Ok(cotransport_control::MeasurementNoise {
            attitude: n.attitude,
            velocity: n.velocity,
            angular_velocity: n.angular_velocity,
        })
    }

    /// The vehicle agent `i` flies: a `[vehicles]` entry, else a preset.
    pub fn vehicle(&self, i: usize) -> Result<Vehicle, SimError> {
        let name = &self.agents[i].vehicle;
        match self.vehicles.get(name) {
            Some(v) => Ok(v.clone()),
            None => presets::by_name(name).map_err(|e| {
                SimError::invalid(
                    format!("agents[{i}].vehicle"),
                    format!("{e}, and no [vehicles.{name}] is given"),
                )
            }),
        }
    }

    /// Each agent's vehicle and where it sits: its centre of mass at `grasp − R_BU l_g` (payload
    /// frame, relative to `P_s`), its frame turned by the vehicle's mounting `R_BU`.
    pub fn team(&self) -> Result<Vec<(Vehicle, crate::Mount)>, SimError> {
        (0..self.agents.len())
            .map(|i| {
                let vehicle = self.vehicle(i)?;
                let mount = crate::Mount {
                    centre: Vector3::from(self.agents[i].grasp)
                        - vehicle.mounting * vehicle.gripper_offset,
                    rotation: vehicle.mounting,
                };
                Ok((vehicle, mount))
            })
            .collect()
    }

    /// The number of control ticks.
    pub fn ticks(&self) -> usize {
        (self.duration / self.control_period).round() as usize
    }

    /// Physics steps per control tick.
    pub fn substeps(&self) -> usize {
        (self.control_period / self.physics_step).round() as usize
    }

    /// The reference trajectory.
    pub fn trajectory(&self) -> Result<Box<dyn Trajectory + Send>, SimError> {
        Ok(match self.reference {
            ReferenceSpec::Hold { position, attitude } => Box::new(Hold {
                position: position.into(),
                rotation: rotation(&attitude),
            }),
            ReferenceSpec::Lissajous {
                amplitude,
                frequency,
                height,
                attitude,
            } => Box::new(Lissajous {
                amplitude,
                frequency,
                height,
                rotation: rotation(&attitude),
            }),
            ReferenceSpec::SwingingLissajous {
                amplitude,
                frequency,
                height,
                attitude,
                swing_axis,
                swing_amplitude,
                swing_frequency,
            } => Box::new(SwingingLissajous {
                path: Lissajous {
                    amplitude,
                    frequency,
                    height,
                    rotation: rotation(&attitude),
                },
                axis: unit("reference.swing_axis", &swing_axis)?,
                amplitude: swing_amplitude,
                frequency: swing_frequency,
            }),
            ReferenceSpec::Detumble {
                position,
                attitude,
                axis,
                rate,
                duration,
            } => {
                positive("reference.duration", duration)?;
                Box::new(Detumble {
                    position: position.into(),
                    rotation: rotation(&attitude),
                    axis: unit("reference.axis", &axis)?,
                    rate,
                    duration,
                })
            }
        })
    }

    /// The initial state of `P_s`.
    pub fn initial_state(&self) -> BodyState {
        let i = &self.initial;
        BodyState {
            position: i.position.into(),
            rotation: rotation(&i.attitude),
            twist: Vector6::new(
                i.velocity[0],
                i.velocity[1],
                i.velocity[2],
                i.angular_velocity[0],
                i.angular_velocity[1],
                i.angular_velocity[2],
            ),
        }
    }
}

/// `text` (a scenario as TOML) with `comment` above its `[controller]` table and `  # derived`
/// after each of `keys` in it.
pub fn mark_derived(text: &str, comment: &str, keys: &[&str]) -> String {
    let mut out = String::with_capacity(text.len() + comment.len() + 64);
    let mut in_controller = false;
    for line in text.lines() {
        if line.starts_with('[') {
            in_controller = line.trim() == "[controller]";
            if in_controller {
                out.push_str(comment);
            }
        }
        out.push_str(line);
        let key = line.split('=').next().unwrap_or("").trim();
        if in_controller && keys.contains(&key) {
            out.push_str("  # derived");
        }
        out.push('\n');
    }
    out
}

/// The commented TOML text of a built-in scenario.
pub fn builtin_text(name: &str) -> Result<&'static str, SimError> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            SimError::invalid(
                "scenario",
                format!("no built-in {name:?} (one of {})", names.join(", ")),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_parse_validate_and_round_trip() {
        for (name, _) in BUILTIN {
            let s = Scenario::builtin(name).unwrap();
            assert_eq!(s.name, name);
            let again = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
            assert_eq!(again, s, "{name}");
        }
    }

    /// The default mission's text without its `[controller]` section, or without the two law
    /// keys, flies the default law on derived gains; the paper's law must be asked for.
    #[test]
    fn a_file_that_leaves_the_law_out_flies_the_default_law() {
        let text = builtin_text(DEFAULT).unwrap();
        let mut in_controller = false;
        let without_section: String = text
            .lines()
            .filter(|l| {
                if l.starts_with('[') {
                    in_controller = l.trim() == "[controller]";
                }
                !in_controller
            })
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(!without_section.contains("[controller]"));
        let without_keys: String = text
            .lines()
            .filter(|l| !l.starts_with("sharing") && !l.starts_with("feedback"))
            .map(|l| format!("{l}\n"))
            .collect();
        for text in [without_section, without_keys] {
            let s = Scenario::from_toml(&text).unwrap();
            assert_eq!(s.controller.sharing, Sharing::OwnPoint);
            assert_eq!(s.controller.feedback, Feedback::MarginAware);
            s.validate().unwrap();
        }
        let s = with("\nsharing = \"own-point\"", "\nsharing = \"equal\"").unwrap();
        assert_eq!(s.controller.sharing, Sharing::Equal);
    }

    fn with(old: &str, new: &str) -> Result<Scenario, SimError> {
        let text = builtin_text(DEFAULT).unwrap();
        assert!(text.contains(old), "{old}");
        Scenario::from_toml(&text.replacen(old, new, 1))
    }

    #[test]
    fn refuses_unknown_keys_and_bad_values_naming_the_field() {
        let e = with("duration = ", "durration = 1.0\nduration = ").unwrap_err();
        assert!(e.to_string().contains("durration"), "{e}");
        let e = with("control_period = 0.01", "control_period = 0.0015").unwrap_err();
        assert!(e.to_string().starts_with("control_period:"), "{e}");
        let e = with("at = 10.0", "at = 1000.0").unwrap_err();
        assert!(e.to_string().starts_with("events[0].at:"), "{e}");
        let e = with("agent = 0", "agent = 7").unwrap_err();
        assert!(e.to_string().starts_with("events[0].agent:"), "{e}");
        let e = with("gravity = \"earth\"", "gravity = \"jupiter\"").unwrap_err();
        assert!(e.to_string().contains("jupiter"), "{e}");
        let e = with("vehicle = \"hexarotor\"", "vehicle = \"blimp\"").unwrap_err();
        assert!(e.to_string().starts_with("agents[0].vehicle:"), "{e}");
    }

    #[test]
    fn gravity_by_name_or_value() {
        let s = with("gravity = \"earth\"", "gravity = 3.71").unwrap();
        assert_eq!(s.gravity, Gravity::MARS);
        let s = with("gravity = \"earth\"", "gravity = \"moon\"").unwrap();
        assert_eq!(s.gravity, Gravity::MOON);
        assert!(with("gravity = \"earth\"", "gravity = -1.0").is_err());
    }

    /// The default mission with a `[noise]` section of `keys` and `controller` keys added.
    fn sensed(keys: &str, controller: &str) -> Result<Scenario, SimError> {
        let text = builtin_text(DEFAULT).unwrap();
        assert!(text.contains("[controller]\n"));
        let text = text.replacen(
            "[controller]\n",
            &format!("[controller]\n{controller}\n"),
            1,
        );
        Scenario::from_toml(&format!("{text}\n[noise]\n{keys}\n"))
    }

    #[test]
    fn the_sensor_keys_are_checked_by_name() {
        for (keys, controller, field) in [
            ("rate = 0.0", "", "noise.rate:"),
            ("rate = 250.0", "", "noise.rate:"),
            ("latency = -0.01", "", "noise.latency:"),
            ("latency = 0.015", "", "noise.latency:"),
            ("latency = 1e9", "", "noise.latency:"),
            (
                "measures = \"pose\"",
                "estimator = \"none\"",
                "noise.measures:",
            ),
            ("measures = \"velocity\"", "", "measures"),
            ("", "estimator = \"particle\"", "estimator"),
            (
                "",
                "estimator_bandwidth = 0.0",
                "controller.estimator_bandwidth:",
            ),
            (
                "",
                "estimator_bandwidth = 1e308",
                "controller.estimator_bandwidth:",
            ),
        ] {
            let e = sensed(keys, controller).unwrap_err().to_string();
            assert!(e.contains(field), "{keys} {controller}: {e}");
            assert!(!e.contains('\n') && e.len() < 300, "{e}");
        }
        let ok = sensed(
            "rate = 50.0\nlatency = 0.02\nper_agent = true\nmeasures = \"pose\"",
            "",
        )
        .unwrap();
        assert_eq!(ok.estimator(), EstimatorKind::Kalman);
        assert_eq!((ok.sample_period(), ok.latency_ticks()), (0.02, 2));
    }

    /// The estimator is on where the sensor is noisy or measures the pose only, off where
    /// every agent reads the truth; either way a file may say which.
    #[test]
    fn the_estimator_defaults_to_where_it_is_needed() {
        assert_eq!(sensed("", "").unwrap().estimator(), EstimatorKind::None);
        assert_eq!(
            sensed("velocity = 0.005", "").unwrap().estimator(),
            EstimatorKind::Kalman
        );
        assert_eq!(
            sensed("velocity = 0.005", "estimator = \"none\"")
                .unwrap()
                .estimator(),
            EstimatorKind::None
        );
        assert_eq!(
            sensed("", "estimator = \"kalman\"").unwrap().estimator(),
            EstimatorKind::Kalman
        );
        // With the filter, the compensated noise is what the filter leaves: less than the
        // sensor's.
        let s = sensed(
            "velocity = 0.005\nangular_velocity = 0.0087\nposition = 0.001\nattitude = 0.0087",
            "",
        )
        .unwrap();
        let c = s.compensated_noise().unwrap();
        assert!(c.velocity > 0.0 && c.velocity < 0.005, "{c:?}");
        let raw = sensed("velocity = 0.005", "estimator = \"none\"").unwrap();
        assert_eq!(raw.compensated_noise().unwrap().velocity, 0.005);
    }
}
