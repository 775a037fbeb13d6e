"""Study files: TOML in, a validated :class:`Study` out, then its cases and runs.

The schema is documented in docs/studies.md. A study is a base scenario (a built-in, a
scenario file or an inline scenario table, as a scenario *document*: the dict a scenario file
decodes to) and axes over paths into that document (``params.buck_r.R``, ``gains.switched.Kp``,
``rate_hz``, ``initial_pose[0]``, ...). A case sets each path to one value in a copy of the base
document; the scenario schema (:func:`ddwmr.scenario_file.parse`) then validates it as it
validates any scenario file. Paths are therefore resolved by the scenario schema itself: a table
it learns later is a valid path here without a change.

Validation uses the scenario checker (``scenario_file._Checker``), so a study file's errors read
exactly like a scenario file's: file, key, what was expected, and a suggestion for a misspelt
key. Every axis value (grid values, the bounds of a distribution) is checked against the schema
before anything runs; combinations only the simulator can judge (a motor constant that makes
another one impossible) become failed cases.

Identity and randomness (docs/studies.md, "Cases, runs and seeds"): a case's id is a hash of its
parameter values (and Monte-Carlo sample index); a *run* is one controller at one case, reduced
to the axes that controller reads (a ``gains.<other>`` path is not read), so runs that differ
only in another controller's gains are one run. Monte-Carlo draws come from a hash of (study
seed, sample index, axis index), never from a global generator: sample k is the same robot at
every grid point and in every worker.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
import statistics
import struct
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

from .. import scenario_file as sf
from ..config import AverageGains, Params, PowerStage, SwitchedGains

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, published as tomli
    import tomli as tomllib

__all__ = [
    "BUILTIN_STUDIES",
    "Axis",
    "Base",
    "Case",
    "Distribution",
    "Run",
    "Study",
    "StudyFileError",
    "builtin_path",
    "load",
    "parse",
]

STUDIES_DIR = Path(__file__).resolve().parents[1] / "studies"
#: Names of the built-in studies (files ddwmr/studies/NAME.toml; `studies/` in the repository).
BUILTIN_STUDIES: tuple[str, ...] = ("kp-rate", "tolerance")

TOP_KEYS = ("name", "description", "seed", "samples", "controllers", "metrics_from", "base", "axes", "report")
BASE_KEYS = ("builtin", "file", "scenario")
AXIS_KEYS = ("path", "values", "linspace", "logspace", "distribution", "name")
GRID_KINDS = ("values", "linspace", "logspace")
DIST_KEYS = ("kind", "low", "high", "mean", "std", "median", "sigma", "relative")
DIST_KINDS = ("uniform", "normal", "lognormal")
REPORT_KEYS = ("metric", "heatmap", "worst")
# Set by the study itself, never by an axis (each run has one controller; names are per base).
RESERVED_PATHS = ("controller", "name")
BASE_AXIS = "base"  # column name of the base when [base] lists several scenarios
DEFAULT_METRIC = "pos_err_max"
DEFAULT_WORST = 10
_PATH_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\[\d+\]")
_U52 = 2.0**-52
_P_MAX = 1.0 - 2.0**-53  # the largest double below 1


class StudyFileError(sf.ScenarioFileError):
    """A study file is unreadable or invalid (file, dotted key, message; like a scenario file's)."""


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class Distribution:
    """A Monte-Carlo distribution of one value. `relative`: the drawn number multiplies the base
    scenario's value of the path. normal: mean, std; lognormal: median (e^mu), sigma (of ln x);
    both truncated to [low, high] when given (by inverse CDF: one uniform draw per value)."""

    kind: Literal["uniform", "normal", "lognormal"]
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    median: float | None = None
    sigma: float | None = None
    relative: bool = False

    def _normal(self) -> tuple[statistics.NormalDist, float, float]:
        """The underlying normal (of ln x for lognormal) and its CDF at the bounds."""
        if self.kind == "normal":
            nd = statistics.NormalDist(float(self.mean), float(self.std))  # type: ignore[arg-type]
            lo, hi = self.low, self.high
        else:
            nd = statistics.NormalDist(math.log(float(self.median)), float(self.sigma))  # type: ignore[arg-type]
            lo = None if self.low is None else math.log(self.low)
            hi = None if self.high is None else math.log(self.high)
        return nd, (0.0 if lo is None else nd.cdf(lo)), (1.0 if hi is None else nd.cdf(hi))

    def mass(self) -> float:
        """Probability of [low, high] under the untruncated distribution (1 for uniform)."""
        if self.kind == "uniform":
            return 1.0
        _, f_lo, f_hi = self._normal()
        return f_hi - f_lo

    def draw(self, u: float) -> float:
        """The value at quantile `u` in (0, 1) of the (truncated) distribution."""
        if self.kind == "uniform":
            lo, hi = float(self.low), float(self.high)  # type: ignore[arg-type]
            return lo + u * (hi - lo)
        nd, f_lo, f_hi = self._normal()
        x = nd.inv_cdf(min(max(f_lo + u * (f_hi - f_lo), 1e-300), _P_MAX))
        if self.kind == "lognormal":
            x = math.exp(x)
        # Rounding at the far tails may step just outside the bounds.
        if self.low is not None:
            x = max(x, self.low)
        if self.high is not None:
            x = min(x, self.high)
        return x

    def extremes(self) -> list[float]:
        """Values that bound what `draw` returns (checked against the schema before running)."""
        return [self.draw(_U52 / 2), self.draw(_P_MAX)]


@dataclass(frozen=True)
class Axis:
    """One axis: a path into the scenario document and either grid values or a distribution.
    For a relative distribution `base_values` holds the path's value in each base scenario."""

    path: str
    values: tuple[Any, ...] | None = None
    distribution: Distribution | None = None
    base_values: tuple[float, ...] = ()

    @property
    def is_grid(self) -> bool:
        return self.values is not None

    def reads(self, controller: str) -> bool:
        """Whether a run of `controller` depends on this axis: gains of another controller do not."""
        parts = self.path.split(".")
        return not (parts[0] == "gains" and len(parts) > 1 and parts[1] in sf.CONTROLLERS and parts[1] != controller)


@dataclass(frozen=True)
class Base:
    """One base scenario: how it was named (`label`) and its document."""

    label: str
    doc: dict[str, Any]


@dataclass(frozen=True)
class Case:
    """One point of the study: a value per axis (path -> value; `base` names the base scenario
    when there are several) and the Monte-Carlo sample index (None without distributions)."""

    id: str
    seed: int
    sample: int | None
    values: dict[str, Any]
    base: int  # index into Study.bases


@dataclass(frozen=True)
class Run:
    """One controller at one case, reduced to the axes it reads: the unit of work and of storage.
    Picklable plain data; :func:`ddwmr.sweep.execute.run_one` runs it."""

    id: str
    case_id: str  # id of the reduced case
    controller: str
    seed: int
    values: dict[str, Any]  # the reduced case's values (path -> value)
    doc: dict[str, Any]  # the base scenario document with the values set
    source: str  # for error messages: "<study file> case <id>"
    metrics_from: float


@dataclass(frozen=True)
class Report:
    metric: str = DEFAULT_METRIC
    heatmap: tuple[str, str] | None = None
    worst: int = DEFAULT_WORST


@dataclass(frozen=True)
class Study:
    """A validated study file."""

    path: str
    name: str
    description: str
    seed: int
    samples: int | None
    controllers: tuple[str, ...]
    metrics_from: float
    bases: tuple[Base, ...]
    axes: tuple[Axis, ...]
    report: Report = field(default_factory=Report)

    # -- shape ---------------------------------------------------------------
    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.is_grid)

    @property
    def mc_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if not a.is_grid)

    @property
    def columns(self) -> tuple[str, ...]:
        """Parameter columns of the result tables: the base (when several), then each axis path."""
        return ((BASE_AXIS,) if len(self.bases) > 1 else ()) + tuple(a.path for a in self.axes)

    @property
    def n_cases(self) -> int:
        n = len(self.bases) * (self.samples or 1)
        for a in self.grid_axes:
            n *= len(a.values or ())
        return n

    def fingerprint(self) -> str:
        """Hash of everything that decides the results (not of the file's layout or comments)."""
        return _digest(self.canonical(), 16)

    def canonical(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "samples": self.samples,
            "controllers": list(self.controllers),
            "metrics_from": self.metrics_from,
            "bases": [{"label": b.label, "doc": b.doc} for b in self.bases],
            "axes": [
                {"path": a.path, "values": None if a.values is None else list(a.values),
                 "distribution": None if a.distribution is None else _dist_dict(a.distribution),
                 "base_values": list(a.base_values)}
                for a in self.axes
            ],
        }

    # -- enumeration ---------------------------------------------------------
    def cases(self) -> Iterator[Case]:
        """Every case, grid points in row-major order (the base first, then the axes in file
        order), samples innermost. Lazy: nothing is kept."""
        grid = [a for a in self.axes if a.is_grid]
        mc = [a for a in self.axes if not a.is_grid]
        for b in range(len(self.bases)):
            for point in itertools.product(*[a.values or () for a in grid]):
                fixed = dict(zip((a.path for a in grid), point, strict=True))
                for k in range(self.samples or 1) if mc else [None]:
                    values: dict[str, Any] = {}
                    if len(self.bases) > 1:
                        values[BASE_AXIS] = self.bases[b].label
                    for a in self.axes:
                        if a.is_grid:
                            values[a.path] = fixed[a.path]
                        else:
                            values[a.path] = self.draw(a, k, b)  # type: ignore[arg-type]
                    yield self._case(values, k, b)

    def _case(self, values: dict[str, Any], sample: int | None, base: int) -> Case:
        cid = case_id(values, sample)
        return Case(cid, derive_seed(self.seed, cid), sample, values, base)

    def draw(self, axis: Axis, sample: int, base: int = 0) -> float:
        """Axis value of Monte-Carlo sample `sample` (same for every grid point)."""
        assert axis.distribution is not None
        x = axis.distribution.draw(uniform(self.seed, sample, self.axes.index(axis)))
        return x * axis.base_values[base] if axis.distribution.relative else x

    def reduced(self, case: Case, controller: str) -> Case:
        """The case with only the axes `controller` reads (the sample index only if one of them
        is a distribution)."""
        read = {a.path for a in self.axes if a.reads(controller)}
        if len(read) == len(self.axes):
            return case
        values = {k: v for k, v in case.values.items() if k == BASE_AXIS or k in read}
        sample = case.sample if any(not a.is_grid and a.path in read for a in self.axes) else None
        return self._case(values, sample, case.base)

    def runs(self, case: Case) -> list[Run]:
        """The runs of `case`, one per controller (shared with other cases where reduced)."""
        out = []
        for c in self.controllers:
            r = self.reduced(case, c)
            doc = document(self.bases[case.base].doc, {k: v for k, v in r.values.items() if k != BASE_AXIS})
            out.append(Run(run_id(c, r.id), r.id, c, r.seed, r.values, doc, f"{self.path} case {r.id}",
                           self.metrics_from))
        return out

    def unique_runs(self) -> Iterator[Run]:
        """Every run once, in case order. Keeps the ids of the runs shared between cases."""
        seen: set[str] = set()
        shared = any(not a.reads(c) for a in self.axes for c in self.controllers)
        for case in self.cases():
            for run in self.runs(case):
                if shared:
                    if run.id in seen:
                        continue
                    seen.add(run.id)
                yield run


