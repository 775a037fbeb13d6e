//! # ddwmr-rt
//!
//! The wall-clock runner of `ddwmr-core` (std, Linux): paces any [`Task`] — usually the closed
//! loop [`ControlTask`] — on absolute deadlines of `CLOCK_MONOTONIC`, with the core's
//! [`Executor`] deciding what to do about overruns and keeping the timing histograms.
//!
//! - **Pacing** ([`Pacer`], from the core's clock-agnostic `runtime::pacing`): `sleep`
//!   (`clock_nanosleep` with `TIMER_ABSTIME`), `spin` (busy-wait on the clock with a CPU relax
//!   hint: one core at 100 %), or `hybrid` (sleep to the release minus a margin calibrated in a
//!   warm-up from the measured lateness of short sleeps and adapted while running, then spin).
//!   The default follows from the rate ([`Pacer::default_for_period`]: `hybrid` above 2 kHz).
//! - **Pinning** ([`RunConfig::cpu`]): the loop thread is pinned with `sched_setaffinity` for
//!   the run, and the report says whether that CPU is isolated (`isolcpus`, `nohz_full`), with
//!   a one-line warning when it is not. No system setting is ever changed.
//! - **Privileges**: `mlockall`, `SCHED_FIFO`, 1 ns timer slack, taken when the process may and
//!   given back afterwards; when refused, the run goes on and [`Report::warning`] is one line
//!   saying so. Root is never needed. Under RT throttling (the kernel's default: real-time
//!   tasks get 950 ms of every second), a loop that spins leaves `SCHED_FIFO` for the rest of
//!   each 100 ms window once it has run 90 ms of it, instead of being stopped by the kernel
//!   for 50 ms every second ([`Report::budget_warning`]).
//! - **Ctrl-C** ([`RunConfig::stop_on_sigint`]): SIGINT stops the loop at the next tick and the
//!   report covers what ran ([`Status::Stopped`]).
//!
//! Nothing allocates once [`run`] has been called (checked by the `alloc_free` test binary
//! with a counting global allocator, for every pacer), so a run can be measured honestly from
//! Python too.
//!
//! ```no_run
//! use ddwmr_core::{ControllerKind, OverrunPolicy, Scenario, SimConfig};
//! use ddwmr_rt::Pacer;
//! let sim = SimConfig::paper(ControllerKind::Switched, 10_000.0);
//! let mut task = ddwmr_rt::simulated_loop(&sim, &Scenario::nominal(), ddwmr_rt::DEFAULT_WATCHDOG_S).unwrap();
//! let cfg = ddwmr_rt::RunConfig {
//!     pacer: Pacer::Spin,
//!     cpu: Some(1),
//!     ..ddwmr_rt::RunConfig::new(10_000.0, 2.0, OverrunPolicy::Skip).unwrap()
//! };
//! let report = ddwmr_rt::run(&cfg, &mut task).unwrap();
//! for w in [report.warning().map(|w| w.to_string()), report.isolation_warning().map(|w| w.to_string())] {
//!     if let Some(w) = w {
//!         eprintln!("warning: {w}");
//!     }
//! }
//! println!("p99.9 latency {:?} ns, {} overruns", report.times.latency.percentile_ns(99.9), report.counters.overruns);
//! ```
#![allow(unsafe_code)] // libc FFI, confined to `clock`, `cpu`, `interrupt` and `privileges`, each call commented

pub mod clock;
pub mod cpu;
pub mod interrupt;
pub mod privileges;
mod procfs;

pub use clock::MonotonicClock;
pub use cpu::{Affinity, CpuSet, Isolation, IsolationWarning, PinError};
pub use ddwmr_core::runtime::executor::Status;
pub use ddwmr_core::runtime::pacing::{
    self, BudgetStats, Budgeted, MarginConfig, Paced, Pacer, PacingReport, RtBudget,
};
pub use interrupt::SigintGuard;
pub use privileges::{BudgetWarning, FifoSwitch, Grant, RtGuard, RtOptions, RtStatus, RtThrottle, Warning};

use ddwmr_core::reference::Precision;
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
/// Longest run [`RunConfig::new`] accepts, s (one day): a longer one is almost surely a typo,
/// and would keep a core busy (with `spin`) for that long.
pub const MAX_SECONDS: f64 = 86_400.0;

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
    /// How to wait for each release (`spin` keeps one core at 100 %).
    pub pacer: Pacer,
    /// The hybrid pacer's warm-up and margin bounds (validated for every pacer).
    pub hybrid: MarginConfig,
    /// Pin the loop thread to this CPU for the run (`sched_setaffinity`), or `None`.
    pub cpu: Option<usize>,
    /// Stop at the next tick when SIGINT arrives (a counting handler replaces the current
    /// one for the run, unless SIGINT is ignored; see [`interrupt`]).
    pub stop_on_sigint: bool,
}

