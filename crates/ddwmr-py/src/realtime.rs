//! Real-time runs of the closed loop for `ddwmr.realtime.run`: conversions only; pacing,
//! overrun policy, statistics and privileges are `ddwmr-rt` and the core's runtime.

use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core::runtime::executor::Status;
use ddwmr_core::{ControllerKind, Histogram, OverrunPolicy, RateGroups, SafeCause};
use ddwmr_rt::{Grant, RtOptions, RunConfig, BINS};

use crate::{config_err, type_name, ConfigError, Simulation};

fn grant(g: Grant) -> String {
    g.to_string()
}

fn histogram<'py>(py: Python<'py>, h: &Histogram<BINS>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("count", h.count())?;
    d.set_item("min_ns", h.min_ns())?;
    d.set_item("mean_ns", h.mean_ns())?;
    d.set_item("p50_ns", h.p50_ns())?;
    d.set_item("p99_ns", h.p99_ns())?;
    d.set_item("max_ns", h.max_ns())?;
    d.set_item("underflow", h.underflow())?;
    d.set_item("overflow", h.overflow())?;
    d.set_item("bin_width_ns", h.bin_width_ns())?;
    d.set_item("counts", PyArray1::from_slice(py, h.bins()))?;
    let edges: Vec<u64> = (0..=BINS).map(|i| h.edge_ns(i)).collect();
    d.set_item("edges_ns", PyArray1::from_vec(py, edges))?;
    Ok(d)
}

/// Runs the closed loop of `simulation` (its configuration and scenario, from t = 0; the
/// object itself is not advanced) paced by the wall clock at `rate_hz` for `seconds`, with the
/// GIL released; returns the timing report (see `ddwmr.realtime.run`).
#[pyfunction]
#[pyo3(signature = (simulation, rate_hz, seconds, policy="skip", catch_up_max=16, watchdog_s=0.005, latency_bin_ns=1000, compute_bin_ns=100, privileges=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn realtime_run<'py>(
    py: Python<'py>,
    simulation: &Bound<'py, PyAny>,
    rate_hz: f64,
    seconds: f64,
    policy: &str,
    catch_up_max: i64,
    watchdog_s: f64,
    latency_bin_ns: i64,
    compute_bin_ns: i64,
    privileges: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sim: PyRef<'_, Simulation> = simulation.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "simulation must be a ddwmr.Simulation, got {}",
            type_name(&Some(simulation.clone()))
        ))
    })?;
    let (mut cfg, scenario) = (*sim.sim.config(), *sim.sim.scenario());
    drop(sim);
    let parsed = OverrunPolicy::parse(policy).ok_or_else(|| {
        ConfigError::new_err(format!("policy = {policy:?}: must be \"skip\", \"catch-up\" or \"fault\""))
    })?;
    let mut rc = RunConfig::new(rate_hz, seconds, parsed).map_err(config_err)?;
    rc.catch_up_max = u64::try_from(catch_up_max)
        .map_err(|_| ConfigError::new_err(format!("catch_up_max = {catch_up_max}: must not be negative")))?;
    let width = |name: &str, w: i64| {
        u64::try_from(w)
            .ok()
            .filter(|&w| w > 0)
            .ok_or_else(|| ConfigError::new_err(format!("{name} = {w}: must be a positive number of ns")))
    };
    rc.latency_bin_ns = width("latency_bin_ns", latency_bin_ns)?;
    rc.compute_bin_ns = width("compute_bin_ns", compute_bin_ns)?;
    if !privileges {
        rc.rt = RtOptions::none();
    }
    if cfg.controller.rate_hz != rate_hz {
        // Same loop at another base rate: level rates keep their values in Hz.
        let base = cfg.controller.rate_hz;
        let d = cfg.controller.rates.divisor;
        if d != [1; 3] {
            let level_hz = [base / f64::from(d[0]), base / f64::from(d[1]), base / f64::from(d[2])];
            cfg.controller.rates = RateGroups::from_hz(rate_hz, level_hz).map_err(config_err)?;
        }
        cfg.controller.rate_hz = rate_hz;
    }
    let mut task = ddwmr_rt::simulated_loop(&cfg, &scenario, watchdog_s).map_err(config_err)?;
    let report = py.detach(|| ddwmr_rt::run(&rc, &mut task)).map_err(config_err)?;

    let c = &report.counters;
    let d = PyDict::new(py);
    d.set_item("rate_hz", rate_hz)?;
    d.set_item("period_ns", report.period_ns)?;
    d.set_item("seconds", seconds)?;
    d.set_item("policy", report.policy.name())?;
    d.set_item("catch_up_max", report.catch_up_max)?;
    d.set_item("ticks_planned", report.ticks_planned)?;
    d.set_item("ticks_scheduled", c.scheduled)?;
    d.set_item("ticks_run", c.run)?;
    d.set_item("ticks_skipped", c.skipped)?;
    d.set_item("overruns", c.overruns)?;
    d.set_item("late_wakes", c.late_wakes)?;
    d.set_item("caught_up", c.caught_up)?;
    d.set_item("max_backlog", c.max_backlog)?;
    d.set_item("faults", c.faults)?;
    let fault_tick = match report.status {
        Status::Completed => None,
        Status::Faulted { slot } => Some(slot),
    };
    d.set_item("faulted", fault_tick.is_some())?;
    d.set_item("fault_tick", fault_tick)?;
    d.set_item("elapsed_s", report.elapsed_ns as f64 * 1e-9)?;
    d.set_item("achieved_rate_hz", report.achieved_rate_hz)?;
    d.set_item("latency", histogram(py, &report.times.latency)?)?;
    d.set_item("compute", histogram(py, &report.times.compute)?)?;

    let p = PyDict::new(py);
    p.set_item("mlockall", grant(report.rt.memory_lock))?;
    p.set_item("sched_fifo", grant(report.rt.sched_fifo))?;
    p.set_item("fifo_priority", report.rt.fifo_priority)?;
    p.set_item("timer_slack", grant(report.rt.timer_slack))?;
    d.set_item("privileges", p)?;
    d.set_item("warning", report.warning().map(|w| w.to_string()))?;

    let l = PyDict::new(py);
    let last = task.last();
    let kind = match cfg.controller.kind {
        ControllerKind::Switched => "switched",
        ControllerKind::Average => "average",
    };
    l.set_item("controller", kind)?;
    l.set_item("sim_ticks", task.io().tick())?;
    l.set_item("sim_time_s", task.io().time())?;
    let (dx, dy) = (last.pose_ref.x - last.measurement.pose.x, last.pose_ref.y - last.measurement.pose.y);
    l.set_item("pos_err_end_m", dx.hypot(dy))?;
    l.set_item("controller_faults", task.controller().fault_count())?;
    l.set_item("watchdog_trips", task.watchdog().trips())?;
    l.set_item("held_ticks", task.held())?;
    let cause = task.safe_cause().map(|c| match c {
        SafeCause::Watchdog => "watchdog",
        SafeCause::Controller => "controller",
        SafeCause::External => "fault-policy",
    });
    l.set_item("safe_cause", cause)?;
    d.set_item("loop", l)?;
    Ok(d)
}
