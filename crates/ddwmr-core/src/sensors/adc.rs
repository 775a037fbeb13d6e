//! An analog measurement path: sensor (probe) and signal conditioning with gain g, an offset,
//! white Gaussian noise, and a bipolar ADC of `bits` over ±`full_scale`.
//!
//! For a true value x (SI units: V or A) the controller reads
//!
//! ```text
//! x̂ = q·clamp(round((x + offset + σ·n)/q), −2^(b−1), 2^(b−1) − 1),   q = 2·FS/(g·2^b),
//! ```
//!
//! (round: to the nearest code, ties to even) with n a standard normal sample: the offset and the noise are referred to the input (SI
//! units), q is one code in SI units (the ADC's step 2·FS/2^b in volts divided by the gain in
//! volts per SI unit), the codes saturate at the converter's range and the software scales the
//! code back with the nominal gain. `bits = 0` means no quantisation and no range (the offset
//! and the noise only). NaN stays NaN (the controller's fault check sees it).
//!
//! The two halves are apart: [`Coded::code`] is the hardware (what a board's ADC register
//! holds), [`Coded::value`] the software that converts it.

use crate::error::{finite, non_negative, positive, ConfigError, Reason, Result};
use crate::wheels::PerWheel;

/// Largest resolution accepted, bits.
pub const MAX_BITS: u32 = 32;

/// One analog channel's path; the same for both wheels' channels of a quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdcChannel {
    /// ADC resolution b, bits (1–32; 0 = not quantised).
    pub bits: u32,
    /// The ADC's input range ±FS, V (at the ADC, after the sensor's gain).
    pub full_scale: f64,
    /// Sensor and conditioning gain g > 0: ADC volts per SI unit of the quantity (V/V for a
    /// voltage probe, V/A for a current probe).
    pub gain: f64,
    /// Offset error added to the true value, SI units of the quantity.
    pub offset: f64,
    /// Standard deviation σ of the white Gaussian noise referred to the input, SI units (≥ 0).
    pub noise: f64,
}

impl AdcChannel {
    /// A validated channel; `which` names it in errors ("sensors.adc_v" or "sensors.adc_i").
    pub fn validated(self, which: Which) -> Result<Self> {
        let n = which.names();
        if self.bits > MAX_BITS {
            return Err(ConfigError::new(n[0], f64::from(self.bits), Reason::OutOfRange));
        }
        positive(n[1], self.full_scale)?;
        positive(n[2], self.gain)?;
        finite(n[3], self.offset)?;
        non_negative(n[4], self.noise)?;
        let c = Coded::new(&self);
        if self.bits > 0 && !(c.step.is_finite() && c.step > 0.0 && c.inv_step.is_finite()) {
            return Err(ConfigError::new(n[2], self.gain, Reason::OutOfRange));
        }
        Ok(self)
    }
}

/// Which quantity a channel measures (for error messages).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// The converters' output voltages.
    Voltage,
    /// The inductor currents.
    Current,
    /// A channel on its own (errors name `adc.bits`…).
    Channel,
}

impl Which {
    /// The parameter name of this channel's `bits`.
    pub fn bits_param(self) -> &'static str {
        self.names()[0]
    }

    /// The parameter names of this channel's fields: bits, full_scale, gain, offset, noise.
    pub fn names(self) -> [&'static str; 5] {
        match self {
            Which::Voltage => [
                "sensors.adc_v.bits",
                "sensors.adc_v.full_scale",
                "sensors.adc_v.gain",
                "sensors.adc_v.offset",
                "sensors.adc_v.noise",
            ],
            Which::Current => [
                "sensors.adc_i.bits",
                "sensors.adc_i.full_scale",
                "sensors.adc_i.gain",
                "sensors.adc_i.offset",
                "sensors.adc_i.noise",
            ],
            Which::Channel => ["adc.bits", "adc.full_scale", "adc.gain", "adc.offset", "adc.noise"],
        }
    }
}

/// Adding and subtracting 1.5·2⁵² rounds a double of magnitude below 2⁵¹ to the nearest whole
/// number, ties to even (what the FPU's rounding mode does to the sum), in two additions that
/// also work on both wheels' lanes at once.
const ROUND: f64 = 6_755_399_441_055_744.0;

/// A channel's constants for the step: one code in SI units and the code range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coded {
    /// One code q, SI units (0 when not quantised).
    pub step: f64,
    /// 1/q.
    pub inv_step: f64,
    /// Lowest and highest code.
    pub codes: (f64, f64),
    /// Offset, SI units.
    pub offset: f64,
    /// Noise σ, SI units.
    pub noise: f64,
    quantised: bool,
}

impl Coded {
    /// The step constants of `c`.
    pub fn new(c: &AdcChannel) -> Self {
        let quantised = c.bits > 0;
        let levels = if quantised { libm::ldexp(1.0, c.bits as i32) } else { 1.0 };
        let step = if quantised { 2.0 * c.full_scale / (c.gain * levels) } else { 0.0 };
        Self {
            step,
            inv_step: if quantised { 1.0 / step } else { 0.0 },
            codes: (-0.5 * levels, 0.5 * levels - 1.0),
            offset: c.offset,
            noise: c.noise,
            quantised,
        }
    }

    /// Whether readings are ADC codes (`bits` > 0) rather than values in SI units.
    #[inline]
    pub fn quantised(&self) -> bool {
        self.quantised
    }