# --------------------------------------------------------------------------- ids, seeds, draws


def _canonical_json(value: object) -> str:
    # repr round-trips floats; sorted keys make the text independent of insertion order.
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _digest(value: object, nbytes: int = 8) -> str:
    return hashlib.blake2b(_canonical_json(value).encode(), digest_size=nbytes).hexdigest()


def case_id(values: Mapping[str, Any], sample: int | None) -> str:
    """16 hex digits naming a case by its values (and sample index): stable across runs of
    the study and independent of the order cases are enumerated or executed in."""
    return _digest({"values": dict(values), "sample": sample})


def run_id(controller: str, reduced_case_id: str) -> str:
    return f"{reduced_case_id}-{controller}"


def derive_seed(study_seed: int, case: str) -> int:
    """A case's seed: 63 bits of a hash of the study seed and the case id."""
    h = hashlib.blake2b(f"seed:{study_seed}:{case}".encode(), digest_size=8).digest()
    return struct.unpack("<Q", h)[0] >> 1


def uniform(study_seed: int, sample: int, axis: int) -> float:
    """A uniform number in (0, 1) from a hash of (study seed, sample, axis): 52 bits, centred in
    its bin so never 0 or 1. Depends on nothing else (no global generator, no library's stream)."""
    h = hashlib.blake2b(f"draw:{study_seed}:{sample}:{axis}".encode(), digest_size=8).digest()
    return ((struct.unpack("<Q", h)[0] >> 12) + 0.5) * _U52


