//! The measurement chain between the plant and the controller: what a robot's sensors and
//! drivers do to the signals (docs/model.md §9).
//!
//! It has two halves, with a [`RawSample`] between them: what a board's drivers read.
//!
//! **The hardware** ([`Hardware`]: simulated sensors and latencies), per tick, from the true
//! plant state at t_k:
//! 1. **encoder counters** ([`encoder`]): the wheel angles θ_j as whole counts in free-running
//!    32-bit registers (or the exact angle increments without an encoder);
//! 2. **ADC channels** ([`adc`]) for the converters' output voltages and inductor currents:
//!    offset, white Gaussian noise ([`noise`], one seeded generator per run), quantisation and
//!    range, giving codes;
//! 3. the true pose (an external tracker) and wheel speeds (tachometers), for the sources that
//!    use them;
//! 4. a **sample delay** ([`delay`]): the software at tick k receives the sample of t_{k−d};
//!
//! and on the way back an **actuation delay**: the command chosen at tick k is applied to the
//! plant over [t_{k+d}, t_{k+d+1}) (d = 1: "sample at t_k, apply at t_{k+1}").
//!
//! **The software** ([`Decoder`]: what runs on the robot's computer), per tick, from the raw
//! sample: count differences into wheel-angle increments; the wheel speeds from the increments
//! over the speed level's period, optionally filtered ([`SpeedSource::Encoder`]), or the
//! tachometers' ([`SpeedSource::Truth`]); the pose from odometry on the increments
//! ([`PoseSource::Odometry`], [`odometry`]) or the tracker's ([`PoseSource::Truth`]); codes
//! into volts and amperes.
//!
//! A simulation runs both ([`MeasurementChain`]); a board runs the decoder on its own readings
//! (the C API's `ddwmr_controller_step_raw` does). Every part is optional; with all of them off
//! ([`SensorConfig::ideal`]) the controller reads the plant's state itself, bit for bit as
//! before. Allocation-free, constant work per tick. Metrics are always computed on the true
//! signals, never on these.

pub mod adc;
pub mod decoder;
pub mod delay;
pub mod encoder;
pub mod hardware;
pub mod noise;
mod noise_tables;
pub mod odometry;

pub use adc::{AdcChannel, Which};
pub use decoder::Decoder;
pub use delay::{DelayLine, MAX_DELAY};
pub use encoder::{Counters, Encoder, Mount, SpeedEstimator};
pub use hardware::Hardware;
pub use noise::Gaussian;
pub use odometry::Odometry;

use crate::control::rates::RateGroups;
use crate::control::Measurement;
use crate::error::{non_negative, ConfigError, Reason, Result};
use crate::io::Command;
use crate::params::Robot;
use crate::plant::PlantState;
use crate::pose::{Pose, Trig};

/// Where the controller's wheel speeds come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedSource {
    /// The true wheel speeds (ideal tachometers).
    #[default]
    Truth,
    /// Differences of the encoder counts (of the exact angles without an encoder) over the
    /// speed level's period, then the optional filter.
    Encoder,
}

/// Where the controller's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseSource {
    /// The true pose (an external tracker; the default).
    #[default]
    Truth,
    /// Odometry from the measured wheel-angle increments (exact without an encoder).
    Odometry,
}

/// The measurement chain's configuration. SI units; delays in base ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    /// Sensor sampling delay d_s, ticks (0–[`MAX_DELAY`]): the controller at tick k sees the
    /// sample of t_{k−d_s}.
    pub sample_delay: u32,
    /// Actuation delay d_a, ticks (0–[`MAX_DELAY`]): the command of tick k is applied from
    /// t_{k+d_a}.
    pub actuation_delay: u32,
    /// The wheel encoders (`None`: exact angles).
    pub encoder: Option<Encoder>,
    /// Where the wheel speeds come from.
    pub speed: SpeedSource,
    /// Time constant T_f of the first-order filter on the encoder speed estimate, s (0 = none).
    pub speed_filter: f64,
    /// Where the pose comes from.
    pub pose: PoseSource,
    /// The output-voltage channels (`None`: exact).
    pub adc_v: Option<AdcChannel>,
    /// The inductor-current channels (`None`: exact).
    pub adc_i: Option<AdcChannel>,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self::ideal()
    }
}

/// The DS1104's 16-bit input noise bound at the ADC, V rms: SNR > 80 dB for a full-scale
/// (±10 V) sine, 10/√2 V rms (docs/model.md §9).
const DS1104_NOISE_V: f64 = 10.0 * core::f64::consts::FRAC_1_SQRT_2 * 1e-4;

