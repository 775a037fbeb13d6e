//! The closed loop: reference robot → hierarchy → plant, one base tick per [`Simulation::step`].
//!
//! Within tick k (docs/model.md §1): apply the scenario change due at t_k, sample the plant at t_k
//! (through the measurement chain of [`SimConfig::sensors`], docs/model.md §9), run the control
//! levels, hold u_k (and R_k, E_k) over [t_k, t_{k+1}) (or, with an actuation delay, the u chosen
//! that many ticks earlier), advance the plant and the reference robot. The [`Record`] of tick k
//! holds the true signals at t_k, what the controller saw, and the u_k chosen then.
//!
//! `Simulation` runs the `f64` controller; `Simulation<f32>` the single-precision one with its
//! own single-precision reference robot, as a board would run them (docs/model.md §10). The
//! plant, the reference pose in the records and everything computed from them (metrics,
//! hashes) stay `f64`; the controller's inputs (what the measurement chain delivers) are
//! rounded to its precision and its outputs widened back at the seam.

use crate::control::{Controller, ControllerConfig, ControllerKind, Measurement};
use crate::error::{ConfigError, Result};
use crate::io::Command;
use crate::plant::{Plant, PlantModel, PowerStage};
use crate::pose::Pose;
use crate::real::Scalar;
use crate::reference::Precision;
use crate::scenario::{Quantity, Scenario, Schedule};
use crate::sensors::{MeasurementChain, SensorConfig};
use crate::trajectory::ReferenceRobot;

/// Everything a closed-loop run is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The controller (its `nominal` parameters are what it is designed from).
    pub controller: ControllerConfig,
    /// The plant's "true" parameters before scenario events (default: the nominal ones).
    pub truth: crate::params::Params,
    /// Plant physics.
    pub plant: PlantModel,
    /// The true plant's power stage (default ideal: today's converter). The controllers never
    /// see it: they keep designing from `controller.nominal`.
    pub power_stage: PowerStage,
    /// The measurement chain between the plant and the controller (default ideal: the
    /// controller reads the plant state, no delays).
    pub sensors: SensorConfig,
    /// Seed of the measurement noise: the same seed gives the same run.
    pub seed: u64,
    /// Robot pose at t = 0 (the reference robot always starts at the origin).
    pub initial_pose: Pose,
}

impl Default for SimConfig {
    fn default() -> Self {
        let controller = ControllerConfig::default();
        Self {
            controller,
            truth: controller.nominal,
            plant: PlantModel::Coupled,
            power_stage: PowerStage::ideal(),
            sensors: SensorConfig::ideal(),
            seed: 0,
            initial_pose: Pose::default(),
        }
    }
}

impl SimConfig {
    /// Defaults for `kind` at `rate_hz`.
    pub fn paper(kind: ControllerKind, rate_hz: f64) -> Self {
        let mut c = Self::default();
        c.controller.kind = kind;
        c.controller.rate_hz = rate_hz;
        c
    }
}

/// Every signal of one tick, fixed size. Index 0 = right, 1 = left.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Record {
    /// Tick k.
    pub tick: u64,
    /// t_k = k·dt, s.
    pub t: f64,
    /// Robot pose (x, y, φ) at t_k.
    pub pose: Pose,
    /// Reference pose (x*, y*, φ*) at t_k.
    pub pose_ref: Pose,
    /// Tracking errors e1, e2, e3 (eq. 4).
    pub e: [f64; 3],
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
    /// Wheel speed references ω_j* (eq. 8–9), rad/s.
    pub omega_ref: [f64; 2],
    /// Converter output voltages v_j, V.
    pub v: [f64; 2],
    /// Voltage references ϑ_j (eq. 19), V.
    pub v_ref: [f64; 2],
    /// Inductor currents i_j, A.
    pub i: [f64; 2],
    /// Armature currents i_a,j, A.
    pub ia: [f64; 2],
    /// Switched: i*_j (A); average: u_av,j.
    pub low: [f64; 2],
    /// Switch states u_k, held over [t_k, t_{k+1}).
    pub u: [f64; 2],
    /// Saturation bits (`control::hierarchy::SAT_*`).
    pub saturation: u8,
    /// Safe state latched.
    pub fault: bool,
    /// What the controller saw on this tick when the measurement chain is on: the pose, wheel
    /// speeds, voltages and currents after it. `None` with ideal sensors, where the controller
    /// saw the true signals above ([`seen`](Self::seen) gives what it saw either way).
    pub measured: Option<Measurement>,
}

