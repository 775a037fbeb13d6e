//! Real-time runs of the closed loop for `ddwmr.realtime.run`: conversions only; pacing,
//! pinning, overrun policy, statistics, privileges and SIGINT are `ddwmr-rt` and the core's
//! runtime. The names of the pacers and policies are exported from here (`RT_PACERS`,
//! `RT_POLICIES`) so that Python has no list of its own.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyModule, PyTuple};

use ddwmr_core::runtime::pacing::HYBRID_BELOW_PERIOD_NS;
use ddwmr_core::{ControllerKind, ExecutorConfig, Histogram, OverrunPolicy, RateGroups, SafeCause};
use ddwmr_rt::{Grant, Pacer, RtOptions, RunConfig, RunError, Status, BINS, MAX_SECONDS};

use ddwmr_core::{ConfigError as CoreError, Reason};

use crate::conversions::{real, type_err};
use crate::errors::{config_err, parse_name};
use crate::gil::detached;
use crate::simulation::Simulation;

/// Registers the real-time constants and helpers on the extension module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RT_POLICIES", PyTuple::new(py, OverrunPolicy::ALL.map(OverrunPolicy::name))?)?;
    m.add("RT_PACERS", PyTuple::new(py, Pacer::ALL.map(Pacer::name))?)?;
    m.add("RT_MAX_SECONDS", MAX_SECONDS)?;
    m.add("RT_HYBRID_BELOW_PERIOD_NS", HYBRID_BELOW_PERIOD_NS)?;
    m.add_function(wrap_pyfunction!(realtime_run, m)?)?;
    m.add_function(wrap_pyfunction!(realtime_default_pacer, m)?)?;
    Ok(())
}

/// A run error as a core error (for the attributes) and its message: a setting is the core's
/// error as it is; a CPU that cannot be pinned is `cpu` out of range, with the runner's message
/// (which lists the CPUs allowed, or the errno).
fn pin_or_config(e: &RunError) -> (CoreError, String) {
    match e {
        RunError::Config(c) => (*c, c.to_string()),
        RunError::Pin(p) => (CoreError::new("cpu", p.cpu() as f64, Reason::OutOfRange), p.to_string()),
    }
}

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
    d.set_item("p999_ns", h.p999_ns())?;
    d.set_item("max_ns", h.max_ns())?;
    d.set_item("underflow", h.underflow())?;
    d.set_item("overflow", h.overflow())?;
    d.set_item("bin_width_ns", h.bin_width_ns())?;
    d.set_item("counts", PyArray1::from_slice(py, h.bins()))?;
    let edges: Vec<u64> = (0..=BINS).map(|i| h.edge_ns(i)).collect();
    d.set_item("edges_ns", PyArray1::from_vec(py, edges))?;
    Ok(d)
}

/// The pacer used by default at `rate_hz`: "hybrid" for periods below
/// `RT_HYBRID_BELOW_PERIOD_NS`, "sleep" otherwise.
#[pyfunction]
pub(crate) fn realtime_default_pacer(rate_hz: f64) -> PyResult<&'static str> {
    let c = ExecutorConfig::from_rate_hz(rate_hz, OverrunPolicy::Skip).map_err(config_err)?;
    Ok(Pacer::default_for_period(c.period_ns).name())
}

