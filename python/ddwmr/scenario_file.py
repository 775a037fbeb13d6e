"""Scenario files: TOML in, validated `ScenarioSpec` out, then ddwmr objects.

The schema is documented in docs/scenario-files.md. Parsing and validation
(`load`, `parse`) create no ddwmr objects; `build()` then creates them (the
value classes of :mod:`ddwmr.config`) from the validated spec, and
`make_simulation()` a :class:`ddwmr.Simulation`. The option names accepted
(controllers, plants, quantities, converters, built-in scenarios) are the
core's own lists.

Validation is deliberately done *before* anything runs: a typo in the last event
of a 16.8 s, 50 kHz scenario must not surface after the first controller finished.
"""

from __future__ import annotations

import contextlib
import difflib
import json
import math
import os
import stat
import sys
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast

from . import _ddwmr
from .config import (
    AdcChannel,
    AverageGains,
    ConfigError,
    ConverterName,
    Event,
    Params,
    PowerStage,
    Quantity,
    Scenario,
    Sensors,
    SwitchedGains,
    Trajectory,
)
from .simulation import Simulation

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, published as tomli
    import tomli as tomllib

__all__ = [
    "BUILTIN_SCENARIOS",
    "CONTROLLERS",
    "BuiltScenario",
    "EventSpec",
    "ScenarioFileError",
    "ScenarioSpec",
    "build",
    "builtin",
    "load",
    "make_simulation",
    "parse",
]

# The core's option names (one source for every front end).
BUILTIN_SCENARIOS: tuple[str, ...] = _ddwmr.BUILTIN_SCENARIOS
CONTROLLERS: tuple[str, ...] = _ddwmr.CONTROLLERS
CONTROLLER_CHOICES: tuple[str, ...] = (*CONTROLLERS, "both")
PLANTS: tuple[str, ...] = _ddwmr.PLANTS
OMEGA_REF_DOT: tuple[str, ...] = _ddwmr.OMEGA_REF_DOT
PRECISIONS: tuple[str, ...] = _ddwmr.PRECISIONS
QUANTITIES: tuple[str, ...] = _ddwmr.QUANTITIES
CONVERTERS: tuple[str, ...] = _ddwmr.CONVERTERS
TRAJECTORY_PRESETS: tuple[str, ...] = ("paper",)
POWER_STAGE_PRESETS: tuple[str, ...] = ("ideal", "prototype")
RECTIFIERS: tuple[str, ...] = _ddwmr.RECTIFIERS
# Non-ideal components of [power_stage]; the names of ddwmr.PowerStage's fields (all >= 0).
POWER_STAGE_VALUES: tuple[str, ...] = ("R_on", "V_F", "R_D", "DCR", "ESR", "V_F_body", "R_D_body")
POWER_STAGE_KEYS: tuple[str, ...] = ("preset", "rectifier", *POWER_STAGE_VALUES)
SENSORS_PRESETS: tuple[str, ...] = ("ideal", "prototype")
POSE_SOURCES: tuple[str, ...] = _ddwmr.POSE_SOURCES
SPEED_SOURCES: tuple[str, ...] = _ddwmr.SPEED_SOURCES
MOUNTS: tuple[str, ...] = _ddwmr.MOUNTS
# [sensors]: the preset, then the names of ddwmr.Sensors' fields; [sensors.adc_v] and
# [sensors.adc_i] take ddwmr.AdcChannel's.
SENSORS_KEYS: tuple[str, ...] = (
    "preset", "sample_delay", "actuation_delay", "counts_per_rev", "mount", "gear_ratio", "speed",
    "speed_filter", "pose", "adc_v", "adc_i",
)
ADC_KEYS: tuple[str, ...] = ("bits", "full_scale", "gain", "offset", "noise")
MAX_DELAY_TICKS = 15
MAX_ADC_BITS = 32
DEFAULT_RATE_HZ = 50_000

