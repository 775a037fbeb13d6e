//! Float maths of the crate: always the `libm` crate, with or without `std`. The closed loop is
//! chaotic (one ulp anywhere grows into a different run), so the platform's maths, which differ
//! between C libraries and versions, would make a host run and a firmware run agree by luck
//! only. One implementation everywhere makes them agree by construction, at no cost on the host:
//! the step calls none of these per tick (docs/firmware.md). nalgebra is pinned to libm the same
//! way (`libm-force`). Only what the crate needs.

#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[inline(always)]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

#[inline(always)]
pub fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}

#[inline(always)]
pub fn round(x: f64) -> f64 {
    libm::round(x)
}

#[inline(always)]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

#[inline(always)]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// ⌊x⌋ for |x| < 2⁶³ by a truncating conversion (a few instructions where the platform's
/// `floor` is a library call); NaN stays NaN. Equal to `floor` on that range.
#[inline(always)]
pub fn floor_fast(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// x rounded half away from zero for |x| < 2⁶³, as `round`, by a truncating conversion; NaN
/// stays NaN.
#[inline(always)]
pub fn round_fast(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    let t = x as i64 as f64;
    let f = x - t; // exact: t and x share the binade or t is 0
    if f >= 0.5 {
        t + 1.0
    } else if f <= -0.5 {
        t - 1.0
    } else {
        t
    }
}

/// Wraps an angle to (−π, π] without a data-dependent loop.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use core::f64::consts::PI;
    let two_pi = 2.0 * PI;
    let w = a - two_pi * round(a / two_pi);
    if w <= -PI {
        w + two_pi
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_floor_and_round_are_floor_and_round() {
        let mut x = -1e6f64;
        let mut k = 0u64;
        while x < 1e6 {
            for v in
                [x, x + 0.5, x - 0.5, x.next_up(), x.next_down(), (x + 0.5).next_up(), (x - 0.5).next_down()]
            {
                assert_eq!(floor_fast(v), libm::floor(v), "floor {v}");
                assert_eq!(round_fast(v), libm::round(v), "round {v}");
            }
            k += 1;
            x += 0.25 + 1e-3 * (k % 7) as f64;
        }
        for v in [0.0, -0.0, 0.49999999999999994, -0.49999999999999994, 4.5e15, -4.5e15, 2f64.powi(62)] {
            assert_eq!(floor_fast(v), libm::floor(v), "floor {v}");
            assert_eq!(round_fast(v), libm::round(v), "round {v}");
        }
        assert!(floor_fast(f64::NAN).is_nan() && round_fast(f64::NAN).is_nan());
    }
}
