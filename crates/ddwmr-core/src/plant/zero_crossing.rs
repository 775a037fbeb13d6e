//! The first zero of an event function within an interval, with fixed, bounded work.
//!
//! The diode stage's event functions (the diode current, the output voltage against the diodes'
//! thresholds) are, within one topology, exact polynomials in time up to a truncation below
//! double precision (their Taylor series from [`taylor`](super::taylor), of a degree fixed at
//! construction). On the normalised interval s ∈ [0, 1] such a polynomial p(s) = Σ b_k s^k is
//! nearly linear, since the tick is short against the circuit's time constants. [`first_root`]
//! classifies it with bounds computed from its coefficients, so that a unique first crossing is
//! *proved* before it is located:
//!
//! Since s^k ∈ [0, 1], a term b_k s^k lies between min(0, b_k) and max(0, b_k); summing such
//! bounds over the terms bounds p and its derivatives on all of [0, 1]:
//!
//! 1. p(s) ≥ b_0 + Σ_{k≥1} min(0, b_k) > 0: no crossing;
//! 2. p′(s) ∈ [b_1 + Σ_{k≥2} k·min(0, b_k), b_1 + Σ_{k≥2} k·max(0, b_k)] — lower end ≥ 0: p
//!    rises, no crossing; upper end ≤ 0: p falls, a crossing iff p(1) ≤ 0, and it is unique;
//! 3. p″(s) bounded the same way from 2b_2 and the k(k−1)·b_k — concave (upper end ≤ 0): unique
//!    crossing iff p(1) ≤ 0; convex (lower end ≥ 0): the minimum s_m (root of the increasing p′)
//!    is located first, a crossing exists iff p(s_m) ≤ 0 and the first one is the unique one in
//!    (0, s_m];
//! 4. otherwise (p′ and p″ may both change sign: the function grazes 0 near an inflection, a
//!    degenerate case): the first sign change on a grid of [`GRID`] cells, then located; flagged.
//!
//! Each located root is bracketed (p(lo) > 0 ≥ p(hi)) and refined by [`NEWTON_STEPS`] Newton
//! steps that fall back to bisection whenever a step leaves the bracket: quadratic convergence
//! from the secant start (the error squares each step, ~4 steps to full precision for the near-
//! linear functions here), and never worse than halving the bracket. In the convex case the
//! start is the zero of the quadratic model at the minimum instead: at a near-double zero (a
//! shallow dip) Newton from the secant point converges only linearly, and eight steps would
//! locate it to 1/256 of the bracket rather than to rounding.

use crate::math::sqrt;

/// Newton steps per located root (fixed work; more than the ~4 a near-linear p needs).
pub const NEWTON_STEPS: usize = 8;

/// Grid cells of the degenerate case.
pub const GRID: usize = 8;

/// Where [`first_root`] found the first zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    /// s ∈ [0, 1] of the first zero, `None` if p > 0 on all of [0, 1]. `Some(0.0)` if p(0) ≤ 0.
    pub s: Option<f64>,
    /// The degenerate case 4 was needed (the grid may miss a graze shallower than its cells).
    pub degenerate: bool,
}

/// p(s) and p′(s) by Horner.
#[inline]
fn eval(b: &[f64], s: f64) -> (f64, f64) {
    let mut p = 0.0;
    let mut dp = 0.0;
    for &c in b.iter().rev() {
        dp = dp * s + p;
        p = p * s + c;
    }
    (p, dp)
}

/// p′(s) and p″(s) by Horner.
#[inline]
fn eval_derivative(b: &[f64], s: f64) -> (f64, f64) {
    let mut p = 0.0;
    let mut dp = 0.0;
    let mut ddp = 0.0;
    for &c in b.iter().rev() {
        ddp = ddp * s + dp;
        dp = dp * s + p;
        p = p * s + c;
    }
    (dp, 2.0 * ddp)
}

