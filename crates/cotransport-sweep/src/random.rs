//! Random missions: the draw rules of a sweep's `[random]` table, and the mission each run
//! draws from them (docs/sweeps.md, "Random missions").
//!
//! Each run draws, from ChaCha8 on the sweep's seed and the run's draw stream, a whole mission:
//! a team (kind, size, vehicles: presets and parametric hexarotors, mixed teams allowed), its
//! gravity (aerial teams under Earth's, space tugs in none), a payload (shape, size, mass as a
//! fraction of the team's [`capacity`](cotransport_sim::tuning::capacity), uniform density so
//! its centre of mass and inertia follow, the measurement point `P_s` off the centre of mass),
//! grasp points spread along the payload's top outline, a reference, a start off it, actuator
//! lag, control period, measurement noise and an agent lost at a random time or none. The gains
//! are derived from the drawn team ([`cotransport_sim::tuning`]); the base scenario gives the
//! rest (duration, physics step, the law, the allocator).

use std::f64::consts::PI;

use cotransport_alloc::presets::{self, HexarotorGeometry};
use cotransport_model::{Gravity, InertialParams};
use cotransport_sim::scenario::{
    AgentSpec, Event, EventKind, InitialSpec, NoiseSpec, ReferenceSpec,
};
use cotransport_sim::{Scenario, oracle, tuning};
use nalgebra::{Matrix3, Vector3};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::Rng;
use rand_distr::{Distribution, Uniform};
use serde::{Deserialize, Serialize};

use crate::error::SweepError;
use crate::param::{Grouping, Param, ParamColumn, ParamType};

/// A kind of team.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TeamKind {
    /// The `hexarotor` preset, Earth gravity.
    Hexarotor,
    /// One parametric hexarotor drawn for the whole team, Earth gravity.
    ParametricHexarotor,
    /// Each agent a `hexarotor` or one of two parametric hexarotors, Earth gravity.
    MixedHexarotor,
    /// The `space-tug` preset (nozzles and wheels), zero gravity.
    SpaceTug,
    /// The `space-tug-12` preset (twelve one-way thrusters), zero gravity.
    #[serde(rename = "space-tug-12")]
    SpaceTug12,
    /// Each agent a `space-tug` or a `space-tug-12`, zero gravity.
    MixedTug,
}

impl TeamKind {
    /// The name in sweep files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hexarotor => "hexarotor",
            Self::ParametricHexarotor => "parametric-hexarotor",
            Self::MixedHexarotor => "mixed-hexarotor",
            Self::SpaceTug => "space-tug",
            Self::SpaceTug12 => "space-tug-12",
            Self::MixedTug => "mixed-tug",
        }
    }

    fn aerial(self) -> bool {
        matches!(
            self,
            Self::Hexarotor | Self::ParametricHexarotor | Self::MixedHexarotor
        )
    }
}

/// A payload shape, of uniform density.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// A thin plate, 5 cm thick.
    Panel,
    /// A box 0.3–0.8 m tall.
    Box,
    /// A cylinder grasped along its top line.
    Rod,
    /// Two 5 cm plates joined in an L.
    LShape,
}

impl Shape {
    /// The name in sweep files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Panel => "panel",
            Self::Box => "box",
            Self::Rod => "rod",
            Self::LShape => "l-shape",
        }
    }
}

/// A kind of reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceKind {
    /// The paper's Lissajous path at a constant attitude.
    Lissajous,
    /// The Lissajous path while swinging about a horizontal axis.
    Swinging,
    /// Hold the start pose.
    Hold,
}

impl ReferenceKind {
    /// The name in sweep files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Lissajous => "lissajous",
            Self::Swinging => "swinging",
            Self::Hold => "hold",
        }
    }
}

/// A kind of sensor the team measures the payload with ([`MOTION_CAPTURE_NOISE`] times the
/// draw's noise level).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensorKind {
    /// One motion-capture system's pose and twist, broadcast to the team at the control rate.
    Broadcast,
    /// Each agent's own motion capture of the pose only (the twist is its filter's), at
    /// [`MOTION_CAPTURE_RATE`] (at most the control rate) and [`MOTION_CAPTURE_LATENCY`] late
    /// (in whole control periods, at least one).
    OwnPose,
}

impl SensorKind {
    /// The name in sweep files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::Broadcast => "broadcast",
            Self::OwnPose => "own-pose",
        }
    }
}

/// A motion-capture system's frame rate, Hz.
pub const MOTION_CAPTURE_RATE: f64 = 120.0;
/// A motion-capture system's latency, s.
pub const MOTION_CAPTURE_LATENCY: f64 = 0.005;