    /// The hardware's side, both wheels: what the converter outputs for the true values `x`
    /// with the standard normal samples `n` (not used when σ = 0): the code
    /// clamp(round((x + offset + σ·n)/q)) (nearest, ties to even), as a whole number; without
    /// quantisation the value x + offset + σ·n itself.
    #[inline]
    pub fn code(&self, x: PerWheel, n: PerWheel) -> PerWheel {
        // Terms that are 0 are skipped, so that an ideal path returns x bit for bit (−0.0 too).
        let mut y = x;
        if self.offset != 0.0 {
            y += PerWheel::splat(self.offset);
        }
        if self.noise > 0.0 {
            y += PerWheel::splat(self.noise) * n;
        }
        if !self.quantised {
            return y;
        }
        // Codes beyond ±2⁵¹ come out of the rounding inexact, but the clamp puts them at the
        // range's ends all the same. Comparisons, not f64::clamp: NaN passes through.
        let code = (y * PerWheel::splat(self.inv_step) + PerWheel::splat(ROUND)) - PerWheel::splat(ROUND);
        code.clamp(PerWheel::splat(self.codes.0), PerWheel::splat(self.codes.1))
    }

    /// The software's side: the value of a reading (a code times q; a value in SI units passes
    /// through).
    #[inline]
    pub fn value(&self, code: PerWheel) -> PerWheel {
        if self.quantised {
            code * PerWheel::splat(self.step)
        } else {
            code
        }
    }

    /// What the controller reads for the true value `x` with the standard normal sample `n`:
    /// [`value`](Self::value) of [`code`](Self::code).
    #[inline]
    pub fn read(&self, x: f64, n: f64) -> f64 {
        self.value(self.code(PerWheel::splat(x), PerWheel::splat(n))).0[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ds1104_v() -> AdcChannel {
        AdcChannel { bits: 16, full_scale: 10.0, gain: 0.02, offset: 0.0, noise: 0.0 }
    }

    #[test]
    fn hand_computed_codes() {
        // 16 bits over ±10 V behind a 1/50 probe: one code is 20 V/65536·50 = 15.2587890625 mV.
        let c = Coded::new(&ds1104_v());
        assert_eq!(c.step, 20.0 / 65_536.0 * 50.0);
        assert_eq!(c.codes, (-32_768.0, 32_767.0));
        assert_eq!(c.read(0.0, 0.0), 0.0);
        assert_eq!(c.read(28.0, 0.0), 1835.0 * c.step); // 28/0.0152587890625 = 1835.008
        assert_eq!(c.read(0.5 * c.step + 1e-9, 0.0), c.step);
        assert_eq!(c.read(-3.4 * c.step, 0.0), -3.0 * c.step);
        // Ties go to the even code; the codes are whole numbers, the value their multiple of q.
        assert_eq!(c.read(2.5 * c.step, 0.0), 2.0 * c.step);
        assert_eq!(c.read(-3.5 * c.step, 0.0), -4.0 * c.step);
        assert_eq!(c.code(PerWheel::new(28.0, -28.0), PerWheel::default()).0, [1835.0, -1835.0]);
        assert_eq!(c.value(PerWheel::new(1835.0, -2.0)).0, [1835.0 * c.step, -2.0 * c.step]);
        assert!(c.quantised());
        // The range: ±10 V at the ADC is ±500 V at the probe; the top code is 500 V − q.
        assert_eq!(c.read(1e4, 0.0), 32_767.0 * c.step);
        assert_eq!(c.read(-1e4, 0.0), -500.0);
        assert!(c.read(f64::NAN, 0.0).is_nan());
        assert_eq!(c.read(f64::INFINITY, 0.0), 32_767.0 * c.step);
        assert_eq!(c.read(-1e300, 0.0), -500.0);
    }

    #[test]
    fn offset_noise_and_no_quantisation() {
        let plain = AdcChannel { bits: 0, full_scale: 1.0, gain: 1.0, offset: 0.0, noise: 0.0 };
        let c = Coded::new(&plain);
        for x in [0.0, -0.0, 1.234_567_890_123, -1e300, 5e-324, f64::INFINITY] {
            assert_eq!(c.read(x, 3.0).to_bits(), x.to_bits(), "{x}");
        }
        let c = Coded::new(&AdcChannel { offset: 0.25, noise: 0.5, ..plain });
        assert_eq!(c.read(1.0, 2.0), 1.0 + 0.25 + 1.0);
    }

    #[test]
    fn validation_names_the_value() {
        let v = ds1104_v();
        let e = AdcChannel { bits: 33, ..v }.validated(Which::Voltage).unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.adc_v.bits", Reason::OutOfRange));
        let e = AdcChannel { gain: 0.0, ..v }.validated(Which::Current).unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.adc_i.gain", Reason::NotPositive));
        let e = AdcChannel { noise: -1.0, ..v }.validated(Which::Voltage).unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.adc_v.noise", Reason::Negative));
        let e = AdcChannel { offset: f64::NAN, ..v }.validated(Which::Voltage).unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.adc_v.offset", Reason::NotFinite));
        let e = AdcChannel { full_scale: f64::INFINITY, ..v }.validated(Which::Voltage).unwrap_err();
        assert_eq!(e.param, "sensors.adc_v.full_scale");
        let e = AdcChannel { gain: 1e-320, ..v }.validated(Which::Voltage).unwrap_err();
        assert_eq!((e.param, e.reason), ("sensors.adc_v.gain", Reason::OutOfRange));
        assert_eq!(v.validated(Which::Voltage), Ok(v));
    }
}
