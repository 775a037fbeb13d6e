"""Scenario files' [truth] table: the plant's own values, the controllers keep the nominal ones."""

from __future__ import annotations

import ddwmr
import ddwmr._ddwmr  # the compiled module must be there
import pytest
from ddwmr import scenario_file as sf

DOC = {"trajectory": {"preset": "paper"}, "rate_hz": 10000, "seconds": 2.5}


def metrics(doc: dict) -> dict[str, float]:
    built = sf.build(sf.parse({**doc, "controller": "switched"}, "t.toml"))
    sim = sf.make_simulation(built, "switched")
    sim.run(steps=round(built.seconds * built.rate_hz), decimate=25_000)
    return sim.metrics()


def test_truth_is_the_simulations_truth_argument() -> None:
    got = metrics({**DOC, "truth": {"l": 0.2, "buck_r": {"L": 9e-3}, "motor_l": {"K": 0.58}}})
    nominal = ddwmr.Params()
    truth = nominal.replace(l=0.2, buck_r=nominal.buck_r.replace(L=9e-3), motor_l=nominal.motor_l.replace(K=0.58))
    sim = ddwmr.Simulation("switched", rate_hz=10000, truth=truth)
    sim.run(steps=25_000, decimate=25_000)
    assert got == sim.metrics()
    # Not the same as telling the controller ([params]), nor as the nominal robot.
    assert got != metrics({**DOC, "params": {"l": 0.2, "buck_r": {"L": 9e-3}, "motor_l": {"K": 0.58}}})
    assert got != metrics(DOC)


def test_truth_starts_from_the_nominal_params() -> None:
    # [params] sets the nominal R; [truth] changes only L; so the plant has both.
    built = sf.build(sf.parse({**DOC, "params": {"buck_r": {"R": 80.0}}, "truth": {"buck_r": {"L": 9e-3}}}, "t"))
    truth = built.options["truth"]
    assert (truth.buck_r.R, truth.buck_r.L) == (80.0, 9e-3)
    assert built.params is not None and built.params.buck_r.L == ddwmr.Params().buck_r.L


def test_truth_errors_name_truth_keys() -> None:
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.build(sf.parse({**DOC, "truth": {"motor_l": {"K": 0.9}}}, "t.toml"))
    assert info.value.key == "truth.motor_l.K" and "negative viscous friction" in info.value.message
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.parse({**DOC, "truth": {"buck_r": {"LL": 1.0}}}, "t.toml")
    assert info.value.key == "truth.buck_r.LL" and "did you mean 'L'?" in info.value.message
