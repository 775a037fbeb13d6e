"""The compiled plant's non-ideal power stage against the independent event-located integration
in ``reference/power_stage.py`` (scipy ``solve_ivp`` with events, rtol 1e-13).

10,000 random wheel cases (5,000 plants x 2 wheels), each a random state and a random switch
sequence of 4 ticks, drawn so that the diode stage crosses the conduction boundary both ways:
freewheeling currents that reach 0 (CCM -> DCM), blocked converters that the switch turns on or
whose output a regenerating motor pulls below -V_F (DCM -> CCM), body-diode currents, outputs
pushed above E + V_F,body, PWM pulses (fractional u), random parameters (0-3x the prototype's,
some synchronous stages, ESR or drops of 0), both plant models, 50 and 10 kHz, scaled loads and
supplies.

Criterion, per case and per state (i, v_C, i_a, omega and the wheel-angle increment of each tick):
max |rust - reference| <= 1e-9 x the state's largest magnitude in that case, never counted below
1 mA / 1 mV / 1 mrad/s (and 1 mrad/s x dt for the angle increment). The angle increments are
recovered from the compiled plant's pose (the exact-arc update inverted), so the check covers
the pose update too.
"""

from __future__ import annotations

import math
import time
from typing import Any

import ddwmr
import numpy as np
from reference.power_stage import Stage, Wheel, simulate

REL = 1e-9
N_PLANTS = 5_000
TICKS = 4
FLOORS = np.array([1e-3, 1e-3, 1e-3, 1e-3])  # A, V, A, rad/s
PROTO = ddwmr.PowerStage.prototype()
FIELDS = ("R_on", "V_F", "R_D", "DCR", "ESR", "V_F_body", "R_D_body")


def random_stage(rng: np.random.Generator) -> Any:
    values = {k: getattr(PROTO, k) * rng.uniform(0.0, 3.0) for k in FIELDS}
    for k in FIELDS:  # exact zeros are their own code paths (no ESR: v = v_C; ideal diode)
        if rng.random() < 0.1:
            values[k] = 0.0
    rectifier = "synchronous" if rng.random() < 0.12 else "diode"
    return ddwmr.PowerStage(rectifier=rectifier, **values)


def random_wheel_case(rng: np.random.Generator, E: float) -> tuple[str, list[float], list[float]]:
    """(kind, [i, v_C, i_a, omega], u per tick)."""
    U = rng.uniform
    frac = lambda: float(U(0.02, 0.98))  # noqa: E731
    any_u = lambda: float(rng.choice([0.0, 1.0, frac()]))  # noqa: E731
    kind = rng.choice(["ccm-dcm", "switch-on", "pulled-low", "body", "pushed-high", "random"],
                      p=[0.3, 0.15, 0.15, 0.08, 0.07, 0.25])
    if kind == "ccm-dcm":  # freewheeling current about to reach 0
        x = [U(0.0, 0.03), U(2.0, 25.0), U(-0.5, 2.0), U(0.0, 40.0)]
        u = [0.0, float(rng.choice([0.0, 1.0])), any_u(), any_u()]
    elif kind == "switch-on":  # blocked, then the switch turns on (DCM -> CCM)
        x = [0.0, U(0.0, 25.0), U(-0.5, 2.0), U(0.0, 40.0)]
        u = [float(rng.choice([1.0, frac()])), 0.0, 0.0, any_u()]
    elif kind == "pulled-low":  # blocked, a regenerating motor pulls the output below -V_F
        x = [0.0, U(-0.3, 0.3), U(0.5, 5.0), U(-80.0, -20.0)]
        u = [0.0, 0.0, 0.0, any_u()]
    elif kind == "body":  # reverse current through the body diode, reaching 0
        x = [U(-0.03, 0.0), U(2.0, 25.0), U(-0.5, 2.0), U(0.0, 40.0)]
        u = [0.0, 0.0, any_u(), any_u()]
    elif kind == "pushed-high":  # blocked near the supply, the motor pushes the output above E + V_F,body
        x = [0.0, E * U(0.97, 1.03), U(-5.0, -0.5), U(30.0, 80.0)]
        u = [0.0, 0.0, 0.0, any_u()]
    else:
        x = [U(-1.0, 3.0), U(-1.0, 30.0), U(-3.0, 5.0), U(-50.0, 80.0)]
        u = [any_u() for _ in range(TICKS)]
    return str(kind), [float(v) for v in x], u


def reference_wheel(params: Any, side: str, model: str, r_scale: float, e_scale: float) -> Wheel:
    m, b = getattr(params, f"motor_{side}"), getattr(params, f"buck_{side}")
    return Wheel(L=b.L, C=b.C, R=b.R * r_scale, E=b.E * e_scale, tau=m.tau, K=m.K, ke=m.ke,
                 km=m.ke if m.km is None else m.km, Ra=m.Ra, La=m.La, model=model)


