//! The closed-form solution of one topology over part of a tick, as a Taylor series built from
//! matrix–vector products: for ẋ = A·x + B·w with w held,
//!
//! x(τ) = Σ_{n=0}^{N} v_n τⁿ/n!,   v_0 = x_0, v_1 = A·x_0 + B·w, v_{n+1} = A·v_n,
//!
//! and ∫_0^τ x = Σ v_n τ^{n+1}/(n+1)!. The degree N is fixed at construction from the circuit's
//! balanced norm ρ = ‖D⁻¹AD‖₁·dt (see [`degree_for`]): the omitted terms are below 2⁻⁵⁵ of the
//! change over the interval, so this is the exact solution to double precision. The same vectors
//! give the event functions' polynomials for [`zero_crossing`](super::zero_crossing). Cost: N
//! 4×4 matrix–vector products, no allocation, no data-dependent loop.

use nalgebra::{Matrix4, Matrix4x2, Vector2, Vector4};

use super::power_stage::EventFn;

/// Largest degree the stepper supports; a configuration that needs more is rejected.
pub const MAX_DEGREE: usize = 24;

/// Smallest degree used (the event locator reads b_0..b_2 of the series divided by τ²).
pub const MIN_DEGREE: usize = 6;

/// The degree N with ρᴺ/(N+1)!·e^ρ ≤ 2⁻⁵⁵ (relative truncation error of the series over an
/// interval of at most dt, in the balanced norm), at least [`MIN_DEGREE`]; `None` if it would
/// exceed [`MAX_DEGREE`] (or ρ is not finite).
pub fn degree_for(rho: f64) -> Option<usize> {
    if !(rho.is_finite() && rho >= 0.0) {
        return None;
    }
    let bound = libm::exp(-rho) * f64::from_bits((1023 - 55) << 52); // e^−ρ·2⁻⁵⁵
    let mut term = 1.0; // ρⁿ/(n+1)!
    for n in 0..=MAX_DEGREE {
        if n >= MIN_DEGREE && term <= bound {
            return Some(n);
        }
        term *= rho / (n as f64 + 2.0);
    }
    None
}

/// The Taylor vectors v_0..v_N of one topology from one start state.
#[derive(Debug, Clone, Copy)]
pub struct Series {
    v: [Vector4<f64>; MAX_DEGREE + 1],
    n: usize,
}

impl Series {
    /// The series of ẋ = `a`·x + `b`·`w` from `x0`, degree `n` (≤ [`MAX_DEGREE`]).
    #[inline]
    pub fn new(a: &Matrix4<f64>, b: &Matrix4x2<f64>, x0: &Vector4<f64>, w: &Vector2<f64>, n: usize) -> Self {
        let mut s = Self { v: [Vector4::zeros(); MAX_DEGREE + 1], n: 1 };
        s.rebuild(a, b, x0, w, n);
        s
    }

    /// [`new`](Self::new) in place (a series reused across segments is not zeroed and copied
    /// each time).
    #[inline]
    pub fn rebuild(
        &mut self,
        a: &Matrix4<f64>,
        b: &Matrix4x2<f64>,
        x0: &Vector4<f64>,
        w: &Vector2<f64>,
        n: usize,
    ) {
        let n = n.clamp(1, MAX_DEGREE);
        self.n = n;
        self.v[0] = *x0;
        let mut prev = a * x0 + b * w;
        self.v[1] = prev;
        for v in self.v.iter_mut().take(n + 1).skip(2) {
            prev = a * prev;
            *v = prev;
        }
    }

    /// The degree, ≤ [`MAX_DEGREE`] (the `min` lets the compiler drop every bounds check on
    /// `v`: no panic path in the step).
    #[inline(always)]
    fn degree(&self) -> usize {
        self.n.min(MAX_DEGREE)
    }

