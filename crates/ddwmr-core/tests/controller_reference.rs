//! `Controller::update` against the paper's equations, tick by tick, for both hierarchies.
//!
//! The reference below is written from the equations (eq. 4, 8–9 and their time derivative,
//! 19, 21, 25, 29–30, 28, 43–44, the sigma-delta modulator) and the discretisation choices of
//! docs/model.md §5 (rectangle integrals, backward-Euler dirty derivatives, the clamps and their
//! anti-windup, the rate groups' zero-order hold), using no code of the core. The gains of the
//! default runs are typed in from the paper (§3.2 items 5 and 6), so a changed default gain, a
//! wrong term in a law or a wrong wiring between the levels (an integral with the wrong sign,
//! period or scale, a derivative fed the wrong signal, a level firing on the wrong tick) makes
//! some signal differ. The measurements are scripted (not a closed loop), chosen so that ϑ and
//! u_av saturate on some ticks and not on others, and the switching surface changes sign.
//!
//! The controller computes sin and cos its own way (and φ* − φ by angle subtraction), so values
//! are compared to 1e-9 relative; the switch states are compared exactly.

use ddwmr_core::trajectory::RefSample;
use ddwmr_core::{
    AverageGains, Controller, ControllerConfig, ControllerKind, OmegaRefDot, Params, Pose, RateGroups,
    Signals, SwitchedGains, UpperGains,
};

const RATE_HZ: f64 = 50_000.0;
const TD: f64 = 1e-3;

/// The gains a reference run uses, with the hierarchy.
#[derive(Clone, Copy)]
struct Gains {
    average: bool,
    k1: f64,
    k2: f64,
    k3: f64,
    zeta1: f64,
    wn1: f64,
    // Switched low level.
    kp_v: f64,
    ki_v: f64,
    h: f64,
    // Average low level.
    a2: f64,
    xi2: f64,
    wn2: f64,
}

/// §3.2 item 5.
const SWITCHED: Gains = Gains {
    average: false,
    k1: 3.0,
    k2: 2.0,
    k3: 3.0,
    zeta1: 0.4,
    wn1: 10.0,
    kp_v: 45.0,
    ki_v: 100.0,
    h: 0.0,
    a2: f64::NAN,
    xi2: f64::NAN,
    wn2: f64::NAN,
};

/// §3.2 item 6.
const AVERAGE: Gains = Gains {
    average: true,
    k1: 15.0,
    k2: 2.0,
    k3: 20.0,
    zeta1: 3.0,
    wn1: 20.0,
    kp_v: f64::NAN,
    ki_v: f64::NAN,
    h: f64::NAN,
    a2: 180.0,
    xi2: 150.0,
    wn2: 400.0,
};

/// Backward-Euler dirty derivative s/(T_d·s + 1), state primed with the first sample.
#[derive(Default, Clone, Copy)]
struct Dirty {
    z: Option<f64>,
}

impl Dirty {
    fn update(&mut self, x: f64, dt: f64) -> f64 {
        let z = self.z.unwrap_or(x);
        let d = (x - z) / (TD + dt);
        self.z = Some(x - TD * d);
        d
    }
}

#[derive(Default, Clone, Copy)]
struct Wheel {
    int_w: f64,
    d_wref: Dirty,
    int_v: f64,
    d_vref: Dirty,
    d_vref_dot: Dirty,
    d_v: Dirty,
    acc: f64,
}

/// What the reference reads each tick (the same values the controller gets).
#[derive(Clone, Copy)]
struct Input {
    pose: Pose,
    omega: [f64; 2],
    v: [f64; 2],
    i: [f64; 2],
    reference: Pose,
    refs: RefSample,
}

struct Reference {
    g: Gains,
    p: Params,
    analytic: bool,
    divisor: [u32; 3],
    phase: [u32; 3],
    tick: u32,
    w: [Wheel; 2],
    out: Signals,
}

impl Reference {
    fn new(g: Gains, analytic: bool, divisor: [u32; 3], phase: [u32; 3]) -> Self {
        Self {
            g,
            p: Params::default(),
            analytic,
            divisor,
            phase,
            tick: 0,
            w: [Wheel::default(); 2],
            out: Signals::default(),
        }
    }

    /// The wheel speeds' ripple that has ϑ clamped on some ticks (k_p differs 15-fold).
    fn ripple(&self) -> f64 {
        if self.g.average {
            5.0
        } else {
            12.0
        }
    }