# Parameter names per override table; they mirror the keyword arguments of
# ddwmr.Motor / ddwmr.Buck / ddwmr.Params / the gain classes one to one, so an
# override is passed through unchanged.
GEOMETRY_KEYS: tuple[str, ...] = ("r", "l")
MOTOR_KEYS: tuple[str, ...] = ("tau", "K", "ke", "km", "Ra", "La")
BUCK_KEYS: tuple[str, ...] = ("L", "C", "R", "E")
PART_KEYS: dict[str, tuple[str, ...]] = {
    "motor_r": MOTOR_KEYS,
    "motor_l": MOTOR_KEYS,
    "buck_r": BUCK_KEYS,
    "buck_l": BUCK_KEYS,
}
GAIN_KEYS: dict[str, tuple[str, ...]] = {
    "switched": ("K1", "K2", "K3", "zeta1", "wn1", "Kp", "Ki", "hysteresis"),
    "average": ("K1", "K2", "K3", "zeta1", "wn1", "a2", "xi2", "wn2"),
}
# 0 is meaningful for these (no hysteresis band = the paper's law); all others must be > 0.
NON_NEGATIVE_KEYS: frozenset[str] = frozenset({"hysteresis"})
TOP_KEYS: tuple[str, ...] = (
    "name",
    "controller",
    "plant",
    "rate_hz",
    "rates_hz",
    "td",
    "omega_ref_dot",
    "precision",
    "seconds",
    "initial_pose",
    "trajectory",
    "events",
    "params",
    "gains",
    "power_stage",
    "sensors",
    "seed",
    "truth",
)
EVENT_KEYS: tuple[str, ...] = ("t", "quantity", "scale", "converter")
SEGMENT_FIELDS: tuple[str, ...] = ("t0", "t1", "v0", "v1", "w0", "w1")
SEGMENT_LEN = len(SEGMENT_FIELDS)
# How the file checks phrase the core's verdicts (ConfigError.reason) on a value.
_REASON_PHRASES: dict[str, str] = {
    "not_positive": "expected a positive number",
    "negative": "expected a number >= 0",
    "not_finite": "expected a finite number",
    "empty": "expected a non-empty string",
}


@dataclass(frozen=True)
class _Segments:
    """Segment rows for the core's trajectory check (what ddwmr.Trajectory holds)."""

    segments: tuple[tuple[float, ...], ...]


class ScenarioFileError(ValueError):
    """A scenario file is unreadable or invalid.

    `key` is a dotted path into the file (`events[1].scale`, 0-based indices) or
    None when the problem is the file as a whole (unreadable, not TOML).
    """

    def __init__(self, path: str | Path, key: str | None, message: str) -> None:
        self.path = str(path)
        self.key = key
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        if self.key:
            return f"{self.path}: {self.key}: {self.message}"
        return f"{self.path}: {self.message}"

    def __reduce__(self) -> tuple[type[ScenarioFileError], tuple[str, str | None, str]]:
        # Exceptions with a custom __init__ need this to survive pickling
        # (multiprocessing, pytest-xdist).
        return (type(self), (self.path, self.key, self.message))


#: One piecewise-constant parameter change of a file (plain data, validated by the core when
#: its scenario is built).
EventSpec = Event


@dataclass(frozen=True)
class ScenarioSpec:
    """A validated scenario file. Plain data: no ddwmr objects inside."""

    path: str
    name: str
    controller: str = "switched"
    plant: str = "coupled"
    rate_hz: int = DEFAULT_RATE_HZ
    seconds: float | None = None
    initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rates_hz: tuple[int, int, int] | None = None
    td: float | None = None
    omega_ref_dot: str | None = None
    # The controller's scalar, "f64" or "f32" (None: the default, f64).
    precision: str | None = None
    segments: list[tuple[float, ...]] | Literal["paper"] = "paper"
    events: list[EventSpec] = field(default_factory=list)
    params: dict[str, float] = field(default_factory=dict)
    param_parts: dict[str, dict[str, float]] = field(default_factory=dict)
    gains: dict[str, dict[str, float]] = field(default_factory=dict)
    # [power_stage]: the preset and its overrides (None: no table, the ideal stage).
    power_stage: dict[str, object] | None = None
    # [sensors]: the preset and its overrides (None: no table, ideal sensors); adc_v/adc_i are
    # False (exact) or a dict of channel overrides.
    sensors: dict[str, object] | None = None
    seed: int | None = None
    # [truth]: the simulated plant's values where they differ from the nominal ones (None: no
    # table, the plant is the nominal parameters); same layout as params / param_parts.
    truth: dict[str, float] | None = None
    truth_parts: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def controllers(self) -> tuple[str, ...]:
        """The controllers to run: "both" expands to (switched, average)."""
        return CONTROLLERS if self.controller == "both" else (self.controller,)

    @property
    def simulation_options(self) -> dict[str, object]:
        """Optional keyword arguments of ddwmr.Simulation, only those the file sets
        (so the compiled defaults apply otherwise)."""
        options: dict[str, object] = {
            "rates_hz": None if self.rates_hz is None else tuple(float(r) for r in self.rates_hz),
            "td": self.td,
            "omega_ref_dot": self.omega_ref_dot,
            "precision": self.precision,
            "seed": self.seed,
        }
        return {k: v for k, v in options.items() if v is not None}


