//! Physical parameters and controller gains, with the paper's values as defaults (docs/model.md §2).
//! Every constructor validates its inputs; a value that is not finite, not positive where the
//! physics demands it, or that implies a negative friction is rejected with a [`ConfigError`]
//! that names it.

use crate::error::{non_negative, positive, ConfigError, Reason, Result};

/// Checks a quantity derived from valid inputs: it must be finite and, unless `zero_ok`, not
/// 0 (the model divides by it, or it is a gain that must stay positive). The error names
/// `param` with its value `input` and says which quantity failed.
pub(crate) fn derived(
    param: &'static str,
    input: f64,
    value: f64,
    quantity: &'static str,
    zero_ok: bool,
) -> Result<()> {
    if value.is_finite() && (zero_ok || value != 0.0) {
        Ok(())
    } else {
        Err(ConfigError::new(param, input, Reason::Derived { quantity }))
    }
}

/// An input to a derived quantity: its name, its value, and its weight in the quantity (the
/// value itself for a factor, its reciprocal for a divisor).
type Input = (&'static str, f64, f64);

/// [`derived`] for a quantity of several inputs: when it overflowed the input of largest
/// weight is named, when it vanished the one of smallest weight.
fn derived_of(inputs: &[Input], value: f64, quantity: &'static str) -> Result<()> {
    if value.is_finite() && value != 0.0 {
        return Ok(());
    }
    let overflowed = !value.is_finite();
    let mut best = inputs[0];
    for &x in &inputs[1..] {
        if (overflowed && x.2 > best.2) || (!overflowed && x.2 < best.2) {
            best = x;
        }
    }
    derived(best.0, best.1, value, quantity, false)
}

/// Robot geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Wheel radius r, m.
    pub r: f64,
    /// Half the distance between the wheels l (track = 2l), m.
    pub l: f64,
}

impl Robot {
    /// Validated robot geometry; the laws' 1/r and the pose update's r/(2l) must be finite.
    pub fn new(r: f64, l: f64) -> Result<Self> {
        let (r, l) = (positive("r", r)?, positive("l", l)?);
        derived("r", r, 1.0 / r, "1/r", false)?;
        derived("l", l, 1.0 / l, "1/l", false)?;
        derived_of(&[("r", r, r), ("l", l, 1.0 / l)], r / (2.0 * l), "r/(2l)")?;
        Ok(Self { r, l })
    }
}

impl Default for Robot {
    /// r = 0.075 m, l = 0.19 m (paper §3.2).
    fn default() -> Self {
        Self { r: 0.075, l: 0.19 }
    }
}

/// A DC motor (wheel side, gearbox included).
///
/// The paper identifies only the first-order fit ω̇ = −ζω + φϑ, ζ = 1/τ, φ = K/τ (eq. 12–16).
/// The full armature model (eq. 10–11) is completed from assumed k_e, k_m, R_a, L_a with b and J
/// derived from eq. 14 so that the fit is exactly (τ, K):
///
/// b = (k_m/K − k_e·k_m)/R_a,  J = τ·(k_m/K)/R_a.
///
/// This is eq. 14 solved for b and J (docs/model.md §2.1), for any k_m; b ≥ 0 requires
/// K ≤ 1/k_e.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motor {
    /// Time constant τ of the first-order fit, s.
    pub tau: f64,
    /// Static gain K of the first-order fit, (rad/s)/V.
    pub k: f64,
    /// Back-EMF constant k_e, V·s/rad.
    pub ke: f64,
    /// Torque constant k_m, N·m/A.
    pub km: f64,
    /// Armature resistance R_a, Ω.
    pub ra: f64,
    /// Armature inductance L_a, H.
    pub la: f64,
    /// Derived viscous friction b, N·m·s/rad.
    pub b: f64,
    /// Derived inertia J (rotor and load, wheel side), kg·m².
    pub j: f64,
}

impl Motor {
    /// Default assumed k_e = k_m, V·s/rad.
    pub const DEFAULT_KE: f64 = 1.2;
    /// Default assumed R_a, Ω.
    pub const DEFAULT_RA: f64 = 1.5;
    /// Default assumed L_a, H.
    pub const DEFAULT_LA: f64 = 2e-3;

    /// A motor from its first-order fit (τ, K) and the full-model constants; b and J are derived.
    pub fn new(tau: f64, k: f64, ke: f64, km: f64, ra: f64, la: f64) -> Result<Self> {
        Self::build(&MOTOR_NAMES[0], tau, k, ke, km, ra, la)
    }