    /// x(τ), by Horner: v_0 + τ(v_1 + τ/2(v_2 + τ/3(…))).
    #[inline]
    pub fn state(&self, tau: f64) -> Vector4<f64> {
        // Over the slice, from v_{n−1} down to v_0 (index j holds v_j, divided by j + 1): the
        // same operations in the same order as indexing by k = n..1, without bounds checks.
        let (last, rest) = self.terms();
        let mut s = *last;
        for (j, v) in rest.iter().enumerate().rev() {
            s = v + s * (tau / (j + 1) as f64);
        }
        s
    }

    /// ∫_0^τ of state component `c` (for c = 3, the wheel-angle increment Δθ, rad).
    #[inline]
    pub fn integral(&self, c: usize, tau: f64) -> f64 {
        let c = c & 3;
        let (last, rest) = self.terms();
        let mut s = last[c];
        for (j, v) in rest.iter().enumerate().rev() {
            s = v[c] + s * (tau / (j + 2) as f64);
        }
        tau * s
    }

    /// v_n and v_0..v_{n−1}.
    #[inline(always)]
    fn terms(&self) -> (&Vector4<f64>, &[Vector4<f64>]) {
        let n = self.degree();
        let (head, tail) = self.v.split_at(n);
        // tail is v_n.. (non-empty: n ≤ MAX_DEGREE < len); `first` keeps it panic-free.
        (tail.first().unwrap_or(&self.v[0]), head)
    }

