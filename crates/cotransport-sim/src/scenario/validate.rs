//! What serde cannot check in a scenario: finite numbers, positive times, a whole number of
//! physics steps per control period, a non-empty team of known vehicles, events that name
//! existing agents and actuators within the run. One function per part of the file; each error
//! names the field by its path.

use nalgebra::Vector3;

use super::{
    EstimatorKind, EventKind, MAX_AGENTS, MAX_SUBSTEPS, MAX_TICKS, ReferenceSpec, Scenario,
};
use crate::error::SimError;

/// The largest magnitude a scenario number in `unit` may have: beyond what any mission holds,
/// and far enough inside `f64`'s range that products of a few of them (a mass times a length
/// squared, a gain times a rate) stay finite. Units without an entry take
/// [`MAX_MAGNITUDE`].
pub const MAGNITUDE_BOUNDS: [(&str, f64); 6] = [
    ("m", 1e4),
    ("kg", 1e6),
    ("kg m²", 1e9),
    ("m/s", 1e5),
    ("rad/s", 1e5),
    ("s", 1e7),
];

/// The largest magnitude of a scenario number whose unit has no entry in
/// [`MAGNITUDE_BOUNDS`] (gains, weights, rates).
pub const MAX_MAGNITUDE: f64 = 1e12;

/// `v` for a message: in full where that is short, in scientific notation where the full
/// decimal expansion would be long (`1e308`, not its 309 digits).
pub(crate) fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The bound and unit of the field at `field` ([`MAGNITUDE_BOUNDS`], by
/// [`super::units::field_unit`]).
fn bound(field: &str) -> (f64, &'static str) {
    let unit = super::units::field_unit(field).unwrap_or("");
    let b = MAGNITUDE_BOUNDS
        .iter()
        .find(|(u, _)| *u == unit)
        .map_or(MAX_MAGNITUDE, |(_, b)| *b);
    (b, unit)
}

/// Every value finite and within its field's magnitude bound ([`MAGNITUDE_BOUNDS`]); the error
/// names the entry (`field[i]`) and the bound.
pub(super) fn finite(field: &str, values: &[f64]) -> Result<(), SimError> {
    for (i, &v) in values.iter().enumerate() {
        let name = if values.len() == 1 {
            field.to_owned()
        } else {
            format!("{field}[{i}]")
        };
        if !v.is_finite() {
            return Err(SimError::invalid(name, format!("is {v}")));
        }
        let (b, unit) = bound(&name);
        if v.abs() > b {
            let unit = if unit.is_empty() || unit == "1" {
                String::new()
            } else {
                format!(" {unit}")
            };
            return Err(SimError::invalid(
                name,
                format!(
                    "is {}, beyond any mission (at most {}{unit} in magnitude)",
                    short(v),
                    short(b)
                ),
            ));
        }
    }
    Ok(())
}

pub(super) fn positive(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        finite(field, &[v])
    } else {
        Err(SimError::invalid(
            field,
            format!("must be > 0, got {}", short(v)),
        ))
    }
}

/// Rotation vectors must be finite with a finite length (a component near `f64::MAX` is not).
fn rotation_vector(field: &str, v: &[f64; 3]) -> Result<(), SimError> {
    finite(field, v)?;
    if Vector3::from(*v).norm().is_finite() {
        Ok(())
    } else {
        Err(SimError::invalid(
            field,
            "is too long to be a rotation vector",
        ))
    }
}

/// An allocation-crate error about a field of the object at `prefix`, with the paths joined.
fn nest(prefix: &str, e: cotransport_alloc::AllocError) -> SimError {
    match e {
        cotransport_alloc::AllocError::Invalid { field, reason } => {
            SimError::invalid(format!("{prefix}.{field}"), reason)
        }
        other => SimError::invalid(prefix, other.to_string()),
    }
}

impl Scenario {
    /// Checks what serde cannot (see the module's docs); the first problem found is the error.
    pub fn validate(&self) -> Result<(), SimError> {
        self.check_timing()?;
        self.check_payload()?;
        let actuators = self.check_team()?;
        self.check_controller()?;
        self.check_initial_and_noise()?;
        self.check_reference()?;
        self.trajectory()?;
        self.check_events(&actuators)
    }

