//! Typed configuration errors. Every constructor validates its inputs and returns one of these
//! instead of panicking; the error names the offending parameter and carries its value.
//!
//! Errors are data: front ends read the parameter, the table index, the value and the reason's
//! stable identifier ([`Reason::id`]) rather than parsing the message.

use core::fmt;

/// Why a value was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reason {
    /// NaN or ±∞.
    NotFinite,
    /// Must be strictly greater than zero.
    NotPositive,
    /// Must be zero or greater.
    Negative,
    /// The motor's first-order fit (τ, K) with the given k_e, k_m, R_a implies a negative
    /// viscous friction b = (k_m/K − k_e·k_m)/R_a; K must not exceed 1/k_e.
    NegativeFriction,
    /// A rate or divisor that does not divide the base rate into an integer number of ticks.
    NotDivisor,
    /// A phase offset must be smaller than its rate divisor.
    PhaseTooLarge,
    /// Segment or event times must be strictly increasing / contiguous.
    NotIncreasing,
    /// A segment does not start where the previous one ended.
    NotContiguous,
    /// More entries than the fixed capacity holds.
    TooMany,
    /// An empty table where at least one entry is required.
    Empty,
    /// A segment shorter than one base tick (the trajectory cursor advances at most one
    /// segment per tick, which keeps the step's work constant).
    ShorterThanTick,
    /// A value outside its documented range.
    OutOfRange,
    /// A base rate too low for the diode power stage: its dynamics change too much within one
    /// tick for the exact event location (its Taylor series would need more terms than the step
    /// has room for).
    TickTooLong,
    /// A name that is not one of the accepted ones (the rejected name is the caller's: the
    /// error's `value` is NaN).
    UnknownName {
        /// Every accepted name.
        allowed: &'static [&'static str],
    },
    /// A sequence with the wrong number of entries (the error's `value` is the number given).
    WrongLength {
        /// How many entries it must have.
        expected: usize,
    },
    /// A fraction (a switch state or duty) outside [0, 1].
    NotInUnitInterval,
    /// A valid value that makes a quantity derived from it overflow, or vanish where the model
    /// divides by it (b or J of a motor, 1/L of a converter, the PI gains, the betas…).
    Derived {
        /// The derived quantity, e.g. `"J = τ·(k_m/K)/R_a"`.
        quantity: &'static str,
    },
    /// A value that makes the plant's exact discretisation impossible at the base rate: its
    /// fastest dynamics are too fast for the tick (‖M·dt‖ beyond the range of the fixed-work
    /// matrix exponential) or the tables are not finite. The value named is the one whose
    /// nominal (or ideal) value would make it possible; `rate_hz` when no single value is to
    /// blame (a higher rate shortens the tick).
    NotDiscretisable,
    /// Two scenario events set the same quantity of the same converter on the same tick, so
    /// their order would decide the result (the value is the later event's time).
    SameTick,
    /// A name given twice where each may appear once (the error's `value` is NaN).
    Repeated,
    /// A count (of ticks, say) above its stated maximum.
    TooLarge {
        /// The largest value accepted.
        max: u64,
    },
}

