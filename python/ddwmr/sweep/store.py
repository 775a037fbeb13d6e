"""The results of a study under ``--out DIR``: a Parquet dataset of runs, kept as they arrive.

Layout (docs/studies.md, "Results"):

- ``study.json``: the study's fingerprint and normalised content; a directory made by a
  different study is refused unless restarted (which deletes its results).
- ``journal.jsonl``: every row, one JSON line written (and flushed to the OS) the moment its run
  completes, so a crash or Ctrl-C loses only the runs in flight.
- ``runs/part-*.parquet``: the rows, moved from the journal in parts of
  :data:`PART_ROWS` rows (and at the end); a part is written to a temporary name and renamed,
  so a part is either complete or absent. Rows in both (a crash between the rename and the
  journal's truncation) are the same run; reading keeps one row per run id.
- ``cases.parquet``: one row per case with every controller's metrics side by side
  (:func:`cases_table`), written at the end of a study and again by every resume.

Float values pass through JSON unchanged (``repr`` round-trips a double; NaN and ±inf are
written as such), so the journal and the Parquet parts hold the same bits.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import shutil
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import IO, Any

import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from .study import BASE_AXIS, Axis, Study

__all__ = ["PART_ROWS", "Store", "StudyChanged", "StoreBusy", "cases_table", "read_runs"]

PART_ROWS = 2_000
PART_SECONDS = 60.0
FIXED = (
    ("run_id", pa.string()),
    ("case_id", pa.string()),
    ("controller", pa.string()),
    ("case_seed", pa.uint64()),
    ("status", pa.string()),  # ok | fault | error | lost
    ("fault_count", pa.int64()),
    ("fault_tick", pa.int64()),  # the tick of the first latch of the safe state (null: none)
    ("fault_t", pa.float64()),  # its time [s]
    ("error", pa.string()),
    ("error_key", pa.string()),
    ("error_param", pa.string()),
    ("error_index", pa.int64()),
    ("error_reason", pa.string()),
    ("error_value", pa.string()),
    ("wall_s", pa.float64()),
    ("worker", pa.string()),
)
#: Columns that describe how a run was executed, not what it computed (left out when two
#: result tables are compared for identity).
EXECUTION_COLUMNS = ("wall_s", "worker")


class StudyChanged(Exception):
    """The output directory holds the results of a different study."""


class StoreBusy(Exception):
    """Another process is writing the output directory."""


def _param_type(axis: Axis) -> pa.DataType:
    if axis.values is None:
        return pa.float64()
    vals = axis.values
    if all(isinstance(v, str) for v in vals):
        return pa.string()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        return pa.int64()
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals):
        return pa.float64()
    if all(isinstance(v, list) and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
           for v in vals):
        return pa.list_(pa.float64())
    return pa.string()  # anything else (tables, mixed arrays) as its JSON text


def param_fields(study: Study) -> list[pa.Field]:
    out = [pa.field(BASE_AXIS, pa.string())] if len(study.bases) > 1 else []
    out += [pa.field(a.path, _param_type(a)) for a in study.axes]
    return out


def runs_schema(study: Study, metric_names: Sequence[str]) -> pa.Schema:
    names = [n for n, _ in FIXED] + [f.name for f in param_fields(study)]
    clash = [m for m in metric_names if m in names]
    if clash:
        raise ValueError(f"metric names {clash} clash with result columns")
    return pa.schema([pa.field(n, t) for n, t in FIXED] + param_fields(study)
                     + [pa.field(m, pa.float64()) for m in metric_names])


def _to_column_value(value: Any, typ: pa.DataType) -> Any:
    if value is None:
        return None
    if pa.types.is_string(typ) and not isinstance(value, str):
        return json.dumps(value, sort_keys=True)
    if pa.types.is_floating(typ):
        return float(value)
    if pa.types.is_list(typ):
        return [float(x) for x in value]
    return value


def _flat(row: dict[str, Any], schema: pa.Schema) -> dict[str, Any]:
    """An executor row ("param:" / "metric:" prefixes) as a dict of the schema's columns."""
    out: dict[str, Any] = {}
    for key, value in row.items():
        name = key.split(":", 1)[1] if key.startswith(("param:", "metric:")) else key
        name = "case_seed" if key == "seed" else name
        if name in schema.names:
            out[name] = _to_column_value(value, schema.field(name).type)
    return out


