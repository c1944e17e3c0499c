//! The sweep's table: one row per run, one column per varied entry and per figure of the run's
//! summary, each column with its unit and meaning ([`Column`]). Written as CSV ([`csv`]) and
//! Parquet ([`parquet`]) from the same columns, byte-identical for the same rows; the dictionary
//! goes to `columns.json`. Wall time is not a column: it is the one figure that differs between
//! two runs of the same sweep, and goes to `timing.csv` instead.

pub mod csv;
pub mod parquet;

use serde::Serialize;

use crate::error::SweepError;
use crate::param::{Param, ParamType};
use crate::row::{Metrics, Row};
use crate::spec::Sweep;

/// A column's values; `None` is a missing value (a run that did not finish).
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// Whole numbers.
    Int(Vec<Option<i64>>),
    /// Real numbers.
    Float(Vec<Option<f64>>),
    /// Booleans.
    Bool(Vec<Option<bool>>),
    /// Text.
    Text(Vec<Option<String>>),
}

impl Data {
    /// The type's name in `columns.json`.
    pub fn type_name(&self) -> &'static str {
        match self {
            Self::Int(_) => "int64",
            Self::Float(_) => "float64",
            Self::Bool(_) => "bool",
            Self::Text(_) => "string",
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Self::Int(v) => v.len(),
            Self::Float(v) => v.len(),
            Self::Bool(v) => v.len(),
            Self::Text(v) => v.len(),
        }
    }

    /// Whether it holds no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One column: name, unit, meaning, values.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name in the header (units as a suffix: `_m`, `_rad`, `_s`, `_kg`, `_n`, `_nm`, `_j`).
    pub name: String,
    /// Unit (`m`, `rad`, `1` for a ratio, `""` for none).
    pub unit: String,
    /// What it holds.
    pub description: String,
    /// Whether it holds a missing value for a run that did not finish.
    pub nullable: bool,
    /// The values, one per row.
    pub data: Data,
}

/// An entry of `columns.json`.
#[derive(Serialize)]
struct Entry<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    kind: &'static str,
    unit: &'a str,
    nullable: bool,
    description: &'a str,
}

/// The table of a sweep (or a shard of it): rows in run order.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The columns, in order.
    pub columns: Vec<Column>,
    /// The run index of each row.
    pub runs: Vec<u64>,
    /// The sweep's hash.
    pub hash: String,
}

/// Reads one figure of a run's metrics.
type Getter = fn(&Metrics) -> f64;

fn metric<T>(rows: &[Row], f: impl Fn(&Metrics) -> T) -> Vec<Option<T>> {
    rows.iter().map(|r| r.metrics.as_ref().map(&f)).collect()
}

