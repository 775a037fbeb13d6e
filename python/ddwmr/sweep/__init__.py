"""Studies of many runs: grids and Monte-Carlo samples over any scenario parameter, run on
Dask, stored as Parquet, summarised in report.md (docs/studies.md).

- :mod:`.study`: the study file (schema, validation, cases, runs, ids and seeds);
- :mod:`.execute`: one run in the core, and the serial and Dask drivers;
- :mod:`.store`: the output directory (journal, Parquet parts, resume, the cases table);
- :mod:`.report`: report.md and its figures.

Needs the ``sweep`` extra: ``pip install 'ddwmr[sweep]'`` (dask[distributed], pyarrow, tqdm).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import experiment as ex
from .. import scenario_file as sf
from .execute import Summary, local_cluster, pending_runs, run_dask, run_serial
from .store import Store, StoreBusy, StudyChanged, cases_table, read_runs
from .study import BUILTIN_STUDIES, Study, StudyFileError, builtin_path, load, parse

__all__ = [
    "BUILTIN_STUDIES",
    "Study",
    "StudyChanged",
    "StudyFileError",
    "StoreBusy",
    "Summary",
    "builtin_path",
    "cases_table",
    "load",
    "metric_names",
    "parse",
    "read_cases",
    "read_runs",
    "run_study",
]


def metric_names() -> list[str]:
    """The names :meth:`ddwmr.Simulation.metrics` returns (asked of the core, so that a new
    metric becomes a column without a change here)."""
    tiny = sf.builtin("nominal", rate_hz=10_000, seconds=1e-4)
    return list(ex.metrics_of(tiny, "switched"))


def run_study(study: Study, out: Path, *, scheduler: str | None = None, workers: int | None = None,
              serial: bool = False, restart: bool = False, progress: bool | None = None,
              client: Any = None, on_rows: Callable[[int], None] | None = None) -> Summary:
    """Run every run of `study` not yet stored under `out`, storing rows as they complete, then
    write ``cases.parquet``. `serial`: in this process; otherwise on the Dask cluster of
    `client`, at `scheduler` (``tcp://host:port``), or a new LocalCluster of `workers` processes
    (default: one per core). `progress`: a progress bar on stderr (None: when it is a terminal).
    `on_rows(n)` is called after each batch of n stored rows (tests use it to interrupt)."""
    from tqdm import tqdm

    summary = Summary()
    started = time.perf_counter()
    names = metric_names()
    with Store(out, study, names, restart=restart) as store:
        summary.total = sum(1 for _ in study.unique_runs())
        summary.stored_before = len(store.done)
        bar = tqdm(total=summary.total, initial=summary.stored_before, unit="run", desc=study.name,
                   disable=None if progress is None else not progress, dynamic_ncols=True, smoothing=0.05)

        def sink(rows: list[dict[str, Any]]) -> None:
            store.append(rows)
            summary.count(rows)
            bar.update(len(rows))
            if on_rows is not None:
                on_rows(len(rows))

        try:
            todo = summary.total - summary.stored_before
            runs = pending_runs(study, set(store.done))
            if todo <= 0:
                pass  # nothing to run: no cluster to start
            elif serial:
                summary.workers = 1
                run_serial(runs, sink)
            elif client is not None:
                summary.workers = len(client.scheduler_info().get("workers", {}))
                run_dask(runs, sink, client, todo)
            else:
                _on_cluster(runs, sink, scheduler, workers, summary, todo)
        finally:
            bar.close()
            store.flush()
            summary.wall_s = time.perf_counter() - started
    write_cases(study, out)
    return summary


#: Messages each Dask comm of a study keeps for debugging (Dask's default: 1,000).
COMM_LOG_LENGTH = 8


def _on_cluster(runs: Any, sink: Callable[[list[dict[str, Any]]], None], scheduler: str | None,
                workers: int | None, summary: Summary, todo: int) -> None:
    import dask
    from distributed import Client

    # Every batched comm keeps its last `low-level-log-length` (1,000) messages for debugging,
    # task payloads included: the client's to the scheduler and, with a LocalCluster, the
    # in-process scheduler's to each worker. A study sends one task of up to 256 runs per
    # message, so the default held every run of a 100,000-run study (1.8 KiB per run).
    with dask.config.set({"distributed.admin.low-level-log-length": COMM_LOG_LENGTH}):
        if scheduler is not None:
            with Client(scheduler, timeout="30s") as client:
                summary.workers = len(client.scheduler_info().get("workers", {}))
                run_dask(runs, sink, client, todo)
            return
        with local_cluster(workers) as cluster, Client(cluster) as client:
            summary.workers = len(cluster.workers)
            run_dask(runs, sink, client, todo)


def write_cases(study: Study, out: Path) -> Path:
    """``cases.parquet``: the cases table of what is stored (atomically replaced)."""
    import os

    import pyarrow.parquet as pq

    path = Path(out) / "cases.parquet"
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(cases_table(study, read_runs(out)), tmp)
    os.replace(tmp, path)
    return path


def read_cases(out: Path) -> Any:
    """The cases table stored under `out` (``cases.parquet``) as a pyarrow Table."""
    import pyarrow.parquet as pq

    return pq.read_table(Path(out) / "cases.parquet")
