//! `cotransport allocate`: one desired wrench through one vehicle's allocator.

use std::io::Read;

use cotransport::alloc::{
    Actuator, Allocation, AllocationProblem, BoundState, Method, Vehicle, Weights, presets,
};
use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

/// Options of `cotransport allocate`.
#[derive(clap::Args)]
pub struct AllocateArgs {
    /// A vehicle preset (hexarotor, hexarotor-wide, space-tug, space-tug-12, quadrotor) or a JSON
    /// file holding a vehicle.
    #[arg(long, default_value = "hexarotor")]
    vehicle: String,
    /// The desired wrench in the vehicle frame about its centre of mass: fx,fy,fz,tx,ty,tz (N, N m).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    wrench: Option<Vec<f64>>,
    /// The allocation method: active-set, clarabel or pseudo-inverse.
    #[arg(long, default_value_t = Method::ActiveSet)]
    solver: Method,
    /// Axis weights W_w: six values, comma-separated.
    #[arg(long, value_delimiter = ',')]
    axis_weights: Option<Vec<f64>>,
    /// Regularization weight ε (> 0).
    #[arg(long)]
    regularization: Option<f64>,
    /// Read the request as JSON on standard input instead:
    /// {"vehicle": NAME or {…}, "wrench": [6 numbers], "solver": "active-set", "weights": {…}}.
    #[arg(long, conflicts_with_all = ["wrench", "axis_weights", "regularization"])]
    stdin: bool,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

/// The JSON request read with `--stdin`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    /// A preset name or a full vehicle, told apart by [`vehicle_from_json`] (an untagged enum
    /// would report only that neither matched, not the bad key inside the vehicle). Kept as
    /// text, not a `serde_json::Value`, so that a duplicated key is still refused.
    vehicle: Box<serde_json::value::RawValue>,
    wrench: [f64; 6],
    #[serde(default)]
    solver: Method,
    #[serde(default)]
    weights: Weights,
}

#[derive(Serialize)]
struct Output<'a> {
    vehicle: &'a str,
    solver: Method,
    #[serde(flatten)]
    allocation: &'a Allocation,
    /// Rotor speeds √u (rad/s); null for other actuators.
    speeds: Vec<Option<f64>>,
}

/// A deserialization error as one line: the path (`vehicle.actuators[3].thrustt`, under
/// `prefix`) and serde's message. Inside an actuator (an internally tagged enum, buffered before
/// its variant is read) the tracked path stops at the actuator, so an unknown key's name is
/// appended from the message.
fn at_path(prefix: &str, path: &serde_path_to_error::Path, message: &str) -> String {
    let path = path.to_string();
    let mut at = match (prefix, path.as_str()) {
        (p, ".") => p.to_owned(),
        ("", q) => q.to_owned(),
        (p, q) if q.starts_with('[') => format!("{p}{q}"),
        (p, q) => format!("{p}.{q}"),
    };
    if let Some(key) = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next())
    {
        let last = at.rsplit(['.', '[']).next().unwrap_or_default();
        if last != key {
            at = if at.is_empty() {
                key.to_owned()
            } else {
                format!("{at}.{key}")
            };
        }
    }
    let message = message.replace('\n', " ");
    if at.is_empty() {
        message
    } else {
        format!("{at}: {message}")
    }
}

/// Parses JSON `text` into `T`, reporting the failing field's path under `prefix`, and the line
/// and column when `position` (false for a piece cut out of a larger text, where they would
/// mislead).
fn parse_json<T: serde::de::DeserializeOwned>(
    text: &str,
    prefix: &str,
    position: bool,
) -> Result<T, String> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let inner = e.inner();
        let mut message = inner.to_string();
        let suffix = format!(" at line {} column {}", inner.line(), inner.column());
        if !position && message.ends_with(&suffix) {
            message.truncate(message.len() - suffix.len());
        }
        at_path(prefix, e.path(), &message)
    })?;
    de.end().map_err(|e| e.to_string())?;
    Ok(value)
}

/// The request's `vehicle`: a string is a preset name; an object (or the sequence form serde
/// also accepts for a struct) is a vehicle; anything else is refused.
fn vehicle_from_json(raw: &serde_json::value::RawValue) -> Result<Vehicle, String> {
    let text = raw.get();
    match text.as_bytes().first() {
        Some(b'"') => {
            let name: String = parse_json(text, "vehicle", false)?;
            presets::by_name(&name).map_err(|e| format!("vehicle: {e}"))
        }
        Some(b'{' | b'[') => parse_json(text, "vehicle", false),
        _ => Err(format!(
            "vehicle: expected a preset name or a vehicle object, got {text}"
        )),
    }
    .map_err(|e| format!("request: {e}"))
}

