//! Scenarios: a trajectory plus piecewise-constant changes of the converters' load R and supply
//! E (docs/model.md §7). Factors are relative to the nominal value and absolute, not cumulative:
//! (3 s, R, 0.09) then (8 s, R, 1.0) is Table 2's first pulse.

use crate::error::{finite, ConfigError, Reason, Result};
use crate::math::{ceil, round};
use crate::trajectory::Trajectory;

/// The most ticks a run may be asked for: 2⁵³, up to which every tick count is an exact `f64`,
/// so t_k = k·dt carries no rounding of k (5,700 years at 50 kHz).
pub const MAX_TICKS: u64 = 1 << 53;

/// Fixed capacity of an event table.
pub const MAX_EVENTS: usize = 32;

/// Which converter parameter an event changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Load resistance R.
    R,
    /// Supply voltage E.
    E,
}

/// Which converter(s) an event applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Converter {
    /// Right (index 0).
    Right,
    /// Left (index 1).
    Left,
    /// Both.
    Both,
}

impl Converter {
    /// Which sides it applies to, [right, left].
    pub const fn sides(self) -> [bool; 2] {
        match self {
            Converter::Right => [true, false],
            Converter::Left => [false, true],
            Converter::Both => [true, true],
        }
    }
}

/// From time `t` on, `quantity` of `converter` is `scale` × its nominal value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time, s (applied at the first tick k with k·dt ≥ t).
    pub t: f64,
    /// R or E.
    pub quantity: Quantity,
    /// Factor of the nominal value (R: > 0; E: ≥ 0).
    pub scale: f64,
    /// Which converter(s).
    pub converter: Converter,
}

impl Event {
    /// An event (validated when the scenario is built, or by [`checked`](Self::checked)).
    pub const fn new(t: f64, quantity: Quantity, scale: f64, converter: Converter) -> Self {
        Self { t, quantity, scale, converter }
    }

    /// A validated event: `t` finite and ≥ 0; an R factor finite and > 0, an E factor finite
    /// and ≥ 0 (0: the supply is lost). Errors name `event.t` or `event.scale`.
    pub fn checked(t: f64, quantity: Quantity, scale: f64, converter: Converter) -> Result<Self> {
        crate::error::non_negative("event.t", t)?;
        finite("event.scale", scale)?;
        match quantity {
            Quantity::R if !(scale > 0.0) => Err(ConfigError::new("event.scale", scale, Reason::NotPositive)),
            Quantity::E if scale < 0.0 => Err(ConfigError::new("event.scale", scale, Reason::Negative)),
            _ => Ok(Self::new(t, quantity, scale, converter)),
        }
    }

    /// Whether `self` and `other` set the same quantity of a common converter.
    fn overlaps(&self, other: &Event) -> bool {
        let (a, b) = (self.converter.sides(), other.converter.sides());
        self.quantity == other.quantity && ((a[0] && b[0]) || (a[1] && b[1]))
    }
}

/// Checks a scenario's name (the front ends' label in reports and file names): it must hold a
/// character other than white space. The error names `name` (its value is NaN: the core does not
/// keep the text).
pub fn check_name(name: &str) -> Result<()> {
    if name.trim().is_empty() {
        Err(ConfigError::new("name", f64::NAN, Reason::Empty))
    } else {
        Ok(())
    }
}

const EMPTY_EVENT: Event = Event::new(0.0, Quantity::R, 1.0, Converter::Both);

/// A trajectory and up to [`MAX_EVENTS`] events, sorted by time (stable for equal times).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// The reference trajectory.
    pub trajectory: Trajectory,
    events: [Event; MAX_EVENTS],
    len: usize,
}

/// Names of the built-in scenarios.
pub const BUILTIN: [&str; 3] = ["nominal", "load-steps", "supply-steps"];