/// The draw rules (`[random]` of a sweep file); every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomMissions {
    /// Team sizes, drawn uniformly.
    pub team_sizes: Vec<usize>,
    /// Team kinds, drawn uniformly.
    pub teams: Vec<TeamKind>,
    /// Payload shapes, drawn uniformly.
    pub shapes: Vec<Shape>,
    /// References, drawn uniformly.
    pub references: Vec<ReferenceKind>,
    /// Payload mass over the team's capacity, `[low, high)`.
    pub capacity_ratio: [f64; 2],
    /// First-order lag of rotors, `[low, high)` s.
    pub rotor_lag: [f64; 2],
    /// First-order lag of thrusters and wheels, `[low, high)` s.
    pub thruster_lag: [f64; 2],
    /// Control periods, s, drawn uniformly (whole multiples of the base's physics step).
    pub control_periods: Vec<f64>,
    /// Noise levels, drawn uniformly, in multiples of motion capture's
    /// ([`MOTION_CAPTURE_NOISE`]: 1 mm, 0.5°, 5 mm/s, 0.5°/s standard deviations).
    pub noise_levels: Vec<u32>,
    /// Sensors, drawn uniformly.
    pub sensors: Vec<SensorKind>,
    /// Probability that an agent is lost.
    pub loss_probability: f64,
    /// When it is lost, as fractions of the duration, `[low, high)`.
    pub loss_window: [f64; 2],
}

impl Default for RandomMissions {
    fn default() -> Self {
        Self {
            team_sizes: vec![3, 4, 5, 6, 8, 16],
            teams: vec![
                TeamKind::Hexarotor,
                TeamKind::ParametricHexarotor,
                TeamKind::MixedHexarotor,
                TeamKind::SpaceTug,
                TeamKind::SpaceTug12,
                TeamKind::MixedTug,
            ],
            shapes: vec![Shape::Panel, Shape::Box, Shape::Rod, Shape::LShape],
            references: vec![
                ReferenceKind::Lissajous,
                ReferenceKind::Swinging,
                ReferenceKind::Hold,
            ],
            capacity_ratio: [0.05, 0.5],
            rotor_lag: [0.02, 0.05],
            thruster_lag: [0.005, 0.02],
            control_periods: vec![0.002, 0.005, 0.01],
            noise_levels: vec![0, 1, 2],
            sensors: vec![SensorKind::Broadcast, SensorKind::OwnPose],
            loss_probability: 0.75,
            loss_window: [0.15, 0.5],
        }
    }
}

/// Standard deviations of one noise level: position (m), attitude (rad), velocity (m/s),
/// angular velocity (rad/s) — a motion-capture system's 1 mm, 0.5°, 5 mm/s, 0.5°/s.
pub const MOTION_CAPTURE_NOISE: [f64; 4] = [1e-3, 0.5 * PI / 180.0, 5e-3, 0.5 * PI / 180.0];

/// Thrust coefficient of the parametric hexarotors' rotors, N s²/rad².
const ROTOR_K_F: f64 = 3.2e-4;

/// The columns a random mission adds to the table, in order.
pub fn columns(rules: &RandomMissions) -> Vec<ParamColumn> {
    let text = |values: Vec<&str>| {
        Grouping::Values(
            values
                .into_iter()
                .map(|v| Param::Text(v.to_owned()))
                .collect(),
        )
    };
    let col = |name: &str, ty, unit: &str, what: &str, grouping| ParamColumn {
        name: name.to_owned(),
        ty,
        unit: unit.to_owned(),
        description: format!("random mission: {what}"),
        grouping,
        grid: false,
    };
    vec![
        col(
            "team",
            ParamType::Text,
            "",
            "the team's kind",
            text(rules.teams.iter().map(|t| t.name()).collect()),
        ),
        col(
            "team_size",
            ParamType::Int,
            "",
            "number of agents",
            Grouping::Values(
                rules
                    .team_sizes
                    .iter()
                    .map(|n| Param::Int(*n as i64))
                    .collect(),
            ),
        ),
        col(
            "gravity",
            ParamType::Text,
            "",
            "earth (aerial teams) or zero (space tugs)",
            text(vec!["earth", "zero"]),
        ),
        col(
            "shape",
            ParamType::Text,
            "",
            "the payload's shape",
            text(rules.shapes.iter().map(|s| s.name()).collect()),
        ),
        col(
            "reference",
            ParamType::Text,
            "",
            "the reference's kind",
            text(rules.references.iter().map(|r| r.name()).collect()),
        ),
        col(
            "capacity_ratio",
            ParamType::Float,
            "",
            "payload mass over the team's capacity (cotransport_sim::tuning::capacity)",
            Grouping::Bins {
                range: Some(rules.capacity_ratio),
                bins: 5,
            },
        ),
        col(
            "payload_mass_kg",
            ParamType::Float,
            "kg",
            "the payload's mass",
            Grouping::None,
        ),
        col(
            "lag_s",
            ParamType::Float,
            "s",
            "actuators' first-order lag",
            Grouping::Bins {
                range: Some([
                    rules.thruster_lag[0].min(rules.rotor_lag[0]),
                    rules.thruster_lag[1].max(rules.rotor_lag[1]),
                ]),
                bins: 5,
            },
        ),
        col(
            "control_period_s",
            ParamType::Float,
            "s",
            "control period",
            Grouping::Values(
                rules
                    .control_periods
                    .iter()
                    .map(|p| Param::Float(*p))
                    .collect(),
            ),
        ),
        col(
            "noise_level",
            ParamType::Int,
            "",
            "measurement noise in multiples of motion capture's (1 mm, 0.5°, 5 mm/s, 0.5°/s)",
            Grouping::Values(
                rules
                    .noise_levels
                    .iter()
                    .map(|l| Param::Int(*l as i64))
                    .collect(),
            ),
        ),
        col(
            "sensor",
            ParamType::Text,
            "",
            "broadcast (pose and twist at the control rate, one for the team) or own-pose (each \
             agent's own pose-only motion capture at 120 Hz or the control rate, 5 ms late in \
             whole control periods, at least one)",
            text(rules.sensors.iter().map(|s| s.name()).collect()),
        ),
        col(
            "agent_lost",
            ParamType::Bool,
            "",
            "whether an agent is lost",
            Grouping::Values(vec![Param::Bool(false), Param::Bool(true)]),
        ),
        col(
            "lost_agent",
            ParamType::Int,
            "",
            "which agent is lost (-1: none)",
            Grouping::None,
        ),
        col(
            "loss_time_s",
            ParamType::Float,
            "s",
            "when it is lost (-1: no loss)",
            Grouping::None,
        ),
        col(
            "hover_load",
            ParamType::Float,
            "",
            "the share of the living team's authority that holding the composite still takes, \
             at its weakest (after the loss, if any): 1/λ for the team oracle's hover margin λ \
             (cotransport_sim::oracle::hover_margin); -1 in zero gravity or where the team \
             cannot hold it",
            Grouping::Bins {
                range: Some([0.0, 1.0]),
                bins: 10,
            },
        ),
    ]
}

