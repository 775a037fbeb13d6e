//! Planar pose and the exact-arc update shared by the robot and the reference robot.

use crate::real::Real;
use crate::wheels::{Lane, PerWheel};

/// Pose of a differential-drive robot: position (m) and heading φ (rad, counter-clockwise from
/// the x axis, not wrapped). `f64` except in a single-precision controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose<R = f64> {
    /// x, m.
    pub x: R,
    /// y, m.
    pub y: R,
    /// Heading φ, rad.
    pub phi: R,
}

impl<R: Real> Pose<R> {
    /// A pose.
    pub const fn new(x: R, y: R, phi: R) -> Self {
        Self { x, y, phi }
    }

    /// Each coordinate rounded to precision `S` (the I/O seam's conversion).
    #[inline(always)]
    pub fn cast<S: Real>(self) -> Pose<S> {
        Pose {
            x: S::from_f64(self.x.to_f64()),
            y: S::from_f64(self.y.to_f64()),
            phi: S::from_f64(self.phi.to_f64()),
        }
    }
}

impl Pose {
    /// Advances along a circular arc of length `ds` (m) that turns by `dphi` (rad) (docs/model.md §3):
    /// x += Δs·f·cos(φ + Δφ/2), y += Δs·f·sin(φ + Δφ/2), φ += Δφ with f = sin(Δφ/2)/(Δφ/2).
    /// Exact for constant curvature over the step.
    #[inline]
    pub fn advance_arc(&mut self, ds: f64, dphi: f64) {
        let half = 0.5 * dphi;
        let f = sinc(half);
        let (s, c) = Real::sin_cos(self.phi + half);
        let chord = ds * f;
        self.x += chord * c;
        self.y += chord * s;
        self.phi += dphi;
    }
}

/// sin(h)/h, by its Taylor series for small h (where the quotient also loses accuracy).
#[inline]
pub fn sinc<R: Real>(h: R) -> R {
    if h.abs() < R::from_f64(SMALL_ANGLE) {
        sinc_series(h * h)
    } else {
        h.sin() / h
    }
}

// The small-angle series, written once over `Lane` so that one pose (f64) and two side by side
// (`PerWheel`) compute exactly the same thing.

/// sin(h)/h from h² for |h| < [`SMALL_ANGLE`]: the first omitted term, h⁶/5040, is below
/// 2·10⁻²² (far under an ulp).
#[inline(always)]
fn sinc_series<T: Lane>(h2: T) -> T {
    let one = T::splat(1.0);
    one - h2 * T::splat(1.0 / 6.0) * (one - h2 * T::splat(1.0 / 20.0))
}

/// (sin h, cos h) for |h| < [`SMALL_ANGLE`] (first omitted terms h⁷/5040 and h⁸/40320: below
/// 10⁻²⁴).
#[inline(always)]
fn small_sin_cos<T: Lane>(h: T) -> (T, T) {
    let one = T::splat(1.0);
    let h2 = h * h;
    let cos =
        one - h2 * T::splat(0.5) * (one - h2 * T::splat(1.0 / 12.0) * (one - h2 * T::splat(1.0 / 30.0)));
    (h * sinc_series(h2), cos)
}

/// Angle addition: (sin, cos) of a + b from those of a and b.
#[inline(always)]
fn add_angles<T: Lane>((sa, ca): (T, T), (sb, cb): (T, T)) -> (T, T) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
}

/// One Newton step towards sin² + cos² = 1 (enough for a pair within a few ulps of it).
#[inline(always)]
fn normalised<T: Lane>((s, c): (T, T)) -> (T, T) {
    let k = T::splat(1.5) - T::splat(0.5) * (s * s + c * c);
    (s * k, c * k)
}

/// Below this |angle| (rad) sin and cos come from short Taylor series, exact to well under an
/// ulp; per-step turns of a robot are ~10⁻⁵ rad, so the step never calls libm for them.
pub const SMALL_ANGLE: f64 = 1e-3;

/// sin and cos of an angle, carried along with it so that consecutive small rotations cost a
/// few multiplications instead of a libm call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig<R = f64> {
    /// sin of the angle.
    pub sin: R,
    /// cos of the angle.
    pub cos: R,
}

impl<R: Real> Default for Trig<R> {
    fn default() -> Self {
        Self { sin: R::ZERO, cos: R::ONE }
    }
}

