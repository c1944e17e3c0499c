//! Actuators and their effectiveness columns (docs/model.md §5), in the vehicle frame `U`, about the
//! vehicle's centre of mass.

use nalgebra::{Unit, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::AllocError;

/// One actuator. Its command `u` maps to a wrench `column · u` on the vehicle.
///
/// Read through `RawActuator` (a struct, not serde's internally tagged enum, which buffers the
/// actuator before reading its kind): a bad value is then reported at its own field
/// (`actuators[0].max_thrust: invalid type …`), not only at the actuator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "snake_case",
    deny_unknown_fields,
    try_from = "RawActuator"
)]
pub enum Actuator {
    /// A fixed-pitch rotor; the command is the squared speed `u = ω²` (rad²/s²).
    Rotor {
        /// Rotor hub position relative to the vehicle's centre of mass, m.
        position: Vector3<f64>,
        /// Thrust axis (unit), vehicle frame.
        axis: Unit<Vector3<f64>>,
        /// Thrust coefficient: thrust = `k_f ω²`, N s²/rad².
        k_f: f64,
        /// Drag-torque coefficient: reaction torque = `k_m ω²`, N m s²/rad².
        k_m: f64,
        /// Spin direction `σ = ±1` (+1: the drag torque is `+k_m ω² axis`).
        spin: f64,
        /// Speed range `[ω_min, ω_max]`, rad/s.
        speed: [f64; 2],
    },
    /// A thruster; the command is its thrust (N).
    Thruster {
        /// Position relative to the vehicle's centre of mass, m.
        position: Vector3<f64>,
        /// Thrust direction (unit; opposite to the exhaust), vehicle frame.
        direction: Unit<Vector3<f64>>,
        /// Largest thrust, N.
        max_thrust: f64,
        /// Whether it can also thrust backwards (a pair of opposed nozzles), down to `−max_thrust`.
        two_way: bool,
    },
    /// A reaction wheel; the command is the torque it puts on the vehicle (N m).
    ReactionWheel {
        /// Spin axis (unit), vehicle frame.
        axis: Unit<Vector3<f64>>,
        /// Largest torque magnitude, N m.
        max_torque: f64,
    },
}

/// The kinds of actuator, as files name them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    Rotor,
    Thruster,
    ReactionWheel,
}

/// An actuator as a file holds it: its kind and every field any kind has, each checked for its
/// type where it is read. [`Actuator`]'s `TryFrom` then requires the kind's fields and refuses
/// the others.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuator {
    kind: Kind,
    position: Option<Vector3<f64>>,
    axis: Option<Unit<Vector3<f64>>>,
    k_f: Option<f64>,
    k_m: Option<f64>,
    spin: Option<f64>,
    speed: Option<[f64; 2]>,
    direction: Option<Unit<Vector3<f64>>>,
    max_thrust: Option<f64>,
    two_way: Option<bool>,
    max_torque: Option<f64>,
}

impl TryFrom<RawActuator> for Actuator {
    type Error = String;

