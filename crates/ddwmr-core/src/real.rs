//! The scalar a controller computes in: [`f64`], the default, or [`f32`] for cores whose FPU is
//! single precision only (Cortex-M4F, M33: every `f64` operation is a software routine there).
//! The plant, the metrics and the reference they are measured against are always `f64`; a
//! controller of another precision meets them at the I/O seam, where its measurements are
//! rounded to its scalar and its commands widened back (docs/model.md §10).
//!
//! The control laws are written once, over [`Lane`]s whose scalar is a `Real`: `f64` and `f32`
//! for one wheel, [`PerWheel<f64>`](crate::wheels::PerWheel) and `PerWheel<f32>` for both.
//! `f64` keeps every result of the double-precision controller bit for bit; `f32` adds what
//! single precision needs to stay accurate over a whole run (compensated sums, maths without
//! double precision).

use core::fmt::Debug;
use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::math;
/// The single-precision sine and cosine of the `f32` controller (accuracy documented there).
pub use crate::math::single;
use crate::wheels::Lane;

/// The scalar of a controller chosen at run time, by front ends that take it as a value (the
/// Python package's `precision="f32"`, a scenario file's `precision = "f32"`, the C API's
/// `precision` field); Rust code picks the type parameter directly (`Simulation<f32>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scalar {
    /// Double precision (the default; every result bit for bit that of the `f64` code).
    #[default]
    F64,
    /// Single precision, for cores with a single-precision FPU only (Cortex-M4F, M33).
    F32,
}

/// A floating-point scalar the controller can compute in (`f64` or `f32`).
pub trait Real:
    Lane<Scalar = Self>
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + PartialOrd
    + PartialEq
    + Default
    + Debug
    + Send
    + Sync
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Magnitude below which decaying filter states are set to exactly 0, so that they never
    /// reach the subnormal range (see [`wheels::TINY`](crate::wheels::TINY) for `f64`).
    const TINY: Self;
    /// Whether sums that run for a whole run (the PI and flatness integrals, the reference
    /// robot's pose) are compensated ([`Sum`]): adding 840,000 increments of 10⁻⁴ of the sum's
    /// size to an `f32` loses ~2 % of each; an `f64` keeps its plain sums (and its results).
    const COMPENSATED: bool;
    /// `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// The accumulator of long sums in this precision ([`Sum`]).
    type Sum<T: Lane<Scalar = Self> + Default + PartialEq + Debug>: Accumulator<T>;

    /// `v` rounded to this precision (to nearest).
    fn from_f64(v: f64) -> Self;
    /// This value as an `f64` (exact).
    fn to_f64(self) -> f64;
    /// `v` rounded to this precision (exact for |v| ≤ 2²⁴).
    fn from_i32(v: i32) -> Self;
    /// |self|.
    fn abs(self) -> Self;
    /// Neither NaN nor ±∞.
    fn is_finite(self) -> bool;
    /// sin self (rad).
    fn sin(self) -> Self;
    /// (sin self, cos self) (rad).
    fn sin_cos(self) -> (Self, Self);
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TINY: Self = crate::wheels::TINY;
    const COMPENSATED: bool = false;
    const NAME: &'static str = "f64";
    type Sum<T: Lane<Scalar = Self> + Default + PartialEq + Debug> = Plain<T>;

    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn from_i32(v: i32) -> Self {
        f64::from(v)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        math::sin(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        math::sin_cos(self)
    }
}

/// States below 10⁻²⁰ of their SI unit are nothing physical, and products of such a state with
/// the filter coefficients (≥ 10⁻¹²) stay above `f32`'s smallest normal number (1.2·10⁻³⁸).
const TINY_F32: f32 = 1e-20;

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TINY: Self = TINY_F32;
    const COMPENSATED: bool = true;
    const NAME: &'static str = "f32";
    type Sum<T: Lane<Scalar = Self> + Default + PartialEq + Debug> = Compensated<T>;

    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn from_i32(v: i32) -> Self {
        v as f32
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        math::single::sin(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        math::single::sin_cos(self)
    }
}

/// A sum of many increments kept to the accuracy of its scalar `T::Scalar`: [`Plain`] for
/// `f64` (bit for bit the `+=` it replaces, nothing else stored), [`Compensated`] for `f32`.
/// `T` is a scalar or a pair of lanes.
pub type Sum<T> = <<T as Lane>::Scalar as Real>::Sum<T>;

/// What a [`Sum`] does: start, read, add, and add only in some lanes (anti-windup).
pub trait Accumulator<T: Lane>: Copy + Default + PartialEq + Debug + Send + Sync {
    /// A sum starting at `value`.
    fn new(value: T) -> Self;
    /// The sum (for a compensated sum rounded to the scalar; the error carried is below half
    /// its last place).
    fn value(&self) -> T;
    /// The sum with `x` added.
    #[must_use]
    fn plus(self, x: T) -> Self;
    /// Adds `x`.
    #[inline(always)]
    fn add(&mut self, x: T) {
        *self = self.plus(x);
    }
    /// Anti-windup: the sum with `x` added in the lanes where `keep` is false; the lanes where
    /// it is true unchanged (for a scalar `keep[0]` decides).
    #[must_use]
    fn plus_unless(self, x: T, keep: [bool; 2]) -> Self;
}

