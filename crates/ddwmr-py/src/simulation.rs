//! The closed loop (`ddwmr.Simulation`) and its records, and the decimation of traces.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core as core_;
use ddwmr_core::{ControllerKind, MetricsAccumulator, RateGroups, Reason, RecordHash, SimConfig};

use crate::conversions::{
    array_error, average_from, params_from, plant_model, pose_from, scenario_from, switched_from,
};
use crate::errors::{config_err, parse_name};
use crate::gil::detached;
use crate::metrics::metrics_dict;

/// Number of closed-loop trace signals.
const N: usize = core_::Record::SIGNALS.len();

/// Names of the closed-loop trace signals, in [`values`] order.
pub(crate) const SIGNALS: [&str; N] = core_::Record::SIGNALS;

fn values(r: &core_::Record) -> [f64; N] {
    r.values()
}

/// The signals of one closed-loop tick (t_k, the state sampled then, and the u_k chosen).
#[pyclass(frozen, module = "ddwmr._ddwmr")]
pub(crate) struct Record {
    r: core_::Record,
}

macro_rules! getters {
    ($($name:ident => |$r:ident| $e:expr;)*) => {
        #[pymethods]
        impl Record {
            $(#[getter] fn $name(&self) -> f64 { let $r = &self.r; $e })*
            #[getter] fn tick(&self) -> u64 { self.r.tick }
            #[getter] fn fault(&self) -> bool { self.r.fault }
            #[getter] fn saturation(&self) -> u8 { self.r.saturation }
            /// Switched: reference currents i*; average: duties u_av.
            #[getter] fn low(&self) -> (f64, f64) { (self.r.low[0], self.r.low[1]) }
            /// All signals as a dict of floats.
            fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                let d = PyDict::new(py);
                for (k, v) in SIGNALS.iter().zip(values(&self.r)) {
                    d.set_item(k, v)?;
                }
                Ok(d)
            }
            fn __repr__(&self) -> String {
                let r = &self.r;
                format!("Record(tick={}, t={}, x={}, y={}, phi={}, u_r={}, u_l={}, fault={})",
                    r.tick, r.t, r.pose.x, r.pose.y, r.pose.phi, r.u[0], r.u[1],
                    if r.fault { "True" } else { "False" })
            }
        }
    };
}

getters! {
    t => |r| r.t; x => |r| r.pose.x; y => |r| r.pose.y; phi => |r| r.pose.phi;
    x_ref => |r| r.pose_ref.x; y_ref => |r| r.pose_ref.y; phi_ref => |r| r.pose_ref.phi;
    e1 => |r| r.e[0]; e2 => |r| r.e[1]; e3 => |r| r.e[2];
    omega_r => |r| r.omega[0]; omega_l => |r| r.omega[1];
    omega_r_ref => |r| r.omega_ref[0]; omega_l_ref => |r| r.omega_ref[1];
    v_r => |r| r.v[0]; v_l => |r| r.v[1]; v_r_ref => |r| r.v_ref[0]; v_l_ref => |r| r.v_ref[1];
    i_r => |r| r.i[0]; i_l => |r| r.i[1]; ia_r => |r| r.ia[0]; ia_l => |r| r.ia[1];
    u_r => |r| r.u[0]; u_l => |r| r.u[1];
    x_meas => |r| r.seen().pose.x; y_meas => |r| r.seen().pose.y;
    phi_meas => |r| r.seen().pose.phi;
    omega_r_meas => |r| r.seen().omega[0]; omega_l_meas => |r| r.seen().omega[1];
    v_r_meas => |r| r.seen().v[0]; v_l_meas => |r| r.seen().v[1];
    i_r_meas => |r| r.seen().i[0]; i_l_meas => |r| r.seen().i[1];
}

