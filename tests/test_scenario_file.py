"""Scenario files: parsing, validation messages, building, and the CLI front end.

`build()`, `make_simulation()` and the CLI run against the real ddwmr API (short
runs only); test_cli.py covers the same CLI end to end in subprocesses.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import re
from collections.abc import Mapping
from pathlib import Path
from types import SimpleNamespace

import ddwmr
import numpy as np
import pytest
from ddwmr import cli
from ddwmr import experiment as ex
from ddwmr import scenario_file as sf
from ddwmr.report import mask_empty_window

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
DOC = ROOT / "docs" / "scenario-files.md"

MINIMAL = '[trajectory]\npreset = "paper"\n'


def write(tmp_path: Path, text: str, name: str = "x.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_for(tmp_path: Path, text: str) -> sf.ScenarioFileError:
    path = write(tmp_path, text)
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.load(path)
    return info.value


# --------------------------------------------------------------------------- shipped files


def test_nominal_file_is_the_paper_trajectory_without_events() -> None:
    spec = sf.load(SCENARIOS / "nominal.toml")
    assert spec.name == "nominal"
    assert spec.segments == "paper"
    assert spec.events == []
    assert spec.controllers == ("switched", "average")
    assert (spec.plant, spec.rate_hz, spec.seconds) == ("coupled", 50_000, None)


@pytest.mark.parametrize(("name", "quantity", "scale"), [("load-steps", "R", 0.09), ("supply-steps", "E", 0.65)])
def test_step_files_are_tables_2_and_3(name: str, quantity: str, scale: float) -> None:
    spec = sf.load(SCENARIOS / f"{name}.toml")
    assert spec.name == name
    assert spec.events == [
        sf.EventSpec(3.0, quantity, scale, "both"),  # type: ignore[arg-type]
        sf.EventSpec(8.0, quantity, 1.0, "both"),  # type: ignore[arg-type]
        sf.EventSpec(13.0, quantity, scale, "both"),  # type: ignore[arg-type]
    ]


def _doc_example() -> str:
    text = DOC.read_text(encoding="utf-8")
    match = re.search(r"## Full example\s+```toml\n(.*?)```", text, re.DOTALL)
    assert match, "docs/scenario-files.md lost its full example"
    return match.group(1)


def test_documented_full_example_parses(tmp_path: Path) -> None:
    spec = sf.load(write(tmp_path, _doc_example(), "doc.toml"))
    assert spec.name == "right-load-step"
    assert len(spec.segments) == 8
    assert spec.segments[2] == (2.0, 3.0, 0.5, 0.3, 0.0, 0.9)
    assert spec.events[0] == sf.EventSpec(3.0, "R", 0.09, "right")
    assert spec.params == {"r": 0.075, "l": 0.19}
    assert spec.param_parts == {"motor_l": {"K": 0.55}, "buck_r": {"R": 100.0}}
    assert spec.gains == {"switched": {"Kp": 30.0}}
    assert spec.seconds == 16.8


def test_defaults_and_name_from_file_stem(tmp_path: Path) -> None:
    spec = sf.load(write(tmp_path, MINIMAL, "my-case.toml"))
    assert spec.name == "my-case"
    assert spec.controller == "switched"
    assert spec.controllers == ("switched",)
    assert spec.initial_pose == (0.0, 0.0, 0.0)


def test_integral_float_rate_is_accepted(tmp_path: Path) -> None:
    assert sf.load(write(tmp_path, "rate_hz = 5e4\n" + MINIMAL)).rate_hz == 50_000


# --------------------------------------------------------------------------- errors


def test_message_format_matches_the_documented_one(tmp_path: Path) -> None:
    text = MINIMAL + (
        '[[events]]\nt = 1.0\nquantity = "R"\nscale = 0.5\n[[events]]\nt = 2.0\nquantity = "R"\nscale = -0.5\n'
    )
    err = error_for(tmp_path, text)
    assert str(err) == f"{tmp_path / 'x.toml'}: events[1].scale: expected a positive number, got -0.5"
    assert (err.key, err.message) == ("events[1].scale", "expected a positive number, got -0.5")


BAD_FILES: list[tuple[str, str, str, list[str]]] = [
    # (id, file text, expected key or "", fragments that must be in the message)
    ("malformed", 'name = "x"\nrate_hz = \n' + MINIMAL, "", ["invalid TOML", "line 2"]),
    ("unclosed-string", 'name = "x\n' + MINIMAL, "", ["invalid TOML", "line 1"]),
    (
        "unknown-top",
        'contoller = "both"\n' + MINIMAL,
        "contoller",
        ["unknown key", "did you mean 'controller'"],
    ),
    (
        "unknown-nested",
        MINIMAL + "[params.buck_r]\nRR = 5.0\n",
        "params.buck_r.RR",
        ["did you mean 'R'", "L, C, R, E"],
    ),
    ("unknown-case", MINIMAL + "[params.buck_l]\nr = 5.0\n", "params.buck_l.r", ["did you mean 'R'"]),
    (
        "unknown-event-key",
        MINIMAL + '[[events]]\nt = 1\nquantity = "R"\nscale = 1\nconvertor = "left"\n',
        "events[0].convertor",
        ["did you mean 'converter'"],
    ),
    (
        "negative-R",
        MINIMAL + "[params.buck_r]\nR = -5\n",
        "params.buck_r.R",
        ["expected a positive number", "got -5"],
    ),
    (
        "zero-C",
        MINIMAL + "[params.buck_l]\nC = 0.0\n",
        "params.buck_l.C",
        ["expected a positive number", "got 0.0"],
    ),
    ("negative-tau", MINIMAL + "[params.motor_r]\ntau = -0.02\n", "params.motor_r.tau", ["positive number"]),
    ("negative-gain", MINIMAL + "[gains.average]\nwn2 = -400\n", "gains.average.wn2", ["positive number"]),
    (
        "gain-of-other-controller",
        MINIMAL + "[gains.switched]\na2 = 1\n",
        "gains.switched.a2",
        ["unknown key"],
    ),
    (
        "rate-fraction",
        "rate_hz = 50000.5\n" + MINIMAL,
        "rate_hz",
        ["expected a positive integer (Hz)", "50000.5"],
    ),
    ("rate-zero", "rate_hz = 0\n" + MINIMAL, "rate_hz", ["expected a positive integer (Hz)", "got 0"]),
    ("rate-negative", "rate_hz = -1\n" + MINIMAL, "rate_hz", ["expected a positive integer (Hz)", "got -1"]),
    ("rate-string", 'rate_hz = "50000"\n' + MINIMAL, "rate_hz", ['got "50000" (a string)']),
    ("rate-bool", "rate_hz = true\n" + MINIMAL, "rate_hz", ["got true (a boolean)"]),
    (
        "bad-converter",
        MINIMAL + '[[events]]\nt = 3\nquantity = "R"\nscale = 0.09\nconverter = "middle"\n',
        "events[0].converter",
        ['expected one of "both", "right", "left"', '"middle"'],
    ),
    (
        "bad-quantity",
        MINIMAL + '[[events]]\nt = 3\nquantity = "r"\nscale = 0.09\n',
        "events[0].quantity",
        ['expected one of "R", "E"', "did you mean 'R'"],
    ),
    (
        "event-negative-t",
        MINIMAL + '[[events]]\nt = -1\nquantity = "E"\nscale = 0.5\n',
        "events[0].t",
        [">= 0"],
    ),
    (
        "event-missing-scale",
        MINIMAL + '[[events]]\nt = 3\nquantity = "E"\n',
        "events[0].scale",
        ["missing required key"],
    ),
    (
        "event-clash",
        MINIMAL + '[[events]]\nt = 3\nquantity = "E"\nscale = 0.5\n'
        '[[events]]\nt = 3\nquantity = "E"\nscale = 0.7\nconverter = "left"\n',
        "events[1]",
        ["sets E of the left converter(s) on the same tick as an earlier event", "order would decide"],
    ),
    ("events-not-tables", "events = [1, 2]\n" + MINIMAL, "events[0]", ["expected a table", "got 1"]),
    ("bad-controller", 'controller = "sliding"\n' + MINIMAL, "controller", ['"switched", "average", "both"']),
    ("bad-plant", 'plant = "couple"\n' + MINIMAL, "plant", ["did you mean 'coupled'"]),
    ("seconds-zero", "seconds = 0\n" + MINIMAL, "seconds", ["positive number"]),
    ("pose-length", "initial_pose = [0, 0]\n" + MINIMAL, "initial_pose", ["array of 3 numbers"]),
    ("pose-nan", "initial_pose = [0, nan, 0]\n" + MINIMAL, "initial_pose[1]", ["finite number", "nan"]),
    ("no-trajectory", 'name = "x"\n', "trajectory", ["missing required key"]),
    (
        "trajectory-both",
        '[trajectory]\npreset = "paper"\nsegments = [[0, 1, 0, 0, 0, 0]]\n',
        "trajectory",
        ["exactly one of 'preset' or 'segments'"],
    ),
    ("bad-preset", '[trajectory]\npreset = "figure8"\n', "trajectory.preset", ['expected one of "paper"']),
    (
        "segment-length",
        "[trajectory]\nsegments = [[0, 1, 0, 0.5, 0]]\n",
        "trajectory.segments[0]",
        ["array of 6"],
    ),
    (
        "segment-backwards",
        "[trajectory]\nsegments = [[0, 1, 0, 0.5, 0, 0], [1, 1, 0.5, 0.5, 0, 0]]\n",
        "trajectory.segments[1][1]",
        ["t1 > t0 = 1"],
    ),
    (
        "segment-gap",
        "[trajectory]\nsegments = [[0, 1, 0, 0.5, 0, 0], [1.5, 2, 0.5, 0.5, 0, 0]]\n",
        "trajectory.segments[1][0]",
        ["contiguous", "got 1.5"],
    ),
    (
        "segment-string",
        '[trajectory]\nsegments = [[0, "1", 0, 0.5, 0, 0]]\n',
        "trajectory.segments[0][1]",
        ["finite number", '"1" (a string)'],
    ),
    ("segments-empty", "[trajectory]\nsegments = []\n", "trajectory.segments", ["at least one segment"]),
    (
        "level-rate-not-dividing",
        "rates_hz = [50000, 7000, 50000]\n" + MINIMAL,
        "rates_hz[1]",
        ["divides rate_hz = 50000 into a whole number of ticks", "got 7000"],
    ),
    ("level-rates-length", "rates_hz = [50000, 10000]\n" + MINIMAL, "rates_hz", ["array of 3"]),
    ("level-rate-zero", "rates_hz = [0, 10000, 50000]\n" + MINIMAL, "rates_hz[0]", ["positive integer"]),
    ("td-negative", "td = -0.001\n" + MINIMAL, "td", ["positive number"]),
    ("omega-ref-dot", 'omega_ref_dot = "exact"\n' + MINIMAL, "omega_ref_dot", ['"dirty", "analytic"']),
    ("hysteresis-negative", MINIMAL + "[gains.switched]\nhysteresis = -0.1\n", "gains.switched.hysteresis", [">= 0"]),
]


@pytest.mark.parametrize(("text", "key", "fragments"), [c[1:] for c in BAD_FILES], ids=[c[0] for c in BAD_FILES])
def test_invalid_files_name_file_key_and_expectation(tmp_path: Path, text: str, key: str, fragments: list[str]) -> None:
    err = error_for(tmp_path, text)
    shown = str(err)
    assert shown.startswith(f"{tmp_path / 'x.toml'}: ")
    assert err.key == (key or None)
    if key:
        assert f": {key}: " in shown
    for fragment in fragments:
        assert fragment in shown, shown


def test_missing_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(sf.ScenarioFileError, match="cannot read file"):
        sf.load(tmp_path / "absent.toml")
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00name = 1")
    with pytest.raises(sf.ScenarioFileError, match="not UTF-8"):
        sf.load(path)


def test_error_survives_pickling() -> None:
    err = sf.ScenarioFileError("a.toml", "rate_hz", "expected a positive integer (Hz), got 0")
    again = pickle.loads(pickle.dumps(err))
    assert (str(again), again.key) == (str(err), "rate_hz")
    assert isinstance(again, ValueError)


# --------------------------------------------------------------------------- build (real API)

PAPER = ddwmr.Params()


def build_file(tmp_path: Path, text: str) -> sf.BuiltScenario:
    return sf.build(sf.load(write(tmp_path, text)))


def test_build_the_documented_example(tmp_path: Path) -> None:
    built = build_file(tmp_path, _doc_example())
    assert built.name == "right-load-step"
    assert built.controllers == ("switched", "average")
    assert built.seconds == 16.8
    assert built.scenario.trajectory == ddwmr.Trajectory.paper()  # the doc writes Table 1 out
    assert built.scenario.events == (
        ddwmr.Event(3.0, "R", 0.09, "right"),
        ddwmr.Event(8.0, "R", 1.0, "right"),
    )
    # Only the overridden values change; the rest stay the paper's.
    assert isinstance(built.params, ddwmr.Params)
    assert built.params == PAPER.replace(
        motor_l=PAPER.motor_l.replace(K=0.55), buck_r=PAPER.buck_r.replace(R=100.0)
    )
    assert built.params.motor_l.tau == PAPER.motor_l.tau
    assert built.gains == {"switched": ddwmr.SwitchedGains(Kp=30.0)}  # no average overrides: None
    assert built.options == {"rates_hz": (50_000.0, 10_000.0, 50_000.0), "td": 1e-3, "omega_ref_dot": "dirty"}
    sim = sf.make_simulation(built, "average")
    assert isinstance(sim, ddwmr.Simulation)
    assert (sim.controller, sim.scenario, sim.tick) == ("average", built.scenario, 0)  # type: ignore[attr-defined]
    assert sim.dt == pytest.approx(1 / 50_000)


def test_build_defaults_pass_none(tmp_path: Path) -> None:
    built = build_file(tmp_path, MINIMAL)
    assert built.params is None
    assert built.gains == {}
    assert built.options == {}
    assert built.seconds == ddwmr.Trajectory.paper().duration


@pytest.mark.parametrize("name", sf.BUILTIN_SCENARIOS)
def test_shipped_files_build_the_builtin_scenarios(name: str) -> None:
    # The TOML copies of Tables 2/3 must be exactly what the core's built-ins are.
    built = sf.build(sf.load(SCENARIOS / f"{name}.toml"))
    assert built.scenario == ddwmr.Scenario.builtin(name)


def test_config_error_is_reported_with_file_and_key(tmp_path: Path) -> None:
    # ke = 2 passes the file checks (positive) but gives b < 0 for the paper's K = 0.634;
    # the core names K (it must be below 1/ke), so that is the key the error points at.
    path = write(tmp_path, MINIMAL + "[params.motor_r]\nke = 2.0\n")
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.build(sf.load(path))
    err = info.value
    assert (err.path, err.key) == (str(path), "params.motor_r.K")
    assert err.message.startswith("motor.K = 0.634: gives a negative viscous friction")
    assert str(err) == f"{path}: params.motor_r.K: {err.message}"
    assert isinstance(err.__cause__, ddwmr.ConfigError)
    assert str(err.__cause__) == err.message


# Valid for the file's 20 kHz; at 30 kHz the 4 kHz medium level is 7.5 ticks.
LEVELS_20K = "rate_hz = 20000\nrates_hz = [10000, 4000, 10000]\n" + MINIMAL
NOT_DIVIDING = "rates.medium_hz = 4000: does not divide the base rate into a whole number of ticks"


def test_simulation_config_error_points_at_rate_and_cli_flag(tmp_path: Path) -> None:
    path = write(tmp_path, LEVELS_20K)
    built = sf.build(sf.load(path))
    sf.make_simulation(built, "switched")  # fine at the file's own rate
    faster = dataclasses.replace(built, rate_hz=30_000)
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(faster, "switched")
    assert (info.value.path, info.value.key, info.value.message) == (str(path), "rates_hz[1]", NOT_DIVIDING)
    assert isinstance(info.value.__cause__, ddwmr.ConfigError)
    flagged = dataclasses.replace(faster, overrides={"rate_hz": "--rate"})
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(flagged, "switched")
    assert str(info.value) == f"{path}: rates_hz[1] (with rate_hz set by --rate): {NOT_DIVIDING}"
    # A base rate the core itself rejects is blamed on the flag that set it (the CLI
    # refuses --rate 0 on its own; library callers can still get here).
    zero = dataclasses.replace(built, rate_hz=0, overrides={"rate_hz": "--rate"})
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(zero, "switched")
    assert str(info.value) == f"{path}: rate_hz (set by --rate): rate_hz = 0: must be positive"


SHORT_SEGMENT = "[trajectory]\nsegments = [[0, 0.05, 0, 0.1, 0, 0], [0.05, 1, 0.1, 0.1, 0, 0]]\n"


def test_segment_shorter_than_a_tick_is_reported_against_the_file(tmp_path: Path) -> None:
    # 0.05 s is less than one tick at 10 Hz: only the core knows the rate and the
    # segments together; it names the segment, which becomes the file key.
    path = write(tmp_path, "rate_hz = 10\n" + SHORT_SEGMENT)
    built = sf.build(sf.load(path))
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(built, "switched")
    assert (info.value.path, info.value.key) == (str(path), "trajectory.segments[0]")
    assert str(info.value) == (
        f"{path}: trajectory.segments[0]: trajectory.segment.duration[0] = 0.05: is shorter than one base tick"
    )
    assert isinstance(info.value.__cause__, ddwmr.ConfigError)
    sf.make_simulation(dataclasses.replace(built, rate_hz=100), "switched")  # 5 ticks: fine


def test_builtin_config_errors_stay_config_errors() -> None:
    built = sf.builtin("nominal", rate_hz=0)
    with pytest.raises(ddwmr.ConfigError, match=r"^rate_hz = 0: must be positive$") as info:
        sf.make_simulation(built, "switched")
    assert not isinstance(info.value, sf.ScenarioFileError)
    with pytest.raises(ddwmr.ConfigError, match="scenario = 'figure-eight': must be one of nominal"):
        sf.builtin("figure-eight")


@pytest.mark.parametrize(
    ("context", "param", "index", "key"),
    [
        ("params", "buck_r.R", None, "params.buck_r.R"),
        ("params.motor_l", "motor_l.La", None, "params.motor_l.La"),
        ("params", "l", None, "params.l"),
        ("gains.average", "wn2", None, "gains.average.wn2"),
        ("", "rate_hz", None, "rate_hz"),
        ("events[2]", "something.odd", None, "events[2]"),
        ("params.motor_r", "motor.K", None, "params.motor_r.K"),
        ("", "rates.medium_hz", None, "rates_hz[1]"),
        ("events", "event.scale", 2, "events[2].scale"),
        ("trajectory.segments", "trajectory.segments", 3, "trajectory.segments[3]"),
        ("", "td", None, "td"),
        ("", None, None, ""),
    ],
)
def test_file_key(context: str, param: str | None, index: int | None, key: str) -> None:
    # The core's ConfigError attributes (param, index), not its message, locate the file key.
    assert sf._file_key(context, param, index) == key


def test_config_error_attributes_locate_the_key(tmp_path: Path) -> None:
    # The key comes from the attributes: a scale rejected in event 1 points at events[1].scale.
    path = write(tmp_path, MINIMAL)
    spec = sf.load(path)
    # An EventSpec (a ddwmr.Event) is validated when built; this stand-in is not.
    unchecked = SimpleNamespace(t=2.0, quantity="E", scale=-1.0, converter="both")
    bad = dataclasses.replace(spec, events=[sf.EventSpec(1.0, "R", 0.5), unchecked])
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.build(bad)
    cause = info.value.__cause__
    assert isinstance(cause, ddwmr.ConfigError)
    assert (cause.param, cause.index, cause.value, cause.reason) == ("event.scale", 1, -1.0, "negative")
    assert info.value.key == "events[1].scale"


# --------------------------------------------------------------------------- CLI front end


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("ddwmr: error: ")
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("rate_hz = \n", ["invalid TOML", "line 1"]),
        ('contoller = "both"\n' + MINIMAL, ["contoller", "did you mean 'controller'"]),
        (MINIMAL + "[params.buck_r]\nR = -5\n", ["params.buck_r.R", "expected a positive number, got -5"]),
        ("rate_hz = 0\n" + MINIMAL, ["rate_hz", "positive integer"]),
        ("rate_hz = -1\n" + MINIMAL, ["rate_hz", "positive integer"]),
    ],
)
def test_cli_rejects_bad_files_before_building_anything(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], text: str,
    fragments: list[str],
) -> None:
    # The file is validated completely before any ddwmr object is built.
    monkeypatch.setattr(sf, "build", lambda *a: pytest.fail("ddwmr objects were built before the file was validated"))
    path = write(tmp_path, text)
    assert cli.main(["run", str(path)]) == 2
    line = one_error_line(capsys)
    assert str(path) in line
    for fragment in fragments:
        assert fragment in line


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "nominal", "--rate", "0"],
        ["run", "nominal", "--rate", "-1"],
        ["run", "nominal", "--rate", "5e4x"],
        ["run", "nominal", "--seconds", "0"],
        ["run", "nominal", "--out", "trace.txt"],
        ["run", "nominal", "--controller", "pid"],
        ["reproduce", "--plant", "ideal"],
        ["frobnicate"],
        ["run"],
    ],
)
def test_cli_usage_errors_are_one_line(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(argv) == 2
    one_error_line(capsys)


def test_cli_unknown_scenario_name(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["run", "figure-eight"]) == 2
    assert "unknown scenario 'figure-eight'" in one_error_line(capsys)


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["reproduce", "--help"]])
def test_help_everywhere(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(argv) == 0
    assert "usage: ddwmr" in capsys.readouterr().out


def test_no_command_prints_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([]) == 2
    assert "reproduce" in capsys.readouterr().err


# --------------------------------------------------------------------------- CLI pipeline (real module, short runs)

# What `ddwmr run` writes per controller: the core's trace minus its per-block duty means.
TRACE_KEYS = sorted(set(ddwmr.Simulation(rate_hz=10_000).run(steps=1)) - ex.DUTY_KEYS)


def test_collector_keeps_full_rate_duty_and_aligned_decimation(monkeypatch: pytest.MonkeyPatch) -> None:
    # Small chunks force many chunk boundaries; save_every = 3 does not divide them.
    monkeypatch.setattr(ex, "CHUNK_STEPS", 35)
    sampling = ex.Sampling(total_steps=1_003, plot_every=10, save_every=3, zoom=(500, 540))

    def sim() -> ddwmr.Simulation:
        return ddwmr.Simulation("switched", rate_hz=10_000, metrics_from=0.0)  # metrics over the whole run

    result = ex.run_sampled(sim(), sampling)
    reference = sim()
    full = reference.run(steps=1_003)
    assert result.saved is not None and set(result.saved) == set(TRACE_KEYS)
    for key in TRACE_KEYS:
        assert np.array_equal(result.saved[key], full[key][::3]), key
        assert np.array_equal(result.plot[key], full[key][::10]), key
    u_r = full["u_r"]
    assert 0 < u_r.mean() < 1  # it does switch in these 0.1 s
    blocks = np.append(u_r[:1_000].reshape(-1, 10).mean(axis=1), u_r[1_000:].mean())
    assert np.allclose(result.plot["duty_r"], blocks)  # from every step, not from the kept ones
    # ... and the same as the core's own per-block duty of a decimated run.
    assert np.allclose(result.plot["duty_r"], sim().run(steps=1_003, decimate=10)["duty_r"])
    assert np.array_equal(result.plot["zoom_u_r"], u_r[500:540])
    assert np.array_equal(result.plot["zoom_t"], full["t"][500:540])
    assert result.metrics == mask_empty_window(reference.metrics())
    assert result.metrics["samples"] > 0


def test_plan_sampling_targets_plot_points() -> None:
    s = ex.plan_sampling(16.8, 50_000)
    assert s.total_steps == 840_000
    assert 20_000 <= s.total_steps // s.plot_every <= 21_000
    assert s.zoom == (200_000, 200_100)  # 2 ms at 4 s
    assert ex.plan_sampling(2.0, 10_000).zoom == (10_000, 10_020)  # mid-run for short runs


def test_cli_run_writes_trace_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, "seconds = 0.3\nrate_hz = 10000\n" + MINIMAL)
    csv, npz, fig = tmp_path / "t.csv", tmp_path / "t.npz", tmp_path / "f.png"
    argv = ["run", str(path), "--controller", "both", "--out", str(csv), "--decimate", "10", "--plot", str(fig)]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "position error RMS [m]" in out and "switched" in out and "average" in out
    header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[0] == "t" and "switched.u_r" in header and "average.x" in header
    assert len(header) == 1 + 2 * (len(TRACE_KEYS) - 1)  # one shared t column
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert table.shape == (300, len(header))  # 3000 steps, every 10th
    assert np.allclose(table[:, 0], np.arange(300) * 10 / 10_000)
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main(["run", "load-steps", "--seconds", "0.2", "--rate", "10000", "--out", str(npz)]) == 0
    with np.load(npz) as data:
        assert set(data.files) == set(TRACE_KEYS)
        assert data["t"].size == 2_000


def test_cli_run_reports_runtime_rejections(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Level rates that the file's base rate allows, broken by --rate.
    path = write(tmp_path, LEVELS_20K)
    assert cli.main(["run", str(path), "--rate", "30000", "--seconds", "0.01"]) == 2
    assert one_error_line(capsys) == f"ddwmr: error: {path}: rates_hz[1] (with rate_hz set by --rate): {NOT_DIVIDING}"
    # A segment that --rate makes shorter than one tick.
    short = write(tmp_path, SHORT_SEGMENT, "short.toml")
    assert cli.main(["run", str(short), "--rate", "10"]) == 2
    assert one_error_line(capsys) == (
        f"ddwmr: error: {short}: trajectory.segments[0]: trajectory.segment.duration[0] = 0.05: "
        "is shorter than one base tick"
    )
    # Built-ins have no file: the core's ConfigError is printed as it is, without a traceback.
    assert cli.main(["rt", "--rate", "3000000000", "--seconds", "0.01", "--no-privileges"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "ddwmr: error: rate_hz = 3000000000: is out of range"


def test_cli_reproduce(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rep"
    assert cli.main(["reproduce", "--seconds", "0.3", "--rate", "10000", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == [
        "load-steps.png",
        "metrics.json",
        "nominal.png",
        "report.md",
        "supply-steps.png",
    ]
    doc = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    pairs = {(r["scenario"], r["controller"]) for r in doc["runs"]}
    assert pairs == {(s, c) for s in sf.BUILTIN_SCENARIOS for c in sf.CONTROLLERS}
    metric_keys = set(ddwmr.Simulation(rate_hz=10_000).metrics())
    assert all(set(r["metrics"]) == metric_keys for r in doc["runs"])
    # 0.3 s is all before the t >= 2 s metrics window: the windowed values are null.
    assert all(r["metrics"]["pos_err_rms"] is None for r in doc["runs"])
    assert doc["meta"]["versions"]["ddwmr"] == ddwmr.__version__
    assert (doc["meta"]["rate_hz"], doc["meta"]["seconds"]) == (10_000, 0.3)
    for name in sf.BUILTIN_SCENARIOS:
        assert doc["meta"]["scenarios"][name] == [dataclasses.asdict(e) for e in ddwmr.Scenario.builtin(name).events]
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| metric | unit | switched | average | better |" in report
    assert "![load-steps](load-steps.png)" in report
    assert "[6/6] supply-steps / average" in captured.err
    assert "position error RMS [m]" in captured.out
    # Only the end error (not windowed) has values in so short a run: one comparison per scenario.
    assert "of 3 ranked comparisons" in captured.out


def trace_of(sim: ddwmr.Simulation, steps: int = 2_000) -> Mapping[str, np.ndarray]:
    return sim.run(steps=steps)


def same_trace(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize(
    ("line", "options"),
    [
        ("rates_hz = [50000, 10000, 5e4]\n", {"rates_hz": (50_000.0, 10_000.0, 50_000.0)}),
        ("td = 0.002\n", {"td": 0.002}),
        ('omega_ref_dot = "analytic"\n', {"omega_ref_dot": "analytic"}),
    ],
)
def test_runtime_knobs_reach_the_simulation(tmp_path: Path, line: str, options: dict[str, object]) -> None:
    built = build_file(tmp_path, line + MINIMAL)
    assert built.options == options
    got = trace_of(sf.make_simulation(built, "switched"))
    # The same as passing the knob directly, and not the same as leaving it out.
    assert same_trace(got, trace_of(ddwmr.Simulation("switched", built.scenario, **options)))  # type: ignore[arg-type]
    assert not same_trace(got, trace_of(ddwmr.Simulation("switched", built.scenario)))


def test_unset_knobs_leave_the_compiled_defaults(tmp_path: Path) -> None:
    text = MINIMAL + "[params.motor_r]\nkm = 1.1\n[gains.switched]\nhysteresis = 0\n"
    spec = sf.load(write(tmp_path, text))
    assert (spec.rates_hz, spec.td, spec.omega_ref_dot) == (None, None, None)
    assert spec.gains == {"switched": {"hysteresis": 0.0}}  # 0 is allowed: the paper's law
    built = sf.build(spec)
    assert built.options == {}
    assert built.params == PAPER.replace(motor_r=PAPER.motor_r.replace(km=1.1))
    assert built.gains == {"switched": ddwmr.SwitchedGains(hysteresis=0.0)}
    expected = ddwmr.Simulation("switched", built.scenario, params=built.params)
    assert same_trace(trace_of(sf.make_simulation(built, "switched")), trace_of(expected))