impl<R: Real> Trig<R> {
    /// sin and cos of `a` (rad): by libm for `f64`, by single-precision polynomials for `f32`
    /// ([`Real::sin_cos`]).
    #[inline]
    pub fn of(a: R) -> Self {
        let (sin, cos) = a.sin_cos();
        Self { sin, cos }
    }

    /// sin and cos of (this angle + `h`), where `target` is that sum: by angle addition with
    /// series for a small `h` (renormalised, so the norm cannot drift), by libm of `target`
    /// otherwise.
    #[inline]
    pub fn rotated(self, h: R, target: R) -> Self {
        if h.abs() >= R::from_f64(SMALL_ANGLE) {
            return Self::of(target);
        }
        self.rotate_by(Self::small(h)).normalised()
    }

    /// sin and cos of a |h| < [`SMALL_ANGLE`] by their Taylor series.
    #[inline]
    pub(crate) fn small(h: R) -> Self {
        Self::from_pair(small_sin_cos(h))
    }

    /// Angle addition: this angle + `r`'s.
    #[inline]
    pub(crate) fn rotate_by(self, r: Self) -> Self {
        Self::from_pair(add_angles(self.pair(), r.pair()))
    }

    /// One Newton step towards sin² + cos² = 1.
    #[inline]
    fn normalised(self) -> Self {
        Self::from_pair(normalised(self.pair()))
    }

    #[inline(always)]
    fn pair(self) -> (R, R) {
        (self.sin, self.cos)
    }

    #[inline(always)]
    fn from_pair((sin, cos): (R, R)) -> Self {
        Self { sin, cos }
    }

    /// sin and cos of (this angle − `other`'s angle).
    #[inline]
    pub fn minus(self, other: Self) -> Self {
        Self {
            sin: self.sin * other.cos - self.cos * other.sin,
            cos: self.cos * other.cos + self.sin * other.sin,
        }
    }

    /// Both rounded to precision `S` (the I/O seam's conversion).
    #[inline(always)]
    pub fn cast<S: Real>(self) -> Trig<S> {
        Trig { sin: S::from_f64(self.sin.to_f64()), cos: S::from_f64(self.cos.to_f64()) }
    }
}

/// A pose with the sin and cos of its heading carried along (the robot's and the reference
/// robot's), advanced by the same exact-arc update as [`Pose::advance_arc`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackedPose {
    /// The pose.
    pub pose: Pose,
    /// sin and cos of `pose.phi`.
    pub trig: Trig,
}

impl TrackedPose {
    /// Starts at `pose`.
    pub fn new(pose: Pose) -> Self {
        Self { pose, trig: Trig::of(pose.phi) }
    }

    /// [`Pose::advance_arc`] with the midpoint and end headings' trigonometry by rotation.
    #[inline]
    pub fn advance_arc(&mut self, ds: f64, dphi: f64) {
        let half = 0.5 * dphi;
        let chord = ds * sinc(half);
        let (mid, end) = if half.abs() < SMALL_ANGLE {
            // The same half-turn twice: start → midpoint → end.
            let r = Trig::small(half);
            let mid = self.trig.rotate_by(r);
            (mid, mid.rotate_by(r).normalised())
        } else {
            (Trig::of(self.pose.phi + half), Trig::of(self.pose.phi + dphi))
        };
        self.pose.x += chord * mid.cos;
        self.pose.y += chord * mid.sin;
        self.pose.phi += dphi;
        self.trig = end;
    }
}

/// Two [`TrackedPose`]s side by side, lane 0 and lane 1 (the plant's robot and, in the
/// stepper, the reference robot), advanced together: each operation of the arc update serves
/// both, which halves its cost; each lane is bit-for-bit [`TrackedPose::advance_arc`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePair {
    /// x, m.
    pub x: PerWheel,
    /// y, m.
    pub y: PerWheel,
    /// φ, rad.
    pub phi: PerWheel,
    /// sin φ.
    pub sin: PerWheel,
    /// cos φ.
    pub cos: PerWheel,
}

