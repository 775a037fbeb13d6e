"""Property tests of the closed loop, the laws and the configuration checks (hypothesis).

Each property is one a real bug would break: a non-binary switch state, ``step()`` and ``run()``
diverging, hidden state surviving ``reset()``, a wrong wheel-speed law, NaN/∞ escaping for
valid parameters, errors that do not decay at the rates of the linearised error dynamics, an
invalid value slipping through, or the
plant silently copying/coercing its input. Rates are 10–20 kHz and horizons short so that the
file runs in well under 90 s on two cores.
"""

from __future__ import annotations

import math
import re

import ddwmr
import numpy as np
import pytest
from ddwmr import (
    AverageGains,
    Buck,
    ConfigError,
    Event,
    Motor,
    Params,
    Plant,
    Scenario,
    Simulation,
    SwitchedGains,
    Trajectory,
    laws,
)
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

SIGNALS: tuple[str, ...] = tuple(ddwmr._ddwmr.SIGNALS)
TRACE_SIGNALS: tuple[str, ...] = tuple(ddwmr._ddwmr.TRACE_SIGNALS)
CONTROLLERS = st.sampled_from(("switched", "average"))
BUILTINS = st.sampled_from(ddwmr.BUILTIN_SCENARIOS)
RATES = st.sampled_from((10_000, 20_000))
SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}


def bits(a: object) -> np.ndarray:
    """The float64 bit patterns (so -0.0 ≠ 0.0 and NaN payloads count)."""
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def same_metrics(a: dict[str, float], b: dict[str, float]) -> bool:
    """Equal bit for bit (a metric with no samples in its window is NaN in both)."""
    return a.keys() == b.keys() and all(bits(a[k]) == bits(b[k]) for k in a)


def assert_bit_identical(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].shape == b[k].shape, k
        assert np.array_equal(bits(a[k]), bits(b[k])), f"trace[{k!r}] differs"


def small_pose() -> st.SearchStrategy[tuple[float, float, float]]:
    return st.tuples(st.floats(-0.02, 0.02), st.floats(-0.02, 0.02), st.floats(-0.1, 0.1))


# ---- switch states ---------------------------------------------------------------------------


@settings(max_examples=80, **SETTINGS)
@given(
    controller=CONTROLLERS,
    scenario=BUILTINS,
    start=st.one_of(st.floats(0.0, 16.0), st.sampled_from((2.95, 7.95, 12.95, 16.0))),
    horizon=st.floats(1e-3, 0.5),
    rate=RATES,
    decimate=st.integers(2, 200),
)
def test_switch_states_are_binary(controller, scenario, start, horizon, rate, decimate):
    sim = Simulation(controller, scenario, rate_hz=rate)
    # A decimated prefix (reaching the builtin events at 3, 8, 13 s): every tick's u is binary
    # iff every window mean × window length is a whole number.
    pre = sim.run(seconds=start, decimate=decimate)
    n_pre = sim.tick
    if n_pre:
        counts = np.full(len(pre["duty_r"]), decimate, dtype=np.float64)
        counts[-1] = n_pre - decimate * (len(counts) - 1)
        for k in ("duty_r", "duty_l"):
            assert np.all((pre[k] >= 0.0) & (pre[k] <= 1.0)), k
            ones = pre[k] * counts
            assert np.all(np.abs(ones - np.round(ones)) < 1e-6), k
        for k in ("u_r", "u_l"):
            assert np.isin(pre[k], (0.0, 1.0)).all(), k
    tr = sim.run(seconds=horizon)
    assert len(tr["t"]) > 0
    for k in ("u_r", "u_l"):
        assert np.isin(tr[k], (0.0, 1.0)).all(), f"{k} not in {{0, 1}}: {np.unique(tr[k])}"
    np.testing.assert_array_equal(tr["duty_r"], tr["u_r"])
    np.testing.assert_array_equal(tr["duty_l"], tr["u_l"])
    assert sim.fault_count == 0


# ---- step() ≡ run() ------------------------------------------------------------------------