def _json_default(value: Any) -> Any:
    raise TypeError(f"not JSON: {value!r}")


class Store:
    """The output directory of one study, open for appending rows (one writer at a time)."""

    def __init__(self, out: Path, study: Study, metric_names: Sequence[str], restart: bool = False) -> None:
        self.out = Path(out)
        self.study = study
        self.schema = runs_schema(study, metric_names)
        self.out.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.out / ".lock", "w")  # noqa: SIM115  # held until close()
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            self._lock.close()
            raise StoreBusy(f"{self.out}: another ddwmr sweep is writing here") from exc
        try:
            self._open_study(restart)
            self.runs_dir = self.out / "runs"
            self.runs_dir.mkdir(exist_ok=True)
            self._recover()
            self.done = self._stored_ids()
            self._journal: IO[str] = open(self.journal_path, "a", encoding="utf-8")  # noqa: SIM115
        except BaseException:
            self._lock.close()
            raise
        self._buffer: list[dict[str, Any]] = []
        self._last_part = time.monotonic()
        self._parts = 0

    @property
    def journal_path(self) -> Path:
        return self.out / "journal.jsonl"

    # -- identity ------------------------------------------------------------
    def _open_study(self, restart: bool) -> None:
        meta_path = self.out / "study.json"
        fingerprint = self.study.fingerprint()
        if meta_path.exists():
            try:
                old = json.loads(meta_path.read_text(encoding="utf-8")).get("fingerprint")
            except (OSError, ValueError):
                old = None
            if old != fingerprint and not restart:
                raise StudyChanged(
                    f"{self.out} holds the results of a different study (fingerprint {old}, this study's "
                    f"{fingerprint}): the study file changed; use --restart to discard those results, or "
                    "another --out")
        elif any(p.name != ".lock" for p in self.out.iterdir()):
            raise StudyChanged(f"{self.out} is not empty and holds no study.json; choose another --out")
        if restart:
            for name in ("runs", "figures"):
                shutil.rmtree(self.out / name, ignore_errors=True)
            for name in ("journal.jsonl", "cases.parquet", "report.md"):
                with contextlib.suppress(FileNotFoundError):
                    (self.out / name).unlink()
        meta = {"fingerprint": fingerprint, "name": self.study.name, "source": self.study.path,
                "ddwmr": __version__, "study": self.study.canonical()}
        tmp = meta_path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(meta, indent=1, sort_keys=True), encoding="utf-8")
        os.replace(tmp, meta_path)

    # -- recovery ------------------------------------------------------------
    def _parts_paths(self) -> list[Path]:
        return sorted(self.runs_dir.glob("part-*.parquet"))

    def _stored_ids(self) -> set[str]:
        done: set[str] = set()
        for part in self._parts_paths():
            t = pq.read_table(part, columns=["run_id", "status"])
            for rid, status in zip(t.column("run_id").to_pylist(), t.column("status").to_pylist(), strict=True):
                if status != "lost":
                    done.add(rid)
        return done

    def _recover(self) -> None:
        """Rows in the journal that no part holds yet go into a part; then the journal is empty."""
        if not self.journal_path.exists():
            return
        rows = []
        with open(self.journal_path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    rows.append(json.loads(line))
                except ValueError:
                    break  # the line being written when the process died
        if rows:
            stored = {rid for p in self._parts_paths() for rid in pq.read_table(p, columns=["run_id"])
                      .column("run_id").to_pylist()}
            fresh = [r for r in rows if r["run_id"] not in stored]
            if fresh:
                self._write_part(fresh)
        self.journal_path.unlink()

    # -- writing -------------------------------------------------------------
    def append(self, rows: Iterable[dict[str, Any]]) -> None:
        """Store rows now (journal), and in Parquet every PART_ROWS rows or PART_SECONDS."""
        for row in rows:
            flat = _flat(row, self.schema)
            self._journal.write(json.dumps(flat, default=_json_default, allow_nan=True) + "\n")
            self._buffer.append(flat)
            if flat["status"] != "lost":
                self.done.add(flat["run_id"])
        self._journal.flush()
        if len(self._buffer) >= PART_ROWS or time.monotonic() - self._last_part > PART_SECONDS:
            self.flush()

    def flush(self) -> None:
        if self._buffer:
            self._write_part(self._buffer)
            self._buffer = []
            self._journal.close()
            self._journal = open(self.journal_path, "w", encoding="utf-8")  # noqa: SIM115
        self._last_part = time.monotonic()

    def _write_part(self, rows: list[dict[str, Any]]) -> None:
        self._parts = getattr(self, "_parts", 0) + 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._parts:05d}.parquet"
        table = pa.Table.from_pylist(rows, schema=self.schema)
        tmp = self.runs_dir / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.runs_dir / name)

    def close(self) -> None:
        try:
            self.flush()
            self._journal.close()
            with contextlib.suppress(FileNotFoundError):
                if self.journal_path.stat().st_size == 0:
                    self.journal_path.unlink()
        finally:
            self._lock.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------- reading


