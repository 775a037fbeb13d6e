"""Scenario files: parsing, validation messages, building, and the CLI front end.

The compiled module is not needed: `build()` and the CLI are exercised against
`FakeApi`, a small stand-in that follows the public API contract (same names,
same keyword arguments, ConfigError on values it rejects). The real module is
tested end to end in test_cli.py.
"""

from __future__ import annotations

import dataclasses
import json
import pickle
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any, ClassVar

import numpy as np
import pytest
from ddwmr import cli
from ddwmr import scenario_file as sf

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
        ["events[0] already"],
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


# --------------------------------------------------------------------------- stand-in API


class FakeConfigError(ValueError):
    pass


@dataclasses.dataclass(frozen=True)
class FakeMotor:
    tau: float
    K: float
    ke: float = 1.2
    Ra: float = 1.5
    La: float = 2e-3
    km: float | None = None

    def __post_init__(self) -> None:
        # The real module rejects motors whose derived friction would be negative.
        km = self.ke if self.km is None else self.km
        b = (km / self.K - self.ke * km) / self.Ra
        if b < 0:
            raise FakeConfigError(f"motor.ke = {self.ke}: derived friction b = {b:.3g} must be >= 0")

    def replace(self, **kw: float) -> FakeMotor:
        return dataclasses.replace(self, **kw)


@dataclasses.dataclass(frozen=True)
class FakeBuck:
    L: float
    C: float
    R: float
    E: float

    def replace(self, **kw: float) -> FakeBuck:
        return dataclasses.replace(self, **kw)


@dataclasses.dataclass(frozen=True)
class FakeParams:
    r: float = 0.075
    l: float = 0.19
    motor_r: FakeMotor = FakeMotor(0.02, 0.634)
    motor_l: FakeMotor = FakeMotor(0.02, 0.580)
    buck_r: FakeBuck = FakeBuck(10.129e-3, 220e-6, 100, 28)
    buck_l: FakeBuck = FakeBuck(10.6e-3, 220e-6, 100, 28)

    def replace(self, **kw: Any) -> FakeParams:
        return dataclasses.replace(self, **kw)


PAPER_SEGMENTS = [
    (0, 1, 0, 0.5, 0, 0),
    (1, 2, 0.5, 0.5, 0, 0),
    (2, 3, 0.5, 0.3, 0, 0.9),
    (3, 6.5, 0.3, 0.3, 0.9, 0.9),
    (6.5, 9, 0.3, 0.3, 0.9, -0.9),
    (9, 12.5, 0.3, 0.3, -0.9, -0.9),
    (12.5, 15.8, 0.3, 0.3, -0.9, 0),
    (15.8, 16.8, 0.3, 0, 0, 0),
]


class FakeTrajectory:
    def __init__(self, segments: Sequence[tuple[float, ...]]) -> None:
        self.segments = list(segments)
        self.duration = float(self.segments[-1][1])

    @classmethod
    def paper(cls) -> FakeTrajectory:
        return cls(PAPER_SEGMENTS)


@dataclasses.dataclass(frozen=True)
class FakeEvent:
    t: float
    quantity: str
    scale: float
    converter: str = "both"


class FakeScenario:
    TABLES: ClassVar[dict[str, list[FakeEvent]]] = {
        "nominal": [],
        "load-steps": [FakeEvent(3, "R", 0.09), FakeEvent(8, "R", 1.0), FakeEvent(13, "R", 0.09)],
        "supply-steps": [FakeEvent(3, "E", 0.65), FakeEvent(8, "E", 1.0), FakeEvent(13, "E", 0.65)],
    }

    def __init__(self, trajectory: FakeTrajectory, events: list[FakeEvent] | None = None, name: str = "custom") -> None:
        self.trajectory, self.events, self.name = trajectory, list(events or []), name

    @classmethod
    def builtin(cls, name: str) -> FakeScenario:
        if name not in cls.TABLES:
            raise FakeConfigError(f"scenario = {name!r}: unknown")
        return cls(FakeTrajectory.paper(), cls.TABLES[name], name)