impl Scenario {
    /// Validates the events ([`Event::checked`]; errors carry the event's index) and sorts
    /// them. Two events that set the same quantity of the same converter at the same time are
    /// rejected ([`Reason::SameTick`]: one tick at every rate), since their order would decide
    /// the result; [`check_ticks`](Self::check_ticks) applies the rule at a given rate.
    pub fn new(trajectory: Trajectory, events: &[Event]) -> Result<Self> {
        if events.len() > MAX_EVENTS {
            return Err(ConfigError::new("events", events.len() as f64, Reason::TooMany));
        }
        let mut out = Self { trajectory, events: [EMPTY_EVENT; MAX_EVENTS], len: 0 };
        for (i, ev) in events.iter().enumerate() {
            Event::checked(ev.t, ev.quantity, ev.scale, ev.converter)
                .map_err(|e| ConfigError { index: Some(i), ..e })?;
            if events[..i].iter().any(|p| p.t == ev.t && p.overlaps(ev)) {
                return Err(ConfigError::at("event.t", i, ev.t, Reason::SameTick));
            }
            // Insertion keeps equal times in the given order (construction-time loop). `i` is
            // below MAX_EVENTS (checked above); the `min` lets the compiler see it, so no
            // bounds-check panic is left in the constructor.
            let mut k = i.min(MAX_EVENTS - 1);
            while k > 0 && out.events[k - 1].t > ev.t {
                out.events[k] = out.events[k - 1];
                k -= 1;
            }
            out.events[k] = *ev;
            out.len = i + 1;
        }
        Ok(out)
    }

    /// Checks that no two events set the same quantity of the same converter on one tick at
    /// `rate_hz` (tick of t: [`tick_at`]), as [`new`](Self::new) does for equal times: within one
    /// tick the earlier would never act. The error names the later event (`event.t`, index in
    /// time order, value its t).
    pub fn check_ticks(&self, rate_hz: f64) -> Result<()> {
        let ev = self.events();
        for i in 1..ev.len() {
            let k = tick_at(ev[i].t, rate_hz);
            if ev[..i].iter().any(|p| tick_at(p.t, rate_hz) == k && p.overlaps(&ev[i])) {
                return Err(ConfigError::at("event.t", i, ev[i].t, Reason::SameTick));
            }
        }
        Ok(())
    }

    /// The paper's trajectory with no perturbation.
    pub fn nominal() -> Self {
        Self { trajectory: Trajectory::paper(), events: [EMPTY_EVENT; MAX_EVENTS], len: 0 }
    }

    /// Table 2: R → 9 % R on [3 s, 8 s) and from 13 s on, both converters.
    pub fn load_steps() -> Self {
        Self::pulses(Quantity::R, 0.09)
    }

    /// Table 3: E → 65 % E on [3 s, 8 s) and from 13 s on, both converters.
    pub fn supply_steps() -> Self {
        Self::pulses(Quantity::E, 0.65)
    }

    fn pulses(q: Quantity, scale: f64) -> Self {
        let mut s = Self::nominal();
        s.events[0] = Event::new(3.0, q, scale, Converter::Both);
        s.events[1] = Event::new(8.0, q, 1.0, Converter::Both);
        s.events[2] = Event::new(13.0, q, scale, Converter::Both);
        s.len = 3;
        s
    }

    /// A built-in scenario by name, or an unknown-name error for `scenario` listing
    /// [`BUILTIN`].
    pub fn named(name: &str) -> Result<Self> {
        match crate::error::lookup("scenario", name, &BUILTIN)? {
            0 => Ok(Self::nominal()),
            1 => Ok(Self::load_steps()),
            _ => Ok(Self::supply_steps()),
        }
    }

    /// A built-in scenario by name (`nominal`, `load-steps`, `supply-steps`).
    pub fn builtin(name: &str) -> Option<Self> {
        match name {
            "nominal" => Some(Self::nominal()),
            "load-steps" => Some(Self::load_steps()),
            "supply-steps" => Some(Self::supply_steps()),
            _ => None,
        }
    }

    /// The events, sorted by time.
    pub fn events(&self) -> &[Event] {
        &self.events[..self.len.min(MAX_EVENTS)]
    }

    /// (R, E) factors in force at time `t` (offline helper; the stepper uses a [`Schedule`]).
    pub fn scales_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let mut r = [1.0; 2];
        let mut e = [1.0; 2];
        for ev in self.events().iter().filter(|ev| ev.t <= t) {
            apply(ev, &mut r, &mut e);
        }
        (r, e)
    }
}

