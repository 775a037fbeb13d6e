//! Reference trajectory: piecewise Bézier blends of v_ref and ω_ref (eq. 45–47, Table 1) and the
//! reference robot of eq. 3 advanced with the exact-arc update (docs/model.md §4).

use crate::error::{finite, ConfigError, Reason, Result};
use crate::pose::{Pose, TrackedPose, Trig};
use crate::real::Real;

/// Fixed capacity of a segment table (no heap).
pub const MAX_SEGMENTS: usize = 32;

/// One segment over [t0, t1]: v_ref blends v0 → v1 and ω_ref blends w0 → w1 with ψ of eq. 47;
/// equal ends hold the value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Segment {
    /// Start time, s.
    pub t0: f64,
    /// End time, s.
    pub t1: f64,
    /// v_ref at t0, m/s.
    pub v0: f64,
    /// v_ref at t1, m/s.
    pub v1: f64,
    /// ω_ref at t0, rad/s.
    pub w0: f64,
    /// ω_ref at t1, rad/s.
    pub w1: f64,
}

impl Segment {
    /// A segment (validated when the table is built).
    pub const fn new(t0: f64, t1: f64, v0: f64, v1: f64, w0: f64, w1: f64) -> Self {
        Self { t0, t1, v0, v1, w0, w1 }
    }

    #[inline]
    fn eval(&self, inv_dur: f64, t: f64) -> RefSample {
        let s = ((t - self.t0) * inv_dur).clamp(0.0, 1.0);
        let (p, dp) = psi(s);
        let dp = dp * inv_dur;
        let dv = self.v1 - self.v0;
        let dw = self.w1 - self.w0;
        RefSample { v: self.v0 + dv * p, w: self.w0 + dw * p, v_dot: dv * dp, w_dot: dw * dp }
    }
}

/// ψ(s) = s³(10 − 15s + 6s²) of eq. 47 with s = (t − t_i)/(t_f − t_i) ∈ [0, 1], and dψ/ds.
#[inline]
pub fn psi<R: Real>(s: R) -> (R, R) {
    let c = R::from_f64;
    let s2 = s * s;
    let one_minus = R::ONE - s;
    (s2 * s * (c(10.0) + s * (c(-15.0) + c(6.0) * s)), c(30.0) * s2 * one_minus * one_minus)
}

/// Reference velocities and their analytic time derivatives at one instant (`f64`, or the
/// single-precision controller's scalar).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample<R = f64> {
    /// v_ref, m/s.
    pub v: R,
    /// ω_ref, rad/s.
    pub w: R,
    /// dv_ref/dt, m/s².
    pub v_dot: R,
    /// dω_ref/dt, rad/s².
    pub w_dot: R,
}

impl<R: Real> RefSample<R> {
    /// Each value rounded to precision `S`.
    #[inline(always)]
    pub fn cast<S: Real>(self) -> RefSample<S> {
        RefSample {
            v: S::from_f64(self.v.to_f64()),
            w: S::from_f64(self.w.to_f64()),
            v_dot: S::from_f64(self.v_dot.to_f64()),
            w_dot: S::from_f64(self.w_dot.to_f64()),
        }
    }
}

/// A validated segment table of at most [`MAX_SEGMENTS`] entries. Before the first segment its
/// start values hold; after the last its end values hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trajectory {
    segs: [Segment; MAX_SEGMENTS],
    inv_dur: [f64; MAX_SEGMENTS],
    len: usize,
}

/// Table 1 of the paper: the 16.8 s figure-eight.
pub const PAPER_SEGMENTS: [Segment; 8] = [
    Segment::new(0.0, 1.0, 0.0, 0.5, 0.0, 0.0),
    Segment::new(1.0, 2.0, 0.5, 0.5, 0.0, 0.0),
    Segment::new(2.0, 3.0, 0.5, 0.3, 0.0, 0.9),
    Segment::new(3.0, 6.5, 0.3, 0.3, 0.9, 0.9),
    Segment::new(6.5, 9.0, 0.3, 0.3, 0.9, -0.9),
    Segment::new(9.0, 12.5, 0.3, 0.3, -0.9, -0.9),
    Segment::new(12.5, 15.8, 0.3, 0.3, -0.9, 0.0),
    Segment::new(15.8, 16.8, 0.3, 0.0, 0.0, 0.0),
];

