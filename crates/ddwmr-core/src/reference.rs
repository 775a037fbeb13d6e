//! The reference robot on the controller's side of the I/O seam, in the controller's
//! precision, and [`Precision`]: which reference a whole controller of a given scalar runs.
//!
//! A board runs the controller and its reference robot (eq. 3 along the trajectory of eq. 45–47)
//! on the same core, so a single-precision controller wants a single-precision reference too:
//! otherwise the reference alone would cost ~6,000 instructions of software double per tick on
//! a Cortex-M4F. In `f64` the task keeps the [`ReferenceRobot`] it always had
//! ([`DoubleReference`], bit for bit). In `f32` it runs a [`TickReference`], which keeps a whole
//! run accurate in single precision (docs/model.md §10):
//!
//! - **time** is never an `f32`: the trajectory is compiled for the base step into segments
//!   located by tick index ([`TickTrajectory`]), and within a segment s = (k − k₀ − f₀)·dt/(t₁ − t₀)
//!   is formed from a small integer tick offset, so it is as accurate at the end of a long run
//!   as at its start;
//! - **the pose** x*, y*, φ* are compensated sums ([`Sum`]) of the per-tick arc increments;
//! - **sin φ*, cos φ*** are evaluated from φ* every tick ([`Real::sin_cos`], single-precision
//!   polynomials) instead of being rotated along, whose rounding would drift in `f32`.
//!
//! The simulation, the plant and the metrics keep their `f64` reference; only the controller's
//! inputs come from this one.

use core::fmt::Debug;

use crate::pose::{sinc, Pose, TrackedPose, Trig, SMALL_ANGLE};
use crate::real::{Accumulator, Real, Sum};
use crate::trajectory::{psi, RefSample, ReferenceRobot, Trajectory, MAX_SEGMENTS};

/// One segment of a [`TickTrajectory`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct TickSegment<R> {
    /// The first tick k whose time k·dt (in `f64`) is at or past the segment's end t₁: the
    /// `f64` cursor's test, done once at construction.
    end: u64,
    /// k₀ = ⌊t₀/dt⌋.
    start: u64,
    /// f₀ = t₀/dt − k₀ ∈ [0, 1).
    frac: R,
    /// dt/(t₁ − t₀).
    scale: R,
    /// 1/(t₁ − t₀), 1/s.
    inv_dur: R,
    /// v_ref at t₀ and its change over the segment, m/s.
    v0: R,
    dv: R,
    /// ω_ref at t₀ and its change over the segment, rad/s.
    w0: R,
    dw: R,
}

/// A [`Trajectory`] compiled for a fixed base step dt and evaluated by tick index in precision
/// `R`: the same references as `Trajectory::eval(k·dt)` to the rounding of `R`, at constant
/// work per tick, with no time variable that loses resolution as a run goes on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickTrajectory<R> {
    segs: [TickSegment<R>; MAX_SEGMENTS],
    len: usize,
    /// The last segment's end values, held after it.
    v_end: R,
    w_end: R,
}

impl<R: Real> TickTrajectory<R> {
    /// `traj` for base step `dt` (s, positive and finite: checked by the constructors that take
    /// a rate).
    pub fn new(traj: &Trajectory, dt: f64) -> Self {
        let c = R::from_f64;
        let mut out =
            Self { segs: [TickSegment::default(); MAX_SEGMENTS], len: 0, v_end: R::ZERO, w_end: R::ZERO };
        for (i, s) in traj.segments().iter().take(MAX_SEGMENTS).enumerate() {
            let a = s.t0 / dt;
            let start = floor_ticks(a);
            let dur = s.t1 - s.t0;
            out.segs[i] = TickSegment {
                end: first_tick_at(s.t1, dt),
                start,
                frac: c(a - start as f64),
                scale: c(dt / dur),
                inv_dur: c(1.0 / dur),
                v0: c(s.v0),
                dv: c(s.v1 - s.v0),
                w0: c(s.w0),
                dw: c(s.w1 - s.w0),
            };
            out.len = i + 1;
            (out.v_end, out.w_end) = (c(s.v1), c(s.w1));
        }
        out
    }

    /// The references of segment `i` at tick `k` (ψ's argument clamped to [0, 1]).
    #[inline]
    fn eval_segment(&self, i: usize, k: u64) -> RefSample<R> {
        let g = &self.segs[i.min(MAX_SEGMENTS - 1)];
        // k − k₀ as a small integer: exact in f32 up to 2²⁴ ticks (335 s at 50 kHz) into a
        // segment, a relative 6·10⁻⁸ beyond; saturated at ±2³¹ (12 h at 50 kHz, where s is
        // 1 for any segment shorter than that).
        let off = (k.wrapping_sub(g.start) as i64).clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
        let s = (R::from_i32(off) - g.frac) * g.scale;
        let s = if s < R::ZERO {
            R::ZERO
        } else if s > R::ONE {
            R::ONE
        } else {
            s
        };
        let (p, dp) = psi(s);
        let dp = dp * g.inv_dur;
        RefSample { v: g.v0 + g.dv * p, w: g.w0 + g.dw * p, v_dot: g.dv * dp, w_dot: g.dw * dp }
    }
}