def _dist_dict(d: Distribution) -> dict[str, Any]:
    return {f.name: getattr(d, f.name) for f in fields(d) if getattr(d, f.name) is not None}


# --------------------------------------------------------------------------- paths and documents


def split_path(path: str) -> list[str | int] | None:
    """`params.buck_r.R` -> ["params", "buck_r", "R"]; `events[1].scale` -> ["events", 1, "scale"];
    None when it is not a path."""
    out: list[str | int] = []
    pos = 0
    while pos < len(path):
        if out and path[pos] == ".":
            pos += 1
        m = _PATH_RE.match(path, pos)
        if not m:
            return None
        tok = m.group(0)
        out.append(int(tok[1:-1]) if tok.startswith("[") else tok)
        pos = m.end()
        if pos < len(path) and path[pos] not in ".[":
            return None
    return out if out and isinstance(out[0], str) and not path.endswith(".") else None


class PathError(ValueError):
    """A path that does not fit the base document's structure (message only)."""


def set_path(doc: dict[str, Any], path: str, value: Any) -> None:
    """Set `path` in `doc` (in place), creating tables on the way; list items must exist."""
    parts = split_path(path)
    if parts is None:
        raise PathError("not a path")
    node: Any = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = _render(parts[:i]) or "the scenario"
        if isinstance(part, int):
            if not isinstance(node, list):
                raise PathError(f"{where} is not an array in the base scenario")
            if part >= len(node):
                raise PathError(f"{where} has {len(node)} items in the base scenario")
            if last:
                node[part] = copy.deepcopy(value)
            else:
                node = node[part]
            continue
        if not isinstance(node, dict):
            raise PathError(f"{where} is not a table in the base scenario")
        if last:
            node[part] = copy.deepcopy(value)
        else:
            node = node.setdefault(part, {} if isinstance(parts[i + 1], str) else [])