fn apply(ev: &Event, r: &mut [f64; 2], e: &mut [f64; 2]) {
    let target = match ev.quantity {
        Quantity::R => r,
        Quantity::E => e,
    };
    for (x, on) in target.iter_mut().zip(ev.converter.sides()) {
        if on {
            *x = ev.scale;
        }
    }
}

/// The first tick k with k·dt ≥ t, tolerant to the rounding of t·rate (3.0·50 000 must be
/// tick 150 000, not 150 001).
pub fn tick_at(t: f64, rate_hz: f64) -> u64 {
    let x = t * rate_hz;
    let n = round(x);
    let k = if (x - n).abs() <= 1e-9 * n.abs().max(1.0) { n } else { ceil(x) };
    if k <= 0.0 {
        0
    } else if k >= u64::MAX as f64 {
        u64::MAX
    } else {
        k as u64
    }
}

/// A scenario's events compiled for one base rate: at most one change of the (R, E) factors per
/// tick, each holding the full state, so the stepper does constant work.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    tick: [u64; MAX_EVENTS],
    r: [[f64; 2]; MAX_EVENTS],
    e: [[f64; 2]; MAX_EVENTS],
    len: usize,
    next: usize,
}

impl Schedule {
    /// Groups the events by tick at `rate_hz`.
    pub fn new(scenario: &Scenario, rate_hz: f64) -> Self {
        let mut s = Self {
            tick: [0; MAX_EVENTS],
            r: [[1.0; 2]; MAX_EVENTS],
            e: [[1.0; 2]; MAX_EVENTS],
            len: 0,
            next: 0,
        };
        let (mut r, mut e) = ([1.0; 2], [1.0; 2]);
        for ev in scenario.events() {
            let k = tick_at(ev.t, rate_hz);
            apply(ev, &mut r, &mut e);
            // Same tick as the previous event: merge into one change. Slots are reached with
            // `get_mut` (a scenario holds at most MAX_EVENTS events, so they always exist): no
            // index check, hence no panic path, even in a constructor (firmware/src/bin/panic_free.rs).
            let slot = match s.len.checked_sub(1) {
                Some(prev) if s.tick.get(prev) == Some(&k) => prev,
                _ => s.len,
            };
            if let (Some(t), Some(rs), Some(es)) =
                (s.tick.get_mut(slot), s.r.get_mut(slot), s.e.get_mut(slot))
            {
                (*t, *rs, *es) = (k, r, e);
                s.len = slot + 1;
            }
        }
        s
    }

