//! White Gaussian measurement noise from a seeded, deterministic generator, with fixed work per
//! sample.
//!
//! The uniform bits come from `rand_xoshiro`'s Xoshiro256++ (seeded from one `u64` through
//! SplitMix64, as that crate does it), a well-tested generator whose state is four words and
//! whose step is a handful of shifts and adds. They become standard normal samples by the
//! Box–Muller transform, two per pair of uniforms u₁ ∈ (0, 1], u₂ ∈ [0, 1):
//!
//! ```text
//! z₀ = ρ·cos 2πu₂,  z₁ = ρ·sin 2πu₂,  ρ = √(−2 ln u₁),
//! ```
//!
//! which is exact in distribution. It is fixed work, which is why it is used instead of a
//! ziggurat sampler (`rand_distr`'s `StandardNormal`): the ziggurat rejects about 1 % of its
//! draws and loops until it accepts, a data-dependent loop the step may not contain.
//!
//! **Cost.** The transform's logarithm and sine/cosine are not libm's (about 250 instructions
//! for a pair, most of the measurement chain's cost): their arguments are known to lie on a
//! fixed grid in (0, 1], so a 256-cell table ([`noise_tables`](super::noise_tables), correctly
//! rounded) plus a short series does each to within about one unit in the last place, in
//! straight-line code:
//! - ln u₁ = e·ln 2 + ln c + 2·atanh((m − c)/(m + c)), u₁ = 2^e·m with m ∈ [√2/2, √2) and c the
//!   table point of m's cell (|(m − c)/(m + c)| < 2⁻⁸: the atanh series to s⁷ leaves < 10⁻¹⁹).
//!   The cell just below 1 has c = 1 exactly, so ln u₁ keeps its relative accuracy as u₁ → 1.
//! - sin and cos of 2πu₂ = 2πi/256 + δ: the table's (sin, cos) rotated by δ < 2π/256 (series
//!   to δ⁷ and δ⁶: < 10⁻¹⁷).
//!
//! **Draws and tails.** Four samples (two pairs) take three 64-bit words: u₁ of each pair from
//! the top 53 bits of its own word (u₁ = (k + 1)·2⁻⁵³), the two angles from the halves of the
//! third (32 bits each: a resolution of 1.5·10⁻⁹ rad, far below any effect). So ρ ≤ √(106 ln 2)
//! ≈ 8.57: the tails are exact out to 8.57 σ and cut beyond (probability 1.0·10⁻¹⁷).

use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::noise_tables::{LOG_CELLS, SIN_COS};
use crate::math::sqrt;
use crate::wheels::PerWheel;

/// ln 2, rounded.
const LN2: f64 = core::f64::consts::LN_2;
/// Mantissa bits of a double.
const FRAC: u64 = (1 << 52) - 1;
/// The mantissa bits of the first double ≥ √2 in [1, 2): m ≥ √2 ⇔ frac ≥ this.
const SQRT2_FRAC: u64 = 0x6_a09e_667f_3bcd;
/// 2π/2³²: one step of a 32-bit angle, rad.
const ANGLE_STEP: f64 = core::f64::consts::TAU / 4_294_967_296.0;

/// A stream of independent standard normal samples, reproducible from its seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gaussian {
    rng: Xoshiro256PlusPlus,
}

impl Gaussian {
    /// The stream of `seed` (the same seed gives the same samples on every run and target).
    pub fn new(seed: u64) -> Self {
        Self { rng: Xoshiro256PlusPlus::seed_from_u64(seed) }
    }

    /// The next four samples (mean 0, variance 1, independent): two Box–Muller pairs from three
    /// words of the generator, `[z₀, z₁]` of the first pair then of the second.
    #[inline]
    pub fn quad(&mut self) -> [f64; 4] {
        let (a, b, c) = (self.rng.next_u64(), self.rng.next_u64(), self.rng.next_u64());
        let (p, q) = box_muller([a, b], [(c >> 32) as u32, c as u32]);
        [p.0[0], q.0[0], p.0[1], q.0[1]]
    }
}