/// A plain sum.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Plain<T>(T);

impl<T: Lane + Default + PartialEq + Debug> Accumulator<T> for Plain<T> {
    #[inline(always)]
    fn new(value: T) -> Self {
        Self(value)
    }
    #[inline(always)]
    fn value(&self) -> T {
        self.0
    }
    #[inline(always)]
    fn plus(self, x: T) -> Self {
        Self(self.0 + x)
    }
    #[inline(always)]
    fn plus_unless(self, x: T, keep: [bool; 2]) -> Self {
        Self(self.0.pick(self.0 + x, keep))
    }
}

/// A compensated sum: the rounding error of every addition is carried in `err` and fed into
/// the next (Kahan's compensation with Knuth's branch-free TwoSum, which is exact whatever the
/// magnitudes): after n additions the error is about one rounding of the sum, not n of them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Compensated<T> {
    sum: T,
    err: T,
}

impl<T: Lane + Default + PartialEq + Debug> Accumulator<T> for Compensated<T> {
    #[inline(always)]
    fn new(value: T) -> Self {
        Self { sum: value, err: T::splat(0.0) }
    }
    #[inline(always)]
    fn value(&self) -> T {
        self.sum
    }
    #[inline(always)]
    fn plus(self, x: T) -> Self {
        // y = x + the error carried so far; s = sum + y rounded, and its rounding error exactly
        // (TwoSum: six operations, no branch, no condition on the magnitudes).
        let y = x + self.err;
        let s = self.sum + y;
        let yy = s - self.sum;
        let err = (self.sum - (s - yy)) + (y - yy);
        Self { sum: s, err }
    }
    #[inline(always)]
    fn plus_unless(self, x: T, keep: [bool; 2]) -> Self {
        let new = self.plus(x);
        Self { sum: self.sum.pick(new.sum, keep), err: self.err.pick(new.err, keep) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wheels::PerWheel;

    #[test]
    fn conversions_round_and_widen() {
        assert_eq!(f32::from_f64(0.1), 0.1f32);
        assert_eq!(0.1f32.to_f64(), f64::from(0.1f32));
        assert_eq!(f64::from_f64(0.1).to_bits(), 0.1f64.to_bits());
        assert_eq!(<f32 as Real>::from_i32(16_777_217), 16_777_216.0);
        assert!(!<f32 as Real>::is_finite(f32::NAN) && <f64 as Real>::is_finite(1.0));
        assert_eq!((<f32 as Real>::NAME, <f64 as Real>::NAME), ("f32", "f64"));
    }

    #[test]
    fn f64_sum_is_the_plain_sum_bit_for_bit() {
        let (mut s, mut plain) = (Sum::<f64>::new(0.0), 0.0f64);
        for k in 0..10_000u32 {
            let x = (f64::from(k) * 0.37).sin() * 1e-5;
            s.add(x);
            plain += x;
            assert_eq!(s.value().to_bits(), plain.to_bits());
        }
    }

    #[test]
    fn f32_sum_of_a_run_of_increments_stays_accurate() {
        // 840,000 increments (16.8 s at 50 kHz) of a wheel-speed error times dt: the plain f32
        // sum drifts by a large fraction, the compensated one stays within an ulp or two.
        let dt = 2e-5f32;
        let (mut s, mut plain, mut exact) = (Sum::<f32>::new(0.0), 0.0f32, 0.0f64);
        for k in 0..840_000u32 {
            let e = 0.05 + 0.03 * (f64::from(k) * 1e-4).sin();
            let x = (e as f32) * dt;
            s.add(x);
            plain += x;
            exact += f64::from(x);
        }
        let rel = |v: f32| (f64::from(v) - exact).abs() / exact;
        assert!(rel(s.value()) < 1.2e-7, "compensated: {}", rel(s.value()));
        assert!(rel(plain) > 1e-4, "the plain sum should drift here: {}", rel(plain));
    }

    #[test]
    fn paired_sum_is_two_scalar_sums() {
        let (mut p, mut a, mut b) =
            (Sum::<PerWheel<f32>>::new(PerWheel::splat(0.5)), Sum::<f32>::new(0.5), Sum::<f32>::new(0.5));
        for k in 0..5000u32 {
            let (x, y) = ((k as f32 * 0.1).sin() * 1e-4, -(k as f32) * 1e-7);
            p.add(PerWheel::new(x, y));
            a.add(x);
            b.add(y);
            assert_eq!(p.value().0, [a.value(), b.value()]);
        }
    }
}