TRACE_KEYS = [
    "t",
    "x",
    "y",
    "phi",
    "x_ref",
    "y_ref",
    "phi_ref",
    "e1",
    "e2",
    "e3",
    "omega_r",
    "omega_l",
    "omega_r_ref",
    "omega_l_ref",
    "v_r",
    "v_l",
    "v_r_ref",
    "v_l_ref",
    "i_r",
    "i_l",
    "ia_r",
    "ia_l",
    "u_r",
    "u_l",
]
# Period 5 with 2 ones: duty 0.4 exactly over any multiple of 5 steps.
U_PATTERN = {"switched": (0.4, 5), "average": (0.75, 4)}
FAKE_METRICS = {
    "switched": {
        "pos_err_rms": 0.010,
        "pos_err_max": 0.030,
        "pos_err_end": 0.004,
        "heading_err_max": 0.05,
        "omega_err_rms_r": 0.20,
        "omega_err_rms_l": 0.21,
        "v_err_rms_r": 0.10,
        "v_err_rms_l": 0.11,
        "switch_freq_r": 9_000.0,
        "switch_freq_l": 8_500.0,
    },
    "average": {
        "pos_err_rms": 0.012,
        "pos_err_max": 0.029,
        "pos_err_end": 0.010,
        "heading_err_max": 0.04,
        "omega_err_rms_r": 0.40,
        "omega_err_rms_l": 0.41,
        "v_err_rms_r": 0.30,
        "v_err_rms_l": 0.31,
        "switch_freq_r": 12_000.0,
        "switch_freq_l": 12_500.0,
    },
}


class FakeSimulation:
    def __init__(
        self,
        controller: str = "switched",
        scenario: FakeScenario | None = None,
        params: FakeParams | None = None,
        gains: Any = None,
        plant: str = "coupled",
        rate_hz: int = 50_000,
        initial_pose: tuple[float, float, float] = (0, 0, 0),
        *,
        rates_hz: tuple[float, float, float] | None = None,
        td: float | None = None,
        omega_ref_dot: str = "dirty",
    ) -> None:
        self.rates_hz, self.td, self.omega_ref_dot = rates_hz, td, omega_ref_dot
        if rate_hz > 100_000:
            raise FakeConfigError(f"rate_hz = {rate_hz}: above the 100 kHz the fake supports")
        self.controller, self.scenario, self.params, self.gains = controller, scenario, params, gains
        self.plant, self.rate_hz, self.initial_pose = plant, rate_hz, initial_pose
        self.tick = 0

    def run(self, seconds: float | None = None, steps: int | None = None, decimate: int = 1) -> dict[str, np.ndarray]:
        n = steps if steps is not None else round((seconds or 1.0) * self.rate_hz)
        k = self.tick + np.arange(n)
        self.tick += n
        t = k / self.rate_hz
        trace = {key: np.sin(t + i) for i, key in enumerate(TRACE_KEYS)}
        duty, period = U_PATTERN[self.controller]
        ones = round(duty * period)
        trace["t"] = t
        trace["u_r"] = (k % period < ones).astype(float)
        trace["u_l"] = 1.0 - trace["u_r"]
        out = {key: v[::decimate] for key, v in trace.items()}
        # Like the real run(): the mean u over each kept sample's block of `decimate` ticks.
        for side in ("r", "l"):
            u = trace[f"u_{side}"]
            out[f"duty_{side}"] = np.array([u[i : i + decimate].mean() for i in range(0, n, decimate)])
        return out

    def metrics(self) -> dict[str, float]:
        return {**FAKE_METRICS[self.controller], "samples": float(self.tick)}  # the real one has it too


def make_fake_api() -> SimpleNamespace:
    def gains(**defaults: float) -> Callable[..., SimpleNamespace]:
        def make(**kw: float) -> SimpleNamespace:
            unknown = set(kw) - set(defaults)
            if unknown:
                raise TypeError(f"unexpected keyword {sorted(unknown)}")
            return SimpleNamespace(**{**defaults, **kw})

        return make

    return SimpleNamespace(
        Motor=FakeMotor,
        Buck=FakeBuck,
        Params=FakeParams,
        Trajectory=FakeTrajectory,
        Event=FakeEvent,
        Scenario=FakeScenario,
        Simulation=FakeSimulation,
        ConfigError=FakeConfigError,
        __version__="0.0.0-fake",
        SwitchedGains=gains(K1=3, K2=2, K3=3, zeta1=0.4, wn1=10, Kp=45, Ki=100, hysteresis=0.0),
        AverageGains=gains(K1=15, K2=2, K3=20, zeta1=3, wn1=20, a2=180, xi2=150, wn2=400),
    )


@pytest.fixture
def fake_api(monkeypatch: pytest.MonkeyPatch) -> SimpleNamespace:
    api = make_fake_api()
    monkeypatch.setattr(sf, "load_api", lambda: api)
    return api


# --------------------------------------------------------------------------- build


