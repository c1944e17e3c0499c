//! Python values in and out: trees of bool / int / float / str / list / dict read into JSON
//! (vehicles, weights) or TOML (scenario overrides) with every refusal naming the value's path;
//! wrench arrays read with their shape checked; Rust results written out as dicts and arrays.

use nalgebra::Vector6;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString, PyTuple};

/// A value read from Python, before it becomes JSON or TOML.
#[derive(Debug, Clone)]
pub enum Tree {
    /// `None`.
    Null,
    /// `bool`.
    Bool(bool),
    /// `int` (or anything with `__index__`) within 64 bits.
    Int(i64),
    /// `float` (or anything with `__float__`).
    Float(f64),
    /// `str`.
    Str(String),
    /// `list`, `tuple` or a numpy array (through `tolist()`).
    List(Vec<Tree>),
    /// `dict` with `str` keys, in insertion order.
    Map(Vec<(String, Tree)>),
}

/// `path` joined with a key: `weights` + `axis` → `weights.axis`; the empty path gives the key.
pub fn join_key(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// A `ValueError` reading `path: reason` (or just `reason` at the root), on one line: a path
/// holding control characters is quoted, and a line break in the reason becomes a space.
pub fn refused(path: &str, reason: impl std::fmt::Display) -> PyErr {
    let reason = reason.to_string().replace(['\n', '\r'], " ");
    if path.is_empty() {
        PyValueError::new_err(reason)
    } else if path.chars().any(char::is_control) {
        PyValueError::new_err(format!("{path:?}: {reason}"))
    } else {
        PyValueError::new_err(format!("{path}: {reason}"))
    }
}

/// Depth beyond which a value is refused (nothing the package reads is nested this deep; a
/// self-referencing list would otherwise recurse until the stack overflows).
const MAX_DEPTH: usize = 64;

/// Reads a Python value into a [`Tree`]; refuses other types, dict keys that are not strings,
/// integers beyond 64 bits and nesting deeper than 64, naming the path.
pub fn tree(value: &Bound<'_, PyAny>, path: &str) -> PyResult<Tree> {
    tree_at(value, path, 0)
}

fn tree_at(value: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Tree> {
    if depth > MAX_DEPTH {
        return Err(refused(
            path,
            format!("nested deeper than {MAX_DEPTH} levels"),
        ));
    }
    if value.is_none() {
        return Ok(Tree::Null);
    }
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(Tree::Bool(b.is_true()));
    }
    if let Ok(f) = value.cast::<PyFloat>() {
        return Ok(Tree::Float(f.value()));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(Tree::Str(s.to_cow()?.into_owned()));
    }
    if value.hasattr("tolist").unwrap_or(false) && value.hasattr("dtype").unwrap_or(false) {
        // A numpy array or scalar: its Python equivalent.
        let plain = value.call_method0("tolist")?;
        if plain.cast::<PyList>().is_ok() {
            return list(&plain, path, depth);
        }
        return tree_at(&plain, path, depth + 1);
    }
    if value.hasattr("__index__").unwrap_or(false) {
        return match value.extract::<i64>() {
            Ok(i) => Ok(Tree::Int(i)),
            Err(_) => Err(refused(
                path,
                format!("integer {} does not fit in 64 bits", value.str()?),
            )),
        };
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut entries = Vec::with_capacity(d.len());
        for (k, v) in d.iter() {
            let Ok(key) = k.cast::<PyString>() else {
                return Err(refused(
                    path,
                    format!("dict keys must be strings, got {}", type_name(&k)),
                ));
            };
            let key = key.to_cow()?.into_owned();
            let at = join_key(path, &key);
            entries.push((key, tree_at(&v, &at, depth + 1)?));
        }
        return Ok(Tree::Map(entries));
    }
    if value.cast::<PyList>().is_ok() || value.cast::<PyTuple>().is_ok() {
        return list(value, path, depth);
    }
    if value.hasattr("__float__").unwrap_or(false)
        && let Ok(f) = value.extract::<f64>()
    {
        return Ok(Tree::Float(f));
    }
    Err(refused(
        path,
        format!(
            "cannot take a Python {} (use bool, int, float, str, list or dict)",
            type_name(value)
        ),
    ))
}

fn list(value: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Tree> {
    let mut items = Vec::new();
    for (i, item) in value.try_iter()?.enumerate() {
        items.push(tree_at(&item?, &format!("{path}[{i}]"), depth + 1)?);
    }
    Ok(Tree::List(items))
}

/// The Python type's name, for messages.
pub fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into())
}