def read_runs(out: Path) -> pa.Table:
    """Every stored run, one row per run id (a completed row wins over a "lost" one), sorted by
    run id: the same table whatever the number or order of workers."""
    parts = sorted((Path(out) / "runs").glob("part-*.parquet"))
    if not parts:
        raise FileNotFoundError(f"{out}: no stored runs")
    table = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")
    ids = table.column("run_id").to_pylist()
    status = table.column("status").to_pylist()
    best: dict[str, int] = {}
    for i, (rid, st) in enumerate(zip(ids, status, strict=True)):
        j = best.get(rid)
        if j is None or (status[j] == "lost" and st != "lost"):
            best[rid] = i
    order = sorted(best, key=str)
    return table.take(pa.array([best[r] for r in order], type=pa.int64()))


def cases_table(study: Study, runs: pa.Table) -> pa.Table:
    """One row per case: id, seed, sample, the parameter values, then per controller
    `<controller>.<column>` for its run's metrics, status, fault count, error, wall time and
    worker (null where the run is not stored)."""
    from .execute import row_params  # noqa: F401  # (keeps the import graph one-way)

    index = {rid: i for i, rid in enumerate(runs.column("run_id").to_pylist())}
    cids, seeds, samples = [], [], []
    params: dict[str, list[Any]] = {f.name: [] for f in param_fields(study)}
    run_rows: dict[str, list[int | None]] = {c: [] for c in study.controllers}
    types = {f.name: f.type for f in param_fields(study)}
    for case in study.cases():
        cids.append(case.id)
        seeds.append(case.seed)
        samples.append(case.sample)
        for k, v in case.values.items():
            params[k].append(_to_column_value(v, types[k]))
        for run in study.runs(case):
            run_rows[run.controller].append(index.get(run.id))
    columns: dict[str, pa.Array] = {
        "case_id": pa.array(cids, pa.string()),
        "case_seed": pa.array(seeds, pa.uint64()),
        "sample": pa.array(samples, pa.int64()),
    }
    columns.update({k: pa.array(v, types[k]) for k, v in params.items()})
    skip = {"case_id", "case_seed", "controller", *types}
    for c in study.controllers:
        taken = runs.take(pa.array(run_rows[c], type=pa.int64()))
        for name in taken.column_names:
            if name not in skip:
                columns[f"{c}.{name}"] = taken.column(name)
    return pa.table(columns)


def metric_columns(runs: pa.Table) -> list[str]:
    fixed = {n for n, _ in FIXED}
    return [n for n, t in zip(runs.column_names, runs.schema.types, strict=True)
            if n not in fixed and pa.types.is_floating(t) and not n.startswith(("param:",))]


def finite(values: Iterable[Any]) -> list[float]:
    return [float(v) for v in values if v is not None and math.isfinite(float(v))]
