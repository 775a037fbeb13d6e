//! Low level of the average hierarchy: flatness-based average control of a Buck converter
//! (eq. 43–44), followed by a first-order sigma-delta modulator.

use crate::params::AverageGains;
use crate::real::Real;
use crate::wheels::{Lane, PerWheel};

/// What the average law reads for one converter (`T` = [`PerWheel`] for both lane-wise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DutyInput<T = f64> {
    /// Measured output voltage v, V.
    pub v: T,
    /// Its rate v̇, V/s.
    pub v_dot: T,
    /// Reference v* = ϑ, V.
    pub v_ref: T,
    /// v̇*, V/s.
    pub v_ref_dot: T,
    /// v̈*, V/s².
    pub v_ref_ddot: T,
    /// ∫(v − v*) dt, V·s.
    pub integral: T,
}

/// The gains β2 (1/s), β1 (1/s²), β0 (1/s³) of η in eq. 43–44.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Betas<T = f64> {
    /// β2 = a2 + 2ξ2ω_n2, on v̇ − v̇*.
    pub b2: T,
    /// β1 = 2ξ2ω_n2·a2 + ω_n2², on v − v*.
    pub b1: T,
    /// β0 = a2·ω_n2², on ∫(v − v*).
    pub b0: T,
}

impl Betas {
    /// From the average hierarchy's a2, ξ2, ω_n2 ([`AverageGains::betas`]).
    pub fn of(gains: &AverageGains) -> Self {
        let (b2, b1, b0) = gains.betas();
        Self { b2, b1, b0 }
    }

    /// The same gains in both lanes, rounded to the lanes' scalar.
    pub fn splat<R: Real>(&self) -> Betas<PerWheel<R>> {
        let c = |v: f64| PerWheel::splat(R::from_f64(v));
        Betas { b2: c(self.b2), b1: c(self.b1), b0: c(self.b0) }
    }
}

/// Average duty u_av of eq. 43: u_av = (LC/E)·η + (L/(RE))·v̇ + v/E with
/// η = v̈* − β2(v̇ − v̇*) − β1(v − v*) − β0·∫(v − v*). Not clamped. For one converter (a
/// scalar) or both lane-wise ([`PerWheel`]), in either precision.
#[inline]
pub fn duty<T: Lane>(x: DutyInput<T>, coef: &DutyCoef<T>, betas: Betas<T>) -> T {
    let eta = x.v_ref_ddot
        - betas.b2 * (x.v_dot - x.v_ref_dot)
        - betas.b1 * (x.v - x.v_ref)
        - betas.b0 * x.integral;
    coef.lc_over_e * eta + coef.l_over_re * x.v_dot + coef.inv_e * x.v
}

/// The converter-dependent factors of eq. 43, precomputed from nominal L, C, R, E (`T` =
/// [`PerWheel`] holds both converters').
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DutyCoef<T = f64> {
    /// L·C/E, s²/V.
    pub lc_over_e: T,
    /// L/(R·E), s/V.
    pub l_over_re: T,
    /// 1/E, 1/V.
    pub inv_e: T,
}

impl DutyCoef {
    /// From inductance L (H), capacitance C (F), load R (Ω), supply E (V).
    pub fn new(l: f64, c: f64, r: f64, e: f64) -> Self {
        Self { lc_over_e: l * c / e, l_over_re: l / (r * e), inv_e: 1.0 / e }
    }

    /// The right converter's factors in lane 0, the left's in lane 1, rounded to the lanes'
    /// scalar.
    pub fn paired<R: Real>(right: &Self, left: &Self) -> DutyCoef<PerWheel<R>> {
        DutyCoef {
            lc_over_e: PerWheel::new(right.lc_over_e, left.lc_over_e).cast(),
            l_over_re: PerWheel::new(right.l_over_re, left.l_over_re).cast(),
            inv_e: PerWheel::new(right.inv_e, left.inv_e).cast(),
        }
    }
}

/// First-order sigma-delta modulator: turns a duty in [0, 1] into switch states in {0, 1} whose
/// running mean tracks the duty (error bounded by 1/N over N ticks).
/// Per tick: s = acc + d; u = 1 if s ≥ ½ else 0; acc = s − u (so acc ∈ [−½, ½)).
///
/// The accumulator is bounded by construction, so it needs no compensation in `f32` either:
/// s − u is exact (Sterbenz: s ∈ [½, 3/2) when u = 1), and the one rounding per tick, of
/// acc + d, is at most 2⁻²⁴ (|s| < 2): the mean of u follows the mean of the duty to within
/// 1/N + 6·10⁻⁸ however long the run (docs/model.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SigmaDelta<R = f64> {
    acc: R,
}

impl<R: Real> SigmaDelta<R> {
    /// A modulator with accumulator `acc`.
    pub const fn with_state(acc: R) -> Self {
        Self { acc }
    }

    /// The accumulator.
    pub fn state(&self) -> R {
        self.acc
    }

    /// One tick with duty `d` (expected in [0, 1]); returns u ∈ {0, 1}.
    #[inline]
    pub fn step(&mut self, d: R) -> R {
        let s = self.acc + d;
        let u = if s >= R::from_f64(0.5) { R::ONE } else { R::ZERO };
        self.acc = s - u;
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duty_hand_values() {
        // Right converter L = 10.129 mH, C = 220 µF, R = 100 Ω, E = 28 V; the paper's betas.
        let c = DutyCoef::new(10.129e-3, 220e-6, 100.0, 28.0);
        let b = Betas::of(&AverageGains::default());
        assert_eq!((b.b2, b.b1, b.b0), (180.0 + 120_000.0, 120_000.0 * 180.0 + 160_000.0, 180.0 * 160_000.0));
        // At equilibrium (v = v* = 14 V, all derivatives 0, ∫ = 0) u_av = v/E = 0.5.
        let rest = DutyInput { v: 14.0, v_ref: 14.0, ..DutyInput::default() };
        assert!((duty(rest, &c, b) - 0.5).abs() < 1e-15);
        // v = 10, v̇ = 100, v* = 10.5, v̇* = 90, v̈* = 1000, ∫ = −1e-4:
        let eta = 1000.0 - b.b2 * 10.0 - b.b1 * -0.5 - b.b0 * -1e-4;
        let want = 10.129e-3 * 220e-6 / 28.0 * eta + 10.129e-3 / 2800.0 * 100.0 + 10.0 / 28.0;
        let x = DutyInput {
            v: 10.0,
            v_dot: 100.0,
            v_ref: 10.5,
            v_ref_dot: 90.0,
            v_ref_ddot: 1000.0,
            integral: -1e-4,
        };
        let got = duty(x, &c, b);
        assert!((got - want).abs() < 1e-14, "{got} {want}");
        assert!((got - 1.128_052_943_942_857_5).abs() < 1e-12, "{got}");
    }

    #[test]
    fn sigma_delta_mean_and_values() {
        let mut m = SigmaDelta::<f64>::default();
        let n = 1000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = m.step(0.3);
            assert!(u == 0.0 || u == 1.0);
            sum += u;
        }
        assert!((sum / f64::from(n) - 0.3).abs() <= 1.0 / f64::from(n));
        // Hand sequence for 0.25 (exact in binary): s = 0.25→0, 0.5→1 (acc −0.5), −0.25→0,
        // 0→0, 0.25→0, 0.5→1.
        let mut m = SigmaDelta::<f64>::default();
        let seq: [f64; 6] = core::array::from_fn(|_| m.step(0.25));
        assert_eq!(seq, [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
