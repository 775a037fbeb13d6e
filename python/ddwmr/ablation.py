"""The hardware-realism ablation's outputs: ablation.json, ablation.md and ablation.png.

Rows are :class:`ddwmr.experiment.AblationRow`s (one hardware configuration each, its runs and
its verdict); nothing here runs a simulation. For each configuration and scenario the key
comparison is the position error RMS (docs/model.md §7.2): its switched/average ratio of
medians and the ensemble verdict (:func:`ddwmr.report.compare_ranges`); the tally counts every
ranked metric as :func:`ddwmr.report.paper_verdict` does.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .experiment import AblationRow
from .report import BUILTIN_SCENARIOS, Spread, compare_ranges

__all__ = ["KEY_METRIC", "ranking", "write_ablation_json", "write_ablation_md", "plot_ablation"]

#: The metric whose ranking the table and the figure follow.
KEY_METRIC = "pos_err_rms"


def _spread(run: Mapping[str, Any], key: str) -> Spread | None:
    stats = (run.get("ensemble") or {}).get(key)
    if stats is None:
        value = run.get("metrics", {}).get(key)
        if value is None or not math.isfinite(float(value)):
            return None
        return Spread(float(value), float(value), float(value))
    values = [float(stats[k]) for k in ("median", "min", "max")]
    return None if not all(math.isfinite(v) for v in values) else Spread(*values)


def ranking(row: AblationRow, key: str = KEY_METRIC) -> dict[str, dict[str, Any]]:
    """Per scenario: both controllers' spreads of `key`, the verdict and the ratio of medians
    switched/average (< 1: the switched controller tracks better)."""
    out: dict[str, dict[str, Any]] = {}
    by = {(str(r["scenario"]), str(r["controller"])): r for r in row.runs}
    scenarios = [s for s in BUILTIN_SCENARIOS if (s, "switched") in by] + sorted(
        {s for s, _ in by} - set(BUILTIN_SCENARIOS))
    for s in scenarios:
        sw, av = _spread(by.get((s, "switched"), {}), key), _spread(by.get((s, "average"), {}), key)
        ratio = sw.median / av.median if sw and av and av.median > 0 else math.nan
        out[s] = {"switched": sw, "average": av, "verdict": compare_ranges(sw, av), "ratio": ratio}
    return out


def _tally(row: AblationRow) -> dict[str, int]:
    v = row.verdict
    return {"compared": v.compared, "switched": v.switched_better, "similar": v.similar,
            "average": len(v.average_better), "undecided": v.overlapping}


def write_ablation_json(path: str | Path, rows: Sequence[AblationRow], meta: Mapping[str, Any]) -> None:
    """Every configuration's runs, tally and key-metric ranking."""
    def spread(s: Spread | None) -> dict[str, float] | None:
        return None if s is None else {"median": s.median, "min": s.lo, "max": s.hi}

    doc = {"meta": dict(meta), "key_metric": KEY_METRIC, "rows": [
        {
            "name": r.hardware.name,
            "label": r.hardware.label,
            "tally": _tally(r),
            "ranking": {s: {"verdict": v["verdict"], "ratio": v["ratio"], "switched": spread(v["switched"]),
                            "average": spread(v["average"])} for s, v in ranking(r).items()},
            "runs": r.runs,
        }
        for r in rows
    ]}
    Path(path).write_text(json.dumps(doc, indent=1, allow_nan=True) + "\n", encoding="utf-8")


def _mm(s: Spread | None) -> str:
    return "n/a" if s is None else f"{s.median * 1e3:.3g}"


