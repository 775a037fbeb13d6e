//! Sine and cosine computed in single precision only, for the `f32` controller's step
//! (docs/model.md §10). `libm::sinf` and `libm::cosf` evaluate their kernels in double
//! precision, which a Cortex-M4F or M33 computes in software; these use nothing but `f32`
//! additions and multiplications (and one conversion to and from `i32`), which their FPUs do in
//! hardware.
//!
//! Method: k = nearest integer to x·2/π, r = x − k·π/2 with π/2 split in four parts (P1, P2 and
//! P3 have 11 significant bits, so their products with k are exact for |k| < 2¹³, i.e. for
//! |x| ≤ 8192 rad, and each subtraction cancels exactly where r is small), then
//! polynomial kernels on |r| ≤ 0.8 whose coefficients come from a Remez fit of the relative
//! error (`scripts/sincosf_coefficients.py`), and the quadrant k mod 4.
//!
//! Accuracy, against `f64` sine and cosine of the same `f32` argument, measured over every `f32`
//! with |x| ≤ 8192 (`cargo test --release -p ddwmr-core --lib math::single -- --ignored`): at
//! most 8.63·10⁻⁸ absolute and 2.34 units in the last place of the result (both bounds,
//! rounded up, are [`MAX_ABS_ERROR`] and [`MAX_ULPS`]; correctly rounded would be 0.5 ulp).
//! Beyond 8192 rad the reduction loses accuracy gradually (an `f32` heading there is itself only
//! resolved to 10⁻³ rad). Non-finite arguments give NaN.
//!
//! Sine and cosine are the only transcendental functions on the `f32` controller's step: it
//! takes no square root and no arctangent (docs/model.md §10), so none is provided here. The
//! firmware check (`scripts/soft_double_calls.py`) fails if the step ever reaches a software
//! double routine, e.g. through a `libm` `f32` function added later.

/// 2/π rounded to `f32`.
const FRAC_2_PI: f32 = 0.636_619_75;
// The constants are given by their bits (exactly the values the derivation produced; the
// decimal forms are shown for reading).

/// π/2 = P1 + P2 + P3 + P4 + 8·10⁻²⁰ (P1, P2, P3: 11 significant bits; P4 rounded to 24).
const P1: f32 = f32::from_bits(0x3fc9_0000); // 1.5703125
const P2: f32 = f32::from_bits(0x39fd_a000); // 4.8375130e-4
const P3: f32 = f32::from_bits(0x33a2_2000); // 7.5495336e-8
const P4: f32 = f32::from_bits(0x2c34_611a); // 2.5633441e-12

/// sin r ≈ r + r³·(S1 + S2·r² + S3·r⁴) on |r| ≤ 0.8 (`scripts/sincosf_coefficients.py`).
const S1: f32 = f32::from_bits(0xbe2a_aaa2); // −0.16666654
const S2: f32 = f32::from_bits(0x3c08_8352); // 0.0083320905
const S3: f32 = f32::from_bits(0xb94c_86fb); // −1.9505240e-4
/// cos r ≈ 1 − (r²/2 − r⁴·(C1 + C2·r² + C3·r⁴)) on |r| ≤ 0.8.
const C1: f32 = f32::from_bits(0x3d2a_aaa7); // 0.041666653
const C2: f32 = f32::from_bits(0xbab6_06ec); // −0.0013887561
const C3: f32 = f32::from_bits(0x37cd_1ca8); // 2.4451248e-5

/// Largest absolute error of [`sin_cos`] over |x| ≤ 8192 (measured: 8.63·10⁻⁸).
pub const MAX_ABS_ERROR: f32 = 9.0e-8;
/// Largest error of [`sin_cos`] in units of the `f32` spacing at the exact result, over
/// |x| ≤ 8192 (measured: 2.34).
pub const MAX_ULPS: f32 = 2.5;

/// (sin r, cos r) for |r| ≤ 0.8.
#[inline(always)]
fn kernels(r: f32) -> (f32, f32) {
    let t = r * r;
    let s = r + (r * t) * (S1 + t * (S2 + t * S3));
    let c = 1.0 - (0.5 * t - (t * t) * (C1 + t * (C2 + t * C3)));
    (s, c)
}

