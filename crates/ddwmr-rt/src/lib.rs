//! # ddwmr-rt
//!
//! The wall-clock runner of `ddwmr-core` (std, Linux): paces any [`Task`] — usually the closed
//! loop [`ControlTask`] — on absolute deadlines of `CLOCK_MONOTONIC` (`clock_nanosleep` with
//! `TIMER_ABSTIME`), with the core's [`Executor`] deciding what to do about overruns and
//! keeping the timing histograms. Real-time privileges (`mlockall`, `SCHED_FIFO`, 1 ns timer slack) are
//! taken when the process may and given back afterwards; when refused, the run goes on and
//! [`Report::warning`] is one line saying so. Root is never needed.
//!
//! Nothing allocates once [`run`] has been called (checked by the `alloc_free` test binary
//! with a counting global allocator), so a run can be measured honestly from Python too.
//!
//! ```no_run
//! use ddwmr_core::{ControllerKind, OverrunPolicy, Scenario, SimConfig};
//! let sim = SimConfig::paper(ControllerKind::Switched, 10_000.0);
//! let mut task = ddwmr_rt::simulated_loop(&sim, &Scenario::nominal(), ddwmr_rt::DEFAULT_WATCHDOG_S).unwrap();
//! let cfg = ddwmr_rt::RunConfig::new(10_000.0, 2.0, OverrunPolicy::Skip).unwrap();
//! let report = ddwmr_rt::run(&cfg, &mut task).unwrap();
//! if let Some(w) = report.warning() {
//!     eprintln!("warning: {w}");
//! }
//! println!("p99 latency {:?} ns, {} overruns", report.times.latency.p99_ns(), report.counters.overruns);
//! ```
#![allow(unsafe_code)] // libc FFI, confined to `clock` and `privileges`, each call commented

pub mod clock;
pub mod privileges;

pub use clock::MonotonicClock;
pub use privileges::{Grant, RtGuard, RtOptions, RtStatus, Warning};

use ddwmr_core::runtime::executor::Status;
use ddwmr_core::{
    ConfigError, ControlTask, Counters, Executor, ExecutorConfig, OverrunPolicy, PlantIo, Reason, Scenario,
    SimConfig, Task, TickTimes, Watchdog,
};

/// Bins of each timing histogram.
pub const BINS: usize = 10_000;
/// Default latency bin width, ns: 10 000 bins of 1 µs cover 0–10 ms; longer samples land in the
/// overflow bin (their exact maximum is still kept).
pub const DEFAULT_LATENCY_BIN_NS: u64 = 1_000;
/// Default compute-time bin width, ns: 10 000 bins of 100 ns cover 0–1 ms.
pub const DEFAULT_COMPUTE_BIN_NS: u64 = 100;
/// Default watchdog timeout of [`simulated_loop`], s.
pub const DEFAULT_WATCHDOG_S: f64 = 0.005;

/// Timing histograms of a run.
pub type Times = TickTimes<BINS>;

/// What to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    /// Tick rate, Hz (period 1/rate rounded to whole ns).
    pub rate_hz: f64,
    /// Slots to schedule.
    pub ticks: u64,
    /// Overrun policy.
    pub policy: OverrunPolicy,
    /// CatchUp backlog cap, ticks.
    pub catch_up_max: u64,
    /// Width of the latency histogram's bins, ns.
    pub latency_bin_ns: u64,
    /// Width of the compute-time histogram's bins, ns.
    pub compute_bin_ns: u64,
    /// Real-time privileges to request.
    pub rt: RtOptions,
}

impl RunConfig {
    /// `seconds` (finite, ≥ 0) of ticks at `rate_hz` (rounded to the nearest tick), default
    /// catch-up cap, 1 µs latency and 100 ns compute-time bins, all privileges requested.
    pub fn new(rate_hz: f64, seconds: f64, policy: OverrunPolicy) -> Result<Self, ConfigError> {
        ExecutorConfig::from_rate_hz(rate_hz, policy)?;
        if !seconds.is_finite() {
            return Err(ConfigError::new("seconds", seconds, Reason::NotFinite));
        }
        if seconds < 0.0 {
            return Err(ConfigError::new("seconds", seconds, Reason::Negative));
        }
        Ok(Self {
            rate_hz,
            ticks: ddwmr_core::scenario::tick_at(seconds, rate_hz),
            policy,
            catch_up_max: ddwmr_core::runtime::overrun::DEFAULT_CATCH_UP_MAX,
            latency_bin_ns: DEFAULT_LATENCY_BIN_NS,
            compute_bin_ns: DEFAULT_COMPUTE_BIN_NS,
            rt: RtOptions::default(),
        })
    }