@settings(max_examples=60, **SETTINGS)
@given(
    controller=CONTROLLERS,
    scenario=BUILTINS,
    start=st.sampled_from((0.0, 0.5, 2.999, 7.9995, 12.9995)),
    n=st.integers(1, 2000),
    split=st.integers(0, 2000),
    pose=small_pose(),
    rate=RATES,
)
def test_step_equals_run_bit_for_bit(controller, scenario, start, n, split, pose, rate):
    a = Simulation(controller, scenario, rate_hz=rate, initial_pose=pose)
    b = Simulation(controller, scenario, rate_hz=rate, initial_pose=pose)
    c = Simulation(controller, scenario, rate_hz=rate, initial_pose=pose)
    for s in (a, b, c):
        s.run(seconds=start, decimate=10_000)
    k0 = a.tick
    recs = [a.step() for _ in range(n)]
    tr = b.run(steps=n)
    assert a.tick == b.tick == k0 + n
    assert a.time == b.time
    assert [r.tick for r in recs] == list(range(k0, k0 + n))
    assert list(tr) == list(TRACE_SIGNALS) == [*SIGNALS, "fault", "saturation", "duty_r", "duty_l"]
    for key in (*SIGNALS, "fault", "saturation"):
        stepped = [float(getattr(r, key)) for r in recs]
        assert np.array_equal(bits(stepped), bits(tr[key])), f"step().{key} != run()[{key!r}]"
    assert np.array_equal(bits(tr["duty_r"]), bits(tr["u_r"]))
    assert np.array_equal(bits(tr["duty_l"]), bits(tr["u_l"]))
    d = recs[-1].as_dict()
    assert all(bits(d[k]) == bits(getattr(recs[-1], k)) for k in SIGNALS)
    assert same_metrics(a.metrics(), b.metrics())
    # A mix of step() and run() is the same stream too.
    m = min(split, n)
    mixed = [c.step() for _ in range(m)]
    rest = c.run(steps=n - m)
    for key in SIGNALS:
        joined = np.concatenate([np.array([getattr(r, key) for r in mixed], dtype=np.float64), rest[key]])
        assert np.array_equal(bits(joined), bits(tr[key])), f"step()×{m} + run() differs in {key}"
    assert same_metrics(c.metrics(), b.metrics())


# ---- determinism and reset ---------------------------------------------------------------


@settings(max_examples=60, **SETTINGS)
@given(
    controller=CONTROLLERS,
    scenario=BUILTINS,
    seconds=st.floats(1e-3, 0.4),
    before_reset=st.floats(0.0, 16.8),
    pose=small_pose(),
    rate=RATES,
)
def test_deterministic_and_reset_reproduces(controller, scenario, seconds, before_reset, pose, rate):
    a = Simulation(controller, scenario, rate_hz=rate, initial_pose=pose)
    b = Simulation(controller, scenario, rate_hz=rate, initial_pose=pose)
    ta = a.run(seconds=seconds)
    tb = b.run(seconds=seconds)
    assert_bit_identical(ta, tb)
    n = len(ta["t"])
    assert np.array_equal(bits(ta["t"]), bits(np.arange(n) * a.dt)), "t must be k·dt exactly"
    ma = a.metrics()
    assert same_metrics(ma, b.metrics())
    # Go further (past events, into later trajectory segments), then reset: nothing survives.
    a.run(seconds=before_reset, decimate=10_000)
    a.reset()
    assert a.tick == 0
    assert a.time == 0.0
    assert_bit_identical(a.run(seconds=seconds), ta)
    assert same_metrics(a.metrics(), ma)
    a.reset()
    recs = [a.step() for _ in range(min(n, 50))]
    for key in ("x", "phi", "omega_r", "v_l", "i_r", "u_r", "u_l"):
        assert np.array_equal(bits([getattr(r, key) for r in recs]), bits(ta[key][: len(recs)])), key


# ---- zero tracking error → reference wheel speeds -----------------------------------------


def assert_within_ulps(actual: np.ndarray, expected: np.ndarray, ulps: int = 2) -> None:
    # The core scales by 1/r instead of dividing by r: equal up to rounding (≤ 2 ulp).
    actual, expected = np.asarray(actual), np.asarray(expected)
    tol = ulps * np.spacing(np.abs(expected))
    assert np.all(np.abs(actual - expected) <= tol), (actual, expected, (actual - expected) / np.spacing(expected))