    fn try_from(r: RawActuator) -> Result<Self, String> {
        let (kind, fields) = match r.kind {
            Kind::Rotor => (
                "rotor",
                ["position", "axis", "k_f", "k_m", "spin", "speed"].as_slice(),
            ),
            Kind::Thruster => (
                "thruster",
                ["position", "direction", "max_thrust", "two_way"].as_slice(),
            ),
            Kind::ReactionWheel => ("reaction_wheel", ["axis", "max_torque"].as_slice()),
        };
        let given = [
            ("position", r.position.is_some()),
            ("axis", r.axis.is_some()),
            ("k_f", r.k_f.is_some()),
            ("k_m", r.k_m.is_some()),
            ("spin", r.spin.is_some()),
            ("speed", r.speed.is_some()),
            ("direction", r.direction.is_some()),
            ("max_thrust", r.max_thrust.is_some()),
            ("two_way", r.two_way.is_some()),
            ("max_torque", r.max_torque.is_some()),
        ];
        // The messages serde gives for a tagged enum's variant, so the path reads the same.
        if let Some((name, _)) = given.iter().find(|(n, g)| *g && !fields.contains(n)) {
            return Err(format!(
                "unknown field `{name}`, expected one of {} (a {kind})",
                fields
                    .iter()
                    .map(|f| format!("`{f}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        let missing = |name: &str| format!("missing field `{name}` (a {kind})");
        Ok(match r.kind {
            Kind::Rotor => Self::Rotor {
                position: r.position.ok_or_else(|| missing("position"))?,
                axis: r.axis.ok_or_else(|| missing("axis"))?,
                k_f: r.k_f.ok_or_else(|| missing("k_f"))?,
                k_m: r.k_m.ok_or_else(|| missing("k_m"))?,
                spin: r.spin.ok_or_else(|| missing("spin"))?,
                speed: r.speed.ok_or_else(|| missing("speed"))?,
            },
            Kind::Thruster => Self::Thruster {
                position: r.position.ok_or_else(|| missing("position"))?,
                direction: r.direction.ok_or_else(|| missing("direction"))?,
                max_thrust: r.max_thrust.ok_or_else(|| missing("max_thrust"))?,
                two_way: r.two_way.ok_or_else(|| missing("two_way"))?,
            },
            Kind::ReactionWheel => Self::ReactionWheel {
                axis: r.axis.ok_or_else(|| missing("axis"))?,
                max_torque: r.max_torque.ok_or_else(|| missing("max_torque"))?,
            },
        })
    }
}

impl Actuator {
    /// The effectiveness column `[force; torque]` per unit command.
    ///
    /// - rotor: `[k_f z ; k_f p × z + σ k_m z]` (docs/model.md §5; the paper prints the opposite sign
    ///   for `p × f`);
    /// - thruster: `[n ; p × n]`;
    /// - reaction wheel: `[0 ; a]`.
    pub fn column(&self) -> Vector6<f64> {
        let stack = |f: Vector3<f64>, t: Vector3<f64>| Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
        match *self {
            Self::Rotor {
                position,
                axis,
                k_f,
                k_m,
                spin,
                ..
            } => {
                let z = axis.into_inner();
                stack(z * k_f, position.cross(&z) * k_f + z * (spin * k_m))
            }
            Self::Thruster {
                position,
                direction,
                ..
            } => {
                let n = direction.into_inner();
                stack(n, position.cross(&n))
            }
            Self::ReactionWheel { axis, .. } => stack(Vector3::zeros(), axis.into_inner()),
        }
    }

    /// The command range `[u_min, u_max]`.
    pub fn bounds(&self) -> [f64; 2] {
        match *self {
            Self::Rotor {
                speed: [lo, hi], ..
            } => [lo * lo, hi * hi],
            Self::Thruster {
                max_thrust,
                two_way,
                ..
            } => [if two_way { -max_thrust } else { 0.0 }, max_thrust],
            Self::ReactionWheel { max_torque, .. } => [-max_torque, max_torque],
        }
    }

    /// A short name of the command's quantity and unit, for reports.
    pub fn command_unit(&self) -> &'static str {
        match self {
            Self::Rotor { .. } => "rad²/s²",
            Self::Thruster { .. } => "N",
            Self::ReactionWheel { .. } => "N m",
        }
    }

    /// Checks the actuator's numbers; `path` names it in errors (e.g. `actuators[4].k_f`).
    pub fn validate(&self, path: &str) -> Result<(), AllocError> {
        // One way to refuse a field: `ok` or an error naming `path.field` and the reason.
        let check = |field: &str, ok: bool, reason: String| -> Result<(), AllocError> {
            if ok {
                Ok(())
            } else {
                Err(AllocError::Invalid {
                    field: format!("{path}.{field}"),
                    reason,
                })
            }
        };
        let finite = |field: &str, v: &[f64]| match v.iter().find(|x| !x.is_finite()) {
            Some(x) => check(field, false, format!("is not finite ({x})")),
            None => Ok(()),
        };
        let positive = |field: &str, v: f64| {
            finite(field, &[v])?;
            check(field, v > 0.0, format!("must be positive, got {v}"))
        };
        let unit = |field: &str, v: &Vector3<f64>| {
            finite(field, v.as_slice())?;
            let n = v.norm();
            check(
                field,
                (n - 1.0).abs() <= 1e-9,
                format!("must be a unit vector, has length {n}"),
            )
        };
        match self {
            Self::Rotor {
                position,
                axis,
                k_f,
                k_m,
                spin,
                speed,
            } => {
                finite("position", position.as_slice())?;
                unit("axis", axis)?;
                positive("k_f", *k_f)?;
                finite("k_m", &[*k_m])?;
                check("k_m", *k_m >= 0.0, format!("must be >= 0, got {k_m}"))?;
                check(
                    "spin",
                    *spin == 1.0 || *spin == -1.0,
                    format!("must be +1 or -1, got {spin}"),
                )?;
                finite("speed", speed)?;
                check(
                    "speed",
                    speed[0] >= 0.0 && speed[0] < speed[1],
                    format!("needs 0 <= min < max, got [{}, {}]", speed[0], speed[1]),
                )?;
            }
            Self::Thruster {
                position,
                direction,
                max_thrust,
                ..
            } => {
                finite("position", position.as_slice())?;
                unit("direction", direction)?;
                positive("max_thrust", *max_thrust)?;
            }
            Self::ReactionWheel { axis, max_torque } => {
                unit("axis", axis)?;
                positive("max_torque", *max_torque)?;
            }
        }
        Ok(())
    }
}
