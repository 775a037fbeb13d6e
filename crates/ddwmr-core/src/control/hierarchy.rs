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
use super::kinematic::{self, Geometry, KinematicGains, Wheelbase};
use super::rates::{Level, RateCounters, RateGroups};
use super::switched::{self, CurrentCoef};
use super::{PiGains, Tracking};
use crate::error::{positive, Result};
use crate::params::{AverageGains, DerivativeConfig, OmegaRefDot, Params, SwitchedGains, UpperGains};
use crate::pose::{Pose, Trig};
use crate::real::{Accumulator, Real, Sum};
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

/// What the controller reads each tick. Index 0 = right, 1 = left. Sensors produce it in `f64`
/// (the simulated plant's ideal ones: [`PlantState::measurement`](crate::plant::PlantState::measurement));
/// a single-precision controller reads it rounded to `f32` ([`cast`](Self::cast), at the I/O
/// seam). The controllers never see the plant itself.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement<R = f64> {
    /// Robot pose.
    pub pose: Pose<R>,
    /// Wheel speeds ω_j, rad/s.
    pub omega: [R; 2],
    /// Converter output voltages v_j, V.
    pub v: [R; 2],
    /// Inductor currents i_j, A.
    pub i: [R; 2],
}

impl<R: Real> Measurement<R> {
    /// Every value rounded to precision `S` (the I/O seam's conversion; the identity for
    /// `S` = `R`).
    #[inline(always)]
    pub fn cast<S: Real>(&self) -> Measurement<S> {
        Measurement {
            pose: self.pose.cast(),
            omega: PerWheel(self.omega).cast().0,
            v: PerWheel(self.v).cast().0,
            i: PerWheel(self.i).cast().0,
        }
    }
}

/// Saturation bit: ϑ_r clamped.
pub const SAT_THETA_R: u8 = 1;
/// Saturation bit: ϑ_l clamped.
pub const SAT_THETA_L: u8 = 2;
/// Saturation bit: u_av,r clamped.
pub const SAT_DUTY_R: u8 = 4;
/// Saturation bit: u_av,l clamped.
pub const SAT_DUTY_L: u8 = 8;

/// Every signal the controller produced on the last tick (levels that did not run hold theirs),
/// in the controller's precision.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Signals<R = f64> {
    /// Tracking errors e1, e2, e3 of eq. 4.
    pub e: [R; 3],
    /// Wheel speed references ω_j* (eq. 8–9), rad/s.
    pub omega_ref: [R; 2],
    /// ω̇_j* used by the medium level, rad/s².
    pub omega_ref_dot: [R; 2],
    /// Voltage references ϑ_j = v_j* (eq. 19, clamped to [0, E]), V.
    pub theta: [R; 2],
    /// Switched: reference current i*_j (A). Average: duty u_av,j ∈ [0, 1].
    pub low: [R; 2],
    /// Switch states u_j ∈ {0, 1}.
    pub u: [R; 2],
    /// Saturation bits (`SAT_*`).
    pub saturation: u8,
    /// Safe state latched.
    pub fault: bool,
}

impl<R: Real> Signals<R> {
    /// The signals as `f64` (exact; the identity for an `f64` controller).
    #[inline(always)]
    pub fn to_f64(&self) -> Signals {
        let w = |a: [R; 2]| PerWheel(a).cast::<f64>().0;
        Signals {
            e: self.e.map(R::to_f64),
            omega_ref: w(self.omega_ref),
            omega_ref_dot: w(self.omega_ref_dot),
            theta: w(self.theta),
            low: w(self.low),
            u: w(self.u),
            saturation: self.saturation,
            fault: self.fault,
        }
    }
}

