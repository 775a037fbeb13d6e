//! Validation entry points of the Python value classes (`ddwmr.config`): each builds the core's
//! type, so the core's checks are the only ones, and the core's defaults.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core as core_;
use ddwmr_core::{
    AverageGains, Buck, ControllerKind, Converter, DerivativeConfig, Motor, Named, OmegaRefDot, Params,
    PlantModel, Quantity, Reason, Scenario, SwitchedGains, Trajectory,
};

use crate::conversions::{
    average_from, buck_from, event_from, events_from, motor_from, name_from, params_from, scenario_from,
    switched_from, trajectory_from,
};
use crate::errors::{config_err, name_err};

/// Validates a Motor; returns the derived (b, J).
#[pyfunction]
pub(crate) fn check_motor(obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let m = motor_from(obj, 0)?;
    let m = Motor::new(m.tau, m.k, m.ke, m.km, m.ra, m.la).map_err(config_err)?;
    Ok((m.b, m.j))
}

/// Validates a Buck.
#[pyfunction]
pub(crate) fn check_buck(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    let b = buck_from(obj, 0)?;
    Buck::new(b.l, b.c, b.r, b.e).map(|_| ()).map_err(config_err)
}

/// Validates Params.
#[pyfunction]
pub(crate) fn check_params(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    params_from(obj, "params").map(|_| ())
}

/// Validates SwitchedGains.
#[pyfunction]
pub(crate) fn check_switched_gains(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    switched_from(obj).map(|_| ())
}

/// Validates AverageGains; returns (kp, ki, beta2, beta1, beta0).
#[pyfunction]
pub(crate) fn check_average_gains(obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64, f64, f64)> {
    let g = average_from(obj)?;
    let (kp, ki) = g.upper.kp_ki();
    let (b2, b1, b0) = g.betas();
    Ok((kp, ki, b2, b1, b0))
}

/// Validates a Trajectory; returns its duration (s).
#[pyfunction]
pub(crate) fn check_trajectory(obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    trajectory_from(obj).map(|t| t.duration())
}

/// Validates a Scenario (name, trajectory and events).
#[pyfunction]
pub(crate) fn check_scenario(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    scenario_from(obj).map(|_| ())
}

/// Validates an Event on its own (the rules a scenario applies to each of its events).
#[pyfunction]
pub(crate) fn check_event(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    event_from(obj, None).map(|_| ())
}

/// Validates a table of events as a scenario does (each event, and no two setting the same
/// quantity of the same converter at one time); with `rate_hz`, also on one tick at that rate.
#[pyfunction]
#[pyo3(signature = (events, rate_hz=None))]
pub(crate) fn check_events(events: &Bound<'_, PyAny>, rate_hz: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
    let sc = Scenario::new(Trajectory::paper(), &events_from(events)?).map_err(config_err)?;
    match crate::conversions::real_opt(rate_hz, "rate_hz")? {
        Some(rate) => sc
            .check_ticks(ddwmr_core::error::positive("rate_hz", rate).map_err(config_err)?)
            .map_err(config_err),
        None => Ok(()),
    }
}

/// Validates a scenario name (a string with a visible character).
#[pyfunction]
pub(crate) fn check_name(name: &Bound<'_, PyAny>) -> PyResult<()> {
    name_from(name).map(|_| ())
}

/// The core's defaults, so the Python classes do not repeat the paper's numbers.
#[pyfunction]
pub(crate) fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let p = Params::default();
    d.set_item("r", p.robot.r)?;
    d.set_item("l", p.robot.l)?;
    for (name, m) in [("motor_r", p.motor[0]), ("motor_l", p.motor[1])] {
        d.set_item(name, (m.tau, m.k, m.ke, m.ra, m.la))?;
    }
    for (name, b) in [("buck_r", p.buck[0]), ("buck_l", p.buck[1])] {
        d.set_item(name, (b.l, b.c, b.r, b.e))?;
    }
    let s = SwitchedGains::default();
    let u = s.upper;
    d.set_item("switched", (u.k1, u.k2, u.k3, u.zeta1, u.wn1, s.kp, s.ki, s.hysteresis))?;
    let a = AverageGains::default();
    let u = a.upper;
    d.set_item("average", (u.k1, u.k2, u.k3, u.zeta1, u.wn1, a.a2, a.xi2, a.wn2))?;
    let segs: Vec<(f64, f64, f64, f64, f64, f64)> =
        Trajectory::paper().segments().iter().map(|s| (s.t0, s.t1, s.v0, s.v1, s.w0, s.w1)).collect();
    d.set_item("paper_segments", segs)?;
    d.set_item("td", DerivativeConfig::default().td)?;
    crate::power_stage::add_defaults(&d)?;
    crate::sensors::add_defaults(&d)?;
    Ok(d)
}

/// The events `(t, quantity, scale, converter)` of built-in scenario `name`, or an unknown-name
/// error listing the built-ins.
#[pyfunction]
pub(crate) fn builtin_events(
    py: Python<'_>,
    name: &str,
) -> PyResult<Vec<(f64, &'static str, f64, &'static str)>> {
    let sc = Scenario::named(name).map_err(|e| name_err(py, e, name))?;
    Ok(sc.events().iter().map(|e| (e.t, e.quantity.name(), e.scale, e.converter.name())).collect())
}

/// The option names every front end accepts, from the core (`BUILTIN_SCENARIOS`,
/// `CONTROLLERS`, `PLANTS`, `OMEGA_REF_DOT`, `QUANTITIES`, `CONVERTERS`) and the stable
/// identifiers of `ConfigError.reason` (`REASONS`).
pub(crate) fn names() -> [(&'static str, &'static [&'static str]); 12] {
    [
        ("BUILTIN_SCENARIOS", &core_::scenario::BUILTIN),
        ("CONTROLLERS", ControllerKind::NAMES),
        ("PLANTS", PlantModel::NAMES),
        ("OMEGA_REF_DOT", OmegaRefDot::NAMES),
        ("QUANTITIES", Quantity::NAMES),
        ("CONVERTERS", Converter::NAMES),
        ("RECTIFIERS", ddwmr_core::Rectifier::NAMES),
        ("PRECISIONS", ddwmr_core::Scalar::NAMES),
        ("POSE_SOURCES", ddwmr_core::PoseSource::NAMES),
        ("SPEED_SOURCES", ddwmr_core::SpeedSource::NAMES),
        ("MOUNTS", ddwmr_core::Mount::NAMES),
        ("REASONS", &Reason::IDS),
    ]
}
