//! The two hierarchical controllers: shared high (kinematic) and medium (flatness) levels, and
//! either the switched (sliding mode + PI) or the average (flatness + sigma-delta) low level.
//! Both are designed from the nominal parameters only.
//!
//! Discretisation choices the paper leaves open (docs/model.md §5):
//! - integrals are explicit rectangles: the value used at tick k is Σ_{m<k} e_m·T_level;
//! - ω̇*, v̇*, v̈* and the measured v̇ come from dirty derivatives (see [`derivative`](super::derivative)) at the
//!   rate of the level that uses them; ω̇* may instead be analytic ([`OmegaRefDot::Analytic`]);
//! - ϑ is clamped to [0, E_nominal] and u_av to [0, 1]; the integral of a clamped level is
//!   frozen while it is clamped (anti-windup);
//! - a non-finite measurement or command latches the safe state (u = 0 on both converters,
//!   every signal zeroed) until [`Controller::reset`]; it is counted and flagged.

use super::average::{duty, Betas, DutyCoef, DutyInput, SigmaDelta};
use super::derivative::{DerivCoef, DirtyDerivative};
use super::flatness::{self, MotorCoef};
use super::kinematic::{self, Geometry, KinematicGains};
use super::rates::{Level, RateCounters, RateGroups};
use super::switched::{self, CurrentCoef};
use super::{PiGains, Tracking};
use crate::error::{positive, Result};
use crate::params::{AverageGains, DerivativeConfig, OmegaRefDot, Params, Robot, SwitchedGains, UpperGains};
use crate::pose::{Pose, Trig};
use crate::trajectory::RefSample;
use crate::wheels::PerWheel;

/// Which low level (and gain set) the hierarchy uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerKind {
    /// Sliding mode + PI on the converter (the paper's contribution).
    #[default]
    Switched,
    /// Average flatness control + sigma-delta (the paper's baseline, its ref. \[7\]).
    Average,
}

/// Everything a controller is built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Which hierarchy.
    pub kind: ControllerKind,
    /// Nominal parameters the controller is designed from (never the perturbed plant values).
    pub nominal: Params,
    /// Gains used when `kind` is switched.
    pub switched: SwitchedGains,
    /// Gains used when `kind` is average.
    pub average: AverageGains,
    /// Derivative options.
    pub derivatives: DerivativeConfig,
    /// Rate group layout.
    pub rates: RateGroups,
    /// Base rate, Hz.
    pub rate_hz: f64,
}

impl ControllerConfig {
    /// The high- and medium-level gains of the hierarchy `kind` selects.
    pub fn upper_gains(&self) -> UpperGains {
        match self.kind {
            ControllerKind::Switched => self.switched.upper,
            ControllerKind::Average => self.average.upper,
        }
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            kind: ControllerKind::Switched,
            nominal: Params::default(),
            switched: SwitchedGains::default(),
            average: AverageGains::default(),
            derivatives: DerivativeConfig::default(),
            rates: RateGroups::default(),
            rate_hz: 50_000.0,
        }
    }
}

/// What the controller reads each tick. Index 0 = right, 1 = left. Sensors produce it (the
/// simulated plant's ideal ones: [`PlantState::measurement`](crate::plant::PlantState::measurement));
/// the controllers never see the plant itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// Robot pose.
    pub pose: Pose,
    /// Wheel speeds ω_j, rad/s.
    pub omega: [f64; 2],
    /// Converter output voltages v_j, V.
    pub v: [f64; 2],
    /// Inductor currents i_j, A.
    pub i: [f64; 2],
}

/// Saturation bit: ϑ_r clamped.
pub const SAT_THETA_R: u8 = 1;
/// Saturation bit: ϑ_l clamped.
pub const SAT_THETA_L: u8 = 2;
/// Saturation bit: u_av,r clamped.
pub const SAT_DUTY_R: u8 = 4;
/// Saturation bit: u_av,l clamped.
pub const SAT_DUTY_L: u8 = 8;

