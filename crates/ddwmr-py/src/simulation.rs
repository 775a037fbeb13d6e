//! The closed loop (`ddwmr.Simulation`) and its records, and the decimation of traces.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyKeyError, PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use ddwmr_core as core_;
use ddwmr_core::trace::{self, Selection};
use ddwmr_core::{
    ControllerKind, MetricsAccumulator, Named, RateGroups, Reason, RecordHash, Scalar, SimConfig,
};

use crate::conversions::{
    array_error, average_from, count, params_from, plant_model, pose_from, real, real_opt, reals,
    scenario_from, switched_from, type_err,
};
use crate::errors::{config_err, config_err_for, config_err_with_message, parse_name};
use crate::gil::detached_slices;
use crate::metrics::metrics_dict;

/// Names of the closed-loop record's float signals, in [`values`] order.
pub(crate) const SIGNALS: [&str; core_::Record::SIGNALS.len()] = core_::Record::SIGNALS;

fn values(r: &core_::Record) -> [f64; core_::Record::SIGNALS.len()] {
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

/// Default ticks per chunk of [`Simulation::iter_run`]: 1 s at 50 kHz.
const CHUNK_STEPS: u64 = 50_000;

/// The closed loop (see `ddwmr.Simulation` for the documented Python signature).
#[pyclass(module = "ddwmr._ddwmr", subclass)]
pub(crate) struct Simulation {
    pub(crate) sim: core_::AnySimulation,
    acc: MetricsAccumulator,
    metrics_from: f64,
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (controller, scenario, params, gains, plant, rate_hz, initial_pose, truth=None, td=None, omega_ref_dot="dirty", rates_hz=None, metrics_from=None, power_stage=None, sensors=None, seed=0, precision="f64"))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        controller: &str,
        scenario: &Bound<'_, PyAny>,
        params: &Bound<'_, PyAny>,
        gains: &Bound<'_, PyAny>,
        plant: &str,
        rate_hz: &Bound<'_, PyAny>,
        initial_pose: &Bound<'_, PyAny>,
        truth: Option<&Bound<'_, PyAny>>,
        td: Option<&Bound<'_, PyAny>>,
        omega_ref_dot: &str,
        rates_hz: Option<&Bound<'_, PyAny>>,
        metrics_from: Option<&Bound<'_, PyAny>>,
        power_stage: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        seed: u64,
        precision: &str,
    ) -> PyResult<Self> {
        let py = scenario.py();
        let scalar: Scalar = parse_name(py, precision)?;
        let rate_hz = real(rate_hz, "rate_hz")?;
        let mut sc_cfg = SimConfig::default();
        let c = &mut sc_cfg.controller;
        c.kind = parse_name(py, controller)?;
        c.nominal = params_from(params, "params")?;
        match c.kind {
            ControllerKind::Switched => c.switched = switched_from(gains)?,
            ControllerKind::Average => c.average = average_from(gains)?,
        }
        c.rate_hz = rate_hz;
        if let Some(td) = real_opt(td, "td")? {
            c.derivatives.td = td;
        }
        c.derivatives.omega_ref_dot = parse_name(py, omega_ref_dot)?;
        if let Some(r) = rates_hz.filter(|r| !r.is_none()) {
            let [h, m, l] = reals(r, "rates_hz", ["rates.high_hz", "rates.medium_hz", "rates.low_hz"], None)?;
            c.rates = RateGroups::from_hz(rate_hz, [h, m, l]).map_err(config_err)?;
        }
        sc_cfg.truth = match truth {
            Some(t) if !t.is_none() => params_from(t, "truth")?,
            _ => sc_cfg.controller.nominal,
        };
        sc_cfg.plant = plant_model(py, plant)?;
        sc_cfg.power_stage = crate::power_stage::optional(power_stage)?;
        sc_cfg.sensors = crate::sensors::optional(sensors)?;
        sc_cfg.seed = seed;
        sc_cfg.initial_pose = pose_from(initial_pose)?;
        let metrics_from = real_opt(metrics_from, "metrics_from")?.unwrap_or(2.0);
        let acc = MetricsAccumulator::window(metrics_from).map_err(config_err)?;
        let sc = scenario_from(scenario)?;
        let sim = core_::AnySimulation::new(sc_cfg, &sc, scalar).map_err(config_err)?;
        Ok(Self { sim, acc, metrics_from })
    }

    /// One tick; returns its Record.
    fn step(&mut self) -> Record {
        let r = self.sim.step();
        self.acc.push_record(&r);
        Record { r }
    }

    /// Runs `steps` ticks (or `seconds`, or to the end of the trajectory) with the GIL released,
    /// keeping every `decimate`-th record's `signals` (default: all of `TRACE_SIGNALS`);
    /// `duty_r`/`duty_l` are the mean u over each kept record's window of `decimate` ticks.
    /// Ctrl-C stops it between two ticks (KeyboardInterrupt; the simulation stays at the tick
    /// reached, its trace is dropped).
    #[pyo3(signature = (seconds=None, steps=None, decimate=None, signals=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        seconds: Option<&Bound<'py, PyAny>>,
        steps: Option<&Bound<'py, PyAny>>,
        decimate: Option<&Bound<'py, PyAny>>,
        signals: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.steps_for(seconds, steps)?;
        let every = decimation(decimate)?;
        let sel = selection(signals)?;
        self.run_steps(py, n, every, &sel).map_err(|(e, _)| e)
    }

    /// The same run as `run`, in chunks: an iterator of traces of `chunk_steps` ticks each
    /// (rounded up to a multiple of `decimate`; the last may be shorter), so that memory holds
    /// one chunk at a time. Each chunk is stepped when it is asked for.
    #[pyo3(signature = (seconds=None, steps=None, chunk_steps=None, signals=None, decimate=None))]
    fn iter_run(
        slf: &Bound<'_, Self>,
        seconds: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
        chunk_steps: Option<&Bound<'_, PyAny>>,
        signals: Option<&Bound<'_, PyAny>>,
        decimate: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<TraceChunks> {
        let total = slf.try_borrow().map_err(|_| in_use())?.steps_for(seconds, steps)?;
        let every = decimation(decimate)?;
        let chunk = match chunk_steps {
            Some(c) if !c.is_none() => count(c, "chunk_steps", core_::scenario::MAX_TICKS)?,
            _ => CHUNK_STEPS,
        };
        if chunk == 0 {
            return Err(config_err(core_::ConfigError::new("chunk_steps", 0.0, Reason::NotPositive)));
        }
        let chunk = chunk.div_ceil(every).saturating_mul(every);
        Ok(TraceChunks {
            sim: slf.clone().into_any().cast_into::<Self>()?.unbind(),
            remaining: total,
            chunk,
            every,
            sel: selection(signals)?,
        })
    }

    /// docs/model.md §7 metrics over everything stepped since construction or reset; the
    /// windowed ones are NaN while no sample is in the window.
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
        self.sim.fault_count()
    }

    /// The controller's scalar: "f64" or "f32".
    #[getter]
    fn precision(&self) -> &'static str {
        self.sim.precision().name()
    }

    /// The tick at which the safe state latched since construction or reset, or None.
    #[getter]
    fn fault_tick(&self) -> Option<u64> {
        self.sim.fault_tick()
    }

    /// The time of that tick (tick·dt), s, or None.
    #[getter]
    fn fault_time(&self) -> Option<f64> {
        self.sim.fault_tick().map(|k| k as f64 * self.sim.dt())
    }

    /// The diode stage's counters since construction or reset, {name: (right, left)}; None for
    /// a synchronous stage.
    fn power_stage_stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        crate::power_stage::stats_dict(py, self.sim.plant().power_stage_stats())
    }
}

