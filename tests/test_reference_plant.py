"""Self-tests of the reference plant against an independent ODE solver and hand-computed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference.plant import (
    MODELS,
    OMEGA,
    arc_update,
    default_params,
    discretise,
    motor_friction_inertia,
    simulate_open_loop,
    wheel_args,
    wheel_matrices,
)
from scipy.integrate import solve_ivp

ODE_TOL = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-16}


def _matrices(model: str, R: float) -> tuple[np.ndarray, np.ndarray]:
    args = wheel_args(default_params(), "r")
    args["R"] = R
    return wheel_matrices(model, **args)


def _ode_step(
    A: np.ndarray, B: np.ndarray, x0: np.ndarray, w: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate x' = A x + B w together with z' = x (the running integral) over one held step."""
    n = len(x0)

    def rhs(_t: float, xz: np.ndarray) -> np.ndarray:
        x = xz[:n]
        return np.concatenate([A @ x + B * w, x])

    sol = solve_ivp(rhs, (0.0, dt), np.concatenate([x0, np.zeros(n)]), **ODE_TOL)
    assert sol.success
    return sol.y[:n, -1], sol.y[n:, -1]


def _assert_close(
    actual: np.ndarray, expected: np.ndarray, rel: float, scale: np.ndarray
) -> None:
    # Per-component tolerance relative to that component's typical size: states differ by orders
    # of magnitude (A vs V vs rad/s) and some pass through zero.
    err = np.abs(actual - expected)
    np.testing.assert_array_less(err, np.broadcast_to(rel * scale + 1e-300, err.shape))


@pytest.mark.parametrize("rate_hz", [50_000.0, 10_000.0])
@pytest.mark.parametrize("R", [100.0, 9.0])
@pytest.mark.parametrize("model", MODELS)
def test_discretisation_one_step(model: str, R: float, rate_hz: float) -> None:
    A, B = _matrices(model, R)
    dt = 1.0 / rate_hz
    Phi, Gamma, Psi, Upsilon = discretise(A, B, dt)
    # A non-zero start state exercises every column of Phi and Psi, not just Gamma.
    x0 = np.array([1.3, 12.0, 0.8 if model == "coupled" else 0.0, 7.0])
    w = 28.0
    x_ode, z_ode = _ode_step(A, B, x0, w, dt)
    scale = np.abs(x0) + 1.0
    _assert_close(Phi @ x0 + Gamma * w, x_ode, 1e-11, scale)
    _assert_close(Psi @ x0 + Upsilon * w, z_ode, 1e-11, scale * dt)


@pytest.mark.parametrize("rate_hz", [50_000.0, 10_000.0])
@pytest.mark.parametrize("R", [100.0, 9.0])
@pytest.mark.parametrize("model", MODELS)
def test_discretisation_100_switched_steps(
    model: str, R: float, rate_hz: float
) -> None:
    A, B = _matrices(model, R)
    dt = 1.0 / rate_hz
    Phi, Gamma, Psi, Upsilon = discretise(A, B, dt)
    u = np.random.default_rng(1).integers(0, 2, size=100)
    x_ref = x_ode = np.zeros(4)
    xs, zs = [], []
    for uk in u:
        w = 28.0 * uk
        z_ref = Psi @ x_ref + Upsilon * w
        x_ref = Phi @ x_ref + Gamma * w
        x_ode, z_ode = _ode_step(A, B, x_ode, w, dt)
        xs.append((x_ref, x_ode))
        zs.append((z_ref, z_ode))
    xr, xo = map(np.array, zip(*xs, strict=True))
    zr, zo = map(np.array, zip(*zs, strict=True))
    x_scale = np.abs(xo).max(axis=0) + 1e-12
    _assert_close(xr, xo, 1e-10, x_scale)
    _assert_close(zr, zo, 1e-10, x_scale * dt)
    if model == "design":
        assert np.all(xr[:, 2] == 0.0) and np.all(zr[:, 2] == 0.0)


def test_derived_b_J_by_hand() -> None:
    # Right motor: b = (1.2/0.634 - 1.44)/1.5, J = 0.02*(1.2/0.634)/1.5.
    b, J = motor_friction_inertia(0.02, 0.634, 1.2, 1.2, 1.5)
    assert b == pytest.approx(0.30182965299684544, rel=1e-14)
    assert J == pytest.approx(0.025236593059936908, rel=1e-14)
    # Left motor: b = (1.2/0.580 - 1.44)/1.5, J = 0.02*(1.2/0.580)/1.5.
    b, J = motor_friction_inertia(0.02, 0.580, 1.2, 1.2, 1.5)
    assert b == pytest.approx(0.41931034482758633, rel=1e-14)
    assert J == pytest.approx(0.027586206896551727, rel=1e-14)


def test_negative_friction_rejected() -> None:
    with pytest.raises(ValueError, match="b"):
        motor_friction_inertia(0.02, 1.0, 1.2, 1.2, 1.5)  # K*ke = 1.2 > 1


