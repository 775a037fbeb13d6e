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
//! and the speed level, every T = n·dt, estimates ω̂ = (c_k − c_{k−n})·2π/(N·T), the mean
//! speed over its last period to within a count; a first-order filter of time constant T_f,
//! discretised exactly at T (y ← a·y + (1 − a)·ω̂, a = e^(−T/T_f)), may smooth it.

use crate::error::{non_negative, positive, ConfigError, Reason, Result};
use crate::math::{exp, floor_fast as floor};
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
        // Below 2⁴⁰ counts per revolution, counts stay exact in a double for 2¹³ revolutions.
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

/// Both wheels' counters: counts per wheel radian, or exact angles when there is no encoder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Counters {
    /// Counts per wheel radian N/(2π); 0 for exact angles.
    per_rad: f64,
    /// Wheel radians per count 2π/N.
    per_count: f64,
}

impl Counters {
    /// Counters of `encoder` (`None`: exact angles).
    pub fn new(encoder: Option<&Encoder>) -> Self {
        match encoder {
            Some(e) => Self {
                per_rad: e.counts_per_wheel_rev() / core::f64::consts::TAU,
                per_count: e.count_angle(),
            },
            None => Self { per_rad: 0.0, per_count: 0.0 },
        }
    }

    /// Whether angles are quantised.
    pub fn quantised(&self) -> bool {
        self.per_rad > 0.0
    }

    /// The counter readings c_j = ⌊θ_j·N/(2π)⌋ of true angles `theta` (rad), as whole numbers
    /// (exact in a double up to 2⁵³ counts); `theta` itself without an encoder.
    #[inline]
    pub fn counts(&self, theta: PerWheel) -> PerWheel {
        if !self.quantised() {
            return theta;
        }
        theta.map(|t| floor(t * self.per_rad))
    }

    /// The wheel angle of one count (of one unit of [`counts`](Self::counts)), rad: 2π/N, or 1
    /// without an encoder.
    pub fn per_count(&self) -> f64 {
        if self.quantised() {
            self.per_count
        } else {
            1.0
        }
    }
}

/// The speed estimate: count (or exact angle) differences over the speed level's period,
/// then the optional filter. Fires on its own count-down, aligned with the controller's speed
/// level as seen through the sample delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedEstimator {
    period: u32,
    first: u32,
    left: u32,
    /// One count's angle over T, rad/s per count.
    scale: f64,
    /// Filter coefficient a = e^(−T/T_f) (0: no filter).
    a: f64,
    /// The counter readings when it last fired.
    at_fire: PerWheel,
    /// The estimate, rad/s.
    speed: PerWheel,
}

impl SpeedEstimator {
    /// An estimator of counts worth `per_count` rad each, over `period` base ticks of `dt` s,
    /// first firing at sample tick `first` (< `period`), with filter time constant `filter_s`
    /// (0 = none).
    pub fn new(per_count: f64, period: u32, first: u32, dt: f64, filter_s: f64) -> Result<Self> {
        let period = period.max(1);
        let t = f64::from(period) * dt;
        non_negative("sensors.speed_filter", filter_s)?;
        let a = if filter_s > 0.0 { exp(-t / filter_s) } else { 0.0 };
        Ok(Self {
            period,
            first: first % period,
            left: first % period,
            scale: per_count / t,
            a,
            at_fire: PerWheel::default(),
            speed: PerWheel::default(),
        })
    }

    /// Back to rest with the counter readings `counts`.
    pub fn reset(&mut self, counts: PerWheel) {
        self.left = self.first;
        self.at_fire = counts;
        self.speed = PerWheel::default();
    }

    /// One sample of the counter readings; returns the estimate (rad/s), held between firings.
    #[inline]
    pub fn sample(&mut self, counts: PerWheel) -> PerWheel {
        if self.left == 0 {
            self.left = self.period - 1;
            let raw = (counts - self.at_fire) * PerWheel::splat(self.scale);
            self.at_fire = counts;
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
        let c = Counters::new(Some(&Encoder { counts_per_rev: 4, mount: Mount::Wheel, gear_ratio: 1.0 }));
        assert_eq!(c.per_count(), core::f64::consts::FRAC_PI_2);
        assert_eq!(c.counts(PerWheel::new(1.0, -0.1)).0, [0.0, -1.0]); // 1 rad: count 0; −0.1 rad: −1
        assert_eq!(c.counts(PerWheel::new(3.2, 7.0)).0, [2.0, 4.0]);
        let exact = Counters::new(None);
        assert_eq!((exact.counts(PerWheel::new(1.0, -0.1)).0, exact.per_count()), ([1.0, -0.1], 1.0));
    }

    #[test]
    fn speed_is_the_count_difference_over_the_period() {
        // Period 4 ticks of 1 ms, first firing at tick 2, no filter: the angle grows by
        // 0.5 rad per tick, so every estimate after the first is 0.5/1e-3 = 500 rad/s.
        let mut s = SpeedEstimator::new(1.0, 4, 2, 1e-3, 0.0).unwrap();
        let mut out = [0.0; 12];
        for (k, o) in out.iter_mut().enumerate() {
            *o = s.sample(PerWheel::splat(0.5 * k as f64)).0[0];
        }
        // Tick 2 fires first: (1.0 − 0)/4 ms = 250 (the angle was 0 at rest before the start).
        assert_eq!(out, [0.0, 0.0, 250.0, 250.0, 250.0, 250.0, 500.0, 500.0, 500.0, 500.0, 500.0, 500.0]);
        // A filter at T_f = T: a = e^(−1); the first firing gives (1 − a)·250.
        let mut f = SpeedEstimator::new(1.0, 4, 0, 1e-3, 4e-3).unwrap();
        let a = (-1.0f64).exp();
        assert_eq!(f.filter_coefficient(), a);
        f.sample(PerWheel::splat(0.0));
        for _ in 1..4 {
            f.sample(PerWheel::splat(0.0));
        }
        let y = f.sample(PerWheel::splat(1.0)).0[0];
        assert_eq!(y, (1.0 - a) * 250.0);
        assert!(SpeedEstimator::new(1.0, 4, 0, 1e-3, -1.0).is_err());
        // Counts of 2π/8 rad over 4 ms: 3 counts are 3·(π/4)/4e-3 rad/s.
        let mut c = SpeedEstimator::new(core::f64::consts::FRAC_PI_4, 4, 0, 1e-3, 0.0).unwrap();
        c.sample(PerWheel::splat(0.0));
        for _ in 1..4 {
            c.sample(PerWheel::splat(2.0));
        }
        assert_eq!(c.sample(PerWheel::splat(3.0)).0[0], 3.0 * (core::f64::consts::FRAC_PI_4 / 4e-3));
    }
}