impl Tree {
    /// As JSON; refuses a non-finite float (JSON, which the CLI reads, has none), naming the
    /// path.
    pub fn into_json(self, path: &str) -> PyResult<serde_json::Value> {
        use serde_json::Value;
        Ok(match self {
            Self::Null => Value::Null,
            Self::Bool(b) => Value::Bool(b),
            Self::Int(i) => Value::from(i),
            Self::Float(f) => match serde_json::Number::from_f64(f) {
                Some(n) => Value::Number(n),
                None => return Err(refused(path, format!("is not finite ({f})"))),
            },
            Self::Str(s) => Value::String(s),
            Self::List(items) => Value::Array(
                items
                    .into_iter()
                    .enumerate()
                    .map(|(i, t)| t.into_json(&format!("{path}[{i}]")))
                    .collect::<PyResult<_>>()?,
            ),
            Self::Map(entries) => Value::Object(
                entries
                    .into_iter()
                    .map(|(k, t)| {
                        let at = join_key(path, &k);
                        Ok((k, t.into_json(&at)?))
                    })
                    .collect::<PyResult<_>>()?,
            ),
        })
    }

    /// As TOML; refuses `None` (TOML has no null), naming the path.
    pub fn into_toml(self, path: &str) -> PyResult<toml::Value> {
        use toml::Value;
        Ok(match self {
            Self::Null => return Err(refused(path, "None has no TOML value")),
            Self::Bool(b) => Value::Boolean(b),
            Self::Int(i) => Value::Integer(i),
            Self::Float(f) => Value::Float(f),
            Self::Str(s) => Value::String(s),
            Self::List(items) => Value::Array(
                items
                    .into_iter()
                    .enumerate()
                    .map(|(i, t)| t.into_toml(&format!("{path}[{i}]")))
                    .collect::<PyResult<_>>()?,
            ),
            Self::Map(entries) => Value::Table(
                entries
                    .into_iter()
                    .map(|(k, t)| {
                        let at = join_key(path, &k);
                        Ok((k, t.into_toml(&at)?))
                    })
                    .collect::<PyResult<_>>()?,
            ),
        })
    }
}

/// `numpy.asarray(value, dtype=float64)`, refused as `what: …` when numpy cannot make numbers
/// of it.
pub(crate) fn as_float_array<'py>(
    value: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let py = value.py();
    let numpy = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy.getattr("float64")?)?;
    numpy
        .getattr("asarray")?
        .call((value,), Some(&kwargs))
        .map_err(|e| {
            refused(
                what,
                format!(
                    "expected numbers, got a Python {} ({})",
                    type_name(value),
                    e.value(py)
                ),
            )
        })
}