/// ⌊a⌋ as a tick count (0 for a < 0 or NaN; a is t₀/dt ≥ 0 for a validated trajectory).
fn floor_ticks(a: f64) -> u64 {
    let k = libm::floor(a);
    if k >= 0.0 && k < u64::MAX as f64 {
        k as u64
    } else {
        0
    }
}

/// The first tick k with (k as f64)·dt ≥ t (as [`Cursor::eval`](crate::trajectory::Cursor::eval)
/// tests it).
fn first_tick_at(t: f64, dt: f64) -> u64 {
    let mut k = floor_ticks(t / dt);
    // The rounded quotient is within a tick of the answer; step to it (at most two steps).
    while k > 0 && (k - 1) as f64 * dt >= t {
        k -= 1;
    }
    while (k as f64) * dt < t && k < u64::MAX {
        k += 1;
    }
    k
}

/// A position in a [`TickTrajectory`] for increasing ticks (at most one segment per tick, which
/// the trajectory's check against the base step guarantees).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct TickCursor {
    idx: usize,
}

impl TickCursor {
    /// At tick 0.
    fn start<R>(traj: &TickTrajectory<R>) -> Self {
        let len = traj.len.min(MAX_SEGMENTS);
        Self { idx: traj.segs[..len].iter().position(|s| s.end > 0).unwrap_or(len) }
    }

    /// References at tick `k`, not earlier than at the previous call.
    #[inline]
    fn eval<R: Real>(&mut self, traj: &TickTrajectory<R>, k: u64) -> RefSample<R> {
        let len = traj.len;
        if self.idx < len && k >= traj.segs[self.idx.min(MAX_SEGMENTS - 1)].end {
            self.idx += 1;
        }
        if self.idx >= len {
            return RefSample { v: traj.v_end, w: traj.w_end, v_dot: R::ZERO, w_dot: R::ZERO };
        }
        traj.eval_segment(self.idx, k)
    }
}

/// The reference robot of eq. 3 in precision `R`, advanced by tick index (see the module
/// documentation): the same exact-arc update with trapezoidal increments as
/// [`ReferenceRobot`] (docs/model.md §4), with compensated sums for the pose and the heading's
/// sine and cosine evaluated every tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickReference<R: Real> {
    traj: TickTrajectory<R>,
    cursor: TickCursor,
    dt: R,
    x: Sum<R>,
    y: Sum<R>,
    phi: Sum<R>,
    trig: Trig<R>,
    now: RefSample<R>,
}

impl<R: Real> TickReference<R> {
    /// At tick 0, at the origin, following `traj` with base step `dt` (s).
    pub fn new(traj: &Trajectory, dt: f64) -> Self {
        let traj = TickTrajectory::new(traj, dt);
        let mut cursor = TickCursor::start(&traj);
        let now = cursor.eval(&traj, 0);
        let zero = Sum::<R>::new(R::ZERO);
        Self { traj, cursor, dt: R::from_f64(dt), x: zero, y: zero, phi: zero, trig: Trig::default(), now }
    }
}

/// The reference robot as a controller-side task runs it: the pose, the heading's sine and
/// cosine and the velocities at the current tick, advanced once per tick.
pub trait TaskReference<R: Real>: Copy + Debug + PartialEq + Send + Sync {
    /// At tick 0 (at the origin), following `traj` with base step `dt` (s, positive; every
    /// segment at least one tick long).
    fn start(traj: &Trajectory, dt: f64) -> Self;
    /// Pose (x*, y*, φ*) at the current tick.
    fn pose(&self) -> Pose<R>;
    /// sin φ*, cos φ* at the current tick.
    fn trig(&self) -> Trig<R>;
    /// v_ref, ω_ref and their rates at the current tick.
    fn now(&self) -> RefSample<R>;
    /// Advances to tick `k_next`, the one after the current.
    fn advance(&mut self, k_next: u64);
    /// Back to tick 0 (as after [`start`](Self::start)).
    fn reset(&mut self);
}

impl<R: Real> TaskReference<R> for TickReference<R> {
    fn start(traj: &Trajectory, dt: f64) -> Self {
        Self::new(traj, dt)
    }

    fn reset(&mut self) {
        self.cursor = TickCursor::start(&self.traj);
        self.now = self.cursor.eval(&self.traj, 0);
        let zero = Sum::<R>::new(R::ZERO);
        (self.x, self.y, self.phi, self.trig) = (zero, zero, zero, Trig::default());
    }