pub(crate) fn to_dict<'py>(
    py: Python<'py>,
    names: &[&str],
    cols: Vec<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in names.iter().zip(cols) {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// The closed loop (see `ddwmr.Simulation` for the documented Python signature).
#[pyclass(module = "ddwmr._ddwmr", subclass)]
pub(crate) struct Simulation {
    pub(crate) sim: core_::Simulation,
    acc: MetricsAccumulator,
    metrics_from: f64,
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (controller, scenario, params, gains, plant, rate_hz, initial_pose, truth=None, td=None, omega_ref_dot="dirty", rates_hz=None, metrics_from=2.0, power_stage=None, sensors=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        controller: &str,
        scenario: &Bound<'_, PyAny>,
        params: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        plant: &str,
        rate_hz: f64,
        initial_pose: &Bound<'_, PyAny>,
        truth: Option<&Bound<'_, PyAny>>,
        td: Option<f64>,
        omega_ref_dot: &str,
        rates_hz: Option<(f64, f64, f64)>,
        metrics_from: f64,
        power_stage: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        seed: u64,
    ) -> PyResult<Self> {
        let py = scenario.py();
        let mut sc_cfg = SimConfig::default();
        let c = &mut sc_cfg.controller;
        c.kind = parse_name(py, controller)?;
        c.nominal = params_from(params)?;
        match c.kind {
            ControllerKind::Switched => c.switched = switched_from(gains)?,
            ControllerKind::Average => c.average = average_from(gains)?,
        }
        c.rate_hz = rate_hz;
        if let Some(td) = td {
            c.derivatives.td = td;
        }
        c.derivatives.omega_ref_dot = parse_name(py, omega_ref_dot)?;
        if let Some((h, m, l)) = rates_hz {
            c.rates = RateGroups::from_hz(rate_hz, [h, m, l]).map_err(config_err)?;
        }
        sc_cfg.truth = match truth {
            Some(t) if !t.is_none() => params_from(t)?,
            _ => sc_cfg.controller.nominal,
        };
        sc_cfg.plant = plant_model(py, plant)?;
        sc_cfg.power_stage = crate::power_stage::optional(power_stage)?;
        sc_cfg.sensors = crate::sensors::optional(sensors)?;
        sc_cfg.seed = seed;
        sc_cfg.initial_pose = pose_from("initial_pose", initial_pose)?;
        let sc = scenario_from(scenario)?;
        let sim = core_::Simulation::new(sc_cfg, &sc).map_err(config_err)?;
        Ok(Self { sim, acc: MetricsAccumulator::new(metrics_from), metrics_from })
    }

    /// One tick; returns its Record.
    fn step(&mut self) -> Record {
        let r = self.sim.step();
        self.acc.push_record(&r);
        Record { r }
    }

    /// Runs `steps` ticks (or `seconds`, or to the end of the trajectory) with the GIL released,
    /// keeping every `decimate`-th record; `duty_r`/`duty_l` are the mean u over each kept
    /// record's window of `decimate` ticks.
    #[pyo3(signature = (seconds=None, steps=None, decimate=1))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        seconds: Option<f64>,
        steps: Option<i64>,
        decimate: i64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.steps_for(seconds, steps)?;
        let dec = positive_decimation(decimate)?;
        let kept = n.div_ceil(dec) as usize;
        // Reserve up front, fallibly: an absurd `seconds` becomes a MemoryError, not an abort.
        let mut cols = columns(SIGNALS.len() + 2, kept)?;
        let Self { sim, acc, .. } = self;
        let cols = detached(py, move || {
            let mut window = Decimator::new(dec);
            for k in 0..n {
                let r = sim.step();
                acc.push_record(&r);
                if window.opens() {
                    for (c, v) in cols.iter_mut().zip(values(&r)) {
                        c.push(v);
                    }
                }
                if let Some(duty) = window.close(r.u, k + 1 == n) {
                    cols[N].push(duty[0]);
                    cols[N + 1].push(duty[1]);
                }
            }
            cols
        })?;
        let mut names: Vec<&str> = SIGNALS.to_vec();
        names.extend(["duty_r", "duty_l"]);
        to_dict(py, &names, cols)
    }

    /// docs/model.md §7 metrics over everything stepped since construction or reset.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        metrics_dict(py, &self.acc.finish())
    }

    /// Back to t = 0 (metrics restart too).
    fn reset(&mut self) {
        self.sim.reset();
        self.acc = MetricsAccumulator::new(self.metrics_from);
    }

    /// Next tick to run.
    #[getter]
    fn tick(&self) -> u64 {
        self.sim.tick()
    }

    /// Time of the next tick, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Base step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.sim.dt()
    }

    /// Times the safe state was entered.
    #[getter]
    fn fault_count(&self) -> u32 {
        self.sim.controller().fault_count()
    }

    /// The diode stage's counters since construction or reset, {name: (right, left)}; None for
    /// a synchronous stage.
    fn power_stage_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        crate::power_stage::stats_dict(py, self.sim.plant().power_stage_stats())
    }
}

impl Simulation {
    fn steps_for(&self, seconds: Option<f64>, steps: Option<i64>) -> PyResult<u64> {
        steps_for(self.sim.time(), self.sim.scenario().trajectory.duration(), self.sim.dt(), seconds, steps)
    }
}

/// Decimation with duty means, the one implementation behind `Simulation.run(decimate=…)` and
/// [`decimate`]: windows of `every` samples, each represented by its first sample, plus the mean
/// switch state u of each side over the window (`duty_r`, `duty_l`; the last window may be
/// shorter). No division per sample.
struct Decimator {
    every: u64,
    count: u64,
    sum: [f64; 2],
}

impl Decimator {
    fn new(every: u64) -> Self {
        Self { every, count: 0, sum: [0.0; 2] }
    }

    /// Whether the next sample opens a window (and is kept).
    fn opens(&self) -> bool {
        self.count == 0
    }

    /// Adds the sample's switch states; returns the window's duty means when this sample closes
    /// it (the window is full, or `last`).
    fn close(&mut self, u: [f64; 2], last: bool) -> Option<[f64; 2]> {
        self.sum[0] += u[0];
        self.sum[1] += u[1];
        self.count += 1;
        if self.count == self.every || last {
            let n = self.count as f64;
            let duty = [self.sum[0] / n, self.sum[1] / n];
            (self.sum, self.count) = ([0.0; 2], 0);
            Some(duty)
        } else {
            None
        }
    }
}

