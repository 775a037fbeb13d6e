//! Low level of the switched hierarchy: sliding-mode + PI cascade control of a Buck converter
//! (eq. 28–30, 34–35).

use crate::wheels::Lane;

/// Reference inductor current i* (A) of eq. 29–30:
/// i* = C·v̇* + v*/R + K_p·e + K_i·∫e, e = v* − v. `integral` is ∫e dt in V·s. For one
/// converter (`f64`) or both lane-wise ([`PerWheel`](crate::wheels::PerWheel)).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn current_ref<T: Lane>(v: T, v_ref: T, v_ref_dot: T, integral: T, c: T, inv_r: T, kp: T, ki: T) -> T {
    c * v_ref_dot + v_ref * inv_r + kp * (v_ref - v) + ki * integral
}

/// Switch state of eq. 28 with sign(0) = +1: u = ½(1 − sign(s)), s = i − i*, so u = 0 for
/// s ≥ 0 and u = 1 for s < 0. With a hysteresis half-band `h` > 0 (A) the switch changes only
/// when s leaves [−h, h]; `prev` is the last state. `h` = 0 is exactly the paper's law.
#[inline]
pub fn switch(s: f64, h: f64, prev: f64) -> f64 {
    if s >= h {
        0.0
    } else if s < -h {
        1.0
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
        let i = current_ref(10.0, 12.0, 50.0, 0.01, 220e-6, 0.01, 45.0, 100.0);
        assert!((i - 91.131).abs() < 1e-12);
    }

    #[test]
    fn sign_convention() {
        assert_eq!(switch(0.0, 0.0, 1.0), 0.0); // sign(0) = +1 → u = 0
        assert_eq!(switch(-1e-300, 0.0, 0.0), 1.0);
        assert_eq!(switch(2.0, 0.0, 1.0), 0.0);
        // Hysteresis holds inside the band.
        assert_eq!(switch(0.05, 0.1, 1.0), 1.0);
        assert_eq!(switch(-0.05, 0.1, 0.0), 0.0);
        assert_eq!(switch(0.1, 0.1, 1.0), 0.0);
    }
}
