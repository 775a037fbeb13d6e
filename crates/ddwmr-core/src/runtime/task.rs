//! The closed loop written against the I/O seam: read sensors → watchdog → controller →
//! actuators, one tick per [`ControlTask::step`] (or per [`Task::run`] under an
//! [`Executor`](super::executor::Executor)).
//!
//! With [`PlantIo`](crate::plant_io::PlantIo) behind the seam it reproduces
//! [`Simulation::step`](crate::Simulation::step) bit for bit (same controller, same plant,
//! same reference robot, same order within the tick); with user drivers the control code is
//! unchanged.
//!
//! The task's time base is its own tick count: t = (ticks stepped)·dt drives the reference
//! robot, so a slot dropped by the overrun policy delays the reference by one tick (the
//! simulated plant pauses with it; on hardware the reference lags the wall clock by the
//! dropped slots). The watchdog uses the time passed to `step` (the executor passes each
//! slot's release time), so it sees wall time, dropped slots included.
//!
//! Precision: `ControlTask<IO>` computes in `f64`; `ControlTask<IO, f32>` runs the controller
//! and its reference robot in single precision ([`Precision`]), for cores with a
//! single-precision FPU only. The I/O seam stays `f64` either way: the measurement read is
//! rounded to the controller's scalar after the watchdog judged it, and the command is widened
//! back before it is written (docs/model.md §10).

use super::executor::{Task, TickInfo};
use super::watchdog::{Verdict, Watchdog};
use crate::control::{Controller, ControllerConfig, ControllerKind, Measurement, Signals};
use crate::error::{positive, Result};
use crate::io::{Actuators, Command, Sensors};
use crate::plant_io::PlantIo;
use crate::pose::{Pose, Trig};
use crate::real::Real;
use crate::reference::{Precision, TaskReference};
use crate::sim::Record;
use crate::trajectory::Trajectory;

/// Why the task is in the safe state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SafeCause {
    /// Measurements stayed missing or invalid longer than the watchdog's timeout.
    Watchdog,
    /// The controller latched its fault (a non-finite measurement or command).
    Controller,
    /// The loop driver stopped on a deadline miss (Fault overrun policy), or
    /// [`ControlTask::enter_safe_state`] was called.
    External,
}

/// What one tick did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The controller ran on a fresh measurement and its command was written.
    Ran,
    /// No valid measurement, within the watchdog's timeout: the previous command was written
    /// again and the controller did not run.
    Held,
    /// The safe state was written.
    Safe,
}

/// Everything about the last tick, fixed size. The reference pose and the signals are in the
/// controller's precision `R` (`to_f64` widens them).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TickRecord<R = f64> {
    /// The task's tick index k (ticks stepped before this one).
    pub tick: u64,
    /// Base step dt, s.
    pub dt: f64,
    /// The last valid measurement (this tick's if it was valid), as the sensors gave it.
    pub measurement: Measurement,
    /// Reference pose at t_k.
    pub pose_ref: Pose<R>,
    /// The controller's signals (held from the last tick it ran).
    pub signals: Signals<R>,
    /// The command written.
    pub command: Command,
}

impl<R: Real> TickRecord<R> {
    /// t_k = k·dt, s.
    pub fn t(&self) -> f64 {
        self.tick as f64 * self.dt
    }
}

/// The hierarchical controller, the reference robot and a watchdog, talking to `IO`, in
/// precision `R` (`f64` by default; see the module documentation).
/// Allocation-free, panic-free, constant work per tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlTask<IO, R: Precision = f64> {
    ctrl: Controller<R>,
    /// The reference robot with its trajectory.
    reference: R::Reference,
    dt: f64,
    tick: u64,
    watchdog: Watchdog,
    io: IO,
    last: TickRecord<R>,
    held: u64,
    safe: Option<SafeCause>,
}

impl<IO: Sensors + Actuators> ControlTask<IO> {
    /// Designs the controller from `cfg` (at `cfg.rate_hz`) to track `trajectory` (every
    /// segment at least one tick long), guarded by `watchdog`, over `io`.
    pub fn new(cfg: &ControllerConfig, trajectory: &Trajectory, watchdog: Watchdog, io: IO) -> Result<Self> {
        Self::with_precision(cfg, trajectory, watchdog, io)
    }
}

impl<IO: Sensors + Actuators, R: Precision> ControlTask<IO, R> {
    /// [`new`](ControlTask::new) for the controller and reference of precision `R`.
    pub fn with_precision(
        cfg: &ControllerConfig,
        trajectory: &Trajectory,
        watchdog: Watchdog,
        io: IO,
    ) -> Result<Self> {
        let ctrl = Controller::with_precision(cfg)?;
        let dt = 1.0 / positive("rate_hz", cfg.rate_hz)?;
        trajectory.check_tick(dt)?;
        Ok(Self {
            ctrl,
            reference: R::Reference::start(trajectory, dt),
            dt,
            tick: 0,
            watchdog,
            io,
            last: TickRecord { dt, ..TickRecord::default() },
            held: 0,
            safe: None,
        })
    }

