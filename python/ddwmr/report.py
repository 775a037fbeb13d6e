"""metrics.json, report.md and the terminal summary for switched-vs-average runs.

A *run* is a plain dict ``{"scenario": str, "controller": str, "metrics": {key: float}}``
with the metric keys of ``ddwmr.Simulation.metrics()`` (docs/model.md §7), optionally with
``"ensemble": {key: {"median", "min", "max"}}`` over several runs of the same pair from
slightly different initial poses (see `ensemble_summary`), and ``"faults"``: a list of
``{"member": k, "tick": int, "t": float}``, one per run (ensemble member k) whose safe state
latched. Without an ensemble a value is its own range, and every rule below reduces to the
single-run one (`compare`). ``"f32"`` (optional, `ddwmr reproduce --precision f32`): the same
pair run with the single-precision controller, ``{"metrics": {...}, "faults": [...]}``; each of
its metrics is checked against the double-precision range widened by `F32_WIDEN` (`f32_inside`)
and shown beside it; it takes no part in the ranking. A scenario where either controller faulted is not ranked. Nothing
here runs a simulation, so the comparison logic is testable on hand-made numbers.

Names (scenarios come from files anyone may write) are shown through `printable`: control
characters are escaped, so they cannot move the cursor, colour the terminal or start lines.
"""

from __future__ import annotations

import json
import math
import unicodedata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from .config import BUILTIN_SCENARIOS
from .files import staged

__all__ = [
    "METRICS",
    "WINDOWED",
    "mask_empty_window",
    "SIMILAR_REL",
    "MetricInfo",
    "Spread",
    "compare",
    "compare_ranges",
    "ensemble_summary",
    "F32_WIDEN",
    "f32_inside",
    "faults",
    "printable",
    "paper_verdict",
    "summary_table",
    "write_metrics_json",
    "write_report_md",
]

# "similar" in the paper's "better than, or at least similar to" is not
# quantified there; 10 % of the larger value is the threshold used throughout.
SIMILAR_REL = 0.10


@dataclass(frozen=True)
class MetricInfo:
    key: str
    label: str
    unit: str
    ranked: bool  # errors are ranked (lower is better); switching frequency is only reported


METRICS: tuple[MetricInfo, ...] = (
    MetricInfo("pos_err_rms", "position error RMS", "m", True),
    MetricInfo("pos_err_max", "position error max", "m", True),
    MetricInfo("pos_err_end", "position error at end", "m", True),
    MetricInfo("heading_err_max", "heading error max", "rad", True),
    MetricInfo("omega_err_rms_r", "right wheel-speed error RMS", "rad/s", True),
    MetricInfo("omega_err_rms_l", "left wheel-speed error RMS", "rad/s", True),
    MetricInfo("v_err_rms_r", "right voltage error RMS", "V", True),
    MetricInfo("v_err_rms_l", "left voltage error RMS", "V", True),
    MetricInfo("switch_freq_r", "right switching frequency", "Hz", False),
    MetricInfo("switch_freq_l", "left switching frequency", "Hz", False),
)
# Metrics accumulated over the t >= 2 s window; the end error is taken at the last step
# whatever the window holds.
WINDOWED: frozenset[str] = frozenset(m.key for m in METRICS if m.key != "pos_err_end")
_PAIR = ("switched", "average")  # compared in this order
_SCENARIO_ORDER = BUILTIN_SCENARIOS


# --------------------------------------------------------------------------- text


def printable(text: object) -> str:
    """`text` with control and format characters (ANSI escapes, newlines, bidi overrides, line
    separators) shown as ``\\xNN`` / ``\\uNNNN``, so a name is one harmless run of text."""

    def shown(ch: str) -> str:
        if unicodedata.category(ch) not in ("Cc", "Cf", "Zl", "Zp"):
            return ch
        code = ord(ch)
        return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"

    return "".join(shown(ch) for ch in str(text))


