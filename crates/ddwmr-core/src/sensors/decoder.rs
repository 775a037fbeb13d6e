//! The software half of the measurement chain: what the robot's computer does with the raw
//! readings ([`RawSample`]) before the controller sees them. Counter differences into
//! wheel-angle increments, the speed estimate, odometry, ADC codes into SI units. The same code
//! decodes the simulated hardware's samples and a board's (the C API's raw step).

use super::adc::Coded;
use super::encoder::{count_increments, SpeedEstimator};
use super::odometry::Odometry;
use super::{PoseSource, RawSample, Sample, SensorConfig, SpeedSource};
use crate::control::rates::RateGroups;
use crate::control::Measurement;
use crate::error::Result;
use crate::params::Robot;
use crate::pose::Pose;
use crate::wheels::PerWheel;

/// The decoding state. Allocation-free; constant work per [`decode`](Self::decode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decoder {
    /// Wheel radians per count with an encoder (`None`: increments come in radians).
    per_count: Option<f64>,
    /// The counter registers at the last sample.
    last_counts: [i32; 2],
    speed: Option<SpeedEstimator>,
    odometry: Option<Odometry>,
    /// Voltage and current conversions (`None`: the readings are SI values).
    adc: [Option<Coded>; 2],
    start: Pose,
}

impl Decoder {
    /// The decoder of `cfg` (validated here) for a controller whose speed level runs in `rates`
    /// at base step `dt` (the speed estimate fires on the same ticks), on a robot of the nominal
    /// geometry `robot` starting at `start`.
    pub fn new(cfg: &SensorConfig, rates: &RateGroups, dt: f64, robot: &Robot, start: Pose) -> Result<Self> {
        let cfg = cfg.validated()?;
        let per_count = cfg.encoder.map(|e| e.count_angle());
        let speed = match cfg.speed {
            SpeedSource::Truth => None,
            SpeedSource::Encoder => {
                let unit = per_count.unwrap_or(1.0);
                Some(SpeedEstimator::new(unit, rates.divisor[1], rates.phase[1], dt, cfg.speed_filter)?)
            }
        };
        let odometry = match cfg.pose {
            PoseSource::Truth => None,
            PoseSource::Odometry => Some(Odometry::new(robot, start)),
        };
        Ok(Self {
            per_count,
            last_counts: [0; 2],
            speed,
            odometry,
            adc: [cfg.adc_v, cfg.adc_i].map(|a| a.map(|a| Coded::new(&a))),
            start,
        })
    }

    /// Back to the start: the robot at rest at the start pose; `rest` is the raw reading at rest
    /// (its counter registers are where the counts start from).
    pub fn reset(&mut self, rest: &RawSample) {
        self.last_counts = rest.counts;
        if let Some(s) = self.speed.as_mut() {
            s.reset();
        }
        if let Some(o) = self.odometry.as_mut() {
            o.reset(self.start);
        }
    }

    /// The measurement of one raw sample (and its heading's sin and cos). Once per tick: the
    /// speed estimate and the odometry advance with every call.
    #[inline]
    pub fn decode(&mut self, raw: &RawSample) -> Sample {
        let inc = match self.per_count {
            Some(_) => {
                let d = count_increments(raw.counts, self.last_counts);
                self.last_counts = raw.counts;
                d
            }
            None => PerWheel(raw.dtheta),
        };
        let omega = match self.speed.as_mut() {
            Some(s) => s.sample(inc).0,
            None => raw.omega,
        };
        let (pose, trig) = match self.odometry.as_mut() {
            Some(o) => {
                o.advance(match self.per_count {
                    Some(q) => inc * PerWheel::splat(q),
                    None => inc,
                });
                o.get()
            }
            None => (raw.pose, raw.trig),
        };
        let value = |c: usize, x: [f64; 2]| match &self.adc[c & 1] {
            None => x,
            Some(a) => a.value(PerWheel(x)).0,
        };
        Sample { m: Measurement { pose, omega, v: value(0, raw.v), i: value(1, raw.i) }, trig }
    }

    /// Whether readings of channel `c` (0: voltages, 1: currents) are ADC codes.
    pub fn codes(&self, c: usize) -> bool {
        self.adc[c & 1].is_some_and(|a| a.quantised())
    }

    /// Whether increments come from counter registers (an encoder) rather than in radians.
    pub fn counts(&self) -> bool {
        self.per_count.is_some()
    }
}
