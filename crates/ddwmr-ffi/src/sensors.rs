//! The measurement chain for C (docs/model.md §9): its configuration, and the raw sample a
//! board's drivers read (encoder counter registers, ADC codes). The controller decodes raw
//! samples with the core's `sensors::Decoder` (`ddwmr_controller_step_raw`), the code the Rust
//! simulation runs; the simulated plant produces them with the core's `sensors::Hardware`
//! (`ddwmr_plant_sense`), so C can close the loop with the same bits as the Rust `Simulation`.

use ddwmr_core::pose::Trig;
use ddwmr_core::sensors::{AdcChannel, Encoder, Mount, PoseSource, RawSample, SensorConfig, SpeedSource};
use ddwmr_core::Pose;

use crate::{DdwmrError, DDWMR_ERR_BAD_ENUM, DDWMR_ERR_NULL, DDWMR_OK};

/// `DdwmrSensorConfig::mount`: the encoder on the motor shaft, before the gearbox.
pub const DDWMR_MOUNT_MOTOR: u32 = 0;
/// `DdwmrSensorConfig::mount`: the encoder on the wheel.
pub const DDWMR_MOUNT_WHEEL: u32 = 1;
/// `DdwmrSensorConfig::speed`: wheel speeds as given (`DdwmrRawSample::omega`, tachometers).
pub const DDWMR_SPEED_TRUTH: u32 = 0;
/// `DdwmrSensorConfig::speed`: wheel speeds from the encoder counts.
pub const DDWMR_SPEED_ENCODER: u32 = 1;
/// `DdwmrSensorConfig::pose`: the pose as given (`DdwmrRawSample::x, y, phi`, a tracker).
pub const DDWMR_POSE_TRUTH: u32 = 0;
/// `DdwmrSensorConfig::pose`: the pose from odometry on the encoder counts.
pub const DDWMR_POSE_ODOMETRY: u32 = 1;

/// One ADC channel (both wheels' converters): x̂ = q·round((x + offset + σ·n)/q), saturated at
/// the codes ±2^(bits−1), q = 2·full_scale/(gain·2^bits).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrAdcChannel {
    /// Nonzero: the channel is modelled; 0: the value is read exactly (the other fields ignored).
    pub enabled: u32,
    /// Resolution, bits (0: no quantisation, the reading is in SI units).
    pub bits: u32,
    /// Converter input range ±full_scale, V.
    pub full_scale: f64,
    /// Sensor gain, V per SI unit (V/V for a voltage probe, V/A for a current probe).
    pub gain: f64,
    /// Offset referred to the input, SI units.
    pub offset: f64,
    /// White Gaussian noise σ referred to the input, SI units (simulated hardware only).
    pub noise: f64,
}

/// The measurement chain: what the sensors are and how the software decodes them. All zero
/// except `gear_ratio` = 1 is the ideal chain (`ddwmr_sensor_config_ideal`).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrSensorConfig {
    /// Sampling delay, ticks (0–15; simulated hardware only).
    pub sample_delay: u32,
    /// Actuation delay, ticks (0–15; simulated hardware only).
    pub actuation_delay: u32,
    /// Encoder counts per revolution of its shaft after quadrature; 0: no encoder (increments
    /// come in radians, `DdwmrRawSample::dtheta`).
    pub counts_per_rev: u32,
    /// `DDWMR_MOUNT_MOTOR` or `DDWMR_MOUNT_WHEEL`.
    pub mount: u32,
    /// Gearbox ratio, motor turns per wheel turn (used with `DDWMR_MOUNT_MOTOR`).
    pub gear_ratio: f64,
    /// `DDWMR_SPEED_TRUTH` or `DDWMR_SPEED_ENCODER`.
    pub speed: u32,
    /// `DDWMR_POSE_TRUTH` or `DDWMR_POSE_ODOMETRY`.
    pub pose: u32,
    /// Time constant of the speed estimate's first-order filter, s (0: none).
    pub speed_filter: f64,
    /// The output-voltage channel.
    pub adc_v: DdwmrAdcChannel,
    /// The inductor-current channel.
    pub adc_i: DdwmrAdcChannel,
}

