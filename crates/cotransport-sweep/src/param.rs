//! A parameter column of a sweep's table: the type of its values, one run's value, and how its
//! runs are grouped in the success tables and figures. Both a `[[vary]]` entry
//! ([`crate::spec`]) and a random mission's draw ([`crate::random`]) make columns of this kind.

use serde::{Deserialize, Serialize};

/// The type of a parameter column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamType {
    /// Whole numbers.
    Int,
    /// Real numbers.
    Float,
    /// Booleans.
    Bool,
    /// Text (labels, names, or TOML of other values).
    Text,
}

/// One run's value of one varied entry, as its column holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Param {
    /// A boolean.
    Bool(bool),
    /// A whole number.
    Int(i64),
    /// A real number.
    Float(f64),
    /// Text.
    Text(String),
}

impl Param {
    /// As a number, if it is one (for bins and figures).
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Self::Int(i) => Some(*i as f64),
            Self::Float(x) => Some(*x),
            _ => None,
        }
    }

    /// As text, for tables.
    pub fn text(&self) -> String {
        match self {
            Self::Bool(b) => b.to_string(),
            Self::Int(i) => i.to_string(),
            Self::Float(x) => ryu::Buffer::new().format(*x).to_owned(),
            Self::Text(s) => s.clone(),
        }
    }
}

/// The column type of a list of values: all integers → int, all numbers → float, all booleans
/// → bool, all strings or anything else → text.
pub(crate) fn values_type(values: &[toml::Value]) -> ParamType {
    use toml::Value as V;
    if values.iter().all(|v| matches!(v, V::Integer(_))) {
        ParamType::Int
    } else if values
        .iter()
        .all(|v| matches!(v, V::Integer(_) | V::Float(_)))
    {
        ParamType::Float
    } else if values.iter().all(|v| matches!(v, V::Boolean(_))) {
        ParamType::Bool
    } else {
        ParamType::Text
    }
}

/// `value` as a column of type `t` holds it.
pub(crate) fn param(value: &toml::Value, t: ParamType) -> Param {
    use toml::Value as V;
    match (t, value) {
        (ParamType::Int, V::Integer(i)) => Param::Int(*i),
        (ParamType::Float, V::Integer(i)) => Param::Float(*i as f64),
        (ParamType::Float, V::Float(x)) => Param::Float(*x),
        (ParamType::Bool, V::Boolean(b)) => Param::Bool(*b),
        (_, V::String(s)) => Param::Text(s.clone()),
        (_, other) => Param::Text(other.to_string()),
    }
}

/// How a parameter column's runs are grouped in the success tables and figures.
#[derive(Debug, Clone, PartialEq)]
pub enum Grouping {
    /// One group per value, in this order, whether or not a run drew it.
    Values(Vec<Param>),
    /// Equal bins of a real over `range` (`None`: the drawn values' span).
    Bins {
        /// `[low, high]`, or `None` for the span of the values drawn.
        range: Option<[f64; 2]>,
        /// How many.
        bins: usize,
    },
    /// Not grouped (a value that identifies rather than classifies).
    None,
}

/// One parameter column of the table: a `vary` entry's, or one a random mission draws.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamColumn {
    /// Its name.
    pub name: String,
    /// Its type.
    pub ty: ParamType,
    /// Its unit ("" if none).
    pub unit: String,
    /// What it holds, for the data dictionary (`parameter: …`, `random mission: …`).
    pub description: String,
    /// How its runs are grouped.
    pub grouping: Grouping,
    /// Whether it is a grid axis (multiplies the run count).
    pub grid: bool,
}