    /// The executor settings.
    pub fn executor_config(&self) -> Result<ExecutorConfig, ConfigError> {
        let mut c = ExecutorConfig::from_rate_hz(self.rate_hz, self.policy)?;
        c.catch_up_max = self.catch_up_max;
        Ok(c)
    }
}

/// Everything measured in a run. Fixed size, no heap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Tick rate asked for, Hz.
    pub rate_hz: f64,
    /// Period used, ns.
    pub period_ns: u64,
    /// Overrun policy.
    pub policy: OverrunPolicy,
    /// CatchUp backlog cap, ticks.
    pub catch_up_max: u64,
    /// Slots requested.
    pub ticks_planned: u64,
    /// Counters (`run + skipped = scheduled`).
    pub counters: Counters,
    /// Completed, or stopped by the Fault policy.
    pub status: Status,
    /// Wake-up latency and compute-time histograms.
    pub times: Times,
    /// From the release of the first slot to the end of the run, ns.
    pub elapsed_ns: u64,
    /// Ticks run per second of elapsed time, Hz (0 if nothing elapsed).
    pub achieved_rate_hz: f64,
    /// Real-time privileges granted.
    pub rt: RtStatus,
}

impl Report {
    /// The one-line privilege warning, if something requested was refused.
    pub fn warning(&self) -> Option<Warning> {
        self.rt.warning()
    }

    /// Whether the counts agree: run + skipped = scheduled ≤ planned, with equality unless the
    /// Fault policy stopped the run, and one latency and one compute sample per tick run.
    pub fn consistent(&self) -> bool {
        let c = &self.counters;
        let complete = match self.status {
            Status::Completed => c.scheduled == self.ticks_planned,
            Status::Faulted { .. } => c.scheduled <= self.ticks_planned && c.faults == 1,
        };
        c.run + c.skipped == c.scheduled
            && complete
            && self.times.latency.count() == c.run
            && self.times.compute.count() == c.run
    }
}

/// Runs `cfg.ticks` slots of `task` on the monotonic clock, with the requested privileges
/// held for the run only. Allocation-free; the only errors are configuration errors, found
/// before anything runs.
pub fn run<T: Task>(cfg: &RunConfig, task: &mut T) -> Result<Report, ConfigError> {
    let ex_cfg = cfg.executor_config()?;
    let times = Times::with_widths(cfg.latency_bin_ns, cfg.compute_bin_ns)?;
    let mut ex = Executor::<BINS>::new(ex_cfg, times)?;
    let guard = RtGuard::acquire(&cfg.rt);
    let status = ex.run(&mut MonotonicClock, task, cfg.ticks);
    let rt = *guard.status();
    drop(guard);
    Ok(Report {
        rate_hz: cfg.rate_hz,
        period_ns: ex.period_ns(),
        policy: ex.policy(),
        catch_up_max: ex.catch_up_max(),
        ticks_planned: cfg.ticks,
        counters: *ex.counters(),
        status,
        times: *ex.times(),
        elapsed_ns: ex.elapsed_ns().unwrap_or(0),
        achieved_rate_hz: ex.achieved_rate_hz().unwrap_or(0.0),
        rt,
    })
}

/// The paper's closed loop over the I/O seam: the controller of `sim` talking to the simulated
/// plant of `sim` perturbed by `scenario`, guarded by a watchdog of `watchdog_s` seconds.
pub fn simulated_loop(
    sim: &SimConfig,
    scenario: &Scenario,
    watchdog_s: f64,
) -> Result<ControlTask<PlantIo>, ConfigError> {
    let io = PlantIo::new(sim, scenario)?;
    ControlTask::new(&sim.controller, &scenario.trajectory, Watchdog::from_seconds(watchdog_s)?, io)
}
