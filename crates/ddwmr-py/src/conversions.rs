//! Conversions from Python values to the core's types: numbers (a bool is not one), counts,
//! the value classes (anything with their attributes), and the shared errors for arguments and
//! arrays of the wrong kind. Type errors name the parameter and the type expected; value errors
//! are the core's.

use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt, PyString};

use ddwmr_core as core_;
use ddwmr_core::{
    AverageGains, Buck, Converter, Event, Motor, Named, Params, PlantModel, Pose, Quantity, Reason, Robot,
    Scenario, Segment, SwitchedGains, Trajectory, UpperGains,
};

use crate::errors::{config_err, config_err_for, name_err, parse_name};

/// The type of `obj` as Python names it (`int`, `NoneType`, `numpy.ndarray`…).
pub(crate) fn type_name(obj: &Option<Bound<'_, PyAny>>) -> String {
    obj.as_ref()
        .and_then(|o| o.get_type().name().ok().map(|n| n.to_string()))
        .unwrap_or_else(|| "?".to_owned())
}

/// `TypeError: {param} must be {expected}, got {type}`.
pub(crate) fn type_err(param: &str, expected: &str, got: &Bound<'_, PyAny>) -> PyErr {
    PyTypeError::new_err(format!("{param} must be {expected}, got {}", type_name(&Some(got.clone()))))
}

/// Python's `bool` and numpy's: never numbers here (`rate_hz=True` is not 1 Hz).
fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyBool>()
        || obj.get_type().fully_qualified_name().is_ok_and(|n| n.to_string().starts_with("numpy.bool"))
}

/// A real number named `param`: an int, a float, or anything with `__float__` (numpy scalars);
/// not a bool. An int too large for a float is reported as not finite, shown compactly.
pub(crate) fn real(obj: &Bound<'_, PyAny>, param: &'static str) -> PyResult<f64> {
    real_at(obj, param, None)
}

/// [`real`] for entry `index` of a table (`param[index]` in the messages).
pub(crate) fn real_at(obj: &Bound<'_, PyAny>, param: &'static str, index: Option<usize>) -> PyResult<f64> {
    let shown = || match index {
        Some(i) => format!("{param}[{i}]"),
        None => param.to_owned(),
    };
    if is_bool(obj) || obj.is_instance_of::<PyString>() {
        return Err(type_err(&shown(), "a real number", obj));
    }
    match obj.extract::<f64>() {
        Ok(v) => Ok(v),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => {
            let e = core_::ConfigError {
                index,
                ..core_::ConfigError::new(param, f64::INFINITY, Reason::NotFinite)
            };
            Err(config_err_for(e, obj))
        }
        Err(_) => Err(type_err(&shown(), "a real number", obj)),
    }
}

/// [`real`] for an optional argument (`None` is absent).
pub(crate) fn real_opt(obj: Option<&Bound<'_, PyAny>>, param: &'static str) -> PyResult<Option<f64>> {
    match obj {
        Some(o) if !o.is_none() => real(o, param).map(Some),
        _ => Ok(None),
    }
}

/// A count named `param`: an int (or anything with `__index__`), not a bool, ≥ 0 and at most
/// `max`; beyond either bound a `ConfigError`, shown compactly.
pub(crate) fn count(obj: &Bound<'_, PyAny>, param: &'static str, max: u64) -> PyResult<u64> {
    if is_bool(obj) || !(obj.is_instance_of::<PyInt>() || obj.hasattr("__index__")?) {
        return Err(type_err(param, "an integer", obj));
    }
    let too_large =
        || config_err_for(core_::ConfigError::new(param, f64::INFINITY, Reason::TooLarge { max }), obj);
    match obj.extract::<u64>() {
        Ok(n) if n <= max => Ok(n),
        Ok(_) => Err(too_large()),
        Err(_) if obj.lt(0)? => {
            Err(config_err_for(core_::ConfigError::new(param, -1.0, Reason::Negative), obj))
        }
        Err(_) => Err(too_large()),
    }
}

/// `N` reals from a sequence named `param` (element k named `items[k]`, with `index` for a
/// table entry); another length is a `ConfigError` giving the length.
pub(crate) fn reals<const N: usize>(
    obj: &Bound<'_, PyAny>,
    param: &'static str,
    items: [&'static str; N],
    index: Option<usize>,
) -> PyResult<[f64; N]> {
    let expected = format!("a sequence of {N} numbers");
    if obj.is_instance_of::<PyString>() {
        return Err(type_err(param, &expected, obj));
    }
    let seq: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>()?,
        Err(_) => return Err(type_err(param, &expected, obj)),
    };
    if seq.len() != N {
        let e = core_::ConfigError::new(param, seq.len() as f64, Reason::WrongLength { expected: N });
        return Err(config_err(core_::ConfigError { index, ..e }));
    }
    let mut out = [0.0; N];
    for ((o, x), name) in out.iter_mut().zip(&seq).zip(items) {
        *o = real_at(x, name, index)?;
    }
    Ok(out)
}