def table(rows: Sequence[AblationRow]) -> list[str]:
    """The Markdown table: one line per configuration."""
    base = ranking(rows[0]) if rows else {}
    scenarios = list(base)
    head = ["configuration", *(f"{s}: sw / av [mm], ratio" for s in scenarios),
            "ranking of pos. RMS vs ideal", "tally: sw / similar / av / undecided"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        rk = ranking(r)
        cells = [f"**{r.hardware.name}** ({r.hardware.label})"]
        changed = []
        for s in scenarios:
            v = rk.get(s, {})
            cells.append(f"{_mm(v.get('switched'))} / {_mm(v.get('average'))}, {v.get('ratio', math.nan):.2g}"
                         f" ({v.get('verdict', 'n/a')})")
            if v.get("verdict") != base[s]["verdict"]:
                changed.append(f"{s}: {base[s]['verdict']} → {v.get('verdict')}")
        cells.append("; ".join(changed) if changed else "unchanged")
        t = _tally(r)
        cells.append(f"{t['switched']} / {t['similar']} / {t['average']} / {t['undecided']} of {t['compared']}")
        out.append("| " + " | ".join(cells) + " |")
    return out


def write_ablation_md(path: str | Path, rows: Sequence[AblationRow], meta: Mapping[str, Any],
                      figure: str | Path | None = None) -> None:
    """ablation.md: what was run, the table, the figure."""
    n = meta.get("ensemble_size", 1)
    lines = [
        "# Hardware realism: which non-ideality changes the ranking",
        "",
        f"Both controllers on the built-in scenarios at {meta.get('rate_hz')} Hz, "
        f"{meta.get('seconds')} s, {meta.get('plant')} plant, under each configuration below; "
        f"ensembles of {n} start poses (k·1 nm along x). Metrics on the true signals over "
        f"t ≥ {meta.get('metrics_from_s')} s (docs/model.md §7.2); values are ensemble medians. "
        "Every value of every configuration is the prototype preset's (docs/model.md §9, "
        "docs/power-stage.md); no gain is tuned.",
        "",
        "Each cell: position error RMS of the switched / average controller in mm, their ratio "
        "(below 1: the switched controller tracks better) and the verdict: `switched` or `average` "
        "when that controller's whole ensemble range lies below the other's, `similar` when the "
        "medians are within 10 %, `overlapping` otherwise. The tally counts all 8 ranked metrics "
        "of the 3 scenarios (switched better / similar / average better / undecided).",
        "",
        *table(rows),
        "",
    ]
    if figure is not None:
        lines += [f"![ablation]({Path(figure).name})", ""]
    Path(path).write_text("\n".join(lines), encoding="utf-8")


def plot_ablation(path: str | Path, rows: Sequence[AblationRow]) -> None:
    """Left: the switched/average ratio of the position error RMS (log scale; the ensemble's
    extreme ratios as bars) per configuration and scenario. Right: the tally of all ranked
    metrics."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 0.45 * len(rows) + 1.8))
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2.2, 1]}, sharey=True)
    names = [r.hardware.name for r in rows]
    ys = list(range(len(rows)))[::-1]
    scenarios = list(ranking(rows[0])) if rows else []
    marks = ["o", "s", "^", "D"]
    for k, s in enumerate(scenarios):
        dy = (k - (len(scenarios) - 1) / 2) * 0.22
        for y, r in zip(ys, rows, strict=True):
            v = ranking(r)[s]
            sw, av = v["switched"], v["average"]
            if sw is None or av is None or av.median <= 0:
                continue
            lo, hi = sw.lo / av.hi if av.hi > 0 else math.nan, sw.hi / av.lo if av.lo > 0 else math.nan
            left.plot([lo, hi], [y + dy, y + dy], color=f"C{k}", lw=1.2)
            left.plot(v["ratio"], y + dy, marks[k % 4], color=f"C{k}", label=s if y == ys[0] else None)
    left.axvline(1.0, color="0.4", lw=0.8)
    left.set_xscale("log")
    left.set_xlabel("position error RMS, switched / average (< 1: switched better)")
    left.set_yticks(ys, names)
    left.legend(loc="best", fontsize=8)
    left.grid(True, axis="x", which="both", alpha=0.3)
    parts = [("switched", "tab:blue"), ("similar", "0.7"), ("undecided", "0.85"), ("average", "tab:orange")]
    for y, r in zip(ys, rows, strict=True):
        t, start = _tally(r), 0
        for key, colour in parts:
            right.barh(y, t[key], left=start, color=colour, label=key if y == ys[0] else None)
            start += t[key]
    right.set_xlabel("ranked comparisons (8 metrics x 3 scenarios)")
    right.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(str(path), dpi=110)