    fn fires(&self, level: usize) -> bool {
        self.tick >= self.phase[level] && (self.tick - self.phase[level]).is_multiple_of(self.divisor[level])
    }

    fn update(&mut self, m: &Input) -> Signals {
        let g = self.g;
        let dt = 1.0 / RATE_HZ;
        let (dt_m, dt_l) = (f64::from(self.divisor[1]) * dt, f64::from(self.divisor[2]) * dt);
        let (r, l) = (self.p.robot.r, self.p.robot.l);
        let alpha = 1.0 / g.k3;
        let fire = [self.fires(0), self.fires(1), self.fires(2)];
        self.tick += 1;
        let s = &mut self.out;

        if fire[0] {
            // Eq. 4 (Δ = reference − robot, rotated into the robot's frame by φ).
            let phi = m.pose.phi;
            let (dx, dy, dphi) = (m.reference.x - m.pose.x, m.reference.y - m.pose.y, m.reference.phi - phi);
            let e1 = g.k2 * (phi.cos() * dx + phi.sin() * dy);
            let e2 = g.k2 * (-phi.sin() * dx + phi.cos() * dy) + alpha * dphi;
            let e3 = dphi;
            s.e = [e1, e2, e3];
            // Eq. 8–9.
            let q = m.refs;
            let common = q.v * e3.cos() + g.k1 * e1;
            let turn = l * g.k2 * q.v * e2 + l * (q.w + g.k3 * e3.sin());
            s.omega_ref = [(common + turn) / r, (common - turn) / r];
            if self.analytic {
                // Eq. 2 for the body velocities, eq. 5 for the error rates, then the time
                // derivative of eq. 8–9 along them.
                let v = r * (m.omega[0] + m.omega[1]) / 2.0;
                let w = r * (m.omega[0] - m.omega[1]) / (2.0 * l);
                let de1 = -g.k2 * v + (e2 - alpha * e3) * w + g.k2 * q.v * e3.cos();
                let de2 = -(e1 + alpha) * w + g.k2 * q.v * e3.sin() + alpha * q.w;
                let de3 = q.w - w;
                let common = q.v_dot * e3.cos() - q.v * e3.sin() * de3 + g.k1 * de1;
                let turn = l * g.k2 * (q.v_dot * e2 + q.v * de2) + l * (q.w_dot + g.k3 * e3.cos() * de3);
                s.omega_ref_dot = [(common + turn) / r, (common - turn) / r];
            }
        }

        if fire[1] {
            // Eq. 19 and 21 with k_p = 2ζ1ω_n1, k_i = ω_n1² (eq. 25), ζ = 1/τ, φ = K/τ (eq. 13).
            let (kp, ki) = (2.0 * g.zeta1 * g.wn1, g.wn1 * g.wn1);
            let mut sat = [false; 2];
            for j in 0..2 {
                let wh = &mut self.w[j];
                if !self.analytic {
                    s.omega_ref_dot[j] = wh.d_wref.update(s.omega_ref[j], dt_m);
                }
                let (om, om_ref) = (m.omega[j], s.omega_ref[j]);
                let delta = s.omega_ref_dot[j] - kp * (om - om_ref) - ki * wh.int_w;
                let motor = self.p.motor[j];
                let raw = (delta + om / motor.tau) / (motor.k / motor.tau);
                let theta = raw.clamp(0.0, self.p.buck[j].e);
                sat[j] = theta != raw;
                if !sat[j] {
                    wh.int_w += (om - om_ref) * dt_m;
                }
                s.theta[j] = theta;
            }
            s.saturation = (s.saturation & !3) | u8::from(sat[0]) | (2 * u8::from(sat[1]));
        }

        if fire[2] {
            let mut sat = [false; 2];
            for j in 0..2 {
                let wh = &mut self.w[j];
                let b = self.p.buck[j];
                let (theta, v) = (s.theta[j], m.v[j]);
                if g.average {
                    // Eq. 43–44.
                    let vd = wh.d_vref.update(theta, dt_l);
                    let vdd = wh.d_vref_dot.update(vd, dt_l);
                    let v_dot = wh.d_v.update(v, dt_l);
                    let b2 = g.a2 + 2.0 * g.xi2 * g.wn2;
                    let b1 = 2.0 * g.xi2 * g.wn2 * g.a2 + g.wn2 * g.wn2;
                    let b0 = g.a2 * g.wn2 * g.wn2;
                    let eta = vdd - b2 * (v_dot - vd) - b1 * (v - theta) - b0 * wh.int_v;
                    let raw = b.l * b.c / b.e * eta + b.l / (b.r * b.e) * v_dot + v / b.e;
                    let ua = raw.clamp(0.0, 1.0);
                    sat[j] = ua != raw;
                    if !sat[j] {
                        wh.int_v += (v - theta) * dt_l;
                    }
                    s.low[j] = ua;
                } else {
                    // Eq. 29–30 and the switching law of eq. 28 (u = 0 for s ≥ h, 1 for s < −h).
                    let vd = wh.d_vref.update(theta, dt_l);
                    let i_ref = b.c * vd + theta / b.r + g.kp_v * (theta - v) + g.ki_v * wh.int_v;
                    let sigma = m.i[j] - i_ref;
                    if sigma >= g.h {
                        s.u[j] = 0.0;
                    } else if sigma < -g.h {
                        s.u[j] = 1.0;
                    }
                    s.low[j] = i_ref;
                    wh.int_v += (theta - v) * dt_l;
                }
            }
            if g.average {
                s.saturation = (s.saturation & !12) | (4 * u8::from(sat[0])) | (8 * u8::from(sat[1]));
            }
        }
        if g.average {
            // First-order sigma-delta at the base rate: s = acc + d, u = [s ≥ ½], acc = s − u.
            for j in 0..2 {
                let sum = self.w[j].acc + s.low[j];
                s.u[j] = if sum >= 0.5 { 1.0 } else { 0.0 };
                self.w[j].acc = sum - s.u[j];
            }
        }
        *s
    }
}