    /// Durations, steps and their ratios.
    fn check_timing(&self) -> Result<(), SimError> {
        positive("duration", self.duration)?;
        positive("physics_step", self.physics_step)?;
        positive("control_period", self.control_period)?;
        let ratio = self.control_period / self.physics_step;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
            return Err(SimError::invalid(
                "control_period",
                format!(
                    "{} s is not a whole multiple of physics_step {} s",
                    self.control_period, self.physics_step
                ),
            ));
        }
        if self.control_period > self.duration {
            return Err(SimError::invalid(
                "control_period",
                "is longer than duration",
            ));
        }
        if ratio.round() > MAX_SUBSTEPS as f64 {
            return Err(SimError::invalid(
                "physics_step",
                format!(
                    "gives {ratio:.0} physics steps per control period (at most {MAX_SUBSTEPS})"
                ),
            ));
        }
        let ticks = self.duration / self.control_period;
        if ticks > MAX_TICKS as f64 {
            return Err(SimError::invalid(
                "duration",
                format!("gives {ticks:.0} control ticks (at most {MAX_TICKS})"),
            ));
        }
        Ok(())
    }

    /// The payload's numbers within their bounds (its reading checked it is a body).
    fn check_payload(&self) -> Result<(), SimError> {
        let p = &self.payload;
        finite("payload.mass", &[p.mass()])?;
        finite("payload.com", p.com().as_slice())?;
        let j = p.inertia_com();
        for r in 0..3 {
            finite(
                &format!("payload.inertia_com[{r}]"),
                j.row(r).transpose().as_slice(),
            )?;
        }
        Ok(())
    }

    /// The team and its vehicles; returns each agent's number of actuators.
    fn check_team(&self) -> Result<Vec<usize>, SimError> {
        if self.agents.is_empty() {
            return Err(SimError::invalid("agents", "the team is empty"));
        }
        if self.agents.len() > MAX_AGENTS {
            return Err(SimError::invalid(
                "agents",
                format!("has {} agents (at most {MAX_AGENTS})", self.agents.len()),
            ));
        }
        for (name, v) in &self.vehicles {
            v.effectiveness()
                .map_err(|e| nest(&format!("vehicles.{name}"), e))?;
        }
        let mut actuators = Vec::with_capacity(self.agents.len());
        for (i, a) in self.agents.iter().enumerate() {
            finite(&format!("agents[{i}].grasp"), &a.grasp)?;
            finite(&format!("agents[{i}].initial_d"), &a.initial_d)?;
            let v = self.vehicle(i)?;
            v.effectiveness()
                .map_err(|e| nest(&format!("agents[{i}].vehicle"), e))?;
            actuators.push(v.actuators.len());
        }
        Ok(actuators)
    }

    /// Gains, the first estimate, the deadband, `κ_min` and the actuators' lag.
    /// The controller's numbers; keys still to be derived ([`crate::scenario::ControllerSpec::derived`]) are
    /// checked once they are.
    pub(crate) fn check_controller(&self) -> Result<(), SimError> {
        let c = &self.controller;
        let given = |key: &str| !c.derived.contains(&key);
        if given("beta") {
            positive("controller.beta", c.beta)?;
        }
        for (key, diag) in [
            ("k", &c.k[..]),
            ("gamma_a", &c.gamma_a[..]),
            ("gamma_d", &c.gamma_d[..]),
        ] {
            if given(key) {
                for (j, v) in diag.iter().enumerate() {
                    positive(&format!("controller.{key}[{j}]"), *v)?;
                }
            }
        }
        if given("initial_a") {
            finite("controller.initial_a", &c.initial_a)?;
        }
        if given("mass_max") {
            positive("controller.mass_max", c.mass_max)?;
        }
        if given("grasp_error_max") {
            positive("controller.grasp_error_max", c.grasp_error_max)?;
        }
        if let Some(b) = c.payload_mass_bound
            && !(b.is_finite() && b >= 0.0)
        {
            return Err(SimError::invalid(
                "controller.payload_mass_bound",
                format!("must be a mass ≥ 0 kg, got {b}"),
            ));
        }
        if !(c.deadband.is_finite() && c.deadband >= 0.0) {
            return Err(SimError::invalid("controller.deadband", "must be ≥ 0"));
        }
        if let Some(n) = &c.noise {
            n.validate().map_err(|e| {
                SimError::invalid(
                    "controller.noise",
                    e.to_string().replace("options.noise.", ""),
                )
            })?;
        }
        if !(c.kappa_min.is_finite() && c.kappa_min > 0.0 && c.kappa_min <= 1.0) {
            return Err(SimError::invalid(
                "controller.kappa_min",
                format!("must be in (0, 1], got {}", c.kappa_min),
            ));
        }
        if !(self.actuators.lag.is_finite() && self.actuators.lag >= 0.0) {
            return Err(SimError::invalid("actuators.lag", "must be ≥ 0 s"));
        }
        Ok(())
    }

    /// The initial state and the noise levels.
    fn check_initial_and_noise(&self) -> Result<(), SimError> {
        let i = &self.initial;
        finite("initial.position", &i.position)?;
        finite("initial.attitude", &i.attitude)?;
        finite("initial.velocity", &i.velocity)?;
        finite("initial.angular_velocity", &i.angular_velocity)?;
        rotation_vector("initial.attitude", &i.attitude)?;
        let n = &self.noise;
        for (name, v) in [
            ("noise.position", n.position),
            ("noise.attitude", n.attitude),
            ("noise.velocity", n.velocity),
            ("noise.angular_velocity", n.angular_velocity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::invalid(name, format!("must be ≥ 0, got {v}")));
            }
        }
        let control_rate = 1.0 / self.control_period;
        if let Some(r) = n.rate
            && !(r.is_finite() && r > 0.0 && r <= control_rate * (1.0 + 1e-9))
        {
            return Err(SimError::invalid(
                "noise.rate",
                format!(
                    "must be in (0, {}] Hz (the control rate), got {}",
                    short(control_rate),
                    short(r)
                ),
            ));
        }
        let l = n.latency;
        let periods = l / self.control_period;
        if !(l.is_finite() && l >= 0.0 && l <= self.duration) {
            return Err(SimError::invalid(
                "noise.latency",
                format!(
                    "must be in [0, {}] s (the duration), got {}",
                    short(self.duration),
                    short(l)
                ),
            ));
        }
        if (periods - periods.round()).abs() > 1e-6 {
            return Err(SimError::invalid(
                "noise.latency",
                format!(
                    "must be a whole number of control periods ({} s), got {} s",
                    short(self.control_period),
                    short(l)
                ),
            ));
        }
        if !n.measures.twist() && self.estimator() == EstimatorKind::None {
            return Err(SimError::invalid(
                "noise.measures",
                "\"pose\" gives the agents no twist: it needs controller.estimator = \"kalman\"",
            ));
        }
        if let Some(w) = self.controller.estimator_bandwidth
            && !(w.is_finite() && w > 0.0 && w <= 1e4)
        {
            return Err(SimError::invalid(
                "controller.estimator_bandwidth",
                format!("must be in (0, 1e4] rad/s, got {}", short(w)),
            ));
        }
        Ok(())
    }

    /// The reference's numbers (its construction, [`Scenario::trajectory`], checks the rest).
    fn check_reference(&self) -> Result<(), SimError> {
        match &self.reference {
            ReferenceSpec::Hold { position, attitude } => {
                finite("reference.position", position)?;
                rotation_vector("reference.attitude", attitude)?;
            }
            ReferenceSpec::Lissajous {
                amplitude,
                frequency,
                height,
                attitude,
            } => {
                finite("reference.amplitude", amplitude)?;
                finite("reference.frequency", frequency)?;
                finite("reference.height", &[*height])?;
                rotation_vector("reference.attitude", attitude)?;
            }
            ReferenceSpec::SwingingLissajous {
                amplitude,
                frequency,
                height,
                attitude,
                swing_axis,
                swing_amplitude,
                swing_frequency,
            } => {
                finite("reference.amplitude", amplitude)?;
                finite("reference.frequency", frequency)?;
                finite("reference.height", &[*height])?;
                rotation_vector("reference.attitude", attitude)?;
                finite("reference.swing_axis", swing_axis)?;
                finite("reference.swing_amplitude", &[*swing_amplitude])?;
                finite("reference.swing_frequency", &[*swing_frequency])?;
            }
            ReferenceSpec::Detumble {
                position,
                attitude,
                axis,
                rate,
                duration,
            } => {
                finite("reference.position", position)?;
                rotation_vector("reference.attitude", attitude)?;
                finite("reference.axis", axis)?;
                finite("reference.rate", &[*rate])?;
                positive("reference.duration", *duration)?;
            }
        }
        Ok(())
    }

    /// Events: within the run, naming agents and actuators that exist.
    fn check_events(&self, actuators: &[usize]) -> Result<(), SimError> {
        for (j, e) in self.events.iter().enumerate() {
            let field = |f: &str| format!("events[{j}].{f}");
            if !(e.at.is_finite() && e.at >= 0.0 && e.at <= self.duration) {
                return Err(SimError::invalid(
                    field("at"),
                    format!("{} s is outside the run [0, {}] s", e.at, self.duration),
                ));
            }
            let agent = match e.kind {
                EventKind::AgentLoss { agent } => Some((agent, None)),
                EventKind::ActuatorStuck { agent, actuator }
                | EventKind::ActuatorLost { agent, actuator } => Some((agent, Some(actuator))),
                EventKind::PayloadMass { mass } => {
                    positive(&field("mass"), mass)?;
                    None
                }
            };
            if let Some((agent, actuator)) = agent {
                let Some(&k) = actuators.get(agent) else {
                    return Err(SimError::invalid(
                        field("agent"),
                        format!("no agent {agent} (the team has {})", self.agents.len()),
                    ));
                };
                if let Some(a) = actuator
                    && a >= k
                {
                    return Err(SimError::invalid(
                        field("actuator"),
                        format!("agent {agent}'s vehicle has {k} actuators, no {a}"),
                    ));
                }
            }
        }
        Ok(())
    }
}