impl Default for Trajectory {
    fn default() -> Self {
        Self::paper()
    }
}

impl Trajectory {
    /// Validates a table: non-empty, at most [`MAX_SEGMENTS`], finite values, t0 ≥ 0, t1 > t0,
    /// and each segment starting where the previous one ended.
    pub fn new(segments: &[Segment]) -> Result<Self> {
        if segments.is_empty() {
            return Err(ConfigError::new("trajectory.segments", 0.0, Reason::Empty));
        }
        if segments.len() > MAX_SEGMENTS {
            return Err(ConfigError::new("trajectory.segments", segments.len() as f64, Reason::TooMany));
        }
        // The previous segment's end, carried along (no index: no panic path in the constructor).
        let mut prev_t1: Option<f64> = None;
        for (i, s) in segments.iter().enumerate() {
            let fields = [
                ("trajectory.segment.t0", s.t0),
                ("trajectory.segment.t1", s.t1),
                ("trajectory.segment.v0", s.v0),
                ("trajectory.segment.v1", s.v1),
                ("trajectory.segment.w0", s.w0),
                ("trajectory.segment.w1", s.w1),
            ];
            for (name, v) in fields {
                finite(name, v).map_err(|e| ConfigError { index: Some(i), ..e })?;
            }
            if s.t0 < 0.0 {
                return Err(ConfigError::at("trajectory.segment.t0", i, s.t0, Reason::Negative));
            }
            if !(s.t1 > s.t0) {
                return Err(ConfigError::at("trajectory.segment.t1", i, s.t1, Reason::NotIncreasing));
            }
            if let Some(prev) = prev_t1 {
                if (s.t0 - prev).abs() > 1e-12 * prev.abs().max(1.0) {
                    return Err(ConfigError::at("trajectory.segment.t0", i, s.t0, Reason::NotContiguous));
                }
            }
            prev_t1 = Some(s.t1);
        }
        Ok(Self::from_checked(segments))
    }

    /// Builds from a table already known to be valid (1 ≤ len ≤ MAX_SEGMENTS).
    fn from_checked(segments: &[Segment]) -> Self {
        let mut out = Self { segs: [Segment::default(); MAX_SEGMENTS], inv_dur: [0.0; MAX_SEGMENTS], len: 0 };
        for (i, s) in segments.iter().take(MAX_SEGMENTS).enumerate() {
            out.segs[i] = *s;
            out.inv_dur[i] = 1.0 / (s.t1 - s.t0);
            out.len = i + 1;
        }
        out
    }

    /// Table 1 of the paper (valid by construction; tested).
    pub fn paper() -> Self {
        Self::from_checked(&PAPER_SEGMENTS)
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segs[..self.len.min(MAX_SEGMENTS)]
    }

    /// End time of the last segment, s.
    pub fn duration(&self) -> f64 {
        self.segments().last().map_or(0.0, |s| s.t1)
    }

    /// Checks that every segment lasts at least one base tick `dt` (s), which lets the cursor
    /// advance at most one segment per tick; the error names the first segment that does not.
    pub fn check_tick(&self, dt: f64) -> Result<()> {
        match self.segments().iter().position(|s| s.t1 - s.t0 < dt) {
            Some(i) => {
                let s = self.segs[i.min(MAX_SEGMENTS - 1)];
                Err(ConfigError::at("trajectory.segment.duration", i, s.t1 - s.t0, Reason::ShorterThanTick))
            }
            None => Ok(()),
        }
    }

    /// References at time `t` by search; for offline use. The stepper uses a [`Cursor`].
    pub fn eval(&self, t: f64) -> RefSample {
        let mut c = Cursor::default();
        c.seek(self, t);
        c.eval(self, t)
    }
}

/// A position in a [`Trajectory`] for monotonically increasing time: constant work per call
/// because it advances at most one segment, which is enough when every segment lasts at least
/// one tick (checked at construction of the stepper).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cursor {
    idx: usize,
}

