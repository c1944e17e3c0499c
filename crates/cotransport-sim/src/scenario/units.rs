//! The unit of every scenario field, by its path (`controller.k[4]`, `events[0].at`,
//! `vehicles.hex.actuators[2].k_f`): what a sweep's parameter column holds when it varies that
//! field. The same units as the fields' documentation in [`super::Scenario`]; a test walks every
//! field of the built-in scenarios (and of a custom vehicle) and requires a unit for each.

/// The unit of the scenario field at `path` (`"1"` for a dimensionless number, `""` for a name,
/// a flag, an index or a label), or `None` if no scenario has such a field. Indices select an
/// entry of an array field where its entries differ in unit (`controller.k`, `gamma_a`,
/// `initial_a`, `allocation.weights.axis`).
pub fn field_unit(path: &str) -> Option<&'static str> {
    let mut keys: Vec<&str> = Vec::new();
    // The first index after the last key: which entry of an array field.
    let mut index: Option<usize> = None;
    for segment in path.split('.') {
        let (key, rest) = segment.split_once('[').unwrap_or((segment, ""));
        keys.push(key);
        index = rest
            .split(']')
            .next()
            .filter(|s| !s.is_empty())
            .and_then(|s| s.parse().ok());
    }
    // A custom vehicle's fields are the same whatever its name.
    if keys.first() == Some(&"vehicles") && keys.len() > 2 {
        keys.remove(1);
    }
    let key = keys.join(".");
    // Entry `index` of an array field whose entries differ in unit; the whole array: `whole`.
    let by_index = |units: &[&'static str], whole: &'static str| match index {
        None => Some(whole),
        Some(i) => units.get(i).copied(),
    };
    Some(match key.as_str() {
        "name"
        | "description"
        | "agents.vehicle"
        | "controller.sharing"
        | "controller.feedback"
        | "allocation.method"
        | "reference.kind"
        | "events.kind"
        | "events.agent"
        | "events.actuator"
        | "noise.seed"
        | "noise.measures"
        | "noise.per_agent"
        | "controller.estimator"
        | "analysis.oracle"
        | "vehicles.name"
        | "vehicles.actuators.kind"
        | "vehicles.actuators.two_way" => "",
        "duration" | "physics_step" | "control_period" | "actuators.lag" | "events.at"
        | "reference.duration" | "noise.latency" => "s",
        "noise.rate" => "Hz",
        "controller.estimator_bandwidth" => "rad/s",
        "gravity" => "m/s²",
        "payload.mass" | "events.mass" | "vehicles.body.mass" => "kg",
        "payload.com"
        | "vehicles.body.com"
        | "agents.grasp"
        | "agents.initial_d"
        | "reference.position"
        | "reference.amplitude"
        | "reference.height"
        | "initial.position"
        | "noise.position"
        | "vehicles.gripper_offset"
        | "vehicles.actuators.position" => "m",
        "payload.inertia_com" | "vehicles.body.inertia_com" => "kg m²",
        "reference.attitude"
        | "reference.swing_amplitude"
        | "initial.attitude"
        | "noise.attitude"
        | "controller.noise.attitude" => "rad",
        "reference.frequency"
        | "reference.swing_frequency"
        | "reference.rate"
        | "initial.angular_velocity"
        | "noise.angular_velocity"
        | "controller.noise.angular_velocity"
        | "vehicles.actuators.speed" => "rad/s",
        "initial.velocity" | "noise.velocity" | "controller.noise.velocity" => "m/s",
        "reference.swing_axis"
        | "reference.axis"
        | "controller.kappa_min"
        | "allocation.weights.regularization"
        | "vehicles.mounting"
        | "vehicles.actuators.axis"
        | "vehicles.actuators.direction"
        | "vehicles.actuators.spin" => "1",
        "controller.beta" => "1/s",
        "controller.k" => by_index(
            &[
                "N s/m",
                "N s/m",
                "N s/m",
                "N m s/rad",
                "N m s/rad",
                "N m s/rad",
            ],
            "N s/m (first three), N m s/rad (last three)",
        )?,
        "controller.gamma_a" => by_index(
            &[
                "kg²/J",
                "kg² m²/J",
                "kg² m²/J",
                "kg² m²/J",
                "kg² m⁴/J",
                "kg² m⁴/J",
                "kg² m⁴/J",
                "kg² m⁴/J",
                "kg² m⁴/J",
                "kg² m⁴/J",
            ],
            "kg²/J, kg² m²/J (×3), kg² m⁴/J (×6)",
        )?,
        "controller.gamma_d" => "m²/J",
        "controller.initial_a" => by_index(
            &[
                "kg", "kg m", "kg m", "kg m", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²",
            ],
            "kg, kg m (×3), kg m² (×6)",
        )?,
        // |s| mixes the two halves of the composite error.
        "controller.deadband" => "m/s, rad/s",
        "controller.mass_max" => "kg",
        "controller.grasp_error_max" => "m",
        "allocation.weights.axis" => by_index(
            &["1/N", "1/N", "1/N", "1/(N m)", "1/(N m)", "1/(N m)"],
            "1/N (forces), 1/(N m) (torques)",
        )?,
        "allocation.weights.actuator" => "1/(command unit)",
        "allocation.weights.preferred" => "command unit",
        "vehicles.actuators.k_f" => "N s²/rad²",
        "vehicles.actuators.k_m" => "N m s²/rad²",
        "vehicles.actuators.max_thrust" => "N",
        "vehicles.actuators.max_torque" => "N m",
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::field_unit;
    use crate::scenario::{BUILTIN, Event, EventKind, ReferenceSpec, Scenario};

    /// Every leaf's path of a TOML tree, arrays by index.
    fn leaves(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    let p = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&p, x, out);
                }
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    leaves(&format!("{prefix}[{i}]"), x, out);
                }
            }
            _ => out.push(prefix.to_owned()),
        }
    }

    #[test]
    fn every_field_of_the_built_ins_and_of_a_custom_vehicle_has_a_unit() {
        let mut paths = Vec::new();
        for (name, _) in BUILTIN {
            let mut s = Scenario::builtin(name).unwrap();
            for v in ["hexarotor", "space-tug", "space-tug-12", "quadrotor"] {
                let vehicle = cotransport_alloc::presets::by_name(v).unwrap();
                s.vehicles.insert(v.into(), vehicle);
            }
            // Every kind of event and of reference, whichever the built-ins use.
            s.events.extend([
                Event {
                    at: 1.0,
                    kind: EventKind::ActuatorStuck {
                        agent: 0,
                        actuator: 1,
                    },
                },
                Event {
                    at: 1.0,
                    kind: EventKind::ActuatorLost {
                        agent: 0,
                        actuator: 1,
                    },
                },
                Event {
                    at: 1.0,
                    kind: EventKind::PayloadMass { mass: 2.0 },
                },
            ]);
            s.allocation.weights.actuator = vec![1.0; 6];
            s.allocation.weights.preferred = vec![0.0; 6];
            let references = [
                ReferenceSpec::Hold {
                    position: [0.0; 3],
                    attitude: [0.0; 3],
                },
                ReferenceSpec::SwingingLissajous {
                    amplitude: [1.0; 2],
                    frequency: [1.0; 2],
                    height: 1.0,
                    attitude: [0.0; 3],
                    swing_axis: [1.0, 0.0, 0.0],
                    swing_amplitude: 0.1,
                    swing_frequency: 1.0,
                },
                s.reference,
            ];
            for r in references {
                s.reference = r;
                leaves("", &toml::Value::try_from(&s).unwrap(), &mut paths);
            }
        }
        assert!(paths.len() > 100, "{}", paths.len());
        let missing: Vec<&String> = paths.iter().filter(|p| field_unit(p).is_none()).collect();
        assert!(missing.is_empty(), "no unit for {missing:?}");
    }

    #[test]
    fn units_follow_the_entry_where_entries_differ() {
        assert_eq!(field_unit("controller.k[1]"), Some("N s/m"));
        assert_eq!(field_unit("controller.k[4]"), Some("N m s/rad"));
        assert_eq!(field_unit("controller.gamma_a[0]"), Some("kg²/J"));
        assert_eq!(field_unit("controller.gamma_a[9]"), Some("kg² m⁴/J"));
        assert_eq!(field_unit("controller.initial_a[2]"), Some("kg m"));
        assert_eq!(field_unit("events[0].at"), Some("s"));
        assert_eq!(field_unit("payload.inertia_com[0][1]"), Some("kg m²"));
        assert_eq!(
            field_unit("vehicles.hex.actuators[3].k_f"),
            Some("N s²/rad²")
        );
        assert!(field_unit("controller.k").unwrap().contains("last three"));
        // Not fields: an unknown key, an entry past the end.
        assert_eq!(field_unit("controller.kk"), None);
        assert_eq!(field_unit("controller.k[6]"), None);
    }
}
