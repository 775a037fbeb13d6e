"""Each control level as a pure function, elementwise over numpy arrays (broadcast) or scalars.

These call the core's own implementations (the ones the controller runs), so a property test
on them tests the controller's equations. Equation numbers are the paper's. ``precision="f32"``
evaluates a law as the single-precision controller does (inputs and coefficients rounded to
float32, the same generic law, the result widened back; docs/model.md §10).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _ddwmr
from .config import Trajectory

F64 = NDArray[np.float64]
Precision = Literal["f64", "f32"]


def _elementwise(fn: Callable[..., Any], arrays: tuple[ArrayLike, ...]) -> Any:
    """``fn(*flat)`` over the arrays broadcast together and flattened, reshaped back."""
    parts = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in arrays))
    shape = parts[0].shape
    flat = [np.ascontiguousarray(p).reshape(-1) for p in parts]
    out = fn(*flat)
    if isinstance(out, tuple):
        return tuple(np.asarray(o).reshape(shape) for o in out)
    return np.asarray(out).reshape(shape)


def kinematic_errors(
    x: ArrayLike, y: ArrayLike, phi: ArrayLike, x_ref: ArrayLike, y_ref: ArrayLike, phi_ref: ArrayLike,
    *, K2: float, K3: float, precision: Precision = "f64",
) -> tuple[F64, F64, F64]:
    """Eq. 4 with α = 1/K3: (e1, e2, e3); e3 = phi_ref − phi (not wrapped)."""
    k2, k3 = K2, K3
    return _elementwise(  # type: ignore[no-any-return]
        lambda *a: _ddwmr.law_kinematic_errors(a[:3], a[3:], k2, k3, precision), (x, y, phi, x_ref, y_ref, phi_ref)
    )


def wheel_speed_refs(
    e1: ArrayLike, e2: ArrayLike, e3: ArrayLike, v_ref: ArrayLike, w_ref: ArrayLike,
    *, K1: float, K2: float, K3: float, r: float, l: float, precision: Precision = "f64",
) -> tuple[F64, F64]:
    """Eq. 8–9: (ω_r*, ω_l*) in rad/s."""
    gains, robot = (K1, K2, K3), (r, l)
    return _elementwise(  # type: ignore[no-any-return]
        lambda *a: _ddwmr.law_wheel_speed_refs(a[:3], a[3:], gains, robot, precision), (e1, e2, e3, v_ref, w_ref)
    )


def flatness_voltage(
    omega: ArrayLike, omega_ref: ArrayLike, omega_ref_dot: ArrayLike, integral: ArrayLike,
    *, tau: float, K: float, kp: float, ki: float, precision: Precision = "f64",
) -> F64:
    """Eq. 19 + 21: ϑ = (δ + ζω)/φ, δ = ω̇* − kp(ω − ω*) − ki·∫(ω − ω*); ζ = 1/τ, φ = K/τ.
    ``integral`` is ∫(ω − ω*) dt. Not clamped."""
    motor, gains = (tau, K), (kp, ki)
    return _elementwise(  # type: ignore[no-any-return]
        lambda *a: _ddwmr.law_flatness_voltage(a, motor, gains, precision), (omega, omega_ref, omega_ref_dot, integral)
    )


def switched_current_ref(
    v: ArrayLike, v_ref: ArrayLike, v_ref_dot: ArrayLike, integral: ArrayLike,
    *, C: float, R: float, Kp: float, Ki: float, precision: Precision = "f64",
) -> F64:
    """Eq. 29–30: i* = C·v̇* + v*/R + Kp·e + Ki·∫e with e = v* − v; ``integral`` is ∫e dt."""
    converter, gains = (C, R), (Kp, Ki)
    return _elementwise(  # type: ignore[no-any-return]
        lambda *a: _ddwmr.law_switched_current_ref(a, converter, gains, precision), (v, v_ref, v_ref_dot, integral)
    )


def switched_u(i: ArrayLike, i_star: ArrayLike) -> F64:
    """Eq. 28: u = ½(1 − sign(i − i*)) with sign(0) = +1 (u = 0 when i ≥ i*)."""
    return _elementwise(_ddwmr.law_switched_u, (i, i_star))  # type: ignore[no-any-return]


def average_duty(
    v: ArrayLike, v_dot: ArrayLike, v_ref: ArrayLike, v_ref_dot: ArrayLike, v_ref_ddot: ArrayLike,
    integral: ArrayLike, *, L: float, C: float, R: float, E: float, beta2: float, beta1: float, beta0: float,
    precision: Precision = "f64",
) -> F64:
    """Eq. 43: u_av = (LC/E)η + (L/(RE))v̇ + v/E, η = v̈* − β2(v̇ − v̇*) − β1(v − v*) − β0∫(v − v*).
    ``integral`` is ∫(v − v*) dt. Not clamped."""
    converter = (L, C, R, E)
    betas = (beta2, beta1, beta0)
    return _elementwise(  # type: ignore[no-any-return]
        lambda *a: _ddwmr.law_average_duty(a, converter, betas, precision),
        (v, v_dot, v_ref, v_ref_dot, v_ref_ddot, integral),
    )


def average_gains(a2: ArrayLike, xi2: ArrayLike, wn2: ArrayLike) -> tuple[F64, F64, F64]:
    """(β2, β1, β0) = (a2 + 2ξ2ωn2, 2ξ2ωn2·a2 + ωn2², a2·ωn2²)."""
    return _elementwise(_ddwmr.law_average_gains, (a2, xi2, wn2))  # type: ignore[no-any-return]


def flatness_gains(zeta1: ArrayLike, wn1: ArrayLike) -> tuple[F64, F64]:
    """Eq. 25: (kp, ki) = (2ζ1ωn1, ωn1²)."""
    return _elementwise(_ddwmr.law_flatness_gains, (zeta1, wn1))  # type: ignore[no-any-return]


def bezier_psi(t: ArrayLike, t0: float, t1: float) -> F64:
    """ψ(t, t0, t1) of eq. 47: 0 before t0, 1 after t1."""
    t0, t1 = t0, t1
    return _elementwise(lambda t: _ddwmr.law_bezier_psi(t, t0, t1), (t,))  # type: ignore[no-any-return]


def trajectory_eval(trajectory: object, t: ArrayLike) -> tuple[F64, F64, F64, F64]:
    """(v_ref, ω_ref, v̇_ref, ω̇_ref) of a :class:`ddwmr.Trajectory` at times ``t``."""
    arr = np.asarray(t, dtype=np.float64)
    out = _ddwmr.law_trajectory_eval(trajectory, np.ascontiguousarray(arr).reshape(-1))
    return tuple(np.asarray(o).reshape(arr.shape) for o in out)  # type: ignore[return-value]


def paper_reference(t: ArrayLike) -> tuple[F64, F64]:
    """(v_ref, ω_ref) of Table 1 (eq. 45–47) at times ``t``."""
    v, w, _, _ = trajectory_eval(Trajectory.paper(), t)
    return v, w


def sigma_delta(u_av: ArrayLike, state: float = 0.0) -> tuple[F64, float]:
    """First-order sigma-delta over a 1-D duty sequence: s = state + d; u = 1 if s ≥ ½ else 0;
    state = s − u. Returns (u, final state)."""
    arr = np.ascontiguousarray(np.asarray(u_av, dtype=np.float64).reshape(-1))
    u, s = _ddwmr.law_sigma_delta(arr, state)
    return u, s


# --------------------------------------------------------------------------- the measurement chain


def encoder_counts(theta: ArrayLike, *, counts_per_rev: int, mount: str = "motor",
                   gear_ratio: float = 30.0) -> tuple[F64, float]:
    """Encoder counts ⌊θ·N/(2π)⌋ of wheel angles θ [rad] (N counts per wheel revolution:
    ``counts_per_rev`` × ``gear_ratio`` on the "motor" shaft, ``counts_per_rev`` on the "wheel");
    returns (counts as the free-running 32-bit counter register holds them, wrapping modulo 2³²,
    the angle of one count in rad). docs/model.md §9."""
    arr = np.ascontiguousarray(np.asarray(theta, dtype=np.float64).reshape(-1))
    counts, q = _ddwmr.law_encoder_counts(arr, int(counts_per_rev), mount, float(gear_ratio))
    return np.asarray(counts).reshape(np.shape(theta)), float(q)


def adc_read(x: ArrayLike, n: ArrayLike, *, bits: int, full_scale: float, gain: float,
             offset: float = 0.0, noise: float = 0.0) -> F64:
    """What an ADC channel reads for true values ``x`` (SI) with standard normal samples ``n``:
    round((x + offset + noise·n)/q)·q, q = 2·full_scale/(gain·2^bits), saturated at the codes
    (``bits = 0``: not quantised). docs/model.md §9."""
    args = (int(bits), float(full_scale), float(gain), float(offset), float(noise))
    return _elementwise(lambda a, b: _ddwmr.law_adc_read(a, b, *args), (x, n))  # type: ignore[no-any-return]


def gaussian(seed: int, count: int) -> F64:
    """The first ``count`` standard normal samples of the measurement-noise generator seeded
    with ``seed`` (Xoshiro256++ through Box–Muller, as the chain draws them)."""
    return np.asarray(_ddwmr.law_gaussian(int(seed), int(count)))


__all__ = [
    "adc_read",
    "encoder_counts",
    "gaussian",
    "bezier_psi",
    "paper_reference",
    "trajectory_eval",
    "average_duty",
    "average_gains",
    "flatness_gains",
    "flatness_voltage",
    "kinematic_errors",
    "sigma_delta",
    "switched_current_ref",
    "switched_u",
    "wheel_speed_refs",
]