const NO_ADC: DdwmrAdcChannel =
    DdwmrAdcChannel { enabled: 0, bits: 0, full_scale: 1.0, gain: 1.0, offset: 0.0, noise: 0.0 };

impl From<&SensorConfig> for DdwmrSensorConfig {
    fn from(s: &SensorConfig) -> Self {
        let adc = |a: Option<AdcChannel>| match a {
            None => NO_ADC,
            Some(a) => DdwmrAdcChannel {
                enabled: 1,
                bits: a.bits,
                full_scale: a.full_scale,
                gain: a.gain,
                offset: a.offset,
                noise: a.noise,
            },
        };
        let e = s.encoder;
        Self {
            sample_delay: s.sample_delay,
            actuation_delay: s.actuation_delay,
            counts_per_rev: e.map_or(0, |e| e.counts_per_rev),
            mount: match e.map_or(Mount::Motor, |e| e.mount) {
                Mount::Motor => DDWMR_MOUNT_MOTOR,
                Mount::Wheel => DDWMR_MOUNT_WHEEL,
            },
            gear_ratio: e.map_or(1.0, |e| e.gear_ratio),
            speed: match s.speed {
                SpeedSource::Truth => DDWMR_SPEED_TRUTH,
                SpeedSource::Encoder => DDWMR_SPEED_ENCODER,
            },
            pose: match s.pose {
                PoseSource::Truth => DDWMR_POSE_TRUTH,
                PoseSource::Odometry => DDWMR_POSE_ODOMETRY,
            },
            speed_filter: s.speed_filter,
            adc_v: adc(s.adc_v),
            adc_i: adc(s.adc_i),
        }
    }
}

impl DdwmrSensorConfig {
    /// The core's configuration (its values validated where it is used; the enumerations here).
    pub(crate) fn to_core(self) -> Result<SensorConfig, DdwmrError> {
        let bad = |name: &str, v: u32| DdwmrError::api(DDWMR_ERR_BAD_ENUM, name, f64::from(v));
        let mount = match self.mount {
            DDWMR_MOUNT_MOTOR => Mount::Motor,
            DDWMR_MOUNT_WHEEL => Mount::Wheel,
            v => return Err(bad("sensors.mount", v)),
        };
        let speed = match self.speed {
            DDWMR_SPEED_TRUTH => SpeedSource::Truth,
            DDWMR_SPEED_ENCODER => SpeedSource::Encoder,
            v => return Err(bad("sensors.speed", v)),
        };
        let pose = match self.pose {
            DDWMR_POSE_TRUTH => PoseSource::Truth,
            DDWMR_POSE_ODOMETRY => PoseSource::Odometry,
            v => return Err(bad("sensors.pose", v)),
        };
        let adc = |a: DdwmrAdcChannel| {
            (a.enabled != 0).then_some(AdcChannel {
                bits: a.bits,
                full_scale: a.full_scale,
                gain: a.gain,
                offset: a.offset,
                noise: a.noise,
            })
        };
        let encoder = (self.counts_per_rev != 0).then_some(Encoder {
            counts_per_rev: self.counts_per_rev,
            mount,
            gear_ratio: self.gear_ratio,
        });
        let cfg = SensorConfig {
            sample_delay: self.sample_delay,
            actuation_delay: self.actuation_delay,
            encoder,
            speed,
            speed_filter: self.speed_filter,
            pose,
            adc_v: adc(self.adc_v),
            adc_i: adc(self.adc_i),
        };
        cfg.validated().map_err(|e| DdwmrError::from_config(&e))
    }
}