impl Simulation {
    fn steps_for(
        &self,
        seconds: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<u64> {
        let seconds = real_opt(seconds, "seconds")?;
        let steps = match steps {
            Some(s) if !s.is_none() => Some(count(s, "steps", core_::scenario::MAX_TICKS)?),
            _ => None,
        };
        steps_for(self.sim.time(), self.sim.scenario().trajectory.duration(), self.sim.dt(), seconds, steps)
    }

    /// `n` ticks keeping every `every`-th record's `sel` columns, with the GIL released and
    /// Ctrl-C checked between slices; on an interruption the error and the ticks done.
    fn run_steps<'py>(
        &mut self,
        py: Python<'py>,
        n: u64,
        every: u64,
        sel: &Selection,
    ) -> Result<Bound<'py, PyDict>, (PyErr, u64)> {
        let mut rec = Recorder::new(sel, every, n).map_err(|e| (e, 0))?;
        let Self { sim, acc, .. } = self;
        let mut k = 0;
        detached_slices(py, n, |m| {
            for _ in 0..m {
                let r = sim.step();
                acc.push_record(&r);
                k += 1;
                rec.push(&r, k == n);
            }
        })?;
        rec.into_dict(py).map_err(|e| (e, n))
    }
}

/// The iterator of [`Simulation::iter_run`]: steps its simulation one chunk per `next`.
#[pyclass(module = "ddwmr._ddwmr")]
pub(crate) struct TraceChunks {
    sim: Py<Simulation>,
    remaining: u64,
    chunk: u64,
    every: u64,
    sel: Selection,
}