/// Everything designed at construction, in `f64` and then rounded to the controller's scalar
/// once.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Design<R: Real> {
    kind: ControllerKind,
    wheelbase: Wheelbase<R>,
    gains: KinematicGains<R>,
    // Per-wheel quantities side by side (lane 0 = right), shared gains in both lanes: the
    // medium and low levels run both wheels with one lane-wise operation each.
    speed_pi: PiGains<PerWheel<R>>,
    motor: MotorCoef<PerWheel<R>>,
    geometry: Geometry<R>,
    e_max: PerWheel<R>,
    current: CurrentCoef<PerWheel<R>>,
    voltage_pi: PiGains<PerWheel<R>>,
    hysteresis: R,
    duty: DutyCoef<PerWheel<R>>,
    betas: Betas<PerWheel<R>>,
    analytic: bool,
    coef_m: DerivCoef<PerWheel<R>>,
    coef_l: DerivCoef<PerWheel<R>>,
    dt_m: PerWheel<R>,
    dt_l: PerWheel<R>,
    rates: RateGroups,
    /// Every level at the base rate (the default): the counters can be skipped.
    base_rate_only: bool,
}

/// Both wheels' controller states, lane 0 = right. The integrals are [`Sum`]s: plain sums in
/// `f64`, compensated in `f32` (docs/model.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct WheelStates<R: Real> {
    int_w: Sum<PerWheel<R>>,
    d_wref: DirtyDerivative<PerWheel<R>>,
    int_v: Sum<PerWheel<R>>,
    d_vref: DirtyDerivative<PerWheel<R>>,
    d_vref_dot: DirtyDerivative<PerWheel<R>>,
    d_v: DirtyDerivative<PerWheel<R>>,
    sd: [SigmaDelta<R>; 2],
}

/// `bits` with the right wheel's flag `right_bit` (the left's is the next bit up) set to `sat`.
#[inline(always)]
fn set_bits(bits: u8, right_bit: u8, sat: [bool; 2]) -> u8 {
    (bits & !(right_bit | right_bit << 1))
        | (u8::from(sat[0]) * right_bit)
        | (u8::from(sat[1]) * (right_bit << 1))
}

/// A hierarchical controller: allocation-free, panic-free, constant work per [`update`].
/// `R` is the scalar it computes in: `f64` (the default: [`Controller::new`]) or `f32`
/// ([`Controller::<f32>::with_precision`](Controller::with_precision)), for cores with a
/// single-precision FPU only (docs/model.md §10).
///
/// [`update`]: Controller::update
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controller<R: Real = f64> {
    d: Design<R>,
    counters: RateCounters,
    w: WheelStates<R>,
    out: Signals<R>,
    faults: u32,
}

impl Controller {
    /// Designs the double-precision controller from `cfg` (validates everything).
    pub fn new(cfg: &ControllerConfig) -> Result<Self> {
        Self::with_precision(cfg)
    }
}

