//! Rate groups: each control level runs every `divisor` base ticks, first at tick `phase`;
//! between firings its outputs are held (zero-order hold across groups).

use crate::error::{positive, ConfigError, Reason, Result};
use crate::math::round;

/// The three control levels, in the order they run within a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Kinematic control (eq. 4, 8, 9).
    High = 0,
    /// Flatness speed control (eq. 19, 21).
    Medium = 1,
    /// Converter control (eq. 28–30 or 43–44).
    Low = 2,
}

const DIVISOR_NAMES: [&str; 3] = ["rates.high.divisor", "rates.medium.divisor", "rates.low.divisor"];
const PHASE_NAMES: [&str; 3] = ["rates.high.phase", "rates.medium.phase", "rates.low.phase"];
const HZ_NAMES: [&str; 3] = ["rates.high_hz", "rates.medium_hz", "rates.low_hz"];

/// Divisors and phase offsets of the high, medium and low levels, in base ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RateGroups {
    /// Run every `divisor[level]` base ticks (≥ 1).
    pub divisor: [u32; 3],
    /// First run at base tick `phase[level]` (< divisor).
    pub phase: [u32; 3],
}

impl Default for RateGroups {
    /// Everything at the base rate.
    fn default() -> Self {
        Self { divisor: [1; 3], phase: [0; 3] }
    }
}

impl RateGroups {
    /// Validated layout: divisors ≥ 1, phases < divisors.
    pub fn new(divisor: [u32; 3], phase: [u32; 3]) -> Result<Self> {
        for l in 0..3 {
            if divisor[l] == 0 {
                return Err(ConfigError::new(DIVISOR_NAMES[l], 0.0, Reason::NotPositive));
            }
            if phase[l] >= divisor[l] {
                return Err(ConfigError::new(PHASE_NAMES[l], f64::from(phase[l]), Reason::PhaseTooLarge));
            }
        }
        Ok(Self { divisor, phase })
    }

    /// Layout from per-level rates in Hz; each must divide `base_hz` into a whole number.
    pub fn from_hz(base_hz: f64, level_hz: [f64; 3]) -> Result<Self> {
        let base = positive("rate_hz", base_hz)?;
        let mut divisor = [1u32; 3];
        for l in 0..3 {
            let hz = positive(HZ_NAMES[l], level_hz[l])?;
            let q = base / hz;
            let n = round(q);
            if !(n >= 1.0) || (q - n).abs() > 1e-9 * q || n > f64::from(u32::MAX) {
                return Err(ConfigError::new(HZ_NAMES[l], hz, Reason::NotDivisor));
            }
            divisor[l] = n as u32;
        }
        Self::new(divisor, [0; 3])
    }

    /// Sample period of `level`, s, for base period `dt`.
    pub fn period(&self, level: Level, dt: f64) -> f64 {
        f64::from(self.divisor[level as usize]) * dt
    }
}

/// Count-down counters that say which levels fire on each tick (constant work, no division).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RateCounters {
    left: [u32; 3],
}

impl RateCounters {
    /// Counters positioned at tick 0.
    pub fn new(g: &RateGroups) -> Self {
        Self { left: g.phase }
    }

    /// Which levels run on this tick; advances to the next tick.
    #[inline]
    pub fn tick(&mut self, g: &RateGroups) -> [bool; 3] {
        let mut fire = [false; 3];
        for l in 0..3 {
            fire[l] = self.left[l] == 0;
            self.left[l] = if fire[l] { g.divisor[l].saturating_sub(1) } else { self.left[l] - 1 };
        }
        fire
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    #[test]
    fn firing_pattern_with_phase() {
        let g = RateGroups::new([1, 3, 4], [0, 2, 1]).unwrap();
        let mut c = RateCounters::new(&g);
        let mut seen = [[false; 3]; 9];
        for s in &mut seen {
            *s = c.tick(&g);
        }
        let col = |l: usize| seen.iter().map(|f| f[l]).collect::<Vec<_>>();
        assert!(col(0).iter().all(|&f| f));
        assert_eq!(col(1), [false, false, true, false, false, true, false, false, true]);
        assert_eq!(col(2), [false, true, false, false, false, true, false, false, false]);
    }

    #[test]
    fn from_hz_rejects_non_divisors() {
        let g = RateGroups::from_hz(50_000.0, [1_000.0, 10_000.0, 50_000.0]).unwrap();
        assert_eq!(g.divisor, [50, 5, 1]);
        let e = RateGroups::from_hz(50_000.0, [3_000.0, 10_000.0, 50_000.0]).unwrap_err();
        assert_eq!((e.param, e.reason), ("rates.high_hz", Reason::NotDivisor));
        let e = RateGroups::from_hz(50_000.0, [1_000.0, 100_000.0, 50_000.0]).unwrap_err();
        assert_eq!((e.param, e.reason), ("rates.medium_hz", Reason::NotDivisor));
        assert_eq!(RateGroups::new([1, 0, 1], [0; 3]).unwrap_err().param, "rates.medium.divisor");
        assert_eq!(RateGroups::new([2, 1, 1], [2, 0, 0]).unwrap_err().reason, Reason::PhaseTooLarge);
    }
}
