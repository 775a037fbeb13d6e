//! The columns of a closed-loop trace as the front ends hand them out (one float per tick per
//! column) and a validated choice of them. Every float signal of a [`Record`], then its flags,
//! then the duty means a decimated trace adds.

use crate::error::{ConfigError, Reason, Result};
use crate::sim::Record;

/// Columns taken from each kept record: [`Record::SIGNALS`], then `fault` (1.0 once the safe
/// state latched, else 0.0) and `saturation` (the saturation bits as a number, see
/// `control::hierarchy::SAT_*`).
pub const RECORD_COLUMNS: usize = Record::SIGNALS.len() + 2;

/// Every column name, in order: the record's ([`RECORD_COLUMNS`] of them), then `duty_r` and
/// `duty_l`, the mean switch state over each kept record's window of ticks.
pub const COLUMNS: [&str; RECORD_COLUMNS + 2] =
    join(&[&Record::SIGNALS, &["fault", "saturation", "duty_r", "duty_l"]]);

/// Index of `duty_r` in [`COLUMNS`] (`duty_l` follows).
pub const DUTY: usize = RECORD_COLUMNS;

/// The concatenation of `parts`; its length `N` must be theirs (checked when compiled).
const fn join<const N: usize>(parts: &[&[&'static str]]) -> [&'static str; N] {
    let mut out = [""; N];
    let (mut k, mut p) = (0, 0);
    while p < parts.len() {
        let mut i = 0;
        while i < parts[p].len() {
            out[k] = parts[p][i];
            k += 1;
            i += 1;
        }
        p += 1;
    }
    assert!(k == N, "the column list's length");
    out
}

/// The record's columns ([`COLUMNS`] up to [`RECORD_COLUMNS`]) as floats.
#[inline]
pub fn record_columns(r: &Record) -> [f64; RECORD_COLUMNS] {
    let v = r.values();
    let mut out = [0.0; RECORD_COLUMNS];
    out[..v.len()].copy_from_slice(&v);
    out[v.len()] = if r.fault { 1.0 } else { 0.0 };
    out[v.len() + 1] = f64::from(r.saturation);
    out
}

/// Some of the [`COLUMNS`], each once, in the order asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Selection {
    index: [usize; COLUMNS.len()],
    len: usize,
}

impl Selection {
    /// Every column, in [`COLUMNS`] order.
    pub fn all() -> Self {
        let mut index = [0; COLUMNS.len()];
        for (k, i) in index.iter_mut().enumerate() {
            *i = k;
        }
        Self { index, len: COLUMNS.len() }
    }

    /// The columns named, in that order. An unknown name is an error for `signals` listing
    /// [`COLUMNS`] (with the name's position as index); so is a repeated one
    /// ([`Reason::Repeated`]) and an empty list.
    pub fn of<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Self> {
        let mut s = Self { index: [0; COLUMNS.len()], len: 0 };
        for (pos, name) in names.into_iter().enumerate() {
            let k = crate::error::lookup("signals", name, &COLUMNS)
                .map_err(|e| ConfigError { index: Some(pos), ..e })?;
            if s.columns().contains(&k) || s.len == COLUMNS.len() {
                return Err(ConfigError::at("signals", pos, f64::NAN, Reason::Repeated));
            }
            s.index[s.len] = k;
            s.len += 1;
        }
        if s.len == 0 {
            return Err(ConfigError::new("signals", 0.0, Reason::Empty));
        }
        Ok(s)
    }

    /// The chosen columns' indices into [`COLUMNS`], in order.
    pub fn columns(&self) -> &[usize] {
        &self.index[..self.len.min(COLUMNS.len())]
    }

    /// Their names.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.columns().iter().map(|&k| COLUMNS[k])
    }

    /// Whether `duty_r` or `duty_l` is chosen (the window means must then be kept).
    pub fn has_duty(&self) -> bool {
        self.columns().iter().any(|&k| k >= DUTY)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn columns_are_the_records_then_flags_then_duty() {
        assert_eq!(&COLUMNS[..Record::SIGNALS.len()], &Record::SIGNALS);
        assert_eq!(&COLUMNS[Record::SIGNALS.len()..], &["fault", "saturation", "duty_r", "duty_l"]);
        assert_eq!(COLUMNS[DUTY], "duty_r");
        let r = Record { t: 0.5, fault: true, saturation: 0b0101, u: [1.0, 0.0], ..Record::default() };
        let c = record_columns(&r);
        assert_eq!(&c[..Record::SIGNALS.len()], &r.values());
        assert_eq!((c[RECORD_COLUMNS - 2], c[RECORD_COLUMNS - 1]), (1.0, 5.0));
        assert_eq!(record_columns(&Record::default())[RECORD_COLUMNS - 2], 0.0);
    }

    #[test]
    fn a_selection_is_validated() {
        let s = Selection::of(["u_r", "t", "fault"]).unwrap();
        assert_eq!(s.names().collect::<std::vec::Vec<_>>(), ["u_r", "t", "fault"]);
        assert!(!s.has_duty() && Selection::of(["duty_l"]).unwrap().has_duty());
        assert_eq!(Selection::all().columns().len(), COLUMNS.len());
        let e = Selection::of(["t", "speed"]).unwrap_err();
        assert_eq!(
            (e.param, e.index, e.reason),
            ("signals", Some(1), Reason::UnknownName { allowed: &COLUMNS })
        );
        let e = Selection::of(["t", "x", "t"]).unwrap_err();
        assert_eq!((e.param, e.index, e.reason), ("signals", Some(2), Reason::Repeated));
        assert_eq!(Selection::of([]).unwrap_err().reason, Reason::Empty);
    }
}