/// Every signal the controller produced on the last tick (levels that did not run hold theirs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Signals {
    /// Tracking errors e1, e2, e3 of eq. 4.
    pub e: [f64; 3],
    /// Wheel speed references ω_j* (eq. 8–9), rad/s.
    pub omega_ref: [f64; 2],
    /// ω̇_j* used by the medium level, rad/s².
    pub omega_ref_dot: [f64; 2],
    /// Voltage references ϑ_j = v_j* (eq. 19, clamped to [0, E]), V.
    pub theta: [f64; 2],
    /// Switched: reference current i*_j (A). Average: duty u_av,j ∈ [0, 1].
    pub low: [f64; 2],
    /// Switch states u_j ∈ {0, 1}.
    pub u: [f64; 2],
    /// Saturation bits (`SAT_*`).
    pub saturation: u8,
    /// Safe state latched.
    pub fault: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Design {
    kind: ControllerKind,
    robot: Robot,
    gains: KinematicGains,
    // Per-wheel quantities side by side (lane 0 = right), shared gains in both lanes: the
    // medium and low levels run both wheels with one lane-wise operation each.
    speed_pi: PiGains<PerWheel>,
    motor: MotorCoef<PerWheel>,
    geometry: Geometry,
    e_max: PerWheel,
    current: CurrentCoef<PerWheel>,
    voltage_pi: PiGains<PerWheel>,
    hysteresis: f64,
    duty: DutyCoef<PerWheel>,
    betas: Betas<PerWheel>,
    analytic: bool,
    coef_m: DerivCoef<PerWheel>,
    coef_l: DerivCoef<PerWheel>,
    dt_m: PerWheel,
    dt_l: PerWheel,
    rates: RateGroups,
    /// Every level at the base rate (the default): the counters can be skipped.
    base_rate_only: bool,
}

/// Both wheels' controller states, lane 0 = right.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct WheelStates {
    int_w: PerWheel,
    d_wref: DirtyDerivative<PerWheel>,
    int_v: PerWheel,
    d_vref: DirtyDerivative<PerWheel>,
    d_vref_dot: DirtyDerivative<PerWheel>,
    d_v: DirtyDerivative<PerWheel>,
    sd: [SigmaDelta; 2],
}

/// `bits` with the right wheel's flag `right_bit` (the left's is the next bit up) set to `sat`.
#[inline(always)]
fn set_bits(bits: u8, right_bit: u8, sat: [bool; 2]) -> u8 {
    (bits & !(right_bit | right_bit << 1))
        | (u8::from(sat[0]) * right_bit)
        | (u8::from(sat[1]) * (right_bit << 1))
}

/// Anti-windup: `integral + delta` in the lanes not saturated, `integral` unchanged in the others.
#[inline(always)]
fn add_unless(integral: PerWheel, delta: PerWheel, sat: [bool; 2]) -> PerWheel {
    let sum = integral + delta;
    PerWheel([if sat[0] { integral.0[0] } else { sum.0[0] }, if sat[1] { integral.0[1] } else { sum.0[1] }])
}

/// A hierarchical controller: allocation-free, panic-free, constant work per [`update`].
///
/// [`update`]: Controller::update
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller {
    d: Design,
    counters: RateCounters,
    w: WheelStates,
    out: Signals,
    faults: u32,
}

