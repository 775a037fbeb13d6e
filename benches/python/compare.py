"""ddwmr against the pure-Python baselines (``baseline.py``) on the same scenario, in one process.

Runs ``ddwmr.Simulation("switched", scenario, rate_hz=...).run(seconds=...)`` (median of
``--repeats``, each on a fresh simulation built outside the timed region), then once each (they
are slow) :func:`baseline.run_baseline` (the loop in plain floats, hand-unrolled) and
:func:`baseline.run_numpy` (the same loop written with numpy vectors, ``Phi @ x`` per wheel, as
most users write it), all timed with ``time.perf_counter``; prints the speed ratios and checks
that the final poses agree to ``--tol`` metres (and reports how many switch states differ).
When numba is importable (optional) the plain-float loop compiled by numba is timed too
(compilation excluded) and checked the same way. Exits 1 when a pose disagrees. Usage::

    python benches/python/compare.py                                   # 2 s at 50 kHz, nominal
    python benches/python/compare.py --scenario load-steps --seconds 4 # with an R step at 3 s
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import ddwmr
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import baseline  # noqa: E402  (a sibling script, not a package)


def time_ddwmr(
    seconds: float, rate_hz: float, scenario: str, repeats: int
) -> tuple[list[float], dict[str, np.ndarray], ddwmr.Record]:
    """Times of ``run(seconds=...)`` over ``repeats`` fresh simulations; the last run's trace and
    the record of the tick after it (whose pose is the state after the last plant step)."""
    times: list[float] = []
    trace: dict[str, np.ndarray] = {}
    sims = [ddwmr.Simulation("switched", scenario, rate_hz=rate_hz) for _ in range(max(repeats, 1))]
    for sim in sims:
        t0 = time.perf_counter()
        trace = sim.run(seconds=seconds)
        times.append(time.perf_counter() - t0)
    return times, trace, sims[-1].step()


def check(
    name: str, res: baseline.BaselineResult, trace: dict[str, np.ndarray], after: ddwmr.Record, tol: float
) -> bool:
    """Prints the pose differences of ``res`` against ddwmr's; True when within ``tol`` metres."""
    n = len(trace["x"])
    if res["ticks"] != n:
        print(f"  {name}: {res['ticks']} ticks, ddwmr ran {n}: FAIL")
        return False
    d_last = math.hypot(res["x"] - float(trace["x"][-1]), res["y"] - float(trace["y"][-1]))
    d_end = math.hypot(res["x_end"] - after.x, res["y_end"] - after.y)
    d_phi = abs(res["phi_end"] - after.phi)
    flips = int(np.count_nonzero(np.asarray(res["u_r"]) != trace["u_r"])) + int(
        np.count_nonzero(np.asarray(res["u_l"]) != trace["u_l"])
    )
    ok = d_last <= tol and d_end <= tol
    print(
        f"  {name} vs ddwmr: |Δpos| = {d_last:.3e} m at t = {res['t']:.6g} s (last record), "
        f"{d_end:.3e} m after the last step, |Δφ| = {d_phi:.3e} rad; "
        f"u differs on {flips} of {2 * n} switch decisions: {'ok' if ok else 'FAIL'} (tol {tol:g} m)"
    )
    return ok


def timing(label: str, seconds: float, ticks: int, note: str) -> str:
    """One aligned timing line."""
    return f"  {label:<26} {seconds * 1e3:9.2f} ms  {seconds / ticks * 1e9:8.1f} ns/tick  {note}"


def verdict(t_other: float, t_dd: float) -> str:
    """How ddwmr's run() compares with a run that took ``t_other``."""
    r = t_other / t_dd
    return f"ddwmr run() {r:.1f}x faster" if r >= 1.0 else f"ddwmr run() {1.0 / r:.2f}x slower"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time, s (default 2)")
    ap.add_argument("--rate", type=float, default=50_000.0, help="base rate, Hz (default 50000)")
    ap.add_argument("--scenario", default="nominal", choices=sorted(baseline.BUILTIN_EVENTS), help="built-in scenario")
    ap.add_argument("--repeats", type=int, default=3, help="ddwmr runs; the median is used (default 3)")
    ap.add_argument(
        "--decimate", type=int, default=100, help="also time run(decimate=N), keeping every N-th record (0: skip)"
    )
    ap.add_argument("--tol", type=float, default=1e-6, help="pose agreement tolerance, m (default 1e-6)")
    ap.add_argument("--no-numba", action="store_true", help="skip the numba variant even if numba is installed")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error("--repeats must be at least 1")

    n = baseline.tick_at(a.seconds, a.rate)
    print(f"switched hierarchy, coupled plant, scenario {a.scenario!r}: {a.seconds:g} s at {a.rate:g} Hz = {n} ticks")

    times, trace, after = time_ddwmr(a.seconds, a.rate, a.scenario, a.repeats)
    t_dd = statistics.median(times)
    print(timing("ddwmr run()", t_dd, n, f"median of {a.repeats}"))

    t_dec = math.nan
    if a.decimate > 1:
        dec: list[float] = []
        for _ in range(a.repeats):
            sim = ddwmr.Simulation("switched", a.scenario, rate_hz=a.rate)
            t0 = time.perf_counter()
            sim.run(seconds=a.seconds, decimate=a.decimate)
            dec.append(time.perf_counter() - t0)
        t_dec = statistics.median(dec)
        note = f"median of {a.repeats}; for reference: the same loop keeping every {a.decimate}th record"
        print(timing(f"ddwmr run(decimate={a.decimate})", t_dec, n, note))

    ok = True
    for label, runner, what in [
        ("plain Python (floats)", baseline.run_baseline, "expm"),
        ("Python with numpy", baseline.run_numpy, "expm, Phi @ x per wheel"),
    ]:
        t0 = time.perf_counter()
        res = runner(a.seconds, a.rate, a.scenario)
        t_py = time.perf_counter() - t0
        note = f"1 run, {res['discretisations']} {what}: {verdict(t_py, t_dd)}"
        if a.decimate > 1:
            note += f", run(decimate={a.decimate}) {t_py / t_dec:.0f}x"
        print(timing(label, t_py, n, note))
        ok = check(label, res, trace, after, a.tol) and ok

    if not a.no_numba and baseline.numba_available():
        t0 = time.perf_counter()
        baseline.run_numba(min(a.seconds, 1e-3), a.rate, a.scenario)  # compile
        t_compile = time.perf_counter() - t0
        nb_times: list[float] = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            nb = baseline.run_numba(a.seconds, a.rate, a.scenario)
            nb_times.append(time.perf_counter() - t0)
        t_nb = statistics.median(nb_times)
        note = f"median of {a.repeats}, compile {t_compile:.1f} s excluded: {verdict(t_nb, t_dd)}"
        print(timing("numba (same loop)", t_nb, n, note))
        ok = check("numba", nb, trace, after, a.tol) and ok
    elif not a.no_numba:
        print("  numba: not installed (optional), skipped")

    print("agree" if ok else "DISAGREE")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