impl RunConfig {
    /// `seconds` (finite, 0 ..= [`MAX_SECONDS`]) of ticks at `rate_hz` (rounded to the nearest
    /// tick), default catch-up cap, 1 µs latency and 100 ns compute-time bins, all privileges
    /// requested, the default pacer for the rate ([`Pacer::default_for_period`]) with
    /// [`MarginConfig::for_period`], no pinning, SIGINT left alone.
    pub fn new(rate_hz: f64, seconds: f64, policy: OverrunPolicy) -> Result<Self, ConfigError> {
        let ex = ExecutorConfig::from_rate_hz(rate_hz, policy)?;
        if !seconds.is_finite() {
            return Err(ConfigError::new("seconds", seconds, Reason::NotFinite));
        }
        if seconds < 0.0 {
            return Err(ConfigError::new("seconds", seconds, Reason::Negative));
        }
        if seconds > MAX_SECONDS {
            return Err(ConfigError::new("seconds", seconds, Reason::OutOfRange));
        }
        Ok(Self {
            rate_hz,
            ticks: ddwmr_core::scenario::tick_at(seconds, rate_hz),
            policy,
            catch_up_max: ddwmr_core::runtime::overrun::DEFAULT_CATCH_UP_MAX,
            latency_bin_ns: DEFAULT_LATENCY_BIN_NS,
            compute_bin_ns: DEFAULT_COMPUTE_BIN_NS,
            rt: RtOptions::default(),
            pacer: Pacer::default_for_period(ex.period_ns),
            hybrid: MarginConfig::for_period(ex.period_ns),
            cpu: None,
            stop_on_sigint: false,
        })
    }

    /// The executor settings.
    pub fn executor_config(&self) -> Result<ExecutorConfig, ConfigError> {
        let mut c = ExecutorConfig::from_rate_hz(self.rate_hz, self.policy)?;
        c.catch_up_max = self.catch_up_max;
        Ok(c)
    }
}

/// Why [`run`] did not start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunError {
    /// A setting is invalid.
    Config(ConfigError),
    /// The loop thread could not be pinned to [`RunConfig::cpu`].
    Pin(PinError),
}