impl Controller {
    /// Designs the controller from `cfg` (validates everything).
    pub fn new(cfg: &ControllerConfig) -> Result<Self> {
        let p = Params::new(cfg.nominal.robot, cfg.nominal.motor, cfg.nominal.buck)?;
        let sw = SwitchedGains::new(
            cfg.switched.upper,
            cfg.switched.kp,
            cfg.switched.ki,
            cfg.switched.hysteresis,
        )?;
        let av = AverageGains::new(cfg.average.upper, cfg.average.a2, cfg.average.xi2, cfg.average.wn2)?;
        let der = DerivativeConfig::new(cfg.derivatives.td, cfg.derivatives.omega_ref_dot)?;
        let rates = RateGroups::new(cfg.rates.divisor, cfg.rates.phase)?;
        let dt = 1.0 / positive("rate_hz", cfg.rate_hz)?;
        crate::params::derived("rate_hz", cfg.rate_hz, dt, "dt = 1/rate_hz", false)?;
        let upper = match cfg.kind {
            ControllerKind::Switched => sw.upper,
            ControllerKind::Average => av.upper,
        };
        let (kp_w, ki_w) = upper.kp_ki();
        let dt_m = rates.period(Level::Medium, dt);
        let dt_l = rates.period(Level::Low, dt);
        let d = Design {
            kind: cfg.kind,
            robot: p.robot,
            gains: KinematicGains::of(&upper),
            geometry: Geometry::of(&p.robot),
            speed_pi: PiGains { kp: PerWheel::splat(kp_w), ki: PerWheel::splat(ki_w) },
            motor: {
                let [r, l] = p.motor.map(|m| MotorCoef::new(m.tau, m.k));
                MotorCoef::paired(&r, &l)
            },
            e_max: PerWheel::new(p.buck[0].e, p.buck[1].e),
            current: {
                let [r, l] = p.buck.map(|b| CurrentCoef::new(b.c, b.r));
                CurrentCoef::paired(&r, &l)
            },
            voltage_pi: PiGains { kp: PerWheel::splat(sw.kp), ki: PerWheel::splat(sw.ki) },
            hysteresis: sw.hysteresis,
            duty: {
                let [r, l] = p.buck.map(|b| DutyCoef::new(b.l, b.c, b.r, b.e));
                DutyCoef::paired(&r, &l)
            },
            betas: Betas::of(&av).splat(),
            analytic: der.omega_ref_dot == OmegaRefDot::Analytic,
            coef_m: DerivCoef::new(der.td, dt_m),
            coef_l: DerivCoef::new(der.td, dt_l),
            dt_m: PerWheel::splat(dt_m),
            dt_l: PerWheel::splat(dt_l),
            rates,
            base_rate_only: rates == RateGroups::default(),
        };
        Ok(Self {
            d,
            counters: RateCounters::new(&rates),
            w: Default::default(),
            out: Signals::default(),
            faults: 0,
        })
    }

    /// Back to the initial state (clears the fault latch, keeps the fault count).
    pub fn reset(&mut self) {
        self.counters = RateCounters::new(&self.d.rates);
        self.w = Default::default();
        self.out = Signals::default();
    }

    /// How many times the safe state was entered (a non-finite measurement or command).
    pub fn fault_count(&self) -> u32 {
        self.faults
    }

    /// The hierarchy.
    pub fn kind(&self) -> ControllerKind {
        self.d.kind
    }

    /// The last tick's signals.
    pub fn signals(&self) -> &Signals {
        &self.out
    }

    /// One base tick: runs the levels whose rate group fires and returns the switch states with
    /// every intermediate signal. `reference` is the reference robot's pose and `refs` its
    /// velocities at this tick.
    #[inline]
    pub fn update(&mut self, m: &Measurement, reference: &Pose, refs: &RefSample) -> Signals {
        *self.update_with_trig(m, Trig::of(m.pose.phi), reference, Trig::of(reference.phi), refs)
    }

