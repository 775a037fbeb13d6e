//! The simulated plant behind the I/O seam ([`Sensors`]/[`Actuators`]): sensors that read the
//! plant's state through the measurement chain of [`SimConfig::sensors`] (ideal by default:
//! the state itself), and actuators that hold a command over one tick (after the chain's
//! actuation delay) and advance the plant. It sits next to [`sim`](crate::sim), on the plant's
//! side of the seam, so that the control code below the seam never sees the plant's internals.

use crate::control::Measurement;
use crate::error::{finite, Result};
use crate::io::{Actuators, Command, Sensors};
use crate::plant::{Plant, PlantState};
use crate::pose::Trig;
use crate::scenario::{Scenario, Schedule};
use crate::sensors::{MeasurementChain, Sample};
use crate::sim::SimConfig;

impl PlantState {
    /// What ideal sensors read from this state: the pose, wheel speeds, converter voltages and
    /// inductor currents (not the armature currents, which the controllers do not use).
    #[inline]
    pub fn measurement(&self) -> Measurement {
        Measurement { pose: self.pose, omega: self.omega, v: self.v, i: self.i }
    }
}

impl From<&PlantState> for Measurement {
    #[inline]
    fn from(s: &PlantState) -> Self {
        s.measurement()
    }
}

/// Which field of a [`Command`] drives the simulated plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Drive {
    /// The switch states `u` (the paper's setting; default).
    #[default]
    Switches,
    /// The duty cycles: an averaged switch in a synchronous stage (what an ideal PWM stage
    /// does on average), a PWM pulse of u·dt at the start of each tick in a diode stage.
    Duty,
}

/// The simulated plant behind the I/O seam: `read` samples the plant state at t_k, `write`
/// holds the command over [t_k, t_{k+1}) and advances the plant one base tick, applying the
/// scenario's R/E changes due at t_k first (the controller never sees them).
///
/// Its time base is the number of writes: one write = one tick of dt, whatever the wall clock
/// does (a tick dropped by the overrun policy pauses the simulated world). The measurement chain
/// samples the plant once per tick, at the first `read` (or at the `write` if nothing read);
/// reading again within the tick returns the same sample.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantIo {
    plant: Plant,
    schedule: Schedule,
    tick: u64,
    drive: Drive,
    chain: MeasurementChain,
    /// The true state sampled at t_k of the tick in progress (or just done).
    sampled: PlantState,
    /// What the chain delivered to the controller for that tick.
    measured: Sample,
    /// Whether this tick has been sampled.
    fresh: bool,
}

impl PlantIo {
    /// The plant of `cfg` (true parameters, physics, power stage, initial pose) at
    /// `cfg.controller.rate_hz`, seen through the sensors of `cfg.sensors` (with `cfg.seed`),
    /// perturbed by `scenario`'s events. The pose and the parameters are validated as by
    /// [`Simulation::new`](crate::Simulation::new); the trajectory is the controller's business
    /// ([`ControlTask::new`](crate::runtime::task::ControlTask::new) checks it).
    pub fn new(cfg: &SimConfig, scenario: &Scenario) -> Result<Self> {
        let p = cfg.initial_pose;
        for (name, v) in [("initial_pose.x", p.x), ("initial_pose.y", p.y), ("initial_pose.phi", p.phi)] {
            finite(name, v)?;
        }
        let rate = cfg.controller.rate_hz;
        let mut plant = Plant::with_power_stage(cfg.plant, cfg.truth, cfg.power_stage, rate, p)?;
        let schedule = Schedule::new(scenario, rate);
        for r in schedule.r_scales() {
            plant.reserve_load_scale(r);
        }
        plant.validate_reserved()?;
        let c = &cfg.controller;
        let mut chain =
            MeasurementChain::new(&cfg.sensors, &c.rates, plant.dt(), &c.nominal.robot, p, cfg.seed)?;
        chain.reset(&plant.state(), plant.heading_trig(), plant.wheel_angles());
        let sampled = plant.state();
        let measured = Sample { m: sampled.measurement(), trig: plant.heading_trig() };
        Ok(Self { plant, schedule, tick: 0, drive: Drive::Switches, chain, sampled, measured, fresh: false })
    }

    /// The same adapter driven by `drive` instead of the switch states.
    pub fn with_drive(mut self, drive: Drive) -> Self {
        self.drive = drive;
        self
    }

    /// What drives the plant.
    pub fn drive(&self) -> Drive {
        self.drive
    }

    /// The simulated plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The true plant state the last tick sampled: at t_k of the last tick once it has been
    /// written (the plant itself is then at t_{k+1}). Carries what the measurement leaves out
    /// (the armature currents) and the truth next to [`measured`](Self::measured), for
    /// [`ControlTask::record`](crate::runtime::task::ControlTask::record).
    pub fn sampled(&self) -> &PlantState {
        &self.sampled
    }

    /// Ticks simulated (writes so far).
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time t = tick·dt, s.
    pub fn time(&self) -> f64 {
        self.tick as f64 * self.plant.dt()
    }

    /// The measurement chain (its [`is_ideal`](MeasurementChain::is_ideal): the controller
    /// reads the plant's state).
    pub fn sensors(&self) -> &MeasurementChain {
        &self.chain
    }

    /// What the controller was given for the tick of [`sampled`](Self::sampled): the
    /// measurement after the chain and its heading's sin and cos (the state's own with ideal
    /// sensors).
    pub fn measured(&self) -> &Sample {
        &self.measured
    }

    /// Takes this tick's sample through the chain into `measured`, once per tick. (It returns
    /// nothing: a returned copy of the sample cost 24 instructions a tick on x86 in `write`, which
    /// discards it.)
    #[inline]
    fn sample(&mut self) {
        if !self.fresh {
            self.sampled = self.plant.state();
            let trig = self.plant.heading_trig();
            self.measured = if self.chain.is_ideal() {
                Sample { m: self.sampled.measurement(), trig }
            } else {
                let p = &self.plant;
                self.chain.sample(&self.sampled, trig, p.wheel_angles(), p.wheel_increments())
            };
            self.fresh = true;
        }
    }
}

impl Sensors for PlantIo {
    #[inline]
    fn read(&mut self) -> Option<Measurement> {
        self.sample();
        Some(self.measured.m)
    }
    #[inline]
    fn heading_trig(&self) -> Option<Trig> {
        Some(if self.fresh { self.measured.trig } else { self.plant.heading_trig() })
    }
}

impl Actuators for PlantIo {
    #[inline]
    fn write(&mut self, cmd: &Command) {
        // A tick nobody read is still sampled: the chain's counters and filters see every tick.
        self.sample();
        self.fresh = false;
        if let Some((r, e)) = self.schedule.due(self.tick) {
            self.plant.set_scales(r, e);
        }
        let cmd = if self.chain.is_ideal() { *cmd } else { self.chain.actuate(*cmd) };
        let u = match self.drive {
            Drive::Switches => cmd.u,
            Drive::Duty => cmd.duty,
        };
        self.plant.step(u);
        self.tick = self.tick.wrapping_add(1);
    }
}
