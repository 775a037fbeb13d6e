//! Measurement watchdog: if no valid measurement has arrived for longer than a configured time,
//! the safe state (both switches open, u = [0, 0]) is entered, latched and reported.
//!
//! Each tick the loop hands the watchdog the tick's time (ns, from any monotonic clock; the
//! executor passes the tick's release time) and what the sensors returned. A measurement is
//! valid when every field is finite. Within the timeout a missing or invalid measurement gives
//! [`Verdict::Hold`]: the caller keeps the previous command and does not run the controller on
//! bad data (so one dropped sample neither trips the controller's NaN latch nor stops the
//! robot). Constant work, no allocation.

use crate::control::Measurement;
use crate::error::{positive, ConfigError, Reason, Result};
use crate::math::round;

/// What the loop should do with this tick's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The measurement is valid: run the controller on it.
    Fresh,
    /// Missing or invalid, but the last valid one is recent enough: hold the previous command.
    Hold,
    /// The watchdog has tripped (now or earlier): write the safe state.
    Safe,
}

/// Whether every field of `m` is finite.
#[inline]
pub fn is_valid(m: &Measurement) -> bool {
    let p = &m.pose;
    p.x.is_finite()
        && p.y.is_finite()
        && p.phi.is_finite()
        && m.omega.iter().chain(&m.v).chain(&m.i).all(|x| x.is_finite())
}

/// Trips when measurements stay missing or invalid for longer than the timeout; latched until
/// [`reset`](Watchdog::reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watchdog {
    timeout_ns: u64,
    last_ok_ns: u64,
    armed: bool,
    tripped_at_ns: Option<u64>,
    trips: u32,
    missing: u64,
    invalid: u64,
}

impl Watchdog {
    /// A watchdog that trips when the gap since the last valid measurement exceeds `timeout_ns`
    /// ns (> 0). It arms on its first [`check`](Self::check): a gap counts from then.
    pub fn new(timeout_ns: u64) -> Result<Self> {
        if timeout_ns == 0 {
            return Err(ConfigError::new("watchdog.timeout_ns", 0.0, Reason::NotPositive));
        }
        Ok(Self {
            timeout_ns,
            last_ok_ns: 0,
            armed: false,
            tripped_at_ns: None,
            trips: 0,
            missing: 0,
            invalid: 0,
        })
    }

    /// A watchdog with a timeout of `timeout_s` seconds (finite, > 0; rounded to whole ns).
    pub fn from_seconds(timeout_s: f64) -> Result<Self> {
        let s = positive("watchdog.timeout_s", timeout_s)?;
        let ns = round(s * 1e9);
        if !(ns >= 1.0 && ns < u64::MAX as f64) {
            return Err(ConfigError::new("watchdog.timeout_s", timeout_s, Reason::OutOfRange));
        }
        Self::new(ns as u64)
    }

    /// Judges this tick's measurement `m` (`None` = none arrived) at time `now_ns`.
    #[inline]
    pub fn check(&mut self, now_ns: u64, m: Option<&Measurement>) -> Verdict {
        if !self.armed {
            self.armed = true;
            self.last_ok_ns = now_ns;
        }
        let ok = match m {
            None => {
                self.missing = self.missing.saturating_add(1);
                false
            }
            Some(m) if !is_valid(m) => {
                self.invalid = self.invalid.saturating_add(1);
                false
            }
            Some(_) => true,
        };
        if self.tripped_at_ns.is_some() {
            return Verdict::Safe;
        }
        if ok {
            self.last_ok_ns = now_ns;
            return Verdict::Fresh;
        }
        if now_ns.saturating_sub(self.last_ok_ns) > self.timeout_ns {
            self.tripped_at_ns = Some(now_ns);
            self.trips = self.trips.saturating_add(1);
            return Verdict::Safe;
        }
        Verdict::Hold
    }

    /// Clears the latch and disarms (counters are kept).
    pub fn reset(&mut self) {
        self.armed = false;
        self.tripped_at_ns = None;
    }

    /// The timeout, ns.
    pub fn timeout_ns(&self) -> u64 {
        self.timeout_ns
    }

    /// Whether the safe state is latched.
    pub fn tripped(&self) -> bool {
        self.tripped_at_ns.is_some()
    }

    /// Time of the check that tripped the latch, ns (`None` if not tripped).
    pub fn tripped_at_ns(&self) -> Option<u64> {
        self.tripped_at_ns
    }

    /// Times the watchdog has tripped (across resets).
    pub fn trips(&self) -> u32 {
        self.trips
    }

    /// Ticks on which no measurement arrived.
    pub fn missing(&self) -> u64 {
        self.missing
    }

    /// Ticks on which the measurement had a non-finite field.
    pub fn invalid(&self) -> u64 {
        self.invalid
    }

    /// Where the current gap is measured from, ns: the time of the last valid measurement, or
    /// of the first check if none was valid yet (`None` before the first check).
    pub fn last_valid_ns(&self) -> Option<u64> {
        self.armed.then_some(self.last_ok_ns)
    }
}
