//! Matrix exponential with a fixed amount of work: scaling by 2^−s, a Taylor polynomial of fixed
//! degree, s squarings. s is chosen when the configuration is known (construction, or from the
//! float exponent of the norm: no loop over data), so a rediscretisation inside the step costs the
//! same every time. nalgebra's `exp` is not used because its Padé path solves with an LU that can
//! fail and picks its degree from the data.

use nalgebra::SMatrix;

/// Degree of the Taylor polynomial. With ‖X‖₁ ≤ ½ after scaling the remainder is below
/// ½¹⁹/19! ≈ 1.6·10⁻²³, far under double precision.
pub const TAYLOR_DEGREE: u32 = 18;

/// The largest number of squarings ever used (‖M·dt‖₁ up to 2⁶²).
pub const MAX_SQUARINGS: u32 = 64;

/// 2⁶³: every ‖M‖₁ below it is brought down to ½ by at most [`MAX_SQUARINGS`] squarings; at or
/// beyond it the exponential cannot be computed accurately with the fixed work, and a
/// configuration whose matrices need it is rejected ([`in_range`]).
pub const NORM_LIMIT: f64 = 9_223_372_036_854_775_808.0;

/// Whether [`expm`] with [`squarings_for`]`(norm)` squarings is accurate for a matrix of 1-norm
/// `norm` (below [`NORM_LIMIT`]; NaN is not).
pub fn in_range(norm: f64) -> bool {
    norm < NORM_LIMIT
}

/// Induced 1-norm (largest absolute column sum).
pub fn norm1<const N: usize>(m: &SMatrix<f64, N, N>) -> f64 {
    let mut best = 0.0_f64;
    for c in 0..N {
        let mut s = 0.0;
        for r in 0..N {
            s += m[(r, c)].abs();
        }
        best = best.max(s);
    }
    best
}

/// Smallest s with ‖M‖₁·2^−s ≤ ½, from the float exponent (constant work). Non-finite or huge
/// norms saturate at [`MAX_SQUARINGS`].
pub fn squarings_for(norm: f64) -> u32 {
    if !(norm > 0.5) {
        return 0;
    }
    if !norm.is_finite() {
        return MAX_SQUARINGS;
    }
    // norm = m·2^e with m ∈ [1, 2): norm·2^−(e+2) < ½.
    let e = ((norm.to_bits() >> 52) & 0x7ff) as i64 - 1023;
    (e + 2).clamp(0, i64::from(MAX_SQUARINGS)) as u32
}

/// exp(M) with `squarings` fixed by the caller (at least [`squarings_for`]`(norm1(M))`).
pub fn expm<const N: usize>(m: &SMatrix<f64, N, N>, squarings: u32) -> SMatrix<f64, N, N> {
    let s = squarings.min(MAX_SQUARINGS);
    let scale = f64::from_bits((1023 - u64::from(s)) << 52); // exactly 2^−s
    let x = m * scale;
    let id = SMatrix::<f64, N, N>::identity();
    // Horner: I + X(I + X/2(I + X/3(…))).
    let mut e = id;
    for k in (1..=TAYLOR_DEGREE).rev() {
        e = id + (x * e) * (1.0 / f64::from(k));
    }
    for _ in 0..s {
        e *= e;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    #[test]
    fn the_range_is_what_the_squarings_reach() {
        assert_eq!(NORM_LIMIT, 2f64.powi(63));
        // Just below 2^63: 64 squarings leave ‖M‖·2^-64 < ½; 2^63 itself would need 65.
        let below = f64::from_bits(NORM_LIMIT.to_bits() - 1);
        assert_eq!(squarings_for(below), MAX_SQUARINGS);
        assert!(below * 2f64.powi(-(MAX_SQUARINGS as i32)) < 0.5);
        assert!(in_range(below) && !in_range(NORM_LIMIT));
        assert!(!in_range(f64::INFINITY) && !in_range(f64::NAN) && in_range(0.0));
    }

    #[test]
    fn rotation_generator() {
        // exp([[0, −θ], [θ, 0]]) = rotation by θ; θ = 3 needs squarings.
        let th = 3.0;
        let m = Matrix2::new(0.0, -th, th, 0.0);
        let e = expm(&m, squarings_for(norm1(&m)));
        let (s, c) = (th.sin(), th.cos());
        assert!((e - Matrix2::new(c, -s, s, c)).abs().max() < 1e-14, "{e}");
    }

    #[test]
    fn diagonal_and_nilpotent() {
        let m = Matrix2::new(-2.0, 1.0, 0.0, -2.0);
        // exp = e^−2 [[1, 1], [0, 1]]
        let e = expm(&m, squarings_for(norm1(&m)));
        let g = (-2.0_f64).exp();
        assert!((e - Matrix2::new(g, g, 0.0, g)).abs().max() < 1e-15);
    }

    #[test]
    fn squarings_bound_the_scaled_norm() {
        for &n in &[0.0, 0.4, 0.5, 0.51, 1.0, 3.0, 1e3, 12345.6] {
            let s = squarings_for(n);
            assert!(n / 2f64.powi(s as i32) <= 0.5, "{n} {s}");
            assert!(s == 0 || n / 2f64.powi(s as i32 - 2) > 0.5, "{n} {s} not tight");
        }
        assert_eq!(squarings_for(f64::NAN), 0);
        assert_eq!(squarings_for(f64::INFINITY), MAX_SQUARINGS);
        // Hand values: ½ itself needs no squaring; 0.75 one (0.375); 3 three (0.375; two give
        // 0.75).
        assert_eq!([0.5, 0.75, 3.0].map(squarings_for), [0, 1, 3]);
    }
}