def get_path(doc: Mapping[str, Any], path: str) -> Any:
    """The value at `path`, or None when the document does not set it."""
    node: Any = doc
    for part in split_path(path) or []:
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                return None
        elif not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _render(parts: Sequence[str | int]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def document(base: Mapping[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of `base` with every path of `values` set."""
    doc = copy.deepcopy(dict(base))
    for path, value in values.items():
        set_path(doc, path, value)
    return doc


def defaults_document(base: Mapping[str, Any]) -> dict[str, Any]:
    """The documented defaults of the numeric keys, as a scenario document, for relative
    distributions over keys the base scenario does not set (docs/scenario-files.md). [truth]
    defaults to the base's nominal parameters."""
    p = Params()
    params: dict[str, Any] = {"r": p.r, "l": p.l}
    for part in sf.PART_KEYS:
        obj = getattr(p, part)
        params[part] = {k: (obj.ke if k == "km" and obj.km is None else getattr(obj, k)) for k in sf.PART_KEYS[part]}
    _merge(params, base.get("params", {}) if isinstance(base.get("params"), Mapping) else {})
    stage = PowerStage.ideal()
    return {
        "rate_hz": sf.DEFAULT_RATE_HZ,
        "initial_pose": [0.0, 0.0, 0.0],
        "td": 1e-3,
        "params": params,
        "truth": copy.deepcopy(params),
        "gains": {"switched": {f.name: getattr(SwitchedGains(), f.name) for f in fields(SwitchedGains)},
                  "average": {f.name: getattr(AverageGains(), f.name) for f in fields(AverageGains)}},
        "power_stage": {k: getattr(stage, k) for k in sf.POWER_STAGE_VALUES},
    }


def _merge(into: dict[str, Any], over: Mapping[str, Any]) -> None:
    """Deep merge: tables merge key by key, anything else replaces."""
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(into.get(k), dict):
            _merge(into[k], v)
        else:
            into[k] = copy.deepcopy(v)


def builtin_document(name: str) -> dict[str, Any]:
    """A built-in scenario as the scenario document that describes it (scenarios/NAME.toml)."""
    from .._ddwmr import builtin_events

    events = [{"t": t, "quantity": q, "scale": s, "converter": c} for (t, q, s, c) in builtin_events(name)]
    return {"name": name, "trajectory": {"preset": "paper"}, "events": events}


# --------------------------------------------------------------------------- parsing


def builtin_path(name: str) -> Path:
    return STUDIES_DIR / f"{name}.toml"


def load(path: str | Path) -> Study:
    """Read and validate a study file; raise StudyFileError (or the base scenario file's
    ScenarioFileError) on any problem."""
    shown = str(path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except OSError as exc:
        raise StudyFileError(shown, None, f"cannot read file: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise StudyFileError(shown, None, f"not UTF-8 text: {exc.reason} at byte {exc.start}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(shown, None, f"invalid TOML: {exc}") from exc
    return parse(doc, shown, default_name=Path(path).stem, directory=Path(path).resolve().parent)


class _Checker(sf._Checker):  # noqa: SLF001  # the scenario checker: the same messages
    def fail(self, key: str, message: str) -> StudyFileError:
        return StudyFileError(self.path, key or None, message)

    def non_negative_int(self, value: object, key: str) -> int:
        x = sf._as_float(value)  # noqa: SLF001
        if x is None or x < 0 or not x.is_integer() or isinstance(value, float) and x > 2**53:
            raise self.fail(key, f"expected an integer >= 0, got {sf._describe(value)}")  # noqa: SLF001
        return int(x)


def parse(doc: Mapping[str, Any], path: str, default_name: str = "study", directory: Path | None = None) -> Study:
    """Validate a decoded study document. `directory` resolves a base scenario file's path."""
    chk = _Checker(path)
    top = chk.table(doc, "", TOP_KEYS, required=("base",))
    controllers = _controllers(chk, top.get("controllers", list(sf.CONTROLLERS)))
    bases = _bases(chk, top["base"], directory or Path.cwd())
    axes_raw = chk.array(top.get("axes", []), "axes")
    axes = [_axis(chk, raw, f"axes[{i}]", bases) for i, raw in enumerate(axes_raw)]
    _check_overlaps(chk, axes)
    has_mc = any(not a.is_grid for a in axes)
    samples = None
    if "samples" in top:
        samples = chk.positive_int(top["samples"], "samples")
        if not has_mc:
            raise chk.fail("samples", "needs an axis with a distribution (grid axes are not sampled)")
    elif has_mc:
        raise chk.fail("samples", "missing required key (an axis has a distribution)")
    study = Study(
        path=path,
        name=chk.name(top.get("name", default_name), "name"),
        description=str(top.get("description", "")) if isinstance(top.get("description", ""), str)
        else chk.name(top["description"], "description"),
        seed=chk.non_negative_int(top.get("seed", 0), "seed"),
        samples=samples,
        controllers=controllers,
        metrics_from=chk.non_negative(top.get("metrics_from", 2.0), "metrics_from"),
        bases=tuple(bases),
        axes=tuple(axes),
        report=_report(chk, top.get("report", {}), axes, len(bases) > 1),
    )
    return study


def _controllers(chk: _Checker, value: object) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    items = chk.array(value, "controllers")
    if not items:
        raise chk.fail("controllers", "expected at least one controller")
    out = [chk.choice(v, f"controllers[{i}]", sf.CONTROLLERS) for i, v in enumerate(items)]
    for i, c in enumerate(out):
        if c in out[:i]:
            raise chk.fail(f"controllers[{i}]", f'"{c}" is listed twice')
    return tuple(out)


def _bases(chk: _Checker, value: object, directory: Path) -> list[Base]:
    tab = chk.table(value, "base", BASE_KEYS)
    if "builtin" in tab and "file" in tab:
        raise chk.fail("base", "expected at most one of 'builtin' or 'file'")
    if "builtin" not in tab and "file" not in tab and "scenario" not in tab:
        raise chk.fail("base", "expected one of 'builtin', 'file' or 'scenario'")
    inline = tab.get("scenario", {})
    if not isinstance(inline, Mapping):
        raise chk.fail("base.scenario", f"expected a table, got {sf._describe(inline)}")  # noqa: SLF001
    starts: list[tuple[str, dict[str, Any], str | None]] = []  # label, document, file shown in errors
    for key in ("builtin", "file"):
        if key not in tab:
            continue
        raw = tab[key]
        names = raw if isinstance(raw, list) else [raw]
        if not names:
            raise chk.fail(f"base.{key}", "expected at least one scenario")
        for i, name in enumerate(names):
            k = f"base.{key}[{i}]" if isinstance(raw, list) else f"base.{key}"
            if key == "builtin":
                starts.append((chk.choice(name, k, sf.BUILTIN_SCENARIOS), builtin_document(name), None))
            else:
                text = chk.name(name, k)
                file = (directory / text).resolve()
                starts.append((text, _scenario_document(file, str(file)), str(file)))
    if not starts:
        starts.append(("inline", {}, None))
    labels = [s[0] for s in starts]
    for i, label in enumerate(labels):
        if label in labels[:i]:
            raise chk.fail("base", f'"{label}" is listed twice')
    bases = []
    for label, start, shown in starts:
        doc = copy.deepcopy(start)
        _merge(doc, inline)
        doc.pop("controller", None)  # the study's controllers decide
        _check_base(chk, doc, shown)
        bases.append(Base(label, doc))
    return bases


def _scenario_document(file: Path, shown: str) -> dict[str, Any]:
    try:
        with open(file, "rb") as fh:
            return dict(tomllib.load(fh))
    except OSError as exc:
        raise sf.ScenarioFileError(shown, None, f"cannot read file: {exc.strerror or exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise sf.ScenarioFileError(shown, None, f"invalid TOML: {exc}") from exc


def _check_base(chk: _Checker, doc: dict[str, Any], file: str | None) -> None:
    """The base must be a valid scenario on its own (with the inline table over a file or a
    built-in). Errors name the inline key, or the file's when the file is at fault."""
    try:
        sf.parse({**doc, "controller": "both"}, file or chk.path)
    except sf.ScenarioFileError as exc:
        if file is not None and not exc.key:
            raise
        raise chk.fail(_join("base.scenario", exc.key or ""),
                       exc.message + (f" (in the base scenario {file})" if file else "")) from exc


def _join(prefix: str, key: str) -> str:
    if not key:
        return prefix
    return f"{prefix}{key}" if key.startswith("[") else f"{prefix}.{key}"


def _axis(chk: _Checker, value: object, key: str, bases: Sequence[Base]) -> Axis:
    tab = chk.table(value, key, AXIS_KEYS, required=("path",))
    path = chk.name(tab["path"], f"{key}.path")
    if split_path(path) is None:
        raise chk.fail(f"{key}.path", f'expected a scenario key such as "params.buck_r.R", '
                       f'"gains.switched.Kp" or "initial_pose[0]", got {sf._describe(path)}')  # noqa: SLF001
    if path.split(".")[0].split("[")[0] in RESERVED_PATHS:
        raise chk.fail(f"{key}.path", f'"{path}" is set by the study (use the study\'s controllers / base)')
    kinds = [k for k in (*GRID_KINDS, "distribution") if k in tab]
    if len(kinds) != 1:
        raise chk.fail(key, "expected exactly one of 'values', 'linspace', 'logspace' or 'distribution'")
    kind = kinds[0]
    for b in bases:
        _fill_arrays(b.doc, path)
    _check_path(chk, path, f"{key}.path", bases)
    if kind == "distribution":
        dist = _distribution(chk, tab[kind], f"{key}.distribution")
        base_values: tuple[float, ...] = ()
        if dist.relative:
            base_values = tuple(_base_value(chk, path, b, f"{key}.distribution.relative") for b in bases)
        axis = Axis(path, distribution=dist, base_values=base_values)
        scale = base_values or (1.0,)
        for j, x in enumerate(dist.extremes()):
            for s in scale:
                _check_value(chk, path, x * s, f"{key}.distribution", bases,
                             what="low end" if j == 0 else "high end")
        return axis
    values = _grid(chk, tab[kind], f"{key}.{kind}", kind)
    for j, v in enumerate(values):
        _check_value(chk, path, v, f"{key}.{kind}" + (f"[{j}]" if kind == "values" else ""), bases)
    return Axis(path, values=tuple(values))


def _grid(chk: _Checker, value: object, key: str, kind: str) -> list[Any]:
    if kind == "values":
        items = chk.array(value, key)
        if not items:
            raise chk.fail(key, "expected at least one value, got an empty array")
        for j, v in enumerate(items):
            if v in items[:j]:
                raise chk.fail(f"{key}[{j}]", f"repeats {key}[{items.index(v)}] ({sf._describe(v)})")  # noqa: SLF001
        return list(items)
    items = chk.array(value, key, 3)
    start, stop = chk.number(items[0], f"{key}[0]"), chk.number(items[1], f"{key}[1]")
    num = chk.positive_int(items[2], f"{key}[2]")
    if kind == "logspace":
        for j, x in ((0, start), (1, stop)):
            if x <= 0:
                raise chk.fail(f"{key}[{j}]", f"expected a positive number (logspace spaces values "
                               f"geometrically), got {x!r}")
    if num > 1 and start == stop:
        raise chk.fail(key, f"expected start != stop for {num} values, got {start!r} twice")
    if num == 1:
        return [start]
    if kind == "linspace":
        out = [start + (stop - start) * j / (num - 1) for j in range(num)]
    else:
        ratio = math.log(stop / start)
        out = [start * math.exp(ratio * j / (num - 1)) for j in range(num)]
    out[-1] = stop  # exact end points
    return out


def _distribution(chk: _Checker, value: object, key: str) -> Distribution:
    tab = chk.table(value, key, DIST_KEYS, required=("kind",))
    kind = chk.choice(tab["kind"], f"{key}.kind", DIST_KINDS)
    needed = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}[kind]
    allowed = {"uniform": ("low", "high"), "normal": ("mean", "std", "low", "high"),
               "lognormal": ("median", "sigma", "low", "high")}[kind]
    for k in tab:
        if k not in (*allowed, "kind", "relative"):
            raise chk.fail(f"{key}.{k}", f"not a parameter of a {kind} distribution "
                           f"(its keys: {', '.join(allowed)}, relative)")
    for k in needed:
        if k not in tab:
            raise chk.fail(f"{key}.{k}", f"missing required key of a {kind} distribution")
    rel = tab.get("relative", False)
    if not isinstance(rel, bool):
        raise chk.fail(f"{key}.relative", f"expected true or false, got {sf._describe(rel)}")  # noqa: SLF001
    num = {k: chk.number(tab[k], f"{key}.{k}") for k in allowed if k in tab}
    for k in ("std", "sigma", "median"):
        if k in num and num[k] <= 0:
            raise chk.fail(f"{key}.{k}", f"expected a positive number, got {num[k]!r}")
    if kind == "lognormal":
        for k in ("low", "high"):
            if k in num and num[k] <= 0:
                raise chk.fail(f"{key}.{k}", f"expected a positive number (a log-normal value is "
                               f"positive), got {num[k]!r}")
    if "low" in num and "high" in num and not num["low"] < num["high"]:
        raise chk.fail(f"{key}.high", f"expected a number above low = {num['low']!r}, got {num['high']!r}")
    dist = Distribution(kind, relative=rel, **num)  # type: ignore[arg-type]
    if dist.mass() < 1e-9:
        raise chk.fail(key, f"the bounds [{num.get('low')}, {num.get('high')}] hold probability "
                       f"{dist.mass():.3g} of the distribution; expected bounds around its centre")
    return dist


def _fill_arrays(doc: dict[str, Any], path: str) -> None:
    """An item of an array the base does not set (`initial_pose[0]` of a built-in) indexes the
    array's documented default, written into the base (which changes nothing it means)."""
    parts = split_path(path) or []
    for i, part in enumerate(parts):
        if isinstance(part, int):
            prefix = _render(parts[:i])
            if get_path(doc, prefix) is None:
                default = get_path(defaults_document(doc), prefix)
                if isinstance(default, list):
                    set_path(doc, prefix, default)
            return


def _check_path(chk: _Checker, path: str, key: str, bases: Sequence[Base]) -> None:
    """The path must be a key the scenario schema knows (checked with the base's own value, or
    a placeholder when the base does not set it: only an unknown-key error counts here)."""
    for b in bases:
        probe = get_path(b.doc, path)
        try:
            doc = document(b.doc, {path: probe if probe is not None else 1.0})
        except PathError as exc:
            raise chk.fail(key, f'"{path}": {exc}') from exc
        try:
            sf.parse({**doc, "controller": "both"}, chk.path)
        except sf.ScenarioFileError as exc:
            if exc.message.startswith("unknown key") and exc.key and _within(exc.key, path):
                raise chk.fail(key, f'"{path}" is not a scenario key: {exc.key}: {exc.message}') from exc


def _within(a: str, b: str) -> bool:
    """Whether key `a` is `b` or leads to it / lies under it."""
    return a == b or b.startswith((a + ".", a + "[")) or a.startswith((b + ".", b + "["))


def _check_value(chk: _Checker, path: str, value: object, key: str, bases: Sequence[Base],
                 what: str = "") -> None:
    """One axis value, alone in each base scenario, must pass the scenario schema."""
    for b in bases:
        doc = document(b.doc, {path: value})
        try:
            sf.parse({**doc, "controller": "both"}, chk.path)
        except sf.ScenarioFileError as exc:
            label = f"{what} {value!r}" if what else ""
            where = f" (base {b.label})" if len(bases) > 1 else ""
            raise chk.fail(key, f"{label + ': ' if label else ''}{exc.key or path}: {exc.message}{where}") from exc


def _base_value(chk: _Checker, path: str, base: Base, key: str) -> float:
    value = get_path(base.doc, path)
    if value is None:
        value = get_path(defaults_document(base.doc), path)
    x = sf._as_float(value)  # noqa: SLF001
    if x is None:
        raise chk.fail(key, f'a relative distribution multiplies the base value of "{path}", and the '
                       f"base scenario {base.label} has none (set it in [base.scenario] or use absolute values)")
    return x


def _check_overlaps(chk: _Checker, axes: Sequence[Axis]) -> None:
    for i, a in enumerate(axes):
        for j, b in enumerate(axes[:i]):
            if _within(a.path, b.path):
                raise chk.fail(f"axes[{i}].path", f'"{a.path}" overlaps axes[{j}].path "{b.path}"')


def _report(chk: _Checker, value: object, axes: Sequence[Axis], several_bases: bool) -> Report:
    tab = chk.table(value, "report", REPORT_KEYS)
    metric = chk.name(tab.get("metric", DEFAULT_METRIC), "report.metric")
    from ..metrics import UNITS

    if metric not in UNITS:
        raise chk.fail("report.metric", f"expected one of {', '.join(UNITS)}, got {sf._describe(metric)}"  # noqa: SLF001
                       f"{sf._suggest(metric, tuple(UNITS))}")  # noqa: SLF001
    heatmap = None
    if "heatmap" in tab:
        items = chk.array(tab["heatmap"], "report.heatmap", 2)
        grid = [a.path for a in axes if a.is_grid] + ([BASE_AXIS] if several_bases else [])
        for i, p in enumerate(items):
            chk.choice(p, f"report.heatmap[{i}]", grid)
        if items[0] == items[1]:
            raise chk.fail("report.heatmap[1]", "expected a second, different axis")
        heatmap = (items[0], items[1])
    worst = chk.positive_int(tab.get("worst", DEFAULT_WORST), "report.worst")
    return Report(metric, heatmap, worst)
