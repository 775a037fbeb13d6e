//! Medium level: differential-flatness speed control of a DC motor (eq. 19, 21, 25, 31–32),
//! designed on the first-order model ω̇ = −ζω + φϑ (eq. 12).

use super::{PiGains, Tracking};
use crate::params::first_order_coeffs;
use crate::real::Real;
use crate::wheels::{Lane, PerWheel};

/// The motor-dependent factors of eq. 19, precomputed from the first-order fit (`T` =
/// [`PerWheel`] holds both motors').
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorCoef<T = f64> {
    /// ζ = 1/τ, 1/s (eq. 13).
    pub zeta: T,
    /// 1/φ = τ/K, V·s²/rad (eq. 13), so the law divides by nothing.
    pub inv_phi: T,
}

impl MotorCoef {
    /// From the time constant τ (s) and static gain K ((rad/s)/V) of eq. 12–16.
    pub fn new(tau: f64, k: f64) -> Self {
        let (zeta, phi) = first_order_coeffs(tau, k);
        Self { zeta, inv_phi: 1.0 / phi }
    }

    /// The right motor's factors in lane 0, the left's in lane 1, rounded to the lanes' scalar.
    pub fn paired<R: Real>(right: &Self, left: &Self) -> MotorCoef<PerWheel<R>> {
        MotorCoef {
            zeta: PerWheel::new(right.zeta, left.zeta).cast(),
            inv_phi: PerWheel::new(right.inv_phi, left.inv_phi).cast(),
        }
    }
}

/// Motor voltage ϑ (V) of eq. 19 with δ of eq. 21:
/// ϑ = (δ + ζω)/φ, δ = ω̇* − k_p(ω − ω*) − k_i·∫(ω − ω*).
/// `w` is the wheel speed ω (rad/s), its reference ω*, ω̇* (rad/s²) and ∫(ω − ω*) dt (rad).
/// Not clamped. For one wheel (a scalar) or both lane-wise ([`PerWheel`]), in either precision.
#[inline]
pub fn voltage<T: Lane>(w: Tracking<T>, motor: MotorCoef<T>, gains: PiGains<T>) -> T {
    let delta = w.reference_dot - gains.kp * (w.signal - w.reference) - gains.ki * w.integral;
    (delta + motor.zeta * w.signal) * motor.inv_phi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(signal: f64, reference: f64, reference_dot: f64, integral: f64) -> Tracking {
        Tracking { signal, reference, reference_dot, integral }
    }

    #[test]
    fn hand_values() {
        // Right motor: ζ = 50, φ = 31.7 (τ = 20 ms, K = 0.634); switched gains k_p = 8, k_i = 100.
        // ω = 4, ω* = 5, ω̇* = 2, ∫ = 0.1: δ = 2 + 8 − 10 = 0, ϑ = 200/31.7.
        let gains = PiGains { kp: 8.0, ki: 100.0 };
        let right = MotorCoef::new(0.02, 0.634);
        assert!((right.zeta - 50.0).abs() < 1e-12 && (1.0 / right.inv_phi - 31.7).abs() < 1e-12);
        let th = voltage(track(4.0, 5.0, 2.0, 0.1), right, gains);
        assert!((th - 200.0 / 31.7).abs() < 1e-13);
        // On the design model the closed loop obeys ω̇ = δ exactly (left motor: φ = 29).
        let (om, omr, omrd, int) = (3.0, 2.5, -1.0, 0.02);
        let th = voltage(track(om, omr, omrd, int), MotorCoef::new(0.02, 0.58), gains);
        let delta = omrd - 8.0 * (om - omr) - 100.0 * int;
        assert!((-50.0 * om + 29.0 * th - delta).abs() < 1e-12);
    }
}