@settings(max_examples=200, **SETTINGS)
@given(
    v=st.floats(-3.0, 3.0),
    w=st.floats(-10.0, 10.0),
    K1=st.floats(0.01, 100.0),
    K2=st.floats(0.01, 100.0),
    K3=st.floats(0.01, 100.0),
    r=st.floats(0.01, 0.5),
    l=st.floats(0.02, 1.0),
)
def test_zero_error_gives_reference_wheel_speeds_law(v, w, K1, K2, K3, r, l):
    wr, wl = laws.wheel_speed_refs(0.0, 0.0, 0.0, v, w, K1=K1, K2=K2, K3=K3, r=r, l=l)
    assert_within_ulps(wr, (v + l * w) / r)
    assert_within_ulps(wl, (v - l * w) / r)
    # Broadcast over arrays: the same per element.
    vs = np.array([v, -v, 0.5 * v])
    wr_a, wl_a = laws.wheel_speed_refs(np.zeros(3), 0.0, 0.0, vs, w, K1=K1, K2=K2, K3=K3, r=r, l=l)
    assert wr_a.shape == wl_a.shape == (3,)
    assert_within_ulps(wr_a, (vs + l * w) / r)
    assert_within_ulps(wl_a, (vs - l * w) / r)


nonzero_w = st.one_of(st.floats(-3.0, -0.01), st.floats(0.01, 3.0))


@settings(max_examples=80, **SETTINGS)
@given(
    controller=CONTROLLERS,
    v=st.floats(0.05, 1.5),
    w=nonzero_w,
    r=st.floats(0.03, 0.2),
    l=st.floats(0.05, 0.5),
    rate=RATES,
)
def test_zero_error_gives_reference_wheel_speeds_closed_loop(controller, v, w, r, l, rate):
    params = Params(r=r, l=l)
    sim = Simulation(controller, Scenario(Trajectory([(0.0, 5.0, v, v, w, w)])), params=params, rate_hz=rate)
    rec = sim.step()
    assert rec.tick == 0
    assert (rec.e1, rec.e2, rec.e3) == (0.0, 0.0, 0.0)
    assert_within_ulps(rec.omega_r_ref, (v + l * w) / r)
    assert_within_ulps(rec.omega_l_ref, (v - l * w) / r)


# ---- valid parameters never produce NaN/∞ or a fault --------------------------------------

motors = st.builds(Motor, tau=st.floats(0.005, 0.05), K=st.floats(0.3, 0.8))
bucks = st.builds(
    Buck, L=st.floats(5e-3, 20e-3), C=st.floats(100e-6, 470e-6), R=st.floats(20.0, 200.0), E=st.floats(20.0, 36.0)
)
params_st = st.builds(Params, motor_r=motors, motor_l=motors, buck_r=bucks, buck_l=bucks)


@settings(max_examples=200, **SETTINGS)
@given(controller=CONTROLLERS, params=params_st)
def test_valid_params_stay_finite_and_never_fault(controller, params):
    sim = Simulation(controller, "nominal", params=params, rate_hz=20_000, metrics_from=0.0)  # window: the whole run
    tr = sim.run(seconds=1.0)
    assert len(tr["t"]) == 20_000
    for k, col in tr.items():
        assert np.all(np.isfinite(col)), f"{k} not finite for {params}"
    assert sim.fault_count == 0, params
    assert all(math.isfinite(x) for x in sim.metrics().values())


# ---- convergence from an initial pose error ----------------------------------------------
#
# The decay rates are derived in the docstring of `rates` below.
#
# Floors: the switching ripple keeps the errors from reaching 0. Measured over 32 starts in the
# domain below at 20 kHz (the 7 corners/axes and 25 random ones), worst after t = 2 s:
#                                   average    switched
#     |e1|                          1.26e-4    2.77e-3
#     |z|                           4.07e-4    8.86e-3
#     |e2| above its exponential    0.96e-4    3.25e-3
#     position (last 50 ms) above
#     |e2(2 s)|·exp(−8λ)/K2         2.05e-4    1.02e-3 m
# and for |e2(2 s)| > 1e-2 the average's e2(10 s)/(e2(2 s)·exp(−8λ)) was 0.992–1.01 (checked to
# ±10 %; the switched one's e2(10 s) is then at its ripple floor, so only its upper bound is). Each floor
# below is 2× its measured worst. For the fast part over the first 3 s, beyond the response to
# the start from rest: the floor is the worst excess of 60 starts within 1e-4 of zero error,
# 5.7e-3 / 5.1e-3 (the start from rest is itself chaotic at that level: saturated levels, the
# sigma-delta), for the average only until 0.75 s and 4.8e-4 after; the transient constant M is
# the worst (excess − floor)/(‖e(0)‖₁·exp(−μt)) over those and 69 starts across the domain,
# 3.45 / 2.92 (the saturated start, ϑ clamped at E, and the coupling through ω set it). Floors
# and M below are 2× those.

