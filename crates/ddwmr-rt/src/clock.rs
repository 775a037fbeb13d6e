//! `CLOCK_MONOTONIC` as a [`Clock`]: reads with `clock_gettime` (vDSO, no syscall) and sleeps
//! with `clock_nanosleep(TIMER_ABSTIME)` to an absolute deadline, so wake-up errors never
//! accumulate into drift.

use ddwmr_core::Clock;

const NS_PER_S: u64 = 1_000_000_000;

/// The system's monotonic clock, ns since an unspecified epoch (boot, on Linux).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MonotonicClock;

/// `CLOCK_MONOTONIC` now, ns.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        return 0;
    }
    (ts.tv_sec as u64).saturating_mul(NS_PER_S).saturating_add(ts.tv_nsec as u64)
}

/// Sleeps until `CLOCK_MONOTONIC` reads at least `deadline_ns` (absolute), resuming after
/// signal interruptions; returns at once if the deadline has passed.
#[inline]
pub fn sleep_until_monotonic_ns(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / NS_PER_S).min(libc::time_t::MAX as u64) as libc::time_t,
        tv_nsec: (deadline_ns % NS_PER_S) as libc::c_long,
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remaining-time pointer may be null with
        // TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, core::ptr::null_mut())
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

impl Clock for MonotonicClock {
    #[inline]
    fn now_ns(&mut self) -> u64 {
        monotonic_ns()
    }

    #[inline]
    fn sleep_until_ns(&mut self, deadline_ns: u64) {
        sleep_until_monotonic_ns(deadline_ns)
    }
}