def test_build_the_documented_example(tmp_path: Path, fake_api: SimpleNamespace) -> None:
    built = sf.build(sf.load(write(tmp_path, _doc_example())), fake_api)  # type: ignore[arg-type]
    assert built.name == "right-load-step"
    assert built.controllers == ("switched", "average")
    assert built.seconds == 16.8
    assert built.scenario.trajectory.segments[7] == (15.8, 16.8, 0.3, 0.0, 0.0, 0.0)
    assert built.scenario.events[1] == FakeEvent(8.0, "R", 1.0, "right")
    assert built.params.motor_l == FakeMotor(0.02, 0.55)
    assert built.params.motor_r == FakeMotor(0.02, 0.634)
    assert built.gains["switched"].Kp == 30.0
    assert built.gains["switched"].Ki == 100
    assert "average" not in built.gains  # no overrides: the paper's gains (None)
    sim = sf.make_simulation(built, "average", fake_api)  # type: ignore[arg-type]
    assert (sim.controller, sim.gains, sim.rate_hz) == ("average", None, 50_000)


def test_build_defaults_pass_none(tmp_path: Path, fake_api: SimpleNamespace) -> None:
    built = sf.build(sf.load(write(tmp_path, MINIMAL)), fake_api)  # type: ignore[arg-type]
    assert built.params is None
    assert built.gains == {}
    assert built.seconds == 16.8


def test_config_error_is_reported_with_file_and_key(tmp_path: Path, fake_api: SimpleNamespace) -> None:
    # ke = 2 passes the file checks (positive) but gives b < 0 for K = 0.634.
    path = write(tmp_path, MINIMAL + "[params.motor_r]\nke = 2.0\n")
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.build(sf.load(path), fake_api)  # type: ignore[arg-type]
    assert str(info.value).startswith(f"{path}: params.motor_r.ke: motor.ke = 2.0: derived friction")
    assert isinstance(info.value.__cause__, FakeConfigError)


def test_simulation_config_error_points_at_rate_and_cli_flag(tmp_path: Path, fake_api: SimpleNamespace) -> None:
    path = write(tmp_path, "rate_hz = 200000\n" + MINIMAL)
    built = sf.build(sf.load(path), fake_api)  # type: ignore[arg-type]
    with pytest.raises(sf.ScenarioFileError, match=r"x\.toml: rate_hz: rate_hz = 200000: above"):
        sf.make_simulation(built, "switched", fake_api)  # type: ignore[arg-type]
    flagged = dataclasses.replace(built, overrides={"rate_hz": "--rate"})
    with pytest.raises(sf.ScenarioFileError, match=r"rate_hz \(set by --rate\)"):
        sf.make_simulation(flagged, "switched", fake_api)  # type: ignore[arg-type]


def test_builtin_config_errors_stay_config_errors(fake_api: SimpleNamespace) -> None:
    built = sf.builtin("nominal", rate_hz=200_000, api=fake_api)  # type: ignore[arg-type]
    with pytest.raises(FakeConfigError):
        sf.make_simulation(built, "switched", fake_api)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("context", "message", "key"),
    [
        ("params", "buck_r.R = -5: must be positive", "params.buck_r.R"),
        ("params.motor_l", "motor_l.La = 0: must be positive", "params.motor_l.La"),
        ("params", "l = 0: must be positive", "params.l"),
        ("gains.average", "wn2 = 0: must be positive", "gains.average.wn2"),
        ("", "rate_hz = 7: does not divide", "rate_hz"),
        ("events[2]", "something odd happened", "events[2]"),
        ("params.motor_r", "motor.K = 0.634: gives a negative viscous friction", "params.motor_r.K"),
        ("", "rates.medium_hz = 7000: does not divide the base rate", "rates_hz[1]"),
        ("events", "event.scale[2] = inf: must be finite", "events[2].scale"),
        ("trajectory.segments", "trajectory.segments[3] has 5 values", "trajectory.segments[3]"),
        ("", "td = -1: must be positive", "td"),
        ("", "no name here", ""),
    ],
)
def test_refine_key(context: str, message: str, key: str) -> None:
    # Message shapes are the core's: "param = value: reason" / "param[index] = value: reason".
    assert sf._refine_key(context, message) == key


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
def test_cli_reports_file_errors_without_the_compiled_module(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragments: list[str]
) -> None:
    # No fake_api fixture: the file must be rejected before ddwmr._ddwmr is imported.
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


# --------------------------------------------------------------------------- CLI pipeline (stand-in)