impl Cursor {
    /// Places the cursor for an arbitrary time (construction/reset; loops over the table).
    pub fn seek(&mut self, traj: &Trajectory, t: f64) {
        self.idx = traj.segments().iter().position(|s| t < s.t1).unwrap_or(traj.len);
    }

    /// References at `t`, which must not be earlier than at the previous call.
    #[inline]
    pub fn eval(&mut self, traj: &Trajectory, t: f64) -> RefSample {
        let len = traj.len;
        let i = self.idx.min(MAX_SEGMENTS - 1);
        if self.idx < len && t >= traj.segs[i].t1 {
            self.idx += 1;
        }
        if self.idx >= len {
            let last = traj.segs[len.saturating_sub(1).min(MAX_SEGMENTS - 1)];
            return RefSample { v: last.v1, w: last.w1, v_dot: 0.0, w_dot: 0.0 };
        }
        let i = self.idx.min(MAX_SEGMENTS - 1);
        traj.segs[i].eval(traj.inv_dur[i], t)
    }
}

/// The reference robot of eq. 3, advanced with Δs* = ½(v_ref(t_k) + v_ref(t_k+1))·dt and
/// Δφ* = ½(ω_ref(t_k) + ω_ref(t_k+1))·dt along an exact arc (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceRobot {
    /// Pose (x*, y*, φ*) at the current tick.
    pub pose: Pose,
    /// sin and cos of φ*.
    pub trig: Trig,
    /// References at the current tick.
    pub now: RefSample,
    cursor: Cursor,
}

impl ReferenceRobot {
    /// At t = 0 at the origin.
    pub fn new(traj: &Trajectory) -> Self {
        let mut cursor = Cursor::default();
        cursor.seek(traj, 0.0);
        let now = cursor.eval(traj, 0.0);
        Self { pose: Pose::default(), trig: Trig::default(), now, cursor }
    }

    /// Advances from t_k to `t_next` = t_{k+1} = (k+1)·dt.
    #[inline]
    pub fn advance(&mut self, traj: &Trajectory, t_next: f64, dt: f64) {
        let (ds, dphi) = self.next_arc(traj, t_next, dt);
        let mut tp = TrackedPose { pose: self.pose, trig: self.trig };
        tp.advance_arc(ds, dphi);
        (self.pose, self.trig) = (tp.pose, tp.trig);
    }

