//! Incremental encoders: the wheel angle quantised to whole counts, and the wheel speed
//! estimated from count differences over the speed level's period with an optional
//! first-order filter.
//!
//! An encoder of P counts per revolution of its shaft (after quadrature decoding: 4 × its
//! lines) on the motor shaft, behind a gearbox of ratio G (motor revolutions per wheel
//! revolution), gives N = P·G counts per wheel revolution; on the wheel N = P. A counter that
//! starts at 0 with the wheel angle θ = 0 reads
//!
//! ```text
//! c = ⌊θ·N/(2π)⌋   (so 0 ≤ θ − c·2π/N < 2π/N: within one count of the truth),
//! ```
//!
//! held in a free-running 32-bit register that wraps around (the software takes differences
//! modulo 2³²). The speed level, every T = n·dt, estimates ω̂ = (c_k − c_{k−n})·2π/(N·T), the
//! mean speed over its last period to within a count, as the sum of the per-tick increments;
//! a first-order filter of time constant T_f, discretised exactly at T
//! (y ← a·y + (1 − a)·ω̂, a = e^(−T/T_f)), may smooth it.

use crate::error::{non_negative, positive, ConfigError, Reason, Result};
use crate::math::exp;
use crate::wheels::PerWheel;

/// Where the encoder sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mount {
    /// On the motor shaft, before the gearbox: `gear_ratio` counts of the motor per wheel count.
    #[default]
    Motor,
    /// On the wheel (after the gearbox).
    Wheel,
}

/// An encoder's resolution and mounting (the same on both wheels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Counts per revolution of the shaft it is on, after quadrature decoding (≥ 1).
    pub counts_per_rev: u32,
    /// Motor shaft or wheel.
    pub mount: Mount,
    /// Gearbox ratio G > 0, motor revolutions per wheel revolution (used with [`Mount::Motor`]).
    pub gear_ratio: f64,
}

impl Encoder {
    /// Validated (errors name `sensors.counts_per_rev` or `sensors.gear_ratio`).
    pub fn validated(self) -> Result<Self> {
        if self.counts_per_rev == 0 {
            return Err(ConfigError::new("sensors.counts_per_rev", 0.0, Reason::NotPositive));
        }
        positive("sensors.gear_ratio", self.gear_ratio)?;
        let n = self.counts_per_wheel_rev();
        // Below 2⁴⁰ counts per revolution, θ·N/(2π) resolves whole counts for 2¹³ revolutions.
        if !(n.is_finite() && n < 1_099_511_627_776.0) {
            return Err(ConfigError::new("sensors.gear_ratio", self.gear_ratio, Reason::OutOfRange));
        }
        Ok(self)
    }

    /// Counts per wheel revolution N (P·G on the motor shaft, P on the wheel).
    pub fn counts_per_wheel_rev(&self) -> f64 {
        let p = f64::from(self.counts_per_rev);
        match self.mount {
            Mount::Motor => p * self.gear_ratio,
            Mount::Wheel => p,
        }
    }

    /// One count as a wheel angle, rad.
    pub fn count_angle(&self) -> f64 {
        core::f64::consts::TAU / self.counts_per_wheel_rev()
    }
}

/// Both wheels' counters (the hardware): counts per wheel radian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Counters {
    /// Counts per wheel radian N/(2π).
    per_rad: f64,
}

impl Counters {
    /// The counters of `encoder`.
    pub fn new(encoder: &Encoder) -> Self {
        Self { per_rad: encoder.counts_per_wheel_rev() / core::f64::consts::TAU }
    }

    /// The counter registers c_j = ⌊θ_j·N/(2π)⌋ of the true angles `theta` (rad), wrapping
    /// modulo 2³² as a free-running 32-bit hardware counter does (a NaN angle reads 0: a counter
    /// holds a number whatever happens).
    #[inline]
    pub fn counts(&self, theta: [f64; 2]) -> [i32; 2] {
        theta.map(|t| floor_to_i64(t * self.per_rad) as i32)
    }
}