impl SensorConfig {
    /// Ideal sensors, no delays: the controller reads the plant state (today's behaviour).
    pub const fn ideal() -> Self {
        Self {
            sample_delay: 0,
            actuation_delay: 0,
            encoder: None,
            speed: SpeedSource::Truth,
            speed_filter: 0.0,
            pose: PoseSource::Truth,
            adc_v: None,
            adc_i: None,
        }
    }

    /// The paper's prototype as far as it is described (docs/model.md §9 gives every value's
    /// source or reason): E6B2-CWZ6C encoders of 1,000 pulses per revolution (4,000 counts after
    /// quadrature) on the motor shafts behind the 30:1 gearboxes, the speed from count
    /// differences filtered with T_f = 1 ms, odometry; a DS1104-like 16-bit ±10 V ADC behind
    /// P5200A (1/50) and A622 (100 mV/A) probes with the ADC's noise bound; the command applied
    /// one tick after its sample.
    pub fn prototype() -> Self {
        let adc = |gain: f64| AdcChannel {
            bits: 16,
            full_scale: 10.0,
            gain,
            offset: 0.0,
            noise: DS1104_NOISE_V / gain,
        };
        Self {
            sample_delay: 0,
            actuation_delay: 1,
            encoder: Some(Encoder { counts_per_rev: 4_000, mount: Mount::Motor, gear_ratio: 30.0 }),
            speed: SpeedSource::Encoder,
            speed_filter: 1e-3,
            pose: PoseSource::Odometry,
            adc_v: Some(adc(0.02)),
            adc_i: Some(adc(0.1)),
        }
    }

    /// Whether this is [`ideal`](Self::ideal) (the chain is then skipped).
    pub fn is_ideal(&self) -> bool {
        *self == Self::ideal()
    }

    /// Checks every value; the error names it (`sensors.sample_delay`, `sensors.adc_i.noise`…).
    pub fn validated(self) -> Result<Self> {
        for (name, d) in
            [("sensors.sample_delay", self.sample_delay), ("sensors.actuation_delay", self.actuation_delay)]
        {
            if d > MAX_DELAY {
                return Err(ConfigError::new(name, f64::from(d), Reason::OutOfRange));
            }
        }
        if let Some(e) = self.encoder {
            e.validated()?;
        }
        non_negative("sensors.speed_filter", self.speed_filter)?;
        if let Some(a) = self.adc_v {
            a.validated(Which::Voltage)?;
        }
        if let Some(a) = self.adc_i {
            a.validated(Which::Current)?;
        }
        Ok(self)
    }
}

/// What the robot's sensors deliver at one sample instant, before any software: what a board's
/// drivers read. [`Hardware::sense`] produces it from the plant's true state; on a robot the
/// user's drivers fill it and [`Decoder::decode`] turns it into a measurement. Index 0 = right.
/// Which fields are read depends on the [`SensorConfig`]; the others are ignored.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RawSample {
    /// With an encoder: the counter registers c_j (counts, free-running, wrapping modulo 2³²;
    /// only their differences matter).
    pub counts: [i32; 2],
    /// Without an encoder: the wheel-angle increments since the previous sample, rad.
    pub dtheta: [f64; 2],
    /// Output voltages: the ADC codes of a quantised channel (whole numbers), else volts.
    pub v: [f64; 2],
    /// Inductor currents: the ADC codes of a quantised channel, else amperes.
    pub i: [f64; 2],
    /// With [`PoseSource::Truth`]: the pose (an external tracker)…
    pub pose: Pose,
    /// …and sin, cos of its heading.
    pub trig: Trig,
    /// With [`SpeedSource::Truth`]: the wheel speeds (tachometers), rad/s.
    pub omega: [f64; 2],
}

/// What the controller receives on one tick: the measurement and the sin and cos of its heading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// The measurement.
    pub m: Measurement,
    /// sin and cos of `m.pose.phi` (carried along, exactly, by the plant or the odometry).
    pub trig: Trig,
}

/// The whole chain of a simulation, [`Hardware`] then [`Decoder`]: allocation-free, constant
/// work per [`sample`](Self::sample).
#[derive(Debug, Clone, PartialEq)]
pub struct MeasurementChain {
    cfg: SensorConfig,
    ideal: bool,
    hardware: Hardware,
    decoder: Decoder,
}

impl MeasurementChain {
    /// The chain of `cfg` (validated here) for a controller whose levels run in `rates` at base
    /// step `dt` (the speed estimate fires with the speed level), on a robot of the nominal
    /// geometry `robot` starting at `start`, with the noise of `seed`.
    pub fn new(
        cfg: &SensorConfig,
        rates: &RateGroups,
        dt: f64,
        robot: &Robot,
        start: Pose,
        seed: u64,
    ) -> Result<Self> {
        let cfg = cfg.validated()?;
        Ok(Self {
            ideal: cfg.is_ideal(),
            hardware: Hardware::new(&cfg, seed)?,
            decoder: Decoder::new(&cfg, rates, dt, robot, start)?,
            cfg,
        })
    }

