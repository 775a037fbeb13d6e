//! Dirty derivative: a first-order filtered difference s/(T_d·s + 1), discretised by backward
//! Euler, with its filter state initialised to the first sample (so the first output is 0).
//!
//! d_k = (x_k − z_{k−1})/(T_d + dt),  z_k = x_k − T_d·d_k   (z is x low-passed with T_d).

/// Coefficients shared by every dirty derivative of one rate group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DerivCoef {
    td: f64,
    gain: f64,
}

impl DerivCoef {
    /// For time constant `td` (s) and sample period `dt` (s), both positive.
    pub fn new(td: f64, dt: f64) -> Self {
        Self { td, gain: 1.0 / (td + dt) }
    }
}

/// State of one dirty derivative.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DirtyDerivative {
    z: f64,
    primed: bool,
}

impl DirtyDerivative {
    /// Feeds sample `x`; returns the filtered derivative (units of x per second).
    #[inline]
    pub fn update(&mut self, x: f64, c: &DerivCoef) -> f64 {
        if !self.primed {
            self.z = x;
            self.primed = true;
        }
        let d = (x - self.z) * c.gain;
        self.z = x - c.td * d;
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_sample_gives_zero_then_filtered_difference() {
        let c = DerivCoef::new(1e-3, 1e-4);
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
        let c = DerivCoef::new(1e-3, dt);
        let mut d = DirtyDerivative::default();
        let mut out = 0.0;
        for k in 0..5000 {
            out = d.update(3.0 * f64::from(k) * dt, &c);
        }
        assert!((out - 3.0).abs() < 1e-9, "{out}");
    }
}
