//! Tracking metrics of docs/model.md §7, accumulated sample by sample without allocation.
//!
//! Over samples with t ≥ `t_start` (2 s by default): position error ‖(x*−x, y*−y)‖ RMS and max,
//! heading error |wrap(φ*−φ)| max, wheel-speed error |ω_j − ω_j*| RMS, voltage error |v_j − ϑ_j|
//! RMS, switching frequency (transitions of u_j between consecutive samples / 2 / duration).
//! The end position error is that of the last sample pushed, whatever its time.

use crate::math::{sqrt, wrap_angle};
use crate::sim::Record;

/// Final metrics. Index 0 = right, 1 = left. With no samples in the window (`samples` = 0, e.g.
/// a run shorter than `t_start`) the windowed metrics are NaN, not 0 (which would read as
/// perfect tracking); `pos_err_end` is NaN only when nothing was pushed at all.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// RMS position error, m.
    pub pos_err_rms: f64,
    /// Max position error, m.
    pub pos_err_max: f64,
    /// Position error at the last sample, m.
    pub pos_err_end: f64,
    /// Max |wrap(φ* − φ)|, rad.
    pub heading_err_max: f64,
    /// RMS |ω_j − ω_j*|, rad/s.
    pub omega_err_rms: [f64; 2],
    /// RMS |v_j − ϑ_j|, V.
    pub v_err_rms: [f64; 2],
    /// Switching frequency, Hz.
    pub switch_freq: [f64; 2],
    /// Samples in the window.
    pub samples: u64,
}

/// One sample's inputs to the metrics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Robot pose.
    pub pose: crate::pose::Pose,
    /// Reference pose.
    pub pose_ref: crate::pose::Pose,
    /// ω_j, rad/s.
    pub omega: [f64; 2],
    /// ω_j*, rad/s.
    pub omega_ref: [f64; 2],
    /// v_j, V.
    pub v: [f64; 2],
    /// ϑ_j, V.
    pub v_ref: [f64; 2],
    /// u_j.
    pub u: [f64; 2],
}

impl From<&Record> for Sample {
    fn from(r: &Record) -> Self {
        Self {
            t: r.t,
            pose: r.pose,
            pose_ref: r.pose_ref,
            omega: r.omega,
            omega_ref: r.omega_ref,
            v: r.v,
            v_ref: r.v_ref,
            u: r.u,
        }
    }
}

/// |wrap_angle(e)|, rad: equal to |e| for |e| ≤ π (also at ±π), so the wrap (a division and a
/// rounding) is only computed beyond.
#[inline]
fn abs_wrapped(e: f64) -> f64 {
    if e.abs() <= core::f64::consts::PI {
        e.abs()
    } else {
        wrap_angle(e).abs()
    }
}

/// Streaming accumulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsAccumulator {
    t_start: f64,
    n: u64,
    sum_pos2: f64,
    /// Largest and last squared position error, m² (square roots taken in `finish`: sqrt is
    /// monotonic and correctly rounded, so this is exactly the max and last of the errors).
    max_pos2: f64,
    end_pos2: f64,
    max_head: f64,
    sum_w2: [f64; 2],
    sum_v2: [f64; 2],
    transitions: [u64; 2],
    prev_u: [f64; 2],
    t_first: f64,
    t_last: f64,
    /// Whether any sample was pushed (in the window or not), so that `pos_err_end` exists.
    pushed: bool,
}

impl Default for MetricsAccumulator {
    fn default() -> Self {
        Self::new(2.0)
    }
}

impl MetricsAccumulator {
    /// Window starting at `t_start` (s), validated: finite and ≥ 0 (the error names
    /// `metrics_from`, the front ends' name for it).
    pub fn window(t_start: f64) -> crate::error::Result<Self> {
        crate::error::non_negative("metrics_from", t_start).map(Self::new)
    }

    /// Window starting at `t_start` (s).
    pub fn new(t_start: f64) -> Self {
        Self {
            t_start,
            n: 0,
            sum_pos2: 0.0,
            max_pos2: 0.0,
            end_pos2: 0.0,
            max_head: 0.0,
            sum_w2: [0.0; 2],
            sum_v2: [0.0; 2],
            transitions: [0; 2],
            prev_u: [0.0; 2],
            t_first: 0.0,
            t_last: 0.0,
            pushed: false,
        }
    }