#[pymethods]
impl TraceChunks {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        if self.remaining == 0 {
            return Ok(None);
        }
        let n = self.chunk.min(self.remaining);
        let sim = self.sim.bind(py);
        let mut sim = sim.try_borrow_mut().map_err(|_| in_use())?;
        match sim.run_steps(py, n, self.every, &self.sel) {
            Ok(d) => {
                self.remaining -= n;
                Ok(Some(d))
            }
            Err((e, done)) => {
                self.remaining -= done;
                Err(e)
            }
        }
    }

    /// Ticks still to run.
    #[getter]
    fn remaining(&self) -> u64 {
        self.remaining
    }
}

/// The error for a simulation borrowed elsewhere: another thread is running it.
pub(crate) fn in_use() -> PyErr {
    PyRuntimeError::new_err(
        "the simulation is in use: another thread is running it (its run releases the GIL); \
         wait for that run to return",
    )
}

/// `decimate` (default 1): a count of at least 1.
fn decimation(obj: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
    let every = match obj {
        Some(d) if !d.is_none() => count(d, "decimate", core_::scenario::MAX_TICKS)?,
        _ => 1,
    };
    if every == 0 {
        return Err(config_err(core_::ConfigError::new("decimate", 0.0, Reason::NotPositive)));
    }
    Ok(every)
}

/// `signals`: None for every column, else names of [`trace::COLUMNS`], each once.
fn selection(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Selection> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Selection::all());
    };
    if obj.is_instance_of::<PyString>() {
        return Err(type_err("signals", "a sequence of names (a list of str)", obj));
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .try_iter()
        .map_err(|_| type_err("signals", "a sequence of names (a list of str)", obj))?
        .collect::<PyResult<_>>()?;
    let mut names = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        names.push(
            item.extract::<String>().map_err(|_| type_err(&format!("signals[{i}]"), "a string", item))?,
        );
    }
    Selection::of(names.iter().map(String::as_str)).map_err(|e| match e.index {
        Some(i) => config_err_for(e, &items[i]),
        None => config_err(e),
    })
}

/// What a run keeps: the chosen record columns of the first record of each window of `every`
/// ticks, and (if chosen) the window means of u. Reserved up front, fallibly.
struct Recorder {
    /// (column in `cols`, index into the record's columns).
    record: Vec<(usize, usize)>,
    /// (column in `cols`, side) of `duty_r` / `duty_l`.
    duty: Vec<(usize, usize)>,
    names: Vec<&'static str>,
    cols: Vec<Vec<f64>>,
    window: Decimator,
}

impl Recorder {
    fn new(sel: &Selection, every: u64, steps: u64) -> PyResult<Self> {
        let kept = steps.div_ceil(every);
        let names: Vec<&'static str> = sel.names().collect();
        let cols = columns(names.len(), kept)?;
        let (mut record, mut duty) = (Vec::new(), Vec::new());
        for (c, &k) in sel.columns().iter().enumerate() {
            if k >= trace::DUTY {
                duty.push((c, k - trace::DUTY));
            } else {
                record.push((c, k));
            }
        }
        Ok(Self { record, duty, names, cols, window: Decimator::new(every) })
    }