/// Both pairs at once, lane j from the radius word `r[j]` and the angle word `w[j]`: returns
/// (z₀ of each pair, z₁ of each pair).
#[inline(always)]
fn box_muller(r: [u64; 2], w: [u32; 2]) -> (PerWheel, PerWheel) {
    let rho = radius(r);
    let (sin, cos) = sin_cos(w);
    (rho * cos, rho * sin)
}

/// ρ = √(−2 ln u₁) of u₁ = (⌊r/2¹¹⌋ + 1)·2⁻⁵³ ∈ (0, 1], per lane.
#[inline(always)]
fn radius(r: [u64; 2]) -> PerWheel {
    let mut e = PerWheel::default();
    let mut m = PerWheel::default();
    let mut c = PerWheel::default();
    let mut lnc = PerWheel::default();
    for j in 0..2 {
        // 1 ≤ k ≤ 2⁵³: exact as a double (through i64: one conversion instruction).
        let k = ((r[j] >> 11) + 1) as i64 as f64;
        let bits = k.to_bits();
        let frac = bits & FRAC;
        // m ∈ [1, √2) as it is, m ∈ [√2, 2) halved (one more in the exponent).
        let hi = u64::from(frac >= SQRT2_FRAC);
        m.0[j] = f64::from_bits(frac | ((1023 - hi) << 52));
        // u₁ = k·2⁻⁵³ = 2^e·m with e = (exponent of k) + hi − 53 ∈ [−53, 0].
        e.0[j] = ((bits >> 52) as i64 - 1023 + hi as i64 - 53) as f64;
        let (cj, lj) = LOG_CELLS[((frac >> 45) | (hi << 7)) as usize & 255];
        (c.0[j], lnc.0[j]) = (cj, lj);
    }
    // ln(m/c) = 2·atanh(s), s = (m − c)/(m + c); m − c is exact (Sterbenz).
    let s = (m - c).zip(m + c, |a, b| a / b);
    let s2 = s * s;
    let two = PerWheel::splat(2.0);
    let series = s
        * (two
            + s2 * (PerWheel::splat(2.0 / 3.0)
                + s2 * (PerWheel::splat(0.4) + s2 * PerWheel::splat(2.0 / 7.0))));
    let ln_u1 = (e * PerWheel::splat(LN2) + lnc) + series;
    (ln_u1 * PerWheel::splat(-2.0)).map(sqrt)
}

