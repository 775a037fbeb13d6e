//! Low level of the switched hierarchy: sliding-mode + PI cascade control of a Buck converter
//! (eq. 28–30, 34–35).

use super::{PiGains, Tracking};
use crate::real::Real;
use crate::wheels::{Lane, PerWheel};

/// The converter-dependent factors of eq. 29, from nominal C and R (`T` = [`PerWheel`] holds
/// both converters').
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentCoef<T = f64> {
    /// Output capacitance C, F.
    pub c: T,
    /// 1/R, 1/Ω, so the law divides by nothing.
    pub inv_r: T,
}

impl CurrentCoef {
    /// From capacitance C (F) and load R (Ω).
    pub fn new(c: f64, r: f64) -> Self {
        Self { c, inv_r: 1.0 / r }
    }

    /// The right converter's factors in lane 0, the left's in lane 1, rounded to the lanes'
    /// scalar.
    pub fn paired<R: Real>(right: &Self, left: &Self) -> CurrentCoef<PerWheel<R>> {
        CurrentCoef {
            c: PerWheel::new(right.c, left.c).cast(),
            inv_r: PerWheel::new(right.inv_r, left.inv_r).cast(),
        }
    }
}

/// Reference inductor current i* (A) of eq. 29–30:
/// i* = C·v̇* + v*/R + K_p·e + K_i·∫e, e = v* − v. `v` is the output voltage v (V), its
/// reference v*, v̇* (V/s) and ∫e dt = ∫(v* − v) dt (V·s). For one converter (`f64`) or both
/// lane-wise ([`PerWheel`]).
#[inline]
pub fn current_ref<T: Lane>(v: Tracking<T>, conv: CurrentCoef<T>, gains: PiGains<T>) -> T {
    conv.c * v.reference_dot
        + v.reference * conv.inv_r
        + gains.kp * (v.reference - v.signal)
        + gains.ki * v.integral
}

/// Switch state of eq. 28 with sign(0) = +1: u = ½(1 − sign(s)), s = i − i*, so u = 0 for
/// s ≥ 0 and u = 1 for s < 0. With a hysteresis half-band `h` > 0 (A) the switch changes only
/// when s leaves [−h, h]; `prev` is the last state. `h` = 0 is exactly the paper's law.
#[inline]
pub fn switch<R: Real>(s: R, h: R, prev: R) -> R {
    if s >= h {
        R::ZERO
    } else if s < -h {
        R::ONE
    } else {
        prev
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // C = 220 µF, R = 100 Ω, K_p = 45, K_i = 100; v = 10, v* = 12, v̇* = 50, ∫e = 0.01:
        // i* = 0.011 + 0.12 + 90 + 1 = 91.131 A.
        let v = Tracking { signal: 10.0, reference: 12.0, reference_dot: 50.0, integral: 0.01 };
        let i = current_ref(v, CurrentCoef::new(220e-6, 100.0), PiGains { kp: 45.0, ki: 100.0 });
        assert!((i - 91.131).abs() < 1e-12);
    }

    #[test]
    fn sign_convention() {
        assert_eq!(switch(0.0f64, 0.0, 1.0), 0.0); // sign(0) = +1 → u = 0
        assert_eq!(switch(0.0f32, 0.0, 1.0), 0.0);
        assert_eq!(switch(-1e-30f32, 0.0, 0.0), 1.0);
        assert_eq!(switch(-1e-300f64, 0.0, 0.0), 1.0);
        assert_eq!(switch(2.0f64, 0.0, 1.0), 0.0);
        // Hysteresis holds inside the band.
        assert_eq!(switch(0.05f64, 0.1, 1.0), 1.0);
        assert_eq!(switch(-0.05f64, 0.1, 0.0), 0.0);
        assert_eq!(switch(0.1f64, 0.1, 1.0), 0.0);
    }
}