    #[inline]
    fn push(&mut self, r: &core_::Record, last: bool) {
        if self.window.opens() {
            let values = trace::record_columns(r);
            for &(c, k) in &self.record {
                self.cols[c].push(values[k]);
            }
        }
        if let Some(duty) = self.window.close(r.u, last) {
            for &(c, side) in &self.duty {
                self.cols[c].push(duty[side]);
            }
        }
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        to_dict(py, &self.names, self.cols)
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

    /// The open window's duty means, closing it as it is (`None` when no window is open).
    fn flush(&mut self) -> Option<[f64; 2]> {
        if self.count == 0 {
            return None;
        }
        let n = self.count as f64;
        let duty = [self.sum[0] / n, self.sum[1] / n];
        (self.sum, self.count) = ([0.0; 2], 0);
        Some(duty)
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

/// A full-rate trace (signal name → equal-length 1-D float64 array, with `u_r` and `u_l`)
/// decimated exactly as `Simulation.run(decimate=every)` decimates while stepping: every
/// `every`-th sample of each signal and the window means `duty_r`, `duty_l` (replacing any in
/// the input).
#[pyfunction]
pub(crate) fn decimate<'py>(
    py: Python<'py>,
    trace: &Bound<'py, PyDict>,
    every: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut stream = Stream::new(decimation(Some(every))?);
    let mut cols = stream.feed(trace)?;
    for (c, tail) in cols.iter_mut().zip(stream.finish()) {
        c.extend(tail);
    }
    stream.to_dict(py, cols)
}

/// [`decimate`] for a trace that arrives in chunks (`ddwmr.experiment` streams long runs):
/// windows of `every` samples run on across chunks. `feed(chunk)` returns the windows the chunk
/// completes, `finish()` the last, shorter one (if open); together exactly `decimate` of the
/// whole trace. Every chunk must have the first chunk's signals.
#[pyclass(module = "ddwmr._ddwmr")]
pub(crate) struct TraceDecimator {
    stream: Stream,
}

#[pymethods]
impl TraceDecimator {
    #[new]
    fn new(every: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self { stream: Stream::new(decimation(Some(every))?) })
    }

    /// The windows `chunk` completes (first sample of each, and `duty_r`, `duty_l`).
    fn feed<'py>(&mut self, py: Python<'py>, chunk: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
        let cols = self.stream.feed(chunk)?;
        self.stream.to_dict(py, cols)
    }

    /// The open window, closed as it is (empty when none is open); then starts afresh.
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cols = self.stream.finish();
        let d = self.stream.to_dict(py, cols);
        self.stream = Stream::new(self.stream.every);
        d
    }
}

/// The state of a decimation that runs on across chunks: the signals' names (fixed by the first
/// chunk), the open window's first sample and the window sums.
struct Stream {
    every: u64,
    names: Option<Vec<String>>,
    pending: Vec<f64>,
    window: Decimator,
}

impl Stream {
    fn new(every: u64) -> Self {
        Self { every, names: None, pending: Vec::new(), window: Decimator::new(every) }
    }

    /// Decimates `trace` on from where the last chunk left off; returns the completed windows'
    /// columns (the signals', then duty_r, duty_l).
    fn feed(&mut self, trace: &Bound<'_, PyDict>) -> PyResult<Vec<Vec<f64>>> {
        let mut names = Vec::with_capacity(trace.len());
        let mut arrays = Vec::with_capacity(trace.len());
        for (k, v) in trace.iter() {
            let name: String = k.extract()?;
            if name == "duty_r" || name == "duty_l" {
                continue;
            }
            let arr: PyReadonlyArray1<'_, f64> = v.extract().map_err(|_| array_error(&v, 1))?;
            names.push(name);
            arrays.push(arr);
        }
        match &self.names {
            Some(first) if *first != names => {
                return Err(PyValueError::new_err(format!(
                    "a chunk must have the first chunk's signals {first:?}, got {names:?}"
                )))
            }
            Some(_) => {}
            None => {
                self.pending = vec![0.0; names.len()];
                self.names = Some(names.clone());
            }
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
        let windows = (self.window.count + len as u64) / self.every;
        let mut cols = columns(names.len() + 2, windows)?;
        for k in 0..len {
            if self.window.opens() {
                for (p, d) in self.pending.iter_mut().zip(&data) {
                    *p = d[k];
                }
            }
            if let Some(duty) = self.window.close([data[ur][k], data[ul][k]], false) {
                for (c, &p) in cols.iter_mut().zip(&self.pending) {
                    c.push(p);
                }
                cols[names.len()].push(duty[0]);
                cols[names.len() + 1].push(duty[1]);
            }
        }
        Ok(cols)
    }

    /// The open window's columns (one sample each), or empty ones.
    fn finish(&mut self) -> Vec<Vec<f64>> {
        let n = self.pending.len();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); n + 2];
        if let Some(duty) = self.window.flush() {
            for (c, &p) in cols.iter_mut().zip(&self.pending) {
                c.push(p);
            }
            cols[n].push(duty[0]);
            cols[n + 1].push(duty[1]);
        }
        cols
    }

    fn to_dict<'py>(&self, py: Python<'py>, cols: Vec<Vec<f64>>) -> PyResult<Bound<'py, PyDict>> {
        let mut keys: Vec<&str> = self.names.iter().flatten().map(String::as_str).collect();
        keys.extend(["duty_r", "duty_l"]);
        to_dict(py, &keys, cols)
    }
}