/// What a board's drivers read at one sample instant, before any software. Index 0 = right.
/// Which fields are read depends on the `DdwmrSensorConfig`; the others are ignored.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DdwmrRawSample {
    /// Nonzero if this tick's sample arrived; 0 for a dropped sample (the watchdog counts it).
    pub valid: u32,
    /// With `DDWMR_POSE_TRUTH`: nonzero if `sin_phi`, `cos_phi` hold sin φ and cos φ.
    pub has_heading_trig: u32,
    /// With an encoder: the counter registers, counts (free-running, wrapping modulo 2³²; only
    /// their differences matter).
    pub counts: [i32; 2],
    /// Without an encoder: the wheel-angle increments since the previous sample, rad.
    pub dtheta: [f64; 2],
    /// Output voltages: the ADC codes of a quantised channel (whole numbers), else volts.
    pub v: [f64; 2],
    /// Inductor currents: the ADC codes of a quantised channel, else amperes.
    pub i: [f64; 2],
    /// With `DDWMR_POSE_TRUTH`: robot x, m.
    pub x: f64,
    /// Robot y, m.
    pub y: f64,
    /// Heading φ, rad.
    pub phi: f64,
    /// sin φ (if `has_heading_trig`).
    pub sin_phi: f64,
    /// cos φ (if `has_heading_trig`).
    pub cos_phi: f64,
    /// With `DDWMR_SPEED_TRUTH`: wheel speeds, rad/s.
    pub omega: [f64; 2],
}

impl DdwmrRawSample {
    pub(crate) fn to_core(self) -> RawSample {
        let trig = if self.has_heading_trig != 0 {
            Trig { sin: self.sin_phi, cos: self.cos_phi }
        } else {
            Trig::of(self.phi)
        };
        RawSample {
            counts: self.counts,
            dtheta: self.dtheta,
            v: self.v,
            i: self.i,
            pose: Pose::new(self.x, self.y, self.phi),
            trig,
            omega: self.omega,
        }
    }

    pub(crate) fn from_core(r: &RawSample) -> Self {
        Self {
            valid: 1,
            has_heading_trig: 1,
            counts: r.counts,
            dtheta: r.dtheta,
            v: r.v,
            i: r.i,
            x: r.pose.x,
            y: r.pose.y,
            phi: r.pose.phi,
            sin_phi: r.trig.sin,
            cos_phi: r.trig.cos,
            omega: r.omega,
        }
    }
}

/// Writes `s` to `out` if it is not NULL.
///
/// # Safety
/// `out` is NULL or valid for writes.
unsafe fn write(out: *mut DdwmrSensorConfig, s: &SensorConfig) -> i32 {
    // SAFETY: the caller's contract.
    match unsafe { out.as_mut() } {
        Some(o) => {
            *o = s.into();
            DDWMR_OK
        }
        None => DDWMR_ERR_NULL,
    }
}

/// Fills `out` with the ideal chain: the controller reads the true signals, no delays.
///
/// # Safety
/// `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_sensor_config_ideal(out: *mut DdwmrSensorConfig) -> i32 {
    // SAFETY: the caller's contract.
    unsafe { write(out, &SensorConfig::ideal()) }
}

/// Fills `out` with the paper's prototype (docs/model.md §9): one-tick actuation delay,
/// E6B2-CWZ6C-class encoders behind the 30:1 gearbox, speed from the counts (filtered),
/// odometry, 16-bit ADC channels with the probes' gains and noise.
///
/// # Safety
/// `out` is NULL or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn ddwmr_sensor_config_prototype(out: *mut DdwmrSensorConfig) -> i32 {
    // SAFETY: the caller's contract.
    unsafe { write(out, &SensorConfig::prototype()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_the_c_struct() {
        for s in [SensorConfig::ideal(), SensorConfig::prototype()] {
            let c = DdwmrSensorConfig::from(&s);
            assert_eq!(c.to_core().unwrap(), s.validated().unwrap());
        }
        let mut c = DdwmrSensorConfig::from(&SensorConfig::prototype());
        c.pose = 9;
        let e = c.to_core().err().unwrap();
        assert_eq!((e.status, e.value), (DDWMR_ERR_BAD_ENUM, 9.0));
        let mut c = DdwmrSensorConfig::from(&SensorConfig::prototype());
        c.gear_ratio = -1.0;
        assert_eq!(c.to_core().err().unwrap().status, crate::DDWMR_ERR_NOT_POSITIVE);
    }
}
