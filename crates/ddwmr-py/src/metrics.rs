//! The tracking metrics (`ddwmr.metrics`): the core's accumulator over a trace, and the dict
//! every metrics result is returned as.

use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core as core_;
use ddwmr_core::{MetricsAccumulator, Pose};

use crate::conversions::{array_error, real};
use crate::errors::config_err;
use crate::gil::detached_slices;
use crate::laws::slices;

pub(crate) fn metrics_dict<'py>(py: Python<'py>, m: &core_::Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pos_err_rms", m.pos_err_rms)?;
    d.set_item("pos_err_max", m.pos_err_max)?;
    d.set_item("pos_err_end", m.pos_err_end)?;
    d.set_item("heading_err_max", m.heading_err_max)?;
    d.set_item("omega_err_rms_r", m.omega_err_rms[0])?;
    d.set_item("omega_err_rms_l", m.omega_err_rms[1])?;
    d.set_item("v_err_rms_r", m.v_err_rms[0])?;
    d.set_item("v_err_rms_l", m.v_err_rms[1])?;
    d.set_item("switch_freq_r", m.switch_freq[0])?;
    d.set_item("switch_freq_l", m.switch_freq[1])?;
    d.set_item("samples", m.samples)?;
    Ok(d)
}

/// Names of the trace signals the metrics read, in [`metrics_sample`] order.
const METRIC_SIGNALS: [&str; 17] = [
    "t",
    "x",
    "y",
    "phi",
    "x_ref",
    "y_ref",
    "phi_ref",
    "omega_r",
    "omega_l",
    "omega_r_ref",
    "omega_l_ref",
    "v_r",
    "v_l",
    "v_r_ref",
    "v_l_ref",
    "u_r",
    "u_l",
];

fn metrics_sample(g: impl Fn(usize) -> f64) -> core_::metrics::Sample {
    core_::metrics::Sample {
        t: g(0),
        pose: Pose::new(g(1), g(2), g(3)),
        pose_ref: Pose::new(g(4), g(5), g(6)),
        omega: [g(7), g(8)],
        omega_ref: [g(9), g(10)],
        v: [g(11), g(12)],
        v_ref: [g(13), g(14)],
        u: [g(15), g(16)],
    }
}

/// Metrics of docs/model.md §7 over a trace: a mapping from signal name to an equal-length 1-D
/// float64 array (other keys are ignored).
#[pyfunction]
#[pyo3(signature = (trace, t_start=None), text_signature = "(trace, t_start=2.0)")]
pub(crate) fn compute_metrics<'py>(
    py: Python<'py>,
    trace: &Bound<'py, PyAny>,
    t_start: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let t_start = match t_start {
        Some(t) if !t.is_none() => real(t, "t_start")?,
        _ => 2.0,
    };
    let mut arrs = Vec::with_capacity(METRIC_SIGNALS.len());
    for name in METRIC_SIGNALS {
        let col = trace.get_item(name).map_err(|_| PyKeyError::new_err(format!("trace lacks {name:?}")))?;
        let arr: PyReadonlyArray1<'py, f64> = col.extract().map_err(|_| array_error(&col, 1))?;
        arrs.push(arr);
    }
    let arrs: [PyReadonlyArray1<'py, f64>; 17] =
        arrs.try_into().map_err(|_| PyValueError::new_err("expected 17 signals"))?;
    let s = slices(&arrs)?;
    let mut acc = MetricsAccumulator::window(t_start)
        .map_err(|e| config_err(ddwmr_core::ConfigError { param: "t_start", ..e }))?;
    let mut k = 0;
    detached_slices(py, s[0].len() as u64, |n| {
        for _ in 0..n {
            acc.push(&metrics_sample(|q| s[q][k]));
            k += 1;
        }
    })
    .map_err(|(e, _)| e)?;
    metrics_dict(py, &acc.finish())
}