/// Refuses draw rules that cannot draw (empty lists, bad ranges), naming the field.
pub fn check(rules: &RandomMissions, base: &Scenario) -> Result<(), SweepError> {
    let bad = |field: &str, why: String| SweepError::invalid(format!("random.{field}"), why);
    if rules.team_sizes.is_empty() || rules.team_sizes.iter().any(|n| *n < 2 || *n > 256) {
        return Err(bad("team_sizes", "must list sizes from 2 to 256".into()));
    }
    for (field, empty) in [
        ("teams", rules.teams.is_empty()),
        ("shapes", rules.shapes.is_empty()),
        ("references", rules.references.is_empty()),
        ("control_periods", rules.control_periods.is_empty()),
        ("noise_levels", rules.noise_levels.is_empty()),
        ("sensors", rules.sensors.is_empty()),
    ] {
        if empty {
            return Err(bad(field, "must not be empty".into()));
        }
    }
    for (field, [lo, hi], min) in [
        ("capacity_ratio", rules.capacity_ratio, 0.0),
        ("rotor_lag", rules.rotor_lag, 0.0),
        ("thruster_lag", rules.thruster_lag, 0.0),
        ("loss_window", rules.loss_window, 0.0),
    ] {
        if !(lo.is_finite() && hi.is_finite() && lo >= min && lo < hi) {
            return Err(bad(
                field,
                format!("needs {min} ≤ low < high, both finite, got [{lo}, {hi}]"),
            ));
        }
    }
    if rules.loss_window[1] > 1.0 {
        return Err(bad(
            "loss_window",
            "is a fraction of the duration: at most 1".into(),
        ));
    }
    if !(0.0..=1.0).contains(&rules.loss_probability) {
        return Err(bad("loss_probability", "must be in [0, 1]".into()));
    }
    for (k, p) in rules.control_periods.iter().enumerate() {
        let ratio = p / base.physics_step;
        if !(p.is_finite() && *p > 0.0 && (ratio - ratio.round()).abs() < 1e-9 * ratio) {
            return Err(bad(
                &format!("control_periods[{k}]"),
                format!(
                    "{p} s is not a whole multiple of the base's physics_step {} s",
                    base.physics_step
                ),
            ));
        }
    }
    Ok(())
}

fn uniform(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    Uniform::new(lo, hi).map_or(lo, |d| d.sample(rng))
}

fn pick<T: Copy>(rng: &mut ChaCha8Rng, values: &[T]) -> T {
    let k = Uniform::new(0, values.len()).map_or(0, |d| d.sample(rng));
    values[k]
}

/// A unit vector uniform on the sphere.
fn direction(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let z = uniform(rng, [-1.0, 1.0]);
    let phi = uniform(rng, [0.0, 2.0 * PI]);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A hexarotor drawn from its parameters: arm 0.5–1.2 m, tilt 10–30°, 40–120 N per rotor,
/// thrust-to-weight 2.5–4, inertia scaled from the `hexarotor` preset by mass × arm².
fn parametric_hexarotor(rng: &mut ChaCha8Rng) -> HexarotorGeometry {
    let arm = uniform(rng, [0.5, 1.2]);
    let tilt = uniform(rng, [10.0, 30.0]).to_radians();
    let thrust = uniform(rng, [40.0, 120.0]);
    let thrust_to_weight = uniform(rng, [2.5, 4.0]);
    let mass = 6.0 * thrust * tilt.cos() / (Gravity::EARTH.0 * thrust_to_weight);
    let preset = presets::HEXAROTOR;
    let scale = mass * arm * arm / (preset.mass * preset.arm * preset.arm);
    let top = (thrust / ROTOR_K_F).sqrt();
    HexarotorGeometry {
        arm,
        tilt,
        k_f: ROTOR_K_F,
        k_m: ROTOR_K_F * preset.k_m / preset.k_f,
        speed: [0.2 * top, top],
        mass,
        inertia: preset.inertia.map(|i| i * scale),
    }
}

/// A payload shape's outline for grasping: the top face's boundary as a closed polygon
/// (x, y about the centre of mass), its top height, its extents, and its inertia about the
/// centre of mass per unit mass.
struct Body {
    outline: Vec<[f64; 2]>,
    closed: bool,
    top: f64,
    half: Vector3<f64>,
    inertia_per_kg: Matrix3<f64>,
}

/// A solid box's inertia about its centre per unit mass, sides `a, b, c`.
fn box_inertia(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b)) / 12.0
}