# --------------------------------------------------------------------------- parsing


#: The largest scenario file read (a real one is a few kB; this bounds what a link to
#: /dev/zero, or any huge file, can make the loader read).
MAX_FILE_BYTES = 1 << 20
#: The deepest nesting of tables and arrays accepted (the schema needs 3).
MAX_NESTING = 16


def _read(path: str | Path) -> bytes:
    """The bytes of a regular file of at most MAX_FILE_BYTES (OSError / ValueError otherwise).
    Opened without blocking, so a FIFO does not hang the loader before it is refused."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as fh:
        mode = os.fstat(fh.fileno()).st_mode
        if not stat.S_ISREG(mode):
            kind = "a folder" if stat.S_ISDIR(mode) else "a device, pipe or socket"
            raise ValueError(f"not a regular file ({kind})")
        data = fh.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"larger than {MAX_FILE_BYTES // 1024} KiB; a scenario file is a few kB")
    return data


def _depth(doc: object) -> int:
    """How deeply tables and arrays nest in `doc` (iterative: no recursion limit to hit)."""
    deepest, stack = 0, [(doc, 0)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, Mapping):
            children: Iterable[object] = value.values()
        elif isinstance(value, list):
            children = value
        else:
            continue
        deepest = max(deepest, level + 1)
        if deepest > MAX_NESTING:
            break
        stack.extend((child, level + 1) for child in children)
    return deepest


def load(path: str | Path) -> ScenarioSpec:
    """Read and validate a scenario file; raise ScenarioFileError on any problem (including a
    file that is not regular, larger than MAX_FILE_BYTES or nested deeper than MAX_NESTING)."""
    shown = str(path)
    try:
        text = _read(path).decode("utf-8")
        doc = tomllib.loads(text)
    except OSError as exc:
        raise ScenarioFileError(shown, None, f"cannot read file: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioFileError(shown, None, f"not UTF-8 text: {exc.reason} at byte {exc.start}") from exc
    except tomllib.TOMLDecodeError as exc:
        # tomllib's message already ends with "(at line L, column C)".
        raise ScenarioFileError(shown, None, f"invalid TOML: {exc}") from exc
    except RecursionError as exc:
        raise ScenarioFileError(shown, None, f"nested deeper than {MAX_NESTING} levels") from exc
    except ValueError as exc:
        raise ScenarioFileError(shown, None, str(exc)) from exc
    if _depth(doc) > MAX_NESTING:
        raise ScenarioFileError(shown, None, f"nested deeper than {MAX_NESTING} levels")
    return parse(doc, shown, default_name=Path(path).stem)


def parse(doc: Mapping[str, Any], path: str, default_name: str = "custom") -> ScenarioSpec:
    """Validate an already-decoded TOML document (split out so tests and other
    front ends can feed dicts)."""
    chk = _Checker(path)
    top = chk.table(doc, "", TOP_KEYS, required=("trajectory",))
    controller = chk.choice(top.get("controller", "switched"), "controller", CONTROLLER_CHOICES)
    seconds_raw = top.get("seconds")
    rate_hz = chk.positive_int(top.get("rate_hz", DEFAULT_RATE_HZ), "rate_hz", unit="Hz")
    td_raw, ord_raw, prec_raw = top.get("td"), top.get("omega_ref_dot"), top.get("precision")
    return ScenarioSpec(
        path=path,
        name=chk.name(top.get("name", default_name), "name"),
        controller=controller,
        plant=chk.choice(top.get("plant", "coupled"), "plant", PLANTS),
        rate_hz=rate_hz,
        seconds=None if seconds_raw is None else chk.positive(seconds_raw, "seconds"),
        initial_pose=chk.pose(top.get("initial_pose", [0.0, 0.0, 0.0]), "initial_pose"),
        rates_hz=None if "rates_hz" not in top else chk.level_rates(top["rates_hz"], "rates_hz", rate_hz),
        td=None if td_raw is None else chk.positive(td_raw, "td"),
        omega_ref_dot=None if ord_raw is None else chk.choice(ord_raw, "omega_ref_dot", OMEGA_REF_DOT),
        precision=None if prec_raw is None else chk.choice(prec_raw, "precision", PRECISIONS),
        segments=chk.trajectory(top["trajectory"], "trajectory"),
        events=chk.events(top.get("events", []), "events", rate_hz),
        params=chk.geometry(top.get("params", {}), "params"),
        param_parts=chk.parts(top.get("params", {}), "params"),
        gains=chk.gains(top.get("gains", {}), "gains"),
        power_stage=None if "power_stage" not in top else chk.power_stage(top["power_stage"], "power_stage"),
        sensors=None if "sensors" not in top else chk.sensors(top["sensors"], "sensors"),
        seed=None if "seed" not in top else chk.int_range(top["seed"], "seed", 0, 2**64 - 1),
        truth=None if "truth" not in top else chk.geometry(top["truth"], "truth"),
        truth_parts=chk.parts(top.get("truth", {}), "truth"),
    )


def _describe(value: object) -> str:
    """Render a bad value the way the user wrote it in TOML, plus its type when
    the type is the problem (a quoted "100" looks like a number otherwise)."""
    if isinstance(value, bool):
        return "true (a boolean)" if value else "false (a boolean)"
    if isinstance(value, str):
        return f"{json.dumps(value)} (a string)"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, Mapping):
        return "a table"
    if isinstance(value, list):
        text = json.dumps(value, default=str)
        return f"an array {text}" if len(text) <= 60 else f"an array of {len(value)} items"
    return f"{value!r} (a {type(value).__name__})"


def _as_float(value: object) -> float | None:
    """The value as a finite float, or None if it is not a finite number.
    bool is an int subclass in Python; `true` is never a valid number here."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    x = float(value)
    return x if math.isfinite(x) else None


