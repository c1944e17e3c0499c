//! The panic policy: no Rust panic reaches Python. Inputs are validated before they reach the
//! library (shapes, lengths, types; the library itself refuses bad values with its one-line
//! messages), and every call into the library runs inside [`guarded`], which turns a panic — a
//! bug, never an answer to bad input — into a `RuntimeError` saying so, instead of PyO3's
//! `pyo3_runtime.PanicException` (a `BaseException` that `except Exception` does not catch).

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::PyResult;
use pyo3::exceptions::PyRuntimeError;

/// Runs `f`, turning a panic into a `RuntimeError` carrying the panic's message.
pub fn guarded<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".into());
        Err(PyRuntimeError::new_err(format!(
            "internal error in cotransport (a bug: please report it with the input): {message}"
        )))
    })
}