    /// Back to the start: the robot at rest in the state `rest` with heading trigonometry
    /// `trig` and wheel angles `theta` (what the software receives until the first sample has
    /// come through the delay: its reading without noise); the noise restarts from the seed and
    /// every command in flight is the safe state.
    pub fn reset(&mut self, rest: &PlantState, trig: Trig, theta: [f64; 2]) {
        let raw = self.hardware.reset(rest, trig, theta);
        self.decoder.reset(&raw);
    }

    /// Whether every part is off (the controller may read the plant state directly).
    #[inline]
    pub fn is_ideal(&self) -> bool {
        self.ideal
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// The hardware half.
    pub fn hardware(&self) -> &Hardware {
        &self.hardware
    }

    /// The software half.
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    /// Samples the true state `st` at t_k (heading trigonometry `trig`, wheel angles `theta`;
    /// `dtheta` are the exact wheel-angle increments since the previous sample, rad) and returns
    /// what the controller sees on this tick. Once per tick.
    #[inline]
    pub fn sample(&mut self, st: &PlantState, trig: Trig, theta: [f64; 2], dtheta: [f64; 2]) -> Sample {
        let raw = self.hardware.sense(st, trig, theta, dtheta);
        self.decoder.decode(&raw)
    }

    /// The command to apply on this tick, given the one chosen now (`actuation_delay` ticks
    /// later it is applied).
    #[inline]
    pub fn actuate(&mut self, cmd: Command) -> Command {
        self.hardware.actuate(cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::plant::{Plant, PlantModel};

    fn chain(cfg: &SensorConfig, seed: u64) -> MeasurementChain {
        let robot = Params::default().robot;
        let mut c =
            MeasurementChain::new(cfg, &RateGroups::default(), 2e-5, &robot, Pose::default(), seed).unwrap();
        c.reset(&PlantState::default(), Trig::default(), [0.0; 2]);
        c
    }

    #[test]
    fn presets() {
        assert!(SensorConfig::ideal().is_ideal() && SensorConfig::default().is_ideal());
        let p = SensorConfig::prototype();
        assert_eq!(p.validated(), Ok(p));
        assert!(!p.is_ideal());
        assert_eq!(p.encoder.unwrap().counts_per_wheel_rev(), 120_000.0);
        let v = p.adc_v.unwrap();
        // SNR 80 dB of a ±10 V sine: 0.7071 mV at the ADC, 35.4 mV at the 1/50 probe's input.
        assert!((v.noise - 0.035_355_339_059_327_38).abs() < 1e-15, "{}", v.noise);
        assert!((p.adc_i.unwrap().noise - 0.007_071_067_811_865_475).abs() < 1e-15);
        let e = SensorConfig { sample_delay: MAX_DELAY + 1, ..p }.validated().unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.sample_delay", Reason::OutOfRange));
        let e = SensorConfig { speed_filter: -1e-3, ..p }.validated().unwrap_err();
        assert_eq!(e.param, "sensors.speed_filter");
    }

    #[test]
    fn ideal_chain_passes_the_state_through() {
        let mut c = chain(&SensorConfig::ideal(), 1);
        let st = PlantState {
            pose: Pose::new(1.0, 2.0, 0.3),
            i: [1.0, -2.0],
            v: [3.0, 4.0],
            omega: [5.0, 6.0],
            ..PlantState::default()
        };
        let trig = Trig::of(0.3);
        let s = c.sample(&st, trig, [7.0, 8.0], [0.1, 0.2]);
        assert_eq!((s.m, s.trig), (st.measurement(), trig));
        let cmd = Command { u: [1.0, 0.0], duty: [0.3, 0.7] };
        assert_eq!(c.actuate(cmd), cmd);
    }

    #[test]
    fn delays_shift_samples_and_commands() {
        let cfg = SensorConfig { sample_delay: 2, actuation_delay: 1, ..SensorConfig::ideal() };
        let mut c = chain(&cfg, 1);
        let mut seen = [0.0; 5];
        for (k, s) in seen.iter_mut().enumerate() {
            let st = PlantState { v: [k as f64 + 1.0, 0.0], ..PlantState::default() };
            *s = c.sample(&st, Trig::default(), [0.0; 2], [0.0; 2]).m.v[0];
        }
        assert_eq!(seen, [0.0, 0.0, 1.0, 2.0, 3.0]); // the rest state, then t_0, t_1, t_2
        let on = Command { u: [1.0, 1.0], duty: [1.0, 1.0] };
        assert_eq!(c.actuate(on), Command::SAFE);
        assert_eq!(c.actuate(Command::SAFE), on);
    }

    #[test]
    fn noise_is_reproducible_per_seed_and_restarts_on_reset() {
        let cfg = SensorConfig::prototype();
        let st = PlantState { v: [10.0, 10.0], i: [1.0, 1.0], ..PlantState::default() };
        let run = |seed: u64| {
            let mut c = chain(&cfg, seed);
            let mut out = [[0.0; 4]; 50];
            for o in &mut out {
                let s = c.sample(&st, Trig::default(), [0.0; 2], [0.0; 2]).m;
                *o = [s.v[0], s.v[1], s.i[0], s.i[1]];
            }
            (out, c)
        };
        let (a, mut ca) = run(3);
        let (b, _) = run(3);
        let (z, _) = run(4);
        assert_eq!(a, b);
        assert_ne!(a, z);
        ca.reset(&PlantState::default(), Trig::default(), [0.0; 2]);
        let again = ca.sample(&st, Trig::default(), [0.0; 2], [0.0; 2]).m;
        assert_eq!([again.v[0], again.v[1], again.i[0], again.i[1]], a[0]);
    }

    #[test]
    fn the_halves_meet_at_the_raw_sample() {
        // The hardware's raw sample, decoded by a decoder of the same configuration, is what the
        // chain gives: the decoder is all a board needs to run on its own readings.
        let cfg = SensorConfig::prototype();
        let robot = Params::default().robot;
        let rates = RateGroups::default();
        let mut chain = chain(&cfg, 9);
        let mut hw = Hardware::new(&cfg, 9).unwrap();
        let mut dec = Decoder::new(&cfg, &rates, 2e-5, &robot, Pose::default()).unwrap();
        dec.reset(&hw.reset(&PlantState::default(), Trig::default(), [0.0; 2]));
        assert!(dec.counts() && dec.codes(0) && dec.codes(1));
        let mut p = Plant::new(PlantModel::Coupled, Params::default(), 50_000.0, Pose::default()).unwrap();
        for k in 0..20_000u32 {
            let (st, trig, th, d) = (p.state(), p.heading_trig(), p.wheel_angles(), p.wheel_increments());
            let raw = hw.sense(&st, trig, th, d);
            // Codes are whole numbers within the 16-bit range; counts are the floored angles.
            for x in raw.v.iter().chain(&raw.i) {
                assert!(x.fract() == 0.0 && (-32_768.0..=32_767.0).contains(x), "tick {k}: {x}");
            }
            assert_eq!(Some(raw.counts), hw.counts(th));
            assert_eq!(dec.decode(&raw), chain.sample(&st, trig, th, d), "tick {k}");
            p.step([f64::from(k % 3 != 0), f64::from(k % 4 == 0)]);
        }
    }

    #[test]
    fn odometry_with_exact_increments_is_the_true_pose_bit_for_bit() {
        // The plant's own increments through the same arc update: the plant's pose exactly.
        let cfg = SensorConfig { pose: PoseSource::Odometry, ..SensorConfig::ideal() };
        let mut p = Plant::new(PlantModel::Coupled, Params::default(), 50_000.0, Pose::default()).unwrap();
        let mut c = chain(&cfg, 0);
        for k in 0..200_000u32 {
            let st = p.state();
            let s = c.sample(&st, p.heading_trig(), p.wheel_angles(), p.wheel_increments());
            assert_eq!((s.m.pose, s.trig), (st.pose, p.heading_trig()), "tick {k}");
            p.step([f64::from(k % 3 != 0), f64::from(k % 4 == 0)]);
        }
        assert!(p.state().pose.phi.abs() > 1.0, "the robot turned: {:?}", p.state().pose);
    }

    #[test]
    fn quantised_angles_and_odometry_stay_within_a_count() {
        let cfg = SensorConfig {
            encoder: Some(Encoder { counts_per_rev: 4_000, mount: Mount::Motor, gear_ratio: 30.0 }),
            speed: SpeedSource::Encoder,
            pose: PoseSource::Odometry,
            ..SensorConfig::ideal()
        };
        let q = cfg.encoder.unwrap().count_angle();
        let mut p = Plant::new(PlantModel::Coupled, Params::default(), 50_000.0, Pose::default()).unwrap();
        let mut c = chain(&cfg, 0);
        let (r, l) = (Params::default().robot.r, Params::default().robot.l);
        for k in 0..100_000u32 {
            let st = p.state();
            let s = c.sample(&st, p.heading_trig(), p.wheel_angles(), p.wheel_increments());
            // Odometry's heading is r/(2l)·(θ_q,r − θ_q,l): each quantised angle is within one
            // count below the truth.
            let dphi = (s.m.pose.phi - st.pose.phi).abs();
            assert!(dphi <= r / (2.0 * l) * q + 1e-10, "tick {k}: {dphi}");
            p.step([f64::from(k % 3 != 0), f64::from(k % 5 == 0)]);
        }
    }
}
