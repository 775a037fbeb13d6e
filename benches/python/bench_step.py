"""Python-side timings of the ddwmr core (a script, not a test).

Measures with ``time.perf_counter_ns``, as the median (and min/max) over ``--repeats`` repeats:

(a) ``Simulation.step()`` per call from a Python loop (``--steps`` calls per repeat, 50 kHz),
    for the switched and the average hierarchy — includes the Python call and loop overhead,
    which is measured separately as ``python loop overhead`` for reference;
(b) ``Simulation.run(seconds=16.8, decimate=50)`` at 50 kHz (the whole paper trajectory) for
    both hierarchies, per run and per tick;
(c) ``Plant.run`` of ``--plant-steps`` switch states (n × 2 float64, random 0/1), per call
    and per tick.

Every repeat starts from ``reset()`` (outside the timed region). Usage::

    python benches/python/bench_step.py            # table
    python benches/python/bench_step.py --json     # JSON on stdout
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import ddwmr
import numpy as np

RATE_HZ = 50_000.0


@dataclass
class Figure:
    """One measured quantity: ``samples_ns`` is the total time of each repeat, ``per`` the number of
    units (calls, ticks) one repeat covers, so ``median_ns / per`` is the cost of one unit."""

    name: str
    unit: str
    per: int
    samples_ns: list[int]

    @property
    def median_ns(self) -> float:
        return float(statistics.median(self.samples_ns))

    def summary(self) -> dict[str, object]:
        per = float(self.per)
        return {
            "name": self.name,
            "unit": self.unit,
            "per_repeat": self.per,
            "repeats": len(self.samples_ns),
            "median_ns_per_unit": self.median_ns / per,
            "min_ns_per_unit": min(self.samples_ns) / per,
            "max_ns_per_unit": max(self.samples_ns) / per,
            "median_ms_per_repeat": self.median_ns / 1e6,
            "samples_ns": list(self.samples_ns),
        }


def timed(repeats: int, setup: Callable[[], None], body: Callable[[], object]) -> list[int]:
    out: list[int] = []
    for _ in range(repeats):
        setup()
        t0 = time.perf_counter_ns()
        body()
        out.append(time.perf_counter_ns() - t0)
    return out


def bench_step(controller: str, n: int, repeats: int) -> Figure:
    sim = ddwmr.Simulation(controller, "nominal", rate_hz=RATE_HZ)
    step = sim.step

    def body() -> None:
        for _ in range(n):
            step()

    sim.run(steps=10_000)  # warm caches and the allocator
    return Figure(f"step() {controller}", "ns/call", n, timed(repeats, sim.reset, body))


def bench_loop_overhead(n: int, repeats: int) -> Figure:
    def nothing() -> None:
        return None

    def body() -> None:
        for _ in range(n):
            nothing()

    return Figure("python loop overhead (empty call)", "ns/call", n, timed(repeats, lambda: None, body))


def bench_run(controller: str, repeats: int, seconds: float = 16.8, decimate: int = 50) -> Figure:
    sim = ddwmr.Simulation(controller, "nominal", rate_hz=RATE_HZ)
    ticks = len(sim.run(seconds=seconds, decimate=1)["t"])  # also a warm-up
    return Figure(
        f"run({seconds:g} s, decimate={decimate}) {controller}",
        "ns/tick",
        ticks,
        timed(repeats, sim.reset, lambda: sim.run(seconds=seconds, decimate=decimate)),
    )


def bench_plant(n: int, repeats: int) -> Figure:
    plant = ddwmr.Plant("coupled", rate_hz=RATE_HZ)
    u = np.random.default_rng(0).integers(0, 2, size=(n, 2)).astype(np.float64)
    plant.run(u[:1000])
    return Figure(f"Plant.run({n} x 2)", "ns/tick", n, timed(repeats, plant.reset, lambda: plant.run(u)))


def fmt_table(figures: list[Figure]) -> str:
    head = f"{'benchmark':<38} {'unit':>8} {'median':>10} {'min':>10} {'max':>10} {'ms/repeat':>10}"
    lines = [head, "-" * len(head)]
    for f in figures:
        s = f.summary()
        lines.append(
            f"{f.name:<38} {f.unit:>8} {s['median_ns_per_unit']:>10.1f} {s['min_ns_per_unit']:>10.1f} "
            f"{s['max_ns_per_unit']:>10.1f} {s['median_ms_per_repeat']:>10.2f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--repeats", type=int, default=7, help="repeats per figure (>= 7 recommended)")
    ap.add_argument("--steps", type=int, default=200_000, help="step() calls per repeat")
    ap.add_argument("--plant-steps", type=int, default=100_000, help="switch states per Plant.run")
    ap.add_argument("--json", action="store_true", help="write the figures as JSON to stdout")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.steps < 1 or args.plant_steps < 1:
        ap.error("--repeats, --steps and --plant-steps must be positive")

    figures: list[Figure] = []
    for controller in ("switched", "average"):
        figures.append(bench_step(controller, args.steps, args.repeats))
    figures.append(bench_loop_overhead(args.steps, args.repeats))
    for controller in ("switched", "average"):
        figures.append(bench_run(controller, args.repeats))
    figures.append(bench_plant(args.plant_steps, args.repeats))

    if args.json:
        doc = {
            "ddwmr": ddwmr.__version__,
            "python": sys.version.split()[0],
            "machine": platform.machine(),
            "rate_hz": RATE_HZ,
            "repeats": args.repeats,
            "figures": [f.summary() for f in figures],
        }
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print(
            f"ddwmr {ddwmr.__version__}, Python {sys.version.split()[0]}, {RATE_HZ:g} Hz, "
            f"median/min/max over {args.repeats} repeats"
        )
        print(fmt_table(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
