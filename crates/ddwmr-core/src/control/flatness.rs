//! Medium level: differential-flatness speed control of a DC motor (eq. 19, 21, 25, 31–32),
//! designed on the first-order model ω̇ = −ζω + φϑ (eq. 12).

use crate::wheels::Lane;

/// Motor voltage ϑ (V) of eq. 19 with δ of eq. 21:
/// ϑ = (δ + ζω)/φ, δ = ω̇* − k_p(ω − ω*) − k_i·∫(ω − ω*).
/// `integral` is ∫(ω − ω*) dt in rad; ζ = 1/τ (1/s), φ = K/τ ((rad/s²)/V). Not clamped.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn voltage(
    omega: f64,
    omega_ref: f64,
    omega_ref_dot: f64,
    integral: f64,
    zeta: f64,
    phi: f64,
    kp: f64,
    ki: f64,
) -> f64 {
    voltage_with_inv_phi(omega, omega_ref, omega_ref_dot, integral, zeta, 1.0 / phi, kp, ki)
}

/// [`voltage`] with 1/φ precomputed (V·s²/rad), so the step divides by nothing; for one wheel
/// (`f64`) or both lane-wise ([`PerWheel`](crate::wheels::PerWheel)).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn voltage_with_inv_phi<T: Lane>(
    omega: T,
    omega_ref: T,
    omega_ref_dot: T,
    integral: T,
    zeta: T,
    inv_phi: T,
    kp: T,
    ki: T,
) -> T {
    let delta = omega_ref_dot - kp * (omega - omega_ref) - ki * integral;
    (delta + zeta * omega) * inv_phi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // Right motor: ζ = 50, φ = 31.7; switched gains k_p = 8, k_i = 100.
        // ω = 4, ω* = 5, ω̇* = 2, ∫ = 0.1: δ = 2 + 8 − 10 = 0, ϑ = 200/31.7.
        let th = voltage(4.0, 5.0, 2.0, 0.1, 50.0, 31.7, 8.0, 100.0);
        assert!((th - 200.0 / 31.7).abs() < 1e-13);
        // On the design model the closed loop obeys ω̇ = δ exactly.
        let (om, omr, omrd, int) = (3.0, 2.5, -1.0, 0.02);
        let th = voltage(om, omr, omrd, int, 50.0, 29.0, 8.0, 100.0);
        let delta = omrd - 8.0 * (om - omr) - 100.0 * int;
        assert!((-50.0 * om + 29.0 * th - delta).abs() < 1e-12);
    }
}