impl Record {
    /// Names of the float signals of [`values`](Self::values), in its order (index 0 = right:
    /// `_r`, 1 = left: `_l`).
    pub const SIGNALS: [&'static str; 33] = [
        "t",
        "x",
        "y",
        "phi",
        "x_ref",
        "y_ref",
        "phi_ref",
        "e1",
        "e2",
        "e3",
        "omega_r",
        "omega_l",
        "omega_r_ref",
        "omega_l_ref",
        "v_r",
        "v_l",
        "v_r_ref",
        "v_l_ref",
        "i_r",
        "i_l",
        "ia_r",
        "ia_l",
        "u_r",
        "u_l",
        "x_meas",
        "y_meas",
        "phi_meas",
        "omega_r_meas",
        "omega_l_meas",
        "v_r_meas",
        "v_l_meas",
        "i_r_meas",
        "i_l_meas",
    ];

    /// What the controller saw on this tick: [`measured`](Self::measured), or with ideal sensors
    /// the true pose, wheel speeds, voltages and currents.
    #[inline]
    pub fn seen(&self) -> Measurement {
        self.measured.unwrap_or(Measurement { pose: self.pose, omega: self.omega, v: self.v, i: self.i })
    }

    /// The float signals named by [`SIGNALS`](Self::SIGNALS) (not `low`, `saturation`, `fault`;
    /// the `*_meas` ones are [`seen`](Self::seen)).
    pub fn values(&self) -> [f64; 33] {
        let (p, q, m) = (self.pose, self.pose_ref, &self.seen());
        [
            self.t,
            p.x,
            p.y,
            p.phi,
            q.x,
            q.y,
            q.phi,
            self.e[0],
            self.e[1],
            self.e[2],
            self.omega[0],
            self.omega[1],
            self.omega_ref[0],
            self.omega_ref[1],
            self.v[0],
            self.v[1],
            self.v_ref[0],
            self.v_ref[1],
            self.i[0],
            self.i[1],
            self.ia[0],
            self.ia[1],
            self.u[0],
            self.u[1],
            m.pose.x,
            m.pose.y,
            m.pose.phi,
            m.omega[0],
            m.omega[1],
            m.v[0],
            m.v[1],
            m.i[0],
            m.i[1],
        ]
    }
}

/// A closed-loop simulation. Construction validates everything; [`step`](Self::step) allocates
/// nothing, cannot panic and does constant work (a load change switches to a discretisation
/// precomputed at construction; beyond [`PRECOMPUTED_SCALES`](crate::plant::PRECOMPUTED_SCALES)
/// distinct load factors per wheel it adds one fixed-cost rediscretisation on its tick).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation<R: Precision = f64> {
    cfg: SimConfig,
    scenario: Scenario,
    schedule: Schedule,
    /// The plant; its companion pose is the reference robot's (moved with the robot's).
    plant: Plant,
    ctrl: Controller<R>,
    /// Between the plant and the controller (skipped when ideal).
    chain: MeasurementChain,
    /// The reference velocities and cursor (its own pose is not used here).
    reference: ReferenceRobot,
    /// The controller's own reference in its precision (nothing for `f64`, whose controller
    /// tracks the `f64` one above).
    board: R::SimReference,
    tick: u64,
    /// t of `tick`, k·dt (kept so that each step converts one tick count, not two).
    t: f64,
    dt: f64,
    /// The tick whose record first had the safe state latched, since construction or reset.
    first_fault: Option<u64>,
}

impl Simulation {
    /// Builds the loop for `scenario`. Every trajectory segment must last at least one tick.
    pub fn new(cfg: SimConfig, scenario: &Scenario) -> Result<Self> {
        Self::with_precision(cfg, scenario)
    }
}