@pytest.mark.parametrize(("ke", "km"), [(1.2, 1.2), (0.9, 1.4)])
def test_coupled_motor_reproduces_first_order_fit(ke: float, km: float) -> None:
    """Eq. 14 round trip: DC gain omega/v is exactly K; with La -> 0 the mechanical pole is -1/tau."""
    tau, K, Ra = 0.02, 0.634, 1.5
    A, _ = wheel_matrices("coupled", 10e-3, 220e-6, 100.0, tau, K, ke, km, Ra, 2e-3)
    motor = A[2:, 2:]  # [ia, omega] block driven by v through column A[2:, V]
    gain = -np.linalg.solve(motor, A[2:, 1])[1]  # steady state omega for v = 1
    assert gain == pytest.approx(K, rel=1e-13)
    A0, _ = wheel_matrices("coupled", 10e-3, 220e-6, 100.0, tau, K, ke, km, Ra, 1e-9)
    slow = max(np.linalg.eigvals(A0[2:, 2:]).real)
    assert slow == pytest.approx(-1.0 / tau, rel=1e-6)


def test_arc_update_quarter_circle() -> None:
    # Unit radius, counter-clockwise from the origin heading +x: centre (0, 1), ends at (1, 1)
    # heading pi/2.  Chord = 2 sin(pi/4) = sqrt(2) along pi/4, i.e. exactly (1, 1).
    x, y, phi = arc_update(0.0, 0.0, 0.0, math.pi / 2, math.pi / 2)
    assert (float(x), float(y), float(phi)) == pytest.approx(
        (1.0, 1.0, math.pi / 2), abs=1e-15
    )
    # Clockwise, starting at (2, 3) heading +y: centre (3, 3), ends at (3, 4) heading 0.
    x, y, phi = arc_update(2.0, 3.0, math.pi / 2, math.pi / 2, -math.pi / 2)
    assert (float(x), float(y), float(phi)) == pytest.approx((3.0, 4.0, 0.0), abs=1e-15)


def test_arc_update_small_angles_continuous() -> None:
    # Straight line for dphi = 0, and the series branch joins the direct formula smoothly.
    assert tuple(map(float, arc_update(1.0, 2.0, 0.5, 3.0, 0.0))) == pytest.approx(
        (1.0 + 3.0 * math.cos(0.5), 2.0 + 3.0 * math.sin(0.5), 0.5), abs=1e-15
    )
    for dphi in (1e-12, 1.999e-4, 2.001e-4, 1e-3):
        x, y, _ = arc_update(0.0, 0.0, 0.0, 1.0, dphi)
        radius = 1.0 / dphi  # exact circle: x = R sin(dphi), y = R (1 - cos(dphi))
        assert float(x) == pytest.approx(radius * math.sin(dphi), rel=1e-14)
        assert float(y) == pytest.approx(
            2.0 * radius * math.sin(dphi / 2) ** 2, rel=1e-12
        )


@pytest.mark.parametrize("model", MODELS)
def test_open_loop_pose_matches_continuous_kinematics(model: str) -> None:
    """Sign conventions (index 0 = right, omega = r(omega_r - omega_l)/(2l)) against eq. 1-2 solved
    as one ODE.  The arc update is exact only for constant v, omega inside a step, so this is loose."""
    p = default_params()
    rate, n = 10_000.0, 1000
    rng = np.random.default_rng(7)
    # Right switch on more often than left: the robot turns left (phi grows).
    u = np.column_stack([rng.random(n) < 0.8, rng.random(n) < 0.3]).astype(float)
    out = simulate_open_loop(p, model, rate, u)
    A = {s: wheel_matrices(model, **wheel_args(p, s)) for s in ("r", "l")}
    r, half = p["r"], p["l"]

    def rhs(_t: float, s: np.ndarray, wr: float, wl: float) -> np.ndarray:
        xr, xl, (_, _, phi) = s[:4], s[4:8], s[8:]
        v = r * (xr[OMEGA] + xl[OMEGA]) / 2
        return np.concatenate([
            A["r"][0] @ xr + A["r"][1] * wr, A["l"][0] @ xl + A["l"][1] * wl,
            [v * math.cos(phi), v * math.sin(phi), r * (xr[OMEGA] - xl[OMEGA]) / (2 * half)],
        ])  # fmt: skip

    s = np.zeros(11)
    for k in range(n):
        s = solve_ivp(
            rhs, (0, 1 / rate), s, args=(28.0 * u[k, 0], 28.0 * u[k, 1]), **ODE_TOL
        ).y[:, -1]
    assert out["omega_r"][-1] > out["omega_l"][-1] > 0 and out["phi"][-1] > 0
    np.testing.assert_allclose(
        [out["omega_r"][-1], out["v_l"][-1]], [s[OMEGA], s[5]], rtol=1e-10
    )
    np.testing.assert_allclose(
        [out["x"][-1], out["y"][-1], out["phi"][-1]], s[8:], rtol=1e-7
    )


def test_open_loop_layout_and_time() -> None:
    n, rate = 37, 50_000.0
    out = simulate_open_loop(default_params(), "coupled", rate, np.ones((n, 2)))
    assert all(a.shape == (n + 1,) for a in out.values())
    np.testing.assert_array_equal(out["t"], np.arange(n + 1) / rate)
    assert all(out[k][0] == 0.0 for k in out)
    with pytest.raises(ValueError):
        simulate_open_loop(default_params(), "coupled", rate, np.ones((n, 3)))
