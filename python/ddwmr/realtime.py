"""Real-time runs: the paper's closed loop paced by the wall clock, with a timing report.

:func:`run` takes a :class:`ddwmr.Simulation` for its configuration (controller, gains,
plant, scenario) and runs that loop from t = 0 through the runtime's I/O seam — controller →
actuators → simulated plant → sensors — one tick per period of ``CLOCK_MONOTONIC``, released
on absolute deadlines (``clock_nanosleep(TIMER_ABSTIME)``). The simulation object itself is
not advanced. The GIL is released for the whole run, and a run cannot be interrupted with
Ctrl-C until it returns, so keep ``seconds`` modest.

When the process may, the run thread gets ``SCHED_FIFO``, memory is locked (``mlockall``)
and the timer slack is set to 1 ns, all given back afterwards; when not, the run goes on and
``report["warning"]`` is one line saying what was refused. Root is never needed.

Overrun policies (slot k is released at t0 + k/rate and must complete before the next
release):

- ``"skip"``: after a late wake-up, drop the slots whose window has passed and run the
  current one; releases keep their phase.
- ``"catch-up"``: run the missed slots back to back, at most ``catch_up_max`` of them (older
  ones are dropped and counted as skipped).
- ``"fault"``: on the first late wake-up or overrun, write the safe state (switches open)
  and stop.

Without a real-time kernel the figures describe this machine's scheduler, not the
controller: see docs/realtime.md.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np

from . import _ddwmr

__all__ = ["DEFAULT_CATCH_UP_MAX", "DEFAULT_COMPUTE_BIN_NS", "DEFAULT_LATENCY_BIN_NS", "DEFAULT_WATCHDOG_S",
           "POLICIES", "Policy", "dumps", "format_report", "run", "to_json"]

Policy = Literal["skip", "catch-up", "fault"]
POLICIES: tuple[str, ...] = ("skip", "catch-up", "fault")
DEFAULT_CATCH_UP_MAX = 16  # ticks
DEFAULT_WATCHDOG_S = 0.005  # s without a valid measurement before the safe state
DEFAULT_LATENCY_BIN_NS = 1000  # 10 000 bins of 1 µs: 0-10 ms, longer wake-up latencies overflow
DEFAULT_COMPUTE_BIN_NS = 100  # 10 000 bins of 100 ns: 0-1 ms


def run(
    simulation: _ddwmr.Simulation,
    rate_hz: float,
    seconds: float,
    policy: Policy = "skip",
    *,
    catch_up_max: int = DEFAULT_CATCH_UP_MAX,
    watchdog_s: float = DEFAULT_WATCHDOG_S,
    latency_bin_ns: int = DEFAULT_LATENCY_BIN_NS,
    compute_bin_ns: int = DEFAULT_COMPUTE_BIN_NS,
    privileges: bool = True,
) -> dict[str, Any]:
    """Run `simulation`'s closed loop in real time at `rate_hz` [Hz] for `seconds` [s] of
    wall-clock time and return the timing report.

    A `rate_hz` different from the simulation's base rate rebuilds the loop at `rate_hz`
    (level rates keep their values in Hz and must divide it). ``privileges=False`` asks for
    none of SCHED_FIFO, mlockall and the timer slack (to measure the unprivileged case).

    The report (all times in ns unless the key says otherwise):

    - ``ticks_planned`` (round(seconds·rate)), ``ticks_scheduled`` = ``ticks_run`` +
      ``ticks_skipped``; ``ticks_scheduled == ticks_planned`` unless ``faulted``;
    - ``overruns`` (ticks that completed after their deadline), ``late_wakes`` (wake-ups a
      whole period or more after a release), ``caught_up`` (ticks run behind schedule),
      ``max_backlog`` [periods], ``faults`` (0 or 1), ``faulted``, ``fault_tick``;
    - ``elapsed_s``, ``achieved_rate_hz`` (ticks run / elapsed), ``rate_hz``, ``period_ns``,
      ``seconds``, ``policy``, ``catch_up_max``;
    - ``latency`` (wake-up time minus the release the loop slept towards, so a stall that
      makes "skip" drop ticks shows in full) and ``compute`` (wake-up to end of the tick), one
      sample per tick run, in 10 000 bins of ``latency_bin_ns`` / ``compute_bin_ns`` from 0:
      ``count``, ``min_ns``, ``mean_ns``, ``p50_ns``, ``p99_ns``, ``max_ns`` (percentiles are
      the upper edge of the bin holding the nearest-rank sample, clamped to [min, max]; None
      when no tick ran), ``counts`` (numpy uint64, one per bin), ``edges_ns`` (numpy uint64,
      bins + 1 edges), ``underflow``, ``overflow``, ``bin_width_ns``;
    - ``privileges``: ``mlockall``, ``sched_fifo``, ``timer_slack`` ("granted",
      "not requested" or "denied (EPERM)"…), ``fifo_priority``; ``warning`` (str or None);
    - ``loop``: ``controller``, ``sim_ticks`` (plant ticks simulated: one per tick run, plus
      one holding the safe state after a fault), ``sim_time_s``, ``pos_err_end_m``,
      ``controller_faults``, ``watchdog_trips``, ``held_ticks``, ``safe_cause`` (None,
      "watchdog", "controller" or "fault-policy").
    """
    return _ddwmr.realtime_run(
        simulation, float(rate_hz), float(seconds), policy, int(catch_up_max), float(watchdog_s),
        int(latency_bin_ns), int(compute_bin_ns), bool(privileges),
    )


def to_json(report: Mapping[str, Any]) -> dict[str, Any]:
    """The report with numpy arrays and scalars turned into lists and Python numbers, ready
    for :func:`json.dumps`."""

    def plain(value: Any) -> Any:
        if isinstance(value, Mapping):
            return {str(k): plain(v) for k, v in value.items()}
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, np.generic):
            return value.item()
        return value

    out: dict[str, Any] = plain(report)
    return out


def dumps(report: Mapping[str, Any]) -> str:
    """The report as indented JSON, each histogram array on one line."""
    arrays: dict[str, str] = {}

    def pack(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: pack(v) for k, v in value.items()}
        if isinstance(value, list):
            key = f"\u0000array{len(arrays)}"
            arrays[json.dumps(key)] = json.dumps(value, separators=(",", ":"))
            return key
        return value

    text = json.dumps(pack(to_json(report)), indent=1)
    for key, packed in arrays.items():
        text = text.replace(key, packed, 1)
    return text


def _us(ns: float | None) -> str:
    return "-" if ns is None else f"{ns / 1000:.1f} µs"


def _timing_line(name: str, h: Mapping[str, Any]) -> str:
    return (f"  {name:<11}p50 {_us(h['p50_ns'])}  p99 {_us(h['p99_ns'])}  max {_us(h['max_ns'])}  "
            f"(mean {_us(h['mean_ns'])}, {h['overflow']} above {_us(h['edges_ns'][-1])})")


def format_report(report: Mapping[str, Any]) -> str:
    """A short human-readable summary of a :func:`run` report (ends with a newline)."""
    r = report
    lp = r["loop"]
    pv = r["privileges"]
    status = f"stopped in the safe state at tick {r['fault_tick']}" if r["faulted"] else "completed"
    lines = [
        f"real-time run: {lp['controller']} controller, {r['rate_hz']:g} Hz for {r['seconds']:g} s, "
        f"policy {r['policy']}: {status}",
        f"  {'ticks':<11}{r['ticks_planned']} planned, {r['ticks_scheduled']} scheduled = "
        f"{r['ticks_run']} run + {r['ticks_skipped']} skipped",
        f"  {'overruns':<11}{r['overruns']} (late wake-ups {r['late_wakes']}, caught up {r['caught_up']}, "
        f"max backlog {r['max_backlog']}), faults {r['faults']}",
        f"  {'achieved':<11}{r['achieved_rate_hz']:.1f} Hz over {r['elapsed_s']:.3f} s",
        _timing_line("latency", r["latency"]),
        _timing_line("compute", r["compute"]),
        f"  {'privileges':<11}mlockall {pv['mlockall']}, SCHED_FIFO {pv['sched_fifo']} "
        f"(priority {pv['fifo_priority']}), timer slack {pv['timer_slack']}",
        f"  {'loop':<11}simulated {lp['sim_time_s']:.3f} s, final position error "
        f"{lp['pos_err_end_m'] * 1000:.2f} mm, controller faults {lp['controller_faults']}, "
        f"watchdog trips {lp['watchdog_trips']}, safe state: {lp['safe_cause'] or 'no'}",
    ]
    return "\n".join(lines) + "\n"