    /// The references at `t_next` = t_{k+1} become the current ones; returns the arc from t_k to
    /// t_next, (Δs* in m, Δφ* in rad), without moving [`pose`](Self::pose): for a caller that
    /// moves the pose elsewhere (the stepper, in the plant's companion lane).
    #[inline]
    pub fn next_arc(&mut self, traj: &Trajectory, t_next: f64, dt: f64) -> (f64, f64) {
        let next = self.cursor.eval(traj, t_next);
        let ds = 0.5 * (self.now.v + next.v) * dt;
        let dphi = 0.5 * (self.now.w + next.w) * dt;
        self.now = next;
        (ds, dphi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_segment_must_last_a_tick() {
        let t = |d: f64| {
            Trajectory::new(&[
                Segment::new(0.0, 1.0, 0.0, 0.1, 0.0, 0.0),
                Segment::new(1.0, 1.0 + d, 0.1, 0.1, 0.0, 0.0),
            ])
            .unwrap()
        };
        let dt = 0.25;
        // Exactly one tick is enough; less is not, and the error names the segment and its
        // duration.
        assert_eq!(t(0.25).check_tick(dt), Ok(()));
        assert_eq!(t(0.5).check_tick(dt), Ok(()));
        let e = t(0.125).check_tick(dt).unwrap_err();
        assert_eq!(
            (e.param, e.index, e.value, e.reason),
            ("trajectory.segment.duration", Some(1), 0.125, Reason::ShorterThanTick)
        );
    }

    #[test]
    fn ref_sample_cast_rounds_each_value() {
        let r = RefSample { v: 0.1, w: -0.7, v_dot: 1.0 / 3.0, w_dot: 2e-9 };
        let c: RefSample<f32> = r.cast();
        assert_eq!((c.v, c.w, c.v_dot, c.w_dot), (0.1f32, -0.7f32, (1.0f64 / 3.0) as f32, 2e-9f32));
    }

    #[test]
    fn psi_hand_values() {
        assert_eq!(psi(0.0f64), (0.0, 0.0));
        assert_eq!(psi(1.0f64), (1.0, 0.0));
        assert_eq!(psi(0.5f32), (0.5, 1.875));
        // s = 0.5: 0.125·(10 − 7.5 + 1.5) = 0.5; dψ/ds = 30·0.25·0.25 = 1.875.
        assert_eq!(psi(0.5f64), (0.5, 1.875));
        // s = 0.25: 0.015625·(10 − 3.75 + 0.375) = 0.103515625; 30·0.0625·0.5625 = 1.0546875.
        let (p, d) = psi(0.25f64);
        assert!((p - 0.103515625).abs() < 1e-16 && (d - 1.0546875).abs() < 1e-15);
    }

    #[test]
    fn paper_table_values() {
        assert_eq!(Trajectory::new(&PAPER_SEGMENTS), Ok(Trajectory::paper()));
        let t = Trajectory::paper();
        assert_eq!(t.duration(), 16.8);
        let r = t.eval(0.5);
        assert!((r.v - 0.25).abs() < 1e-15 && r.w == 0.0);
        // dv/dt at the blend's middle: 0.5 m/s · 1.875 / 1 s.
        assert!((r.v_dot - 0.9375).abs() < 1e-14);
        let r = t.eval(1.5);
        assert_eq!((r.v, r.w, r.v_dot), (0.5, 0.0, 0.0));
        let r = t.eval(7.75); // middle of 0.9 → −0.9 over 2.5 s
        assert!(r.w.abs() < 1e-15 && (r.w_dot - (-1.8 * 1.875 / 2.5)).abs() < 1e-14);
        let r = t.eval(4.0);
        assert_eq!((r.v, r.w), (0.3, 0.9));
        let r = t.eval(20.0);
        assert_eq!((r.v, r.w, r.v_dot, r.w_dot), (0.0, 0.0, 0.0, 0.0));
    }

    #[test]
    fn cursor_matches_search() {
        let t = Trajectory::paper();
        let mut c = Cursor::default();
        c.seek(&t, 0.0);
        for k in 0..=20_000u32 {
            let time = f64::from(k) * 1e-3;
            assert_eq!(c.eval(&t, time), t.eval(time), "t = {time}");
        }
    }

    #[test]
    fn invalid_tables_are_rejected() {
        let ok = Segment::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0);
        assert_eq!(Trajectory::new(&[]).unwrap_err().reason, Reason::Empty);
        let gap = [ok, Segment::new(1.5, 2.0, 1.0, 1.0, 0.0, 0.0)];
        let e = Trajectory::new(&gap).unwrap_err();
        assert_eq!((e.param, e.index, e.reason), ("trajectory.segment.t0", Some(1), Reason::NotContiguous));
        let back = [Segment::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0)];
        assert_eq!(Trajectory::new(&back).unwrap_err().reason, Reason::NotIncreasing);
        let nan = [Segment::new(0.0, 1.0, f64::NAN, 1.0, 0.0, 0.0)];
        let e = Trajectory::new(&nan).unwrap_err();
        assert_eq!((e.param, e.index, e.reason), ("trajectory.segment.v0", Some(0), Reason::NotFinite));
        let many = [ok; MAX_SEGMENTS + 1];
        assert_eq!(Trajectory::new(&many).unwrap_err().reason, Reason::TooMany);
    }

    #[test]
    fn reference_robot_straight_start() {
        // During [0, 1] s the heading stays 0 and x* = ∫v ≈ trapezoid sum, close to 0.25 m at 1 s.
        let t = Trajectory::paper();
        let mut r = ReferenceRobot::new(&t);
        let dt = 1e-4;
        for k in 1..=10_000u32 {
            r.advance(&t, f64::from(k) * dt, dt);
        }
        assert!((r.pose.x - 0.25).abs() < 1e-9, "{:?}", r.pose);
        assert_eq!(r.pose.y, 0.0);
    }
}