/// (sin x, cos x), x in rad, in single precision.
#[inline]
pub fn sin_cos(x: f32) -> (f32, f32) {
    let q = x * FRAC_2_PI;
    // Nearest integer (half away from zero); `as` saturates and maps NaN to 0, so a
    // non-finite x gives r = NaN and NaN results, never a panic.
    let k = (q + if q < 0.0 { -0.5 } else { 0.5 }) as i32;
    let kf = k as f32;
    let r = (((x - kf * P1) - kf * P2) - kf * P3) - kf * P4;
    let (s, c) = kernels(r);
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// sin x, x in rad, in single precision (the sine of [`sin_cos`]).
#[inline]
pub fn sin(x: f32) -> f32 {
    sin_cos(x).0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Error of `got` against the exact `want`: (absolute, in units of the f32 spacing at want).
    fn error(got: f32, want: f64) -> (f64, f64) {
        let abs = (f64::from(got) - want).abs();
        let w = want.abs() as f32;
        // The spacing of f32 values at |want| (the gap to the next one up, as numpy's spacing).
        let spacing = f64::from(f32::from_bits(w.to_bits() + 1) - w);
        (abs, abs / spacing)
    }

    /// Largest errors of sin and cos over the f32 values `xs`: (abs, ulps).
    fn worst(xs: impl Iterator<Item = f32>) -> (f64, f64) {
        let (mut abs, mut ulps) = (0.0f64, 0.0f64);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (ws, wc) = libm::sincos(f64::from(x));
            for (g, w) in [(s, ws), (c, wc)] {
                let (a, u) = error(g, w);
                abs = abs.max(a);
                ulps = ulps.max(u);
            }
        }
        (abs, ulps)
    }

    /// Every `step`-th f32 from 0 up to `hi`, and their negatives.
    fn sampled(hi: f32, step: u32) -> impl Iterator<Item = f32> {
        (0..=hi.to_bits()).step_by(step as usize).map(f32::from_bits).flat_map(|x| [x, -x])
    }

    #[test]
    fn constants_are_the_documented_splits() {
        // P1, P2 and P3 carry 11 significant bits (the low 13 of the 24-bit significand are
        // zero), which keeps their products with k exact for |k| < 2^13.
        for p in [P1, P2, P3] {
            assert_eq!(p.to_bits() & 0x1fff, 0, "{p:e}");
        }
        let sum = f64::from(P1) + f64::from(P2) + f64::from(P3) + f64::from(P4);
        assert!((sum - core::f64::consts::FRAC_PI_2).abs() < 4e-16, "{sum}");
        assert_eq!(FRAC_2_PI, core::f64::consts::FRAC_2_PI as f32);
    }

    #[test]
    fn hand_values_and_quadrants() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0), (0.0, 1.0));
        let q = core::f32::consts::FRAC_PI_2;
        for (x, (s, c)) in
            [(q, (1.0, 0.0)), (2.0 * q, (0.0, -1.0)), (3.0 * q, (-1.0, 0.0)), (-q, (-1.0, 0.0))]
        {
            let (gs, gc) = sin_cos(x);
            assert!((gs - s).abs() < 2e-7 && (gc - c).abs() < 2e-7, "{x}: {gs} {gc}");
        }
        let (s, c) = sin_cos(0.5);
        assert!((f64::from(s) - 0.479_425_538_604_203).abs() < 3e-8);
        assert!((f64::from(c) - 0.877_582_561_890_372_8).abs() < 6e-8);
        assert_eq!(sin(1.25), sin_cos(1.25).0);
        assert!(sin_cos(f32::NAN).0.is_nan() && sin_cos(f32::INFINITY).1.is_nan());
    }

    #[test]
    fn within_the_documented_error_on_a_sample_of_every_range() {
        // The kernels' range alone (|x| ≤ π/4: no reduction), the paper's headings
        // (|x| ≤ 5 rad), and the whole documented range, each sampled densely.
        for (hi, step) in [(0.8f32, 211), (5.0, 401), (8192.0, 1009)] {
            let (abs, ulps) = worst(sampled(hi, step));
            assert!(abs <= f64::from(MAX_ABS_ERROR), "|x| <= {hi}: abs {abs:e}");
            assert!(ulps <= f64::from(MAX_ULPS), "|x| <= {hi}: {ulps} ulps");
        }
        // Near the multiples of π/2, where the reduction cancels most: 64 neighbours each.
        let near = (1..5215).flat_map(|k| {
            let x = (f64::from(k) * core::f64::consts::FRAC_PI_2) as f32;
            (0..64u32).map(move |d| f32::from_bits(x.to_bits() - 32 + d))
        });
        let (abs, ulps) = worst(near);
        assert!(abs <= f64::from(MAX_ABS_ERROR) && ulps <= f64::from(MAX_ULPS), "{abs:e} {ulps}");
    }

    #[test]
    #[ignore = "exhaustive: every f32 with |x| <= 8192 (about 2.3e9 arguments, minutes)"]
    fn exhaustive_over_the_documented_range() {
        let (abs, ulps) = worst(sampled(8192.0, 1));
        std::println!("sin_cos over every f32 with |x| <= 8192: max abs error {abs:e}, max {ulps} ulps");
        assert!(abs <= f64::from(MAX_ABS_ERROR) && ulps <= f64::from(MAX_ULPS));
    }
}