/// ⌊x⌋ as an integer for |x| < 2⁶³ (saturating beyond, 0 for NaN), by a truncating conversion
/// and one correction.
#[inline(always)]
fn floor_to_i64(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from((t as f64) > x)
}

/// Wheel-angle increments of counter readings, in counts: c_k − c_{k−1} modulo 2³² (exact for
/// fewer than 2³¹ counts per sample, whatever the counters' wrap-arounds).
#[inline(always)]
pub fn count_increments(now: [i32; 2], before: [i32; 2]) -> PerWheel {
    PerWheel([f64::from(now[0].wrapping_sub(before[0])), f64::from(now[1].wrapping_sub(before[1]))])
}

/// The speed estimate (software): the wheel-angle increments (in counts, or in radians without
/// an encoder) summed over the speed level's period T and scaled, then the optional filter. It
/// fires on its own count-down, on the ticks the controller's speed level runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedEstimator {
    period: u32,
    first: u32,
    left: u32,
    /// One increment unit's angle over T: rad/s per count (or per rad).
    scale: f64,
    /// Filter coefficient a = e^(−T/T_f) (0: no filter).
    a: f64,
    /// The increments since it last fired.
    sum: PerWheel,
    /// The estimate, rad/s.
    speed: PerWheel,
}

impl SpeedEstimator {
    /// An estimator of increments worth `per_unit` rad each, over `period` base ticks of `dt` s,
    /// first firing at tick `first` (taken modulo `period`), with filter time constant
    /// `filter_s` (0 = none).
    pub fn new(per_unit: f64, period: u32, first: u32, dt: f64, filter_s: f64) -> Result<Self> {
        let period = period.max(1);
        let t = f64::from(period) * dt;
        non_negative("sensors.speed_filter", filter_s)?;
        let a = if filter_s > 0.0 { exp(-t / filter_s) } else { 0.0 };
        Ok(Self {
            period,
            first: first % period,
            left: first % period,
            scale: per_unit / t,
            a,
            sum: PerWheel::default(),
            speed: PerWheel::default(),
        })
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.left = self.first;
        self.sum = PerWheel::default();
        self.speed = PerWheel::default();
    }

    /// One tick's increments; returns the estimate (rad/s), held between firings.
    #[inline]
    pub fn sample(&mut self, increments: PerWheel) -> PerWheel {
        self.sum += increments;
        if self.left == 0 {
            self.left = self.period - 1;
            let raw = self.sum * PerWheel::splat(self.scale);
            self.sum = PerWheel::default();
            self.speed = if self.a > 0.0 {
                self.speed * PerWheel::splat(self.a) + raw * PerWheel::splat(1.0 - self.a)
            } else {
                raw
            };
        } else {
            self.left -= 1;
        }
        self.speed
    }