/// Runs the closed loop of `simulation` (its configuration and scenario, from t = 0; the
/// object itself is not advanced) paced by the wall clock at `rate_hz` for `seconds`, with the
/// GIL released; returns the timing report (see `ddwmr.realtime.run`). With `stop_on_sigint`,
/// SIGINT stops the loop at the next tick and the report says `interrupted`.
#[pyfunction]
#[pyo3(signature = (simulation, rate_hz, seconds, policy="skip", catch_up_max=16, watchdog_s=0.005, latency_bin_ns=1000, compute_bin_ns=100, privileges=true, pacer=None, cpu=None, stop_on_sigint=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn realtime_run<'py>(
    py: Python<'py>,
    simulation: &Bound<'py, PyAny>,
    rate_hz: &Bound<'py, PyAny>,
    seconds: &Bound<'py, PyAny>,
    policy: &str,
    catch_up_max: i64,
    watchdog_s: f64,
    latency_bin_ns: i64,
    compute_bin_ns: i64,
    privileges: bool,
    pacer: Option<&str>,
    cpu: Option<i64>,
    stop_on_sigint: bool,
) -> PyResult<Bound<'py, PyDict>> {
    // A Simulation another thread is running is borrowed for that run: say so, rather than
    // that it is not a Simulation.
    let sim = simulation
        .cast::<Simulation>()
        .map_err(|_| type_err("simulation", "a ddwmr.Simulation", simulation))?;
    let sim = sim.try_borrow().map_err(|_| crate::simulation::in_use())?;
    let (mut cfg, scenario) = (*sim.sim.config(), *sim.sim.scenario());
    drop(sim);
    let (rate_hz, seconds) = (real(rate_hz, "rate_hz")?, real(seconds, "seconds")?);
    // `parse` also takes the spellings "catchup" and "catch_up"; an unknown name is reported
    // with the canonical ones.
    let parsed = match OverrunPolicy::parse(policy) {
        Some(p) => p,
        None => parse_name::<OverrunPolicy>(py, policy)?,
    };
    let mut rc = RunConfig::new(rate_hz, seconds, parsed).map_err(config_err)?;
    if let Some(name) = pacer {
        rc.pacer = parse_name::<Pacer>(py, name)?;
    }
    let negative =
        |param: &'static str, v: i64| config_err(CoreError::new(param, v as f64, Reason::Negative));
    rc.cpu = match cpu {
        None => None,
        Some(c) => Some(usize::try_from(c).map_err(|_| negative("cpu", c))?),
    };
    rc.stop_on_sigint = stop_on_sigint;
    rc.catch_up_max = u64::try_from(catch_up_max).map_err(|_| negative("catch_up_max", catch_up_max))?;
    let width = |name: &'static str, w: i64| {
        u64::try_from(w)
            .ok()
            .filter(|&w| w > 0)
            .ok_or_else(|| config_err(CoreError::new(name, w as f64, Reason::NotPositive)))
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
    // Both kinds of RunError (a setting, a CPU that cannot be pinned) are ConfigErrors here;
    // the message is made in the closure so that the large error value stays there.
    let report = detached(py, || ddwmr_rt::run(&rc, &mut task).map_err(|e: RunError| pin_or_config(&e)))?;
    let report = report.map_err(|(e, message)| crate::errors::config_err_with_message(e, message))?;

    let c = &report.counters;
    let d = PyDict::new(py);
    d.set_item("rate_hz", rate_hz)?;
    d.set_item("period_ns", report.period_ns)?;
    d.set_item("seconds", seconds)?;
    d.set_item("policy", report.policy.name())?;
    d.set_item("catch_up_max", report.catch_up_max)?;
    d.set_item("pacer", report.pacing.pacer.name())?;
    let margin = match (report.pacing.warmup, report.pacing.margin, report.pacing.margin_config) {
        (Some(w), Some(m), Some(mc)) => {
            let md = PyDict::new(py);
            md.set_item("final_ns", report.pacing.margin_ns)?;
            md.set_item("initial_ns", m.initial_ns)?;
            md.set_item("low_ns", m.low_ns)?;
            md.set_item("peak_ns", m.peak_ns)?;
            md.set_item("min_ns", mc.min_ns)?;
            md.set_item("max_ns", mc.max_ns)?;
            md.set_item("guard_ns", mc.guard_ns)?;
            md.set_item("sleeps", m.sleeps)?;
            md.set_item("spin_only", m.spin_only)?;
            md.set_item("late_sleeps", m.late_sleeps)?;
            md.set_item("raises", m.raises)?;
            md.set_item("lowers", m.lowers)?;
            md.set_item("max_oversleep_ns", m.max_oversleep_ns)?;
            let wd = PyDict::new(py);
            wd.set_item("sleeps", w.sleeps)?;
            wd.set_item("sleep_ns", w.sleep_ns)?;
            wd.set_item("p50_ns", w.p50_ns)?;
            wd.set_item("p999_ns", w.p999_ns)?;
            wd.set_item("max_ns", w.max_ns)?;
            wd.set_item("elapsed_s", w.elapsed_ns as f64 * 1e-9)?;
            md.set_item("warmup", wd)?;
            Some(md)
        }
        _ => None,
    };
    d.set_item("margin", margin)?;
    d.set_item("cpu", report.cpu())?;
    d.set_item("isolated", report.isolation.map(|i| i.isolated))?;
    d.set_item("nohz_full", report.isolation.and_then(|i| i.nohz_full))?;
    d.set_item("ticks_planned", report.ticks_planned)?;
    d.set_item("ticks_scheduled", c.scheduled)?;
    d.set_item("ticks_run", c.run)?;
    d.set_item("ticks_on_time", c.on_time)?;
    d.set_item("ticks_skipped", c.skipped)?;
    d.set_item("overruns", c.overruns)?;
    d.set_item("late_wakes", c.late_wakes)?;
    d.set_item("caught_up", c.caught_up)?;
    d.set_item("max_backlog", c.max_backlog)?;
    d.set_item("faults", c.faults)?;
    let (fault_tick, interrupted) = match report.status {
        Status::Completed => (None, false),
        Status::Faulted { slot } => (Some(slot), false),
        Status::Stopped { .. } => (None, true),
    };
    d.set_item("faulted", fault_tick.is_some())?;
    d.set_item("fault_tick", fault_tick)?;
    d.set_item("interrupted", interrupted)?;
    d.set_item("elapsed_s", report.elapsed_ns as f64 * 1e-9)?;
    d.set_item("achieved_rate_hz", report.achieved_rate_hz)?;
    d.set_item("latency", histogram(py, &report.times.latency)?)?;
    d.set_item("compute", histogram(py, &report.times.compute)?)?;

    let p = PyDict::new(py);
    p.set_item("mlockall", grant(report.rt.memory_lock))?;
    p.set_item("sched_fifo", grant(report.rt.sched_fifo))?;
    p.set_item("fifo_priority", report.rt.fifo_priority)?;
    p.set_item("timer_slack", grant(report.rt.timer_slack))?;
    p.set_item("rt_throttle_us", report.rt_throttle.map(|t| (t.runtime_us, t.period_us)))?;
    let budget = match report.fifo_budget {
        Some(b) => {
            let bd = PyDict::new(py);
            bd.set_item("window_ns", b.window_ns)?;
            bd.set_item("budget_ns", b.budget_ns)?;
            bd.set_item("demotions", b.demotions)?;
            bd.set_item("normal_s", b.normal_ns as f64 * 1e-9)?;
            bd.set_item("switch_failures", report.fifo_switch_failures)?;
            Some(bd)
        }
        None => None,
    };
    p.set_item("fifo_budget", budget)?;
    d.set_item("privileges", p)?;
    let warnings = PyList::empty(py);
    if let Some(w) = report.warning() {
        warnings.append(w.to_string())?;
    }
    if let Some(w) = report.budget_warning() {
        warnings.append(w.to_string())?;
    }
    if let Some(w) = report.isolation_warning() {
        warnings.append(w.to_string())?;
    }
    d.set_item("warnings", warnings)?;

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
