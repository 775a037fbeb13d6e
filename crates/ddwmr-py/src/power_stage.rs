//! `ddwmr.PowerStage` ↔ the core's `PowerStage`: conversion, validation (in the core), the
//! presets' values for the Python class, and the diode stage's counters as a dict.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core::plant::{PowerStage, PowerStageStats, Rectifier};
use ddwmr_core::Named;

use crate::conversions::{attr, fields, type_err};
use crate::errors::{config_err, parse_name};

/// Field names of `ddwmr.PowerStage` after `rectifier`, in the core's order, and as the errors
/// name them.
const FIELDS: [&str; 7] = ["R_on", "V_F", "R_D", "DCR", "ESR", "V_F_body", "R_D_body"];
const NAMES: [&str; 7] = [
    "power_stage.R_on",
    "power_stage.V_F",
    "power_stage.R_D",
    "power_stage.DCR",
    "power_stage.ESR",
    "power_stage.V_F_body",
    "power_stage.R_D_body",
];

/// Reads a `ddwmr.PowerStage` (or anything with its attributes), validated by the core.
pub(crate) fn power_stage_from(obj: &Bound<'_, PyAny>) -> PyResult<PowerStage> {
    let (rectifier, v) = fields(obj, "power_stage", "PowerStage", |obj| {
        let r = obj.getattr("rectifier")?;
        let r = r.extract::<String>().map_err(|_| type_err("power_stage.rectifier", "a string", &r))?;
        let mut v = [0.0; 7];
        for ((x, name), param) in v.iter_mut().zip(FIELDS).zip(NAMES) {
            *x = attr(obj, name, param)?;
        }
        Ok((r, v))
    })?;
    let rectifier: Rectifier = parse_name(obj.py(), &rectifier)?;
    PowerStage::new(rectifier, v[0], v[1], v[2], v[3], v[4], v[5], v[6]).map_err(config_err)
}

/// `None` (or Python `None`) is the ideal stage.
pub(crate) fn optional(obj: Option<&Bound<'_, PyAny>>) -> PyResult<PowerStage> {
    match obj {
        Some(o) if !o.is_none() => power_stage_from(o),
        _ => Ok(PowerStage::ideal()),
    }
}

/// Validates a PowerStage.
#[pyfunction]
pub(crate) fn check_power_stage(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    power_stage_from(obj).map(|_| ())
}

/// `power_stage:ideal` and `power_stage:prototype`: (rectifier, R_on, V_F, R_D, DCR, ESR,
/// V_F_body, R_D_body), so the Python presets do not repeat the core's numbers.
pub(crate) fn add_defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
    for (name, s) in [("ideal", PowerStage::ideal()), ("prototype", PowerStage::prototype())] {
        d.set_item(
            format!("power_stage:{name}"),
            (s.rectifier.name(), s.r_on, s.v_f, s.r_d, s.dcr, s.esr, s.v_f_body, s.r_d_body),
        )?;
    }
    Ok(())
}

/// The diode stage's counters as {name: (right, left)}; `None` for a synchronous stage.
pub(crate) fn stats_dict<'py>(
    py: Python<'py>,
    s: Option<PowerStageStats>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let Some(s) = s else { return Ok(None) };
    let d = PyDict::new(py);
    let [r, l] = s.wheel;
    d.set_item("blocking", (r.blocking, l.blocking))?;
    d.set_item("unblocking", (r.unblocking, l.unblocking))?;
    d.set_item("located", (r.located, l.located))?;
    d.set_item("degenerate", (r.degenerate, l.degenerate))?;
    d.set_item("truncated", (r.truncated, l.truncated))?;
    Ok(Some(d))
}
