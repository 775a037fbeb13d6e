//! Low level of the average hierarchy: flatness-based average control of a Buck converter
//! (eq. 43–44), followed by a first-order sigma-delta modulator.

use crate::wheels::{Lane, PerWheel};

/// Average duty u_av of eq. 43: u_av = (LC/E)·η + (L/(RE))·v̇ + v/E with
/// η = v̈* − β2(v̇ − v̇*) − β1(v − v*) − β0·∫(v − v*). `integral` is ∫(v − v*) dt in V·s.
/// Not clamped. For one converter (`f64`) or both lane-wise ([`PerWheel`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn duty<T: Lane>(
    v: T,
    v_dot: T,
    v_ref: T,
    v_ref_dot: T,
    v_ref_ddot: T,
    integral: T,
    coef: &DutyCoef<T>,
    betas: (T, T, T),
) -> T {
    let (b2, b1, b0) = betas;
    let eta = v_ref_ddot - b2 * (v_dot - v_ref_dot) - b1 * (v - v_ref) - b0 * integral;
    coef.lc_over_e * eta + coef.l_over_re * v_dot + coef.inv_e * v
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

    /// The right converter's factors in lane 0, the left's in lane 1.
    pub fn paired(right: &Self, left: &Self) -> DutyCoef<PerWheel> {
        DutyCoef {
            lc_over_e: PerWheel::new(right.lc_over_e, left.lc_over_e),
            l_over_re: PerWheel::new(right.l_over_re, left.l_over_re),
            inv_e: PerWheel::new(right.inv_e, left.inv_e),
        }
    }
}

/// First-order sigma-delta modulator: turns a duty in [0, 1] into switch states in {0, 1} whose
/// running mean tracks the duty (error bounded by 1/N over N ticks).
/// Per tick: s = acc + d; u = 1 if s ≥ ½ else 0; acc = s − u (so acc ∈ [−½, ½)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SigmaDelta {
    acc: f64,
}

impl SigmaDelta {
    /// A modulator with accumulator `acc`.
    pub const fn with_state(acc: f64) -> Self {
        Self { acc }
    }

    /// The accumulator.
    pub fn state(&self) -> f64 {
        self.acc
    }

    /// One tick with duty `d` (expected in [0, 1]); returns u ∈ {0, 1}.
    #[inline]
    pub fn step(&mut self, d: f64) -> f64 {
        let s = self.acc + d;
        let u = if s >= 0.5 { 1.0 } else { 0.0 };
        self.acc = s - u;
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duty_hand_values() {
        // Right converter L = 10.129 mH, C = 220 µF, R = 100 Ω, E = 28 V.
        let c = DutyCoef::new(10.129e-3, 220e-6, 100.0, 28.0);
        // At equilibrium (v = v* = 14 V, all derivatives 0, ∫ = 0) u_av = v/E = 0.5.
        let b = (180.0 + 120_000.0, 120_000.0 * 180.0 + 160_000.0, 180.0 * 160_000.0);
        assert!((duty(14.0, 0.0, 14.0, 0.0, 0.0, 0.0, &c, b) - 0.5).abs() < 1e-15);
        // v = 10, v̇ = 100, v* = 10.5, v̇* = 90, v̈* = 1000, ∫ = −1e-4:
        let eta = 1000.0 - b.0 * 10.0 - b.1 * -0.5 - b.2 * -1e-4;
        let want = 10.129e-3 * 220e-6 / 28.0 * eta + 10.129e-3 / 2800.0 * 100.0 + 10.0 / 28.0;
        let got = duty(10.0, 100.0, 10.5, 90.0, 1000.0, -1e-4, &c, b);
        assert!((got - want).abs() < 1e-14, "{got} {want}");
        assert!((got - 1.128_052_943_942_857_5).abs() < 1e-12, "{got}");
    }

    #[test]
    fn sigma_delta_mean_and_values() {
        let mut m = SigmaDelta::default();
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
        let mut m = SigmaDelta::default();
        let seq: [f64; 6] = core::array::from_fn(|_| m.step(0.25));
        assert_eq!(seq, [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