impl PosePair {
    /// Lane 0 at `a`, lane 1 at `b`.
    pub fn new(a: Pose, b: Pose) -> Self {
        let mut p = Self {
            x: PerWheel::default(),
            y: PerWheel::default(),
            phi: PerWheel::default(),
            sin: PerWheel::default(),
            cos: PerWheel::default(),
        };
        p.set(0, TrackedPose::new(a));
        p.set(1, TrackedPose::new(b));
        p
    }

    /// Lane `j` (0 or 1).
    #[inline]
    pub fn get(&self, j: usize) -> TrackedPose {
        let j = j & 1;
        TrackedPose {
            pose: Pose::new(self.x.0[j], self.y.0[j], self.phi.0[j]),
            trig: Trig { sin: self.sin.0[j], cos: self.cos.0[j] },
        }
    }

    /// Sets lane `j` (0 or 1).
    pub fn set(&mut self, j: usize, p: TrackedPose) {
        let j = j & 1;
        (self.x.0[j], self.y.0[j], self.phi.0[j]) = (p.pose.x, p.pose.y, p.pose.phi);
        (self.sin.0[j], self.cos.0[j]) = (p.trig.sin, p.trig.cos);
    }

    /// Advances lane j along an arc of length `ds.0[j]` (m) turning by `dphi.0[j]` (rad).
    // Always: inside the plant step, itself forced inline into both copies of the closed loop's
    // step, the inliner otherwise leaves this a call (+8 to +11 instructions a tick).
    #[inline(always)]
    pub fn advance_arcs(&mut self, ds: PerWheel, dphi: PerWheel) {
        let half = dphi * PerWheel::splat(0.5);
        if !(half.0[0].abs() < SMALL_ANGLE && half.0[1].abs() < SMALL_ANGLE) {
            return self.advance_arcs_libm(ds, dphi);
        }
        let (sh, ch) = small_sin_cos(half);
        let chord = ds * sinc_series(half * half);
        let (ms, mc) = add_angles((self.sin, self.cos), (sh, ch));
        let (es, ec) = normalised(add_angles((ms, mc), (sh, ch)));
        self.x += chord * mc;
        self.y += chord * ms;
        self.phi += dphi;
        self.sin = es;
        self.cos = ec;
    }

    /// A turn of ≥ [`SMALL_ANGLE`] in either lane: each lane on its own (libm where needed).
    #[cold]
    fn advance_arcs_libm(&mut self, ds: PerWheel, dphi: PerWheel) {
        for j in 0..2 {
            let mut p = self.get(j);
            p.advance_arc(ds.0[j], dphi.0[j]);
            self.set(j, p);
        }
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
        let h = SMALL_ANGLE * 0.999;
        assert!((sinc(h) - crate::math::sin(h) / h).abs() < 2e-16);
        assert!((sinc(0.5f64) - crate::math::sin(0.5) / 0.5).abs() == 0.0);
        // f32: the series and the quotient agree at the switch to a few f32 ulps.
        let h32 = (SMALL_ANGLE * 0.999) as f32;
        assert!((sinc(h32) - Real::sin(h32) / h32).abs() < 3e-7);
    }

    #[test]
    fn small_angle_series_are_libm_to_an_ulp() {
        // Up to SMALL_ANGLE, where the h⁴ term of cos (4·10⁻¹⁴) is hundreds of ulps: each
        // coefficient matters there (the small rotations below, 10⁻⁵ rad, do not see it).
        for k in 1..=2_000 {
            for h in [f64::from(k) * (SMALL_ANGLE / 2_000.0), -f64::from(k) * (SMALL_ANGLE / 2_000.0)] {
                let h = if h.abs() >= SMALL_ANGLE { h * 0.999_999 } else { h };
                let (s, c): (f64, f64) = small_sin_cos(h);
                let (ls, lc) = crate::math::sin_cos(h);
                assert!((c - lc).abs() <= 1.2e-16, "cos {h:e}: {c:e} against {lc:e}");
                assert!((s - ls).abs() <= 2.0 * f64::EPSILON * h.abs(), "sin {h:e}: {s:e} against {ls:e}");
            }
        }
    }

