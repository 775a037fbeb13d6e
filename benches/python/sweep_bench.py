"""ddwmr sweep: throughput against a plain loop, and the client's memory over a 100,000-case study.

Throughput: N runs of the paper's 16.8 s nominal scenario at 50 kHz (switched controller; the
runs differ by a start 1 nm apart, as in an ensemble), timed as
  1. a plain serial loop calling the core (``experiment.outcome_of`` on each scenario),
  2. ``ddwmr sweep --serial`` (the sweep's own machinery: documents, schema, storage),
  3. a LocalCluster of 1 worker process, and 4. of 2 worker processes
(the cluster's start-up excluded: it is timed separately). Overhead per core = 1 − (rate of
Dask with 1 worker) / (rate of the plain loop); scaling = rate(2 workers) / rate(1 worker).

Memory: a study of 100,000 runs of 1 ms at 10 kHz (10 steps: the per-case machinery dominates)
on 2 local workers; the driving process's resident set is sampled after every batch of stored
rows, and printed at each tenth of the study.

Usage: python benches/python/sweep_bench.py [--runs N] [--memory-cases M] [--skip-memory]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import psutil
from ddwmr import experiment as ex
from ddwmr import scenario_file as sf
from ddwmr import sweep
from ddwmr.sweep.execute import local_cluster
from distributed import Client


def throughput_study(path: Path, runs: int) -> sweep.Study:
    starts = ", ".join(f"[{k * 1e-9!r}, 0.0, 0.0]" for k in range(runs))
    path.write_text(f"""
name = "bench"
controllers = ["switched"]
[base]
builtin = "nominal"
[[axes]]
path = "initial_pose"
values = [{starts}]
""")
    return sweep.load(path)


def plain_loop(runs: int) -> float:
    base = sf.builtin("nominal", controllers=("switched",))
    started = time.perf_counter()
    for k in range(runs):
        built = dataclasses.replace(base, initial_pose=(k * 1e-9, 0.0, 0.0))
        ex.outcome_of(built, "switched")
    return time.perf_counter() - started


def on_cluster(study: sweep.Study, out: Path, workers: int) -> tuple[float, float]:
    t0 = time.perf_counter()
    with local_cluster(workers) as cluster, Client(cluster) as client:
        client.wait_for_workers(workers)
        t1 = time.perf_counter()
        summary = sweep.run_study(study, out, client=client, progress=False)
        assert summary.ran == summary.total and not summary.errors
        return summary.wall_s, t1 - t0


def throughput(runs: int, repeats: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        study = throughput_study(Path(tmp) / "bench.toml", runs)
        rows: dict[str, list[float]] = {"plain loop": [], "sweep --serial": [], "1 worker": [], "2 workers": []}
        startup: list[float] = []
        for rep in range(repeats):  # interleaved, so that load changes hit every variant alike
            rows["plain loop"].append(plain_loop(runs))
            s = sweep.run_study(study, Path(tmp) / f"serial{rep}", serial=True, progress=False)
            rows["sweep --serial"].append(s.wall_s)
            for n in (1, 2):
                wall, up = on_cluster(study, Path(tmp) / f"w{n}-{rep}", n)
                rows[f"{n} worker" + ("s" if n > 1 else "")].append(wall)
                startup.append(up)
    med = {k: statistics.median(v) for k, v in rows.items()}
    print(f"{runs} runs of 16.8 s at 50 kHz (switched, nominal); median of {repeats} interleaved repeats")
    print("| how | wall [s] | runs/s | per core vs plain loop |")
    print("|---|---|---|---|")
    for k, wall in med.items():
        cores = 2 if k == "2 workers" else 1
        rel = (runs / wall / cores) / (runs / med["plain loop"])
        print(f"| {k} | {wall:.2f} | {runs / wall:.1f} | {rel:.3f} |")
    print(f"Dask overhead per core (1 worker): {100 * (1 - med['plain loop'] / med['1 worker']):.1f} %; "
          f"2 workers / 1 worker: {med['1 worker'] / med['2 workers']:.2f}x; "
          f"cluster start-up {statistics.median(startup):.1f} s (not included)")


def memory(cases: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mem.toml"
        path.write_text(f"""
name = "memory"
controllers = ["switched"]
metrics_from = 0.0
[base]
builtin = "nominal"
scenario = {{ seconds = 0.001, rate_hz = 10000 }}
[[axes]]
path = "initial_pose[0]"
linspace = [0.0, 1e-6, {cases}]
""")
        study = sweep.load(path)
        proc = psutil.Process()
        samples: list[tuple[int, float]] = []
        stored = [0]

        def sample(n: int) -> None:
            stored[0] += n
            samples.append((stored[0], proc.memory_info().rss / 2**20))

        before = proc.memory_info().rss / 2**20
        summary = sweep.run_study(study, Path(tmp) / "out", workers=2, progress=False, on_rows=sample)
        size = sum(p.stat().st_size for p in (Path(tmp) / "out").rglob("*.parquet")) / 2**20
    print(f"\n{cases} runs of 10 steps on 2 workers: {summary.wall_s:.0f} s ({cases / summary.wall_s:.0f} runs/s)")
    print(f"driving process RSS before: {before:.0f} MiB; stored Parquet (runs + cases.parquet): {size:.1f} MiB")
    print("| runs stored | RSS [MiB] |")
    print("|---|---|")
    marks = [cases * k // 10 for k in range(1, 11)]
    for m in marks:
        rss = next(r for n, r in samples if n >= m)
        print(f"| {m} | {rss:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--memory-cases", type=int, default=100_000)
    ap.add_argument("--skip-memory", action="store_true")
    args = ap.parse_args()
    throughput(args.runs, args.repeats)
    if not args.skip_memory:
        memory(args.memory_cases)


if __name__ == "__main__":
    main()