impl<R: Precision> Simulation<R> {
    /// [`new`](Simulation::new) with the controller (and its reference robot) in precision `R`.
    pub fn with_precision(cfg: SimConfig, scenario: &Scenario) -> Result<Self> {
        let rate = cfg.controller.rate_hz;
        let ctrl = Controller::with_precision(&cfg.controller)?;
        let mut plant =
            Plant::with_power_stage(cfg.plant, cfg.truth, cfg.power_stage, rate, cfg.initial_pose)?;
        let dt = plant.dt();
        scenario.trajectory.check_tick(dt)?;
        scenario.check_ticks(rate)?;
        // Every load an event sets must be discretisable (not only the precomputed ones), and
        // every supply finite.
        for (i, ev) in scenario.events().iter().enumerate() {
            let at = |e: ConfigError| ConfigError { param: "event.scale", index: Some(i), ..e };
            for (j, on) in ev.converter.sides().into_iter().enumerate() {
                match (on, ev.quantity) {
                    (true, Quantity::R) => plant.check_load_scale(j, ev.scale).map_err(at)?,
                    (true, Quantity::E) => plant.check_supply_scale(j, ev.scale).map_err(at)?,
                    _ => {}
                }
            }
        }
        // The kinematic errors of eq. 4 at t = 0 (the reference starts at the origin).
        let upper = cfg.controller.upper_gains();
        let e =
            crate::control::kinematic::errors(&cfg.initial_pose, &Pose::default(), upper.k2, upper.alpha());
        let p = cfg.initial_pose;
        let (name, v) =
            if p.x.abs() >= p.y.abs() { ("initial_pose.x", p.x) } else { ("initial_pose.y", p.y) };
        crate::params::derived(name, v, e[0] + e[1], "the kinematic errors e1, e2 of eq. 4", true)?;
        let schedule = Schedule::new(scenario, rate);
        for r in schedule.r_scales() {
            plant.reserve_load_scale(r);
        }
        plant.validate_reserved()?;
        let reference = ReferenceRobot::new(&scenario.trajectory);
        let board = R::sim_reference(&scenario.trajectory, dt);
        let c = &cfg.controller;
        let mut chain = MeasurementChain::new(&cfg.sensors, &c.rates, dt, &c.nominal.robot, p, cfg.seed)?;
        chain.reset(&plant.state(), plant.heading_trig(), plant.wheel_angles());
        Ok(Self {
            cfg,
            scenario: *scenario,
            schedule,
            plant,
            ctrl,
            chain,
            reference,
            board,
            tick: 0,
            t: 0.0,
            dt,
            first_fault: None,
        })
    }

    /// Advances one base tick and returns its record.
    #[inline]
    pub fn step(&mut self) -> Record {
        // One branch per tick on the chain; each path is a function of its own, the step without
        // the other's work (with ideal sensors, the code before the chain existed: sharing one
        // body, the two paths cost the ideal one ~20 instructions of spills).
        if self.chain.is_ideal() {
            self.step_through::<false>()
        } else {
            self.step_through::<true>()
        }
    }

    /// The step with (`CHAIN`) or without the measurement chain between plant and controller.
    #[inline(never)]
    fn step_through<const CHAIN: bool>(&mut self) -> Record {
        if let Some((r, e)) = self.schedule.due(self.tick) {
            self.plant.set_scales(r, e);
        }
        let t = self.t;
        let st = self.plant.state();
        let reference = self.plant.companion();
        let pose_ref = reference.pose;
        let (m, trig) = if CHAIN {
            let p = &self.plant;
            let s = self.chain.sample(&st, p.heading_trig(), p.wheel_angles(), p.wheel_increments());
            (s.m, s.trig)
        } else {
            (Measurement::from(&st), self.plant.heading_trig())
        };
        // The seam: the controller's inputs in its precision, its signals widened back.
        let (c_pose, c_trig, c_refs) = R::sim_inputs(&self.board, &reference, &self.reference.now);
        let sig = self.ctrl.update_with_trig(&m.cast(), trig.cast(), &c_pose, c_trig, &c_refs).to_f64();
        let rec = Record {
            tick: self.tick,
            t,
            pose: st.pose,
            pose_ref,
            e: sig.e,
            omega: st.omega,
            omega_ref: sig.omega_ref,
            v: st.v,
            v_ref: sig.theta,
            i: st.i,
            ia: st.ia,
            low: sig.low,
            u: sig.u,
            saturation: sig.saturation,
            fault: sig.fault,
            measured: if CHAIN { Some(m) } else { None },
        };
        if sig.fault && self.first_fault.is_none() {
            self.first_fault = Some(self.tick);
        }
        self.tick = self.tick.wrapping_add(1);
        // Through i64 (one instruction on x86-64, u64 takes a branchy sequence): exact for every
        // tick below 2⁶³, i.e. for 5.8 million years at 50 kHz; saturated beyond.
        self.t = self.tick.min(i64::MAX as u64) as i64 as f64 * self.dt;
        let (ds, dphi) = self.reference.next_arc(&self.scenario.trajectory, self.t, self.dt);
        R::sim_advance(&mut self.board, self.tick);
        let u = if CHAIN { self.chain.actuate(Command { u: rec.u, duty: rec.u }).u } else { rec.u };
        self.plant.step_with(u, ds, dphi);
        rec
    }

