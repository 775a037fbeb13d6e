//! `ddwmr.Sensors` / `ddwmr.AdcChannel` ↔ the core's `SensorConfig`: conversion, validation (in
//! the core) and the presets' values for the Python classes.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use ddwmr_core::sensors::{AdcChannel, Encoder, Mount, PoseSource, SensorConfig, SpeedSource, Which};
use ddwmr_core::{ConfigError, Named, Reason};

use crate::conversions::{attr, type_name};
use crate::errors::{config_err, parse_name};

/// An attribute that must be a non-negative integer (a delay, a resolution); `param` names it
/// in a range error.
fn count(obj: &Bound<'_, PyAny>, name: &str, param: &'static str) -> PyResult<u32> {
    let v = obj.getattr(name)?;
    let n = if v.is_instance_of::<pyo3::types::PyBool>() { None } else { v.extract::<i64>().ok() };
    let Some(n) = n else {
        return Err(PyTypeError::new_err(format!("{name} must be an integer, got {}", type_name(&Some(v)))));
    };
    u32::try_from(n).map_err(|_| {
        let why = if n < 0 { Reason::Negative } else { Reason::OutOfRange };
        config_err(ConfigError::new(param, n as f64, why))
    })
}

fn adc_from(obj: &Bound<'_, PyAny>, which: Which) -> PyResult<Option<AdcChannel>> {
    if obj.is_none() {
        return Ok(None);
    }
    let n = which.names();
    Ok(Some(AdcChannel {
        bits: count(obj, "bits", n[0])?,
        full_scale: attr(obj, "full_scale", n[1])?,
        gain: attr(obj, "gain", n[2])?,
        offset: attr(obj, "offset", n[3])?,
        noise: attr(obj, "noise", n[4])?,
    }))
}

/// Reads a `ddwmr.Sensors` (or anything with its attributes), validated by the core.
pub(crate) fn sensors_from(obj: &Bound<'_, PyAny>) -> PyResult<SensorConfig> {
    let py = obj.py();
    let name = |a: &str| -> PyResult<String> { obj.getattr(a)?.extract::<String>() };
    // Mount and gear ratio are checked even without an encoder: nothing given is ignored.
    let mount = parse_name::<Mount>(py, &name("mount")?)?;
    let gear_ratio = attr(obj, "gear_ratio", "sensors.gear_ratio")?;
    ddwmr_core::error::positive("sensors.gear_ratio", gear_ratio).map_err(config_err)?;
    let encoder = if obj.getattr("counts_per_rev")?.is_none() {
        None
    } else {
        Some(Encoder {
            counts_per_rev: count(obj, "counts_per_rev", "sensors.counts_per_rev")?,
            mount,
            gear_ratio,
        })
    };
    let cfg = SensorConfig {
        sample_delay: count(obj, "sample_delay", "sensors.sample_delay")?,
        actuation_delay: count(obj, "actuation_delay", "sensors.actuation_delay")?,
        encoder,
        speed: parse_name::<SpeedSource>(py, &name("speed")?)?,
        speed_filter: attr(obj, "speed_filter", "sensors.speed_filter")?,
        pose: parse_name::<PoseSource>(py, &name("pose")?)?,
        adc_v: adc_from(&obj.getattr("adc_v")?, Which::Voltage)?,
        adc_i: adc_from(&obj.getattr("adc_i")?, Which::Current)?,
    };
    cfg.validated().map_err(config_err)
}

/// `None` (or Python `None`) is the ideal chain.
pub(crate) fn optional(obj: Option<&Bound<'_, PyAny>>) -> PyResult<SensorConfig> {
    match obj {
        Some(o) if !o.is_none() => sensors_from(o),
        _ => Ok(SensorConfig::ideal()),
    }
}

/// Validates an AdcChannel on its own (errors name `adc.*`).
#[pyfunction]
pub(crate) fn check_adc(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    if let Some(a) = adc_from(obj, Which::Channel)? {
        a.validated(Which::Channel).map_err(config_err)?;
    }
    Ok(())
}

/// Validates a Sensors.
#[pyfunction]
pub(crate) fn check_sensors(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    sensors_from(obj).map(|_| ())
}

/// `sensors:ideal` and `sensors:prototype` as dicts of `ddwmr.Sensors`' fields (the ADC channels
/// as dicts of `ddwmr.AdcChannel`'s, or None), so the Python presets do not repeat the core's
/// numbers.
pub(crate) fn add_defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
    let py = d.py();
    for (name, s) in [("ideal", SensorConfig::ideal()), ("prototype", SensorConfig::prototype())] {
        let e = PyDict::new(py);
        e.set_item("sample_delay", s.sample_delay)?;
        e.set_item("actuation_delay", s.actuation_delay)?;
        let enc = s.encoder.unwrap_or(Encoder { counts_per_rev: 0, mount: Mount::Motor, gear_ratio: 30.0 });
        e.set_item("counts_per_rev", s.encoder.map(|x| x.counts_per_rev))?;
        e.set_item("mount", enc.mount.name())?;
        e.set_item("gear_ratio", enc.gear_ratio)?;
        e.set_item("speed", s.speed.name())?;
        e.set_item("speed_filter", s.speed_filter)?;
        e.set_item("pose", s.pose.name())?;
        for (key, adc) in [("adc_v", s.adc_v), ("adc_i", s.adc_i)] {
            match adc {
                None => e.set_item(key, py.None())?,
                Some(a) => {
                    let c = PyDict::new(py);
                    c.set_item("bits", a.bits)?;
                    c.set_item("full_scale", a.full_scale)?;
                    c.set_item("gain", a.gain)?;
                    c.set_item("offset", a.offset)?;
                    c.set_item("noise", a.noise)?;
                    e.set_item(key, c)?;
                }
            }
        }
        d.set_item(format!("sensors:{name}"), e)?;
    }
    Ok(())
}