fn draw_body(rng: &mut ChaCha8Rng, shape: Shape, span: f64) -> Body {
    let rect = |a: f64, b: f64| {
        vec![
            [-a / 2.0, -b / 2.0],
            [a / 2.0, -b / 2.0],
            [a / 2.0, b / 2.0],
            [-a / 2.0, b / 2.0],
        ]
    };
    match shape {
        Shape::Panel | Shape::Box => {
            let a = span * uniform(rng, [0.6, 1.4]);
            let b = span * uniform(rng, [0.6, 1.4]);
            let c = if shape == Shape::Panel {
                0.05
            } else {
                uniform(rng, [0.3, 0.8])
            };
            Body {
                outline: rect(a, b),
                closed: true,
                top: c / 2.0,
                half: Vector3::new(a, b, c) / 2.0,
                inertia_per_kg: box_inertia(a, b, c),
            }
        }
        Shape::Rod => {
            let length = span * uniform(rng, [1.5, 2.5]);
            let r = uniform(rng, [0.05, 0.1]);
            let axial = r * r / 2.0;
            let cross = (3.0 * r * r + length * length) / 12.0;
            Body {
                outline: vec![[-length / 2.0, 0.0], [length / 2.0, 0.0]],
                closed: false,
                top: r,
                half: Vector3::new(length / 2.0, r, r),
                inertia_per_kg: Matrix3::from_diagonal(&Vector3::new(axial, cross, cross)),
            }
        }
        Shape::LShape => {
            // Legs along x and y from the corner, each `w` wide, 5 cm thick; equal density.
            let (a, b) = (
                span * uniform(rng, [0.8, 1.6]),
                span * uniform(rng, [0.8, 1.6]),
            );
            let w = span * uniform(rng, [0.25, 0.45]);
            let t = 0.05;
            let legs = [
                (
                    a * w,
                    Vector3::new(a / 2.0, w / 2.0, 0.0),
                    box_inertia(a, w, t),
                ),
                (
                    (b - w) * w,
                    Vector3::new(w / 2.0, w + (b - w) / 2.0, 0.0),
                    box_inertia(w, b - w, t),
                ),
            ];
            let area: f64 = legs.iter().map(|l| l.0).sum();
            let centre = legs.iter().map(|l| l.1 * l.0).sum::<Vector3<f64>>() / area;
            let inertia = legs
                .iter()
                .map(|(m, c, j)| {
                    let f = m / area;
                    (j + cotransport_model::inertia::steiner(1.0, &(c - centre))) * f
                })
                .sum::<Matrix3<f64>>();
            let outline = [[0.0, 0.0], [a, 0.0], [a, w], [w, w], [w, b], [0.0, b]]
                .iter()
                .map(|p| [p[0] - centre.x, p[1] - centre.y])
                .collect();
            Body {
                outline,
                closed: true,
                top: t / 2.0,
                half: Vector3::new(a.max(b), a.max(b), t) / 2.0,
                inertia_per_kg: inertia,
            }
        }
    }
}

/// `n` points spread along the outline by arc length: equal spacing, a random phase, each
/// moved by up to a quarter of the spacing.
fn spread(rng: &mut ChaCha8Rng, body: &Body, n: usize) -> Vec<[f64; 2]> {
    let mut corners = body.outline.clone();
    if body.closed {
        corners.push(corners[0]);
    }
    let lengths: Vec<f64> = corners
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .collect();
    let total: f64 = lengths.iter().sum();
    let (spacing, phase) = if body.closed {
        (total / n as f64, uniform(rng, [0.0, 1.0]))
    } else {
        // An open line: points from end to end, the ends kept inside by half a spacing.
        (total / n as f64, 0.5)
    };
    (0..n)
        .map(|k| {
            let jitter = uniform(rng, [-0.25, 0.25]);
            let s = ((k as f64 + phase + jitter) * spacing).rem_euclid(total);
            let mut left = s;
            for (w, l) in corners.windows(2).zip(&lengths) {
                if left <= *l {
                    let f = if *l > 0.0 { left / l } else { 0.0 };
                    return [
                        w[0][0] + f * (w[1][0] - w[0][0]),
                        w[0][1] + f * (w[1][1] - w[0][1]),
                    ];
                }
                left -= l;
            }
            corners[corners.len() - 1]
        })
        .collect()
}

