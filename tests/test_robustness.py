"""Bad requests at run time end in Python exceptions, never in a crash."""

import ddwmr
import numpy as np
import pytest


def test_absurd_run_length_is_a_memory_error_not_a_crash() -> None:
    sim = ddwmr.Simulation()
    with pytest.raises(MemoryError, match="does not fit"):
        sim.run(seconds=1e10)  # 5e14 ticks: allowed, but 28 columns of them fit nowhere
    assert sim.tick == 0  # nothing was stepped


def test_run_length_beyond_the_stated_maximum_is_a_config_error() -> None:
    sim = ddwmr.Simulation()
    longest = r"seconds = 1e\+300: exceeds the longest run, 9007199254740992 ticks"
    with pytest.raises(ddwmr.ConfigError, match=longest) as e:
        sim.run(seconds=1e300)
    assert (e.value.param, e.value.reason) == ("seconds", "too_large")
    e2 = pytest.raises(ddwmr.ConfigError, sim.run, steps=2**63).value
    assert (e2.param, e2.reason) == ("steps", "too_large")
    assert str(e2) == "steps = 9.223372036854776e+18: must be at most 9007199254740992"
    assert ddwmr._ddwmr.MAX_STEPS == 2**53
    assert sim.tick == 0


@pytest.mark.parametrize("kw", [{"seconds": -1.0}, {"seconds": float("nan")}, {"steps": -5}, {"decimate": 0}])
def test_bad_run_arguments_raise_config_error(kw: dict) -> None:
    with pytest.raises(ddwmr.ConfigError):
        ddwmr.Simulation().run(**kw)


def test_seconds_and_steps_together_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="not both"):
        ddwmr.Simulation().run(seconds=0.1, steps=10)


def test_plant_step_rejects_switch_states_outside_unit_interval() -> None:
    p = ddwmr.Plant()
    for bad in (1.5, -0.1, float("nan")):
        with pytest.raises(ValueError, match="u_r"):
            p.step(bad, 0.0)
    assert p.tick == 0
    p.step(1.0, 0.0)
    assert p.tick == 1 and np.isfinite(p.state()["i_r"])