/// (sin, cos) of 2π·w/2³², per lane.
#[inline(always)]
fn sin_cos(w: [u32; 2]) -> (PerWheel, PerWheel) {
    let mut d = PerWheel::default();
    let mut st = PerWheel::default();
    let mut ct = PerWheel::default();
    for j in 0..2 {
        let (s, c) = SIN_COS[(w[j] >> 24) as usize & 255];
        (st.0[j], ct.0[j]) = (s, c);
        d.0[j] = f64::from(w[j] & 0x00ff_ffff) * ANGLE_STEP;
    }
    // δ < 2π/256 ≈ 0.0245: sin δ to δ⁷ (next term δ⁹/9! < 10⁻¹⁹ of δ), cos δ to δ⁶ (δ⁸/8! < 10⁻¹⁷).
    let one = PerWheel::splat(1.0);
    let d2 = d * d;
    let sd = d
        * (one
            - d2 * PerWheel::splat(1.0 / 6.0)
                * (one - d2 * PerWheel::splat(1.0 / 20.0) * (one - d2 * PerWheel::splat(1.0 / 42.0))));
    let cd = one
        - d2 * PerWheel::splat(0.5)
            * (one - d2 * PerWheel::splat(1.0 / 12.0) * (one - d2 * PerWheel::splat(1.0 / 30.0)));
    (st * cd + ct * sd, ct * cd - st * sd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::format;
    use std::vec::Vec;

    /// The same transform with libm's logarithm, sine and cosine.
    fn reference(r: u64, w: u32) -> (f64, f64) {
        let u1 = ((r >> 11) + 1) as f64 / 9_007_199_254_740_992.0;
        let rho = libm::sqrt(-2.0 * libm::log(u1));
        let (s, c) = libm::sincos(core::f64::consts::TAU * f64::from(w) / 4_294_967_296.0);
        (rho * c, rho * s)
    }

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    #[test]
    fn tables_are_libm_s_values_to_one_ulp() {
        // 2π to 2 × 53 bits, and the argument 2π·i/256 as a + da with a the double nearest it
        // (the rounding of the product recovered with a fused multiply-add): libm's sin and cos
        // of a, moved by da to first order, are the reference.
        const TAU_LO: f64 = 2.449_293_598_294_706_4e-16;
        for (i, &(s, c)) in SIN_COS.iter().enumerate() {
            let q = i as f64 / 256.0;
            let a = core::f64::consts::TAU * q;
            let da = core::f64::consts::TAU.mul_add(q, -a) + TAU_LO * q;
            let (ls, lc) = libm::sincos(a);
            let (rs, rc) = (ls + lc * da, lc - ls * da);
            let near = |x: f64, r: f64| x == r || ulps(x, r) <= 1.0 || (x == 0.0 && r.abs() < 1e-30);
            assert!(near(s, rs) && near(c, rc), "sin/cos cell {i}: ({s}, {c}) vs ({rs}, {rc})");
        }
        for (i, &(c, lnc)) in LOG_CELLS.iter().enumerate() {
            assert!(ulps(lnc, libm::log(c)) <= 1.0 || (c == 1.0 && lnc == 0.0), "ln cell {i}: {c} {lnc}");
        }
        // The cells the bits pick contain their m: left ends above 1, right ends below.
        for k in [
            1.0f64,
            1.414,
            core::f64::consts::SQRT_2,
            core::f64::consts::SQRT_2.next_down(),
            1.5,
            1.99999,
            2.0f64.sqrt() * 0.999_999_9,
        ] {
            let m_in = if k >= 2.0f64.sqrt() { k / 2.0 } else { k };
            let bits = k.to_bits() & FRAC;
            let hi = u64::from(bits >= SQRT2_FRAC);
            let (c, _) = LOG_CELLS[((bits >> 45) | (hi << 7)) as usize];
            assert!((m_in - c).abs() <= 1.0 / 128.0 && (m_in >= c) == (hi == 0), "{k}: m {m_in}, c {c}");
        }
    }

    #[test]
    fn the_transform_is_libm_s_box_muller_to_a_few_ulps() {
        // Words from the generator itself, and the extremes of u₁ (its smallest, its largest: 1,
        // just below 1, both sides of √2 and of powers of two) and of the angle.
        let mut g = Xoshiro256PlusPlus::seed_from_u64(99);
        let mut words: Vec<(u64, u32)> = (0..200_000).map(|_| (g.next_u64(), g.next_u64() as u32)).collect();
        for r in [
            0u64,
            1 << 11,
            u64::MAX,
            u64::MAX - (1 << 11),
            (1u64 << 63) - 1,
            1 << 63,
            0x6a09_e667_f3bc_d000 << 1,
        ] {
            for w in [0u32, 1, 0x00ff_ffff, 0x0100_0000, 0x4000_0000, 0x8000_0000, u32::MAX] {
                words.push((r, w));
            }
        }
        let mut worst = 0.0f64;
        for (k, pair) in words.chunks(2).enumerate() {
            let [(r0, w0), (r1, w1)] = [pair[0], pair[pair.len() - 1]];
            let (z0, z1) = box_muller([r0, r1], [w0, w1]);
            for (j, (r, w)) in [(r0, w0), (r1, w1)].into_iter().enumerate() {
                let (a, b) = reference(r, w);
                // Relative to ρ (a sample's scale): 4 ulps covers both sides' rounding.
                let scale = a.hypot(b).max(f64::MIN_POSITIVE);
                let err = ((z0.0[j] - a).abs().max((z1.0[j] - b).abs())) / (f64::EPSILON * scale);
                worst = worst.max(err);
                assert!(err <= 4.0, "pair {k} lane {j}: ({}, {}) vs ({a}, {b})", z0.0[j], z1.0[j]);
            }
        }
        assert!(worst > 0.0, "the reference is a different computation");
        // u₁ = 1 gives ρ = 0; the smallest u₁ the largest radius.
        assert_eq!(radius([u64::MAX, u64::MAX]).0[0], 0.0);
        let top = radius([0, 0]).0[0];
        assert!((top - (106.0 * LN2).sqrt()).abs() < 1e-14, "{top}");
    }

    #[test]
    fn same_seed_same_stream_other_seed_other_stream() {
        let (mut a, mut b, mut c) = (Gaussian::new(7), Gaussian::new(7), Gaussian::new(8));
        let mut differ = 0;
        for _ in 0..1000 {
            let (x, y, z) = (a.quad(), b.quad(), c.quad());
            assert_eq!(x, y);
            differ += usize::from(x != z);
        }
        assert_eq!(differ, 1000);
    }

    #[test]
    fn moments_of_a_long_stream() {
        // 4·10⁵ samples: the sample mean's standard error is 1/√n ≈ 0.0016, the variance's
        // √(2/n) ≈ 0.0022; the bounds are 5 standard errors. The fourth moment (3 for a normal;
        // its standard error √(96/n) ≈ 0.015) tells a Gaussian from a uniform or a sum. Each of
        // the four positions of a quad is checked on its own too, and the correlation of the two
        // samples of a pair (0 for Box–Muller).
        let mut g = Gaussian::new(12_345);
        let n = 100_000usize;
        let mut s = [[0.0f64; 4]; 4]; // [position][moment 1, 2, 4, |z| max]
        let mut cross = 0.0;
        let mut tail = 0usize;
        for _ in 0..n {
            let q = g.quad();
            for (p, z) in q.into_iter().enumerate() {
                s[p][0] += z;
                s[p][1] += z * z;
                s[p][2] += z * z * z * z;
                s[p][3] = s[p][3].max(z.abs());
                tail += usize::from(z.abs() > 3.0);
            }
            cross += q[0] * q[1] + q[2] * q[3];
        }
        let nf = n as f64;
        let check = |sum: [f64; 3], count: f64, what: &str| {
            let (mean, var, m4) = (sum[0] / count, sum[1] / count, sum[2] / count);
            assert!(mean.abs() < 5.0 * (1.0 / count).sqrt(), "{what}: mean {mean}");
            assert!((var - 1.0).abs() < 5.0 * (2.0 / count).sqrt(), "{what}: variance {var}");
            assert!((m4 - 3.0).abs() < 5.0 * (96.0 / count).sqrt(), "{what}: fourth moment {m4}");
        };
        for (p, m) in s.iter().enumerate() {
            check([m[0], m[1], m[2]], nf, &format!("position {p}"));
            assert!(m[3] > 3.5 && m[3] < 8.6, "position {p}: largest |z| {}", m[3]);
        }
        let all = [0, 1, 2].map(|k| s.iter().map(|m| m[k]).sum::<f64>());
        check(all, 4.0 * nf, "all");
        let rho = cross / (2.0 * nf);
        assert!(rho.abs() < 5.0 / (2.0 * nf).sqrt(), "within-pair correlation {rho}");
        // P(|z| > 3) = 0.0026998: 4·10⁵ samples, standard error √(p/n) ≈ 8.2·10⁻⁵.
        let p3 = tail as f64 / (4.0 * nf);
        assert!((p3 - 0.002_699_8).abs() < 5.0 * (0.002_699_8 / (4.0 * nf)).sqrt(), "P(|z| > 3) = {p3}");
    }
}