impl core::fmt::Display for RunError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Config(e) => e.fmt(f),
            Self::Pin(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for RunError {}

impl From<ConfigError> for RunError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

impl From<PinError> for RunError {
    fn from(e: PinError) -> Self {
        Self::Pin(e)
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
    /// Completed, stopped by the Fault policy, or stopped by SIGINT.
    pub status: Status,
    /// Wake-up latency and compute-time histograms.
    pub times: Times,
    /// From the release of the first slot to the end of the run, ns (the warm-up excluded).
    pub elapsed_ns: u64,
    /// Ticks run per second of elapsed time, Hz (0 if nothing elapsed).
    pub achieved_rate_hz: f64,
    /// Real-time privileges granted.
    pub rt: RtStatus,
    /// The pacer, and for `hybrid` its warm-up and margin.
    pub pacing: PacingReport,
    /// Whether the loop thread's CPU (when pinned) is isolated.
    pub isolation: Option<Isolation>,
    /// The kernel's RT throttling when the run started (`None`: off or unreadable).
    pub rt_throttle: Option<RtThrottle>,
    /// Under `SCHED_FIFO` and RT throttling: how the loop was kept under the budget.
    pub fifo_budget: Option<BudgetStats>,
    /// Scheduling switches for the budget that the kernel refused (0 normally).
    pub fifo_switch_failures: u32,
}

impl Report {
    /// The one-line privilege warning, if something requested was refused.
    pub fn warning(&self) -> Option<Warning> {
        self.rt.warning()
    }

    /// The one-line warning that the loop left `SCHED_FIFO` for parts of the run to stay under
    /// RT throttling (`None` if it never had to).
    pub fn budget_warning(&self) -> Option<BudgetWarning> {
        match (self.rt_throttle, self.fifo_budget) {
            (Some(t), Some(b)) if b.demotions > 0 => Some(BudgetWarning(t, b)),
            _ => None,
        }
    }

    /// The one-line warning that the pinned CPU is not isolated (`None` when not pinned or
    /// isolated).
    pub fn isolation_warning(&self) -> Option<IsolationWarning> {
        self.isolation.and_then(|i| i.warning())
    }

    /// The CPU the loop was pinned to.
    pub fn cpu(&self) -> Option<usize> {
        self.isolation.map(|i| i.cpu)
    }

    /// Whether the counts agree: run + skipped = scheduled ≤ planned, with equality unless the
    /// Fault policy or SIGINT stopped the run, on-time ticks ≤ ticks run, and one latency and
    /// one compute sample per tick run.
    pub fn consistent(&self) -> bool {
        let c = &self.counters;
        let complete = match self.status {
            Status::Completed => c.scheduled == self.ticks_planned,
            Status::Faulted { .. } => c.scheduled <= self.ticks_planned && c.faults == 1,
            Status::Stopped { slot } => {
                c.scheduled == slot && c.scheduled < self.ticks_planned && c.faults == 0
            }
        };
        c.run + c.skipped == c.scheduled
            && complete
            && c.on_time <= c.run
            && self.times.latency.count() == c.run
            && self.times.compute.count() == c.run
    }
}

/// Runs `cfg.ticks` slots of `task` on the monotonic clock: pins the thread (if asked), takes
/// the requested privileges, catches SIGINT (if asked), warms up the hybrid pacer, runs, and
/// gives everything back. Allocation-free; the only errors are found before anything runs.
// The error carries the allowed CPU set (128 bytes) by value so that nothing allocates.
#[allow(clippy::result_large_err)]
pub fn run<T: Task>(cfg: &RunConfig, task: &mut T) -> Result<Report, RunError> {
    let ex_cfg = cfg.executor_config()?;
    let times = Times::with_widths(cfg.latency_bin_ns, cfg.compute_bin_ns)?;
    let mut ex = Executor::<BINS>::new(ex_cfg, times)?;
    cfg.hybrid.validate()?;
    let pin = match cfg.cpu {
        Some(cpu) => Some(Affinity::pin(cpu)?),
        None => None,
    };
    let isolation = cfg.cpu.map(Isolation::of);
    let rt_throttle = RtThrottle::read();
    let guard = RtGuard::acquire(&cfg.rt);
    let sigint = cfg.stop_on_sigint.then(SigintGuard::install);
    // Under SCHED_FIFO and RT throttling, keep a busy loop under the kernel's budget (a loop
    // that sleeps enough never uses it up and is never switched).
    let budget = match (rt_throttle, guard.status().sched_fifo) {
        (Some(t), Grant::Granted) => RtBudget::for_throttle(t.runtime_us, t.period_us),
        _ => None,
    };
    let base = Budgeted::new(MonotonicClock, FifoSwitch::new(guard.status().fifo_priority), budget);
    let mut clock = Paced::new(base, cfg.pacer, &cfg.hybrid)?;
    let status = match &sigint {
        Some(s) => ex.run_until(&mut clock, task, cfg.ticks, || s.tripped()),
        None => ex.run(&mut clock, task, cfg.ticks),
    };
    let rt = *guard.status();
    let fifo_budget = clock.inner().budget().map(|b| b.stats(clock::monotonic_ns()));
    let fifo_switch_failures = clock.inner().scheduling().failures;
    drop(sigint);
    drop(guard);
    drop(pin);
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
        pacing: clock.report(),
        isolation,
        rt_throttle,
        fifo_budget,
        fifo_switch_failures,
    })
}

/// The paper's closed loop over the I/O seam: the controller of `sim` talking to the simulated
/// plant of `sim` perturbed by `scenario`, guarded by a watchdog of `watchdog_s` seconds.
pub fn simulated_loop(
    sim: &SimConfig,
    scenario: &Scenario,
    watchdog_s: f64,
) -> Result<ControlTask<PlantIo>, ConfigError> {
    simulated_loop_with_precision(sim, scenario, watchdog_s)
}

/// [`simulated_loop`] with the controller and its reference robot in precision `R` (the plant
/// stays `f64`).
pub fn simulated_loop_with_precision<R: Precision>(
    sim: &SimConfig,
    scenario: &Scenario,
    watchdog_s: f64,
) -> Result<ControlTask<PlantIo, R>, ConfigError> {
    let io = PlantIo::new(sim, scenario)?;
    ControlTask::with_precision(
        &sim.controller,
        &scenario.trajectory,
        Watchdog::from_seconds(watchdog_s)?,
        io,
    )
}