/// The attribute `name` of `obj` as a real, named `param` in errors. A missing attribute is the
/// caller's concern ([`fields`]).
pub(crate) fn attr(obj: &Bound<'_, PyAny>, name: &str, param: &'static str) -> PyResult<f64> {
    real(&obj.getattr(name)?, param)
}

/// Reads a value class with `read`; an object without the attributes (None, a number, the wrong
/// class) is a `TypeError` naming `param` and the class expected.
pub(crate) fn fields<'py, T>(
    obj: &Bound<'py, PyAny>,
    param: &str,
    class: &str,
    read: impl FnOnce(&Bound<'py, PyAny>) -> PyResult<T>,
) -> PyResult<T> {
    read(obj).map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyAttributeError>(obj.py()) {
            type_err(param, &format!("a ddwmr.{class}"), obj)
        } else {
            e
        }
    })
}

/// Error names of a motor's and a converter's fields, generic or per wheel (the core's).
const MOTOR: [[&str; 6]; 3] = [
    ["motor.tau", "motor.K", "motor.ke", "motor.km", "motor.Ra", "motor.La"],
    ["motor_r.tau", "motor_r.K", "motor_r.ke", "motor_r.km", "motor_r.Ra", "motor_r.La"],
    ["motor_l.tau", "motor_l.K", "motor_l.ke", "motor_l.km", "motor_l.Ra", "motor_l.La"],
];
const BUCK: [[&str; 4]; 3] = [
    ["buck.L", "buck.C", "buck.R", "buck.E"],
    ["buck_r.L", "buck_r.C", "buck_r.R", "buck_r.E"],
    ["buck_l.L", "buck_l.C", "buck_l.R", "buck_l.E"],
];
const PARTS: [&str; 3] = ["motor", "motor_r", "motor_l"];
const CONVERTERS: [&str; 3] = ["buck", "buck_r", "buck_l"];

/// A `ddwmr.Motor` (`side` 0: on its own, 1: right, 2: left), not yet validated.
pub(crate) fn motor_from(obj: &Bound<'_, PyAny>, side: usize) -> PyResult<Motor> {
    let n = &MOTOR[side];
    fields(obj, PARTS[side], "Motor", |obj| {
        let ke = attr(obj, "ke", n[2])?;
        let km_obj = obj.getattr("km")?;
        let km = if km_obj.is_none() { ke } else { real(&km_obj, n[3])? };
        Ok(Motor {
            tau: attr(obj, "tau", n[0])?,
            k: attr(obj, "K", n[1])?,
            ke,
            km,
            ra: attr(obj, "Ra", n[4])?,
            la: attr(obj, "La", n[5])?,
            b: 0.0,
            j: 0.0,
        })
    })
}

/// A `ddwmr.Buck` (`side` as for [`motor_from`]), not yet validated.
pub(crate) fn buck_from(obj: &Bound<'_, PyAny>, side: usize) -> PyResult<Buck> {
    let n = &BUCK[side];
    fields(obj, CONVERTERS[side], "Buck", |obj| {
        Ok(Buck {
            l: attr(obj, "L", n[0])?,
            c: attr(obj, "C", n[1])?,
            r: attr(obj, "R", n[2])?,
            e: attr(obj, "E", n[3])?,
        })
    })
}

/// Reads a `ddwmr.Params` (or anything with the same attributes) named `param` and validates
/// it in the core.
pub(crate) fn params_from(obj: &Bound<'_, PyAny>, param: &str) -> PyResult<Params> {
    let (robot, motor, buck) = fields(obj, param, "Params", |obj| {
        let robot = Robot { r: attr(obj, "r", "r")?, l: attr(obj, "l", "l")? };
        let motor = [motor_from(&obj.getattr("motor_r")?, 1)?, motor_from(&obj.getattr("motor_l")?, 2)?];
        let buck = [buck_from(&obj.getattr("buck_r")?, 1)?, buck_from(&obj.getattr("buck_l")?, 2)?];
        Ok((robot, motor, buck))
    })?;
    Params::new(robot, motor, buck).map_err(config_err)
}

pub(crate) fn upper_from(obj: &Bound<'_, PyAny>) -> PyResult<UpperGains> {
    Ok(UpperGains {
        k1: attr(obj, "K1", "K1")?,
        k2: attr(obj, "K2", "K2")?,
        k3: attr(obj, "K3", "K3")?,
        zeta1: attr(obj, "zeta1", "zeta1")?,
        wn1: attr(obj, "wn1", "wn1")?,
    })
}

pub(crate) fn switched_from(obj: &Bound<'_, PyAny>) -> PyResult<SwitchedGains> {
    let g = fields(obj, "gains", "SwitchedGains", |obj| {
        Ok((
            upper_from(obj)?,
            attr(obj, "Kp", "Kp")?,
            attr(obj, "Ki", "Ki")?,
            attr(obj, "hysteresis", "hysteresis")?,
        ))
    })?;
    SwitchedGains::new(g.0, g.1, g.2, g.3).map_err(config_err)
}

