"""Values that pass their own checks but make a derived quantity overflow or vanish are rejected
at construction (ConfigError naming the parameter), never a safe state latched a tick later.

Derived: b and J of a motor, 1/L, 1/C, 1/R, 1/E of a converter, r/(2l) of the robot, the PI
gains k_p, k_i, alpha = 1/K3 and K2^2, the betas, dt = 1/rate_hz, the plant's discretisation at
the base rate (per R factor an event or set_scales sets), E times a supply factor, and the
kinematic errors of the initial pose. The open-loop Plant follows the same rules.
"""

from __future__ import annotations

import math

import ddwmr
import pytest

P = ddwmr.Params()


def rejected(fn, *args, **kwargs) -> ddwmr.ConfigError:
    with pytest.raises(ddwmr.ConfigError) as info:
        fn(*args, **kwargs)
    return info.value


@pytest.mark.parametrize(
    ("make", "param", "value", "reason"),
    [
        (lambda: ddwmr.Motor(0.02, 5e-324), "motor.K", 5e-324, "derived_out_of_range"),
        (lambda: ddwmr.Motor(0.02, 0.6, Ra=5e-324), "motor.Ra", 5e-324, "derived_out_of_range"),
        (lambda: ddwmr.AverageGains(wn2=1e308), "wn2", 1e308, "derived_out_of_range"),
        (lambda: ddwmr.SwitchedGains(wn1=1e308), "wn1", 1e308, "derived_out_of_range"),
        (lambda: ddwmr.SwitchedGains(K3=5e-324), "K3", 5e-324, "derived_out_of_range"),
        (lambda: ddwmr.Params(r=1e308), "r", 1e308, "derived_out_of_range"),
        (lambda: ddwmr.Buck(L=1e-2, C=2.2e-4, R=5e-324, E=28), "buck.R", 5e-324, "derived_out_of_range"),
        # The converter alone is fine; its discretisation at the base rate is not.
        (lambda: ddwmr.Simulation(params=P.replace(buck_r=P.buck_r.replace(L=1e-308))), "buck_r.L", 1e-308,
         "not_discretisable"),
        (lambda: ddwmr.Simulation(params=P.replace(buck_l=P.buck_l.replace(C=1e-308))), "buck_l.C", 1e-308,
         "not_discretisable"),
        (lambda: ddwmr.Simulation(params=P.replace(buck_r=P.buck_r.replace(R=1e-300, C=1.0))), "buck_r.R", 1e-300,
         "not_discretisable"),
        (lambda: ddwmr.Simulation(scenario=ddwmr.Scenario(events=(ddwmr.Event(3.0, "R", 1e-300),))), "event.scale",
         1e-300, "not_discretisable"),
        (lambda: ddwmr.Simulation(scenario=ddwmr.Scenario(events=(ddwmr.Event(3.0, "E", 1e308),))), "event.scale",
         1e308, "derived_out_of_range"),
        (lambda: ddwmr.Simulation(initial_pose=(1.7e308, 0.0, 0.0)), "initial_pose.x", 1.7e308,
         "derived_out_of_range"),
        (lambda: ddwmr.Simulation(rate_hz=1e-300), "rate_hz", 1e-300, "not_discretisable"),
    ],
)
def test_derived_quantities_are_checked_at_construction(make, param: str, value: float, reason: str) -> None:
    e = rejected(make)
    assert (e.param, e.value, e.reason) == (param, value, reason), str(e)
    assert str(e).startswith(f"{param}")


def test_the_event_named_is_the_one_that_sets_the_load() -> None:
    events = (ddwmr.Event(1.0, "R", 0.5), ddwmr.Event(3.0, "R", 1e-300, "left"))
    e = rejected(ddwmr.Simulation, scenario=ddwmr.Scenario(events=events))
    assert (e.param, e.index) == ("event.scale", 1)


