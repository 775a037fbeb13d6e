"""The Python API and the scenario-file loader apply one set of rules (the core's), when the
objects are built: on the same inputs both accept or both reject."""

from __future__ import annotations

import math
from pathlib import Path

import ddwmr
import pytest
from ddwmr import scenario_file as sf

PAPER = '[trajectory]\npreset = "paper"\n'


def file_ok(tmp_path: Path, text: str) -> bool:
    path = tmp_path / "x.toml"
    path.write_text(text, encoding="utf-8")
    try:
        built = sf.build(sf.load(path))
        for c in built.controllers:
            sf.make_simulation(built, c)
    except sf.ScenarioFileError:
        return False
    return True


def api_ok(make) -> bool:
    try:
        make()
    except (ddwmr.ConfigError, TypeError):
        return False
    return True


def events_toml(events: list[tuple[float, str, float, str]]) -> str:
    return "".join(
        f'[[events]]\nt = {t!r}\nquantity = "{q}"\nscale = {s!r}\nconverter = "{c}"\n' for t, q, s, c in events
    )


def segments_toml(segs: list[tuple[float, ...]]) -> str:
    rows = ", ".join("[" + ", ".join(repr(float(v)) for v in s) + "]" for s in segs)
    return f"[trajectory]\nsegments = [{rows}]\n"


EVENTS: list[tuple[str, list[tuple[float, str, float, str]], int, bool]] = [
    # (case, events, rate, accepted)
    ("same time, same quantity and side", [(3.0, "R", 0.5, "both"), (3.0, "R", 0.6, "left")], 50_000, False),
    ("same time, other quantity", [(3.0, "R", 0.5, "both"), (3.0, "E", 0.6, "both")], 50_000, True),
    ("same time, other side", [(3.0, "R", 0.5, "right"), (3.0, "R", 0.6, "left")], 50_000, True),
    ("one tick at 1 kHz", [(3.0, "E", 0.5, "left"), (2.9996, "E", 0.6, "both")], 1_000, False),
    ("two ticks at 50 kHz", [(3.0, "E", 0.5, "left"), (2.9996, "E", 0.6, "both")], 50_000, True),
    ("supply lost (E scale 0)", [(3.0, "E", 0.0, "both")], 50_000, True),
    ("no load (R scale 0)", [(3.0, "R", 0.0, "both")], 50_000, False),
    ("negative supply", [(3.0, "E", -1.0, "both")], 50_000, False),
    ("negative time", [(-1.0, "E", 0.5, "both")], 50_000, False),
    ("nan time", [(math.nan, "E", 0.5, "both")], 50_000, False),
    ("absurd load", [(3.0, "R", 1e-300, "both")], 50_000, False),
]


@pytest.mark.parametrize(("events", "rate", "accepted"), [c[1:] for c in EVENTS], ids=[c[0] for c in EVENTS])
def test_events(tmp_path: Path, events, rate: int, accepted: bool) -> None:
    def api() -> None:
        sc = ddwmr.Scenario(events=tuple(ddwmr.Event(*e) for e in events))  # type: ignore[arg-type]
        ddwmr.Simulation(scenario=sc, rate_hz=rate)

    text = f"rate_hz = {rate}\n" + PAPER + events_toml(events).replace("nan", "nan")
    assert api_ok(api) == file_ok(tmp_path, text) == accepted


SEGS: list[tuple[str, list[tuple[float, ...]], bool]] = [
    ("contiguous", [(0, 1, 0, 0.5, 0, 0), (1, 2, 0.5, 0.5, 0, 0)], True),
    ("gap of 1e-13 (within 1e-12)", [(0, 1, 0, 0.5, 0, 0), (1 + 1e-13, 2, 0.5, 0.5, 0, 0)], True),
    ("gap of 1e-9", [(0, 1, 0, 0.5, 0, 0), (1 + 1e-9, 2, 0.5, 0.5, 0, 0)], False),
    ("overlap", [(0, 1, 0, 0.5, 0, 0), (0.5, 2, 0.5, 0.5, 0, 0)], False),
    ("backwards", [(0, 1, 0, 0.5, 0, 0), (1, 1, 0.5, 0.5, 0, 0)], False),
    ("negative start", [(-1, 1, 0, 0.5, 0, 0)], False),
]


@pytest.mark.parametrize(("segs", "accepted"), [c[1:] for c in SEGS], ids=[c[0] for c in SEGS])
def test_segments(tmp_path: Path, segs, accepted: bool) -> None:
    assert api_ok(lambda: ddwmr.Trajectory(segs)) == file_ok(tmp_path, segments_toml(segs)) == accepted


@pytest.mark.parametrize(
    ("name", "toml", "accepted"),
    [
        ("ok", '"ok"', True),
        ("  ", '"  "', False),
        ("", '""', False),
        (5, "5", False),
        ("a\x1b[31mb", '"a\\u001b[31mb"', True),  # printed escaped, but a name
    ],
)
def test_names(tmp_path: Path, name: object, toml: str, accepted: bool) -> None:
    api = api_ok(lambda: ddwmr.Scenario(name=name))  # type: ignore[arg-type]
    assert api == file_ok(tmp_path, f"name = {toml}\n" + PAPER) == accepted


def test_an_invalid_event_is_rejected_when_it_is_built() -> None:
    with pytest.raises(ddwmr.ConfigError):
        ddwmr.Event(math.nan, "Q", -1, "nowhere")  # type: ignore[arg-type]


def test_metrics_from_is_checked_when_the_simulation_is_built() -> None:
    for bad in (math.nan, math.inf, -1.0):
        with pytest.raises(ddwmr.ConfigError) as info:
            ddwmr.Simulation(metrics_from=bad)
        assert info.value.param == "metrics_from"
    assert ddwmr.Simulation(metrics_from=0.0).metrics()["samples"] == 0