    #[inline]
    fn pose(&self) -> Pose<R> {
        Pose::new(self.x.value(), self.y.value(), self.phi.value())
    }

    #[inline]
    fn trig(&self) -> Trig<R> {
        self.trig
    }

    #[inline]
    fn now(&self) -> RefSample<R> {
        self.now
    }

    #[inline]
    fn advance(&mut self, k_next: u64) {
        let half = R::from_f64(0.5);
        let next = self.cursor.eval(&self.traj, k_next);
        let ds = half * (self.now.v + next.v) * self.dt;
        let dphi = half * (self.now.w + next.w) * self.dt;
        self.now = next;
        let h = half * dphi;
        let chord = ds * sinc(h);
        // The midpoint heading's sine and cosine: the current ones rotated by the half turn
        // (series), or evaluated for a large turn.
        let mid = if h.abs() < R::from_f64(SMALL_ANGLE) {
            self.trig.rotate_by(Trig::small(h))
        } else {
            Trig::of(self.phi.value() + h)
        };
        self.x.add(chord * mid.cos);
        self.y.add(chord * mid.sin);
        self.phi.add(dphi);
        self.trig = Trig::of(self.phi.value());
    }
}

/// The double-precision task's reference: the trajectory, its [`ReferenceRobot`] and the base
/// step, advanced with t = k·dt exactly as before there was a choice of precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DoubleReference {
    trajectory: Trajectory,
    robot: ReferenceRobot,
    dt: f64,
}

impl DoubleReference {
    /// The reference robot (at the current tick).
    pub fn robot(&self) -> &ReferenceRobot {
        &self.robot
    }
}

impl TaskReference<f64> for DoubleReference {
    fn start(traj: &Trajectory, dt: f64) -> Self {
        Self { trajectory: *traj, robot: ReferenceRobot::new(traj), dt }
    }

    fn reset(&mut self) {
        self.robot = ReferenceRobot::new(&self.trajectory);
    }

    #[inline]
    fn pose(&self) -> Pose {
        self.robot.pose
    }

    #[inline]
    fn trig(&self) -> Trig {
        self.robot.trig
    }

    #[inline]
    fn now(&self) -> RefSample {
        self.robot.now
    }

    #[inline]
    fn advance(&mut self, k_next: u64) {
        self.robot.advance(&self.trajectory, k_next as f64 * self.dt, self.dt);
    }
}

/// The precision of a whole controller side: the controller's scalar and the reference robot
/// it tracks. `f64` (the default everywhere) or `f32`.
pub trait Precision: Real {
    /// The reference a [`ControlTask`](crate::runtime::task::ControlTask) runs.
    type Reference: TaskReference<Self>;
    /// What a [`Simulation`](crate::Simulation) keeps for its controller besides the `f64`
    /// reference robot the plant carries for the records and metrics: nothing in `f64` (that
    /// one is the controller's too), a [`TickReference`] in `f32`.
    type SimReference: Copy + Debug + PartialEq + Send + Sync;

    /// The simulation's controller-side reference at tick 0.
    fn sim_reference(traj: &Trajectory, dt: f64) -> Self::SimReference;
    /// The controller's reference pose, heading trigonometry and velocities this tick, from
    /// the simulation's own (`own`) or its `f64` one (`shared` pose, `refs` velocities).
    fn sim_inputs(
        own: &Self::SimReference,
        shared: &TrackedPose,
        refs: &RefSample,
    ) -> (Pose<Self>, Trig<Self>, RefSample<Self>);
    /// Advances the simulation's own reference to tick `k_next`.
    fn sim_advance(own: &mut Self::SimReference, k_next: u64);
}

impl Precision for f64 {
    type Reference = DoubleReference;
    type SimReference = ();

    fn sim_reference(_: &Trajectory, _: f64) {}

    #[inline(always)]
    fn sim_inputs(_: &(), shared: &TrackedPose, refs: &RefSample) -> (Pose, Trig, RefSample) {
        (shared.pose, shared.trig, *refs)
    }

    #[inline(always)]
    fn sim_advance(_: &mut (), _: u64) {}
}

impl Precision for f32 {
    type Reference = TickReference<f32>;
    type SimReference = TickReference<f32>;

    fn sim_reference(traj: &Trajectory, dt: f64) -> Self::SimReference {
        TickReference::new(traj, dt)
    }

    #[inline(always)]
    fn sim_inputs(
        own: &TickReference<f32>,
        _: &TrackedPose,
        _: &RefSample,
    ) -> (Pose<f32>, Trig<f32>, RefSample<f32>) {
        (own.pose(), own.trig, own.now)
    }

