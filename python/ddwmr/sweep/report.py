"""report.md and figures of a study, from its cases table (nothing here runs a simulation).

- Grids with two or more axes of several values: heatmaps of the chosen metric per controller
  and of switched minus average, over two axes (``[report] heatmap``, default: the two axes
  with the most values), one figure per base scenario; every other axis is summarised by the
  median over its values (the text says which).
- Monte-Carlo: box plots of the chosen metric per controller (and base), and the empirical
  CDF of the maximum position error.
- The worst cases by the chosen metric, and every failed case with its error.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from ..metrics import UNITS
from .study import BASE_AXIS, Study

__all__ = ["heatmap_axes", "write_report"]

ECDF_METRIC = "pos_err_max"


def _fmt(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _key(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def heatmap_axes(study: Study) -> tuple[str, str] | None:
    """The (x, y) axes of the heatmaps, or None when the study is not a 2-D grid."""
    if study.report.heatmap is not None:
        return study.report.heatmap
    sized = [(len(a.values or ()), a.path) for a in study.grid_axes if len(a.values or ()) > 1]
    if len(study.bases) > 1 and len(sized) < 2:
        sized.append((len(study.bases), BASE_AXIS))
    if len(sized) < 2:
        return None
    sized.sort(key=lambda t: -t[0])  # stable: file order among equals
    x, y = sorted(sized[:2], key=lambda t: [s[1] for s in sized].index(t[1]))
    return (x[1], y[1])


def _grid(cases: pa.Table, x: str, y: str, column: str, where: dict[str, Any]) -> tuple[list, list, np.ndarray]:
    xs_all, ys_all, vals = cases.column(x).to_pylist(), cases.column(y).to_pylist(), cases.column(column).to_pylist()
    keep = [all(_key(cases.column(k)[i].as_py()) == _key(v) for k, v in where.items()) for i in range(len(vals))]
    xs = sorted({_key(v) for v, k in zip(xs_all, keep, strict=True) if k}, key=_sort_key)
    ys = sorted({_key(v) for v, k in zip(ys_all, keep, strict=True) if k}, key=_sort_key)
    cells: dict[tuple[Any, Any], list[float]] = defaultdict(list)
    for xv, yv, v, k in zip(xs_all, ys_all, vals, keep, strict=True):
        if k and v is not None and math.isfinite(v):
            cells[(_key(xv), _key(yv))].append(float(v))
    grid = np.full((len(ys), len(xs)), np.nan)
    for (xv, yv), vs in cells.items():
        grid[ys.index(yv), xs.index(xv)] = float(np.median(vs))
    return xs, ys, grid


def _sort_key(v: Any) -> Any:
    return (0, v) if isinstance(v, int | float) else (1, str(v))


def _heatmap_figure(cases: pa.Table, study: Study, x: str, y: str, where: dict[str, Any], metric: str,
                    path: Path, title: str) -> dict[str, np.ndarray]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, TwoSlopeNorm

    panels: list[tuple[str, np.ndarray, Any, str]] = []
    grids: dict[str, np.ndarray] = {}
    xs: list[Any] = []
    ys: list[Any] = []
    for c in study.controllers:
        xs, ys, g = _grid(cases, x, y, f"{c}.{metric}", where)
        grids[c] = g
        finite = g[np.isfinite(g)]
        positive = finite.size and finite.min() > 0 and finite.max() > finite.min()
        norm = LogNorm(finite.min(), finite.max()) if positive else None
        panels.append((f"{c}: {metric} [{UNITS.get(metric, '')}]", g, norm, "viridis"))
    if "switched" in grids and "average" in grids:
        d = grids["switched"] - grids["average"]
        grids["difference"] = d
        span = float(np.nanmax(np.abs(d))) if np.isfinite(d).any() else 1.0
        span = span or 1.0
        panels.append((f"switched − average: {metric} (< 0: switched better)", d,
                       TwoSlopeNorm(0.0, -span, span), "RdBu_r"))
    fig, axs = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 0.45 * len(ys) + 2.6), squeeze=False)
    for ax, (label, g, norm, cmap) in zip(axs[0], panels, strict=True):
        im = ax.imshow(np.ma.masked_invalid(g), origin="lower", aspect="auto", cmap=cmap, norm=norm)
        ax.set_xticks(range(len(xs)), [_fmt(v) for v in xs], rotation=60, fontsize=7)
        ax.set_yticks(range(len(ys)), [_fmt(v) for v in ys], fontsize=8)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(label, fontsize=9)
        for (i, j), v in np.ndenumerate(g if len(xs) <= 8 else np.empty((0, 0))):  # legible only when few
            if np.isfinite(v):
                ax.text(j, i, f"{v:.2g}", ha="center", va="center", fontsize=5.5, color="k",
                        bbox={"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.5})
        fig.colorbar(im, ax=ax, shrink=0.85)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return grids


def _distribution_figures(cases: pa.Table, study: Study, metric: str, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: list[tuple[str, str, np.ndarray]] = []  # (label, controller, values)
    bases = [b.label for b in study.bases] if len(study.bases) > 1 else [None]
    for base in bases:
        keep = None if base is None else np.array([v == base for v in cases.column(BASE_AXIS).to_pylist()])
        for c in study.controllers:
            for m in dict.fromkeys((metric, ECDF_METRIC)):
                vals = np.array([np.nan if v is None else v for v in cases.column(f"{c}.{m}").to_pylist()], float)
                if keep is not None:
                    vals = vals[keep]
                groups.append((f"{c}" + (f" / {base}" if base else ""), f"{c}|{m}", vals[np.isfinite(vals)]))
    paths = []
    box = [(label, v) for label, k, v in groups if k.endswith(f"|{metric}")]
    fig, ax = plt.subplots(figsize=(max(4.0, 1.6 * len(box)), 4.0))
    ax.boxplot([v for _, v in box], tick_labels=[label for label, _ in box], showfliers=True)
    ax.set_ylabel(f"{metric} [{UNITS.get(metric, '')}]")
    ax.set_title(f"{study.name}: {metric} over {study.samples} samples", fontsize=10)
    fig.tight_layout()
    paths.append(out / f"box-{metric}.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for label, k, v in groups:
        if k.endswith(f"|{ECDF_METRIC}") and v.size:
            s = np.sort(v)
            ax.step(s, np.arange(1, s.size + 1) / s.size, where="post", label=label)
    ax.set_xlabel(f"{ECDF_METRIC} [{UNITS[ECDF_METRIC]}]")
    ax.set_ylabel("fraction of robots ≤ x")
    ax.set_title(f"{study.name}: empirical CDF of the maximum position error", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / f"ecdf-{ECDF_METRIC}.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(v).replace("|", "\\|") for v in r) + " |" for r in rows]
    return lines


def write_report(study: Study, cases: pa.Table, out: Path, metric: str | None = None) -> Path:
    """Write ``out/report.md`` and ``out/figures/*.png``; returns the report's path."""
    metric = metric or study.report.metric
    figs = Path(out) / "figures"
    figs.mkdir(exist_ok=True)
    params = list(study.columns)
    n = cases.num_rows
    lines = [f"# Study {study.name}", ""]
    if study.description:
        lines += [study.description.strip(), ""]
    lines += [f"{n} cases × {len(study.controllers)} controllers ({', '.join(study.controllers)}); seed "
              f"{study.seed}; metrics over t ≥ {study.metrics_from:g} s; source `{study.path}`.", ""]
    status = {c: cases.column(f"{c}.status").to_pylist() for c in study.controllers}
    lines += _table(["controller", "ok", "fault", "error", "lost", "not run"],
                    [[c, *(sum(s == k for s in status[c]) for k in ("ok", "fault", "error", "lost")),
                      sum(s is None for s in status[c])] for c in study.controllers])
    lines.append("")
    axes = heatmap_axes(study)
    if axes is not None:
        x, y = axes
        others = [p for p in params if p not in axes and p != BASE_AXIS]
        several = [p for p in others if len({_key(v) for v in cases.column(p).to_pylist()}) > 1]
        lines += ["## Heatmaps", "",
                  f"{metric} per controller over {x} × {y}" + (" and switched − average (blue: the switched "
                  "hierarchy has the lower value)" if {"switched", "average"} <= set(study.controllers) else "")
                  + (f"; each cell is the median over {', '.join(several)}" if several else "") + ".", ""]
        facets: list[dict[str, Any]] = [{}]
        if len(study.bases) > 1 and BASE_AXIS not in axes:
            facets = [{BASE_AXIS: b.label} for b in study.bases]
        for where in facets:
            tag = "-".join(str(v) for v in where.values()) or "all"
            path = figs / f"heatmap-{metric}-{tag}.png"
            title = f"{study.name}" + (f" ({', '.join(f'{k} = {v}' for k, v in where.items())})" if where else "")
            grids = _heatmap_figure(cases, study, x, y, where, metric, path, title)
            lines += [f"![{tag}](figures/{path.name})", ""]
            if "difference" in grids:
                d = grids["difference"]
                fin = d[np.isfinite(d)]
                lines += [f"{title}: the switched hierarchy has the lower {metric} in {int((fin < 0).sum())} of "
                          f"{fin.size} cells.", ""]
    if study.mc_axes:
        lines += ["## Distributions", ""]
        for p in _distribution_figures(cases, study, metric, figs):
            lines += [f"![{p.stem}](figures/{p.name})", ""]
        stats = []
        for c in study.controllers:
            v = np.array([np.nan if x is None else x for x in cases.column(f"{c}.{metric}").to_pylist()], float)
            v = v[np.isfinite(v)]
            if v.size:
                stats.append([c, v.size, *np.percentile(v, [0, 5, 50, 95, 100]).tolist()])
        lines += _table(["controller", "n", "min", "p5", "median", "p95", "max"], stats) + [""]
    lines += [f"## Worst cases by {metric}", ""]
    for c in study.controllers:
        vals = cases.column(f"{c}.{metric}").to_pylist()
        first: dict[str, int] = {}  # a run shared by several cases is listed once
        for i, rid in enumerate(cases.column(f"{c}.run_id").to_pylist()):
            if rid is not None and vals[i] is not None and math.isfinite(vals[i]):
                first.setdefault(rid, i)
        order = sorted(first.values(), key=lambda i: -vals[i])[: study.report.worst]
        rows = [[cases.column("case_id")[i].as_py(), *(cases.column(p)[i].as_py() for p in params), vals[i],
                 cases.column(f"{c}.fault_count")[i].as_py()] for i in order]
        lines += [f"{c}:", ""] + _table(["case", *params, metric, "faults"], rows) + [""]
    failed = []
    for c in study.controllers:
        for i, s in enumerate(status[c]):
            if s in ("error", "fault", "lost"):
                failed.append([cases.column("case_id")[i].as_py(), c, s, *(cases.column(p)[i].as_py() for p in params),
                               cases.column(f"{c}.error_key")[i].as_py(), cases.column(f"{c}.error")[i].as_py()])
    if failed:
        lines += ["## Failed cases", ""]
        lines += _table(["case", "controller", "status", *params, "key", "error"], failed[:50])
        if len(failed) > 50:
            lines += ["", f"… and {len(failed) - 50} more (cases.parquet has them all)."]
        lines.append("")
    path = Path(out) / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
