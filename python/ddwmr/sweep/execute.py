"""Running a study's runs: one run in the Rust core (:func:`run_one`, metrics only, the GIL
released while stepping), in process (:func:`run_serial`) or on a Dask cluster
(:func:`run_dask`: a `LocalCluster` of worker processes, or an existing scheduler).

A run that cannot be built (a value the scenario schema or the simulator rejects) or that
raises becomes a row with its error; a run whose controller latched its safe state is a row
with status "fault" and its fault count. Neither stops the study. Rows go to a
:class:`~ddwmr.sweep.store.Store` as they complete, so an interrupted study loses only the
runs in flight.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from .. import experiment as ex
from .. import scenario_file as sf
from ..config import ConfigError
from .study import BASE_AXIS, Run, Study

__all__ = ["STEPS_PER_TASK", "Progress", "Summary", "run_chunk", "run_dask", "run_one", "run_serial"]

#: Runs are packed into Dask tasks of about this many simulated steps (~0.1 s of work), so
#: that the scheduler's per-task cost (~1 ms) stays small against short runs; a 16.8 s run at
#: 50 kHz (840,000 steps) is a task of 3 runs, a 100-step run one of 256.
STEPS_PER_TASK = 2_000_000
MAX_RUNS_PER_TASK = 256
#: Tasks in flight per worker (bounded submission: the client holds at most this many).
IN_FLIGHT_PER_WORKER = 4

Row = dict[str, Any]
Progress = Callable[[int], None]


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"serial:{os.getpid()}"


def _error_fields(exc: BaseException) -> Row:
    """An exception as data: the scenario key, and the ConfigError's parameter, index, value
    and reason where the simulator raised one."""
    out: Row = {"error": f"{type(exc).__name__}: {exc}"}
    if isinstance(exc, sf.ScenarioFileError):
        out.update(error=exc.message, error_key=exc.key)
    cfg = exc if isinstance(exc, ConfigError) else exc.__cause__
    if isinstance(cfg, ConfigError):
        out.update(error_param=cfg.param, error_index=cfg.index, error_reason=cfg.reason,
                   error_value=None if cfg.value is None else repr(cfg.value))
    return out


def run_one(run: Run) -> Row:
    """Build `run`'s scenario from its document, run it for its metrics, and return its row.
    Never raises for a bad case: the error is in the row."""
    started = time.perf_counter()
    row: Row = {"run_id": run.id, "case_id": run.case_id, "controller": run.controller, "seed": run.seed,
                "status": "ok", "fault_count": None, "fault_tick": None, "fault_t": None, "worker": _worker_name()}
    row.update({f"param:{k}": v for k, v in run.values.items()})
    try:
        spec = sf.parse({**run.doc, "controller": run.controller}, run.source)
        built = sf.build(spec)
        # The case's seed drives the measurement noise ([sensors]), unless the document sets its
        # own `seed` (then every case has that noise). Noise-free runs do not read it.
        options = {"seed": run.seed, **built.options, "metrics_from": run.metrics_from}
        built = dataclasses.replace(built, options=options)
        outcome = ex.run_outcome(ex.simulation(built, run.controller), round(built.seconds * built.rate_hz), started)
    except Exception as exc:  # noqa: BLE001  # a case's failure is data; the study goes on
        row.update(status="error", **_error_fields(exc))
    else:
        row.update({f"metric:{k}": v for k, v in outcome.metrics.items()})
        row["fault_count"] = outcome.fault_count
        if outcome.fault is not None:
            row.update(status="fault", fault_tick=outcome.fault.tick, fault_t=outcome.fault.t,
                       error=f"the safe state latched at t = {outcome.fault.t:.6g} s (tick {outcome.fault.tick})")
    row["wall_s"] = time.perf_counter() - started
    return row


def run_chunk(runs: Sequence[Run]) -> list[Row]:
    """The rows of several runs, in order (one Dask task)."""
    return [run_one(r) for r in runs]


def lost_row(run: Run, exc: BaseException) -> Row:
    """A run whose task the cluster could not complete (e.g. its workers kept dying): stored so
    that the study finishes, retried when the study is run again."""
    row: Row = {"run_id": run.id, "case_id": run.case_id, "controller": run.controller, "seed": run.seed,
                "status": "lost", "worker": None, "wall_s": math.nan, **_error_fields(exc)}
    row.update({f"param:{k}": v for k, v in run.values.items()})
    return row


def chunks(runs: Iterable[Run], steps_of: Callable[[Run], int],
           max_runs: int = MAX_RUNS_PER_TASK) -> Iterator[list[Run]]:
    """Consecutive runs packed up to :data:`STEPS_PER_TASK` steps and `max_runs` runs (at least
    one run per chunk)."""
    chunk: list[Run] = []
    steps = 0
    for run in runs:
        n = steps_of(run)
        if chunk and (steps + n > STEPS_PER_TASK or len(chunk) >= max_runs):
            yield chunk
            chunk, steps = [], 0
        chunk.append(run)
        steps += n
    if chunk:
        yield chunk


def estimated_steps(run: Run) -> int:
    """Steps of a run, from its document (the trajectory's length when `seconds` is unset); a
    document the schema rejects counts as one step (it fails at once)."""
    try:
        spec = sf.parse({**run.doc, "controller": run.controller}, run.source)
    except sf.ScenarioFileError:
        return 1
    seconds = spec.seconds
    if seconds is None:
        seconds = 16.8 if spec.segments == "paper" else float(spec.segments[-1][1])
    return max(1, round(seconds * spec.rate_hz))


@dataclass
class Summary:
    """What one invocation did: runs in the study, stored before, run now, and of those the
    errors, faults and lost tasks; the wall time."""

    total: int = 0
    stored_before: int = 0
    ran: int = 0
    errors: int = 0
    faults: int = 0
    lost: int = 0
    wall_s: float = 0.0
    workers: int = 0

    def count(self, rows: Iterable[Row]) -> None:
        for row in rows:
            self.ran += 1
            self.errors += row["status"] == "error"
            self.faults += row["status"] == "fault"
            self.lost += row["status"] == "lost"


def pending_runs(study: Study, done: set[str]) -> Iterator[Run]:
    return (r for r in study.unique_runs() if r.id not in done)


def run_serial(runs: Iterable[Run], sink: Callable[[list[Row]], None]) -> None:
    """Every run in this process, one after the other (the reference the clusters must match)."""
    for run in runs:
        sink([run_one(run)])


def local_cluster(workers: int | None) -> Any:
    """An in-process LocalCluster: worker processes, one thread each, no dashboard."""
    import logging

    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                        silence_logs=logging.ERROR)


def run_dask(runs: Iterable[Run], sink: Callable[[list[Row]], None], client: Any, total: int | None = None) -> None:
    """Every run on the cluster behind `client`: tasks of :func:`chunks`, at most
    :data:`IN_FLIGHT_PER_WORKER` per worker in flight, collected as they complete. Dask
    reschedules the tasks of a worker that dies; a task that fails anyway (it killed its
    workers) gives "lost" rows. With `total` (the number of runs) tasks are kept small enough
    that every worker gets several."""
    from distributed import as_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    limit = IN_FLIGHT_PER_WORKER * n_workers
    per_task = MAX_RUNS_PER_TASK if total is None else max(1, min(MAX_RUNS_PER_TASK, total // limit))
    source = chunks(runs, estimated_steps, per_task)
    in_flight: dict[Any, list[Run]] = {}
    pool = as_completed()

    def submit() -> bool:
        chunk = next(source, None)
        if chunk is None:
            return False
        fut = client.submit(run_chunk, chunk, pure=False)
        in_flight[fut] = chunk
        pool.add(fut)
        return True

    try:
        while len(in_flight) < limit and submit():
            pass
        for fut in pool:
            chunk = in_flight.pop(fut)
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001  # e.g. KilledWorker: the runs are lost, the study goes on
                rows = [lost_row(r, exc) for r in chunk]
            fut.release()
            sink(rows)
            while len(in_flight) < limit and submit():
                pass
    finally:
        for fut in in_flight:
            fut.cancel()


def row_params(row: Row) -> dict[str, Any]:
    return {k.removeprefix("param:"): v for k, v in row.items() if k.startswith("param:")}


def param_column(path: str) -> str:
    return f"param:{path}" if path != BASE_AXIS else f"param:{BASE_AXIS}"
