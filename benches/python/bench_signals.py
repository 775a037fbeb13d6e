"""Cost per tick of a full-rate trace by the number of columns kept (a script, not a test).

``Simulation.run(seconds=16.8)`` at 50 kHz (840 000 ticks, switched hierarchy, nominal
scenario) keeping every tick of: all ``TRACE_SIGNALS`` (28 columns), three (``t``, ``x``,
``y``), one (``u_r``); the same three streamed by ``iter_run`` in 50 000-tick chunks; and, for
reference, ``decimate=50`` (what the experiments use for figures). Each figure is the median of
``--repeats`` runs, each from a fresh simulation (built outside the timed region), in ns per
tick. Usage::

    python benches/python/bench_signals.py            # table
    python benches/python/bench_signals.py --json     # JSON on stdout
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from collections.abc import Callable

import ddwmr

RATE_HZ = 50_000
SECONDS = 16.8
TICKS = round(RATE_HZ * SECONDS)


def timed(run: Callable[[ddwmr.Simulation], object], repeats: int) -> list[float]:
    """ns per tick of `run` on a fresh simulation, `repeats` times."""
    out = []
    for _ in range(repeats):
        sim = ddwmr.Simulation("switched", "nominal", rate_hz=RATE_HZ)
        started = time.perf_counter_ns()
        result = run(sim)
        elapsed = time.perf_counter_ns() - started
        del result
        assert sim.tick == TICKS, sim.tick
        out.append(elapsed / TICKS)
    return out


def stream(sim: ddwmr.Simulation) -> int:
    kept = 0
    for chunk in sim.iter_run(seconds=SECONDS, chunk_steps=50_000, signals=["t", "x", "y"]):
        kept += len(chunk["t"])
    return kept


CASES: dict[str, Callable[[ddwmr.Simulation], object]] = {
    "run(), all 28 columns": lambda s: s.run(seconds=SECONDS),
    "run(signals=[t, x, y])": lambda s: s.run(seconds=SECONDS, signals=["t", "x", "y"]),
    "run(signals=[u_r])": lambda s: s.run(seconds=SECONDS, signals=["u_r"]),
    "iter_run(chunk_steps=50000, signals=[t, x, y])": stream,
    "run(decimate=50), all columns": lambda s: s.run(seconds=SECONDS, decimate=50),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = {name: timed(fn, args.repeats) for name, fn in CASES.items()}
    if args.json:
        doc = {
            "python": platform.python_version(),
            "ticks": TICKS,
            "ns_per_tick": {k: {"median": statistics.median(v), "min": min(v), "max": max(v)} for k, v in rows.items()},
        }
        print(json.dumps(doc, indent=2))
        return
    print(f"{TICKS} ticks at {RATE_HZ} Hz, median of {args.repeats} (min-max), ns per tick")
    for name, v in rows.items():
        print(f"  {name:<48} {statistics.median(v):7.1f}  ({min(v):.1f}-{max(v):.1f})")


if __name__ == "__main__":
    main()