    /// Coefficients b_k of the event function g over the interval, g(s·`span`) = Σ b_k s^k for
    /// s ∈ [0, 1], written into `out`; returns how many (degree + 1).
    #[inline]
    pub fn event_poly(
        &self,
        g: &EventFn,
        w: &Vector2<f64>,
        span: f64,
        out: &mut [f64; MAX_DEGREE + 1],
    ) -> usize {
        let n = self.degree();
        let mut scale = 1.0; // spanᵏ/k!
        for (k, (o, v)) in out.iter_mut().zip(&self.v).take(n + 1).enumerate() {
            *o = (g.c * v)[0] * scale;
            scale *= span / (k as f64 + 1.0);
        }
        out[0] += (g.cw * w)[0];
        n + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_by_hand() {
        // ρ = 0: the minimum. 2⁻⁵⁵ = 2.78e-17.
        // ρ = 0.1: 0.1⁹/10!·e^0.1 = 3.0e-16 > 2.78e-17 ≥ 0.1¹⁰/11!·e^0.1 = 2.8e-18.
        // ρ = 0.02: 0.02⁷/8!·e^0.02 = 3.2e-17 > 2.78e-17 ≥ 0.02⁸/9!·e^0.02 = 7.2e-20.
        assert_eq!(degree_for(0.0), Some(MIN_DEGREE));
        assert_eq!(degree_for(0.1), Some(10));
        assert_eq!(degree_for(0.02), Some(8));
        // ρ = 2: 2²³/24!·e² = 1.0e-16 > 2.78e-17 ≥ 2²⁴/25!·e² = 8.0e-18; ρ = 2.5 needs 26.
        assert_eq!(degree_for(2.0), Some(MAX_DEGREE));
        assert_eq!(degree_for(2.5), None);
        assert_eq!(degree_for(20.0), None);
        assert_eq!(degree_for(f64::NAN), None);
        assert_eq!(degree_for(-1.0), None);
        assert_eq!(degree_for(f64::INFINITY), None);
    }

    #[test]
    fn series_of_a_scalar_system_by_hand() {
        // ẋ = −2x + 3 (only component 0 moves): x(τ) = 1.5 + (x0 − 1.5)e^{−2τ},
        // ∫x = 1.5τ + (x0 − 1.5)(1 − e^{−2τ})/2.
        let mut a = Matrix4::zeros();
        a[(0, 0)] = -2.0;
        let mut b = Matrix4x2::zeros();
        b[(0, 1)] = 3.0;
        let x0 = Vector4::new(4.0, 0.0, 0.0, 0.0);
        let w = Vector2::new(28.0, 1.0);
        let s = Series::new(&a, &b, &x0, &w, 24);
        for tau in [0.0f64, 0.01, 0.1, 0.4] {
            let e = (-2.0 * tau).exp();
            assert!((s.state(tau)[0] - (1.5 + 2.5 * e)).abs() < 1e-15);
            assert!((s.integral(0, tau) - (1.5 * tau + 2.5 * (1.0 - e) / 2.0)).abs() < 1e-15);
        }
        // Event g = x − 2 over span 0.4: b_k = (v_k)_0 0.4ᵏ/k!, b_0 = 4 − 2.
        let g = EventFn {
            c: nalgebra::RowVector4::new(1.0, 0.0, 0.0, 0.0),
            cw: nalgebra::RowVector2::new(0.0, -2.0),
        };
        let mut out = [0.0; MAX_DEGREE + 1];
        let n = s.event_poly(&g, &w, 0.4, &mut out);
        assert_eq!(n, 25);
        assert_eq!(out[0], 2.0);
        assert!((out[1] - (-5.0 * 0.4)).abs() < 1e-15);
        assert!((out[2] - (10.0 * 0.16 / 2.0)).abs() < 1e-15);
    }

    /// A rotation-plus-decay block (eigenvalues −1 ± 3i) and an integrator.
    fn rotation_and_decay() -> Matrix4<f64> {
        let mut a = Matrix4::zeros();
        a[(0, 0)] = -1.0;
        a[(0, 1)] = -3.0;
        a[(1, 0)] = 3.0;
        a[(1, 1)] = -1.0;
        a[(2, 3)] = 1.0;
        a
    }

    #[test]
    fn a_rebuilt_series_is_a_new_one_and_every_coefficient_is_written() {
        // Rebuilt in place from another state and degree, a series must equal a new one to the
        // bit (nothing of the old one may remain), and event_poly writes each of the degree + 1
        // coefficients it reports (the buffer is reused across exits and segments).
        let a = rotation_and_decay();
        let mut b = Matrix4x2::zeros();
        b[(0, 0)] = 0.5;
        b[(1, 1)] = -2.0;
        let w = Vector2::new(4.0, 1.0);
        let (x_old, x_new) = (Vector4::new(7.0, 1.0, -2.0, 3.0), Vector4::new(1.0, -0.5, 2.0, 0.25));
        let g = EventFn {
            c: nalgebra::RowVector4::new(0.3, -1.0, 0.5, 2.0),
            cw: nalgebra::RowVector2::new(0.1, -0.2),
        };
        for (n_old, n) in [(24, 9), (9, 9), (6, 12)] {
            let mut s = Series::new(&(a * 2.0), &b, &x_old, &w, n_old);
            s.rebuild(&a, &b, &x_new, &w, n);
            let fresh = Series::new(&a, &b, &x_new, &w, n);
            for tau in [0.05, 0.3] {
                assert_eq!(s.state(tau), fresh.state(tau));
                assert_eq!(s.integral(3, tau), fresh.integral(3, tau));
            }
            let mut out = [f64::NAN; MAX_DEGREE + 1];
            let mut want = [f64::NAN; MAX_DEGREE + 1];
            assert_eq!(s.event_poly(&g, &w, 0.3, &mut out), n + 1);
            fresh.event_poly(&g, &w, 0.3, &mut want);
            assert!(out[..=n].iter().all(|c| c.is_finite()), "{n}: {out:?}");
            assert_eq!(out[..=n], want[..=n], "{n}");
            // The highest term is (c·Aⁿ⁻¹·v_1)·0.3ⁿ/n!, not 0.
            assert!(out[n] != 0.0);
        }
    }

    #[test]
    fn series_matches_the_matrix_exponential() {
        // x(τ) = e^{Aτ}x0 checked against expm of the scaled matrix.
        let a = rotation_and_decay();
        let b = Matrix4x2::zeros();
        let x0 = Vector4::new(1.0, -0.5, 2.0, 0.25);
        let s = Series::new(&a, &b, &x0, &Vector2::new(0.0, 1.0), degree_for(0.9).unwrap());
        let tau = 0.2;
        let e = super::super::expm::expm(&(a * tau), 4);
        assert!((s.state(tau) - e * x0).abs().max() < 1e-15);
    }
}
