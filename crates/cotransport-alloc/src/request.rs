//! Allocation requests from outside: a vehicle by preset name, JSON file or JSON value, the
//! request `cotransport allocate --stdin` reads, and the checks its answer passes before it is
//! shown. The CLI and the Python package both go through here, so a bad input is refused with the
//! same one-line message naming the field by its path (`request: vehicle.actuators[3].k_f: …`).
//!
//! ```
//! use cotransport_alloc::request::Request;
//!
//! let r = Request::from_json(r#"{"vehicle": "hexarotor", "wrench": [0, 0, 90, 1, 0, 0]}"#)?;
//! assert_eq!(r.vehicle.name, "hexarotor");
//! let e = Request::from_json(r#"{"vehicle": "hexarotor", "wrench": [0, 0]}"#).unwrap_err();
//! assert!(e.to_string().starts_with("request: wrench: invalid length 2"), "{e}");
//! # Ok::<(), cotransport_alloc::request::RequestError>(())
//! ```

use nalgebra::{DVector, Vector6};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::{Actuator, Allocation, Method, Vehicle, Weights, presets};

/// A refused request: one line naming the field by its path.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct RequestError(pub String);

impl From<String> for RequestError {
    fn from(s: String) -> Self {
        Self(s)
    }
}

/// The JSON request `cotransport allocate --stdin` reads:
/// `{"vehicle": NAME or {…}, "wrench": [6 numbers], "solver": "active-set", "weights": {…}}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The vehicle: a preset, or one given in full.
    pub vehicle: Vehicle,
    /// The desired wrench, vehicle frame, about its centre of mass (N, N m).
    pub wrench: Vector6<f64>,
    /// The allocation method (default active set).
    pub solver: Method,
    /// The QP weights (default [`Weights::default`]).
    pub weights: Weights,
}

/// The request as read, the vehicle still text.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRequest {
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

impl Request {
    /// Parses a request; errors read `request: <path>: <why>`.
    pub fn from_json(text: &str) -> Result<Self, RequestError> {
        let r: RawRequest =
            parse_json(text, "", true).map_err(|e| RequestError(format!("request: {e}")))?;
        Ok(Self {
            vehicle: vehicle_from_json(&r.vehicle)?,
            wrench: Vector6::from_column_slice(&r.wrench),
            solver: r.solver,
            weights: r.weights,
        })
    }
}

/// A deserialization error as one line: the path (`vehicle.actuators[3].thrustt`, under
/// `prefix`) and serde's message, with an unknown key's name appended where the path stops
/// short of it ([`with_unknown_key`]).
fn at_path(prefix: &str, path: &serde_path_to_error::Path, message: &str) -> String {
    let path = path.to_string();
    let mut at = match (prefix, path.as_str()) {
        (p, ".") => p.to_owned(),
        ("", q) => q.to_owned(),
        (p, q) if q.starts_with('[') => format!("{p}{q}"),
        (p, q) => format!("{p}.{q}"),
    };
    at = with_unknown_key(at, message);
    let message = message.split_whitespace().collect::<Vec<_>>().join(" ");
    if at.is_empty() {
        message
    } else {
        format!("{at}: {message}")
    }
}

/// The field path `at` extended by the key an `unknown field `key`` message names, where the
/// tracked path stops short of it (inside an actuator, whose kind decides its keys).
pub fn with_unknown_key(at: String, message: &str) -> String {
    let Some(key) = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next())
    else {
        return at;
    };
    let last = at.rsplit(['.', '[']).next().unwrap_or_default();
    match at.as_str() {
        _ if last == key => at,
        "" => key.to_owned(),
        _ => format!("{at}.{key}"),
    }
}

/// Parses JSON `text` into `T`, reporting the failing field's path under `prefix`, and the line
/// and column when `position` (false for a piece cut out of a larger text, where they would
/// mislead).
pub fn parse_json<T: DeserializeOwned>(
    text: &str,
    prefix: &str,
    position: bool,
) -> Result<T, RequestError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let inner = e.inner();
        let mut message = inner.to_string();
        let suffix = format!(" at line {} column {}", inner.line(), inner.column());
        if !position && message.ends_with(&suffix) {
            message.truncate(message.len() - suffix.len());
        }
        RequestError(at_path(prefix, e.path(), &message))
    })?;
    de.end().map_err(|e| RequestError(e.to_string()))?;
    Ok(value)
}

/// Reads `T` from a JSON value already in memory (a Python dict, say), reporting the failing
/// field's path under `prefix` exactly as [`parse_json`] does for text (no line or column: a
/// value has none).
pub fn from_value<T: DeserializeOwned>(
    value: serde_json::Value,
    prefix: &str,
) -> Result<T, RequestError> {
    serde_path_to_error::deserialize(value)
        .map_err(|e| RequestError(at_path(prefix, e.path(), &e.inner().to_string())))
}

