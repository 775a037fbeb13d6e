"""ddwmr.ConfigError carries the core's error as data and survives pickling and process pools."""

from __future__ import annotations

import math
import pickle
from concurrent.futures import ProcessPoolExecutor
from types import SimpleNamespace

import ddwmr
import ddwmr._ddwmr as compiled
import pytest


def raised(fn, *args, **kwargs) -> ddwmr.ConfigError:
    with pytest.raises(ddwmr.ConfigError) as info:
        fn(*args, **kwargs)
    return info.value


def attrs(e: ddwmr.ConfigError) -> tuple:
    return (str(e), e.param, e.index, e.value, e.reason, e.allowed)


def test_class_is_the_compiled_modules_and_a_value_error() -> None:
    assert ddwmr.ConfigError is compiled.ConfigError
    assert ddwmr.ConfigError.__module__ == "ddwmr._ddwmr"
    assert issubclass(ddwmr.ConfigError, ValueError)
    # An error raised with a bare message still has the attributes (None).
    bare = ddwmr.ConfigError("something")
    assert (bare.param, bare.index, bare.value, bare.reason, bare.allowed) == (None,) * 5


def test_numeric_error_attributes() -> None:
    e = raised(ddwmr.Buck, L=1e-2, C=1e-4, R=-5, E=28)
    assert attrs(e) == ("buck.R = -5: must be positive", "buck.R", None, -5.0, "not_positive", None)
    # A motor whose K needs a negative friction (K > 1/ke).
    e = raised(ddwmr.Motor, 0.02, 2.0, ke=1.2)
    assert (e.param, e.value, e.reason) == ("motor.K", 2.0, "negative_friction")


def _event(t: float, quantity: object, scale: float, converter: object = "both") -> SimpleNamespace:
    """Something with an Event's attributes that, unlike ddwmr.Event, is not validated when made."""
    return SimpleNamespace(t=t, quantity=quantity, scale=scale, converter=converter)


def test_table_index_and_wrong_length() -> None:
    # An Event is validated when built (no index: it is not in a table yet) ...
    e = raised(ddwmr.Event, 2.0, "R", math.inf)
    assert (e.param, e.index, e.reason) == ("event.scale", None, "not_finite")
    # ... and a scenario validates each of its events again, naming the entry.
    ok = ddwmr.Event(1.0, "E", 0.65)
    e = raised(ddwmr.Scenario, ddwmr.Trajectory.paper(), (ok, _event(2.0, "R", math.inf)))
    assert (e.param, e.index, e.reason) == ("event.scale", 1, "not_finite")
    assert math.isinf(e.value)
    e = raised(ddwmr.Trajectory, [(0, 1, 0, 0.5, 0, 0), (1, 2, 0.5, 0.5, 0)])
    assert attrs(e) == (
        "trajectory.segments[1] = 5: must have 6 values", "trajectory.segments", 1, 5.0, "wrong_length", None,
    )
    e = raised(ddwmr.Simulation, initial_pose=(0.0, 1.0))
    assert (e.param, e.value, e.reason) == ("initial_pose", 2.0, "wrong_length")


@pytest.mark.parametrize(
    ("call", "param", "given", "allowed"),
    [
        (lambda: ddwmr.Simulation("pid"), "controller", "pid", compiled.CONTROLLERS),
        (lambda: ddwmr.Simulation(plant="ideal"), "plant", "ideal", compiled.PLANTS),
        (lambda: ddwmr.Plant("ideal"), "plant", "ideal", compiled.PLANTS),
        (lambda: ddwmr.Simulation(omega_ref_dot="exact"), "omega_ref_dot", "exact", compiled.OMEGA_REF_DOT),
        (lambda: ddwmr.Scenario.builtin("figure-eight"), "scenario", "figure-eight", compiled.BUILTIN_SCENARIOS),
    ],
)
def test_unknown_names_come_from_the_core(call, param: str, given: str, allowed: tuple[str, ...]) -> None:
    e = raised(call)
    assert (e.param, e.index, e.value, e.reason, e.allowed) == (param, None, given, "unknown_name", allowed)
    assert str(e) == f"{param} = {given!r}: must be one of {', '.join(allowed)}"


def test_unknown_event_names_name_the_event() -> None:
    e = raised(ddwmr.Event, 2.0, "L", 0.5)
    assert (e.param, e.index, e.value, e.allowed) == ("event.quantity", None, "L", ("R", "E"))
    events = (ddwmr.Event(1.0, "E", 0.5), _event(2.0, "L", 0.5))
    e = raised(ddwmr.Scenario, ddwmr.Trajectory.paper(), events)
    assert (e.param, e.index, e.value, e.allowed) == ("event.quantity", 1, "L", ("R", "E"))
    assert str(e) == "event.quantity[1] = 'L': must be one of R, E"


def test_the_names_are_the_core_lists() -> None:
    assert compiled.BUILTIN_SCENARIOS == ("nominal", "load-steps", "supply-steps") == ddwmr.BUILTIN_SCENARIOS
    assert compiled.CONTROLLERS == ("switched", "average")
    assert compiled.QUANTITIES == ("R", "E") and compiled.CONVERTERS == ("both", "right", "left")
    assert "unknown_name" in compiled.REASONS and len(set(compiled.REASONS)) == len(compiled.REASONS)


def test_binding_argument_errors_are_config_errors() -> None:
    sim = ddwmr.Simulation(rate_hz=10_000)
    assert attrs(raised(sim.run, steps=10, decimate=0))[1:] == ("decimate", None, 0.0, "not_positive", None)
    assert raised(sim.run, steps=-1).reason == "negative"
    assert raised(sim.run, seconds=math.nan).reason == "not_finite"
    plant = ddwmr.Plant(rate_hz=10_000)
    e = raised(plant.set_scales, R=(1.0, 0.0))
    assert (e.param, e.index, e.value, e.reason) == ("R", 1, 0.0, "not_positive")
    e = raised(plant.step, 0.0, 2.0)
    assert (e.param, e.value, e.reason) == ("u_l", 2.0, "not_in_unit_interval")
    e = raised(ddwmr.laws.bezier_psi, [0.5], 1.0, 1.0)
    assert (e.param, e.reason) == ("t1", "not_increasing")


def test_pickle_round_trip_keeps_message_and_attributes() -> None:
    for e in (
        raised(ddwmr.Buck, L=1e-2, C=1e-4, R=-5, E=28),
        raised(ddwmr.Simulation, "pid"),
        raised(ddwmr.Trajectory, [(0, 1, 0, 0.5, 0)]),
        ddwmr.ConfigError("bare"),
    ):
        again = pickle.loads(pickle.dumps(e))
        assert type(again) is ddwmr.ConfigError
        assert attrs(again) == attrs(e)


def _fail_in_worker(kind: str) -> None:
    if kind == "number":
        ddwmr.Buck(L=1e-2, C=1e-4, R=-5, E=28)
    ddwmr.Simulation(kind)


@pytest.mark.parametrize(
    ("kind", "param", "reason"), [("number", "buck.R", "not_positive"), ("pid", "controller", "unknown_name")]
)
def test_error_crosses_a_process_pool(kind: str, param: str, reason: str) -> None:
    # Raised in a real worker process, pickled back by concurrent.futures.
    with ProcessPoolExecutor(max_workers=1) as pool:
        future = pool.submit(_fail_in_worker, kind)
        with pytest.raises(ddwmr.ConfigError) as info:
            future.result(timeout=120)
    e = info.value
    assert (e.param, e.reason) == (param, reason)
    assert str(e).startswith(f"{param} = ")