/// Run `draw`'s random mission built on `base`: the scenario (gains derived from its team) and
/// its column values, in [`columns`] order.
pub fn draw(
    rules: &RandomMissions,
    base: &Scenario,
    rng: &mut ChaCha8Rng,
) -> Result<(Scenario, Vec<Param>), SweepError> {
    let team = pick(rng, &rules.teams);
    let n = pick(rng, &rules.team_sizes);
    let mut s = base.clone();
    s.events.clear();
    s.vehicles.clear();
    s.gravity = if team.aerial() {
        Gravity::EARTH
    } else {
        Gravity(0.0)
    };
    // The team's vehicles.
    let parametric = [parametric_hexarotor(rng), parametric_hexarotor(rng)];
    let names: Vec<String> = (0..n)
        .map(|_| match team {
            TeamKind::Hexarotor => "hexarotor".to_owned(),
            TeamKind::ParametricHexarotor => "hex-a".to_owned(),
            TeamKind::MixedHexarotor => pick(rng, &["hexarotor", "hex-a", "hex-b"]).to_owned(),
            TeamKind::SpaceTug => "space-tug".to_owned(),
            TeamKind::SpaceTug12 => "space-tug-12".to_owned(),
            TeamKind::MixedTug => pick(rng, &["space-tug", "space-tug-12"]).to_owned(),
        })
        .collect();
    for (name, geometry) in ["hex-a", "hex-b"].iter().zip(&parametric) {
        if names.iter().any(|x| x == name) {
            s.vehicles.insert(
                (*name).to_owned(),
                presets::tilted_hexarotor(name, geometry),
            );
        }
    }
    // The payload: its shape scaled to the team, P_s off its centre of mass.
    let shape = pick(rng, &rules.shapes);
    let span = 1.0 + 0.4 * (n as f64).sqrt();
    let body = draw_body(rng, shape, span);
    let offset = Vector3::new(
        uniform(rng, [-0.3, 0.3]) * body.half.x,
        uniform(rng, [-0.3, 0.3]) * body.half.y,
        uniform(rng, [-0.5, 0.5]) * body.half.z,
    );
    let grasps = spread(rng, &body, n);
    s.agents = grasps
        .iter()
        .zip(&names)
        .map(|(g, name)| {
            let at = [g[0] - offset.x, g[1] - offset.y, body.top - offset.z];
            AgentSpec {
                vehicle: name.clone(),
                grasp: at,
                initial_d: at,
            }
        })
        .collect();
    // The reference; tugs' paths are slower (their thrusters give millinewtons per kilogram).
    let reference = pick(rng, &rules.references);
    let (amp, freq) = if team.aerial() {
        ([0.3, 1.0], [0.2, 0.6])
    } else {
        ([0.2, 0.6], [0.1, 0.3])
    };
    let amplitude = [uniform(rng, amp), uniform(rng, amp)];
    let frequency = [uniform(rng, freq), uniform(rng, freq)];
    let swing = direction(rng);
    let swing_axis = Vector3::new(swing.x, swing.y, 0.0)
        .try_normalize(1e-9)
        .unwrap_or(Vector3::x());
    let swing_amplitude = uniform(rng, [0.05, 0.2]);
    let swing_frequency = uniform(rng, freq);
    s.reference = match reference {
        ReferenceKind::Lissajous => ReferenceSpec::Lissajous {
            amplitude,
            frequency,
            height: 0.0,
            attitude: [0.0; 3],
        },
        ReferenceKind::Swinging => ReferenceSpec::SwingingLissajous {
            amplitude,
            frequency,
            height: 0.0,
            attitude: [0.0; 3],
            swing_axis: swing_axis.into(),
            swing_amplitude,
            swing_frequency,
        },
        ReferenceKind::Hold => ReferenceSpec::Hold {
            position: [0.0; 3],
            attitude: [0.0; 3],
        },
    };
    // The start: 5–20 cm and up to 0.1 rad off the reference's first pose, at rest.
    let start = s
        .trajectory()
        .map_err(|e| SweepError::invalid("random", e.to_string()))?
        .reference(0.0);
    let position = start.position + direction(rng) * uniform(rng, [0.05, 0.2]);
    let attitude = direction(rng) * uniform(rng, [0.0, 0.1]);
    s.initial = InitialSpec {
        position: position.into(),
        attitude: attitude.into(),
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
    };
    // Timing, lag, noise.
    let lag = uniform(
        rng,
        if team.aerial() {
            rules.rotor_lag
        } else {
            rules.thruster_lag
        },
    );
    s.actuators.lag = lag;
    s.control_period = pick(rng, &rules.control_periods);
    let level = pick(rng, &rules.noise_levels);
    let [p, a, v, w] = MOTION_CAPTURE_NOISE.map(|x| x * f64::from(level));
    // TOML integers are signed: a seed below 2⁶³ round-trips through the scenario file.
    let noise_seed = rng.next_u64() >> 1;
    s.noise = NoiseSpec {
        seed: noise_seed,
        position: p,
        attitude: a,
        velocity: v,
        angular_velocity: w,
        ..NoiseSpec::default()
    };
    // The loss.
    let lost = uniform(rng, [0.0, 1.0]) < rules.loss_probability;
    let lost_agent = Uniform::new(0, n).map_or(0, |d| d.sample(rng));
    let loss_time = uniform(rng, rules.loss_window) * s.duration;
    if lost {
        s.events.push(Event {
            at: loss_time,
            kind: EventKind::AgentLoss { agent: lost_agent },
        });
    }
    // The payload's mass: a fraction of the capacity of this team on this reference (which
    // does not depend on the payload).
    let ratio = uniform(rng, rules.capacity_ratio);
    let capacity =
        tuning::capacity(&s).map_err(|e| SweepError::invalid("random", e.to_string()))?;
    let mass = (ratio * capacity).max(1e-3);
    // The sensor, drawn last so the draws before it do not depend on the list.
    let sensor = pick(rng, &rules.sensors);
    if sensor == SensorKind::OwnPose {
        let t = s.control_period;
        s.noise.measures = cotransport_control::Measures::Pose;
        s.noise.rate = Some(MOTION_CAPTURE_RATE.min(1.0 / t));
        s.noise.latency = (MOTION_CAPTURE_LATENCY / t).round().max(1.0) * t;
        s.noise.per_agent = true;
    }
    s.payload = InertialParams::new(mass, -offset, body.inertia_per_kg * mass)
        .map_err(|e| SweepError::invalid("random", format!("the drawn payload: {e}")))?;
    // Gains from the drawn team, for the heaviest payload its capacity allows.
    s.controller.payload_mass_bound = None;
    s.controller.derived = cotransport_sim::scenario::DERIVED_KEYS.to_vec();
    s.description = format!(
        "random mission: {} × {n} ({}), {} payload {mass:.3} kg ({:.0} % of capacity), {} \
         reference, lag {:.0} ms, control {:.0} ms, noise level {level} ({} sensor), {}",
        team.name(),
        if team.aerial() {
            "Earth gravity"
        } else {
            "zero gravity"
        },
        shape.name(),
        100.0 * ratio,
        reference.name(),
        1e3 * lag,
        1e3 * s.control_period,
        sensor.name(),
        if lost {
            format!("agent {lost_agent} lost at {loss_time:.2} s")
        } else {
            "no loss".to_owned()
        }
    );
    let params = vec![
        Param::Text(team.name().to_owned()),
        Param::Int(n as i64),
        Param::Text(if team.aerial() { "earth" } else { "zero" }.to_owned()),
        Param::Text(shape.name().to_owned()),
        Param::Text(reference.name().to_owned()),
        Param::Float(ratio),
        Param::Float(mass),
        Param::Float(lag),
        Param::Float(s.control_period),
        Param::Int(i64::from(level)),
        Param::Text(sensor.name().to_owned()),
        Param::Bool(lost),
        Param::Int(if lost { lost_agent as i64 } else { -1 }),
        Param::Float(if lost { loss_time } else { -1.0 }),
        Param::Float(hover_load(&s)?),
    ];
    Ok((s, params))
}