pub(crate) fn load_vehicle(spec: &str) -> Result<Vehicle, String> {
    if presets::NAMES.contains(&spec) {
        return presets::by_name(spec).map_err(|e| e.to_string());
    }
    let path = std::path::Path::new(spec);
    if !path.exists() {
        return Err(presets::by_name(spec)
            .map_err(|e| e.to_string())
            .err()
            .unwrap_or_default()
            + " and no file of that name exists");
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("vehicle file {spec}: {e}"))?;
    parse_json(&text, "", true).map_err(|e| format!("vehicle file {spec}: {e}"))
}

/// Runs one allocation and prints it. `Ok(true)` on success.
pub fn run(args: &AllocateArgs) -> Result<bool, String> {
    let (vehicle, wrench, solver, weights) = if args.stdin {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| format!("stdin: {e}"))?;
        let r: Request = parse_json(&text, "", true).map_err(|e| format!("request: {e}"))?;
        (
            vehicle_from_json(&r.vehicle)?,
            Vector6::from_column_slice(&r.wrench),
            r.solver,
            r.weights,
        )
    } else {
        let wrench = args
            .wrench
            .as_ref()
            .ok_or("--wrench fx,fy,fz,tx,ty,tz is required (or --stdin)")?;
        if wrench.len() != 6 {
            return Err(format!(
                "--wrench needs 6 comma-separated values, got {}",
                wrench.len()
            ));
        }
        let mut weights = Weights::default();
        if let Some(w) = &args.axis_weights {
            if w.len() != 6 {
                return Err(format!(
                    "--axis-weights needs 6 comma-separated values, got {}",
                    w.len()
                ));
            }
            weights.axis.copy_from_slice(w);
        }
        if let Some(eps) = args.regularization {
            weights.regularization = eps;
        }
        (
            load_vehicle(&args.vehicle)?,
            Vector6::from_column_slice(wrench),
            args.solver,
            weights,
        )
    };
    let effectiveness = vehicle.effectiveness().map_err(|e| e.to_string())?;
    let problem = AllocationProblem::new(effectiveness, &weights).map_err(|e| e.to_string())?;
    let mut allocator = solver.build(problem).map_err(|e| e.to_string())?;
    let a = allocator.allocate(&wrench).map_err(|e| e.to_string())?;
    if !a.objective.is_finite() {
        // `J` squares the weighted wrench: components beyond about 1e154 overflow it.
        return Err(format!(
            "desired wrench is too large: the objective ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖² is \
             not finite ({}) with its largest component {:e} (keep each weighted component below about 1e150)",
            a.objective,
            wrench.amax()
        ));
    }
    let speeds: Vec<Option<f64>> = vehicle
        .actuators
        .iter()
        .zip(a.commands.iter())
        .map(|(act, u)| matches!(act, Actuator::Rotor { .. }).then(|| u.max(0.0).sqrt()))
        .collect();
    if args.json {
        let out = Output {
            vehicle: &vehicle.name,
            solver,
            allocation: &a,
            speeds,
        };
        super::emit(&serde_json::to_string_pretty(&out).map_err(|e| format!("json: {e}"))?)?;
        return Ok(true);
    }
    let mut t = comfy_table::Table::new();
    t.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    t.set_header([
        "actuator",
        "kind",
        "command",
        "unit",
        "speed (rad/s)",
        "bound",
    ]);
    for (i, (act, u)) in vehicle.actuators.iter().zip(a.commands.iter()).enumerate() {
        let kind = match act {
            Actuator::Rotor { .. } => "rotor",
            Actuator::Thruster { .. } => "thruster",
            Actuator::ReactionWheel { .. } => "wheel",
        };
        let bound = match a.bounds[i] {
            BoundState::Free => "",
            BoundState::Lower => "at min",
            BoundState::Upper => "at max",
        };
        let speed = speeds[i].map(|s| format!("{s:.2}")).unwrap_or_default();
        t.add_row([
            i.to_string(),
            kind.into(),
            format!("{u:.6}"),
            act.command_unit().into(),
            speed,
            bound.into(),
        ]);
    }
    let mut w = comfy_table::Table::new();
    w.load_style(comfy_table::presets::UTF8_FULL_CONDENSED);
    w.set_header([
        "",
        "f_x (N)",
        "f_y (N)",
        "f_z (N)",
        "τ_x (N m)",
        "τ_y (N m)",
        "τ_z (N m)",
    ]);
    for (name, v) in [
        ("desired", wrench),
        ("realised", a.realised),
        ("residual", a.residual),
    ] {
        let mut row = vec![name.to_owned()];
        row.extend(v.iter().map(|x| format!("{x:.6}")));
        w.add_row(row);
    }
    super::emit(&format!(
        "{} with {}: {:?} after {} iterations, objective {:.6e}\n{t}\n{w}",
        vehicle.name,
        allocator.name(),
        a.status,
        a.iterations,
        a.objective
    ))?;
    Ok(true)
}