    #[inline(always)]
    fn sim_advance(own: &mut TickReference<f32>, k_next: u64) {
        own.advance(k_next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Segment;

    const DT: f64 = 2e-5;

    #[test]
    fn segment_ends_are_the_f64_cursor_s_ticks() {
        for (t, dt) in [(3.0, 2e-5), (1.0, 1e-4), (6.5, 2e-5), (0.3, 1.0 / 30_000.0), (16.8, 2e-5)] {
            let k = first_tick_at(t, dt);
            assert!((k as f64) * dt >= t && (k == 0 || ((k - 1) as f64) * dt < t), "{t} {dt}: {k}");
        }
        assert_eq!(first_tick_at(3.0, 2e-5), 150_000);
        assert_eq!(first_tick_at(0.0, 2e-5), 0);
        assert_eq!(floor_ticks(-1.0), 0);
    }

    #[test]
    fn tick_trajectory_is_the_trajectory_at_k_dt() {
        // A table that starts late and has segments off the tick grid.
        let odd = Trajectory::new(&[
            Segment::new(0.25, 1.0 + 1e-6, 0.0, 0.5, 0.0, 0.3),
            Segment::new(1.0 + 1e-6, 2.7, 0.5, 0.2, 0.3, -0.9),
        ])
        .unwrap();
        for traj in [Trajectory::paper(), odd] {
            let t64 = TickTrajectory::<f64>::new(&traj, DT);
            let t32 = TickTrajectory::<f32>::new(&traj, DT);
            let (mut c64, mut c32) = (TickCursor::start(&t64), TickCursor::start(&t32));
            let mut f = crate::trajectory::Cursor::default();
            f.seek(&traj, 0.0);
            for k in 0..=1_000_000u64 {
                let want = f.eval(&traj, k as f64 * DT);
                let (a, b) = (c64.eval(&t64, k), c32.eval(&t32, k));
                for (x, y, z) in [
                    (want.v, a.v, b.v),
                    (want.w, a.w, b.w),
                    (want.v_dot, a.v_dot, b.v_dot),
                    (want.w_dot, a.w_dot, b.w_dot),
                ] {
                    assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "k {k}: {want:?} {a:?}");
                    assert!((x - f64::from(z)).abs() <= 4e-6 * (1.0 + x.abs()), "k {k}: {want:?} {b:?}");
                }
            }
        }
    }

    #[test]
    fn tick_reference_follows_the_f64_reference_robot() {
        // The whole paper trajectory (16.8 s) and 3 s past its end: the f64 tick reference is
        // the f64 reference robot to ~1e-12; the f32 one stays within a few f32 roundings of
        // the position (not thousands, as plain f32 sums would drift).
        let traj = Trajectory::paper();
        let mut r = ReferenceRobot::new(&traj);
        let (mut a, mut b) = (TickReference::<f64>::new(&traj, DT), TickReference::<f32>::new(&traj, DT));
        let (mut worst64, mut worst32) = (0.0f64, 0.0f64);
        for k in 1..=990_000u64 {
            r.advance(&traj, k as f64 * DT, DT);
            a.advance(k);
            b.advance(k);
            let (p, q) = (a.pose(), b.pose().cast::<f64>());
            let d =
                |u: Pose| (u.x - r.pose.x).abs().max((u.y - r.pose.y).abs()).max((u.phi - r.pose.phi).abs());
            (worst64, worst32) = (worst64.max(d(p)), worst32.max(d(q)));
            let t = b.trig();
            assert!(
                (f64::from(t.sin) - r.trig.sin).abs() < 1e-6 && (f64::from(t.cos) - r.trig.cos).abs() < 1e-6
            );
        }
        assert!(worst64 < 1e-11, "f64: {worst64:e}");
        let mut fresh = b;
        fresh.reset();
        assert_eq!(fresh, TickReference::<f32>::new(&traj, DT));
        assert!(worst32 < 2e-6, "f32: {worst32:e}");
        // The path length Σ Δs* of the same f32 increments: compensated it stays within a
        // rounding of the f64 sum; plain, it drifts by percent (what the compensation is for).
        let (mut plain, mut comp, mut exact) = (0.0f32, Sum::<f32>::new(0.0), 0.0f64);
        let mut c = TickCursor::start(&b.traj);
        let mut now = c.eval(&b.traj, 0);
        for k in 1..=990_000u64 {
            let next = c.eval(&b.traj, k);
            let ds = 0.5 * (now.v + next.v) * (DT as f32);
            (plain, exact) = (plain + ds, exact + f64::from(ds));
            comp.add(ds);
            now = next;
        }
        let rel = |v: f32| (f64::from(v) - exact).abs() / exact;
        assert!(rel(comp.value()) < 1e-7, "compensated {}", rel(comp.value()));
        assert!(rel(plain) > 1e-3, "plain {}", rel(plain));
    }
}