LINE = Scenario(Trajectory([(0.0, 1.0, 0.0, 0.5, 0.0, 0.0), (1.0, 10.0, 0.5, 0.5, 0.0, 0.0)]), name="line")
pose_errors = st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(-0.3, 0.3))
V_LINE = 0.5
# Paper §3.2: (K1, K2, K3, ζ1, ωn1) per hierarchy.
PAPER_UPPER = {"average": (15.0, 2.0, 20.0, 3.0, 20.0), "switched": (3.0, 2.0, 3.0, 0.4, 10.0)}
FLOORS = {  # (e2 above its exponential, position above the lateral prediction), 2× measured
    "average": (1.9e-4, 4.1e-4),
    "switched": (6.5e-3, 2.1e-3),
}
FAST_M = {"average": 6.9, "switched": 5.8}
# (until t, floor) pieces: the start from rest is chaotic at the 5e-3 level for 0.5 s (average).
FAST_FLOOR = {"average": ((0.75, 1.1e-2), (math.inf, 1.0e-3)), "switched": ((math.inf, 1.0e-2),)}


def fast_floor(controller: str, t: np.ndarray) -> np.ndarray:
    pieces = FAST_FLOOR[controller]
    return np.select([t < until for until, _ in pieces], [f for _, f in pieces])


def rates(controller: str) -> tuple[float, float, float]:
    """(λ, a, μ) of the linearised error dynamics, from the paper's gains. The derivation:

    On a straight reference (ω_ref = 0, v_ref = v
    constant), with the inner levels tracking (v, ω) of eq. 6–7 and α = 1/K3, eq. 5 reads

        ė1 = −K1·K2·e1 + ω·(e2 − α·e3)
        ė2 = −ω·e1 − (K2·v/K3)·e2 + (K2·v − 1)·sin e3
        ė3 = −K2·v·e2 − K3·sin e3

    (ė1: −K2·v + K2·v_ref·cos e3 with v = v_ref·cos e3 + K1·e1; ė2: α·(ω_ref − ω) = −(K2·v/K3)·e2
    − sin e3). About e = 0 (ω = O(e)) the Jacobian is

        A = | −K1·K2    0          0      |
            |   0     −K2·v/K3   K2·v − 1 |
            |   0     −K2·v      −K3      |

    with eigenvalues −K1·K2 and the roots of s² + (K3 + K2·v/K3)·s + (K2·v)². On LINE, v = 0.5 m/s
    from t = 1 s and K2 = 2 for both hierarchies, so K2·v = 1: the e2 row decouples and

        e2(t) = e2(t0)·exp(−λ·(t − t0)),  λ = K2·v/K3   (0.05 /s average, K3 = 20; 1/3 /s switched, K3 = 3),

    the slow lateral mode. The other modes decay at K1·K2 (30 and 6 /s) for e1 and K3 (20 and 3 /s)
    for z = e3 + a·e2, a = K2·v/(K3 − λ) (the left eigenvector: ż = −K3·z), unless the wheel-speed
    loops are slower: their error obeys eq. 22, roots of s² + kp·s + ki with kp = 2ζ1ωn1, ki = ωn1²
    (average −3.43 and −116.6 /s; switched −4 ± 9.2j /s). So the fast part |e1| + |z| decays at
    μ = min(K1·K2, K3, slowest wheel-loop rate): 3.43 /s (average), 3 /s (switched). The gains are
    the paper's, written here by hand, while the simulations use the defaults: a changed default
    gain fails these bounds.
    """
    k1, k2, k3, zeta1, wn1 = PAPER_UPPER[controller]
    lam = k2 * V_LINE / k3
    a = k2 * V_LINE / (k3 - lam)
    kp, ki = 2.0 * zeta1 * wn1, wn1 * wn1
    wheel = min(-np.roots([1.0, kp, ki]).real)  # slowest decay of eq. 22
    return lam, a, min(k1 * k2, k3, wheel)