# ---- the open-loop plant: the same rules ---------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"initial_pose": (math.nan, 0.0, 0.0)}, "initial_pose.x"),
        ({"initial_pose": (0.0, math.inf, 0.0)}, "initial_pose.y"),
        ({"rate_hz": 1e-300}, "rate_hz"),
        ({"rate_hz": 5e-324}, "rate_hz"),
        ({"params": P.replace(buck_r=P.buck_r.replace(L=1e-308))}, "buck_r.L"),
    ],
)
def test_plant_rejects_what_simulation_rejects(kwargs: dict, param: str) -> None:
    assert rejected(ddwmr.Plant, **kwargs).param == param
    assert rejected(ddwmr.Simulation, **kwargs).param == param


def test_plant_set_scales_checks_the_load_it_sets() -> None:
    plant = ddwmr.Plant(rate_hz=20_000)
    e = rejected(plant.set_scales, R=(1e-300, 1.0))
    assert (e.param, e.index, e.value, e.reason) == ("R", 0, 1e-300, "not_discretisable")
    e = rejected(plant.set_scales, E=(1.0, 1e308))
    assert (e.param, e.index, e.reason) == ("E", 1, "derived_out_of_range")
    plant.step(1.0, 1.0)
    state = plant.state()
    assert all(math.isfinite(v) for v in state.values()), state  # nothing was applied
    plant.set_scales(R=(0.09, 1.0), E=(0.0, 1.0))  # a real load step and a lost supply are fine
    plant.step(1.0, 1.0)
    assert all(math.isfinite(v) for v in plant.state().values())


# ---- the class: one extreme value at a time is rejected or runs clean ---------------------

EXTREMES = (5e-324, 1e-300, 1e-150, 1e150, 1e300, 1.7e308)


def _cases() -> list[tuple[str, object]]:
    out: list[tuple[str, object]] = []
    for v in EXTREMES:
        out += [(f"r={v}", lambda v=v: {"params": P.replace(r=v)}), (f"l={v}", lambda v=v: {"params": P.replace(l=v)})]
        for f in ("tau", "K", "ke", "km", "Ra", "La"):
            motor = lambda f=f, v=v: {"params": P.replace(motor_l=P.motor_l.replace(**{f: v}))}  # noqa: E731
            out.append((f"motor_l.{f}={v}", motor))
        for f in ("L", "C", "R", "E"):
            out.append((f"buck_r.{f}={v}", lambda f=f, v=v: {"params": P.replace(buck_r=P.buck_r.replace(**{f: v}))}))
        for f in ("K1", "K2", "K3", "zeta1", "wn1", "Kp", "Ki", "hysteresis"):
            out.append((f"switched.{f}={v}", lambda f=f, v=v: {"gains": ddwmr.SwitchedGains(**{f: v})}))
        for f in ("K1", "K2", "K3", "zeta1", "wn1", "a2", "xi2", "wn2"):
            gains = lambda f=f, v=v: {"controller": "average", "gains": ddwmr.AverageGains(**{f: v})}  # noqa: E731
            out.append((f"average.{f}={v}", gains))
        out += [
            (f"td={v}", lambda v=v: {"td": v}),
            (f"rate={v}", lambda v=v: {"rate_hz": v}),
            (f"pose.y={v}", lambda v=v: {"initial_pose": (0.0, v, 0.0)}),
            (f"event.R={v}", lambda v=v: {"scenario": ddwmr.Scenario(events=(ddwmr.Event(0.001, "R", v),))}),
            (f"event.E={v}", lambda v=v: {"scenario": ddwmr.Scenario(events=(ddwmr.Event(0.001, "E", v),))}),
        ]
    return out


def test_no_single_extreme_value_builds_and_then_faults() -> None:
    latched = []
    for label, kwargs in _cases():
        try:
            options = kwargs()  # the value classes may reject it already
            options.setdefault("rate_hz", 20_000)
            sim = ddwmr.Simulation(**options)
        except ddwmr.ConfigError:
            continue
        sim.run(steps=100, decimate=100, signals=["t"])
        if sim.fault_count:
            latched.append((label, sim.fault_time))
    assert not latched, latched
