//! Float maths of the crate: always the `libm` crate, with or without `std`. The closed loop is
//! chaotic (one ulp anywhere grows into a different run), so the platform's maths, which differ
//! between C libraries and versions, would make a host run and a firmware run agree by luck
//! only. One implementation everywhere makes them agree by construction, at no cost on the host:
//! the step calls none of these per tick (docs/firmware.md). nalgebra is pinned to libm the same
//! way (`libm-force`). Only what the crate needs.
//!
//! [`single`] holds the single-precision functions of the `f32` controller's step, which must
//! not go through double precision (libm's `f32` functions do).

pub mod single;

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
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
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