    /// [`Motor::new`] with the names errors use (per wheel in [`Params::new`]).
    fn build(
        names: &[&'static str; 6],
        tau: f64,
        k: f64,
        ke: f64,
        km: f64,
        ra: f64,
        la: f64,
    ) -> Result<Self> {
        let tau = positive(names[0], tau)?;
        let k = positive(names[1], k)?;
        let ke = positive(names[2], ke)?;
        let km = positive(names[3], km)?;
        let ra = positive(names[4], ra)?;
        let la = positive(names[5], la)?;
        // The first-order fit's ζ = 1/τ, φ = K/τ and 1/φ, which the medium level and the
        // design model use.
        let (zeta, phi) = first_order_coeffs(tau, k);
        derived(names[0], tau, zeta, "zeta = 1/tau", false)?;
        derived_of(&[(names[1], k, k), (names[0], tau, 1.0 / tau)], phi, "phi = K/tau")?;
        derived_of(&[(names[0], tau, tau), (names[1], k, 1.0 / k)], tau / k, "1/phi = tau/K")?;
        derived(names[1], k, km / k, "k_m/K", false)?;
        let (b, j) = Self::derive(tau, k, ke, km, ra);
        if !(b >= 0.0) {
            return Err(ConfigError::new(names[1], k, Reason::NegativeFriction));
        }
        derived(names[4], ra, b, "b = (k_m/K - k_e*k_m)/R_a", true)?;
        derived_of(&[(names[0], tau, tau), (names[4], ra, 1.0 / ra)], j, "J = tau*(k_m/K)/R_a")?;
        Ok(Self { tau, k, ke, km, ra, la, b, j })
    }

    /// (b, J) from eq. 14 solved for the first-order fit (τ, K).
    fn derive(tau: f64, k: f64, ke: f64, km: f64, ra: f64) -> (f64, f64) {
        ((km / k - ke * km) / ra, tau * (km / k) / ra)
    }

    /// A motor from its first-order fit with the default k_e = k_m = 1.2, R_a = 1.5 Ω, L_a = 2 mH.
    pub fn first_order(tau: f64, k: f64) -> Result<Self> {
        Self::new(tau, k, Self::DEFAULT_KE, Self::DEFAULT_KE, Self::DEFAULT_RA, Self::DEFAULT_LA)
    }

    /// ζ = 1/τ, 1/s (eq. 13).
    #[inline]
    pub fn zeta(&self) -> f64 {
        first_order_coeffs(self.tau, self.k).0
    }

    /// φ = K/τ, (rad/s²)/V (eq. 13).
    #[inline]
    pub fn phi(&self) -> f64 {
        first_order_coeffs(self.tau, self.k).1
    }

    /// The paper's right motor: τ = 20 ms, K = 0.634 (eq. 15).
    pub fn paper_right() -> Self {
        Self::paper(0.634)
    }

    /// The paper's left motor: τ = 20 ms, K = 0.580 (eq. 16).
    pub fn paper_left() -> Self {
        Self::paper(0.580)
    }

    fn paper(k: f64) -> Self {
        let (ke, ra, tau) = (Self::DEFAULT_KE, Self::DEFAULT_RA, 0.02);
        let (b, j) = Self::derive(tau, k, ke, ke, ra);
        Self { tau, k, ke, km: ke, ra, la: Self::DEFAULT_LA, b, j }
    }
}

/// (ζ, φ) = (1/τ, K/τ) of eq. 13 for time constant τ (s) and gain K ((rad/s)/V).
#[inline]
pub fn first_order_coeffs(tau: f64, k: f64) -> (f64, f64) {
    (1.0 / tau, k / tau)
}

/// A DC/DC Buck converter (eq. 26–27).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Buck {
    /// Inductance L, H.
    pub l: f64,
    /// Output capacitance C, F.
    pub c: f64,
    /// Load resistance R, Ω.
    pub r: f64,
    /// Supply voltage E, V.
    pub e: f64,
}

impl Buck {
    /// Validated converter parameters.
    pub fn new(l: f64, c: f64, r: f64, e: f64) -> Result<Self> {
        Self::build(&BUCK_NAMES[0], l, c, r, e)
    }