impl<R: Real> Controller<R> {
    /// Designs the controller of scalar `R` from `cfg` (validates everything). The design is
    /// computed in `f64` and rounded to `R` once; with `R` = `f64` this is [`Controller::new`].
    pub fn with_precision(cfg: &ControllerConfig) -> Result<Self> {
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
        let lanes = |v: f64| PerWheel::splat(R::from_f64(v));
        let dt_m = rates.period(Level::Medium, dt);
        let dt_l = rates.period(Level::Low, dt);
        let d = Design {
            kind: cfg.kind,
            wheelbase: Wheelbase::of(&p.robot).cast(),
            gains: KinematicGains::of(&upper).cast(),
            geometry: Geometry::of(&p.robot).cast(),
            speed_pi: PiGains { kp: lanes(kp_w), ki: lanes(ki_w) },
            motor: {
                let [r, l] = p.motor.map(|m| MotorCoef::new(m.tau, m.k));
                MotorCoef::paired(&r, &l)
            },
            e_max: PerWheel::new(p.buck[0].e, p.buck[1].e).cast(),
            current: {
                let [r, l] = p.buck.map(|b| CurrentCoef::new(b.c, b.r));
                CurrentCoef::paired(&r, &l)
            },
            voltage_pi: PiGains { kp: lanes(sw.kp), ki: lanes(sw.ki) },
            hysteresis: R::from_f64(sw.hysteresis),
            duty: {
                let [r, l] = p.buck.map(|b| DutyCoef::new(b.l, b.c, b.r, b.e));
                DutyCoef::paired(&r, &l)
            },
            betas: Betas::of(&av).splat(),
            analytic: der.omega_ref_dot == OmegaRefDot::Analytic,
            coef_m: DerivCoef::new(der.td, dt_m),
            coef_l: DerivCoef::new(der.td, dt_l),
            dt_m: lanes(dt_m),
            dt_l: lanes(dt_l),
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
    pub fn signals(&self) -> &Signals<R> {
        &self.out
    }

    /// One base tick: runs the levels whose rate group fires and returns the switch states with
    /// every intermediate signal. `reference` is the reference robot's pose and `refs` its
    /// velocities at this tick.
    #[inline]
    pub fn update(&mut self, m: &Measurement<R>, reference: &Pose<R>, refs: &RefSample<R>) -> Signals<R> {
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
        m: &Measurement<R>,
        trig: Trig<R>,
        reference: &Pose<R>,
        reference_trig: Trig<R>,
        refs: &RefSample<R>,
    ) -> &Signals<R> {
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
                let body = kinematic::body_velocity_of(m.omega, d.wheelbase);
                let e_dot = kinematic::error_rates_with(s.e, e3, body, *refs, *g);
                // Geometry rebuilt here, not `d.geometry`: keeping that live across this rarely
                // taken branch costs the common path a register spill (callgrind: 5 instructions).
                let geometry = Geometry::of_wheelbase(d.wheelbase);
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
                integral: w.int_w.value(),
            };
            let raw = flatness::voltage(speed, d.motor, d.speed_pi);
            let theta = raw.clamp(PerWheel::splat(R::ZERO), d.e_max);
            let sat = [theta.0[0] != raw.0[0], theta.0[1] != raw.0[1]];
            s.saturation = set_bits(s.saturation, SAT_THETA_R, sat);
            w.int_w = w.int_w.plus_unless((omega - omega_ref) * d.dt_m, sat);
            s.theta = theta.0;
        }

        if fire[Level::Low as usize] {
            let theta = PerWheel(s.theta);
            let v = PerWheel(m.v);
            match d.kind {
                ControllerKind::Switched => {
                    let vd = w.d_vref.update(theta, &d.coef_l);
                    let voltage = Tracking {
                        signal: v,
                        reference: theta,
                        reference_dot: vd,
                        integral: w.int_v.value(),
                    };
                    let i_ref = switched::current_ref(voltage, d.current, d.voltage_pi);
                    let sigma = PerWheel(m.i) - i_ref;
                    s.u = [
                        switched::switch(sigma.0[0], d.hysteresis, s.u[0]),
                        switched::switch(sigma.0[1], d.hysteresis, s.u[1]),
                    ];
                    s.low = i_ref.0;
                    w.int_v.add((theta - v) * d.dt_l);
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
                        integral: w.int_v.value(),
                    };
                    let raw = duty(x, &d.duty, d.betas);
                    let ua = raw.clamp(PerWheel::splat(R::ZERO), PerWheel::splat(R::ONE));
                    let sat = [ua.0[0] != raw.0[0], ua.0[1] != raw.0[1]];
                    s.saturation = set_bits(s.saturation, SAT_DUTY_R, sat);
                    w.int_v = w.int_v.plus_unless((v - theta) * d.dt_l, sat);
                    s.low = ua.0;
                }
            }
        }
        if d.kind == ControllerKind::Average {
            // The modulator runs at the base rate whatever the low level's rate.
            s.u = [w.sd[0].step(s.low[0]), w.sd[1].step(s.low[1])];
        }

        // One sum of every input and output is finite iff each term is (an overflow of the
        // sum is a fault too); lane-wise, both wheels at once. Exact per-term checks cost more
        // (measured: is_finite on each term +49 instructions a step, a lane-wise sum of x − x
        // +18; docs/mutants.md).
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
