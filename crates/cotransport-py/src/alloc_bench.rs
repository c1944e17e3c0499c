//! `cotransport.alloc_bench`: the allocation benchmark suite (what `cotransport alloc-bench`
//! runs), with Python allocators among its methods, returning its table as a list of dicts.

use cotransport_alloc::Allocator;
use cotransport_alloc::request::load_vehicle;
use cotransport_alloc_bench::{Class, Contender, Suite, builtin_contenders, preset_vehicles};
use cotransport_sweep::table::Data;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::callable::Factory;
use crate::convert::{self, refused};
use crate::guard::guarded;

/// A list argument: `None` for absent, else each item as a string.
fn strings(value: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<String>>> {
    match value {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => {
            let list = v.try_iter().map_err(|_| {
                refused(
                    what,
                    format!("expected a list of names, got {}", convert::type_name(v)),
                )
            })?;
            list.enumerate()
                .map(|(i, item)| convert::string(&item?, &format!("{what}[{i}]")))
                .collect::<PyResult<Vec<_>>>()
                .map(Some)
        }
    }
}

/// The user's allocators: a dict of name → callable, or a list of callables (named by their
/// `__qualname__`).
fn user_contenders(value: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Contender>> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(Vec::new());
    };
    let mut named: Vec<(String, Factory)> = Vec::new();
    if let Ok(d) = value.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let name = convert::string(&k, "allocators (a key)")?;
            let f = Factory::new(&v).map_err(|e| {
                refused(
                    &format!("allocators[{name:?}]"),
                    e.value(v.py()).to_string(),
                )
            })?;
            named.push((name, f));
        }
    } else if let Ok(l) = value.cast::<PyList>() {
        for (i, v) in l.iter().enumerate() {
            let f = Factory::new(&v)
                .map_err(|e| refused(&format!("allocators[{i}]"), e.value(v.py()).to_string()))?;
            named.push((f.name().to_owned(), f));
        }
    } else {
        return Err(refused(
            "allocators",
            format!(
                "expected a dict of name → callable or a list of callables, got {}",
                convert::type_name(value)
            ),
        ));
    }
    Ok(named
        .into_iter()
        .map(|(name, f)| {
            Contender::new(name, move |problem| {
                f.build(0, problem)
                    .map(|a| a as Box<dyn Allocator>)
                    .map_err(|e| e.to_string())
            })
        })
        .collect())
}

/// alloc_bench(out=None, seed=1, wrenches=1000, vehicles=None, presets=True, methods=None,
/// classes=None, allocators=None): rates allocation methods on the benchmark suite (every preset
/// and each vehicle of `vehicles`, preset names or vehicle JSON files, each as it is and with
/// actuator 0 lost and stuck; `wrenches` per class: interior, facet, outside, far, ticks)
/// against the exact optimum of every problem, and writes its files into `out` when given
/// (results.parquet, results.csv, columns.json, suite.json, summary.md, profiles.svg).
/// `methods`: the built-in ones to run (default: every one). `allocators`: your own, as
/// `allocator(desired, problem) -> commands` callables in a dict by name or a list (named by
/// `__qualname__`); an answer of the wrong shape, non-finite or outside the bounds counts as a
/// failed solve. Returns a dict: `rows` (the table, one dict per case, class and method;
/// `columns.json` in `dictionary`), `markdown` (the summary), `notes` (what did not run) and
/// `wall_s`.
#[pyfunction]
#[pyo3(signature = (out = None, seed = None, wrenches = None, vehicles = None, presets = true, methods = None, classes = None, allocators = None))]
#[allow(clippy::too_many_arguments)]
pub fn alloc_bench<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    wrenches: Option<&Bound<'py, PyAny>>,
    vehicles: Option<&Bound<'py, PyAny>>,
    presets: bool,
    methods: Option<&Bound<'py, PyAny>>,
    classes: Option<&Bound<'py, PyAny>>,
    allocators: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let defaults = Suite::default();
    let out = match out {
        Some(o) if !o.is_none() => Some(convert::path(o, "out")?),
        _ => None,
    };
    let seed = match seed {
        Some(v) if !v.is_none() => {
            let n = convert::integer(v, "seed")?;
            u64::try_from(n).map_err(|_| refused("seed", format!("must be in 0..2^64, got {n}")))?
        }
        _ => defaults.seed,
    };
    let wrenches = match wrenches {
        Some(v) if !v.is_none() => {
            let n = convert::integer(v, "wrenches")?;
            usize::try_from(n)
                .ok()
                .filter(|n| *n >= 1)
                .ok_or_else(|| refused("wrenches", format!("must be at least 1, got {n}")))?
        }
        _ => defaults.wrenches,
    };
    let mut fleet = if presets {
        preset_vehicles()
    } else {
        Vec::new()
    };
    for (i, spec) in strings(vehicles, "vehicles")?
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let v = load_vehicle(spec).map_err(|e| refused(&format!("vehicles[{i}]"), e))?;
        if fleet.iter().any(|w| w.name == v.name) {
            return Err(refused(
                &format!("vehicles[{i}]"),
                format!("a vehicle named {:?} is already in the suite", v.name),
            ));
        }
        fleet.push(v);
    }
    let classes = match strings(classes, "classes")? {
        None => Class::ALL.to_vec(),
        Some(names) => names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                Class::ALL
                    .into_iter()
                    .find(|c| c.name() == n)
                    .ok_or_else(|| {
                        refused(
                            &format!("classes[{i}]"),
                            format!(
                                "unknown class {n:?} (one of interior, facet, outside, far, ticks)"
                            ),
                        )
                    })
            })
            .collect::<PyResult<_>>()?,
    };
    let mut contenders = builtin_contenders();
    if let Some(names) = strings(methods, "methods")? {
        for (i, n) in names.iter().enumerate() {
            if !contenders.iter().any(|c| &c.name == n) {
                let known: Vec<&str> = contenders.iter().map(|c| c.name.as_str()).collect();
                return Err(refused(
                    &format!("methods[{i}]"),
                    format!("unknown method {n:?} (one of {})", known.join(", ")),
                ));
            }
        }
        contenders.retain(|c| names.contains(&c.name));
    }
    contenders.extend(user_contenders(allocators)?);
    let suite = Suite {
        seed,
        wrenches,
        vehicles: fleet,
        classes,
        ..defaults
    };
    let (report, rows_json, dictionary) = py.detach(|| {
        guarded(|| {
            let report = suite
                .run(&contenders, &mut |_| {})
                .map_err(|e| refused("", e))?;
            if let Some(dir) = &out {
                report.write(dir).map_err(|e| refused("", e))?;
            }
            let table = report.table();
            let rows: Vec<serde_json::Value> = (0..table.len())
                .map(|i| {
                    let mut row = serde_json::Map::new();
                    for c in &table.columns {
                        let v = match &c.data {
                            Data::Int(v) => serde_json::json!(v[i]),
                            Data::Float(v) => serde_json::json!(v[i]),
                            Data::Bool(v) => serde_json::json!(v[i]),
                            Data::Text(v) => serde_json::json!(v[i]),
                        };
                        row.insert(c.name.clone(), v);
                    }
                    serde_json::Value::Object(row)
                })
                .collect();
            let dictionary: serde_json::Value = serde_json::from_str(&table.dictionary_json())
                .map_err(|e| refused("columns.json", e))?;
            Ok((report, rows, dictionary))
        })
    })?;
    convert::to_python(
        py,
        &serde_json::json!({
            "rows": rows_json,
            "dictionary": dictionary,
            "markdown": report.markdown(),
            "notes": report.notes,
            "wall_s": report.wall_s,
        }),
    )
}