impl Table {
    /// The table of `rows` (any order; sorted by run here). Refuses a row whose run index is
    /// out of the sweep or given twice, or whose parameters do not match the sweep's columns.
    pub fn from_rows(sweep: &Sweep, mut rows: Vec<Row>) -> Result<Self, SweepError> {
        rows.sort_by_key(|r| r.run);
        for (i, r) in rows.iter().enumerate() {
            if r.run as usize >= sweep.len() {
                return Err(SweepError::invalid(
                    "rows",
                    format!("run {} is not in the sweep ({} runs)", r.run, sweep.len()),
                ));
            }
            if i > 0 && rows[i - 1].run == r.run {
                return Err(SweepError::invalid(
                    "rows",
                    format!("run {} is given twice", r.run),
                ));
            }
            if r.parameters.len() != sweep.param_types().len() {
                return Err(SweepError::invalid(
                    "rows",
                    format!(
                        "run {} has {} parameters, the sweep {}",
                        r.run,
                        r.parameters.len(),
                        sweep.param_types().len()
                    ),
                ));
            }
        }
        let mut columns = Vec::new();
        let mut push = |name: &str, unit: &str, description: String, nullable, data| {
            columns.push(Column {
                name: name.to_owned(),
                unit: unit.to_owned(),
                description,
                nullable,
                data,
            })
        };
        push(
            "run",
            "",
            "run index, 0-based: grid point × draws + draw".into(),
            false,
            Data::Int(rows.iter().map(|r| Some(r.run as i64)).collect()),
        );
        for (k, column) in sweep.columns().iter().enumerate() {
            let get = |r: &Row| r.parameters[k].clone();
            let data = match column.ty {
                ParamType::Int => Data::Int(
                    rows.iter()
                        .map(|r| match get(r) {
                            Param::Int(i) => Some(i),
                            _ => None,
                        })
                        .collect(),
                ),
                ParamType::Float => Data::Float(rows.iter().map(|r| get(r).as_f64()).collect()),
                ParamType::Bool => Data::Bool(
                    rows.iter()
                        .map(|r| match get(r) {
                            Param::Bool(b) => Some(b),
                            _ => None,
                        })
                        .collect(),
                ),
                ParamType::Text => Data::Text(rows.iter().map(|r| Some(get(r).text())).collect()),
            };
            push(
                &column.name,
                &column.unit,
                column.description.clone(),
                false,
                data,
            );
        }
        push(
            "status",
            "",
            "held | lost (finished, missed the criterion) | diverged (stopped on the way) | \
             refused (scenario refused before it ran)"
                .into(),
            false,
            Data::Text(rows.iter().map(|r| Some(r.status.name().into())).collect()),
        );
        let h = &sweep.file().held;
        push(
            "held",
            "",
            format!(
                "finished with final |p - p_d| <= {} m and |e_R| <= {} rad{}",
                h.position,
                h.attitude,
                if h.feasible {
                    " and a feasible saturation verdict"
                } else {
                    ""
                }
            ),
            false,
            Data::Bool(rows.iter().map(|r| Some(r.held())).collect()),
        );
        push(
            "error",
            "",
            "why the run was refused or stopped; empty if it finished".into(),
            true,
            Data::Text(rows.iter().map(|r| r.error.clone()).collect()),
        );
        let floats = |f: fn(&Metrics) -> f64| Data::Float(metric(&rows, f));
        let ints = |f: fn(&Metrics) -> u64| {
            Data::Int(
                metric(&rows, f)
                    .into_iter()
                    .map(|v| v.map(|x| x as i64))
                    .collect(),
            )
        };
        let d = |s: &str| s.to_owned();
        push(
            "feasible",
            "",
            d(
                "saturation verdict: every wrench realised after the first 1 s, apart from an \
               event's transient (<= 1 % within 2 s of it)",
            ),
            true,
            Data::Bool(metric(&rows, |m| m.feasible)),
        );
        push(
            "phases",
            "",
            d("phases: 1 + events that happened"),
            true,
            ints(|m| m.phases),
        );
        push("ticks", "", d("control ticks"), true, ints(|m| m.ticks));
        push(
            "ticks_short_total",
            "",
            d("ticks on which some living agent's wrench was not realised"),
            true,
            ints(|m| m.ticks_short_total),
        );
        push(
            "ticks_short",
            "",
            d("the same, after the start's first 1 s"),
            true,
            ints(|m| m.ticks_short),
        );
        push(
            "worst_shortfall",
            "1",
            d("largest |dw| / max(|w|, 1) of any living agent after the first 1 s"),
            true,
            floats(|m| m.worst_shortfall),
        );
        push(
            "worst_force_n",
            "N",
            d("largest unrealised force of any agent"),
            true,
            floats(|m| m.worst_force_n),
        );
        push(
            "worst_torque_nm",
            "N m",
            d("largest unrealised torque of any agent"),
            true,
            floats(|m| m.worst_torque_nm),
        );
        let opt_ints = |f: fn(&Metrics) -> Option<u64>| {
            Data::Int(
                rows.iter()
                    .map(|r| r.metrics.as_ref().and_then(f).map(|x| x as i64))
                    .collect(),
            )
        };
        push(
            "ticks_short_physics",
            "",
            d(
                "team oracle: ticks after the first 1 s on which no split of the living actuators \
                 could realise the team's total demand (short by physics); empty without the \
                 oracle",
            ),
            true,
            opt_ints(|m| m.ticks_short_physics),
        );
        push(
            "ticks_short_split",
            "",
            d(
                "team oracle: ticks after the first 1 s on which some agent went short though a \
                 split of the team's total existed (short because of the split); empty without \
                 the oracle",
            ),
            true,
            opt_ints(|m| m.ticks_short_split),
        );
        push(
            "ticks_short_split_late",
            "",
            d("of those, the ticks more than 0.5 s after every event; empty without the oracle"),
            true,
            opt_ints(|m| m.ticks_short_split_late),
        );
        push(
            "worst_team_shortfall",
            "1",
            d(
                "team oracle: largest least-over-every-split |dW| / max(|W|, 1) after the first \
                 1 s; empty without the oracle",
            ),
            true,
            Data::Float(
                rows.iter()
                    .map(|r| r.metrics.as_ref().and_then(|m| m.worst_team_shortfall))
                    .collect(),
            ),
        );
        let phase = [
            ("start", "the start phase (up to the first event)"),
            ("end", "the end phase (from the last event to the end)"),
        ];
        let pf: [[Getter; 4]; 2] = [
            [
                |m| m.start_position_rms_m,
                |m| m.start_position_final_m,
                |m| m.start_attitude_rms_rad,
                |m| m.start_attitude_final_rad,
            ],
            [
                |m| m.end_position_rms_m,
                |m| m.end_position_final_m,
                |m| m.end_attitude_rms_rad,
                |m| m.end_attitude_final_rad,
            ],
        ];
        for ((p, what), f) in phase.iter().zip(pf) {
            if *p == "end" {
                push(
                    "end_from_s",
                    "s",
                    d("when the end phase starts"),
                    true,
                    floats(|m| m.end_from_s),
                );
            }
            push(
                &format!("{p}_position_rms_m"),
                "m",
                format!("RMS |p - p_d| over {what}"),
                true,
                floats(f[0]),
            );
            push(
                &format!("{p}_position_final_m"),
                "m",
                format!("|p - p_d| at the end of {what}"),
                true,
                floats(f[1]),
            );
            push(
                &format!("{p}_attitude_rms_rad"),
                "rad",
                format!("RMS |e_R| over {what}"),
                true,
                floats(f[2]),
            );
            push(
                &format!("{p}_attitude_final_rad"),
                "rad",
                format!("|e_R| at the end of {what}"),
                true,
                floats(f[3]),
            );
        }
        push(
            "end_position_max_late_m",
            "m",
            d("largest |p - p_d| over the second half of the end phase"),
            true,
            floats(|m| m.end_position_max_late_m),
        );
        push(
            "end_position_max_m",
            "m",
            d("largest |p - p_d| over the end phase (after a loss: the peak error it caused)"),
            true,
            floats(|m| m.end_position_max_m),
        );
        push(
            "end_position_max_after_2s_m",
            "m",
            d("largest |p - p_d| from 2 s into the end phase to its end"),
            true,
            floats(|m| m.end_position_max_after_2s_m),
        );
        push(
            "end_settle_s",
            "s",
            d(
                "time into the end phase after which |p - p_d| <= 1 cm and |e_R| <= 10 mrad \
               hold to the end; empty if never",
            ),
            true,
            Data::Float(
                rows.iter()
                    .map(|r| r.metrics.as_ref().and_then(|m| m.end_settle_s))
                    .collect(),
            ),
        );
        push(
            "mass_sum_kg",
            "kg",
            d("sum of the living agents' mass estimates at the end"),
            true,
            floats(|m| m.mass_sum_kg),
        );
        push(
            "mass_error_kg",
            "kg",
            d("sum of the mass estimates minus the true composite mass, at the end"),
            true,
            floats(|m| m.mass_error_kg),
        );
        push(
            "final_v_j",
            "J",
            d("the Lyapunov function V at the end"),
            true,
            floats(|m| m.final_v_j),
        );
        Ok(Self {
            columns,
            runs: rows.iter().map(|r| r.run).collect(),
            hash: sweep.hash().to_owned(),
        })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.runs.len()
    }