def _suggest(key: str, valid: Sequence[str]) -> str:
    """'did you mean ...' text: exact case-insensitive match first (R vs r),
    then difflib's closest spelling."""
    for candidate in valid:
        if candidate.lower() == key.lower():
            return f"; did you mean '{candidate}'?"
    lowered = {c.lower(): c for c in valid}
    close = difflib.get_close_matches(key.lower(), list(lowered), n=1, cutoff=0.6)
    return f"; did you mean '{lowered[close[0]]}'?" if close else ""


def _join(prefix: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{prefix}[{key}]"
    return f"{prefix}.{key}" if prefix else key


class _Checker:
    """Type and range checks that raise ScenarioFileError naming file and key."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, key: str, message: str) -> ScenarioFileError:
        return ScenarioFileError(self.path, key or None, message)

    # -- generic ------------------------------------------------------------
    def table(
        self, value: object, key: str, allowed: Sequence[str], required: Sequence[str] = ()
    ) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"expected a table, got {_describe(value)}")
        for name in value:
            if name not in allowed:
                hint = _suggest(name, allowed)
                raise self.fail(
                    _join(key, name), f"unknown key{hint} (valid keys here: {', '.join(allowed)})"
                )
        for name in required:
            if name not in value:
                raise self.fail(_join(key, name), "missing required key")
        return dict(value)

    def number(self, value: object, key: str) -> float:
        x = _as_float(value)
        if x is None:
            raise self.fail(key, f"expected a finite number, got {_describe(value)}")
        return x

    def positive(self, value: object, key: str) -> float:
        x = _as_float(value)
        if x is None or x <= 0:
            raise self.fail(key, f"expected a positive number, got {_describe(value)}")
        return x

    def non_negative(self, value: object, key: str) -> float:
        x = _as_float(value)
        if x is None or x < 0:
            raise self.fail(key, f"expected a number >= 0, got {_describe(value)}")
        return x

    def positive_int(self, value: object, key: str, unit: str = "") -> int:
        # 5e4 is how people write 50 kHz, and TOML has no integer exponent form,
        # so integral floats are accepted; 50000.5 is not.
        what = f"a positive integer ({unit})" if unit else "a positive integer"
        x = _as_float(value)
        if x is None or x <= 0 or not x.is_integer():
            raise self.fail(key, f"expected {what}, got {_describe(value)}")
        return int(x)

    def choice(self, value: object, key: str, options: Sequence[str]) -> str:
        quoted = ", ".join(f'"{o}"' for o in options)
        if not isinstance(value, str) or value not in options:
            hint = _suggest(value, options) if isinstance(value, str) else ""
            raise self.fail(key, f"expected one of {quoted}, got {_describe(value)}{hint}")
        return value

    def name(self, value: object, key: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"expected a non-empty string, got {_describe(value)}")
        with self.core_rules(key, value):
            _ddwmr.check_name(value)  # the core's rule: a visible character
        return value

    @contextlib.contextmanager
    def core_rules(self, key: str, value: object) -> Iterator[None]:
        """The core's verdict on a value (the rule is the core's, so the file loader and the
        Python API agree), phrased like the file checks' messages."""
        try:
            yield
        except ConfigError as exc:
            raise self.fail(key, f"{_REASON_PHRASES.get(exc.reason or '', str(exc))}, got {_describe(value)}") from exc

    def array(self, value: object, key: str, length: int | None = None) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(key, f"expected an array, got {_describe(value)}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected an array of {length} numbers, got {_describe(value)}")
        return value

    # -- schema parts ---------------------------------------------------------
    def level_rates(self, value: object, key: str, base: int) -> tuple[int, int, int]:
        """(high, medium, low) level rates; each must divide the base rate so that
        every level runs on whole ticks (docs/model.md §6)."""
        items = self.array(value, key, 3)
        rates = [self.positive_int(v, _join(key, i), unit="Hz") for i, v in enumerate(items)]
        for i, rate in enumerate(rates):
            if base % rate:
                raise self.fail(
                    _join(key, i),
                    f"expected a rate that divides rate_hz = {base} into a whole number of ticks, "
                    f"got {rate}",
                )
        return (rates[0], rates[1], rates[2])

    def pose(self, value: object, key: str) -> tuple[float, float, float]:
        items = self.array(value, key, 3)
        x, y, phi = (self.number(v, _join(key, i)) for i, v in enumerate(items))
        return (x, y, phi)

    def trajectory(self, value: object, key: str) -> list[tuple[float, ...]] | Literal["paper"]:
        tab = self.table(value, key, ("preset", "segments"))
        if ("preset" in tab) == ("segments" in tab):
            raise self.fail(key, "expected exactly one of 'preset' or 'segments'")
        if "preset" in tab:
            self.choice(tab["preset"], _join(key, "preset"), TRAJECTORY_PRESETS)
            return "paper"
        return self.segments(tab["segments"], _join(key, "segments"))

    def segments(self, value: object, key: str) -> list[tuple[float, ...]]:
        rows = self.array(value, key)
        if not rows:
            raise self.fail(key, "expected at least one segment [t0, t1, v0, v1, w0, w1]")
        out: list[tuple[float, ...]] = []
        for i, row in enumerate(rows):
            rkey = _join(key, i)
            items = self.array(row, rkey, SEGMENT_LEN)
            out.append(tuple(self.number(v, _join(rkey, j)) for j, v in enumerate(items)))
        # Times: the core's rules (t0 >= 0, t1 > t0, contiguous within 1e-12 relative).
        try:
            _ddwmr.check_trajectory(_Segments(tuple(out)))
        except ConfigError as exc:
            i = exc.index or 0
            j = SEGMENT_FIELDS.index(exc.param.rsplit(".", 1)[-1]) if exc.param and "segment." in exc.param else 0
            got = out[i][j]
            expected = {
                "negative": "expected a start time >= 0",
                "not_increasing": f"expected t1 > t0 = {out[i][0]!r}",
                "not_contiguous": (
                    f"expected {out[i - 1][1]!r} (the end of segment {i - 1}; segments must be contiguous), "
                ),
            }.get(exc.reason or "")
            if expected is None:
                raise self.fail(_join(key, i), str(exc)) from exc
            sep = "" if expected.endswith(" ") else ", "
            raise self.fail(_join(_join(key, i), j), f"{expected}{sep}got {got!r}") from exc
        return out

    def events(self, value: object, key: str, rate_hz: int | None = None) -> list[EventSpec]:
        rows = self.array(value, key)
        events = [self.event(row, _join(key, i)) for i, row in enumerate(rows)]
        # The core's rule for the table: no two events set the same quantity of the same
        # converter on one tick (at the file's rate; a --rate override is checked again when the
        # simulation is built).
        try:
            _ddwmr.check_events(events, rate_hz)
        except ConfigError as exc:
            if exc.reason != "same_tick" or exc.index is None:
                raise self.fail(key, str(exc)) from exc
            # The core's index counts events in time order.
            ordered = sorted(range(len(events)), key=lambda i: events[i].t)
            i = ordered[exc.index]
            ev = events[i]
            raise self.fail(
                _join(key, i),
                f"sets {ev.quantity} of the {ev.converter} converter(s) on the same tick as an earlier event "
                f"(t = {ev.t!r} s at {rate_hz} Hz); their order would decide the result",
            ) from exc
        return events

    def event(self, value: object, key: str) -> EventSpec:
        tab = self.table(value, key, EVENT_KEYS, required=("t", "quantity", "scale"))
        t = self.non_negative(tab["t"], _join(key, "t"))
        quantity = cast(Quantity, self.choice(tab["quantity"], _join(key, "quantity"), QUANTITIES))
        scale = self.number(tab["scale"], _join(key, "scale"))
        converter = cast(ConverterName, self.choice(tab.get("converter", "both"), _join(key, "converter"), CONVERTERS))
        # The scale's rule is the core's (R > 0, E >= 0): EventSpec is ddwmr.Event, validated when built.
        with self.core_rules(_join(key, "scale"), tab["scale"]):
            return EventSpec(t=t, quantity=quantity, scale=scale, converter=converter)

    def geometry(self, value: object, key: str) -> dict[str, float]:
        tab = self.table(value, key, (*GEOMETRY_KEYS, *PART_KEYS))
        return {k: self.positive(tab[k], _join(key, k)) for k in GEOMETRY_KEYS if k in tab}

    def parts(self, value: object, key: str) -> dict[str, dict[str, float]]:
        tab = self.table(value, key, (*GEOMETRY_KEYS, *PART_KEYS))
        checked = {
            part: self.positive_table(tab[part], _join(key, part), names)
            for part, names in PART_KEYS.items()
            if part in tab
        }
        return {part: values for part, values in checked.items() if values}  # [x] alone changes nothing

    def gains(self, value: object, key: str) -> dict[str, dict[str, float]]:
        # The paper requires every gain to be positive ((K1, K2, K3) > 0, Kp, Ki > 0;
        # K3 > 0 also because alpha = 1/K3).
        tab = self.table(value, key, tuple(GAIN_KEYS))
        checked = {
            ctrl: self.positive_table(tab[ctrl], _join(key, ctrl), names)
            for ctrl, names in GAIN_KEYS.items()
            if ctrl in tab
        }
        return {ctrl: values for ctrl, values in checked.items() if values}

    def power_stage(self, value: object, key: str) -> dict[str, object]:
        """A preset (default "ideal") and overrides of its rectifier and component values."""
        tab = self.table(value, key, POWER_STAGE_KEYS)
        out: dict[str, object] = {
            "preset": self.choice(tab.get("preset", "ideal"), _join(key, "preset"), POWER_STAGE_PRESETS)
        }
        if "rectifier" in tab:
            out["rectifier"] = self.choice(tab["rectifier"], _join(key, "rectifier"), RECTIFIERS)
        for k in POWER_STAGE_VALUES:
            if k in tab:
                out[k] = self.non_negative(tab[k], _join(key, k))
        return out

    def int_range(self, value: object, key: str, lo: int, hi: int) -> int:
        """An integer in [lo, hi] (an integral float such as 1e3 too, as for rates)."""
        if isinstance(value, bool) or not isinstance(value, int | float) or (
                isinstance(value, float) and not value.is_integer()) or not lo <= value <= hi:
            raise self.fail(key, f"expected an integer from {lo} to {hi}, got {_describe(value)}")
        return int(value)

    def sensors(self, value: object, key: str) -> dict[str, object]:
        """A preset (default "ideal") and overrides of ddwmr.Sensors' fields; `counts_per_rev`,
        `adc_v` and `adc_i` may be `false` (exact angles / an exact channel)."""
        tab = self.table(value, key, SENSORS_KEYS)
        out: dict[str, object] = {
            "preset": self.choice(tab.get("preset", "ideal"), _join(key, "preset"), SENSORS_PRESETS)
        }
        for k in ("sample_delay", "actuation_delay"):
            if k in tab:
                out[k] = self.int_range(tab[k], _join(key, k), 0, MAX_DELAY_TICKS)
        if "counts_per_rev" in tab:
            v, where = tab["counts_per_rev"], _join(key, "counts_per_rev")
            out["counts_per_rev"] = None if v is False else self.int_range(v, where, 1, 2**32 - 1)
        for k, options in (("mount", MOUNTS), ("speed", SPEED_SOURCES), ("pose", POSE_SOURCES)):
            if k in tab:
                out[k] = self.choice(tab[k], _join(key, k), options)
        if "gear_ratio" in tab:
            out["gear_ratio"] = self.positive(tab["gear_ratio"], _join(key, "gear_ratio"))
        if "speed_filter" in tab:
            out["speed_filter"] = self.non_negative(tab["speed_filter"], _join(key, "speed_filter"))
        for k in ("adc_v", "adc_i"):
            if k in tab:
                out[k] = False if tab[k] is False else self.adc(tab[k], _join(key, k))
        return out

    def adc(self, value: object, key: str) -> dict[str, float | int]:
        if value is True:
            raise self.fail(key, "expected a table of channel values or false (an exact channel), got true")
        tab = self.table(value, key, ADC_KEYS)
        out: dict[str, float | int] = {}
        if "bits" in tab:
            out["bits"] = self.int_range(tab["bits"], _join(key, "bits"), 0, MAX_ADC_BITS)
        for k in ("full_scale", "gain"):
            if k in tab:
                out[k] = self.positive(tab[k], _join(key, k))
        if "offset" in tab:
            out["offset"] = self.number(tab["offset"], _join(key, "offset"))
        if "noise" in tab:
            out["noise"] = self.non_negative(tab["noise"], _join(key, "noise"))
        return out

    def positive_table(self, value: object, key: str, names: Sequence[str]) -> dict[str, float]:
        tab = self.table(value, key, names)
        return {
            k: (self.non_negative if k in NON_NEGATIVE_KEYS else self.positive)(v, _join(key, k))
            for k, v in tab.items()
        }