impl Reason {
    /// A stable identifier, snake_case (`"not_positive"`, `"unknown_name"`…): for programs that
    /// react to a kind of error. Identifiers are never renamed or reused; new reasons add new
    /// ones.
    pub const fn id(self) -> &'static str {
        match self {
            Reason::NotFinite => "not_finite",
            Reason::NotPositive => "not_positive",
            Reason::Negative => "negative",
            Reason::NegativeFriction => "negative_friction",
            Reason::NotDivisor => "not_divisor",
            Reason::PhaseTooLarge => "phase_too_large",
            Reason::NotIncreasing => "not_increasing",
            Reason::NotContiguous => "not_contiguous",
            Reason::TooMany => "too_many",
            Reason::Empty => "empty",
            Reason::ShorterThanTick => "shorter_than_tick",
            Reason::OutOfRange => "out_of_range",
            Reason::TickTooLong => "tick_too_long",
            Reason::UnknownName { .. } => "unknown_name",
            Reason::WrongLength { .. } => "wrong_length",
            Reason::NotInUnitInterval => "not_in_unit_interval",
            Reason::Derived { .. } => "derived_out_of_range",
            Reason::NotDiscretisable => "not_discretisable",
            Reason::SameTick => "same_tick",
            Reason::Repeated => "repeated",
            Reason::TooLarge { .. } => "too_large",
        }
    }

    /// Every reason's identifier, in declaration order.
    pub const IDS: [&'static str; 21] = [
        "not_finite",
        "not_positive",
        "negative",
        "negative_friction",
        "not_divisor",
        "phase_too_large",
        "not_increasing",
        "not_contiguous",
        "too_many",
        "empty",
        "shorter_than_tick",
        "out_of_range",
        "tick_too_long",
        "unknown_name",
        "wrong_length",
        "not_in_unit_interval",
        "derived_out_of_range",
        "not_discretisable",
        "same_tick",
        "repeated",
        "too_large",
    ];

    /// The names a [`Reason::UnknownName`] accepts (empty for every other reason).
    pub const fn allowed(self) -> &'static [&'static str] {
        match self {
            Reason::UnknownName { allowed } => allowed,
            _ => &[],
        }
    }

    /// A short human-readable explanation (without the accepted names or the expected length;
    /// the error's `Display` includes them).
    pub const fn describe(self) -> &'static str {
        match self {
            Reason::NotFinite => "must be finite",
            Reason::NotPositive => "must be positive",
            Reason::Negative => "must not be negative",
            Reason::NegativeFriction => {
                "gives a negative viscous friction b = (k_m/K - k_e*k_m)/R_a (K must be below 1/k_e)"
            }
            Reason::NotDivisor => "does not divide the base rate into a whole number of ticks",
            Reason::PhaseTooLarge => "must be smaller than the rate divisor",
            Reason::NotIncreasing => "must be strictly increasing",
            Reason::NotContiguous => "must equal the previous segment's end time",
            Reason::TooMany => "exceeds the fixed capacity",
            Reason::Empty => "must not be empty",
            Reason::ShorterThanTick => "is shorter than one base tick",
            Reason::OutOfRange => "is out of range",
            Reason::TickTooLong => {
                "is too low for the diode power stage: its exact event location needs a shorter tick"
            }
            Reason::UnknownName { .. } => "is not one of the accepted names",
            Reason::WrongLength { .. } => "has the wrong number of values",
            Reason::NotInUnitInterval => "must be in [0, 1]",
            Reason::Derived { .. } => "makes a derived quantity overflow or vanish",
            Reason::NotDiscretisable => {
                "makes the plant's dynamics too fast to discretise exactly at this base rate"
            }
            Reason::SameTick => {
                "sets the same quantity of the same converter on the same tick as an earlier event"
            }
            Reason::Repeated => "is given more than once",
            Reason::TooLarge { .. } => "exceeds its maximum",
        }
    }

    /// The full explanation: [`describe`](Self::describe), with the accepted names or the
    /// expected length where the reason has them.
    fn explain(self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::UnknownName { allowed } => {
                f.write_str("must be one of ")?;
                for (k, name) in allowed.iter().enumerate() {
                    if k > 0 {
                        f.write_str(", ")?;
                    }
                    f.write_str(name)?;
                }
                Ok(())
            }
            Reason::WrongLength { expected } => write!(f, "must have {expected} values"),
            Reason::Derived { quantity } => write!(f, "makes {quantity} overflow or vanish"),
            Reason::TooLarge { max } => write!(f, "must be at most {max}"),
            other => f.write_str(other.describe()),
        }
    }
}

/// A rejected configuration value: which parameter, which entry (for tables), what value, why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConfigError {
    /// Dotted parameter path, e.g. `"buck_r.R"` or `"trajectory.segment.t1"`.
    pub param: &'static str,
    /// Index into a table (segment or event number), when the parameter lives in one.
    pub index: Option<usize>,
    /// The rejected value (as `f64`; integer settings are converted).
    pub value: f64,
    /// Why it was rejected.
    pub reason: Reason,
}

impl ConfigError {
    /// An error for a scalar parameter.
    pub const fn new(param: &'static str, value: f64, reason: Reason) -> Self {
        Self { param, index: None, value, reason }
    }

