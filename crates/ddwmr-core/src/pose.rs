//! Planar pose and the exact-arc update shared by the robot and the reference robot.

use crate::math::{sin, sin_cos};

/// Pose of a differential-drive robot: position (m) and heading φ (rad, counter-clockwise from
/// the x axis, not wrapped).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading φ, rad.
    pub phi: f64,
}

impl Pose {
    /// A pose.
    pub const fn new(x: f64, y: f64, phi: f64) -> Self {
        Self { x, y, phi }
    }

    /// Advances along a circular arc of length `ds` (m) that turns by `dphi` (rad) (DESIGN.md §3):
    /// x += Δs·f·cos(φ + Δφ/2), y += Δs·f·sin(φ + Δφ/2), φ += Δφ with f = sin(Δφ/2)/(Δφ/2).
    /// Exact for constant curvature over the step.
    #[inline]
    pub fn advance_arc(&mut self, ds: f64, dphi: f64) {
        let half = 0.5 * dphi;
        let f = sinc(half);
        let (s, c) = sin_cos(self.phi + half);
        let chord = ds * f;
        self.x += chord * c;
        self.y += chord * s;
        self.phi += dphi;
    }
}

/// sin(h)/h, with its Taylor series near 0 where the quotient loses accuracy.
#[inline]
pub fn sinc(h: f64) -> f64 {
    // Below 1e-4 the series' next term (h⁴/120 ≤ 1e-18) is under an ulp.
    if h.abs() < 1e-4 {
        1.0 - h * h / 6.0
    } else {
        sin(h) / h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_is_exact() {
        let mut p = Pose::new(1.0, 2.0, core::f64::consts::FRAC_PI_4);
        p.advance_arc(2.0_f64.sqrt(), 0.0);
        assert!((p.x - 2.0).abs() < 1e-15 && (p.y - 3.0).abs() < 1e-15);
    }

    #[test]
    fn quarter_circle_lands_on_the_circle() {
        // Radius 1 m, quarter turn left from the origin heading +x: ends at (1, 1) heading +y.
        let mut p = Pose::default();
        let q = core::f64::consts::FRAC_PI_2;
        p.advance_arc(q, q);
        assert!((p.x - 1.0).abs() < 1e-15, "{p:?}");
        assert!((p.y - 1.0).abs() < 1e-15, "{p:?}");
        assert!((p.phi - q).abs() < 1e-15);
    }

    #[test]
    fn sinc_series_matches_quotient_at_switch() {
        let h = 1e-4;
        assert!((sinc(h) - sin(h) / h).abs() < 1e-16);
        assert!((sinc(0.5) - sin(0.5) / 0.5).abs() == 0.0);
    }
}