# --------------------------------------------------------------------------- building


@dataclass(frozen=True)
class BuiltScenario:
    """Everything needed to construct `ddwmr.Simulation`s for one scenario.

    `path` is None for built-in scenarios (errors are then not tied to a file).
    `overrides` maps a file key to the command-line flag that replaced it, so an
    error about e.g. the rate points at `--rate` rather than at the file.
    """

    path: str | None
    scenario: Scenario
    controllers: tuple[str, ...]
    plant: str
    rate_hz: int
    seconds: float
    initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    params: Params | None = None
    gains: dict[str, SwitchedGains | AverageGains] = field(default_factory=dict)
    options: dict[str, object] = field(default_factory=dict)
    overrides: dict[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return str(self.scenario.name)


_LEVEL_RATE_NAMES = ("rates.high_hz", "rates.medium_hz", "rates.low_hz")
_TOP_LEVEL_NAMES = ("rate_hz", "td", "omega_ref_dot", "precision", "initial_pose", "events")


def _file_key(context: str, param: str | None, index: int | None) -> str:
    """The most specific file key for a ConfigError's parameter (and table index), raised
    while building `context`; the context key when the parameter maps to nothing closer."""
    if not param:
        return context
    if context == "truth" or context.startswith("truth."):
        # [truth] has the layout of [params]: find the key as for params, then rename it.
        key = _file_key("params" + context.removeprefix("truth"), param, index)
        return "truth" + key.removeprefix("params") if key.startswith("params") else context
    head, _, leaf = param.partition(".")
    if head in PART_KEYS and (not leaf or leaf in PART_KEYS[head]):
        return f"params.{param}"
    part = context.removeprefix("params.")
    if head in ("motor", "buck") and part.startswith(head) and leaf in PART_KEYS.get(part, ()):
        return f"{context}.{leaf}"  # "motor.ke" raised while building params.motor_r
    if param in GEOMETRY_KEYS and context in ("params", ""):
        return f"params.{param}"
    if context.startswith("gains.") and param in GAIN_KEYS.get(context.split(".")[1], ()):
        return f"{context}.{param}"
    if param in _LEVEL_RATE_NAMES:
        return f"rates_hz[{_LEVEL_RATE_NAMES.index(param)}]"
    if param in _TOP_LEVEL_NAMES:
        return param
    if head == "event" and index is not None and leaf in EVENT_KEYS:
        return f"events[{index}].{leaf}"
    if param.startswith("trajectory.segment") and index is not None:
        return f"trajectory.segments[{index}]"
    if head == "power_stage":
        return param if leaf in POWER_STAGE_KEYS else "power_stage"
    if head == "sensors":
        return param
    if head == "adc" and context.startswith("sensors.adc_"):
        return f"{context}.{leaf}"
    return context


@contextlib.contextmanager
def _config_errors(built_path: str | None, context: str, overrides: Mapping[str, str] | None = None) -> Iterator[None]:
    """Re-raise the compiled module's ConfigError as a ScenarioFileError naming
    the file and key; built-in scenarios (no file) keep the ConfigError."""
    try:
        yield
    except ScenarioFileError:
        raise
    except ConfigError as exc:
        if built_path is None:
            raise
        key = _file_key(context, exc.param, exc.index)
        overrides = overrides or {}
        flag = overrides.get(key)
        shown = f"{key} (set by {flag})" if flag else key
        if key.startswith("rates_hz") and "rate_hz" in overrides:
            # The level rate was fine for the file's base rate; the override broke it.
            shown = f"{key} (with rate_hz set by {overrides['rate_hz']})"
        raise ScenarioFileError(built_path, shown or None, str(exc)) from exc


def build(spec: ScenarioSpec) -> BuiltScenario:
    """Create the ddwmr objects for a spec."""
    path = spec.path
    with _config_errors(path, "trajectory.segments" if spec.segments != "paper" else "trajectory"):
        if spec.segments == "paper":
            trajectory = Trajectory.paper()
        else:
            trajectory = Trajectory([tuple(s) for s in spec.segments])
    with _config_errors(path, "events"):
        scenario = Scenario(trajectory, events=tuple(spec.events), name=spec.name)
    options = dict(spec.simulation_options)
    if spec.power_stage is not None:
        options["power_stage"] = _build_power_stage(spec.power_stage, path)
    if spec.sensors is not None:
        options["sensors"] = _build_sensors(spec.sensors, path)
    params = _build_params(spec)
    if spec.truth is not None:
        options["truth"] = _build_truth(spec, params)
    return BuiltScenario(
        path=path,
        scenario=scenario,
        controllers=spec.controllers,
        plant=spec.plant,
        rate_hz=spec.rate_hz,
        seconds=spec.seconds if spec.seconds is not None else float(trajectory.duration),
        initial_pose=spec.initial_pose,
        params=params,
        gains={c: g for c in spec.controllers if (g := _build_gains(spec, c)) is not None},
        options=options,
    )


def _build_power_stage(table: Mapping[str, object], path: str | None) -> PowerStage:
    overrides = {k: v for k, v in table.items() if k != "preset"}
    with _config_errors(path, "power_stage"):
        preset = PowerStage.prototype() if table["preset"] == "prototype" else PowerStage.ideal()
        return cast(PowerStage, preset.replace(**overrides))


def _build_sensors(table: Mapping[str, object], path: str | None) -> Sensors:
    with _config_errors(path, "sensors"):
        preset = Sensors.prototype() if table["preset"] == "prototype" else Sensors.ideal()
    changes: dict[str, object] = {k: v for k, v in table.items() if k not in ("preset", "adc_v", "adc_i")}
    for key in ("adc_v", "adc_i"):
        if key not in table:
            continue
        sub = table[key]
        if sub is False:
            changes[key] = None
            continue
        base = getattr(preset, key) or AdcChannel()
        with _config_errors(path, f"sensors.{key}"):
            changes[key] = base.replace(**cast(Mapping[str, Any], sub))
    with _config_errors(path, "sensors"):
        return cast(Sensors, preset.replace(**changes))


def _build_params(spec: ScenarioSpec) -> Params | None:
    # None means "paper defaults" to Simulation; only build when something changes.
    if not spec.params and not spec.param_parts:
        return None
    with _config_errors(spec.path, "params"):
        base = Params()
    parts: dict[str, Any] = {}
    for part, values in spec.param_parts.items():
        with _config_errors(spec.path, f"params.{part}"):
            parts[part] = getattr(base, part).replace(**values)
    with _config_errors(spec.path, "params"):
        return cast(Params, base.replace(**spec.params, **parts))


def _build_truth(spec: ScenarioSpec, nominal: Params | None) -> Params:
    """The plant's parameters: the nominal ones with the [truth] table's values replacing theirs
    (errors are reported against truth.* keys, which mirror params.*)."""
    base = nominal if nominal is not None else Params()
    parts: dict[str, Any] = {}
    for part, values in spec.truth_parts.items():
        with _config_errors(spec.path, f"truth.{part}"):
            parts[part] = getattr(base, part).replace(**values)
    with _config_errors(spec.path, "truth"):
        return cast(Params, base.replace(**(spec.truth or {}), **parts))


def _build_gains(spec: ScenarioSpec, controller: str) -> SwitchedGains | AverageGains | None:
    values = spec.gains.get(controller)
    if not values:
        return None
    cls = SwitchedGains if controller == "switched" else AverageGains
    with _config_errors(spec.path, f"gains.{controller}"):
        return cls(**values)


def builtin(name: str, *, plant: str = "coupled", rate_hz: int = DEFAULT_RATE_HZ,
            seconds: float | None = None, controllers: tuple[str, ...] = CONTROLLERS) -> BuiltScenario:
    """A BuiltScenario for one of the core's built-in scenarios."""
    scenario = Scenario.builtin(name)
    return BuiltScenario(
        path=None,
        scenario=scenario,
        controllers=controllers,
        plant=plant,
        rate_hz=rate_hz,
        seconds=seconds if seconds is not None else float(scenario.trajectory.duration),
    )


def make_simulation(built: BuiltScenario, controller: str) -> Simulation:
    """Construct one ddwmr.Simulation; a ConfigError (e.g. a rate the runtime
    rejects) is reported against the file and key where it can be inferred."""
    with _config_errors(built.path, "", built.overrides):
        return Simulation(
            controller=controller,  # type: ignore[arg-type]  # checked by the core
            scenario=built.scenario,
            params=built.params,
            gains=built.gains.get(controller),
            plant=built.plant,  # type: ignore[arg-type]
            rate_hz=built.rate_hz,
            initial_pose=built.initial_pose,
            **built.options,  # type: ignore[arg-type]
        )
