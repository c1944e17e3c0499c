//! `cotransport.verify`: what `cotransport verify --json` computes, as a dict.

use cotransport_model::Gravity;
use cotransport_verify::suite::{self, SuiteOptions};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyString};

use crate::convert::{self, refused};
use crate::guard::guarded;

/// verify(samples=1000, bodies=100, seed=0, gravity="earth"): checks the properties the
/// stability proof relies on (M positive definite, Ṁ − 2C skew, regressor and Newton–Euler
/// consistency) on the paper's payload and random consistent bodies, shows the paper's printed
/// M and C failing them, and linearizes the paper's team at a hold; returns the evidence as a
/// dict (`passed`, `model`, `paper_printed`, `closed_loop`), the shape of
/// `cotransport verify --json`. gravity: "earth", "moon", "mars", "zero" or m/s² (≥ 0).
#[pyfunction]
#[pyo3(signature = (samples = None, bodies = None, seed = None, gravity = None))]
pub fn verify<'py>(
    py: Python<'py>,
    samples: Option<&Bound<'py, PyAny>>,
    bodies: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    gravity: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let gravity = match gravity {
        None => Gravity::EARTH,
        Some(g) if g.is_none() => Gravity::EARTH,
        Some(g) => {
            let text = if let Ok(s) = g.cast::<PyString>() {
                s.to_cow()?.into_owned()
            } else if g.cast::<PyFloat>().is_ok() || g.extract::<i64>().is_ok() {
                g.extract::<f64>()?.to_string()
            } else {
                return Err(refused(
                    "gravity",
                    format!(
                        "expected a name or m/s², got a Python {}",
                        convert::type_name(g)
                    ),
                ));
            };
            text.parse::<Gravity>().map_err(|e| refused("", e))?
        }
    };
    let defaults = SuiteOptions::default();
    let count = |v: Option<&Bound<'py, PyAny>>, name: &str, default: usize| -> PyResult<usize> {
        match v {
            Some(v) if !v.is_none() => {
                let n = convert::integer(v, name)?;
                usize::try_from(n)
                    .ok()
                    .filter(|n| (1..=suite::MAX_SAMPLES).contains(n))
                    .ok_or_else(|| {
                        refused(
                            name,
                            format!("must be in 1..={}, got {n}", suite::MAX_SAMPLES),
                        )
                    })
            }
            _ => Ok(default),
        }
    };
    let seed = match seed {
        Some(v) if !v.is_none() => {
            let n = convert::integer(v, "seed")?;
            u64::try_from(n).map_err(|_| refused("seed", format!("must be in 0..2^64, got {n}")))?
        }
        _ => defaults.seed,
    };
    let options = SuiteOptions {
        samples: count(samples, "samples", defaults.samples)?,
        bodies: count(bodies, "bodies", defaults.bodies)?,
        seed,
        gravity,
    };
    let out = py.detach(|| guarded(|| suite::run(&options).map_err(|e| refused("", e))))?;
    convert::to_python(py, &out)
}
