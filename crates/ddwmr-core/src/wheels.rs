//! A value per wheel, [right, left], with lane-wise arithmetic.
//!
//! Both wheels run the same equations with different numbers, so the stepper keeps their
//! signals side by side: the compiler turns each operation below into one packed SSE2/NEON
//! instruction where that pays, which halves the arithmetic of the plant and of the medium and
//! low control levels without changing any result (each lane is exactly the scalar computation).
//! The same two-lane type carries other pairs of like quantities: the robot's and the reference
//! robot's pose in [`PosePair`](crate::pose::PosePair). A pair is of `f64` (the plant, and the
//! controller by default) or of `f32` (the single-precision controller, [`Real`]).

use core::ops::{Add, AddAssign, Mul, Neg, Sub};

use crate::real::Real;

/// One scalar per wheel: `.0[0]` right, `.0[1]` left. 16-byte aligned so that a pair of `f64` is
/// one vector load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(16))]
pub struct PerWheel<R = f64>(pub [R; 2]);

impl<R: Real> PerWheel<R> {
    /// Both lanes `v`.
    #[inline(always)]
    pub const fn splat(v: R) -> Self {
        Self([v, v])
    }

    /// From [right, left].
    #[inline(always)]
    pub const fn new(right: R, left: R) -> Self {
        Self([right, left])
    }

    /// Lane-wise `f`.
    #[inline(always)]
    pub fn map(self, f: impl Fn(R) -> R) -> Self {
        Self([f(self.0[0]), f(self.0[1])])
    }

    /// Lane-wise `f` of two pairs.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(R, R) -> R) -> Self {
        Self([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }

    /// Lane-wise [`f64::clamp`] (NaN stays NaN) for `lo` ≤ `hi`, without its panic for
    /// `lo` > `hi` (the bounds are checked at construction; with bad ones the result is `hi`).
    #[inline(always)]
    pub fn clamp(self, lo: Self, hi: Self) -> Self {
        self.zip(lo, |x, lo| if x < lo { lo } else { x }).zip(hi, |x, hi| if x > hi { hi } else { x })
    }

    /// The two lanes summed (right + left).
    #[inline(always)]
    pub fn sum(self) -> R {
        self.0[0] + self.0[1]
    }

    /// Each lane rounded to precision `S` (the I/O seam's conversion).
    #[inline(always)]
    pub fn cast<S: Real>(self) -> PerWheel<S> {
        PerWheel([S::from_f64(self.0[0].to_f64()), S::from_f64(self.0[1].to_f64())])
    }
}

impl<R: Real> Add for PerWheel<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1]])
    }
}

impl<R: Real> AddAssign for PerWheel<R> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<R: Real> Sub for PerWheel<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1]])
    }
}

impl<R: Real> Mul for PerWheel<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self([self.0[0] * o.0[0], self.0[1] * o.0[1]])
    }
}

impl<R: Real> Neg for PerWheel<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self([-self.0[0], -self.0[1]])
    }
}

/// What the per-wheel laws are written over: a [`Real`] for one wheel (and their unit tests),
/// [`PerWheel`] for both at once in the stepper. Each lane computes exactly what its scalar does.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> + Send + Sync
{
    /// The scalar of each lane.
    type Scalar: Real;
    /// `v` rounded to the scalar, in every lane (for constants written in `f64`: folded at
    /// compile time).
    fn splat(v: f64) -> Self;
    /// `v` in every lane.
    fn fill(v: Self::Scalar) -> Self;
    /// Lane-wise: values with |x| below the scalar's [`Real::TINY`] become 0 (see [`TINY`]).
    fn flush_tiny(self) -> Self;
    /// Lane-wise choice: this value in the lanes where `keep` is true, `other` in the rest (a
    /// scalar lane follows `keep[0]`).
    fn pick(self, other: Self, keep: [bool; 2]) -> Self;
}

/// States of decaying filters and of the plant below this magnitude are set to exactly 0. Left
/// alone, a state at rest decays into subnormal floats, whose arithmetic costs ~100 cycles per
/// operation on x86 (a robot standing still made every step ~15× slower); so do products that
/// underflow, such as the square of a turn computed from such a state. 10⁻¹⁴⁰ of any SI unit here
/// is physically nothing, and high enough that the products the step forms from a state above it
/// (with coefficients ≥ 10⁻¹²; the square of a per-tick turn) stay normal numbers. (`f32`'s
/// threshold is [`Real::TINY`] of `f32`.)
pub const TINY: f64 = 1e-140;