    /// Adds one sample.
    #[inline]
    pub fn push(&mut self, s: &Sample) {
        let dx = s.pose_ref.x - s.pose.x;
        let dy = s.pose_ref.y - s.pose.y;
        let pos2 = dx * dx + dy * dy;
        self.end_pos2 = pos2;
        self.pushed = true;
        if !(s.t >= self.t_start) {
            return;
        }
        if self.n == 0 {
            self.t_first = s.t;
            self.prev_u = s.u;
        }
        self.n += 1;
        self.t_last = s.t;
        self.sum_pos2 += pos2;
        self.max_pos2 = self.max_pos2.max(pos2);
        self.max_head = self.max_head.max(abs_wrapped(s.pose_ref.phi - s.pose.phi));
        for j in 0..2 {
            let dw = s.omega[j] - s.omega_ref[j];
            let dv = s.v[j] - s.v_ref[j];
            self.sum_w2[j] += dw * dw;
            self.sum_v2[j] += dv * dv;
            self.transitions[j] += u64::from(s.u[j] != self.prev_u[j]);
            self.prev_u[j] = s.u[j];
        }
    }

    /// Adds one closed-loop record.
    #[inline]
    pub fn push_record(&mut self, r: &Record) {
        self.push(&Sample::from(r));
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let end = if self.pushed { sqrt(self.end_pos2) } else { f64::NAN };
        let mut m = Metrics { pos_err_end: end, samples: self.n, ..Metrics::default() };
        if self.n == 0 {
            let nan = [f64::NAN; 2];
            return Metrics {
                pos_err_rms: f64::NAN,
                pos_err_max: f64::NAN,
                heading_err_max: f64::NAN,
                omega_err_rms: nan,
                v_err_rms: nan,
                switch_freq: nan,
                ..m
            };
        }
        let n = self.n as f64;
        let duration = self.t_last - self.t_first;
        m.pos_err_rms = sqrt(self.sum_pos2 / n);
        m.pos_err_max = sqrt(self.max_pos2);
        m.heading_err_max = self.max_head;
        for j in 0..2 {
            m.omega_err_rms[j] = sqrt(self.sum_w2[j] / n);
            m.v_err_rms[j] = sqrt(self.sum_v2[j] / n);
            m.switch_freq[j] = if duration > 0.0 { self.transitions[j] as f64 / 2.0 / duration } else { 0.0 };
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::Pose;

    #[test]
    fn abs_wrapped_is_the_wrapped_magnitude() {
        use core::f64::consts::PI;
        let edges = [PI, -PI, f64::from_bits(PI.to_bits() - 1), f64::from_bits(PI.to_bits() + 1), 0.0, -0.0];
        let sweep = (0..20_001).map(|k| -4.0 * PI + f64::from(k) * (8.0 * PI / 20_000.0));
        for e in edges.into_iter().chain(edges.map(|e| -e)).chain(sweep) {
            assert_eq!(abs_wrapped(e), wrap_angle(e).abs(), "e = {e:e}");
        }
    }

    #[test]
    fn hand_made_trace() {
        let mut acc = MetricsAccumulator::new(2.0);
        // Before the window: ignored except for the end error.
        acc.push(&Sample { t: 1.0, pose_ref: Pose::new(10.0, 0.0, 0.0), ..Sample::default() });
        // Window: position errors 3-4-5 → 5 m and 0; heading 0.1 and −(2π − 0.2) → wrap 0.2.
        let a = Sample {
            t: 2.0,
            pose: Pose::new(0.0, 0.0, 0.0),
            pose_ref: Pose::new(3.0, 4.0, 0.1),
            omega: [1.0, 2.0],
            omega_ref: [0.0, 0.0],
            v: [1.0, 0.0],
            v_ref: [0.0, 3.0],
            u: [0.0, 1.0],
        };
        let b = Sample {
            t: 3.0,
            pose: Pose::new(1.0, 1.0, 2.0 * core::f64::consts::PI - 0.2),
            pose_ref: Pose::new(1.0, 1.0, 0.0),
            omega: [1.0, 0.0],
            omega_ref: [2.0, 0.0],
            v: [1.0, 0.0],
            v_ref: [0.0, 1.0],
            u: [1.0, 1.0],
        };
        acc.push(&a);
        acc.push(&b);
        let m = acc.finish();
        assert_eq!(m.samples, 2);
        assert!((m.pos_err_rms - (12.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(m.pos_err_max, 5.0);
        assert_eq!(m.pos_err_end, 0.0);
        assert!((m.heading_err_max - 0.2).abs() < 1e-12);
        assert!((m.omega_err_rms[0] - 1.0).abs() < 1e-15);
        assert!((m.omega_err_rms[1] - 2.0f64.sqrt()).abs() < 1e-15);
        assert!((m.v_err_rms[1] - 5.0f64.sqrt()).abs() < 1e-15);
        // One transition on the right over 1 s: 0.5 Hz; none on the left.
        assert_eq!(m.switch_freq, [0.5, 0.0]);
    }

    #[test]
    fn hand_made_records_with_signed_errors_and_a_half_second_window() {
        // Errors whose sign matters (a sum in place of a difference gives other values), a
        // window of 0.5 s (so /duration is not ×duration) and records pushed through
        // push_record (every field Sample takes from a Record, and nothing else).
        let r =
            |t: f64, phi: f64, w: [f64; 2], wr: [f64; 2], v: [f64; 2], vr: [f64; 2], u: [f64; 2]| Record {
                tick: 7,
                t,
                pose: Pose::new(0.5, 0.25, phi),
                pose_ref: Pose::new(0.5, 0.0, 0.3),
                e: [9.0; 3],
                omega: w,
                omega_ref: wr,
                v,
                v_ref: vr,
                i: [9.0; 2],
                ia: [9.0; 2],
                low: [9.0; 2],
                u,
                ..Record::default()
            };
        let recs = [
            r(2.0, 0.1, [3.0, 1.0], [1.0, 2.0], [5.0, 2.0], [4.0, 1.0], [1.0, 0.0]),
            r(2.5, 0.2, [2.0, 2.0], [1.0, 4.0], [6.0, 1.0], [4.0, 2.0], [0.0, 0.0]),
        ];
        let s = Sample::from(&recs[0]);
        assert_eq!(
            s,
            Sample {
                t: 2.0,
                pose: Pose::new(0.5, 0.25, 0.1),
                pose_ref: Pose::new(0.5, 0.0, 0.3),
                omega: [3.0, 1.0],
                omega_ref: [1.0, 2.0],
                v: [5.0, 2.0],
                v_ref: [4.0, 1.0],
                u: [1.0, 0.0],
            }
        );
        let mut acc = MetricsAccumulator::new(2.0);
        for rec in &recs {
            acc.push_record(rec);
        }
        let m = acc.finish();
        assert_eq!(m.samples, 2);
        assert_eq!((m.pos_err_rms, m.pos_err_max, m.pos_err_end), (0.25, 0.25, 0.25));
        // φ* − φ = 0.2 and 0.1 (φ* + φ would be 0.4 and 0.5).
        assert!((m.heading_err_max - 0.2).abs() < 1e-15, "{}", m.heading_err_max);
        // ω − ω*: (2, −1) then (1, −2): RMS √2.5 on both wheels.
        // v − ϑ: (1, 1) then (2, −1): RMS √2.5 and 1.
        let rms = 2.5f64.sqrt();
        assert_eq!((m.omega_err_rms, m.v_err_rms), ([rms, rms], [rms, 1.0]));
        // One transition on the right over 0.5 s: 1 Hz; none on the left.
        assert_eq!(m.switch_freq, [1.0, 0.0]);
    }

    #[test]
    fn a_window_of_one_sample_has_no_switching_frequency() {
        // Zero duration: 0 Hz, not 0/0.
        let mut acc = MetricsAccumulator::new(0.0);
        acc.push(&Sample { t: 1.0, u: [1.0, 0.0], ..Sample::default() });
        let m = acc.finish();
        assert_eq!((m.samples, m.switch_freq), (1, [0.0, 0.0]));
    }

    #[test]
    fn empty_window_is_nan_not_perfect() {
        let mut acc = MetricsAccumulator::new(2.0);
        let m = acc.finish();
        assert_eq!(m.samples, 0);
        assert!(m.pos_err_end.is_nan(), "nothing pushed: no end error either");
        acc.push(&Sample { t: 0.5, pose_ref: Pose::new(0.3, 0.4, 0.0), ..Sample::default() });
        let m = acc.finish();
        assert_eq!((m.samples, m.pos_err_end), (0, 0.5)); // the end error is not windowed
        let windowed = [m.pos_err_rms, m.pos_err_max, m.heading_err_max];
        let sides = [m.omega_err_rms, m.v_err_rms, m.switch_freq];
        assert!(windowed.iter().chain(sides.iter().flatten()).all(|v| v.is_nan()), "{m:?}");
    }

    #[test]
    fn the_window_start_is_validated() {
        assert_eq!(MetricsAccumulator::window(2.0), Ok(MetricsAccumulator::new(2.0)));
        assert!(MetricsAccumulator::window(0.0).is_ok());
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            assert_eq!(MetricsAccumulator::window(bad).unwrap_err().param, "metrics_from");
        }
    }
}