    /// [`update`](Self::update) with sin and cos of the measured heading φ and the reference
    /// heading φ* supplied (the simulation carries them along with the poses); returns the
    /// signals in place (no copy).
    ///
    /// A non-finite measurement is caught by the same check as a non-finite result, after the
    /// levels ran on it: what they computed is discarded and the safe state latched.
    // Always: the closed loop instantiates its step twice (with and without the measurement
    // chain), and the inliner would otherwise leave both copies a call.
    #[inline(always)]
    pub fn update_with_trig(
        &mut self,
        m: &Measurement,
        trig: Trig,
        reference: &Pose,
        reference_trig: Trig,
        refs: &RefSample,
    ) -> &Signals {
        if self.out.fault {
            return &self.out;
        }
        let d = &self.d;
        let fire = if d.base_rate_only { [true; 3] } else { self.counters.tick(&d.rates) };
        let s = &mut self.out;
        let g = &d.gains;

        if fire[Level::High as usize] {
            s.e = kinematic::errors_with(&m.pose, reference, g.k2, g.alpha, trig);
            // e3 = φ* − φ, so its sin and cos follow from the two headings' without libm.
            let e3 = reference_trig.minus(trig);
            s.omega_ref = kinematic::wheel_speed_refs_with(s.e, e3, *refs, *g, d.geometry);
            if d.analytic {
                let body = kinematic::body_velocity(m.omega, &d.robot);
                let e_dot = kinematic::error_rates_with(s.e, e3, body, *refs, *g);
                // Geometry rebuilt here, not `d.geometry`: keeping that live across this rarely
                // taken branch costs the common path a register spill (callgrind: 5 instructions).
                let geometry = Geometry::of(&d.robot);
                s.omega_ref_dot = kinematic::wheel_speed_ref_rates_with(s.e, e3, e_dot, *refs, *g, geometry);
            }
        }

        let w = &mut self.w;
        if fire[Level::Medium as usize] {
            let omega = PerWheel(m.omega);
            let omega_ref = PerWheel(s.omega_ref);
            if !d.analytic {
                s.omega_ref_dot = w.d_wref.update(omega_ref, &d.coef_m).0;
            }
            let speed = Tracking {
                signal: omega,
                reference: omega_ref,
                reference_dot: PerWheel(s.omega_ref_dot),
                integral: w.int_w,
            };
            let raw = flatness::voltage(speed, d.motor, d.speed_pi);
            let theta = raw.clamp(PerWheel::splat(0.0), d.e_max);
            let sat = [theta.0[0] != raw.0[0], theta.0[1] != raw.0[1]];
            s.saturation = set_bits(s.saturation, SAT_THETA_R, sat);
            w.int_w = add_unless(w.int_w, (omega - omega_ref) * d.dt_m, sat);
            s.theta = theta.0;
        }

        if fire[Level::Low as usize] {
            let theta = PerWheel(s.theta);
            let v = PerWheel(m.v);
            match d.kind {
                ControllerKind::Switched => {
                    let vd = w.d_vref.update(theta, &d.coef_l);
                    let voltage =
                        Tracking { signal: v, reference: theta, reference_dot: vd, integral: w.int_v };
                    let i_ref = switched::current_ref(voltage, d.current, d.voltage_pi);
                    let sigma = PerWheel(m.i) - i_ref;
                    s.u = [
                        switched::switch(sigma.0[0], d.hysteresis, s.u[0]),
                        switched::switch(sigma.0[1], d.hysteresis, s.u[1]),
                    ];
                    s.low = i_ref.0;
                    w.int_v += (theta - v) * d.dt_l;
                }
                ControllerKind::Average => {
                    let vd = w.d_vref.update(theta, &d.coef_l);
                    let vdd = w.d_vref_dot.update(vd, &d.coef_l);
                    let v_dot = w.d_v.update(v, &d.coef_l);
                    let x = DutyInput {
                        v,
                        v_dot,
                        v_ref: theta,
                        v_ref_dot: vd,
                        v_ref_ddot: vdd,
                        integral: w.int_v,
                    };
                    let raw = duty(x, &d.duty, d.betas);
                    let ua = raw.clamp(PerWheel::splat(0.0), PerWheel::splat(1.0));
                    let sat = [ua.0[0] != raw.0[0], ua.0[1] != raw.0[1]];
                    s.saturation = set_bits(s.saturation, SAT_DUTY_R, sat);
                    w.int_v = add_unless(w.int_v, (v - theta) * d.dt_l, sat);
                    s.low = ua.0;
                }
            }
        }
        if d.kind == ControllerKind::Average {
            // The modulator runs at the base rate whatever the low level's rate.
            s.u = [w.sd[0].step(s.low[0]), w.sd[1].step(s.low[1])];
        }

        // One sum of every input and output is finite iff each term is (an overflow of the
        // sum is a fault too); lane-wise, both wheels at once.
        let p = m.pose;
        let wheels = PerWheel(m.omega)
            + PerWheel(m.v)
            + PerWheel(m.i)
            + PerWheel(s.omega_ref)
            + PerWheel(s.omega_ref_dot)
            + PerWheel(s.theta)
            + PerWheel(s.low);
        if !(wheels.sum() + p.x + p.y + p.phi + s.e[0] + s.e[1] + s.e[2]).is_finite() {
            self.trip();
        }
        &self.out
    }

    /// Enters the safe state: both switches open, every signal zeroed (none is trustworthy).
    #[cold]
    fn trip(&mut self) {
        self.faults = self.faults.saturating_add(1);
        self.out = Signals { fault: true, ..Signals::default() };
    }
}