    /// One tick at time `now_ns` (for the watchdog): read, judge, control, write.
    #[inline]
    pub fn step(&mut self, now_ns: u64) -> Outcome {
        let m = self.io.read();
        let verdict = self.watchdog.check(now_ns, m.as_ref());
        let pose_ref = self.reference.pose();
        let refs = self.reference.now();
        let (cmd, outcome) = match (self.safe, verdict, m) {
            (None, Verdict::Fresh, Some(m)) => {
                // The seam: the measurement (and the heading's sine and cosine, if the sensors
                // carry them) rounded to the controller's precision.
                let mr = m.cast::<R>();
                let trig = match self.io.heading_trig() {
                    Some(t) => t.cast(),
                    None => Trig::of(mr.pose.phi),
                };
                let sig = *self.ctrl.update_with_trig(&mr, trig, &pose_ref, self.reference.trig(), &refs);
                self.last.measurement = m;
                self.last.signals = sig;
                if sig.fault {
                    self.safe = Some(SafeCause::Controller);
                    (Command::SAFE, Outcome::Safe)
                } else {
                    let duty = match self.ctrl.kind() {
                        ControllerKind::Average => sig.low,
                        ControllerKind::Switched => sig.u,
                    };
                    let wide = |a: [R; 2]| a.map(R::to_f64);
                    (Command { u: wide(sig.u), duty: wide(duty) }, Outcome::Ran)
                }
            }
            (None, Verdict::Hold, _) | (None, Verdict::Fresh, None) => {
                self.held = self.held.saturating_add(1);
                (self.last.command, Outcome::Held)
            }
            (None, Verdict::Safe, _) => {
                self.safe = Some(SafeCause::Watchdog);
                (Command::SAFE, Outcome::Safe)
            }
            (Some(_), _, _) => (Command::SAFE, Outcome::Safe),
        };
        self.io.write(&cmd);
        self.last.tick = self.tick;
        self.last.pose_ref = pose_ref;
        self.last.command = cmd;
        self.tick = self.tick.wrapping_add(1);
        self.reference.advance(self.tick);
        outcome
    }

    /// Back to tick 0: the controller's state (its fault latch included), the reference robot,
    /// the watchdog's latch, the held count and the safe state are as after [`new`](Self::new).
    /// The I/O behind the seam is left alone (a simulated plant keeps its state; reset it
    /// separately). Constant work, cannot fail.
    pub fn reset(&mut self) {
        self.ctrl.reset();
        self.reference.reset();
        self.tick = 0;
        self.watchdog.reset();
        self.last = TickRecord { dt: self.dt, ..TickRecord::default() };
        self.held = 0;
        self.safe = None;
    }

    /// Latches the safe state and writes it now (the executor calls this on a Fault). This is one
    /// more write to the actuators: over [`PlantIo`](crate::plant_io::PlantIo) the simulated plant
    /// advances one tick holding it.
    pub fn enter_safe_state(&mut self) {
        if self.safe.is_none() {
            self.safe = Some(SafeCause::External);
        }
        self.last.command = Command::SAFE;
        self.io.write(&Command::SAFE);
    }
}

impl<IO, R: Precision> ControlTask<IO, R> {
    /// Why the safe state is latched (`None` while running normally).
    pub fn safe_cause(&self) -> Option<SafeCause> {
        self.safe
    }

    /// The last tick.
    pub fn last(&self) -> &TickRecord<R> {
        &self.last
    }

    /// Ticks stepped.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Time of the next tick, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.dt
    }

    /// Base step dt, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Ticks on which the previous command was held (no valid measurement, within the timeout).
    pub fn held(&self) -> u64 {
        self.held
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<R> {
        &self.ctrl
    }

    /// The watchdog.
    pub fn watchdog(&self) -> &Watchdog {
        &self.watchdog
    }

    /// The reference robot (at the next tick).
    pub fn reference(&self) -> &R::Reference {
        &self.reference
    }

    /// The I/O behind the seam.
    pub fn io(&self) -> &IO {
        &self.io
    }

    /// The I/O behind the seam, mutably (e.g. to inject faults in a test driver).
    pub fn io_mut(&mut self) -> &mut IO {
        &mut self.io
    }
}

impl<R: Precision> ControlTask<PlantIo, R> {
    /// The [`Record`] of the last tick, field for field what
    /// [`Simulation::step`](crate::Simulation::step) returns for the same tick: the plant's
    /// state as sampled at t_k, what the measurement chain gave the controller for it, the
    /// reference pose, the controller's signals and the switch states written. `fault` is set once the safe state is latched, whatever the cause.
    /// Before the first tick it describes tick 0 with default signals.
    ///
    /// With a [`RecordHash`](crate::RecordHash) over these, a task-driven loop (e.g. firmware
    /// stepping the task in a timer interrupt) fingerprints the same stream as the simulation.
    /// (In `f32` the reference pose is the task's own single-precision one, widened, where the
    /// simulation records its `f64` reference; every other field is the simulation's.)
    pub fn record(&self) -> Record {
        let (l, s, st) = (&self.last, &self.last.signals.to_f64(), self.io.sampled());
        Record {
            tick: l.tick,
            t: l.t(),
            pose: st.pose,
            pose_ref: l.pose_ref.cast(),
            e: s.e,
            omega: st.omega,
            omega_ref: s.omega_ref,
            v: st.v,
            v_ref: s.theta,
            i: st.i,
            ia: st.ia,
            low: s.low,
            u: l.command.u,
            saturation: s.saturation,
            fault: s.fault || self.safe.is_some(),
            measured: (!self.io.sensors().is_ideal()).then_some(self.io.measured().m),
        }
    }
}

impl<IO: Sensors + Actuators, R: Precision> Task for ControlTask<IO, R> {
    #[inline]
    fn run(&mut self, tick: &TickInfo) {
        self.step(tick.release_ns);
    }

    fn safe_state(&mut self) {
        self.enter_safe_state();
    }
}