/// The shape of an array, for messages: `(5,)`, `(3, 7)`.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// One wrench `[f_x, f_y, f_z, τ_x, τ_y, τ_z]` from a float64 array (fast path), a sequence or
/// anything numpy reads as six numbers; refuses another shape as `what: …`. Finiteness is the
/// allocator's check (same message as the CLI's).
pub fn wrench(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vector6<f64>> {
    if let Ok(a) = value.cast::<PyArray1<f64>>() {
        return wrench_from(&a.try_readonly().map_err(|e| refused(what, e))?, what);
    }
    if (value.cast::<PyList>().is_ok() || value.cast::<PyTuple>().is_ok())
        && let Ok(v) = value.extract::<Vec<f64>>()
    {
        return if v.len() == 6 {
            Ok(Vector6::from_column_slice(&v))
        } else {
            Err(refused(
                what,
                format!("expected 6 numbers (N, N m), got {}", v.len()),
            ))
        };
    }
    let array = as_float_array(value, what)?;
    match array.cast::<PyArray1<f64>>() {
        Ok(a) => wrench_from(&a.try_readonly().map_err(|e| refused(what, e))?, what),
        Err(_) => Err(refused(
            what,
            format!(
                "expected 6 numbers (N, N m), got an array of shape {}",
                shape_text(&array.getattr("shape")?.extract::<Vec<usize>>()?)
            ),
        )),
    }
}

fn wrench_from(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vector6<f64>> {
    let v = a.as_array();
    if v.len() != 6 {
        return Err(refused(
            what,
            format!("expected 6 numbers (N, N m), got {}", v.len()),
        ));
    }
    Ok(Vector6::from_iterator(v.iter().copied()))
}

/// An `(N, 6)` batch of wrenches, one per row; refuses another shape as `what: …`.
pub fn wrenches(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vector6<f64>>> {
    let owned;
    let array = match value.cast::<PyArray2<f64>>() {
        Ok(a) => a,
        Err(_) => {
            owned = as_float_array(value, what)?;
            owned.cast::<PyArray2<f64>>().map_err(|_| {
                let shape = owned
                    .getattr("shape")
                    .and_then(|s| s.extract::<Vec<usize>>())
                    .unwrap_or_default();
                refused(
                    what,
                    format!(
                        "expected an (N, 6) array of wrenches, got shape {}",
                        shape_text(&shape)
                    ),
                )
            })?
        }
    };
    let r: PyReadonlyArray2<'_, f64> = array.try_readonly().map_err(|e| refused(what, e))?;
    let v = r.as_array();
    if v.ncols() != 6 {
        return Err(refused(
            what,
            format!(
                "expected an (N, 6) array of wrenches, got shape {}",
                shape_text(v.shape())
            ),
        ));
    }
    Ok(v.rows()
        .into_iter()
        .map(|row| Vector6::from_iterator(row.iter().copied()))
        .collect())
}

/// A serializable Rust value as Python, through JSON: what `json.loads` gives for the file the
/// CLI writes of it (dicts in the file's key order, lists, ints, floats; a non-finite float is
/// `None`, as JSON's null).
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| refused("", e))?;
    py.import("json")?.getattr("loads")?.call1((text,))
}

/// A flat row-major buffer as an `(rows, cols)` float64 array.
pub fn matrix<'py>(
    py: Python<'py>,
    flat: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_vec(py, flat).reshape([rows, cols])
}

/// A `str` argument; anything else is refused as `what: expected a string, got …`.
pub fn string(value: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    match value.cast::<PyString>() {
        Ok(s) => Ok(s.to_cow()?.into_owned()),
        Err(_) => Err(refused(
            what,
            format!("expected a string, got a Python {}", type_name(value)),
        )),
    }
}

/// An integer argument (bool refused) as `i128`, refused as `what: …` otherwise.
pub fn integer(value: &Bound<'_, PyAny>, what: &str) -> PyResult<i128> {
    if value.cast::<PyBool>().is_err() && value.hasattr("__index__").unwrap_or(false) {
        if let Ok(i) = value.extract::<i64>() {
            return Ok(i128::from(i));
        }
        if let Ok(u) = value.extract::<u64>() {
            return Ok(i128::from(u));
        }
        return Err(refused(
            what,
            format!("integer {} does not fit in 64 bits", value.str()?),
        ));
    }
    Err(refused(
        what,
        format!("expected an integer, got a Python {}", type_name(value)),
    ))
}

/// A float argument (int accepted, bool refused), refused as `what: …` otherwise.
pub fn float(value: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if value.cast::<PyBool>().is_err()
        && let Ok(f) = value.extract::<f64>()
    {
        return Ok(f);
    }
    Err(refused(
        what,
        format!("expected a number, got a Python {}", type_name(value)),
    ))
}

/// A path argument (`str` or path-like), refused as `what: …` otherwise.
pub fn path(value: &Bound<'_, PyAny>, what: &str) -> PyResult<std::path::PathBuf> {
    value.extract::<std::path::PathBuf>().map_err(|_| {
        refused(
            what,
            format!("expected a path, got a Python {}", type_name(value)),
        )
    })
}

/// A sequence of numbers (a list, tuple or 1-D array), refused as `what: …` otherwise.
pub fn floats(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = value.cast::<PyArray1<f64>>() {
        return Ok(a
            .try_readonly()
            .map_err(|e| refused(what, e))?
            .as_array()
            .to_vec());
    }
    let array = as_float_array(value, what)?;
    match array.cast::<PyArray1<f64>>() {
        Ok(a) => Ok(a
            .try_readonly()
            .map_err(|e| refused(what, e))?
            .as_array()
            .to_vec()),
        Err(_) => Err(refused(
            what,
            format!(
                "expected a sequence of numbers, got an array of shape {}",
                shape_text(&array.getattr("shape")?.extract::<Vec<usize>>()?)
            ),
        )),
    }
}
