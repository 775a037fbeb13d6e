"""Measure `ddwmr rt` at several rates and print a Markdown table of medians.

Usage: python scripts/rt_measure.py [--rates 1000,10000,20000] [--seconds 2] [--runs 3] [-- EXTRA rt ARGS]

Each run is `python -m ddwmr.cli rt --rate R --seconds S --json EXTRA...` in a fresh process;
the table shows, per rate, the median over the runs of the wake-up latency p50/p99/max, of
the compute-time p99/max, of the overrun, late-wake-up and skipped-tick counts and of the
achieved rate, plus the privileges granted and the warning line of the first run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from typing import Any


def one(rate: int, seconds: float, extra: list[str]) -> dict[str, Any]:
    cmd = [sys.executable, "-m", "ddwmr.cli", "rt", "--rate", str(rate), "--seconds", str(seconds), "--json",
           *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    report: dict[str, Any] = json.loads(proc.stdout)
    report["stderr"] = proc.stderr.strip().splitlines()
    assert report["ticks_run"] + report["ticks_skipped"] == report["ticks_scheduled"]
    return report


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="1000,10000,20000")
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("extra", nargs="*", help="extra `ddwmr rt` arguments (after --)")
    args = parser.parse_args()
    rows = []
    raw: dict[int, list[dict[str, Any]]] = {}
    for rate in (int(r) for r in args.rates.split(",")):
        runs = [one(rate, args.seconds, args.extra) for _ in range(args.runs)]
        raw[rate] = runs

        def med(get: Any, runs: list[dict[str, Any]] = runs) -> float:
            return statistics.median(get(r) for r in runs)

        us = 1e-3
        rows.append(
            f"| {rate} | {med(lambda r: r['latency']['p50_ns']) * us:.0f} | "
            f"{med(lambda r: r['latency']['p99_ns']) * us:.0f} | {med(lambda r: r['latency']['max_ns']) * us:.0f} | "
            f"{med(lambda r: r['compute']['p99_ns']) * us:.1f} | {med(lambda r: r['compute']['max_ns']) * us:.0f} | "
            f"{med(lambda r: r['overruns']):.0f} | {med(lambda r: r['late_wakes']):.0f} | "
            f"{med(lambda r: r['ticks_skipped']):.0f} / {runs[0]['ticks_planned']} | "
            f"{med(lambda r: r['achieved_rate_hz']):.0f} |"
        )
    print("| rate (Hz) | latency p50 (µs) | p99 (µs) | max (µs) | compute p99 (µs) | compute max (µs) "
          "| overruns | late wake-ups | skipped / planned | achieved (Hz) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    first = next(iter(raw.values()))[0]
    print(f"\nprivileges: {first['privileges']}; warning: {first['warning']}")
    print("per run (p50/p99/max latency µs, overruns, skipped):")
    for rate, runs in raw.items():
        cells = [f"{r['latency']['p50_ns'] / 1e3:.0f}/{r['latency']['p99_ns'] / 1e3:.0f}/"
                 f"{r['latency']['max_ns'] / 1e3:.0f}, {r['overruns']}, {r['ticks_skipped']}" for r in runs]
        print(f"  {rate} Hz: " + "; ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