    /// Whether it has no rows.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// The column named `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// The dictionary (`columns.json`): per column its name, type, unit, whether it may be
    /// missing, and what it holds.
    pub fn dictionary_json(&self) -> String {
        let entries: Vec<Entry<'_>> = self
            .columns
            .iter()
            .map(|c| Entry {
                name: &c.name,
                kind: c.data.type_name(),
                unit: &c.unit,
                nullable: c.nullable,
                description: &c.description,
            })
            .collect();
        serde_json::to_string_pretty(&entries).unwrap_or_default() + "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::Table;
    use crate::spec::{FIXED_COLUMNS, Sweep};

    /// The names a `vary` entry may not take are exactly the table's own columns (and the two
    /// keys a row adds elsewhere), so a new metric column cannot go unreserved.
    #[test]
    fn the_reserved_names_are_the_tables_columns() {
        let sweep = Sweep::load("paper-hexarotor-losses").unwrap();
        let table = Table::from_rows(&sweep, Vec::new()).unwrap();
        let params = sweep.param_columns();
        let own: Vec<&str> = table
            .columns
            .iter()
            .map(|c| c.name.as_str())
            .filter(|n| !params.iter().any(|p| p == n))
            .chain(["wall_s", "parameters"])
            .collect();
        let mut own_sorted = own.clone();
        own_sorted.sort_unstable();
        let mut reserved = FIXED_COLUMNS.to_vec();
        reserved.sort_unstable();
        assert_eq!(own_sorted, reserved);
    }
}
