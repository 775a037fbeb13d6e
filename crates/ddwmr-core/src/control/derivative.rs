//! Dirty derivative: a first-order filtered difference s/(T_d·s + 1), discretised by backward
//! Euler, with its filter state initialised to the first sample (so the first output is 0).
//!
//! d_k = (x_k − z_{k−1})/(T_d + dt),  z_k = x_k − T_d·d_k   (z is x low-passed with T_d).

use crate::wheels::Lane;

/// Coefficients shared by every dirty derivative of one rate group (`T` = [`f64`] for one
/// signal, [`PerWheel`](crate::wheels::PerWheel) for a pair).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivCoef<T = f64> {
    td: T,
    gain: T,
}

impl<T: Lane> DerivCoef<T> {
    /// For time constant `td` (s) and sample period `dt` (s), both positive.
    pub fn new(td: f64, dt: f64) -> Self {
        Self { td: T::splat(td), gain: T::splat(1.0 / (td + dt)) }
    }
}

/// State of one dirty derivative (or of a pair of them, one per lane).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DirtyDerivative<T = f64> {
    z: T,
    primed: bool,
}

impl<T: Lane> DirtyDerivative<T> {
    /// Feeds sample `x`; returns the filtered derivative (units of x per second). The filter
    /// state is kept out of the subnormal range (see [`TINY`](crate::wheels::TINY)).
    #[inline]
    pub fn update(&mut self, x: T, c: &DerivCoef<T>) -> T {
        if !self.primed {
            self.z = x;
            self.primed = true;
        }
        let d = (x - self.z) * c.gain;
        self.z = (x - c.td * d).flush_tiny();
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_sample_gives_zero_then_filtered_difference() {
        let c = DerivCoef::<f64>::new(1e-3, 1e-4);
        let mut d = DirtyDerivative::default();
        assert_eq!(d.update(5.0, &c), 0.0);
        // Step of +1: d = 1/(T_d + dt) = 1/1.1e-3.
        let d1 = d.update(6.0, &c);
        assert!((d1 - 1.0 / 1.1e-3).abs() < 1e-9);
        // Held input decays with a = T_d/(T_d + dt): d2 = a·d1.
        let d2 = d.update(6.0, &c);
        assert!((d2 - d1 * (1e-3 / 1.1e-3)).abs() < 1e-9);
    }

    #[test]
    fn ramp_converges_to_slope() {
        let dt = 2e-5;
        let c = DerivCoef::<f64>::new(1e-3, dt);
        let mut d = DirtyDerivative::default();
        let mut out = 0.0;
        for k in 0..5000 {
            out = d.update(3.0 * f64::from(k) * dt, &c);
        }
        assert!((out - 3.0).abs() < 1e-9, "{out}");
    }

    #[test]
    fn decay_at_rest_never_reaches_subnormal_floats() {
        // Input dropped to 0 and held: z decays geometrically (×0.98 per tick) towards 0 and
        // would end as a subnormal float (slow arithmetic on every later tick); the flush ends
        // the decay at exactly 0.
        let c = DerivCoef::<f64>::new(1e-3, 2e-5);
        let mut d = DirtyDerivative::default();
        d.update(1.0, &c);
        for _ in 0..200_000 {
            let out = d.update(0.0, &c);
            assert!(out == 0.0 || out.is_normal(), "{out:e}");
            assert!(d.z == 0.0 || d.z.is_normal(), "{:e}", d.z);
        }
        assert_eq!(d.z, 0.0);
        // Without the flush the same decay does reach them (so the test can fail).
        let mut z = 1.0f64;
        for _ in 0..200_000 {
            z *= 1e-3 / (1e-3 + 2e-5);
        }
        assert!(z == 0.0 || z.is_subnormal(), "{z:e}");
    }

    #[test]
    fn paired_lanes_equal_two_scalar_filters() {
        use crate::wheels::PerWheel;
        let (cs, cp) = (DerivCoef::new(1e-3, 2e-5), DerivCoef::<PerWheel>::new(1e-3, 2e-5));
        let (mut a, mut b, mut p) =
            (DirtyDerivative::default(), DirtyDerivative::default(), DirtyDerivative::default());
        for k in 0..1000 {
            let (x, y) = (f64::from(k).sin(), 3.0 * f64::from(k) * 1e-3);
            let out = p.update(PerWheel::new(x, y), &cp);
            assert_eq!(out.0, [a.update(x, &cs), b.update(y, &cs)]);
        }
    }
}