def test_linearised_rates_hand_values() -> None:
    lam, a, mu = rates("average")
    assert lam == pytest.approx(0.05) and a == pytest.approx(1 / 19.95) and mu == pytest.approx(60 - 20 * math.sqrt(8))
    lam, a, mu = rates("switched")
    assert lam == pytest.approx(1 / 3) and a == pytest.approx(0.375) and mu == pytest.approx(3.0)
    # The Jacobian's eigenvalues are those named above.
    for c, expect in (("average", (-30.0, -20.0, -0.05)), ("switched", (-6.0, -3.0, -1 / 3))):
        k1, k2, k3, _, _ = PAPER_UPPER[c]
        jac = np.array([[-k1 * k2, 0, 0], [0, -k2 * V_LINE / k3, k2 * V_LINE - 1], [0, -k2 * V_LINE, -k3]])
        assert sorted(np.linalg.eigvals(jac).real) == pytest.approx(sorted(expect))


def line_trace(controller: str, pose: tuple[float, float, float]) -> tuple[dict[str, np.ndarray], Simulation]:
    sim = Simulation(controller, LINE, rate_hz=20_000, initial_pose=pose)
    tr = sim.run(seconds=10.0)
    assert tr["t"][-1] == pytest.approx(10.0, abs=1e-4)
    assert sim.fault_count == 0
    return tr, sim


pure_position_errors = st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.just(0.0)).filter(
    lambda p: math.hypot(p[0], p[1]) >= 1e-3
)


@settings(max_examples=60, **SETTINGS)
@given(controller=CONTROLLERS, pose=st.one_of(pose_errors, pure_position_errors))
@example(controller="average", pose=(0.0, 0.01, 0.3)).via("heading drives the robot out first")
@example(controller="average", pose=(0.0, 0.05, 0.0)).via("pure lateral offset, the slow mode")
@example(controller="average", pose=(0.0, 0.05, 0.3)).via("largest lateral error")
@example(controller="average", pose=(0.015625, 0.0, 0.0234375)).via("0.12 mm: decay below the ripple of the means")
@example(controller="average", pose=(0.05, 0.0, 0.0)).via("pure along-track: converged to the ripple floor")
@example(controller="average", pose=(0.0, 0.0, 0.0)).via("no initial error")
@example(controller="switched", pose=(0.05, 0.05, 0.3)).via("corner")
@example(controller="switched", pose=(0.0, -0.05, -0.3)).via("corner")
@example(controller="switched", pose=(0.0, 0.0, 0.0)).via("no initial error")
def test_lateral_error_decays_at_the_linearised_rate(controller, pose):
    """For t ≥ 2 s the lateral coordinate e2 stays under e2(2 s)·exp(−λ(t − 2 s)), λ = K2·v/K3 (derived
    in `rates`), plus its ripple floor; where the decay is resolvable (|e2(2 s)| > 1e-2) the average's
    e2(10 s) is that prediction to ±10 %. The position error of the last 50 ms is the
    lateral prediction over K2 plus the floor."""
    tr, _ = line_trace(controller, pose)
    lam, _, _ = rates(controller)
    f2, fpos = FLOORS[controller]
    t, e2 = tr["t"], tr["e2"]
    late = t >= 2.0
    i2 = int(np.argmax(late))
    pred = abs(e2[i2]) * np.exp(-lam * (t[late] - t[i2]))
    over = np.abs(e2[late]) - pred
    worst = int(np.argmax(over))
    assert over[worst] <= f2, f"{controller} {pose}: |e2| = {abs(e2[late][worst]):.4g} at {t[late][worst]:.3f} s, " \
        f"prediction {pred[worst]:.4g} + floor {f2}"
    if controller == "average" and abs(e2[i2]) > 1e-2:  # resolvable: e2(10 s) ≥ 6.7e-3 ≫ its floor
        ratio = abs(e2[-1]) / pred[-1]
        assert 0.9 <= ratio <= 1.1, f"{controller} {pose}: e2(10 s) is {ratio:.4f}× the linearised prediction"
    err = np.hypot(tr["x_ref"] - tr["x"], tr["y_ref"] - tr["y"])
    end = err[-1000:].max()  # the last 50 ms
    assert end <= pred[-1] / PAPER_UPPER[controller][1] + fpos, f"{controller} {pose}: |e| = {end:.4g} m at 10 s"
    if controller == "switched":
        assert end < 0.01  # the bound this replaced
    else:
        # The well-posed halves of the property this replaced, on the same runs.
        m89, m910 = err[(t >= 8.0) & (t < 9.0)].mean(), err[t >= 9.0].mean()
        assert m910 < m89 or m910 < 1e-3, f"pose {pose}: mean [8,9] = {m89:.4g}, [9,10] = {m910:.4g}"
        assert err.max() < 0.1, f"pose {pose}: |e| reached {err.max():.4g} m"
        if pose[2] == 0.0 and math.hypot(pose[0], pose[1]) >= 1e-3:
            assert end < err[0], f"pose {pose}: e(0) = {err[0]:.4g}, e(10 s) = {end:.4g}"