/// The request's `vehicle`: a string is a preset name; an object (or the sequence form serde
/// also accepts for a struct) is a vehicle; anything else is refused. Errors read
/// `request: vehicle…`.
pub fn vehicle_from_json(raw: &serde_json::value::RawValue) -> Result<Vehicle, RequestError> {
    let text = raw.get();
    match text.as_bytes().first() {
        Some(b'"') => {
            let name: String = parse_json(text, "vehicle", false)?;
            presets::by_name(&name).map_err(|e| RequestError(format!("vehicle: {e}")))
        }
        Some(b'{' | b'[') => parse_json(text, "vehicle", false),
        _ => Err(RequestError(format!(
            "vehicle: expected a preset name or a vehicle object, got {text}"
        ))),
    }
    .map_err(|e| RequestError(format!("request: {e}")))
}

/// A vehicle from a preset name or else a JSON file at that path (what `--vehicle` takes).
pub fn load_vehicle(spec: &str) -> Result<Vehicle, RequestError> {
    if presets::NAMES.contains(&spec) {
        return presets::by_name(spec).map_err(|e| RequestError(e.to_string()));
    }
    let path = std::path::Path::new(spec);
    if !path.exists() {
        return Err(RequestError(
            presets::by_name(spec)
                .map_err(|e| e.to_string())
                .err()
                .unwrap_or_default()
                + " and no file of that name exists",
        ));
    }
    vehicle_file(path)
}

/// A vehicle from a JSON file; errors read `vehicle file PATH: <path in the file>: <why>`.
pub fn vehicle_file(path: &std::path::Path) -> Result<Vehicle, RequestError> {
    let spec = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| RequestError(format!("vehicle file {spec}: {e}")))?;
    parse_json(&text, "", true).map_err(|e| RequestError(format!("vehicle file {spec}: {e}")))
}

/// The answer `cotransport allocate --json` prints: the vehicle's name, the method, the
/// allocation's fields, and the rotor speeds.
#[derive(Debug, Clone, Serialize)]
pub struct Reply<'a> {
    /// The vehicle's name.
    pub vehicle: &'a str,
    /// The method.
    pub solver: Method,
    /// Commands, realised wrench, residual, bounds, status, iterations, objective.
    #[serde(flatten)]
    pub allocation: &'a Allocation,
    /// Rotor speeds √u (rad/s); null for other actuators ([`rotor_speeds`]).
    pub speeds: Vec<Option<f64>>,
}

/// Refuses an allocation whose objective is not finite: `J` squares the weighted wrench, so
/// components beyond about 1e154 overflow it and the answer means nothing.
pub fn check_objective(a: &Allocation, wrench: &Vector6<f64>) -> Result<(), RequestError> {
    if a.objective.is_finite() {
        return Ok(());
    }
    Err(RequestError(format!(
        "desired wrench is too large: the objective ‖W_w(Bu − w)‖² + ε‖W_u(u − u_pref)‖² is \
         not finite ({}) with its largest component {:e} (keep each weighted component below about 1e150)",
        a.objective,
        wrench.amax()
    )))
}

/// Rotor speeds `√u` (rad/s) for each rotor's command, `None` for other actuators.
pub fn rotor_speeds(vehicle: &Vehicle, commands: &DVector<f64>) -> Vec<Option<f64>> {
    vehicle
        .actuators
        .iter()
        .zip(commands.iter())
        .map(|(act, u)| matches!(act, Actuator::Rotor { .. }).then(|| u.max(0.0).sqrt()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value in memory is refused with the same path and message as the same JSON text.
    #[test]
    fn a_value_is_refused_as_its_text_is() {
        let mut v = serde_json::to_value(presets::hexarotor()).unwrap();
        v["actuators"][3]["k_f"] = serde_json::json!("x");
        let from_text = parse_json::<Vehicle>(&v.to_string(), "vehicle", false).unwrap_err();
        let from_val = from_value::<Vehicle>(v, "vehicle").unwrap_err();
        assert_eq!(from_text, from_val);
        assert!(from_val.0.starts_with("vehicle.actuators[3]"), "{from_val}");
        let w = from_value::<Weights>(serde_json::json!({"axis": [1, 2]}), "weights").unwrap_err();
        assert!(w.0.starts_with("weights.axis: invalid length 2"), "{w}");
        let w = from_value::<Weights>(serde_json::json!({"axes": 1}), "weights").unwrap_err();
        assert!(w.0.starts_with("weights.axes: unknown field"), "{w}");
    }

    /// A full request reads back the vehicle, wrench, solver and weights it was given.
    #[test]
    fn a_request_reads_back() {
        let r = Request::from_json(
            r#"{"vehicle": "space-tug", "wrench": [1, 2, 3, 4, 5, 6], "solver": "clarabel",
                "weights": {"regularization": 1e-4}}"#,
        )
        .unwrap();
        assert_eq!(r.vehicle, presets::space_tug());
        assert_eq!(r.wrench, Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
        assert_eq!(r.solver, Method::Clarabel);
        assert_eq!(r.weights.regularization, 1e-4);
        let e = Request::from_json(r#"{"vehicle": 3, "wrench": [0,0,0,0,0,0]}"#).unwrap_err();
        assert_eq!(
            e.0,
            "request: vehicle: expected a preset name or a vehicle object, got 3"
        );
    }
}