/// The zero of `f` in [lo, hi] given f(lo) = `f_lo` > 0 ≥ f(hi) = `f_hi`; `f` returns (f, f′).
/// Safeguarded Newton from the secant point, [`NEWTON_STEPS`] steps.
#[inline]
fn bracketed(f: impl Fn(f64) -> (f64, f64), lo: f64, hi: f64, f_lo: f64, f_hi: f64) -> f64 {
    let secant = lo + (hi - lo) * (f_lo / (f_lo - f_hi));
    refined(f, lo, hi, secant)
}

/// [`bracketed`] from `start` (the midpoint if `start` is not in [lo, hi]).
#[inline]
fn refined(f: impl Fn(f64) -> (f64, f64), mut lo: f64, mut hi: f64, start: f64) -> f64 {
    let mut x = start;
    if !(x >= lo && x <= hi) {
        x = 0.5 * (lo + hi);
    }
    for _ in 0..NEWTON_STEPS {
        let (fx, dfx) = f(x);
        if fx > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let next = x - fx / dfx;
        x = if next >= lo && next <= hi { next } else { 0.5 * (lo + hi) };
    }
    x
}

/// The first s ∈ [0, 1] with p(s) ≤ 0, p(s) = Σ b_k s^k (degree = len − 1; an empty `b` has none),
/// classified as in the module documentation. p(0) = b_0 ≤ 0 (or NaN) gives `Some(0.0)`.
pub fn first_root(b: &[f64]) -> Located {
    let none = Located { s: None, degenerate: false };
    // An empty polynomial (never passed) has no root; split_first keeps the step panic-free.
    let Some((&b0, rest)) = b.split_first() else { return none };
    if !(b0 > 0.0) {
        return Located { s: Some(0.0), degenerate: false };
    }
    // Case 1 first, on its own: most event functions are far from 0.
    if b0 + rest.iter().fold(0.0, |acc, &c| acc + c.min(0.0)) > 0.0 {
        return none;
    }
    let coef = |k: usize| if k < b.len() { b[k] } else { 0.0 };
    // Over [0, 1]: p − b0 ≥ p_lo; p′ − b1 ∈ [d1_lo, d1_hi]; p″ − 2b2 ∈ [d2_lo, d2_hi]; p(1), p′(1).
    let (mut p_lo, mut d1_lo, mut d1_hi, mut d2_lo, mut d2_hi) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut p1, mut dp1) = (0.0, 0.0);
    for (k, &c) in b.iter().enumerate() {
        let kf = k as f64;
        let (neg, pos) = (c.min(0.0), c.max(0.0));
        p1 += c;
        dp1 += kf * c;
        if k >= 1 {
            p_lo += neg;
        }
        if k >= 2 {
            d1_lo += kf * neg;
            d1_hi += kf * pos;
        }
        if k >= 3 {
            d2_lo += kf * (kf - 1.0) * neg;
            d2_hi += kf * (kf - 1.0) * pos;
        }
    }
    if b0 + p_lo > 0.0 {
        return none;
    }
    let root_in = |hi: f64, p_hi: f64| Located {
        s: Some(bracketed(|s| eval(b, s), 0.0, hi, b0, p_hi)),
        degenerate: false,
    };
    let falling = || if p1 > 0.0 { none } else { root_in(1.0, p1) };
    let b1 = coef(1);
    if b1 + d1_lo >= 0.0 {
        return none;
    }
    if b1 + d1_hi <= 0.0 {
        return falling();
    }
    let c2 = 2.0 * coef(2);
    if c2 + d2_hi <= 0.0 {
        return falling();
    }
    if c2 + d2_lo >= 0.0 {
        // Convex: p′ increases from b1.
        if b1 >= 0.0 {
            return none;
        }
        if dp1 <= 0.0 {
            return falling();
        }
        let s_m = bracketed(
            |s| {
                let (dp, ddp) = eval_derivative(b, s);
                (-dp, -ddp)
            },
            0.0,
            1.0,
            -b1,
            -dp1,
        );
        let p_m = eval(b, s_m).0;
        if p_m > 0.0 {
            return none;
        }
        if p_m == 0.0 {
            // A touch: the minimum is the first zero (Newton's f′ = 0 there would leave it).
            return Located { s: Some(s_m), degenerate: false };
        }
        // Newton from the secant point converges only linearly towards a near-double zero (a
        // dip far shallower than p's size), and eight steps then end as halvings. The zero of
        // the quadratic model at the minimum, s_m − √(−2p(s_m)/p″(s_m)), is off by the cubic
        // term's share of the distance only; it falls back to the secant point outside the
        // bracket (a deep dip, where the secant start converges anyway).
        let ddp_m = eval_derivative(b, s_m).1;
        let quadratic = s_m - sqrt(-2.0 * p_m / ddp_m);
        let start = if quadratic >= 0.0 && quadratic <= s_m { quadratic } else { s_m * (b0 / (b0 - p_m)) };
        return Located { s: Some(refined(|s| eval(b, s), 0.0, s_m, start)), degenerate: false };
    }
    // Degenerate: first sign change on the grid.
    let mut found = None;
    let mut prev = (0.0, b0);
    for k in 1..=GRID {
        let s = k as f64 / GRID as f64;
        let p = eval(b, s).0;
        if found.is_none() && p <= 0.0 {
            found = Some(bracketed(|s| eval(b, s), prev.0, s, prev.1, p));
        }
        prev = (s, p);
    }
    Located { s: found, degenerate: true }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn root(b: &[f64]) -> Option<f64> {
        let l = first_root(b);
        assert!(!l.degenerate, "{b:?}");
        l.s
    }

    #[test]
    fn linear_and_quadratic_by_hand() {
        // 0.3 − 0.5 s: s = 0.6.
        assert_eq!(root(&[0.3, -0.5]), Some(0.6));
        // 0.3 − 0.2 s stays positive.
        assert_eq!(root(&[0.3, -0.2]), None);
        // Starts at or below 0: immediate.
        assert_eq!(root(&[0.0, 1.0]), Some(0.0));
        assert_eq!(root(&[-1.0, 5.0]), Some(0.0));
        assert_eq!(root(&[f64::NAN, 1.0]), Some(0.0));
        // Rising: none.
        assert_eq!(root(&[0.1, 0.5, 0.01]), None);
        // Nearly linear with curvature: 0.2 − 0.8 s + 0.05 s² = 0 → s = (0.8 − √(0.64 − 0.04))/0.1.
        let s = root(&[0.2, -0.8, 0.05]).unwrap();
        let exact = (0.8 - (0.64f64 - 0.04).sqrt()) / 0.1;
        assert!((s - exact).abs() < 1e-15, "{s} {exact}");
        // Falls below 0 only after s = 1.
        assert_eq!(root(&[0.2, -0.15, -0.04]), None);
    }

    #[test]
    fn convex_dip_below_zero_and_back_is_found() {
        // p = (s − 0.3)(s − 0.7) = 0.21 − s + s²: both ends positive, dips between.
        let s = root(&[0.21, -1.0, 1.0]).unwrap();
        assert!((s - 0.3).abs() < 1e-15, "{s}");
        // p = (s − 0.5)² + 0.01: a dip that stays positive.
        assert_eq!(root(&[0.26, -1.0, 1.0]), None);
        // Convex but falling over all of [0, 1].
        let s = root(&[0.5, -2.0, 0.5]).unwrap();
        assert!((s - (2.0 - 3.0f64.sqrt())).abs() < 1e-15, "{s}");
    }

    #[test]
    fn concave_and_cubic_cases() {
        // Concave: 0.1 + 0.5 s − s²: root at (0.5 + √0.65)/2 ≈ 0.653.
        let s = root(&[0.1, 0.5, -1.0]).unwrap();
        assert!((s - (0.5 + 0.65f64.sqrt()) / 2.0).abs() < 1e-15, "{s}");
        // A small cubic term does not break the classification: (0.4 − s)(1 + 0.1 s²).
        let b = [0.4, -1.0, 0.04, -0.1];
        let s = root(&b).unwrap();
        assert!((s - 0.4).abs() < 1e-15, "{s}");
    }

    #[test]
    fn signs_of_the_terms_tighten_the_bounds() {
        // Every term rising: no crossing, whatever the magnitudes (not degenerate).
        assert_eq!(root(&[2.6e-3, 3.6e-3, 2.4e-3, 7.5e-4, 1e-4]), None);
        // Falling start, large positive curvature: convex, dips below 0 early.
        let s = root(&[0.01, -0.1, 0.2, 0.05]).unwrap();
        assert!(s > 0.0 && s < 0.2, "{s}");
        assert!((eval(&[0.01, -0.1, 0.2, 0.05], s).0).abs() < 1e-17);
    }

    /// Σ b_k s^k term by term, and its derivative (independent of the Horner schemes above).
    fn poly(b: &[f64], s: f64) -> f64 {
        b.iter().enumerate().map(|(k, c)| c * s.powi(k as i32)).sum()
    }

    fn slope(b: &[f64], s: f64) -> f64 {
        b.iter().enumerate().skip(1).map(|(k, c)| k as f64 * c * s.powi(k as i32 - 1)).sum()
    }

    /// The zero of `f` in [lo, hi] (f(lo) > 0 ≥ f(hi)) by 200 bisections.
    fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if f(m) > 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        hi
    }

    #[test]
    fn zeros_at_the_end_and_near_it() {
        // Reaches 0 exactly at s = 1 (the lower bound of p is 0 there, not above it).
        assert_eq!(root(&[0.5, -0.5]), Some(1.0));
        // Convex by its bounds but falling over all of [0, 1] (p′(1) = −0.4), its zero 2.5e-4
        // before the end: p″ > 0 and p′ < 0 throughout, so the zero is the unique one in [0, 1].
        let b = [0.7999, -1.5, 1.0, -0.3];
        let want = bisect(|s| poly(&b, s), 0.0, 1.0);
        let s = root(&b).unwrap();
        assert!((s - want).abs() < 1e-14 && want > 0.9997, "{s} {want}");
    }

    #[test]
    fn a_convex_dip_is_found_however_shallow() {
        // p = b0 − 10 s + 6 s² + 2 s³ with b0 set so that its minimum (at p′ = 0, s ≈ 0.633,
        // p″ ≈ 20) is −1e-2, −1e-13 or +1e-13: the zero is 0.03 or 1e-7 before the minimum, or
        // there is none. Only a minimum located to better than 1e-7 tells the last two apart.
        // The same with −10 s + 20 s² + 10 s³ (minimum at s ≈ 0.215, where the cubic's share of
        // p″ differs most from its share at s = 1), and with the first at 100 times the size
        // (the located instant must not depend on the polynomial's scale).
        for rest in [[0.0, -10.0, 6.0, 2.0], [0.0, -10.0, 20.0, 10.0], [0.0, -1000.0, 600.0, 200.0]] {
            dips_of(rest);
        }
    }

    fn dips_of(rest: [f64; 4]) {
        let s_m = bisect(|s| -slope(&rest, s), 0.0, 1.0);
        for depth in [1e-2, 1e-13, -1e-13] {
            let b = [-poly(&rest, s_m) - depth, rest[1], rest[2], rest[3]];
            let l = first_root(&b);
            assert!(!l.degenerate);
            if depth > 0.0 {
                let want = bisect(|s| poly(&b, s), 0.0, s_m);
                let s = l.s.unwrap();
                // To rounding. At the near-double zero that is what its conditioning allows: p is
                // evaluated to a few ulps of Σ|b_k|, which moves a zero by that over |p′| there
                // (2e-6 at the 1e-13 dip: 2e-8 of the segment).
                let sum: f64 = b.iter().map(|c| c.abs()).sum();
                let tol = if depth > 1e-6 { 1e-14 } else { 8.0 * f64::EPSILON * sum / slope(&b, want).abs() };
                assert!(s < s_m);
                assert!((s - want).abs() <= tol, "{depth}: {s} {want} {s_m}");
            } else {
                assert_eq!(l.s, None, "{b:?}");
            }
        }
    }

    #[test]
    fn higher_terms_decide_the_classification() {
        // p″ = −0.6 + 0.594 s ≤ 0 on [0, 1] (the bounds of the cubic term just allow it): concave,
        // so located without the grid.
        let b = [0.1, -0.2, -0.3, 0.099];
        let want = bisect(|s| poly(&b, s), 0.0, 1.0);
        assert!((root(&b).unwrap() - want).abs() < 1e-15);
        assert_eq!(root(&[0.1, 0.5, -0.3, 0.099]), None);
        // p″ = −0.1 + 3 s changes sign, and so does p′: degenerate. p dips below 0 and is back
        // above it at s = 1, so a concave reading (a zero iff p(1) ≤ 0) would find none.
        let b = [0.1, -0.5, -0.05, 0.5];
        assert!(poly(&b, 1.0) > 0.0);
        let l = first_root(&b);
        let want = bisect(|s| poly(&b, s), 0.125, 0.25);
        assert!(l.degenerate);
        assert!((l.s.unwrap() - want).abs() < 1e-15, "{l:?} {want}");
        // p″ = −0.6 + 1.2 s changes sign; p′ ∈ [−0.55, −0.4] does not, but its bounds
        // (−0.4 ∓ 0.6) cannot show it: degenerate as documented, its zero found on the grid.
        let b = [0.3, -0.4, -0.3, 0.2];
        let l = first_root(&b);
        assert!(l.degenerate);
        assert!((l.s.unwrap() - bisect(|s| poly(&b, s), 0.0, 1.0)).abs() < 1e-15, "{l:?}");
    }

    #[test]
    fn a_touch_is_a_zero() {
        // (s − 0.5)²: its minimum is exactly 0 at s = 0.5, the first s with p ≤ 0.
        assert_eq!(root(&[0.25, -1.0, 1.0]), Some(0.5));
    }

    #[test]
    fn degenerate_graze_uses_the_grid_and_says_so() {
        // p = 0.001 + (s − 0.5)³·(−1): inflection at 0.5 with p′(0.5) = 0; root at 0.5 + 0.1.
        // Expanded: 0.001 + 0.125 − 0.75 s + 1.5 s² − s³.
        let b = [0.126, -0.75, 1.5, -1.0];
        let l = first_root(&b);
        assert!(l.degenerate);
        assert!((l.s.unwrap() - 0.6).abs() < 1e-12, "{l:?}");
    }

    #[test]
    fn roots_are_accurate_to_rounding_over_many_polynomials() {
        // Random near-linear polynomials (as the event functions are) against a bisection to the
        // last bit: the located s agrees to 1e-14.
        let mut seed = 0x2545F4914F6CDD1Du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut found = 0;
        for _ in 0..20_000 {
            let rho = 0.3 * rnd();
            let b = [
                rnd(),
                -2.0 * rnd(),
                (rnd() - 0.5) * rho,
                (rnd() - 0.5) * rho * rho,
                (rnd() - 0.5) * rho.powi(3),
            ];
            let l = first_root(&b);
            // Reference: the first sign change on a fine grid, bisected.
            let p = |s: f64| eval(&b, s).0;
            let n = 4096;
            let mut expect = None;
            for k in 1..=n {
                let (a, c) = ((k - 1) as f64 / n as f64, k as f64 / n as f64);
                if p(c) <= 0.0 {
                    let (mut lo, mut hi) = (a, c);
                    for _ in 0..80 {
                        let m = 0.5 * (lo + hi);
                        if p(m) > 0.0 {
                            lo = m
                        } else {
                            hi = m
                        }
                    }
                    expect = Some(hi);
                    break;
                }
            }
            match (l.s, expect) {
                (Some(s), Some(e)) => {
                    assert!((s - e).abs() < 1e-14, "{b:?}: {s} vs {e}");
                    found += 1;
                }
                (None, None) => {}
                other => panic!("{b:?}: {other:?}"),
            }
        }
        assert!(found > 5000, "{found}");
    }
}
