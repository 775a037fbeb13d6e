"""Coefficients of the single-precision sine and cosine of `crates/ddwmr-core/src/math/single.rs`.

After the reduction r = x − k·π/2, |r| ≤ R_MAX (π/4 plus a margin for the rounding of k), the
kernels are

    sin r ≈ r + r³·(S1 + S2·t + S3·t²),           t = r²
    cos r ≈ 1 − (t/2 − t²·(C1 + C2·t + C3·t²))

The bracketed polynomials are fitted to g(t) = (sin √t/√t − 1)/t and h(t) = (cos √t − 1 + t/2)/t²
by a Remez exchange that minimises the *relative* error of sin r and cos r (weights t and
t²/cos √t). g and h are summed from their Taylor series in double precision (no cancellation),
so the fit itself is exact to ~1e-16, far below the ~1e-9 it reaches; the coefficients are then
rounded to f32, and the script reports the kernels' error evaluated in f32 arithmetic (numpy
float32, the operations and order of the Rust code) against double precision.

    python scripts/sincosf_coefficients.py        # prints the constants and the kernel errors

The full functions (reduction included) are checked in Rust: `cargo test -p ddwmr-core --lib
math::single` (sampled) and the exhaustive sweep documented in docs/model.md §10.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

R_MAX = 0.80  # > π/4 = 0.7854: k = round(x·2/π) computed in f32 can be off by one ulp of q
DEGREE = 2  # three coefficients per kernel


def g(t: np.ndarray) -> np.ndarray:
    """(sin √t/√t − 1)/t = Σ_{n≥1} (−t)^(n−1)·(−1)/(2n+1)! … summed from its series."""
    out = np.zeros_like(t)
    term = np.full_like(t, -1.0 / 6.0)
    for n in range(1, 14):
        out += term
        term = term * (-t) / ((2 * n + 2) * (2 * n + 3))
    return out


def h(t: np.ndarray) -> np.ndarray:
    """(cos √t − 1 + t/2)/t² = Σ_{n≥2} (−1)^n t^(n−2)/(2n)!, summed from its series."""
    out = np.zeros_like(t)
    term = np.full_like(t, 1.0 / 24.0)
    for n in range(2, 15):
        out += term
        term = term * (-t) / ((2 * n + 1) * (2 * n + 2))
    return out


def remez(
    f: Callable[[np.ndarray], np.ndarray],
    weight: Callable[[np.ndarray], np.ndarray],
    lo: float,
    hi: float,
    degree: int,
    iterations: int = 30,
) -> np.ndarray:
    """Coefficients c (lowest first) of the polynomial p minimising max |weight·(f − p)| on
    [lo, hi]: the exchange algorithm on a dense grid."""
    grid = np.linspace(lo, hi, 200_001)
    n = degree + 2
    k = np.arange(n)
    nodes = 0.5 * (lo + hi) - 0.5 * (hi - lo) * np.cos(np.pi * k / (n - 1))
    for _ in range(iterations):
        a = np.column_stack([nodes**j for j in range(degree + 1)] + [(-1.0) ** k / weight(nodes)])
        sol = np.linalg.solve(a, f(nodes))
        c = sol[:-1]
        err = weight(grid) * (f(grid) - np.polyval(c[::-1], grid))
        # One extremum per run of constant sign, the largest of each run.
        sign = np.sign(err)
        sign[sign == 0] = 1
        cuts = np.flatnonzero(np.diff(sign)) + 1
        runs = np.split(np.arange(grid.size), cuts)
        ext = np.array([r[np.argmax(np.abs(err[r]))] for r in runs])
        if ext.size > n:  # keep the n largest, contiguous in alternation
            best = max(range(ext.size - n + 1), key=lambda s: np.abs(err[ext[s:s + n]]).min())
            ext = ext[best:best + n]
        if ext.size < n:
            break
        nodes = grid[ext]
    return c


def kernels_f32(r: np.ndarray, s: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Rust kernels in f32 arithmetic, same operations and order."""
    r = r.astype(np.float32)
    t = r * r
    sp = r + (r * t) * (s[0] + t * (s[1] + t * s[2]))
    cp = np.float32(1.0) - (np.float32(0.5) * t - (t * t) * (c[0] + t * (c[1] + t * c[2])))
    return sp, cp


def ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    """|got − want| in units of the f32 spacing at want."""
    spacing = np.spacing(np.abs(want).astype(np.float32)).astype(np.float64)
    return np.abs(got.astype(np.float64) - want) / spacing


def main() -> None:
    tmax = R_MAX * R_MAX
    cs = remez(g, lambda t: t, 1e-6, tmax, DEGREE)  # weight 0 at t = 0: start just above
    cc = remez(h, lambda t: t * t / np.cos(np.sqrt(t)), 1e-6, tmax, DEGREE)
    s32, c32 = cs.astype(np.float32), cc.astype(np.float32)
    for name, v64, v32 in (("S", cs, s32), ("C", cc, c32)):
        for j, (a, b) in enumerate(zip(v64, v32, strict=True), start=1):
            print(f"{name}{j} = {float(b)!r:<24} (f32 of {a!r}; f32 bits {b.view(np.uint32):#010x})")
    r = np.linspace(-R_MAX, R_MAX, 2_000_001)
    sp, cp = kernels_f32(r, s32, c32)
    r_exact = r.astype(np.float32).astype(np.float64)
    es, ec = ulps(sp, np.sin(r_exact)), ulps(cp, np.cos(r_exact))
    print(f"kernel errors on |r| <= {R_MAX}: sin {es.max():.3f} ulp, cos {ec.max():.3f} ulp "
          f"(abs {np.abs(sp - np.sin(r_exact)).max():.3g}, {np.abs(cp - np.cos(r_exact)).max():.3g})")
    t = r_exact**2
    fit = r_exact**3 * (g(t) - np.polyval(cs[::-1], t)) / np.where(r_exact == 0, 1, np.sin(r_exact))
    print(f"fit alone (no f32 rounding): sin rel {np.abs(fit).max():.3g}")
    assert math.isclose(float(s32[0]), -1.0 / 6.0, rel_tol=1e-4)


if __name__ == "__main__":
    main()