/// The team oracle's hover load of `scenario` ([`oracle::hover_load`]), or -1 where there is
/// none (zero gravity, or a composite the living team cannot hold still).
fn hover_load(scenario: &Scenario) -> Result<f64, SweepError> {
    let load = oracle::hover_load(scenario)
        .map_err(|e| SweepError::invalid("random", format!("the hover margin: {e}")))?;
    Ok(load.unwrap_or(-1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Sweep;
    use cotransport_model::strategies::cases;
    use proptest::prelude::*;
    use rand_chacha::rand_core::SeedableRng;

    fn sweep() -> Sweep {
        Sweep::from_toml(crate::builtin::text("random-missions").unwrap()).unwrap()
    }

    fn shape() -> impl Strategy<Value = Shape> {
        prop_oneof![
            Just(Shape::Panel),
            Just(Shape::Box),
            Just(Shape::Rod),
            Just(Shape::LShape)
        ]
    }

    /// Mass-weighted sample points of a body of unit density: midpoints of a grid over its
    /// extents kept where `inside` says (boxes and the L's two legs), or of a grid in
    /// cylindrical coordinates (the rod). Independent of the closed forms `draw_body` uses.
    /// Gauss-Legendre nodes and weights on `[−1, 1]`, three points (exact to degree 5).
    const GAUSS_3: [(f64, f64); 3] = [
        (-0.774_596_669_241_483_4, 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        (0.774_596_669_241_483_4, 5.0 / 9.0),
    ];

    fn samples(body: &Body, shape: Shape) -> Vec<(Vector3<f64>, f64)> {
        let mut out = Vec::new();
        if shape == Shape::Rod {
            let (half_length, r) = (body.half.x, body.half.y);
            let (nx, nr, nt) = (80, 12, 24);
            for i in 0..nx {
                let x = -half_length + (i as f64 + 0.5) * 2.0 * half_length / nx as f64;
                for j in 0..nr {
                    let rho = (j as f64 + 0.5) * r / nr as f64;
                    for k in 0..nt {
                        let t = (k as f64 + 0.5) * 2.0 * PI / nt as f64;
                        let w = rho
                            * (r / nr as f64)
                            * (2.0 * PI / nt as f64)
                            * (2.0 * half_length / nx as f64);
                        out.push((Vector3::new(x, rho * t.cos(), rho * t.sin()), w));
                    }
                }
            }
            return out;
        }
        let (lo, hi) = body.outline.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        );
        // Across the thickness, three-point Gauss-Legendre: exact for the z² of the moments (a
        // midpoint rule of 6 cells left 1.5 % of a thick box's I_xx out, beyond the tolerance).
        let n = 120;
        let (dx, dy) = ((hi[0] - lo[0]) / n as f64, (hi[1] - lo[1]) / n as f64);
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (lo[0] + (i as f64 + 0.5) * dx, lo[1] + (j as f64 + 0.5) * dy);
                if !inside(&body.outline, x, y) {
                    continue;
                }
                for (node, weight) in GAUSS_3 {
                    let z = node * body.top;
                    out.push((Vector3::new(x, y, z), dx * dy * weight * body.top));
                }
            }
        }
        out
    }

    /// Even-odd rule: whether `(x, y)` lies inside the closed polygon.
    fn inside(polygon: &[[f64; 2]], x: f64, y: f64) -> bool {
        let mut odd = false;
        for (k, a) in polygon.iter().enumerate() {
            let b = polygon[(k + 1) % polygon.len()];
            if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
                odd = !odd;
            }
        }
        odd
    }

    fn distance_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
        let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if len2 > 0.0 {
            ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((ap[0] - t * ab[0]).powi(2) + (ap[1] - t * ab[1]).powi(2)).sqrt()
    }

    proptest! {
        #![proptest_config(cases(64))]

        /// Each shape's centre of mass is its origin and its inertia per kilogram is the
        /// integral over its solid, to the grid's accuracy (1 % of the largest moment).
        #[test]
        fn bodies_match_their_integrals(shape in shape(), span in 1.0..5.0f64, seed: u64) {
            let body = draw_body(&mut ChaCha8Rng::seed_from_u64(seed), shape, span);
            let points = samples(&body, shape);
            let mass: f64 = points.iter().map(|(_, w)| w).sum();
            let com = points.iter().map(|(p, w)| p * *w).sum::<Vector3<f64>>() / mass;
            let scale = body.inertia_per_kg.norm();
            prop_assert!(com.norm() <= 1e-2 * scale.sqrt(), "centre of mass at {com}");
            let inertia = points
                .iter()
                .map(|(p, w)| (Matrix3::identity() * p.norm_squared() - p * p.transpose()) * *w)
                .sum::<Matrix3<f64>>()
                / mass;
            let error = (inertia - body.inertia_per_kg).norm();
            prop_assert!(error <= 1e-2 * scale, "{inertia} vs {}", body.inertia_per_kg);
        }

        /// Grasp points lie on the payload's outline, spread so no two coincide.
        #[test]
        fn grasps_lie_on_the_outline(shape in shape(), span in 1.0..5.0f64, n in 2..17usize, seed: u64) {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let body = draw_body(&mut rng, shape, span);
            let points = spread(&mut rng, &body, n);
            let mut corners = body.outline.clone();
            if body.closed {
                corners.push(corners[0]);
            }
            for p in &points {
                let d = corners
                    .windows(2)
                    .map(|w| distance_to_segment(*p, w[0], w[1]))
                    .fold(f64::INFINITY, f64::min);
                prop_assert!(d <= 1e-9, "{p:?} is {d} m off the outline");
            }
            for (i, a) in points.iter().enumerate() {
                for b in &points[i + 1..] {
                    let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                    prop_assert!(gap > 1e-6, "{a:?} and {b:?} coincide");
                }
            }
        }

        /// Every run of the built-in sweep is a valid mission within its rules, whose mass
        /// is the drawn fraction of the team's capacity, and which meets the proof's
        /// conditions for the estimates' bounds: every agent's true point within
        /// `grasp_error_max` of its first estimate, the composite's mass below `mass_max`.
        #[test]
        fn runs_draw_valid_missions_within_the_rules(index in 0..2000usize) {
            let sweep = sweep();
            let rules = RandomMissions::default();
            let s = sweep.scenario(index).unwrap();
            let p = sweep.parameters(index).unwrap();
            // One draw gives both, as two give each.
            let (p1, s1) = sweep.parameters_and_scenario(index).unwrap();
            prop_assert_eq!(&p1, &p);
            prop_assert_eq!(s1.unwrap().to_toml().unwrap(), s.to_toml().unwrap());
            let (Param::Text(team), Param::Int(n)) = (&p[0], &p[1]) else { panic!("{p:?}") };
            prop_assert_eq!(s.agents.len(), *n as usize);
            prop_assert!(rules.team_sizes.contains(&s.agents.len()));
            let aerial = !team.contains("tug");
            prop_assert_eq!(s.gravity.0, if aerial { Gravity::EARTH.0 } else { 0.0 });
            for a in &s.agents {
                prop_assert_eq!(a.vehicle.contains("tug"), !aerial, "{}", a.vehicle);
            }
            let (Param::Float(ratio), Param::Float(mass)) = (&p[5], &p[6]) else { panic!() };
            prop_assert_eq!(s.payload.mass(), *mass);
            let capacity = tuning::capacity(&s).unwrap();
            prop_assert!((mass - ratio * capacity).abs() <= 1e-9 * capacity.max(1.0));
            // The hover load: -1 in zero gravity and where the oracle's hover test refuses the
            // draw, else in (0, 1].
            let hover = columns(&rules).iter().position(|c| c.name == "hover_load").unwrap();
            let Param::Float(load) = p[hover] else { panic!("{p:?}") };
            let holds = oracle::hover(&s).unwrap().carriable;
            if aerial && holds {
                prop_assert!(load > 0.0 && load <= 1.0, "{load}");
            } else {
                prop_assert_eq!(load, -1.0);
            }
            let lag = s.actuators.lag;
            let range = if aerial { rules.rotor_lag } else { rules.thruster_lag };
            prop_assert!(range[0] <= lag && lag < range[1]);
            prop_assert!(rules.control_periods.contains(&s.control_period));
            let team = s.team().unwrap();
            let c = &s.controller;
            let own: f64 = team.iter().map(|(v, _)| v.body.mass()).sum();
            prop_assert!(own + s.payload.mass() <= c.mass_max, "{} > {}", own + s.payload.mass(), c.mass_max);
            for (a, (_, mount)) in s.agents.iter().zip(&team) {
                let off = (mount.centre - Vector3::from(a.initial_d)).norm();
                prop_assert!(off <= c.grasp_error_max, "{off} > {}", c.grasp_error_max);
            }
            // The file written for it flies the same mission.
            let again = Scenario::from_toml(&s.to_toml().unwrap()).unwrap();
            let mut a = again.controller.clone();
            let mut b = s.controller.clone();
            a.derived.clear();
            b.derived.clear();
            prop_assert_eq!(a, b);
            prop_assert_eq!(&again.agents, &s.agents);
            prop_assert_eq!(&again.payload, &s.payload);
        }
    }

    /// The same run draws the same mission, byte for byte; different runs differ.
    #[test]
    fn draws_are_deterministic() {
        let (a, b) = (sweep(), sweep());
        for i in [0, 1, 1999] {
            assert_eq!(
                a.scenario(i).unwrap().to_toml().unwrap(),
                b.scenario(i).unwrap().to_toml().unwrap()
            );
        }
        assert_ne!(
            a.scenario(0).unwrap().payload,
            a.scenario(1).unwrap().payload
        );
    }

    /// Each draw's sensor is the one its row names: `own-pose`, each agent's own pose-only
    /// motion capture at 120 Hz (or the control rate), late by the whole control periods
    /// nearest 5 ms (at least one); `broadcast`, one sensor of pose and twist at the control
    /// rate, on time. Drawn last, the sensor changes nothing else: a broadcast draw is the same
    /// scenario under rules that list only the broadcast.
    #[test]
    fn draws_fly_the_sensor_their_row_names() {
        let both = sweep();
        let text = crate::builtin::text("random-missions").unwrap().replace(
            "sensors = [\"broadcast\", \"own-pose\"]",
            "sensors = [\"broadcast\"]",
        );
        let broadcast = Sweep::from_toml(&text).unwrap();
        let column = columns(&RandomMissions::default())
            .iter()
            .position(|c| c.name == "sensor")
            .unwrap();
        let mut seen = [0; 2];
        for i in 0..40 {
            let (params, scenario) = both.parameters_and_scenario(i).unwrap();
            let s = scenario.unwrap();
            let only = broadcast.scenario(i).unwrap();
            let t = s.control_period;
            match &params[column] {
                Param::Text(name) if name == "own-pose" => {
                    seen[1] += 1;
                    assert_eq!(s.noise.measures, cotransport_control::Measures::Pose);
                    assert!(s.noise.per_agent);
                    assert_eq!(s.noise.rate, Some(MOTION_CAPTURE_RATE.min(1.0 / t)));
                    let ticks = s.noise.latency / t;
                    assert!((ticks - ticks.round()).abs() < 1e-9 && ticks >= 1.0 - 1e-9);
                    assert!((s.noise.latency - MOTION_CAPTURE_LATENCY).abs() <= 0.5 * t + 1e-12);
                    assert_eq!(s.payload, only.payload);
                    assert_eq!(s.noise.seed, only.noise.seed);
                }
                Param::Text(name) if name == "broadcast" => {
                    seen[0] += 1;
                    assert_eq!(s.to_toml().unwrap(), only.to_toml().unwrap());
                    assert!(!s.noise.per_agent && s.noise.rate.is_none());
                    assert_eq!(s.noise.latency, 0.0);
                }
                other => panic!("run {i}: sensor {other:?}"),
            }
        }
        assert!(seen[0] > 5 && seen[1] > 5, "{seen:?}");
    }

    /// Rules that cannot draw are refused naming the field.
    #[test]
    fn bad_rules_are_refused_naming_the_field() {
        let base = Scenario::builtin("paper-hexarotor").unwrap();
        let cases: Vec<(&str, RandomMissions)> = vec![
            (
                "random.team_sizes",
                RandomMissions {
                    team_sizes: vec![],
                    ..Default::default()
                },
            ),
            (
                "random.team_sizes",
                RandomMissions {
                    team_sizes: vec![1],
                    ..Default::default()
                },
            ),
            (
                "random.shapes",
                RandomMissions {
                    shapes: vec![],
                    ..Default::default()
                },
            ),
            (
                "random.sensors",
                RandomMissions {
                    sensors: vec![],
                    ..Default::default()
                },
            ),
            (
                "random.capacity_ratio",
                RandomMissions {
                    capacity_ratio: [0.5, 0.1],
                    ..Default::default()
                },
            ),
            (
                "random.loss_window",
                RandomMissions {
                    loss_window: [0.5, 1.5],
                    ..Default::default()
                },
            ),
            (
                "random.loss_probability",
                RandomMissions {
                    loss_probability: 2.0,
                    ..Default::default()
                },
            ),
            (
                "random.control_periods[0]",
                RandomMissions {
                    control_periods: vec![0.0015],
                    ..Default::default()
                },
            ),
        ];
        check(&RandomMissions::default(), &base).unwrap();
        for (field, rules) in cases {
            let e = check(&rules, &base).unwrap_err().to_string();
            assert!(e.starts_with(field), "{field}: {e}");
        }
    }
}