    /// Filter coefficient a = e^(−T/T_f) (0 without a filter).
    pub fn filter_coefficient(&self) -> f64 {
        self.a
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_per_wheel_revolution() {
        let e = Encoder { counts_per_rev: 4_000, mount: Mount::Motor, gear_ratio: 30.0 };
        assert_eq!(e.counts_per_wheel_rev(), 120_000.0);
        assert_eq!(Encoder { mount: Mount::Wheel, ..e }.counts_per_wheel_rev(), 4_000.0);
        assert_eq!(e.count_angle(), core::f64::consts::TAU / 120_000.0);
        let bad = Encoder { counts_per_rev: 0, ..e }.validated().unwrap_err();
        assert_eq!((bad.param, bad.reason), ("sensors.counts_per_rev", Reason::NotPositive));
        let bad = Encoder { gear_ratio: -30.0, ..e }.validated().unwrap_err();
        assert_eq!(bad.param, "sensors.gear_ratio");
        let bad = Encoder { gear_ratio: 1e300, ..e }.validated().unwrap_err();
        assert_eq!((bad.param, bad.reason), ("sensors.gear_ratio", Reason::OutOfRange));
    }

    #[test]
    fn angles_are_floored_to_whole_counts() {
        // 4 counts per wheel revolution: one count is π/2.
        let c = Counters::new(&Encoder { counts_per_rev: 4, mount: Mount::Wheel, gear_ratio: 1.0 });
        assert_eq!(c.counts([1.0, -0.1]), [0, -1]); // 1 rad: count 0; −0.1 rad: −1
        assert_eq!(c.counts([3.2, 7.0]), [2, 4]);
        assert_eq!(c.counts([-core::f64::consts::FRAC_PI_2, 0.0]), [-1, 0]);
        assert_eq!(c.counts([f64::NAN, -0.0]), [0, 0]);
        // The register wraps modulo 2³²; differences stay exact across the wrap.
        let big = Counters::new(&Encoder { counts_per_rev: 1, mount: Mount::Wheel, gear_ratio: 1.0 });
        let tau = core::f64::consts::TAU;
        let (a, b) =
            (big.counts([(2f64.powi(31) - 2.0) * tau, 0.0]), big.counts([(2f64.powi(31) + 3.0) * tau, 0.0]));
        assert_eq!((a[0], b[0]), (i32::MAX - 1, i32::MIN + 3));
        assert_eq!(count_increments(b, a).0, [5.0, 0.0]);
        assert_eq!(count_increments([-3, 7], [2, 7]).0, [-5.0, 0.0]);
    }

    #[test]
    fn speed_is_the_count_difference_over_the_period() {
        // Period 4 ticks of 1 ms, first firing at tick 2, no filter: the angle grows by
        // 0.5 rad per tick, so every estimate after the first is 0.5/1e-3 = 500 rad/s.
        let mut s = SpeedEstimator::new(1.0, 4, 2, 1e-3, 0.0).unwrap();
        let mut out = [0.0; 12];
        for (k, o) in out.iter_mut().enumerate() {
            // Tick 0's increment is 0 (the angle was 0 at rest before the start).
            *o = s.sample(PerWheel::splat(if k == 0 { 0.0 } else { 0.5 })).0[0];
        }
        // Tick 2 fires first: (1.0 − 0)/4 ms = 250.
        assert_eq!(out, [0.0, 0.0, 250.0, 250.0, 250.0, 250.0, 500.0, 500.0, 500.0, 500.0, 500.0, 500.0]);
        // A filter at T_f = T: a = e^(−1); the first firing gives (1 − a)·250.
        let mut f = SpeedEstimator::new(1.0, 4, 0, 1e-3, 4e-3).unwrap();
        let a = (-1.0f64).exp();
        assert_eq!(f.filter_coefficient(), a);
        for _ in 0..4 {
            f.sample(PerWheel::splat(0.0));
        }
        let y = f.sample(PerWheel::splat(1.0)).0[0];
        assert_eq!(y, (1.0 - a) * 250.0);
        assert!(SpeedEstimator::new(1.0, 4, 0, 1e-3, -1.0).is_err());
        // Counts of 2π/8 rad over 4 ms: 3 counts are 3·(π/4)/4e-3 rad/s.
        let mut c = SpeedEstimator::new(core::f64::consts::FRAC_PI_4, 4, 0, 1e-3, 0.0).unwrap();
        c.sample(PerWheel::splat(0.0));
        for d in [2.0, 0.0, 0.0] {
            c.sample(PerWheel::splat(d));
        }
        assert_eq!(c.sample(PerWheel::splat(1.0)).0[0], 3.0 * (core::f64::consts::FRAC_PI_4 / 4e-3));
        // Back to rest: the sum and the estimate start again from 0, on the same phase.
        c.reset();
        assert_eq!(c.sample(PerWheel::splat(2.0)).0[0], 2.0 * (core::f64::consts::FRAC_PI_4 / 4e-3));
    }
}
