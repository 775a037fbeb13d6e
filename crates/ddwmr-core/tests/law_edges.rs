//! Hand values at the edges of the laws' public functions that the unit tests next to them leave
//! open (found by mutation testing, docs/mutants.md): the exact band edges of the switching law,
//! the sigma-delta modulator's state, the tolerance and range of rate groups given in Hz.

use ddwmr_core::control::average::SigmaDelta;
use ddwmr_core::control::switched::switch;

#[test]
fn switching_law_holds_on_both_edges_of_a_hysteresis_band() {
    // u = 0 for s ≥ h, u = 1 for s < −h, the last state in between: s = −h is inside the band
    // (held, whatever the last state), s = h is not (u = 0).
    for prev in [0.0, 1.0] {
        assert_eq!(switch(-0.1, 0.1, prev), prev, "s = -h holds {prev}");
        assert_eq!(switch(0.1, 0.1, prev), 0.0, "s = h opens");
        assert_eq!(switch(-0.1000001, 0.1, prev), 1.0, "s < -h closes");
    }
}

#[test]
fn sigma_delta_state_is_the_accumulator() {
    // Values exact in binary: acc = 0.125; d = 0.25 gives s = 0.375 → u = 0, acc = 0.375; then
    // s = 0.625 → u = 1, acc = −0.375; then s = −0.125 → u = 0, acc = −0.125.
    let mut m = SigmaDelta::with_state(0.125);
    assert_eq!(m.state(), 0.125);
    assert_eq!(m.step(0.25), 0.0);
    assert_eq!(m.state(), 0.375);
    assert_eq!(m.step(0.25), 1.0);
    assert_eq!(m.state(), -0.375);
    assert_eq!(m.step(0.25), 0.0);
    assert_eq!(m.state(), -0.125);
    // A modulator rebuilt from a state continues as the original would.
    let mut copy = SigmaDelta::with_state(m.state());
    for d in [0.7, 0.05, 1.0, 0.0, 0.5, 0.33] {
        assert_eq!(copy.step(d), m.step(d));
        assert_eq!(copy.state(), m.state());
    }
    assert_eq!(SigmaDelta::<f64>::default().state(), 0.0);
}

#[test]
fn rate_groups_from_hz_edges() {
    use ddwmr_core::{RateGroups, Reason};
    // A level rate within the relative tolerance (1e-9 of the quotient) of a divisor is that
    // divisor: 50 kHz / (1 kHz·(1 − 5e-10)) = 50·(1 + 5e-10) to rounding, off by 2.5e-8 < 5e-8.
    let g = RateGroups::from_hz(50_000.0, [1_000.0 * (1.0 - 5e-10), 50_000.0, 50_000.0]).unwrap();
    assert_eq!(g.divisor, [50, 1, 1]);
    // Twice as far off (1e-7 against 5e-8) it is not.
    let e = RateGroups::from_hz(50_000.0, [1_000.0 * (1.0 - 2e-9), 50_000.0, 50_000.0]).unwrap_err();
    assert_eq!((e.param, e.reason), ("rates.high_hz", Reason::NotDivisor));
    // The largest divisor a u32 holds is accepted, one more is not.
    let max = f64::from(u32::MAX);
    let g = RateGroups::from_hz(max, [1.0, 1.0, max]).unwrap();
    assert_eq!(g.divisor, [u32::MAX, u32::MAX, 1]);
    let e = RateGroups::from_hz(max + 1.0, [1.0, max + 1.0, max + 1.0]).unwrap_err();
    assert_eq!((e.param, e.reason), ("rates.high_hz", Reason::NotDivisor));
}