fn positive_decimation(every: i64) -> PyResult<u64> {
    match u64::try_from(every) {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(config_err(core_::ConfigError::new("decimate", every as f64, Reason::NotPositive))),
    }
}

/// A full-rate trace (signal name → equal-length 1-D float64 array, with `u_r` and `u_l`)
/// decimated exactly as `Simulation.run(decimate=every)` decimates while stepping: every
/// `every`-th sample of each signal and the window means `duty_r`, `duty_l` (replacing any in
/// the input).
#[pyfunction]
pub(crate) fn decimate<'py>(
    py: Python<'py>,
    trace: &Bound<'py, PyDict>,
    every: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let every = positive_decimation(every)?;
    let mut names = Vec::with_capacity(trace.len());
    let mut arrays = Vec::with_capacity(trace.len());
    for (k, v) in trace.iter() {
        let name: String = k.extract()?;
        if name == "duty_r" || name == "duty_l" {
            continue;
        }
        let arr: PyReadonlyArray1<'py, f64> = v.extract().map_err(|_| array_error(&v, 1))?;
        names.push(name);
        arrays.push(arr);
    }
    let data: Vec<&[f64]> = arrays
        .iter()
        .map(|a| a.as_slice().map_err(|_| PyValueError::new_err("arrays must be contiguous")))
        .collect::<PyResult<_>>()?;
    let len = data.first().map_or(0, |d| d.len());
    if data.iter().any(|d| d.len() != len) {
        return Err(PyValueError::new_err("arrays must have equal lengths"));
    }
    let column = |side: &str| {
        names
            .iter()
            .position(|n| n == side)
            .ok_or_else(|| PyKeyError::new_err(format!("trace lacks {side:?}")))
    };
    let (ur, ul) = (column("u_r")?, column("u_l")?);
    let mut cols = columns(names.len() + 2, (len as u64).div_ceil(every) as usize)?;
    let mut window = Decimator::new(every);
    for k in 0..len {
        if window.opens() {
            for (c, d) in cols.iter_mut().zip(&data) {
                c.push(d[k]);
            }
        }
        if let Some(duty) = window.close([data[ur][k], data[ul][k]], k + 1 == len) {
            cols[names.len()].push(duty[0]);
            cols[names.len() + 1].push(duty[1]);
        }
    }
    let mut keys: Vec<&str> = names.iter().map(String::as_str).collect();
    keys.extend(["duty_r", "duty_l"]);
    to_dict(py, &keys, cols)
}

/// `n` empty columns with room for `len` values each, or a MemoryError naming the size.
pub(crate) fn columns(n: usize, len: usize) -> PyResult<Vec<Vec<f64>>> {
    (0..n)
        .map(|_| {
            let mut c = Vec::new();
            c.try_reserve_exact(len).map(|_| c).map_err(|_| {
                PyMemoryError::new_err(format!(
                    "a trace of {len} samples x {n} signals does not fit in memory"
                ))
            })
        })
        .collect()
}

/// Ticks to run: `steps`, or `seconds`, or (closed loop) to `end` from `now`.
pub(crate) fn steps_for(
    now: f64,
    end: f64,
    dt: f64,
    seconds: Option<f64>,
    steps: Option<i64>,
) -> PyResult<u64> {
    match (seconds, steps) {
        (Some(_), Some(_)) => Err(PyValueError::new_err("give seconds or steps, not both")),
        (None, Some(n)) if n >= 0 => Ok(n as u64),
        (None, Some(n)) => Err(config_err(core_::ConfigError::new("steps", n as f64, Reason::Negative))),
        (Some(s), None) if s.is_finite() && s >= 0.0 => Ok(core_::scenario::tick_at(s, 1.0 / dt)),
        (Some(s), None) => {
            let why = if s.is_finite() { Reason::Negative } else { Reason::NotFinite };
            Err(config_err(core_::ConfigError::new("seconds", s, why)))
        }
        (None, None) => Ok(core_::scenario::tick_at((end - now).max(0.0), 1.0 / dt)),
    }
}

/// Steps `simulation` `ticks` times (from where it is, with the GIL released) and returns the
/// core's `RecordHash` of those ticks' records as an unsigned 64-bit integer, for the golden-hash
/// checks (`tests/test_record_hashes.py`): the wheel must compute every field of every tick with
/// the bits the host, the C API and the firmware compute. The ticks count as ordinary steps: the
/// simulation advances and its metrics accumulate.
#[pyfunction]
pub(crate) fn record_hash(
    py: Python<'_>,
    mut simulation: PyRefMut<'_, Simulation>,
    ticks: u64,
) -> PyResult<u64> {
    let Simulation { sim, acc, .. } = &mut *simulation;
    detached(py, || {
        let mut h = RecordHash::new();
        for _ in 0..ticks {
            let r = sim.step();
            acc.push_record(&r);
            h.push(&r);
        }
        h.finish()
    })
}