def angle_increments(out: dict[str, np.ndarray], r: float, half_track: float) -> np.ndarray:
    """Per tick (dtheta_r, dtheta_l) from the pose: the exact-arc update inverted."""
    x, y, phi = out["x"], out["y"], out["phi"]
    dphi = np.diff(phi)
    h = dphi / 2.0
    sinc = np.where(np.abs(h) < 1e-8, 1.0 - h * h / 6.0, np.sin(h) / np.where(h == 0, 1.0, h))
    heading = phi[:-1] + h
    ds = (np.diff(x) * np.cos(heading) + np.diff(y) * np.sin(heading)) / sinc
    return np.stack([(ds + half_track * dphi) / r, (ds - half_track * dphi) / r], axis=1)


def test_power_stage_matches_event_located_reference() -> None:
    rng = np.random.default_rng(20261213)
    params = ddwmr.Params()
    worst = {"i": 0.0, "vc": 0.0, "ia": 0.0, "omega": 0.0, "dtheta": 0.0}
    worst_case: dict[str, Any] = {}
    kinds: dict[str, int] = {}
    crossings = {"ccm_to_dcm": 0, "dcm_to_ccm_switch": 0, "dcm_to_ccm_diode": 0, "body_diode": 0, "pwm": 0}
    event_mismatch = 0
    t_ref = 0.0
    for n in range(N_PLANTS):
        stage = random_stage(rng)
        model = "design" if rng.random() < 0.15 else "coupled"
        rate = 10_000.0 if rng.random() < 0.3 else 50_000.0
        dt = 1.0 / rate
        R = (float(rng.choice([1.0, 0.09, rng.uniform(0.05, 2.0)])), float(rng.choice([1.0, rng.uniform(0.05, 2.0)])))
        E = (float(rng.choice([1.0, 0.65, rng.uniform(0.5, 1.2)])), float(rng.uniform(0.5, 1.2)))
        plant = ddwmr.Plant(model, params, rate, power_stage=stage)
        plant.set_scales(R=R, E=E)
        wheels = [reference_wheel(params, s, model, R[j], E[j]) for j, s in enumerate("rl")]
        cases = [random_wheel_case(rng, w.E) for w in wheels]
        x0 = [c[1] for c in cases]
        plant.set_state(*[(x0[0][k], x0[1][k]) for k in range(4)])
        u = np.array([[cases[0][2][k], cases[1][2][k]] for k in range(TICKS)], dtype=np.float64)
        out = plant.run(u)
        stats = plant.power_stage_stats()
        dtheta_rust = angle_increments(out, params.r, params.l)
        st = Stage(stage.rectifier, *(getattr(stage, k) for k in FIELDS))
        for j, side in enumerate("rl"):
            kind = cases[j][0]
            kinds[kind] = kinds.get(kind, 0) + 1
            t0 = time.perf_counter()
            ref, dtheta_ref, events = simulate(wheels[j], st, x0[j], list(u[:, j]), dt)
            t_ref += time.perf_counter() - t0
            rust = np.stack([out[f"{s}_{side}"] for s in ("i", "vc", "ia", "omega")], axis=1)
            scale = np.maximum(np.abs(ref).max(axis=0), FLOORS)
            err = (np.abs(rust - ref) / scale).max(axis=0)
            d_scale = max(np.abs(dtheta_ref).max(), 1e-3 * dt)
            d_err = float(np.abs(dtheta_rust[:, j] - dtheta_ref).max() / d_scale)
            for name, e in zip(("i", "vc", "ia", "omega", "dtheta"), [*err, d_err], strict=True):
                if e > worst[name]:
                    worst[name] = float(e)
                    worst_case[name] = (n, side, kind, stage, model, rate, x0[j], list(u[:, j]))
            if stats is not None:
                located = stats["blocking"][j] + stats["unblocking"][j]
                event_mismatch += int(located != events)
                assert stats["degenerate"][j] == 0 and stats["truncated"][j] == 0, (n, side, stats)
                i_ref = ref[:, 0]
                for k in range(TICKS):
                    uk = u[k, j]
                    if i_ref[k] != 0.0 and i_ref[k + 1] == 0.0:
                        crossings["ccm_to_dcm"] += 1
                        if i_ref[k] < 0.0:
                            crossings["body_diode"] += 1
                    if i_ref[k] == 0.0 and i_ref[k + 1] != 0.0:
                        crossings["dcm_to_ccm_switch" if uk > 0.0 else "dcm_to_ccm_diode"] += 1
                    crossings["pwm"] += int(0.0 < uk < 1.0)
    summary = f"worst relative errors {worst}; cases {kinds}; crossings {crossings}; " \
              f"reference integration {t_ref:.1f} s"
    print(summary)
    for name, e in worst.items():
        assert e <= REL, f"{name}: {e:.3e} > {REL:g} in case {worst_case[name]}; {summary}"
    assert sum(kinds.values()) == 2 * N_PLANTS >= 10_000
    # The random cases really cross the conduction boundary both ways, many times.
    for name, count in crossings.items():
        assert count >= 300, f"only {count} {name}: {summary}"
    # Both integrations see the same diode events (the counts of located turn-offs and turn-ons).
    assert event_mismatch == 0, f"{event_mismatch} wheel cases with a different number of diode events"
    assert math.isfinite(t_ref)
