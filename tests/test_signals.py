"""run(signals=...) keeps only the named trace columns; iter_run streams a run in chunks; the
chunked decimation (TraceDecimator) is decimate() of the whole trace. All bit for bit."""

from __future__ import annotations

import ddwmr
import ddwmr._ddwmr as compiled
import numpy as np
import pytest


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def same(a: dict, b: dict) -> bool:
    return list(a) == list(b) and all(np.array_equal(bits(a[k]), bits(b[k])) for k in a)


def sim() -> ddwmr.Simulation:
    return ddwmr.Simulation("switched", "load-steps", rate_hz=10_000)


def test_the_columns_are_the_records_then_fault_saturation_duty() -> None:
    assert compiled.TRACE_SIGNALS == [*compiled.SIGNALS, "fault", "saturation", "duty_r", "duty_l"]
    assert list(sim().run(steps=3)) == compiled.TRACE_SIGNALS


@pytest.mark.parametrize("every", [1, 7])
def test_signals_keep_only_the_named_columns_in_order(every: int) -> None:
    full = sim().run(steps=3_001, decimate=every)
    names = ["u_l", "t", "duty_r", "fault", "saturation"]
    some = sim().run(steps=3_001, decimate=every, signals=names)
    assert same(some, {k: full[k] for k in names})


def test_signal_names_are_validated() -> None:
    with pytest.raises(ddwmr.ConfigError) as info:
        sim().run(steps=10, signals=["t", "speed"])
    e = info.value
    assert (e.param, e.index, e.value, e.reason) == ("signals", 1, "speed", "unknown_name")
    assert e.allowed == tuple(compiled.TRACE_SIGNALS)
    with pytest.raises(ddwmr.ConfigError) as info:
        sim().run(steps=10, signals=["t", "x", "t"])
    assert (info.value.index, info.value.value, info.value.reason) == (2, "t", "repeated")
    with pytest.raises(ddwmr.ConfigError) as info:
        sim().run(steps=10, signals=[])
    assert info.value.reason == "empty"
    s = sim()
    with pytest.raises(TypeError, match=r"signals\[0\] must be a string, got int"):
        s.run(steps=10, signals=[3])
    assert s.tick == 0  # nothing stepped


@pytest.mark.parametrize(("steps", "chunk", "every"), [(10_007, 1_000, 1), (10_007, 1_000, 7), (999, 5_000, 10)])
def test_iter_run_is_run_in_pieces(steps: int, chunk: int, every: int) -> None:
    whole = sim().run(steps=steps, decimate=every, signals=["t", "x", "duty_l"])
    s = sim()
    it = s.iter_run(steps=steps, chunk_steps=chunk, decimate=every, signals=["t", "x", "duty_l"])
    assert it.remaining == steps
    pieces = list(it)
    rounded = -(-chunk // every) * every  # chunks are whole windows
    assert [len(p["t"]) for p in pieces[:-1]] == [rounded // every] * (len(pieces) - 1)
    assert sum(len(p["t"]) for p in pieces) == len(whole["t"])
    assert same({k: np.concatenate([p[k] for p in pieces]) for k in whole}, whole)
    assert it.remaining == 0 and s.tick == steps
    assert list(it) == []


def test_iter_run_defaults_and_arguments() -> None:
    s = ddwmr.Simulation(rate_hz=10_000)
    it = s.iter_run(seconds=12.0)  # default chunks: 50 000 ticks
    assert [len(c["t"]) for c in it] == [50_000, 50_000, 20_000]
    with pytest.raises(ddwmr.ConfigError, match="chunk_steps"):
        s.iter_run(steps=10, chunk_steps=0)
    with pytest.raises(ValueError, match="not both"):
        s.iter_run(seconds=1.0, steps=10)


@pytest.mark.parametrize("every", [1, 3, 10, 2_000])
def test_chunked_decimation_is_decimate_of_the_whole(every: int) -> None:
    full = {k: v for k, v in sim().run(steps=2_503).items() if k not in ("duty_r", "duty_l")}
    whole = compiled.decimate(full, every)
    stream = compiled.TraceDecimator(every)
    cuts = [0, 1, 17, 400, 401, 1_999, 2_503]
    parts = [stream.feed({k: v[a:b] for k, v in full.items()}) for a, b in zip(cuts, cuts[1:], strict=False)]
    parts.append(stream.finish())
    assert same({k: np.concatenate([p[k] for p in parts]) for k in whole}, whole)
    assert same(whole, sim().run(steps=2_503, decimate=every))
    other = compiled.TraceDecimator(every)
    other.feed({k: v[:5] for k, v in full.items()})
    with pytest.raises(ValueError, match="first chunk's signals"):
        other.feed({"t": full["t"][:5], "u_r": full["u_r"][:5], "u_l": full["u_l"][:5]})
