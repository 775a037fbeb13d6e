//! The one mapping from the core's errors to Python exceptions.
//!
//! `ddwmr.ConfigError` is a `ValueError` whose instances carry the core error as data:
//! `param`, `index`, `value` (the rejected number, or the rejected name as given), `reason`
//! (the core's stable [`Reason::id`](ddwmr_core::Reason::id)) and `allowed` (the accepted names
//! of an unknown-name error). The attributes live in the instance's `__dict__`, so the error
//! pickles as any exception does (message and attributes survive a process pool).

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use ddwmr_core as core_;
use ddwmr_core::{Named, Reason};

create_exception!(
    ddwmr._ddwmr,
    ConfigError,
    PyValueError,
    "An invalid configuration value. The message names the parameter and the value; the \
     attributes `param`, `index`, `value`, `reason` (a stable identifier) and `allowed` carry \
     them as data."
);

/// The attributes every `ConfigError` has (`None` on the class, so an error raised with a bare
/// message still has them).
pub(crate) const ATTRIBUTES: [&str; 5] = ["param", "index", "value", "reason", "allowed"];

/// A core error as a `ConfigError`, with its value as the core holds it.
pub(crate) fn config_err(e: core_::ConfigError) -> PyErr {
    Python::attach(|py| {
        let value = match e.reason {
            Reason::UnknownName { .. } => py.None(),
            _ => e.value.into_pyobject(py).map(|v| v.into_any().unbind()).unwrap_or_else(|_| py.None()),
        };
        raise(py, &e, e.to_string(), value)
    })
}

/// A core error about `given`, a value the caller holds in its Python form (a name, or a number
/// the caller wants shown as the user wrote it): the message and `value` show `repr(given)`.
pub(crate) fn config_err_for(e: core_::ConfigError, given: &Bound<'_, PyAny>) -> PyErr {
    let shown = compact_repr(given);
    raise(given.py(), &e, e.with_value(shown).to_string(), given.clone().unbind())
}

/// `repr(obj)`, with an int of more than 16 digits as its float prints (`1e+300`; beyond the
/// float range its leading digits, `1e+400`), never hundreds of digits on an error line.
pub(crate) fn compact_repr(obj: &Bound<'_, PyAny>) -> String {
    let text = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".to_owned());
    let (sign, digits) = match text.strip_prefix('-') {
        Some(d) => ("-", d),
        None => ("", text.as_str()),
    };
    if !obj.is_instance_of::<pyo3::types::PyInt>()
        || digits.len() <= 16
        || !digits.bytes().all(|b| b.is_ascii_digit())
    {
        return text;
    }
    if let Ok(v) = obj.extract::<f64>() {
        return core_::error::Compact(v).to_string();
    }
    let mantissa = digits[1..5].trim_end_matches('0');
    let dot = if mantissa.is_empty() { "" } else { "." };
    format!("{sign}{}{dot}{mantissa}e+{}", &digits[..1], digits.len() - 1)
}

/// `T::from_name(name)`, an unknown name reported as a `ConfigError` showing the name.
pub(crate) fn parse_name<T: Named>(py: Python<'_>, name: &str) -> PyResult<T> {
    T::from_name(name).map_err(|e| name_err(py, e, name))
}

/// An unknown-name error showing `name`.
pub(crate) fn name_err(py: Python<'_>, e: core_::ConfigError, name: &str) -> PyErr {
    match name.into_pyobject(py) {
        Ok(s) => config_err_for(e, s.as_any()),
        Err(err) => err.into(),
    }
}

/// A core error as a `ConfigError` whose message is `message` (for errors whose text carries
/// more than the core error holds, e.g. the CPUs a process may run on).
pub(crate) fn config_err_with_message(e: core_::ConfigError, message: String) -> PyErr {
    Python::attach(|py| {
        let value = e.value.into_pyobject(py).map(|v| v.into_any().unbind()).unwrap_or_else(|_| py.None());
        raise(py, &e, message, value)
    })
}

fn raise(py: Python<'_>, e: &core_::ConfigError, message: String, value: Py<PyAny>) -> PyErr {
    let err = ConfigError::new_err(message);
    let set = || -> PyResult<()> {
        let exc = err.value(py);
        exc.setattr("param", e.param)?;
        exc.setattr("index", e.index)?;
        exc.setattr("value", value)?;
        exc.setattr("reason", e.reason.id())?;
        let allowed = e.reason.allowed();
        exc.setattr("allowed", if allowed.is_empty() { None } else { Some(PyTuple::new(py, allowed)?) })?;
        Ok(())
    };
    match set() {
        Ok(()) => err,
        Err(failed) => failed,
    }
}

/// Gives the class its attribute defaults (`None`).
pub(crate) fn init_class(py: Python<'_>) -> PyResult<()> {
    let class = py.get_type::<ConfigError>();
    for name in ATTRIBUTES {
        class.setattr(name, py.None())?;
    }
    Ok(())
}

/// Panics with `message`: the test hook showing that a Rust panic reaches Python as pyo3's
/// `PanicException` (every documented build keeps unwinding; an abort would end the
/// interpreter). Not part of the API.
#[pyfunction]
pub(crate) fn _panic_for_test(message: &str) {
    panic!("{message}")
}
