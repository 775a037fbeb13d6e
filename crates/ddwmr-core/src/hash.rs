//! A 64-bit fingerprint of a record stream, for bit-for-bit comparisons across builds, targets
//! and languages: the same function runs on the host, in the Python wheel and on a
//! microcontroller, so equal hashes mean every field of every tick had the same bits.
//!
//! FNV-1a over 64-bit words: h ← (h ⊕ w)·P with P = 0x100000001b3. Each step is a bijection of
//! h for a given word, so a stream that differs from another in a single word always hashes
//! differently; several differences cancel only by chance (about 2⁻⁶⁴).

use crate::control::Measurement;
use crate::sim::Record;

/// FNV-1a offset basis.
const BASIS: u64 = 0xcbf2_9ce4_8422_2325;
/// FNV-1a prime.
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// Streaming fingerprint of [`Record`]s (every field, in declaration order).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordHash {
    h: u64,
}

impl Default for RecordHash {
    fn default() -> Self {
        Self::new()
    }
}

impl RecordHash {
    /// The fingerprint of an empty stream.
    pub const fn new() -> Self {
        Self { h: BASIS }
    }

    /// Continues a fingerprint from the value [`finish`](Self::finish) returned (FNV-1a's whole
    /// state is that value): for callers that keep it as a plain integer, e.g. across the C API.
    pub const fn resume(h: u64) -> Self {
        Self { h }
    }

    /// Mixes in one 64-bit word.
    #[inline]
    pub fn word(&mut self, w: u64) {
        self.h = (self.h ^ w).wrapping_mul(PRIME);
    }

    /// Mixes in the bits of a float (so −0.0 ≠ 0.0 and NaN payloads count).
    #[inline]
    pub fn float(&mut self, x: f64) {
        self.word(x.to_bits());
    }

    /// Mixes in the closed loop's fields of `r`, in this order: tick, t, pose, pose_ref, e, ω,
    /// ω*, v, ϑ, i, i_a, u, low, then saturation and fault in one word; then, only when the
    /// measurement chain is on (`r.measured` is `Some`), what the controller saw
    /// ([`push_measured`](Self::push_measured)). With ideal sensors the stream is the one the
    /// golden fingerprints of the paper's runs were taken on, unchanged.
    pub fn push(&mut self, r: &Record) {
        self.word(r.tick);
        self.float(r.t);
        for p in [r.pose, r.pose_ref] {
            for x in [p.x, p.y, p.phi] {
                self.float(x);
            }
        }
        for x in r.e {
            self.float(x);
        }
        for pair in [r.omega, r.omega_ref, r.v, r.v_ref, r.i, r.ia, r.u, r.low] {
            for x in pair {
                self.float(x);
            }
        }
        self.word(u64::from(r.saturation) | u64::from(r.fault) << 8);
        if let Some(m) = &r.measured {
            self.push_measured(m);
        }
    }

    /// Mixes in a measurement: pose (x, y, φ), ω, v, i (what [`push`](Self::push) adds for a
    /// record with the chain on; the C API's `ddwmr_hash_push_measured`).
    pub fn push_measured(&mut self, m: &Measurement) {
        for x in [m.pose.x, m.pose.y, m.pose.phi] {
            self.float(x);
        }
        for pair in [m.omega, m.v, m.i] {
            for x in pair {
                self.float(x);
            }
        }
    }

    /// The fingerprint so far.
    pub const fn finish(&self) -> u64 {
        self.h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values_and_sensitivity() {
        // FNV-1a of no words is the basis; of the single word 0 it is basis·P mod 2⁶⁴.
        assert_eq!(RecordHash::new().finish(), 0xcbf2_9ce4_8422_2325);
        let mut h = RecordHash::new();
        h.word(0);
        assert_eq!(h.finish(), 0xcbf2_9ce4_8422_2325u64.wrapping_mul(0x100_0000_01b3));
        // One bit of one field changes the fingerprint, whichever field it is.
        let base = Record { tick: 7, t: 1.5, u: [1.0, 0.0], ..Record::default() };
        let of = |r: &Record| {
            let mut h = RecordHash::new();
            h.push(r);
            h.finish()
        };
        let mut seen = [of(&base); 5];
        seen[1] = of(&Record { fault: true, ..base });
        seen[2] = of(&Record { saturation: 1, ..base });
        seen[3] = of(&Record { low: [0.0, f64::from_bits(1)], ..base });
        seen[4] = of(&Record { v_ref: [-0.0, 0.0], ..base });
        for a in 0..5 {
            for b in a + 1..5 {
                assert_ne!(seen[a], seen[b], "{a} vs {b}");
            }
        }
        // What the controller saw counts when it is there, and is the measurement's own words.
        let m = Measurement { v: [1.0, 2.0], ..Measurement::default() };
        let with = Record { measured: Some(m), ..base };
        assert_ne!(of(&with), of(&base));
        let mut h = RecordHash::new();
        h.push(&base);
        h.push_measured(&m);
        assert_eq!(h.finish(), of(&with));
        // Resuming from a finished value continues the same stream.
        let mut whole = RecordHash::new();
        whole.push(&base);
        whole.push(&Record { tick: 8, ..base });
        let mut first = RecordHash::new();
        first.push(&base);
        let mut resumed = RecordHash::resume(first.finish());
        resumed.push(&Record { tick: 8, ..base });
        assert_eq!(resumed, whole);
    }
}