    #[test]
    fn small_rotations_track_libm() {
        // 10⁶ rotations by 10⁻⁵ rad (and a few large ones) stay on sin/cos of the summed angle.
        // The reference angle is summed with Kahan compensation: a plain sum's own rounding
        // (~10⁻¹¹ after 10⁶ additions) would swamp what is being checked.
        let mut t = Trig::of(0.3);
        let (mut a, mut comp) = (0.3_f64, 0.0_f64);
        for k in 0..1_000_000u32 {
            let h = if k % 250_000 == 0 { 0.01 } else { 1e-5 * (1.0 + f64::from(k % 7) * 0.1) };
            let y = h - comp;
            let sum = a + y;
            comp = (sum - a) - y;
            a = sum;
            t = t.rotated(h, a);
        }
        let exact = Trig::of(a);
        assert!((t.sin - exact.sin).abs() < 1e-12 && (t.cos - exact.cos).abs() < 1e-12, "{t:?} {exact:?}");
        let d = Trig::of(1.0).minus(Trig::of(0.25));
        assert!((d.sin - 0.75f64.sin()).abs() < 4e-16 && (d.cos - 0.75f64.cos()).abs() < 4e-16);
    }

    #[test]
    fn paired_arcs_equal_single_arcs_bit_for_bit() {
        let (mut a1, mut b1) =
            (TrackedPose::new(Pose::new(0.1, 0.2, 0.3)), TrackedPose::new(Pose::new(-1.0, 0.5, -2.0)));
        let mut pair = PosePair::new(a1.pose, b1.pose);
        for k in 0..20_000u32 {
            // Mostly small turns, now and then one lane (or both) large enough for libm.
            let big = |m: u32| if k % m == 0 { 0.01 } else { 0.0 };
            let ds = [1e-5 * f64::from(k % 5), 2e-5];
            let dphi = [2e-5 * (f64::from(k % 13) - 6.0) + big(997), -3e-5 + big(1499)];
            pair.advance_arcs(PerWheel(ds), PerWheel(dphi));
            a1.advance_arc(ds[0], dphi[0]);
            b1.advance_arc(ds[1], dphi[1]);
            assert_eq!((pair.get(0), pair.get(1)), (a1, b1), "tick {k}");
        }
    }

    #[test]
    fn large_turns_and_rotations_are_libm_s() {
        // At and beyond SMALL_ANGLE the series would be off (h⁷/5040 at h = 0.5 is 1.5·10⁻⁶):
        // these take libm of the target angle.
        for (phi0, h) in [(0.3, 0.5), (-2.0, -0.9), (1.0, 0.002)] {
            let t = Trig::of(phi0).rotated(h, phi0 + h);
            let exact = Trig::of(phi0 + h);
            assert!(
                (t.sin - exact.sin).abs() < 1e-15 && (t.cos - exact.cos).abs() < 1e-15,
                "{phi0} + {h}: {t:?}"
            );
            for ds in [0.3, -0.1] {
                let mut plain = Pose::new(1.0, 2.0, phi0);
                let mut tracked = TrackedPose::new(plain);
                plain.advance_arc(ds, 2.0 * h);
                tracked.advance_arc(ds, 2.0 * h);
                let (p, q) = (plain, tracked.pose);
                assert!(
                    (p.x - q.x).abs() < 1e-15 && (p.y - q.y).abs() < 1e-15 && p.phi == q.phi,
                    "{p:?} {q:?}"
                );
                let end = Trig::of(p.phi);
                assert!(
                    (tracked.trig.sin - end.sin).abs() < 1e-15 && (tracked.trig.cos - end.cos).abs() < 1e-15
                );
            }
        }
    }

    #[test]
    fn trig_cast_rounds_each_value() {
        let t = Trig::of(0.3_f64);
        let c: Trig<f32> = t.cast();
        assert_eq!((c.sin, c.cos), (t.sin as f32, t.cos as f32));
        let back: Trig<f64> = c.cast();
        assert_eq!((back.sin, back.cos), (f64::from(c.sin), f64::from(c.cos)));
    }

    #[test]
    fn tracked_pose_matches_plain_pose() {
        let mut a = Pose::new(0.1, 0.2, 0.3);
        let mut b = TrackedPose::new(a);
        for k in 0..100_000u32 {
            let dphi = 2e-5 * (f64::from(k % 13) - 6.0);
            a.advance_arc(1e-5, dphi);
            b.advance_arc(1e-5, dphi);
        }
        assert!((a.x - b.pose.x).abs() < 1e-13 && (a.y - b.pose.y).abs() < 1e-13 && a.phi == b.pose.phi);
    }
}