    fn build(names: &[&'static str; 4], l: f64, c: f64, r: f64, e: f64) -> Result<Self> {
        let b = Self {
            l: positive(names[0], l)?,
            c: positive(names[1], c)?,
            r: positive(names[2], r)?,
            e: positive(names[3], e)?,
        };
        // What the plant (1/L, 1/C, 1/(RC)) and the low levels (1/R, 1/E, L/(RE) of eq. 29
        // and 43) divide by.
        derived(names[0], l, 1.0 / l, "1/L", false)?;
        derived(names[1], c, 1.0 / c, "1/C", false)?;
        derived(names[2], r, 1.0 / r, "1/R", false)?;
        derived(names[3], e, 1.0 / e, "1/E", false)?;
        derived_of(&[(names[2], r, 1.0 / r), (names[1], c, 1.0 / c)], 1.0 / (r * c), "1/(R*C)")?;
        let inputs = [(names[0], l, l), (names[2], r, 1.0 / r), (names[3], e, 1.0 / e)];
        derived_of(&inputs, l / (r * e), "L/(R*E)")?;
        Ok(b)
    }

    /// Right converter of the paper: L = 10.129 mH, C = 220 µF, R = 100 Ω, E = 28 V.
    pub const fn paper_right() -> Self {
        Self { l: 10.129e-3, c: 220e-6, r: 100.0, e: 28.0 }
    }

    /// Left converter of the paper: L = 10.6 mH, C = 220 µF, R = 100 Ω, E = 28 V.
    pub const fn paper_left() -> Self {
        Self { l: 10.6e-3, c: 220e-6, r: 100.0, e: 28.0 }
    }
}

/// Everything physical: geometry, both motors, both converters. Index 0 = right, 1 = left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Robot geometry.
    pub robot: Robot,
    /// Motors, [right, left].
    pub motor: [Motor; 2],
    /// Buck converters, [right, left].
    pub buck: [Buck; 2],
}

impl Default for Params {
    fn default() -> Self {
        Self {
            robot: Robot::default(),
            motor: [Motor::paper_right(), Motor::paper_left()],
            buck: [Buck::paper_right(), Buck::paper_left()],
        }
    }
}

/// Names used in errors: generic, then per wheel, so a message says `buck_l.R`, not `buck.R`.
pub(crate) const MOTOR_NAMES: [[&str; 6]; 3] = [
    ["motor.tau", "motor.K", "motor.ke", "motor.km", "motor.Ra", "motor.La"],
    ["motor_r.tau", "motor_r.K", "motor_r.ke", "motor_r.km", "motor_r.Ra", "motor_r.La"],
    ["motor_l.tau", "motor_l.K", "motor_l.ke", "motor_l.km", "motor_l.Ra", "motor_l.La"],
];
pub(crate) const BUCK_NAMES: [[&str; 4]; 3] = [
    ["buck.L", "buck.C", "buck.R", "buck.E"],
    ["buck_r.L", "buck_r.C", "buck_r.R", "buck_r.E"],
    ["buck_l.L", "buck_l.C", "buck_l.R", "buck_l.E"],
];

impl Params {
    /// Validated parameters; b and J of each motor are re-derived, so a hand-built [`Motor`]
    /// literal cannot carry inconsistent values. Errors name the wheel (`motor_r.K`, `buck_l.R`).
    pub fn new(robot: Robot, motor: [Motor; 2], buck: [Buck; 2]) -> Result<Self> {
        let robot = Robot::new(robot.r, robot.l)?;
        let mut out = Self { robot, motor, buck };
        for j in 0..2 {
            let m = motor[j];
            out.motor[j] = Motor::build(&MOTOR_NAMES[j + 1], m.tau, m.k, m.ke, m.km, m.ra, m.la)?;
            let b = buck[j];
            out.buck[j] = Buck::build(&BUCK_NAMES[j + 1], b.l, b.c, b.r, b.e)?;
        }
        Ok(out)
    }
}

/// How the derivatives the paper leaves open are obtained (docs/model.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OmegaRefDot {
    /// Dirty derivative of ω* (first-order filtered difference), the baseline.
    Dirty,
    /// Analytic derivative of eq. 8–9 along the error dynamics eq. 5, with measured v, ω and
    /// the analytic v̇_ref, ω̇_ref.
    Analytic,
}

/// Derivative and low-level options shared by both hierarchies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivativeConfig {
    /// Time constant T_d of every dirty derivative, s. Default 1 ms.
    pub td: f64,
    /// How ω̇* is obtained. Default [`OmegaRefDot::Dirty`].
    pub omega_ref_dot: OmegaRefDot,
}

impl Default for DerivativeConfig {
    fn default() -> Self {
        Self { td: 1e-3, omega_ref_dot: OmegaRefDot::Dirty }
    }
}

impl DerivativeConfig {
    /// Validated options.
    pub fn new(td: f64, omega_ref_dot: OmegaRefDot) -> Result<Self> {
        Ok(Self { td: positive("td", td)?, omega_ref_dot })
    }
}

/// High- and medium-level gains, shared by both hierarchies (values differ per hierarchy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpperGains {
    /// K1 of eq. 6, 1/s.
    pub k1: f64,
    /// K2 of eq. 4, 1/m.
    pub k2: f64,
    /// K3 of eq. 7, 1/s; α = 1/K3.
    pub k3: f64,
    /// Damping ζ1 of eq. 24.
    pub zeta1: f64,
    /// Natural frequency ω_n1 of eq. 24, rad/s.
    pub wn1: f64,
}