    /// An error for entry `index` of a table.
    pub const fn at(param: &'static str, index: usize, value: f64, reason: Reason) -> Self {
        Self { param, index: Some(index), value, reason }
    }
}

impl ConfigError {
    /// The message with `value` shown as the rejected value, for front ends that hold it in
    /// their own form (a name, or a number in their notation): `param[index] = value: reason`.
    pub fn with_value<'a, V: fmt::Display + 'a>(&'a self, value: V) -> impl fmt::Display + 'a {
        WithValue { e: self, value: Some(value) }
    }
}

struct WithValue<'a, V> {
    e: &'a ConfigError,
    value: Option<V>,
}

impl<V: fmt::Display> fmt::Display for WithValue<'_, V> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.e.param)?;
        if let Some(i) = self.e.index {
            write!(f, "[{i}]")?;
        }
        if let Some(v) = &self.value {
            write!(f, " = {v}")?;
        }
        f.write_str(": ")?;
        self.e.reason.explain(f)
    }
}

impl fmt::Display for ConfigError {
    /// `param[index] = value: reason`; for an unknown name (whose text the core does not keep)
    /// `param: must be one of …`. The value is shown [`Compact`]ly.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let value = match self.reason {
            Reason::UnknownName { .. } => None,
            _ => Some(Compact(self.value)),
        };
        fmt::Display::fmt(&WithValue { e: self, value }, f)
    }
}

/// A number as Python's `repr` shows it where that is short: plain digits for magnitudes in
/// [1e-4, 1e16) (`0.09`, `-5`, `50000`), else the shortest round-trip mantissa with a signed
/// two-digit exponent (`1e+300`, `5e-324`), never hundreds of digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compact(pub f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let plain = x == 0.0 || !x.is_finite() || (1e-4..1e16).contains(&x.abs());
        if plain {
            return write!(f, "{x}");
        }
        // `{:e}` gives the shortest round-trip mantissa, e.g. "1e300", "-2.5e-7".
        let mut buf = Buffer { bytes: [0; 40], len: 0 };
        fmt::write(&mut buf, format_args!("{x:e}"))?;
        let text = buf.as_str();
        let (mantissa, exponent) = text.split_once('e').unwrap_or((text, "0"));
        let (sign, digits) = match exponent.strip_prefix('-') {
            Some(d) => ('-', d),
            None => ('+', exponent),
        };
        write!(f, "{mantissa}e{sign}{digits:0>2}")
    }
}

/// A fixed buffer for formatting without allocation (a shortest f64 in `{:e}` needs ≤ 25 bytes).
struct Buffer {
    bytes: [u8; 40],
    len: usize,
}

impl Buffer {
    fn as_str(&self) -> &str {
        core::str::from_utf8(&self.bytes[..self.len.min(self.bytes.len())]).unwrap_or("")
    }
}