/// The scripted measurements of tick `k`; `prev` is the controller's last output: wheel speeds
/// follow ω* with a ripple of amplitude `ripple` (rad/s), converter voltages follow ϑ and the
/// currents ϑ/R, each with a ripple, as a plant would, so that the integrals stay bounded and
/// the clamps are reached on some ticks only.
fn input(k: u32, prev: &Signals, ripple: f64) -> Input {
    let t = f64::from(k) / RATE_HZ;
    let tau = core::f64::consts::TAU;
    let reference = Pose::new(0.6 * t, 0.05 * (3.0 * t).sin(), 0.2 * (2.0 * t).sin());
    let pose = Pose::new(
        reference.x - 0.01 * (5.0 * t).cos(),
        reference.y - 0.02 + 0.01 * t,
        reference.phi - 0.03 * (4.0 * t).sin() + 0.01,
    );
    let lane = |j: usize| j as f64;
    Input {
        pose,
        omega: [0, 1].map(|j| prev.omega_ref[j] + ripple * (tau * 7.0 * t + lane(j)).sin()),
        v: [0, 1].map(|j| prev.theta[j] + 0.02 * (tau * 50.0 * t + 2.0 * lane(j)).sin()),
        i: [0, 1].map(|j| prev.theta[j] / 100.0 + 0.5 * (tau * 300.0 * t + lane(j)).sin()),
        reference,
        refs: RefSample {
            v: 0.6 + 0.1 * t,
            w: 0.4 * (2.0 * t).cos(),
            v_dot: 0.1 * t.sin(),
            w_dot: -0.8 * (2.0 * t).sin(),
        },
    }
}

fn config(g: Gains, analytic: bool, divisor: [u32; 3], phase: [u32; 3]) -> ControllerConfig {
    let mut cfg = ControllerConfig::default();
    let upper = UpperGains { k1: g.k1, k2: g.k2, k3: g.k3, zeta1: g.zeta1, wn1: g.wn1 };
    if g.average {
        cfg.kind = ControllerKind::Average;
        cfg.average = AverageGains { upper, a2: g.a2, xi2: g.xi2, wn2: g.wn2 };
    } else {
        cfg.kind = ControllerKind::Switched;
        cfg.switched = SwitchedGains { upper, kp: g.kp_v, ki: g.ki_v, hysteresis: g.h };
    }
    if analytic {
        cfg.derivatives.omega_ref_dot = OmegaRefDot::Analytic;
    }
    cfg.rates = RateGroups::new(divisor, phase).unwrap();
    cfg
}

fn close(what: &str, k: u32, got: &[f64], want: &[f64]) {
    for (j, (a, b)) in got.iter().zip(want).enumerate() {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "tick {k}: {what}[{j}] = {a}, reference {b}");
    }
}