# The single-precision controller's metrics count as faithful when inside the double-precision
# min-max range widened by 10 % of each end's magnitude: [min - 0.1 |min|, max + 0.1 |max|].
F32_WIDEN = 0.10

# --------------------------------------------------------------------------- logic


def faults(run: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The run's faults (one per member whose safe state latched; empty for a healthy run)."""
    return list(run.get("faults") or [])


def _fault_text(run: Mapping[str, Any]) -> str:
    """'latched at t = 3 s (tick 150000)', with the member for an ensemble."""
    parts = []
    for f in faults(run):
        member = f" in run k = {f['member']}" if _has_ensemble(run) else ""
        parts.append(f"at t = {float(f['t']):g} s (tick {int(f['tick'])}){member}")
    return "the safe state latched " + ", ".join(parts)


def mask_empty_window(metrics: Mapping[str, float]) -> dict[str, float]:
    """NaN for windowed metrics when the window had no samples (`samples` = 0, e.g. a
    run shorter than 2 s): the simulator then reports 0, which would read as perfect."""
    out = {k: float(v) for k, v in metrics.items()}
    if out.get("samples", 1.0) == 0:
        out.update({k: math.nan for k in WINDOWED if k in out})
    return out


def _value(metrics: Mapping[str, Any], key: str) -> float | None:
    """A metric as a finite float, or None when missing / NaN (e.g. a run shorter
    than the 2 s metrics window)."""
    raw = metrics.get(key)
    if raw is None:
        return None
    value = float(raw)
    return value if math.isfinite(value) else None


def compare(switched: float | None, average: float | None) -> str:
    """'switched' | 'average' | 'similar' | 'n/a' for a lower-is-better metric.

    Similar means within SIMILAR_REL of the larger magnitude, so the verdict is
    symmetric in its arguments.
    """
    if switched is None or average is None:
        return "n/a"
    scale = max(abs(switched), abs(average))
    if abs(switched - average) <= SIMILAR_REL * scale:
        return "similar"
    return "switched" if switched < average else "average"


class Spread(NamedTuple):
    """A metric over an ensemble: median and min-max range (all equal for a single run)."""

    median: float
    lo: float
    hi: float


def ensemble_summary(members: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """{metric: {"median", "min", "max"}} over the members' metrics (docs/model.md §7 keys that
    the members have). NaN for all three when any member has no value: a range that
    leaves a member out would not be the whole range."""
    out: dict[str, dict[str, float]] = {}
    for info in METRICS:
        if not any(info.key in m for m in members):
            continue
        values = [_value(m, info.key) for m in members]
        finite = sorted(v for v in values if v is not None)
        if not finite or len(finite) < len(values):
            out[info.key] = {"median": math.nan, "min": math.nan, "max": math.nan}
            continue
        mid = len(finite) // 2
        median = finite[mid] if len(finite) % 2 else 0.5 * (finite[mid - 1] + finite[mid])
        out[info.key] = {"median": median, "min": finite[0], "max": finite[-1]}
    return out


def _has_ensemble(run: Mapping[str, Any]) -> bool:
    return bool(run.get("ensemble"))


def _spread(run: Mapping[str, Any], key: str) -> Spread | None:
    """The run's ensemble statistics for `key`, else its single value as a zero-width
    range; None when there is no finite value."""
    stats = (run.get("ensemble") or {}).get(key)
    if stats is not None:
        median, lo, hi = (_value(stats, k) for k in ("median", "min", "max"))
        return None if median is None or lo is None or hi is None else Spread(median, lo, hi)
    value = _value(run.get("metrics", {}), key)
    return None if value is None else Spread(value, value, value)


def _widened(spread: Spread) -> tuple[float, float]:
    return spread.lo - F32_WIDEN * abs(spread.lo), spread.hi + F32_WIDEN * abs(spread.hi)


def f32_inside(run: Mapping[str, Any]) -> dict[str, bool | None]:
    """Per metric: is the run's single-precision value inside the double-precision range (the
    ensemble's, else the single value) widened by `F32_WIDEN`? None where either side has no
    value; empty without an f32 block. A faulted f32 run is inside nowhere."""
    single = run.get("f32")
    if not single:
        return {}
    faulted = bool(single.get("faults"))
    out: dict[str, bool | None] = {}
    for info in METRICS:
        spread, value = _spread(run, info.key), _value(single.get("metrics", {}), info.key)
        if spread is None or value is None:
            out[info.key] = False if faulted else None
            continue
        lo, hi = _widened(spread)
        out[info.key] = not faulted and lo <= value <= hi
    return out


def _has_f32(runs: Sequence[Mapping[str, Any]]) -> bool:
    return any(r.get("f32") for r in runs)


def _f32_cell(run: Mapping[str, Any], info: MetricInfo) -> str:
    """The f32 value and whether it is inside the widened f64 range."""
    single = run.get("f32")
    if not single:
        return "n/a"
    value = _value(single.get("metrics", {}), info.key)
    if value is None:
        return "n/a"
    inside = f32_inside(run).get(info.key)
    mark = "" if inside is None else " (inside)" if inside else " (**outside**)"
    return _fmt_short(value, info.unit) + mark


def f32_statement(scenario: str, per_ctrl: Mapping[str, Mapping[str, Any]]) -> str:
    """One sentence on the single-precision runs of a scenario ('' when there are none)."""
    parts, checked = [], 0
    for c, run in per_ctrl.items():
        if not run.get("f32"):
            continue
        inside = f32_inside(run)
        checked += 1
        if faults(run["f32"]):
            parts.append(f"the {printable(c)} controller's f32 run faulted")
            continue
        outside = [k for k, v in inside.items() if v is False]
        if outside:
            parts.append(f"the {printable(c)} controller's f32 {_labels(outside)} fell outside the f64 range "
                         f"widened by {F32_WIDEN:.0%}")
    if not checked:
        return ""
    if not parts:
        return (f"On {printable(scenario)}, every metric of the f32 controller lay inside the f64 "
                f"range widened by {F32_WIDEN:.0%}.")
    return f"On {printable(scenario)}, " + "; ".join(parts) + "."


def _median(run: Mapping[str, Any], key: str) -> float | None:
    spread = _spread(run, key)
    return None if spread is None else spread.median


def compare_ranges(switched: Spread | None, average: Spread | None) -> str:
    """'switched' | 'average' | 'similar' | 'overlapping' | 'n/a' for a lower-is-better
    metric measured over an ensemble.

    'similar' when the medians are within SIMILAR_REL (as `compare`); otherwise a
    controller is better only if its whole range lies below the other's whole range;
    if the ranges overlap the ensemble does not decide ('overlapping'). Similarity is
    tested first so that 'similar' keeps its single-run meaning and, for zero-width
    ranges (one run), the result is exactly `compare` of the two values.
    """
    if switched is None or average is None:
        return "n/a"
    if compare(switched.median, average.median) == "similar":
        return "similar"
    if switched.hi < average.lo:
        return "switched"
    if average.hi < switched.lo:
        return "average"
    return "overlapping"


def _ordered_scenarios(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    names = list(dict.fromkeys(str(r["scenario"]) for r in runs))
    known = [n for n in _SCENARIO_ORDER if n in names]
    return known + [n for n in names if n not in known]


def _ordered_controllers(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    names = list(dict.fromkeys(str(r["controller"]) for r in runs))
    known = [n for n in _PAIR if n in names]
    return known + [n for n in names if n not in known]


def _by_scenario(runs: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Mapping[str, Any]]]:
    """{scenario: {controller: run}}; a later run of the same pair wins."""
    table: dict[str, dict[str, Mapping[str, Any]]] = {}
    for run in runs:
        table.setdefault(str(run["scenario"]), {})[str(run["controller"])] = run
    return table


def _ranged(runs: Sequence[Mapping[str, Any]]) -> bool:
    """True when the runs carry ensemble statistics (the range rule is then in force)."""
    return any(_has_ensemble(r) for r in runs)


def _verdicts(per_ctrl: Mapping[str, Mapping[str, Any]]) -> dict[str, str]:
    """Verdict per ranked metric for one scenario ('n/a' without both controllers, 'faulted'
    when either faulted: its metrics are not those of a working loop)."""
    sw = per_ctrl.get("switched", {})
    av = per_ctrl.get("average", {})
    if faults(sw) or faults(av):
        return {m.key: "faulted" for m in METRICS if m.ranked}
    return {m.key: compare_ranges(_spread(sw, m.key), _spread(av, m.key)) for m in METRICS if m.ranked}


@dataclass(frozen=True)
class Verdict:
    """Outcome of setting all runs against the paper's claim."""

    compared: int  # ranked comparisons with values on both sides, overlapping ones included
    switched_better: int
    similar: int
    average_better: list[tuple[str, str]]  # (scenario, metric key)
    overlapping: int = 0  # ensemble ranges overlap: counted neither as better nor as worse
    ranged: bool = False  # the runs carried ensembles, so "better" means separated ranges

    @property
    def agrees(self) -> bool:
        """Every comparison decided, none for the average controller."""
        return self.compared > 0 and not self.average_better and not self.overlapping


def paper_verdict(runs: Sequence[Mapping[str, Any]]) -> Verdict:
    """Count ranked comparisons over every scenario that has both controllers and no fault."""
    counts = {"switched": 0, "similar": 0, "overlapping": 0}
    worse: list[tuple[str, str]] = []
    table = _by_scenario(runs)
    for scenario in _ordered_scenarios(runs):
        for key, verdict in _verdicts(table[scenario]).items():
            if verdict == "average":
                worse.append((scenario, key))
            elif verdict in counts:
                counts[verdict] += 1
    compared = sum(counts.values()) + len(worse)
    return Verdict(compared, counts["switched"], counts["similar"], worse, counts["overlapping"], _ranged(runs))


# --------------------------------------------------------------------------- formatting


def _fmt(value: float | None, unit: str) -> str:
    if value is None:
        return "n/a"
    if unit == "Hz":
        return f"{value:,.0f}"
    return f"{value:.4g}"


def _fmt_short(value: float, unit: str) -> str:
    """Two significant figures (more would be noise), e.g. 4.3e-4; Hz as whole numbers."""
    if unit == "Hz":
        return f"{value:,.0f}"
    if value == 0:
        return "0"
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _missing(run: Mapping[str, Any], key: str) -> str:
    """How a metric without a value is shown: "n/a" when its window had no samples (or the
    count is unknown), else the non-finite value itself ("nan", "inf": the run went
    non-finite)."""
    metrics = run.get("metrics", {})
    raw, samples = metrics.get(key), metrics.get("samples")
    if raw is None or not samples or _has_ensemble(run):  # no samples, or not known to have any
        return "n/a"
    return str(float(raw))


def _fmt_cell(run: Mapping[str, Any], info: MetricInfo) -> str:
    """A report.md cell: the value, or for an ensemble `median (min–max)`."""
    spread = _spread(run, info.key)
    if spread is None:
        return _missing(run, info.key)
    if not _has_ensemble(run):
        return _fmt(spread.median, info.unit)
    lo, hi = _fmt_short(spread.lo, info.unit), _fmt_short(spread.hi, info.unit)
    return f"{_fmt_short(spread.median, info.unit)} ({lo}–{hi})"


def _better_cell(info: MetricInfo, verdict: str | None) -> str:
    if not info.ranked:
        return "(not ranked)"
    return verdict if verdict and verdict != "n/a" else "n/a"


def _shown(run: Mapping[str, Any], key: str, unit: str) -> str:
    """A terminal cell: the median (the value), or why there is none."""
    value = _median(run, key)
    return _missing(run, key) if value is None else _fmt(value, unit)


def _labels(keys: Sequence[str]) -> str:
    names = [next(m.label for m in METRICS if m.key == k) for k in keys]
    if len(names) <= 1:
        return "".join(names)
    return ", ".join(names[:-1]) + " and " + names[-1]


def scenario_statement(scenario: str, per_ctrl: Mapping[str, Mapping[str, Any]]) -> str:
    """Plain-language sentence(s): who tracked better on which metric."""
    scenario = printable(scenario)
    faulted = [c for c in per_ctrl if faults(per_ctrl[c])]
    if faulted:
        said = "; ".join(f"the {printable(c)} controller's {_fault_text(per_ctrl[c])}" for c in faulted)
        return f"On {scenario}, {said}, so its metrics are not those of a working loop and nothing is ranked."
    if not all(c in per_ctrl for c in _PAIR):
        return f"On {scenario}, only {', '.join(printable(c) for c in per_ctrl)} was run, so nothing is compared."
    verdicts = _verdicts(per_ctrl)
    ranged = _ranged(list(per_ctrl.values()))
    outcomes = ("switched", "average", "similar", "overlapping", "n/a")
    groups = {v: [k for k, vv in verdicts.items() if vv == v] for v in outcomes}
    better = " (ranges apart)" if ranged else ""
    parts = []
    if groups["switched"]:
        parts.append(f"the switched controller tracked better{better} on {_labels(groups['switched'])}")
    if groups["average"]:
        parts.append(f"the average controller tracked better{better} on {_labels(groups['average'])}")
    if groups["similar"]:
        within = "medians within 10 %" if ranged else "within 10 %"
        parts.append(f"the two were similar ({within}) on {_labels(groups['similar'])}")
    if groups["overlapping"]:
        parts.append(f"the ranges overlapped, so the ensemble does not decide, on {_labels(groups['overlapping'])}")
    if groups["n/a"]:
        parts.append(f"{_labels(groups['n/a'])} could not be compared (no value)")
    text = f"On {scenario}, " + "; ".join(parts) + "."
    sw, av = per_ctrl["switched"], per_ctrl["average"]
    freq = (
        f" Switching frequency (reported, not ranked{'; medians' if ranged else ''}): switched "
        f"{_fmt(_median(sw, 'switch_freq_r'), 'Hz')} / {_fmt(_median(sw, 'switch_freq_l'), 'Hz')} Hz, "
        f"average {_fmt(_median(av, 'switch_freq_r'), 'Hz')} / {_fmt(_median(av, 'switch_freq_l'), 'Hz')} Hz "
        f"(right / left)."
    )
    return text + freq


def _worse_by_scenario(worse: Sequence[tuple[str, str]]) -> str:
    """'every ranked metric on nominal; all but X on load-steps; Y and Z on ...'."""
    ranked = [m.key for m in METRICS if m.ranked]
    groups: dict[str, list[str]] = {}
    for scenario, key in worse:
        groups.setdefault(scenario, []).append(key)
    parts = []
    for scenario, keys in groups.items():
        if len(keys) == len(ranked):
            parts.append(f"every ranked metric on {scenario}")
        elif 2 * len(keys) > len(ranked):
            parts.append(f"all ranked metrics but {_labels([k for k in ranked if k not in keys])} on {scenario}")
        else:
            parts.append(f"{_labels(keys)} on {scenario}")
    return "; ".join(parts)


def verdict_sentence(verdict: Verdict) -> str:
    """The closing sentence against the paper's claim (§3.3.2 and §4)."""
    claim = (
        "the paper's claim that the switched controller performs better than, or at "
        "least similar to, the average controller"
    )
    if verdict.compared == 0:
        return f"No scenario has values for both controllers, so {claim} could not be checked."
    worse = len(verdict.average_better)
    if verdict.ranged:
        tally = (
            f"of {verdict.compared} ranked comparisons, the switched controller was better (ranges "
            f"apart) on {verdict.switched_better}, similar (medians within 10 %) on {verdict.similar}, "
            f"worse (ranges apart) on {worse} and undecided (ranges overlap) on {verdict.overlapping}"
        )
        by = "with its whole range below the switched controller's"
    else:
        tally = (
            f"of {verdict.compared} ranked comparisons, the switched controller was better on "
            f"{verdict.switched_better}, similar (within 10 %) on {verdict.similar} and worse on {worse}"
        )
        by = "by more than 10 %"
    if verdict.agrees:
        return f"The simulation agrees with {claim}: {tally}."
    if not worse:
        return (
            f"The simulation does not contradict {claim}, but does not confirm it everywhere either: "
            f"{tally}; the undecided comparisons could go either way."
        )
    # Say plainly when the claim fails on most comparisons, not just "not fully".
    judgement = "does not agree" if 2 * worse > verdict.compared else "agrees only in part"
    return (
        f"The simulation {judgement} with {claim}: {tally}. The average controller was better "
        f"{by} on {_worse_by_scenario(verdict.average_better)}."
    )


def _md_table(per_ctrl: Mapping[str, Mapping[str, Any]], controllers: Sequence[str]) -> list[str]:
    verdicts = _verdicts(per_ctrl)
    single = [c for c in controllers if per_ctrl.get(c, {}).get("f32")]
    head = ["metric", "unit", *(printable(c) for c in controllers), *(f"{printable(c)} f32" for c in single),
            "better"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for info in METRICS:
        cells = [_fmt_cell(per_ctrl.get(c, {}), info) for c in controllers]
        cells += [_f32_cell(per_ctrl[c], info) for c in single]
        better = _better_cell(info, verdicts.get(info.key))
        lines.append("| " + " | ".join([info.label, info.unit, *cells, better]) + " |")
    return lines


def summary_table(runs: Sequence[Mapping[str, Any]], meta: Mapping[str, Any] | None = None) -> str:
    """Fixed-width text table per scenario for the terminal; for ensembles the values
    are medians (the ranges are in report.md)."""
    controllers = _ordered_controllers(runs)
    table = _by_scenario(runs)
    width = max(len(m.label) + len(m.unit) + 3 for m in METRICS)
    out: list[str] = []
    if _ranged(runs):
        size = (meta or {}).get("ensemble_size")
        of = f" of {size} runs" if size else ""
        out += [f"Values are medians{of} per controller and scenario; 'better' needs the min-max "
                "ranges apart (see report.md).", ""]
    for scenario in _ordered_scenarios(runs):
        per_ctrl = table[scenario]
        verdicts = _verdicts(per_ctrl)
        out.append(printable(scenario))
        ranked = all(c in per_ctrl for c in _PAIR)
        better_head = "  better" if ranked else ""
        header = f"  {'metric':<{width}}" + "".join(f"{printable(c):>14}" for c in controllers) + better_head
        out.append(header.rstrip())
        for info in METRICS:
            name = f"{info.label} [{info.unit}]"
            values = (_shown(per_ctrl.get(c, {}), info.key, info.unit) for c in controllers)
            cells = "".join(f"{v:>14}" for v in values)
            better = _better_cell(info, verdicts.get(info.key)) if ranked else ""
            out.append(f"  {name:<{width}}{cells}  {better}".rstrip())
        for c in controllers:
            if faults(per_ctrl.get(c, {})):
                out.append(f"  FAULT {printable(c)}: {_fault_text(per_ctrl[c])}; not ranked")
        if _has_f32(list(per_ctrl.values())):
            out.append("  " + f32_statement(scenario, per_ctrl))
        out.append("")
    if all(c in controllers for c in _PAIR):
        out.append(verdict_sentence(paper_verdict(runs)))
    return "\n".join(out).rstrip() + "\n"


# --------------------------------------------------------------------------- files


def _json_safe(value: object) -> object:
    """NaN/inf are not JSON; write them as null so every reader can load the file."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return _json_safe(value.item())
    return value


def write_metrics_json(path: str | Path, runs: Sequence[Mapping[str, Any]], meta: Mapping[str, Any]) -> None:
    """metrics.json: {"meta", "units", "runs": [{scenario, controller, metrics[, ensemble]}]}.

    `ensemble` ({metric: {"median", "min", "max"}}) is written for runs that have one; `faults`
    (a list, empty for a healthy run) for every run. Written to a temporary name and renamed
    when complete."""

    def entry(r: Mapping[str, Any]) -> dict[str, Any]:
        out = {"scenario": r["scenario"], "controller": r["controller"], "metrics": dict(r["metrics"])}
        if _has_ensemble(r):
            out["ensemble"] = {k: dict(v) for k, v in r["ensemble"].items()}
        out["faults"] = [dict(f) for f in faults(r)]
        if r.get("f32"):
            out["f32"] = {"metrics": dict(r["f32"]["metrics"]), "faults": [dict(f) for f in faults(r["f32"])],
                          "inside_widened_f64_range": f32_inside(r)}
        return out

    doc = {"meta": dict(meta), "units": {m.key: m.unit for m in METRICS}, "runs": [entry(r) for r in runs]}
    text = json.dumps(_json_safe(doc), indent=2, allow_nan=False)
    with staged(path) as tmp:
        tmp.write_text(text + "\n", encoding="utf-8")


def _describe_events(events: Sequence[Mapping[str, Any]]) -> str:
    if not events:
        return "no parameter events"
    parts = []
    for ev in events:
        side = "both converters" if ev.get("converter", "both") == "both" else f"{ev['converter']} converter"
        percent = float(ev["scale"]) * 100
        parts.append(f"{ev['quantity']} = {percent:g} % of nominal from t = {float(ev['t']):g} s ({side})")
    return "; ".join(parts)


def _what_was_run(meta: Mapping[str, Any], runs: Sequence[Mapping[str, Any]]) -> list[str]:
    versions = meta.get("versions", {})
    seconds = meta.get("seconds")
    lines = [
        "## What was run",
        "",
        (
            f"- Controllers: {', '.join(_ordered_controllers(runs))} "
            "(switched: the paper's eq. 37-42; average: ref. [7], eq. 37-40, 43-44 with a "
            "sigma-delta modulator), each with the paper's own gains (§3.2)."
        ),
        f"- Plant: {meta.get('plant', 'n/a')}; base rate {meta.get('rate_hz', 'n/a')} Hz"
        + (f"; {float(seconds):g} s simulated per run" if seconds is not None else "") + ".",
        (
            "- Metrics: docs/model.md §7, accumulated by the simulator at the full base rate over "
            "t >= 2 s (the position error at end is taken at the last step); a value "
            "shown as n/a had no samples (e.g. a run shorter than 2 s), one shown as nan or inf "
            "is not finite."
        ),
        (
            f"- Versions: ddwmr {versions.get('ddwmr', 'n/a')}, "
            f"numpy {versions.get('numpy', 'n/a')}, Python {versions.get('python', 'n/a')}; "
            f"date {meta.get('date', 'n/a')}."
        ),
    ]
    if _ranged(runs):
        lines.append(_ensemble_bullet(meta))
    if _has_f32(runs):
        lines.append(
            "- Single precision: the f32 columns are one run (k = 0) of each controller computing in "
            "`f32` (controller and reference robot; the plant and the metrics stay `f64`, docs/model.md "
            "§10). Each value is marked inside or outside the f64 "
            + ("ensemble's min–max range" if _ranged(runs) else "value")
            + f" widened by {F32_WIDEN:.0%} of each end's magnitude. The f32 runs are not ranked."
        )
    scenarios = meta.get("scenarios", {})
    for name in _ordered_scenarios(runs):
        if name in scenarios:
            lines.append(f"- Scenario {printable(name)}: {_describe_events(scenarios[name])}.")
    faulted = [r for r in runs if faults(r)]
    if faulted:
        lines.append(
            "- **Faults**: "
            + "; ".join(f"{printable(r['scenario'])} / {printable(r['controller'])}: {_fault_text(r)}" for r in faulted)
            + ". A faulted run holds u = 0 from the latch on; it is reported but not ranked."
        )
    return lines


def _ensemble_bullet(meta: Mapping[str, Any]) -> str:
    size = meta.get("ensemble_size")
    offsets = [float(x) for x in meta.get("ensemble_offsets_m") or []]
    times = f"{size} times" if size else "several times"
    shown = ", ".join(f"{x:g}" for x in offsets)
    where = f" ({shown} m)" if offsets else ""
    return (
        f"- Ensemble: each controller was run on each scenario {times}, the initial x position offset "
        f"by k·1e-9 m for k = 0, 1, ...{where}. Both loops are switched systems, chaotic at the ripple "
        "level: moving the start by 1e-12 m already moves these metrics by up to 2× (5× for the average "
        "hierarchy's heading maximum; `python benches/python/sensitivity.py`), so one run's digits are "
        "partly noise. A nanometre is far below any physical tolerance of the robot; the offset changes "
        "nothing a real system could tell apart and only decorrelates the switching. Tables show the "
        "median and, in brackets, the min–max over the ensemble; figures show the k = 0 run; "
        "metrics.json holds the k = 0 metrics and the ensemble statistics."
    )


_SINGLE_RULE = "Lower is better for every error; 'similar' means within 10 % of the larger value."
_RANGE_RULE = (
    "Lower is better for every error. The rule respects the ensemble's spread: 'similar' means the "
    "medians are within 10 % of the larger median; otherwise a controller is 'better' only if its whole "
    "min–max range lies below the other's whole range (the ranges do not overlap), and 'overlapping' "
    "means they overlap, so the ensemble does not decide: such a comparison is counted neither as "
    "better nor as worse."
)


def write_report_md(
    path: str | Path,
    runs: Sequence[Mapping[str, Any]],
    meta: Mapping[str, Any],
    figures: Mapping[str, str | Path] | None = None,
) -> None:
    """report.md: what was run, a table and a statement per scenario, figures,
    and a closing sentence against the paper's claim.

    `meta["scenarios"]` (optional) maps a scenario name to its events as dicts
    (t, quantity, scale, converter) for the description; `figures` maps a
    scenario name to an image path, written relative to the report's folder.
    """
    target = Path(path)
    figures = figures or {}
    controllers = _ordered_controllers(runs)
    table = _by_scenario(runs)
    lines = ["# ddwmr: switched vs average controller", "", *_what_was_run(meta, runs), ""]
    for scenario in _ordered_scenarios(runs):
        lines += [f"## Scenario: {printable(scenario)}", "", *_md_table(table[scenario], controllers), ""]
        lines += [scenario_statement(scenario, table[scenario]), ""]
        if _has_f32(list(table[scenario].values())):
            lines += [f32_statement(scenario, table[scenario]), ""]
        if scenario in figures:
            lines += [f"![{printable(scenario)}]({_relative(figures[scenario], target.parent)})", ""]
    lines += [
        "## Against the paper",
        "",
        verdict_sentence(paper_verdict(runs)),
        "",
        (
            (_RANGE_RULE if _ranged(runs) else _SINGLE_RULE)
            + " This is a simulation of an ideal plant with assumed motor parameters "
            "(docs/model.md §2), not the paper's prototype: it tests the control laws, not the "
            "hardware. Each controller runs with its own gains from the paper (§3.2), so a "
            "difference reflects the low-level law and the tuning together. The paper's "
            "claim rests on a visual assessment of Figs. 5-6; the numbers here are the "
            "metrics of docs/model.md §7."
        ),
        "",
    ]
    with staged(target) as tmp:
        tmp.write_text("\n".join(lines), encoding="utf-8")


def _relative(figure: str | Path, base: Path) -> str:
    fig = Path(figure)
    try:
        return fig.resolve().relative_to(base.resolve()).as_posix()
    except ValueError:
        return fig.as_posix()