impl fmt::Write for Buffer {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        if end > self.bytes.len() {
            return Err(fmt::Error);
        }
        self.bytes[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl core::error::Error for ConfigError {}

/// Result alias for configuration.
pub type Result<T> = core::result::Result<T, ConfigError>;

/// Checks that `value` is finite and strictly positive.
pub fn positive(param: &'static str, value: f64) -> Result<f64> {
    finite(param, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::new(param, value, Reason::NotPositive))
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(param: &'static str, value: f64) -> Result<f64> {
    finite(param, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(ConfigError::new(param, value, Reason::Negative))
    }
}

/// Checks that `value` is finite.
pub fn finite(param: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::new(param, value, Reason::NotFinite))
    }
}

/// `name`'s position in `allowed`, or an [`Reason::UnknownName`] error for `param`.
pub fn lookup(param: &'static str, name: &str, allowed: &'static [&'static str]) -> Result<usize> {
    allowed.iter().position(|a| *a == name).ok_or(ConfigError::new(
        param,
        f64::NAN,
        Reason::UnknownName { allowed },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Reason; 21] = [
        Reason::NotFinite,
        Reason::NotPositive,
        Reason::Negative,
        Reason::NegativeFriction,
        Reason::NotDivisor,
        Reason::PhaseTooLarge,
        Reason::NotIncreasing,
        Reason::NotContiguous,
        Reason::TooMany,
        Reason::Empty,
        Reason::ShorterThanTick,
        Reason::OutOfRange,
        Reason::TickTooLong,
        Reason::UnknownName { allowed: &["a"] },
        Reason::WrongLength { expected: 3 },
        Reason::NotInUnitInterval,
        Reason::Derived { quantity: "b" },
        Reason::NotDiscretisable,
        Reason::SameTick,
        Reason::Repeated,
        Reason::TooLarge { max: 1 },
    ];

    #[test]
    fn ids_are_stable_snake_case_and_distinct() {
        assert_eq!(ALL.map(Reason::id), Reason::IDS);
        for (k, id) in Reason::IDS.iter().enumerate() {
            assert!(id.bytes().all(|b| b.is_ascii_lowercase() || b == b'_'), "{id}");
            assert!(!Reason::IDS[..k].contains(id), "{id} twice");
        }
        // A few spelled out: these strings are an API.
        assert_eq!(Reason::NotPositive.id(), "not_positive");
        assert_eq!(Reason::NegativeFriction.id(), "negative_friction");
        assert_eq!(Reason::UnknownName { allowed: &[] }.id(), "unknown_name");
    }

    #[test]
    fn messages() {
        extern crate std;
        use std::string::ToString;
        let e = ConfigError::at("event.scale", 2, -1.5, Reason::NotPositive);
        assert_eq!(e.to_string(), "event.scale[2] = -1.5: must be positive");
        assert_eq!(e.with_value("'x'").to_string(), "event.scale[2] = 'x': must be positive");
        let names =
            ConfigError::new("plant", f64::NAN, Reason::UnknownName { allowed: &["coupled", "design"] });
        assert_eq!(names.to_string(), "plant: must be one of coupled, design");
        assert_eq!(
            names.with_value("'ideal'").to_string(),
            "plant = 'ideal': must be one of coupled, design"
        );
        assert_eq!(names.reason.allowed(), ["coupled", "design"]);
        let len = ConfigError::at("trajectory.segments", 3, 5.0, Reason::WrongLength { expected: 6 });
        assert_eq!(len.to_string(), "trajectory.segments[3] = 5: must have 6 values");
    }

    #[test]
    fn values_are_compact() {
        extern crate std;
        use std::string::ToString;
        let shown = |x: f64| Compact(x).to_string();
        // As Python's repr shows them (plain digits only in [1e-4, 1e16)).
        assert_eq!(shown(1e300), "1e+300");
        assert_eq!(shown(-1e300), "-1e+300");
        assert_eq!(shown(5e-324), "5e-324");
        assert_eq!(shown(1e-5), "1e-05");
        assert_eq!(shown(2.5e16), "2.5e+16");
        assert_eq!(shown(f64::MAX), "1.7976931348623157e+308");
        assert_eq!(
            (shown(1e-4), shown(0.09), shown(-5.0), shown(50_000.0)),
            ("0.0001".into(), "0.09".into(), "-5".into(), "50000".into())
        );
        assert_eq!(
            (shown(0.0), shown(f64::NAN), shown(f64::NEG_INFINITY)),
            ("0".into(), "NaN".into(), "-inf".into())
        );
        let e = ConfigError::new("buck.R", -1e300, Reason::NotPositive);
        assert_eq!(e.to_string(), "buck.R = -1e+300: must be positive");
        let d = ConfigError::new("motor.K", 5e-324, Reason::Derived { quantity: "J = τ·(k_m/K)/R_a" });
        assert_eq!(d.to_string(), "motor.K = 5e-324: makes J = τ·(k_m/K)/R_a overflow or vanish");
        let big = ConfigError::new("steps", 2f64.powi(63), Reason::TooLarge { max: 1 << 53 });
        assert_eq!(big.to_string(), "steps = 9.223372036854776e+18: must be at most 9007199254740992");
    }

    #[test]
    fn lookup_names() {
        const NAMES: [&str; 2] = ["switched", "average"];
        assert_eq!(lookup("controller", "average", &NAMES), Ok(1));
        let e = lookup("controller", "pid", &NAMES).unwrap_err();
        assert_eq!((e.param, e.reason.allowed()), ("controller", &NAMES[..]));
        assert!(e.value.is_nan());
    }
}