    /// Back to t = 0 with the initial state.
    pub fn reset(&mut self) {
        self.plant.reset(self.cfg.initial_pose);
        self.chain.reset(&self.plant.state(), self.plant.heading_trig(), self.plant.wheel_angles());
        self.ctrl.reset();
        self.schedule.rewind();
        self.reference = ReferenceRobot::new(&self.scenario.trajectory);
        self.board = R::sim_reference(&self.scenario.trajectory, self.dt);
        self.tick = 0;
        self.t = 0.0;
        self.first_fault = None;
    }

    /// The tick at which the safe state latched (the first record with `fault` set) since
    /// construction or [`reset`](Self::reset); `None` while it has not. Its time is
    /// tick·[`dt`](Self::dt).
    pub fn fault_tick(&self) -> Option<u64> {
        self.first_fault
    }

    /// The next tick to run.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// t of the next tick, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Base step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of ticks in `seconds` (rounded to the nearest tick).
    pub fn ticks_for(&self, seconds: f64) -> u64 {
        crate::scenario::tick_at(seconds, self.cfg.controller.rate_hz)
    }

    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<R> {
        &self.ctrl
    }

    /// The measurement chain.
    pub fn sensors(&self) -> &MeasurementChain {
        &self.chain
    }
}

/// A [`Simulation`] of either precision, chosen at run time ([`Scalar`]), for the front ends
/// that take the precision as a value. Each method is the variant's.
#[derive(Debug, Clone, PartialEq)]
// The variants differ by the controller's size (both are tens of KB); there is no heap to box in.
#[allow(clippy::large_enum_variant)]
pub enum AnySimulation {
    /// The `f64` controller.
    F64(Simulation),
    /// The `f32` controller and reference robot.
    F32(Simulation<f32>),
}

macro_rules! either {
    ($self:expr, $s:ident => $e:expr) => {
        match $self {
            AnySimulation::F64($s) => $e,
            AnySimulation::F32($s) => $e,
        }
    };
}

impl AnySimulation {
    /// [`Simulation::with_precision`] in precision `scalar`.
    pub fn new(cfg: SimConfig, scenario: &Scenario, scalar: Scalar) -> Result<Self> {
        Ok(match scalar {
            Scalar::F64 => Self::F64(Simulation::new(cfg, scenario)?),
            Scalar::F32 => Self::F32(Simulation::with_precision(cfg, scenario)?),
        })
    }

    /// The controller's precision.
    pub fn precision(&self) -> Scalar {
        match self {
            Self::F64(_) => Scalar::F64,
            Self::F32(_) => Scalar::F32,
        }
    }

    /// [`Simulation::step`].
    #[inline]
    pub fn step(&mut self) -> Record {
        either!(self, s => s.step())
    }

    /// [`Simulation::reset`].
    pub fn reset(&mut self) {
        either!(self, s => s.reset())
    }

    /// [`Simulation::fault_tick`].
    pub fn fault_tick(&self) -> Option<u64> {
        either!(self, s => s.fault_tick())
    }

    /// Times the controller latched its fault since construction.
    pub fn fault_count(&self) -> u32 {
        either!(self, s => s.controller().fault_count())
    }

    /// [`Simulation::tick`].
    pub fn tick(&self) -> u64 {
        either!(self, s => s.tick())
    }

    /// [`Simulation::time`], s.
    pub fn time(&self) -> f64 {
        either!(self, s => s.time())
    }

    /// [`Simulation::dt`], s.
    pub fn dt(&self) -> f64 {
        either!(self, s => s.dt())
    }

    /// [`Simulation::ticks_for`].
    pub fn ticks_for(&self, seconds: f64) -> u64 {
        either!(self, s => s.ticks_for(seconds))
    }

    /// [`Simulation::config`].
    pub fn config(&self) -> &SimConfig {
        either!(self, s => s.config())
    }

    /// [`Simulation::scenario`].
    pub fn scenario(&self) -> &Scenario {
        either!(self, s => s.scenario())
    }

    /// [`Simulation::plant`].
    pub fn plant(&self) -> &Plant {
        either!(self, s => s.plant())
    }
}
