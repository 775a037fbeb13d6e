"""ddwmr.experiment: simulations from scenario specs, metrics-only and sampled runs, ensembles."""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import ddwmr
import ddwmr._ddwmr as compiled
import numpy as np
import pytest
from ddwmr import experiment as ex
from ddwmr import scenario_file as sf

RATE = 10_000


def built(seconds: float = 0.3, name: str = "load-steps") -> sf.BuiltScenario:
    return sf.builtin(name, rate_hz=RATE, seconds=seconds)


def same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a)


def same_metrics(a: dict, b: dict) -> bool:
    """Equal, NaN (a metric with no samples in its window) equal to NaN."""
    return a.keys() == b.keys() and all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a)


def test_decimate_is_run_decimate_bit_for_bit() -> None:
    # One implementation: decimating a full-rate trace = decimating while stepping.
    full = ddwmr.Simulation(rate_hz=RATE).run(steps=1_003)
    for every in (1, 7, 10, 1_003, 5_000):
        stepped = ddwmr.Simulation(rate_hz=RATE).run(steps=1_003, decimate=every)
        assert same(compiled.decimate(full, every), stepped), every
    with pytest.raises(ddwmr.ConfigError):
        compiled.decimate(full, 0)
    with pytest.raises(KeyError):
        compiled.decimate({"t": full["t"]}, 2)


def test_both_sampling_paths_give_the_same_plot(monkeypatch: pytest.MonkeyPatch) -> None:
    # Without a saved trace most chunks are decimated while stepping; with one every chunk runs
    # at full rate and is decimated afterwards. The plotted trace must not depend on it.
    monkeypatch.setattr(ex, "CHUNK_STEPS", 40)
    b = built()
    plain = ex.plan_sampling(b.seconds, b.rate_hz, plot_points=200)
    saving = ex.plan_sampling(b.seconds, b.rate_hz, save_every=3, plot_points=200)
    r1 = ex.run_sampled(ex.simulation(b, "switched"), plain)
    r2 = ex.run_sampled(ex.simulation(b, "switched"), saving)
    assert r1.saved is None and r2.saved is not None
    assert same(r1.plot, r2.plot)
    assert r1.metrics.keys() == r2.metrics.keys()
    assert all(r1.metrics[k] == r2.metrics[k] or math.isnan(r1.metrics[k]) for k in r1.metrics)
    assert len(r1.plot["t"]) == -(-plain.total_steps // plain.plot_every)


def test_run_metrics_equals_the_full_run_metrics() -> None:
    b = built(2.5)  # past the 2 s window
    steps = round(b.seconds * b.rate_hz)
    sim = ex.simulation(b, "average")
    sim.run(steps=steps)
    expected = sim.metrics()
    assert ex.run_metrics(ex.simulation(b, "average"), steps) == expected
    assert ex.metrics_of(b, "average") == expected


def test_shifted_start_and_ensemble() -> None:
    b = built()
    offsets = ex.ensemble_offsets(3)
    assert offsets == [0.0, 1e-9, 2e-9]
    assert ex.shifted(b, 1e-9).initial_pose == (1e-9, 0.0, 0.0)
    sampling = ex.plan_sampling(b.seconds, b.rate_hz)
    e = ex.run_ensemble(b, "switched", sampling, offsets)
    assert e.controller == "switched" and len(e.members) == 3
    assert same_metrics(e.members[0], e.first.metrics)
    assert e.faults == [None, None, None]
    steps = sampling.total_steps
    for dx, member in zip(offsets[1:], e.members[1:], strict=True):
        assert same_metrics(member, ex.metrics_of(b, "switched", dx, steps))
    # The first member starts where it is told to.
    assert ex.simulation(b, "switched", 1e-9).step().x == 1e-9


def test_metrics_of_in_a_process_pool() -> None:
    # The sweep API: a pure function of picklable arguments, run in real worker processes.
    b = built(0.2)
    with ProcessPoolExecutor(max_workers=2) as pool:
        futures = [pool.submit(ex.metrics_of, b, c, dx) for c in ("switched", "average") for dx in (0.0, 1e-9)]
        remote = [f.result(timeout=300) for f in futures]
    local = [ex.metrics_of(b, c, dx) for c in ("switched", "average") for dx in (0.0, 1e-9)]
    for r, loc in zip(remote, local, strict=True):
        assert r.keys() == loc.keys()
        assert all(r[k] == loc[k] or (math.isnan(r[k]) and math.isnan(loc[k])) for k in r)


def test_sampling_too_short() -> None:
    with pytest.raises(ex.SamplingError, match="less than one step"):
        ex.plan_sampling(1e-6, RATE)