def fast_part(controller: str, pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray, float]:
    """t, |e1| + |z| over the first 3 s from ``pose``, and ‖e(0)‖₁ = |e1(0)| + |e2(0)| + |e3(0)|."""
    sim = Simulation(controller, LINE, rate_hz=20_000, initial_pose=pose)
    tr = sim.run(seconds=3.0)
    assert sim.fault_count == 0
    _, a, _ = rates(controller)
    fast = np.abs(tr["e1"]) + np.abs(tr["e3"] + a * tr["e2"])
    return tr["t"], fast, abs(tr["e1"][0]) + abs(tr["e2"][0]) + abs(tr["e3"][0])


FORCED = {c: fast_part(c, (0.0, 0.0, 0.0))[1] for c in PAPER_UPPER}  # the start from rest alone


@settings(max_examples=60, **SETTINGS)
@given(controller=CONTROLLERS, pose=pose_errors)
@example(controller="average", pose=(0.05, 0.0, 0.0)).via("pure along-track error")
@example(controller="average", pose=(0.05, 0.05, 0.3)).via("corner")
@example(controller="switched", pose=(-0.05, 0.0, 0.0)).via("pure along-track error")
@example(controller="switched", pose=(0.0, -0.05, -0.3)).via("corner")
def test_fast_errors_decay_at_the_linearised_rate(controller, pose):
    """The fast part |e1| + |z| (z = e3 + a·e2, see `rates`) over the first 3 s is the response to
    the start from rest (the same run from zero error, ``FORCED``: the reference accelerates while
    the motors lag) plus the initial error's, which decays at μ = min(K1·K2, K3, slowest wheel-loop
    rate): |e1| + |z| ≤ forced + M·‖e(0)‖₁·exp(−μt) + floor (superposition of the linearisation;
    ‖e(0)‖₁ because during the 1 s ramp K2·v < 1 couples e2 into the fast modes)."""
    t, fast, e0 = fast_part(controller, pose)
    _, _, mu = rates(controller)
    bound = FORCED[controller] + FAST_M[controller] * e0 * np.exp(-mu * t) + fast_floor(controller, t)
    worst = int(np.argmax(fast - bound))
    assert fast[worst] <= bound[worst], (
        f"{controller} {pose}: |e1| + |z| = {fast[worst]:.4g} at {t[worst]:.4f} s, bound {bound[worst]:.4g}"
    )


# ---- invalid configuration values ---------------------------------------------------------

_NUMBER = re.compile(r"[-+]?(?:inf(?:inity)?|nan|\d+(?:\.\d*)?(?:e[-+]?\d+)?|\.\d+(?:e[-+]?\d+)?)", re.I)


def assert_names(err: BaseException, names: tuple[str, ...], value: float) -> None:
    """The message names each of ``names`` (as a word) and contains ``value`` (any formatting)."""
    msg = str(err)
    for name in names:
        assert re.search(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])", msg), (name, msg)
    found = [float(tok) for tok in _NUMBER.findall(msg)]
    if math.isnan(value):
        assert any(math.isnan(f) for f in found), (value, msg)
    else:
        assert value in found, (value, msg)