/// `n` empty columns with room for `len` values each, or a MemoryError naming the size. The
/// total is reserved once up front and released (one request the system can refuse as a whole:
/// columns granted one at a time could each fit and together exhaust memory, which ends in the
/// kernel's OOM killer instead of an exception), then the columns.
pub(crate) fn columns(n: usize, len: u64) -> PyResult<Vec<Vec<f64>>> {
    let gb = (n as f64) * (len as f64) * 8.0 / 1e9;
    let too_big = || {
        PyMemoryError::new_err(format!(
            "a trace of {len} samples x {n} signals ({gb:.3} GB) does not fit in memory \
             (keep fewer signals, decimate, or stream it with iter_run)"
        ))
    };
    let len = usize::try_from(len).map_err(|_| too_big())?;
    let total = len.checked_mul(n).filter(|t| t.checked_mul(8).is_some_and(|b| b <= isize::MAX as usize));
    let total = total.ok_or_else(too_big)?;
    let mut probe: Vec<f64> = Vec::new();
    probe.try_reserve_exact(total).map_err(|_| too_big())?;
    drop(probe);
    (0..n)
        .map(|_| {
            let mut c = Vec::new();
            c.try_reserve_exact(len).map(|_| c).map_err(|_| too_big())
        })
        .collect()
}

/// Ticks to run: `steps`, or `seconds`, or (closed loop) to `end` from `now`; at most
/// [`MAX_TICKS`](core_::scenario::MAX_TICKS).
pub(crate) fn steps_for(
    now: f64,
    end: f64,
    dt: f64,
    seconds: Option<f64>,
    steps: Option<u64>,
) -> PyResult<u64> {
    let max = core_::scenario::MAX_TICKS;
    let n = match (seconds, steps) {
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give seconds or steps, not both")),
        (None, Some(n)) => return Ok(n),
        (Some(s), None) if s.is_finite() && s >= 0.0 => (s, core_::scenario::tick_at(s, 1.0 / dt)),
        (Some(s), None) => {
            let why = if s.is_finite() { Reason::Negative } else { Reason::NotFinite };
            return Err(config_err(core_::ConfigError::new("seconds", s, why)));
        }
        (None, None) => ((end - now).max(0.0), core_::scenario::tick_at((end - now).max(0.0), 1.0 / dt)),
    };
    if n.1 > max {
        let e = core_::ConfigError::new("seconds", n.0, Reason::TooLarge { max });
        let longest = core_::error::Compact(max as f64 * dt);
        let message = format!(
            "seconds = {}: exceeds the longest run, {max} ticks ({longest} s at this rate)",
            core_::error::Compact(n.0)
        );
        return Err(config_err_with_message(e, message));
    }
    Ok(n.1)
}

/// Steps `simulation` `ticks` times (from where it is, with the GIL released) and returns the
/// core's `RecordHash` of those ticks' records as an unsigned 64-bit integer, for the golden-hash
/// checks (`tests/test_record_hashes.py`): the wheel must compute every field of every tick with
/// the bits the host, the C API and the firmware compute. The ticks count as ordinary steps: the
/// simulation advances and its metrics accumulate. Ctrl-C stops it between two ticks.
#[pyfunction]
pub(crate) fn record_hash(
    py: Python<'_>,
    mut simulation: PyRefMut<'_, Simulation>,
    ticks: &Bound<'_, PyAny>,
) -> PyResult<u64> {
    let ticks = count(ticks, "ticks", core_::scenario::MAX_TICKS)?;
    let Simulation { sim, acc, .. } = &mut *simulation;
    let mut h = RecordHash::new();
    detached_slices(py, ticks, |n| {
        for _ in 0..n {
            let r = sim.step();
            acc.push_record(&r);
            h.push(&r);
        }
    })
    .map_err(|(e, _)| e)?;
    Ok(h.finish())
}
