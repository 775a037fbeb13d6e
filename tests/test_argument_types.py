"""Arguments of the wrong kind: a TypeError naming the parameter and the type expected; a bool
is never a number; counts have a stated maximum; big values are shown compactly; a simulation
another thread is running is reported as in use."""

from __future__ import annotations

import math
import pickle
import threading

import ddwmr
import numpy as np
import pytest


def type_error(fn, *args, **kwargs) -> str:
    with pytest.raises(TypeError) as info:
        fn(*args, **kwargs)
    return str(info.value)


@pytest.mark.parametrize(
    ("call", "text"),
    [
        (lambda: ddwmr.Params(motor_r=None), "motor_r must be a ddwmr.Motor, got NoneType"),
        (lambda: ddwmr.Params(buck_l=3), "buck_l must be a ddwmr.Buck, got int"),
        (
            lambda: ddwmr.Simulation("switched", 5),
            "scenario must be a ddwmr.Scenario, a built-in scenario's name or None, got int",
        ),
        (lambda: ddwmr.Simulation(params=ddwmr.Buck(1e-2, 1e-4, 10, 28)), "params must be a ddwmr.Params, got Buck"),
        (lambda: ddwmr.Event(1, 1, 0.5), "event.quantity must be a string, got int"),
        (lambda: ddwmr.Event(1, "R", "0.5"), "event.scale must be a real number, got str"),
        (lambda: ddwmr.Scenario(name=5), "name must be a string, got int"),
        (lambda: ddwmr.Trajectory([(0, 1, 0, "x", 0, 0)]), "trajectory.segment.v1[0] must be a real number, got str"),
        (lambda: ddwmr.Simulation(initial_pose="abc"), "initial_pose must be a sequence of 3 numbers, got str"),
        (lambda: ddwmr.Simulation().run(signals="t"), "signals must be a sequence of names (a list of str), got str"),
        (lambda: ddwmr.Simulation().run(steps=1.5), "steps must be an integer, got float"),
    ],
)
def test_type_errors_name_the_parameter_and_the_type(call, text: str) -> None:
    assert type_error(call) == text


@pytest.mark.parametrize(
    ("call", "param"),
    [
        (lambda: ddwmr.Simulation(rate_hz=True), "rate_hz"),
        (lambda: ddwmr.Simulation(initial_pose=(True, 0.0, 0.0)), "initial_pose.x"),
        (lambda: ddwmr.Simulation(td=np.bool_(True)), "td"),
        (lambda: ddwmr.Simulation(metrics_from=False), "metrics_from"),
        (lambda: ddwmr.Motor(True, 0.6), "motor.tau"),
        (lambda: ddwmr.Buck(1e-2, 1e-4, True, 28), "buck.R"),
        (lambda: ddwmr.SwitchedGains(Kp=True), "Kp"),
        (lambda: ddwmr.Event(True, "R", 0.5), "event.t"),
        (lambda: ddwmr.Plant(rate_hz=True), "rate_hz"),
        (lambda: ddwmr.Plant().set_scales(R=(True, 1.0)), "R"),
        (lambda: ddwmr.Plant().step(True, 0.0), "u_r"),
        (lambda: ddwmr.Simulation().run(steps=True), "steps"),
        (lambda: ddwmr.Simulation().run(seconds=True), "seconds"),
        (lambda: ddwmr.Simulation().run(steps=10, decimate=True), "decimate"),
        (lambda: ddwmr.laws.bezier_psi([0.5], 0.0, True), "t1"),
        (lambda: ddwmr._ddwmr.law_flatness_gains(np.ones(1), np.ones(1)) and ddwmr._ddwmr.law_kinematic_errors(
            (np.zeros(1),) * 3, (np.zeros(1),) * 3, True, 3.0), "K2"),
        (lambda: ddwmr.metrics.compute(ddwmr.Simulation(rate_hz=10_000).run(steps=10), t_start=True), "t_start"),
    ],
)
def test_a_bool_is_not_a_number(call, param: str) -> None:
    text = type_error(call)
    assert text.startswith(f"{param} must be ") and text.endswith("got bool"), text


def test_numbers_of_other_kinds_still_work() -> None:
    sim = ddwmr.Simulation(rate_hz=np.int64(20_000), initial_pose=np.zeros(3), td=np.float32(1e-3))
    assert sim.dt == 5e-5
    assert len(sim.run(steps=np.int64(10))["t"]) == 10


def test_counts_have_a_stated_maximum() -> None:
    sim = ddwmr.Simulation(rate_hz=20_000)
    with pytest.raises(ddwmr.ConfigError) as info:
        sim.run(steps=2**63)
    e = info.value
    assert (e.param, e.reason) == ("steps", "too_large")
    assert str(e) == f"steps = 9.223372036854776e+18: must be at most {ddwmr._ddwmr.MAX_STEPS}"
    with pytest.raises(ddwmr.ConfigError, match=r"^steps = -1: must not be negative$"):
        sim.run(steps=-1)
    with pytest.raises(ddwmr.ConfigError, match=r"^steps = -1e\+100: must not be negative$"):
        sim.run(steps=-(10**100))
    assert sim.tick == 0


@pytest.mark.parametrize(
    ("call", "text"),
    [
        (lambda: ddwmr.Buck(L=1e300, C=1, R=-1e300, E=1), "buck.R = -1e+300: must be positive"),
        (lambda: ddwmr.Simulation(rate_hz=10**400), "rate_hz = 1e+400: must be finite"),
        (lambda: ddwmr.Simulation(rate_hz=-(10**300)), "rate_hz = -1e+300: must be positive"),
        (lambda: ddwmr.Motor(5e-324, 0.6), "motor.tau = 5e-324: makes zeta = 1/tau overflow or vanish"),
    ],
)
def test_big_and_small_values_are_shown_compactly(call, text: str) -> None:
    with pytest.raises(ddwmr.ConfigError) as info:
        call()
    assert str(info.value) == text
    assert len(str(info.value)) < 100


def test_new_errors_pickle_with_their_attributes() -> None:
    with pytest.raises(ddwmr.ConfigError) as info:
        ddwmr.Simulation(params=ddwmr.Params(buck_r=ddwmr.Buck(L=1e-308, C=2.2e-4, R=100, E=28)))
    e = info.value
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is ddwmr.ConfigError and type(again).__module__ == "ddwmr._ddwmr"
    assert (str(again), again.param, again.value, again.reason) == (str(e), "buck_r.L", 1e-308, "not_discretisable")


def test_a_simulation_running_in_another_thread_is_reported_in_use() -> None:
    sim = ddwmr.Simulation(rate_hz=50_000)
    started = threading.Event()
    errors: list[BaseException] = []

    def long_run() -> None:
        started.set()
        try:
            sim.run(steps=40_000_000, decimate=40_000_000, signals=["t"])  # seconds of work
        except BaseException as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    worker = threading.Thread(target=long_run)
    worker.start()
    started.wait()
    try:
        for _ in range(200):  # until the run holds the simulation (the GIL is released in it)
            try:
                ddwmr.realtime.run(sim, 1_000, 0.01, privileges=False)
            except RuntimeError as exc:
                message = str(exc)
                break
        else:
            pytest.fail("the simulation was never seen in use")
    finally:
        worker.join()
    assert not errors, errors
    assert message.startswith("the simulation is in use: another thread is running it"), message
    assert "must be a ddwmr.Simulation" not in message
    with pytest.raises(TypeError, match="simulation must be a ddwmr.Simulation, got Plant"):
        ddwmr.realtime.run(ddwmr.Plant(), 1_000, 0.01, privileges=False)
    assert math.isfinite(sim.time)
