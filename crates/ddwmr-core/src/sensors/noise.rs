//! White Gaussian measurement noise from a seeded, deterministic generator.
//!
//! The uniform bits come from `rand_xoshiro`'s Xoshiro256++ (seeded from one `u64` through
//! SplitMix64, as that crate does it), a well-tested generator whose state is four words and
//! whose step is a handful of shifts and adds. They become standard normal samples by the
//! Box–Muller transform, two per pair of words: z₀ = ρ·cos 2πu₂, z₁ = ρ·sin 2πu₂ with
//! ρ = √(−2 ln u₁). The transform is fixed work (one logarithm, one square root, one sine and
//! cosine), which is why it is used instead of a ziggurat sampler (`rand_distr`'s
//! `StandardNormal`): the ziggurat rejects about 1 % of its draws and loops until it accepts,
//! a data-dependent loop the step may not contain.
//!
//! u₁ ∈ (0, 1] and u₂ ∈ [0, 1) take the top 53 bits of a word, so ρ ≤ √(106·ln 2) ≈ 8.6: the
//! tails are cut beyond 8.6 σ (probability below 10⁻¹⁷).

use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::math::{ln, sin_cos, sqrt};

/// 2⁻⁵³: one unit in the last place of a double in [0.5, 1).
const TWO_M53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// A stream of independent standard normal samples, reproducible from its seed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Gaussian {
    rng: Xoshiro256PlusPlus,
}

impl Gaussian {
    /// The stream of `seed` (the same seed gives the same samples on every run).
    pub fn new(seed: u64) -> Self {
        Self { rng: Xoshiro256PlusPlus::seed_from_u64(seed) }
    }

    /// The next two samples (mean 0, variance 1, independent).
    #[inline]
    pub fn pair(&mut self) -> [f64; 2] {
        let (a, b) = (self.rng.next_u64(), self.rng.next_u64());
        let u1 = ((a >> 11) + 1) as f64 * TWO_M53;
        let u2 = (b >> 11) as f64 * TWO_M53;
        let rho = sqrt(-2.0 * ln(u1));
        let (s, c) = sin_cos(core::f64::consts::TAU * u2);
        [rho * c, rho * s]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_other_seed_other_stream() {
        let (mut a, mut b, mut c) = (Gaussian::new(7), Gaussian::new(7), Gaussian::new(8));
        let mut differ = 0;
        for _ in 0..1000 {
            let (x, y, z) = (a.pair(), b.pair(), c.pair());
            assert_eq!(x, y);
            differ += usize::from(x != z);
        }
        assert_eq!(differ, 1000);
    }

    #[test]
    fn moments_of_a_long_stream() {
        // 2·10⁵ samples: the sample mean's standard error is 1/√n ≈ 0.0022, the variance's
        // √(2/n) ≈ 0.0032; the bounds are 5 standard errors. The fourth moment (3 for a
        // normal; its standard error √(96/n) ≈ 0.022) tells a Gaussian from a uniform or a sum.
        let mut g = Gaussian::new(12_345);
        let n = 200_000usize;
        let (mut s1, mut s2, mut s4, mut max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..n / 2 {
            for z in g.pair() {
                s1 += z;
                s2 += z * z;
                s4 += z * z * z * z;
                max = max.max(z.abs());
            }
        }
        let nf = n as f64;
        let (mean, var, m4) = (s1 / nf, s2 / nf, s4 / nf);
        assert!(mean.abs() < 5.0 * (1.0 / nf).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "variance {var}");
        assert!((m4 - 3.0).abs() < 5.0 * (96.0 / nf).sqrt(), "fourth moment {m4}");
        assert!(max > 3.5 && max < 8.6, "largest |z| {max}");
    }
}