#[inline(always)]
fn flush<R: Real>(v: R) -> R {
    if v.abs() < R::TINY {
        R::ZERO
    } else {
        v
    }
}

impl Lane for f64 {
    type Scalar = f64;
    #[inline(always)]
    fn pick(self, other: Self, keep: [bool; 2]) -> Self {
        if keep[0] {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn fill(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn flush_tiny(self) -> Self {
        flush(self)
    }
}

impl Lane for f32 {
    type Scalar = f32;
    #[inline(always)]
    fn pick(self, other: Self, keep: [bool; 2]) -> Self {
        if keep[0] {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn fill(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn flush_tiny(self) -> Self {
        flush(self)
    }
}

impl<R: Real> Lane for PerWheel<R> {
    type Scalar = R;
    #[inline(always)]
    fn pick(self, other: Self, keep: [bool; 2]) -> Self {
        Self([if keep[0] { self.0[0] } else { other.0[0] }, if keep[1] { self.0[1] } else { other.0[1] }])
    }
    #[inline(always)]
    fn splat(v: f64) -> Self {
        PerWheel::splat(R::from_f64(v))
    }
    #[inline(always)]
    fn fill(v: R) -> Self {
        PerWheel::splat(v)
    }
    #[inline(always)]
    fn flush_tiny(self) -> Self {
        self.map(flush)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_independent_scalar_operations() {
        let a = PerWheel::new(1.5, -2.0);
        let b = PerWheel::new(0.25, 3.0);
        assert_eq!((a + b).0, [1.75, 1.0]);
        assert_eq!((a - b).0, [1.25, -5.0]);
        assert_eq!((a * b).0, [0.375, -6.0]);
        assert_eq!((-a).0, [-1.5, 2.0]);
        assert_eq!(a.clamp(PerWheel::splat(0.0), PerWheel::splat(1.0)).0, [1.0, 0.0]);
        assert!(PerWheel::new(f64::NAN, 0.5).clamp(PerWheel::splat(0.0), PerWheel::splat(1.0)).0[0].is_nan());
        assert_eq!(a.sum(), -0.5);
        assert_eq!(a.zip(b, f64::max).0, [1.5, 3.0]);
        assert_eq!(core::mem::align_of::<PerWheel>(), 16);
        // Below TINY: 0; from TINY up: untouched.
        let f = PerWheel::new(TINY * 0.99, -TINY * 0.99).flush_tiny();
        assert_eq!(f.0, [0.0, 0.0]);
        assert_eq!((-1e-300f64).flush_tiny(), 0.0);
        assert_eq!(f64::from_bits(1).flush_tiny(), 0.0);
        for v in [TINY, -TINY, 2e-134, -3.7e-120, 1e-20, 0.3, -12.5, 1e300, f64::MAX] {
            assert_eq!(v.flush_tiny(), v);
        }
        assert!(f64::NAN.flush_tiny().is_nan() && f64::INFINITY.flush_tiny() == f64::INFINITY);
        assert_eq!(f64::NEG_INFINITY.flush_tiny(), f64::NEG_INFINITY);
    }

    #[test]
    fn single_precision_lanes() {
        let a = PerWheel::new(1.5f32, -2.0);
        assert_eq!((a * PerWheel::splat(2.0)).0, [3.0, -4.0]);
        assert_eq!(<PerWheel<f32> as Lane>::splat(0.1).0, [0.1f32; 2]);
        assert_eq!(PerWheel::new(0.1f64, -3.0).cast::<f32>().0, [0.1f32, -3.0]);
        assert_eq!(PerWheel::new(0.1f32, 2.5).cast::<f64>().0, [f64::from(0.1f32), 2.5]);
        // f32's threshold: 1e-20 flushes below, not above; never a subnormal left.
        assert_eq!(PerWheel::new(9e-21f32, -9e-21).flush_tiny().0, [0.0, 0.0]);
        assert_eq!(2e-20f32.flush_tiny(), 2e-20);
        assert_eq!(f32::from_bits(1).flush_tiny(), 0.0);
    }
}