non_positive = st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan))
BASE_BUCK = {"L": 0.01, "C": 220e-6, "R": 100.0, "E": 28.0}


@settings(max_examples=60, **SETTINGS)
@given(field=st.sampled_from(("L", "C", "R", "E")), value=non_positive)
def test_invalid_buck_rejected(field, value):
    with pytest.raises(ConfigError) as ei:
        Buck(**{**BASE_BUCK, field: value})
    assert_names(ei.value, (field,), value)


@settings(max_examples=60, **SETTINGS)
@given(field=st.sampled_from(("tau", "K", "ke", "Ra", "La")), value=non_positive)
def test_invalid_motor_rejected(field, value):
    base = {"tau": 0.02, "K": 0.6, "ke": 1.2, "Ra": 1.5, "La": 2e-3}
    with pytest.raises(ConfigError) as ei:
        Motor(**{**base, field: value})
    assert_names(ei.value, (field,), value)


@settings(max_examples=20, **SETTINGS)
@given(ke=st.floats(0.5, 3.0), excess=st.floats(1.0001, 10.0))
def test_motor_K_above_one_over_ke_rejected(ke, excess):
    K = excess / ke
    with pytest.raises(ConfigError) as ei:
        Motor(0.02, K, ke=ke)
    assert_names(ei.value, ("K",), K)


@settings(max_examples=30, **SETTINGS)
@given(field=st.sampled_from(("r", "l")), value=non_positive)
def test_invalid_robot_geometry_rejected(field, value):
    with pytest.raises(ConfigError) as ei:
        Params(**{field: value})
    assert_names(ei.value, (field,), value)


SWITCHED_POSITIVE = ("K1", "K2", "K3", "zeta1", "wn1", "Kp", "Ki")
AVERAGE_POSITIVE = ("K1", "K2", "K3", "zeta1", "wn1", "a2", "xi2", "wn2")


@settings(max_examples=80, **SETTINGS)
@given(
    cls_field=st.one_of(
        st.tuples(st.just(SwitchedGains), st.sampled_from(SWITCHED_POSITIVE)),
        st.tuples(st.just(AverageGains), st.sampled_from(AVERAGE_POSITIVE)),
    ),
    value=non_positive,
)
def test_invalid_gain_rejected(cls_field, value):
    cls, field = cls_field
    with pytest.raises(ConfigError) as ei:
        cls(**{field: value})
    assert_names(ei.value, (field,), value)


@settings(max_examples=20, **SETTINGS)
@given(value=st.one_of(st.floats(max_value=-1e-300), st.just(math.inf), st.just(math.nan)))
def test_invalid_hysteresis_rejected(value):
    with pytest.raises(ConfigError) as ei:
        SwitchedGains(hysteresis=value)
    assert_names(ei.value, ("hysteresis",), value)


@settings(max_examples=30, **SETTINGS)
@given(value=non_positive, which=st.sampled_from(("Simulation", "Plant")))
def test_invalid_rate_rejected(value, which):
    with pytest.raises(ConfigError) as ei:
        if which == "Simulation":
            Simulation(rate_hz=value)
        else:
            Plant(rate_hz=value)
    assert_names(ei.value, ("rate_hz",), value)


def test_non_dividing_rate_group_rejected_example():
    with pytest.raises(ConfigError) as ei:
        Simulation(rate_hz=50_000, rates_hz=(3_000, 50_000, 50_000))
    assert_names(ei.value, ("rates", "high_hz"), 3_000.0)


@settings(max_examples=40, **SETTINGS)
@given(
    base=st.sampled_from((10_000, 20_000, 50_000)),
    level=st.integers(0, 2),
    data=st.data(),
)
def test_non_dividing_rate_group_rejected(base, level, data):
    bad = data.draw(st.integers(1, 2 * base).filter(lambda d: base % d != 0), label="bad")
    rates = [float(base)] * 3
    rates[level] = float(bad)
    with pytest.raises(ConfigError) as ei:
        Simulation(rate_hz=base, rates_hz=tuple(rates))
    assert_names(ei.value, ("rates", ("high_hz", "medium_hz", "low_hz")[level]), float(bad))