/// Runs the controller built from `cfg` and the reference side by side for `ticks` ticks and
/// returns how many ticks had ϑ clamped, u_av clamped, and u = 1, per wheel summed.
fn compare(cfg: &ControllerConfig, mut reference: Reference, ticks: u32) -> [u32; 3] {
    let mut c = Controller::new(cfg).unwrap();
    let mut prev = Signals::default();
    let mut seen = [0u32; 3];
    for k in 0..ticks {
        let m = input(k, &prev, reference.ripple());
        let meas = ddwmr_core::Measurement { pose: m.pose, omega: m.omega, v: m.v, i: m.i };
        let got = c.update(&meas, &m.reference, &m.refs);
        let want = reference.update(&m);
        close("e", k, &got.e, &want.e);
        close("omega_ref", k, &got.omega_ref, &want.omega_ref);
        close("omega_ref_dot", k, &got.omega_ref_dot, &want.omega_ref_dot);
        close("theta", k, &got.theta, &want.theta);
        close("low", k, &got.low, &want.low);
        assert_eq!(got.u, want.u, "tick {k}: switch states");
        assert_eq!(got.saturation, want.saturation, "tick {k}: saturation bits");
        assert!(!got.fault, "tick {k}: fault");
        seen[0] += u32::from(got.saturation & 1 != 0) + u32::from(got.saturation & 2 != 0);
        seen[1] += u32::from(got.saturation & 4 != 0) + u32::from(got.saturation & 8 != 0);
        seen[2] += (got.u[0] + got.u[1]) as u32;
        prev = got;
    }
    seen
}

const BASE: ([u32; 3], [u32; 3]) = ([1; 3], [0; 3]);
/// Every level slower than the base rate, with phases, so holds and the levels' own periods
/// (dt_m, dt_l in the integrals and derivatives) are exercised.
const SLOW: ([u32; 3], [u32; 3]) = ([5, 3, 2], [1, 2, 1]);
const TICKS: u32 = 6_000;

/// Each run must have exercised both sides of every branch it has, or the comparison proves
/// little: clamped and unclamped ϑ (and u_av), u = 0 and u = 1.
fn exercised(seen: [u32; 3], average: bool) {
    let both = 2 * TICKS;
    assert!(seen[0] > both / 50 && seen[0] < both / 2, "ϑ clamped on {} of {both} wheel-ticks", seen[0]);
    if average {
        assert!(seen[1] > both / 50 && seen[1] < both / 2, "u_av clamped on {} of {both}", seen[1]);
    }
    assert!(seen[2] > both / 10 && seen[2] < both * 9 / 10, "u = 1 on {} of {both}", seen[2]);
}

#[test]
fn average_hierarchy_with_the_papers_defaults_is_the_equations() {
    // The configuration is the default one: the reference's typed-in gains pin the defaults.
    let cfg = ControllerConfig { kind: ControllerKind::Average, ..ControllerConfig::default() };
    let seen = compare(&cfg, Reference::new(AVERAGE, false, BASE.0, BASE.1), TICKS);
    exercised(seen, true);
}

#[test]
fn switched_hierarchy_with_the_papers_defaults_is_the_equations() {
    let cfg = ControllerConfig::default();
    let seen = compare(&cfg, Reference::new(SWITCHED, false, BASE.0, BASE.1), TICKS);
    exercised(seen, false);
}

#[test]
fn average_hierarchy_with_slow_rates_and_analytic_rates_is_the_equations() {
    for (analytic, (div, ph)) in [(true, BASE), (false, SLOW), (true, SLOW)] {
        let cfg = config(AVERAGE, analytic, div, ph);
        let seen = compare(&cfg, Reference::new(AVERAGE, analytic, div, ph), TICKS);
        exercised(seen, true);
    }
}

#[test]
fn switched_hierarchy_with_hysteresis_slow_rates_and_analytic_rates_is_the_equations() {
    let hyst = Gains { h: 0.2, ..SWITCHED };
    for (g, analytic, (div, ph)) in [(hyst, false, BASE), (SWITCHED, true, BASE), (hyst, true, SLOW)] {
        let cfg = config(g, analytic, div, ph);
        let seen = compare(&cfg, Reference::new(g, analytic, div, ph), TICKS);
        exercised(seen, false);
    }
}
