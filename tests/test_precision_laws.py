"""The single-precision laws against the double-precision ones (hypothesis), docs/model.md §10.

Each law is evaluated as the f32 controller evaluates it (``precision="f32"``: inputs and
coefficients rounded to float32, the same generic code, the result widened back) and as the f64
controller does. A sum whose terms cancel has no bounded error relative to its result, so the
bound is relative to the magnitude of the terms: |y32 − y64| ≤ C·ε·S, where ε = 2⁻²⁴ is the
float32 unit roundoff, S the sum of the terms' magnitudes (each law's S is written out below) and
C = 16 covers the roundings of the inputs and of each operation (at most a dozen on any path).
Where the terms do not cancel (S ≈ |y|) this is a relative error of at most 16ε ≈ 1e-6. An
absolute 1e-30 more allows for inputs below float32's range (under 1.2e-38, which hypothesis
tries and no physical signal is): they round to 0 or to a subnormal.

Every f32 result must also be a float32 value exactly: the law did run in single precision.
Input ranges cover what the paper's robot meets (and more): speeds to 60 rad/s, voltages to
40 V, headings of ±20 rad, gains over the ranges the design produces.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ddwmr import laws
from hypothesis import given, settings
from hypothesis import strategies as st

EPS = 2.0**-24
C = 16.0
UNDERFLOW = 1e-30


def fl(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def check(y32: float, y64: float, terms: float) -> None:
    y32, y64 = float(y32), float(y64)
    assert float(np.float32(y32)) == y32, f"{y32!r} is not a float32 value"
    bound = C * EPS * terms + UNDERFLOW
    assert abs(y32 - y64) <= bound, f"f32 {y32!r} vs f64 {y64!r}: {abs(y32 - y64):.3e} > {bound:.3e}"


@settings(max_examples=300, deadline=None)
@given(
    x=fl(-20, 20), y=fl(-20, 20), phi=fl(-20, 20),
    dx=fl(-0.5, 0.5), dy=fl(-0.5, 0.5), dphi=fl(-1, 1),
    K2=fl(0.1, 100), K3=fl(0.1, 100),
)
def test_kinematic_errors(x, y, phi, dx, dy, dphi, K2, K3):
    xr, yr, pr = x + dx, y + dy, phi + dphi
    e32 = laws.kinematic_errors(x, y, phi, xr, yr, pr, K2=K2, K3=K3, precision="f32")
    e64 = laws.kinematic_errors(x, y, phi, xr, yr, pr, K2=K2, K3=K3)
    # The rounded inputs move Δ by ε(|x| + |x*|) and φ by ε|φ| (so sin φ, cos φ by as much).
    spread = abs(x) + abs(xr) + abs(y) + abs(yr)
    planar = K2 * (spread + (abs(dx) + abs(dy)) * (2 + abs(phi)))
    check(e32[0], e64[0], planar)
    check(e32[1], e64[1], planar + (abs(phi) + abs(pr)) / K3)
    check(e32[2], e64[2], abs(phi) + abs(pr))


@settings(max_examples=300, deadline=None)
@given(
    e1=fl(-1, 1), e2=fl(-1, 1), e3=fl(-1, 1), v=fl(-2, 2), w=fl(-10, 10),
    K1=fl(0.1, 100), K2=fl(0.1, 100), K3=fl(0.1, 100), r=fl(0.02, 0.3), l=fl(0.05, 0.5),
)
def test_wheel_speed_refs(e1, e2, e3, v, w, K1, K2, K3, r, l):
    a = laws.wheel_speed_refs(e1, e2, e3, v, w, K1=K1, K2=K2, K3=K3, r=r, l=l, precision="f32")
    b = laws.wheel_speed_refs(e1, e2, e3, v, w, K1=K1, K2=K2, K3=K3, r=r, l=l)
    # common = v cos e3 + K1 e1, turn = v l K2 e2 + l (w + K3 sin e3), ω* = (common ± turn)/r.
    terms = (abs(v) * (1 + abs(e3)) + K1 * abs(e1) + abs(v) * l * K2 * abs(e2) + l * (abs(w) + K3 * (1 + abs(e3)))) / r
    check(a[0], b[0], terms)
    check(a[1], b[1], terms)


@settings(max_examples=300, deadline=None)
@given(
    omega=fl(-60, 60), err=fl(-5, 5), omega_ref_dot=fl(-500, 500), integral=fl(-1, 1),
    tau=fl(0.005, 0.1), K=fl(0.2, 1.0), kp=fl(0, 300), ki=fl(0, 20_000),
)
def test_flatness_voltage(omega, err, omega_ref_dot, integral, tau, K, kp, ki):
    omega_ref = omega - err
    a = laws.flatness_voltage(omega, omega_ref, omega_ref_dot, integral, tau=tau, K=K, kp=kp, ki=ki, precision="f32")
    b = laws.flatness_voltage(omega, omega_ref, omega_ref_dot, integral, tau=tau, K=K, kp=kp, ki=ki)
    # ϑ = (ω̇* − kp(ω − ω*) − ki∫ + ω/τ)·τ/K.
    terms = (abs(omega_ref_dot) + kp * (abs(omega) + abs(omega_ref)) + ki * abs(integral) + abs(omega) / tau) * tau / K
    check(a, b, terms)


@settings(max_examples=300, deadline=None)
@given(
    v=fl(0, 40), err=fl(-5, 5), v_ref_dot=fl(-1e4, 1e4), integral=fl(-0.1, 0.1),
    Cap=fl(1e-5, 1e-3), R=fl(1, 500), Kp=fl(0, 10), Ki=fl(0, 1e4),
)
def test_switched_current_ref(v, err, v_ref_dot, integral, Cap, R, Kp, Ki):
    v_ref = v + err
    a = laws.switched_current_ref(v, v_ref, v_ref_dot, integral, C=Cap, R=R, Kp=Kp, Ki=Ki, precision="f32")
    b = laws.switched_current_ref(v, v_ref, v_ref_dot, integral, C=Cap, R=R, Kp=Kp, Ki=Ki)
    terms = Cap * abs(v_ref_dot) + abs(v_ref) / R + Kp * (abs(v_ref) + abs(v)) + Ki * abs(integral)
    check(a, b, terms)


@settings(max_examples=300, deadline=None)
@given(
    v=fl(0, 40), v_dot=fl(-1e4, 1e4), err=fl(-5, 5), v_ref_dot=fl(-1e4, 1e4), v_ref_ddot=fl(-1e7, 1e7),
    integral=fl(-0.1, 0.1), L=fl(1e-3, 5e-2), Cap=fl(1e-5, 1e-3), R=fl(1, 500), E=fl(12, 48),
    b2=fl(0, 1e5), b1=fl(0, 1e9), b0=fl(0, 1e12),
)
def test_average_duty(v, v_dot, err, v_ref_dot, v_ref_ddot, integral, L, Cap, R, E, b2, b1, b0):
    v_ref = v + err
    kw = dict(L=L, C=Cap, R=R, E=E, beta2=b2, beta1=b1, beta0=b0)
    a = laws.average_duty(v, v_dot, v_ref, v_ref_dot, v_ref_ddot, integral, precision="f32", **kw)
    b = laws.average_duty(v, v_dot, v_ref, v_ref_dot, v_ref_ddot, integral, **kw)
    eta = abs(v_ref_ddot) + b2 * (abs(v_dot) + abs(v_ref_dot)) + b1 * (abs(v) + abs(v_ref)) + b0 * abs(integral)
    terms = L * Cap / E * eta + L / (R * E) * abs(v_dot) + abs(v) / E
    check(a, b, terms)


def test_where_terms_do_not_cancel_the_relative_error_is_float32_s() -> None:
    """On the paper's operating point (no cancellation) the f32 laws agree with the f64 ones to
    a few float32 roundings, and differ from them (they are not the f64 law renamed)."""
    v64 = laws.flatness_voltage(20.0, 19.9, 5.0, 0.01, tau=0.02, K=0.5, kp=100.0, ki=2500.0)
    v32 = laws.flatness_voltage(20.0, 19.9, 5.0, 0.01, tau=0.02, K=0.5, kp=100.0, ki=2500.0, precision="f32")
    assert v32 != v64
    assert math.isclose(v32, v64, rel_tol=8 * EPS)


def test_unknown_precision_is_rejected() -> None:
    from ddwmr import ConfigError

    with pytest.raises(ConfigError) as info:
        laws.switched_current_ref(1.0, 1.0, 0.0, 0.0, C=1e-4, R=50, Kp=1, Ki=1, precision="f16")  # type: ignore[arg-type]
    assert (info.value.param, info.value.value) == ("precision", "f16")