@settings(max_examples=30, **SETTINGS)
@given(
    t=st.floats(0.0, 20.0),
    scale=st.one_of(st.floats(max_value=0.0), st.just(math.inf), st.just(math.nan)),
    converter=st.sampled_from(("both", "right", "left")),
)
def test_load_event_with_non_positive_scale_rejected(t, scale, converter):
    ok = Event(1.0, "E", 0.65, "both")
    with pytest.raises(ConfigError) as ei:
        Scenario(Trajectory.paper(), (ok, Event(t, "R", scale, converter)))
    assert_names(ei.value, ("scale",), scale)


durations = st.lists(st.floats(0.05, 3.0), min_size=2, max_size=6)


def contiguous(ds: list[float], start: float = 0.0) -> list[tuple[float, ...]]:
    segs, t0 = [], start
    for d in ds:
        segs.append((t0, t0 + d, 0.3, 0.3, 0.1, 0.1))
        t0 += d
    return segs


@settings(max_examples=40, **SETTINGS)
@given(ds=durations, data=st.data())
def test_trajectory_gap_or_overlap_rejected(ds, data):
    j = data.draw(st.integers(1, len(ds) - 1), label="j")
    shift = data.draw(st.one_of(st.floats(1e-6, 1.0), st.floats(-1.0, -1e-6)), label="shift")
    segs = contiguous(ds)
    t0 = segs[j - 1][1] + shift
    assert t0 != segs[j - 1][1]
    segs = segs[:j] + contiguous(ds[j:], start=t0)
    assume(t0 >= 0)  # a negative start is reported as a negative time instead
    with pytest.raises(ConfigError) as ei:
        Trajectory(segs)
    assert_names(ei.value, ("t0",), t0)


@settings(max_examples=40, **SETTINGS)
@given(ds=durations, data=st.data())
def test_trajectory_non_increasing_times_rejected(ds, data):
    j = data.draw(st.integers(0, len(ds) - 1), label="j")
    ds = list(ds)
    ds[j] = data.draw(st.floats(-0.04, 0.0), label="bad duration")
    segs = contiguous(ds)
    assert segs[j][1] <= segs[j][0]
    with pytest.raises(ConfigError) as ei:
        Trajectory(segs)
    assert_names(ei.value, ("t1",), segs[j][1])


# ---- Plant input checking ----------------------------------------------------------------


@settings(max_examples=20, **SETTINGS)
@given(n=st.integers(1, 50), cols=st.integers(0, 6).filter(lambda c: c != 2))
def test_plant_wrong_shape_is_value_error(n, cols):
    plant = Plant(rate_hz=20_000)
    with pytest.raises(ValueError):
        plant.run(np.zeros((n, cols)))
    with pytest.raises(ValueError):
        plant.run(np.zeros(n))
    assert plant.tick == 0


@settings(max_examples=20, **SETTINGS)
@given(n=st.integers(1, 50), dtype=st.sampled_from((np.int64, np.int32, np.float32, np.bool_)))
def test_plant_non_float64_is_type_error(n, dtype):
    plant = Plant(rate_hz=20_000)
    with pytest.raises(TypeError):
        plant.run(np.zeros((n, 2), dtype=dtype))
    assert plant.tick == 0


@settings(max_examples=40, **SETTINGS)
@given(
    n=st.integers(1, 50),
    bad=st.one_of(st.floats(max_value=-1e-300), st.floats(min_value=1.0 + 1e-15), st.just(math.nan)),
    data=st.data(),
)
def test_plant_out_of_range_switch_state_is_value_error(n, bad, data):
    u = np.asarray(data.draw(st.lists(st.sampled_from((0.0, 1.0)), min_size=2 * n, max_size=2 * n)))
    u = u.reshape(n, 2)
    k = data.draw(st.integers(0, 2 * n - 1), label="k")
    u.flat[k] = bad
    plant = Plant(rate_hz=20_000)
    with pytest.raises(ValueError) as ei:
        plant.run(u)
    assert not isinstance(ei.value, TypeError)
    assert plant.tick == 0, "nothing may be stepped before the input is validated"
    # Valid states are accepted (and stepped) with n + 1 samples back.
    u.flat[k] = 0.5
    out = plant.run(u)
    assert plant.tick == n
    assert all(len(v) == n + 1 for v in out.values())
