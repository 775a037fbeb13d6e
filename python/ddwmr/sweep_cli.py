"""The `ddwmr sweep` subcommand: arguments and presentation (the work is :mod:`ddwmr.sweep`).

Kept apart from :mod:`ddwmr.sweep` so that building the parser needs none of the ``sweep``
extra's packages; they are imported when the command runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

__all__ = ["BUILTIN_STUDIES_DIR", "add_parser", "builtin_studies", "cmd_sweep"]

PROG = "ddwmr"
BUILTIN_STUDIES_DIR = Path(__file__).resolve().parent / "studies"
EXTRA_HINT = "ddwmr sweep needs the sweep extra: pip install 'ddwmr[sweep]' (dask[distributed], pyarrow, tqdm)"


def builtin_studies() -> tuple[str, ...]:
    """Names of the built-in studies: the files ddwmr/studies/NAME.toml."""
    return tuple(sorted(p.stem for p in BUILTIN_STUDIES_DIR.glob("*.toml")))


def _workers(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _scheduler(text: str) -> str:
    if "://" not in text:
        raise argparse.ArgumentTypeError(f"expected an address such as tcp://127.0.0.1:8786, got {text!r}")
    return text


def add_parser(sub: Any) -> None:
    sw = sub.add_parser(
        "sweep", help="run a study (grid or Monte-Carlo over scenario parameters) on Dask",
        description="Run every case of a study file (docs/studies.md) in the Rust core, for its metrics, on "
        "an in-process Dask LocalCluster (default: one worker process per core) or an existing "
        "scheduler. Rows are stored as they complete under --out; running the same command again "
        "resumes. Writes cases.parquet, report.md and figures.")
    sw.add_argument("study", nargs="?", type=Path, default=None, help="a study file (.toml)")
    sw.add_argument("--builtin", choices=builtin_studies(), default=None,
                    help="a built-in study instead of a file (files in ddwmr/studies/)")
    sw.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="output directory (default: ./ddwmr-sweep-NAME); resumed when it holds this study")
    where = sw.add_mutually_exclusive_group()
    where.add_argument("--scheduler", type=_scheduler, default=None, metavar="tcp://HOST:PORT",
                       help="run on this existing Dask scheduler (its workers need ddwmr installed)")
    where.add_argument("--workers", type=_workers, default=None, metavar="N",
                       help="worker processes of the local cluster (default: one per core)")
    where.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    sw.add_argument("--restart", action="store_true",
                    help="discard the results in --out (needed when the study file changed)")
    sw.add_argument("--metric", default=None, metavar="NAME",
                    help="metric of the report's heatmaps, distributions and worst cases (default: the "
                    "study's [report] metric, else pos_err_max)")
    sw.add_argument("--no-report", action="store_true", help="store the results only (no report.md, figures)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar (default: on a terminal)")
    sw.set_defaults(func=cmd_sweep)


def _say(message: str) -> None:
    print(f"{PROG}: {message}", file=sys.stderr, flush=True)


def _error(message: str) -> int:
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    return 2


def cmd_sweep(args: argparse.Namespace) -> int:
    if (args.study is None) == (args.builtin is None):
        return _error("give a study file or --builtin NAME (one of: " + ", ".join(builtin_studies()) + ")")
    try:
        from ddwmr import sweep
        from ddwmr.sweep.report import write_report
    except ImportError as exc:
        if exc.name in ("ddwmr", "ddwmr._ddwmr"):
            raise
        return _error(f"{EXTRA_HINT}; missing: {exc.name}")
    from ddwmr.metrics import UNITS

    path = args.study if args.study is not None else BUILTIN_STUDIES_DIR / f"{args.builtin}.toml"
    study = sweep.load(path)
    if args.metric is not None and args.metric not in UNITS:
        return _error(f"--metric: expected one of {', '.join(UNITS)}, got {args.metric!r}")
    out: Path = args.out or Path(f"ddwmr-sweep-{study.name}")
    where = ("in this process" if args.serial else f"on {args.scheduler}" if args.scheduler
             else f"on a local cluster of {args.workers or 'one worker per core'}"
             + (" workers" if args.workers else ""))
    _say(f"sweep {study.name}: {study.n_cases} cases × {len(study.controllers)} controllers, {where}; "
         f"results in {out}")
    rows = [0]
    try:
        summary = sweep.run_study(study, out, scheduler=args.scheduler, workers=args.workers, serial=args.serial,
                                  restart=args.restart, progress=False if args.no_progress else None,
                                  on_rows=lambda n: rows.__setitem__(0, rows[0] + n))
    except (sweep.StudyChanged, sweep.StoreBusy) as exc:
        return _error(str(exc))
    except KeyboardInterrupt:
        _say(f"interrupted: {rows[0]} runs stored in {out} by this invocation; run the same command again "
             "to resume (stored runs are skipped)")
        return 130
    _say(f"{summary.ran} runs in {summary.wall_s:.1f} s ({summary.stored_before} stored before, "
         f"{summary.total} in the study): {summary.errors} failed, {summary.faults} latched a fault"
         + (f", {summary.lost} lost (rerun to retry)" if summary.lost else ""))
    _say(f"wrote {out / 'cases.parquet'}")
    if not args.no_report:
        cases = sweep.read_cases(out)
        report = write_report(study, cases, out, metric=args.metric)
        _say(f"wrote {report}")
    return 0
