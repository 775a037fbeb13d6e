"""Bad requests at run time end in Python exceptions, never in a crash."""

import ddwmr
import numpy as np
import pytest


def test_absurd_run_length_is_a_memory_error_not_a_crash() -> None:
    sim = ddwmr.Simulation()
    with pytest.raises(MemoryError, match="does not fit"):
        sim.run(seconds=1e12)
    assert sim.tick == 0  # nothing was stepped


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