pub(crate) fn average_from(obj: &Bound<'_, PyAny>) -> PyResult<AverageGains> {
    let g = fields(obj, "gains", "AverageGains", |obj| {
        Ok((upper_from(obj)?, attr(obj, "a2", "a2")?, attr(obj, "xi2", "xi2")?, attr(obj, "wn2", "wn2")?))
    })?;
    AverageGains::new(g.0, g.1, g.2, g.3).map_err(config_err)
}

const SEGMENT: [&str; 6] = [
    "trajectory.segment.t0",
    "trajectory.segment.t1",
    "trajectory.segment.v0",
    "trajectory.segment.v1",
    "trajectory.segment.w0",
    "trajectory.segment.w1",
];

pub(crate) fn trajectory_from(obj: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let rows = fields(obj, "trajectory", "Trajectory", |obj| obj.getattr("segments"))?;
    let mut segs = Vec::new();
    for (i, row) in rows.try_iter()?.enumerate() {
        let [t0, t1, v0, v1, w0, w1] = reals(&row?, "trajectory.segments", SEGMENT, Some(i))?;
        segs.push(Segment::new(t0, t1, v0, v1, w0, w1));
    }
    Trajectory::new(&segs).map_err(config_err)
}

/// An event (`index`: its position in a scenario, for the error messages), validated by the
/// core: the fields' types here, their values there.
pub(crate) fn event_from(obj: &Bound<'_, PyAny>, index: Option<usize>) -> PyResult<Event> {
    let py = obj.py();
    let at = |e: core_::ConfigError| core_::ConfigError { index, ..e };
    let text = |v: &Bound<'_, PyAny>, param: &str| -> PyResult<String> {
        v.extract::<String>().map_err(|_| {
            let shown = match index {
                Some(i) => format!("{param}[{i}]"),
                None => param.to_owned(),
            };
            type_err(&shown, "a string", v)
        })
    };
    let (t, quantity, scale, converter) = fields(obj, "event", "Event", |obj| {
        Ok((obj.getattr("t")?, obj.getattr("quantity")?, obj.getattr("scale")?, obj.getattr("converter")?))
    })?;
    let t = real_at(&t, "event.t", index)?;
    let quantity = text(&quantity, "event.quantity")?;
    let quantity = Quantity::from_name(&quantity).map_err(|e| name_err(py, at(e), &quantity))?;
    let scale = real_at(&scale, "event.scale", index)?;
    let converter = text(&converter, "event.converter")?;
    let converter = Converter::from_name(&converter).map_err(|e| name_err(py, at(e), &converter))?;
    Event::checked(t, quantity, scale, converter).map_err(|e| config_err(at(e)))
}

/// The events of a sequence, each validated ([`event_from`]) and the table as the core builds it.
pub(crate) fn events_from(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Event>> {
    let items = obj.try_iter().map_err(|_| type_err("events", "a sequence of ddwmr.Event", obj))?;
    items.enumerate().map(|(i, e)| event_from(&e?, Some(i))).collect()
}

/// A scenario's name: a string (a `TypeError` otherwise) holding a visible character (the core's
/// rule).
pub(crate) fn name_from(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    let name: String = obj.extract().map_err(|_| type_err("name", "a string", obj))?;
    core_::scenario::check_name(&name).map_err(|e| config_err_for(e, obj))?;
    Ok(name)
}

pub(crate) fn scenario_from(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    let (traj, events, name) = fields(obj, "scenario", "Scenario", |obj| {
        Ok((obj.getattr("trajectory")?, obj.getattr("events")?, obj.getattr("name")?))
    })?;
    name_from(&name)?;
    let traj = trajectory_from(&traj)?;
    Scenario::new(traj, &events_from(&events)?).map_err(config_err)
}

pub(crate) fn plant_model(py: Python<'_>, name: &str) -> PyResult<PlantModel> {
    parse_name(py, name)
}

/// A pose from a sequence (x, y, φ) of reals; `param` names it in errors.
pub(crate) fn pose_from(p: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let [x, y, phi] =
        reals(p, "initial_pose", ["initial_pose.x", "initial_pose.y", "initial_pose.phi"], None)?;
    Ok(Pose::new(x, y, phi))
}

pub(crate) fn array_error(obj: &Bound<'_, PyAny>, ndim: usize) -> PyErr {
    match obj.getattr("dtype") {
        Ok(dt) => {
            let nd: usize = obj.getattr("ndim").and_then(|n| n.extract()).unwrap_or(0);
            if nd != ndim {
                PyValueError::new_err(format!("expected a {ndim}-D array, got {nd}-D"))
            } else {
                PyTypeError::new_err(format!(
                    "expected a float64 array, got dtype {dt} (convert explicitly with .astype(np.float64))"
                ))
            }
        }
        Err(_) => PyTypeError::new_err(format!(
            "expected a numpy float64 array, got {}",
            type_name(&Some(obj.clone()))
        )),
    }
}