    /// Every R factor the schedule will apply (to size the fixed-work rediscretisation).
    pub fn r_scales(&self) -> impl Iterator<Item = f64> + '_ {
        self.r.iter().take(self.len).flatten().copied()
    }

    /// The change due at `tick`, if any; call once per tick with increasing ticks.
    #[inline]
    pub fn due(&mut self, tick: u64) -> Option<([f64; 2], [f64; 2])> {
        let i = self.next.min(MAX_EVENTS - 1);
        if self.next < self.len && self.tick[i] == tick {
            self.next += 1;
            Some((self.r[i], self.e[i]))
        } else {
            None
        }
    }

    /// Back to before the first event.
    pub fn rewind(&mut self) {
        self.next = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_round_exactly() {
        assert_eq!(tick_at(3.0, 50_000.0), 150_000);
        assert_eq!(tick_at(0.1, 30_000.0), 3_000);
        assert_eq!(tick_at(1.00001, 1_000.0), 1_001);
        assert_eq!(tick_at(0.0, 50_000.0), 0);
    }

    #[test]
    fn builtins_follow_tables_2_and_3() {
        let s = Scenario::builtin("load-steps").unwrap();
        assert_eq!(s.scales_at(2.999), ([1.0; 2], [1.0; 2]));
        assert_eq!(s.scales_at(3.0), ([0.09; 2], [1.0; 2]));
        assert_eq!(s.scales_at(8.0), ([1.0; 2], [1.0; 2]));
        assert_eq!(s.scales_at(16.0), ([0.09; 2], [1.0; 2]));
        let s = Scenario::builtin("supply-steps").unwrap();
        assert_eq!(s.scales_at(5.0), ([1.0; 2], [0.65; 2]));
        assert!(Scenario::builtin("nope").is_none());
        for name in BUILTIN {
            assert_eq!(Scenario::named(name), Ok(Scenario::builtin(name).unwrap()));
        }
        let e = Scenario::named("nope").unwrap_err();
        assert_eq!((e.param, e.reason), ("scenario", Reason::UnknownName { allowed: &BUILTIN }));
    }

    #[test]
    fn schedule_merges_same_tick_and_sorts() {
        let ev = [
            Event::new(2.0, Quantity::E, 0.5, Converter::Left),
            Event::new(1.0, Quantity::R, 0.5, Converter::Right),
            Event::new(1.0, Quantity::E, 0.8, Converter::Both),
        ];
        let s = Scenario::new(Trajectory::paper(), &ev).unwrap();
        assert_eq!(s.events()[0].t, 1.0);
        let mut sch = Schedule::new(&s, 1000.0);
        assert_eq!(sch.due(999), None);
        assert_eq!(sch.due(1000), Some(([0.5, 1.0], [0.8, 0.8])));
        assert_eq!(sch.due(2000), Some(([0.5, 1.0], [0.8, 0.5])));
        assert_eq!(sch.due(3000), None);
    }

    #[test]
    fn invalid_events() {
        let t = Trajectory::paper();
        let e = Scenario::new(t, &[Event::new(1.0, Quantity::R, 0.0, Converter::Both)]).unwrap_err();
        assert_eq!((e.param, e.index, e.reason), ("event.scale", Some(0), Reason::NotPositive));
        let e = Scenario::new(t, &[Event::new(-1.0, Quantity::E, 1.0, Converter::Both)]).unwrap_err();
        assert_eq!((e.param, e.reason), ("event.t", Reason::Negative));
        let e = Scenario::new(t, &[Event::new(f64::NAN, Quantity::E, 1.0, Converter::Both)]).unwrap_err();
        assert_eq!(e.reason, Reason::NotFinite);
        assert!(Scenario::new(t, &[Event::new(1.0, Quantity::E, 0.0, Converter::Both)]).is_ok());
        let e = Event::checked(-0.0 - 1e-300, Quantity::R, 0.5, Converter::Left).unwrap_err();
        assert_eq!((e.param, e.index, e.reason), ("event.t", None, Reason::Negative));
        assert_eq!(
            Event::checked(2.0, Quantity::E, 0.0, Converter::Left),
            Ok(Event::new(2.0, Quantity::E, 0.0, Converter::Left))
        );
    }

    #[test]
    fn events_on_one_tick_that_set_the_same_thing_are_rejected() {
        use Converter::{Both, Left, Right};
        use Quantity::{E, R};
        let t = Trajectory::paper();
        // The same time: rejected whatever the rate, naming the later event.
        let e =
            Scenario::new(t, &[Event::new(3.0, R, 0.5, Both), Event::new(3.0, R, 0.6, Left)]).unwrap_err();
        assert_eq!((e.param, e.index, e.value, e.reason), ("event.t", Some(1), 3.0, Reason::SameTick));
        // Other quantity or other side at the same time: fine.
        assert!(Scenario::new(t, &[Event::new(3.0, R, 0.5, Right), Event::new(3.0, R, 0.6, Left)]).is_ok());
        assert!(Scenario::new(t, &[Event::new(3.0, R, 0.5, Both), Event::new(3.0, E, 0.6, Both)]).is_ok());
        // 0.4 ms apart: both on tick 3000 at 1 kHz (the first tick with k·dt ≥ t), on two
        // ticks at 50 kHz. Named: the later one, index 1 in time order.
        let s = Scenario::new(t, &[Event::new(3.0, E, 0.5, Left), Event::new(2.9996, E, 0.6, Both)]).unwrap();
        let e = s.check_ticks(1_000.0).unwrap_err();
        assert_eq!((e.param, e.index, e.value, e.reason), ("event.t", Some(1), 3.0, Reason::SameTick));
        assert_eq!(s.check_ticks(50_000.0), Ok(()));
        assert_eq!(Scenario::load_steps().check_ticks(1.0), Ok(()));
    }

    #[test]
    fn names_need_a_visible_character() {
        assert_eq!(check_name("load-steps"), Ok(()));
        for bad in ["", " ", "\t\n"] {
            let e = check_name(bad).unwrap_err();
            assert_eq!((e.param, e.reason), ("name", Reason::Empty));
        }
    }
}