impl UpperGains {
    fn validate(self) -> Result<Self> {
        positive("K1", self.k1)?;
        positive("K2", self.k2)?;
        positive("K3", self.k3)?;
        positive("zeta1", self.zeta1)?;
        positive("wn1", self.wn1)?;
        derived("K3", self.k3, self.alpha(), "alpha = 1/K3", false)?;
        // Eq. 8–9 multiply e2 = K2·(…) by K2 again.
        derived("K2", self.k2, self.k2 * self.k2, "K2^2", false)?;
        let (kp, ki) = self.kp_ki();
        let (z, w) = (self.zeta1, self.wn1);
        derived_of(&[("zeta1", z, z), ("wn1", w, w)], kp, "k_p = 2*zeta1*wn1")?;
        derived("wn1", self.wn1, ki, "k_i = wn1^2", false)?;
        Ok(self)
    }

    /// α = 1/K3 (eq. 4 with the stability condition of ref. \[63\]).
    #[inline]
    pub fn alpha(&self) -> f64 {
        1.0 / self.k3
    }

    /// (k_p, k_i) = (2ζ1ω_n1, ω_n1²), eq. 25.
    #[inline]
    pub fn kp_ki(&self) -> (f64, f64) {
        (2.0 * self.zeta1 * self.wn1, self.wn1 * self.wn1)
    }
}

/// Gains of the hierarchical switched controller (paper §3.2 item 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchedGains {
    /// High and medium level.
    pub upper: UpperGains,
    /// K_p of eq. 29, A/V.
    pub kp: f64,
    /// K_i of eq. 29, A/(V·s).
    pub ki: f64,
    /// Hysteresis half-band h of the sliding surface, A: u = 0 for s ≥ h, u = 1 for s < −h,
    /// hold in between. 0 (default) is the paper's law exactly.
    pub hysteresis: f64,
}

impl Default for SwitchedGains {
    fn default() -> Self {
        Self {
            upper: UpperGains { k1: 3.0, k2: 2.0, k3: 3.0, zeta1: 0.4, wn1: 10.0 },
            kp: 45.0,
            ki: 100.0,
            hysteresis: 0.0,
        }
    }
}

impl SwitchedGains {
    /// Validated gains.
    pub fn new(upper: UpperGains, kp: f64, ki: f64, hysteresis: f64) -> Result<Self> {
        Ok(Self {
            upper: upper.validate()?,
            kp: positive("Kp", kp)?,
            ki: positive("Ki", ki)?,
            hysteresis: non_negative("hysteresis", hysteresis)?,
        })
    }
}

/// Gains of the hierarchical average controller (paper §3.2 item 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AverageGains {
    /// High and medium level.
    pub upper: UpperGains,
    /// a2 of the β definitions, 1/s.
    pub a2: f64,
    /// Damping ξ2.
    pub xi2: f64,
    /// Natural frequency ω_n2, rad/s.
    pub wn2: f64,
}

impl Default for AverageGains {
    fn default() -> Self {
        Self {
            upper: UpperGains { k1: 15.0, k2: 2.0, k3: 20.0, zeta1: 3.0, wn1: 20.0 },
            a2: 180.0,
            xi2: 150.0,
            wn2: 400.0,
        }
    }
}

impl AverageGains {
    /// Validated gains.
    pub fn new(upper: UpperGains, a2: f64, xi2: f64, wn2: f64) -> Result<Self> {
        let g = Self {
            upper: upper.validate()?,
            a2: positive("a2", a2)?,
            xi2: positive("xi2", xi2)?,
            wn2: positive("wn2", wn2)?,
        };
        let (b2, b1, b0) = g.betas();
        let inputs = [("a2", a2, a2), ("xi2", xi2, xi2), ("wn2", wn2, wn2)];
        derived_of(&inputs, b2, "beta2 = a2 + 2*xi2*wn2")?;
        derived_of(&inputs, b1, "beta1 = 2*xi2*wn2*a2 + wn2^2")?;
        derived_of(&[inputs[0], inputs[2]], b0, "beta0 = a2*wn2^2")?;
        Ok(g)
    }

    /// (β2, β1, β0) = (a2 + 2ξ2ω_n2, 2ξ2ω_n2·a2 + ω_n2², a2·ω_n2²).
    #[inline]
    pub fn betas(&self) -> (f64, f64, f64) {
        let two_xi_wn = 2.0 * self.xi2 * self.wn2;
        let wn_sq = self.wn2 * self.wn2;
        (self.a2 + two_xi_wn, two_xi_wn * self.a2 + wn_sq, self.a2 * wn_sq)
    }
}