def test_collector_keeps_full_rate_duty_and_aligned_decimation(monkeypatch: pytest.MonkeyPatch) -> None:
    # Small chunks force many chunk boundaries; save_every = 3 does not divide them.
    monkeypatch.setattr(cli, "CHUNK_STEPS", 35)
    sampling = cli.Sampling(total_steps=1_003, plot_every=10, save_every=3, zoom=(500, 540))
    result = cli.simulate(FakeSimulation("switched", rate_hz=10_000), sampling)
    full = FakeSimulation("switched", rate_hz=10_000).run(steps=1_003)
    assert np.array_equal(result.saved["t"], full["t"][::3])  # type: ignore[index]
    assert np.array_equal(result.plot["t"], full["t"][::10])
    assert np.allclose(result.plot["duty_r"][:-1], 0.4)  # blocks of 10 steps, period 5
    assert result.plot["duty_r"].size == result.plot["t"].size
    assert np.array_equal(result.plot["zoom_u_r"], full["u_r"][500:540])
    assert result.metrics == {**FAKE_METRICS["switched"], "samples": 1_003.0}


def test_plan_sampling_targets_plot_points() -> None:
    s = cli.plan_sampling(16.8, 50_000)
    assert s.total_steps == 840_000
    assert 20_000 <= s.total_steps // s.plot_every <= 21_000
    assert s.zoom == (200_000, 200_100)  # 2 ms at 4 s
    assert cli.plan_sampling(2.0, 10_000).zoom == (10_000, 10_020)  # mid-run for short runs


def test_cli_run_with_stand_in_writes_trace_and_plot(
    tmp_path: Path, fake_api: SimpleNamespace, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, "seconds = 0.5\nrate_hz = 10000\n" + MINIMAL)
    csv, npz, fig = tmp_path / "t.csv", tmp_path / "t.npz", tmp_path / "f.png"
    argv = [
        "run",
        str(path),
        "--controller",
        "both",
        "--out",
        str(csv),
        "--decimate",
        "10",
        "--plot",
        str(fig),
    ]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "position error RMS [m]" in out and "switched" in out and "average" in out
    header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[0] == "t" and "switched.u_r" in header and "average.x" in header
    assert np.loadtxt(csv, delimiter=",", skiprows=1).shape == (500, 1 + 2 * (len(TRACE_KEYS) - 1))
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert cli.main(["run", "load-steps", "--seconds", "0.2", "--rate", "10000", "--out", str(npz)]) == 0
    with np.load(npz) as data:
        assert set(data.files) == set(TRACE_KEYS)
        assert data["t"].size == 2_000


def test_cli_run_reports_runtime_rejections(
    tmp_path: Path, fake_api: SimpleNamespace, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, MINIMAL)
    assert cli.main(["run", str(path), "--rate", "200000"]) == 2
    assert "rate_hz (set by --rate): rate_hz = 200000" in one_error_line(capsys)
    assert cli.main(["run", "nominal", "--rate", "200000"]) == 2
    assert one_error_line(capsys) == "ddwmr: error: rate_hz = 200000: above the 100 kHz the fake supports"


def test_cli_reproduce_with_stand_in(
    tmp_path: Path, fake_api: SimpleNamespace, capsys: pytest.CaptureFixture[str]
) -> None:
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
    assert len(doc["runs"]) == 6
    assert all(set(FAKE_METRICS["switched"]) <= set(r["metrics"]) for r in doc["runs"])
    assert doc["meta"]["versions"]["ddwmr"] == "0.0.0-fake"
    assert doc["meta"]["scenarios"]["load-steps"][0] == {
        "t": 3.0,
        "quantity": "R",
        "scale": 0.09,
        "converter": "both",
    }
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "| metric | unit | switched | average | better |" in report
    assert "![load-steps](load-steps.png)" in report
    assert "[6/6] supply-steps / average" in captured.err
    assert "agrees only in part" in captured.out  # the fake's average wins heading_err_max


def test_runtime_knobs_reach_the_simulation(tmp_path: Path, fake_api: SimpleNamespace) -> None:
    text = (
        'rates_hz = [50000, 10000, 5e4]\ntd = 0.002\nomega_ref_dot = "analytic"\n'
        + MINIMAL
        + "[params.motor_r]\nkm = 1.1\n[gains.switched]\nhysteresis = 0\n"
    )
    spec = sf.load(write(tmp_path, text))
    assert spec.rates_hz == (50_000, 10_000, 50_000)
    assert spec.gains == {"switched": {"hysteresis": 0.0}}  # 0 is allowed: the paper's law
    built = sf.build(spec, fake_api)  # type: ignore[arg-type]
    sim = sf.make_simulation(built, "switched", fake_api)  # type: ignore[arg-type]
    assert (sim.rates_hz, sim.td, sim.omega_ref_dot) == ((50_000.0, 10_000.0, 50_000.0), 0.002, "analytic")
    plain = sf.make_simulation(sf.build(sf.load(write(tmp_path, MINIMAL)), fake_api), "switched", fake_api)  # type: ignore[arg-type]
    assert (plain.rates_hz, plain.td, plain.omega_ref_dot) == (None, None, "dirty")  # compiled defaults
