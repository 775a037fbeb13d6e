"""Real-time runs: the paper's closed loop paced by the wall clock, with a timing report.

:func:`run` takes a :class:`ddwmr.Simulation` for its configuration (controller, gains,
plant, scenario) and runs that loop from t = 0 through the runtime's I/O seam — controller →
actuators → simulated plant → sensors — one tick per period of ``CLOCK_MONOTONIC``, released
on absolute deadlines. The simulation object itself is not advanced. The GIL is released for
the whole run.

Pacers (how the loop waits for each release; :data:`PACERS`):

- ``"sleep"``: ``clock_nanosleep(TIMER_ABSTIME)`` to the release. No CPU used while waiting,
  but every tick pays the wake-up lateness of a sleep (tens of µs on a general-purpose kernel).
- ``"spin"``: busy-wait on the clock to the release. Ticks start within a clock read of their
  release; **keeps one core at 100 %** for the whole run.
- ``"hybrid"``: sleep to the release minus a margin, then spin. The margin is the p99.9 of the
  lateness of short sleeps measured in a warm-up (up to ~0.2 s before the first tick) plus a
  guard, raised when a sleep wakes after the release and lowered after clean windows, within
  bounds; ``report["margin"]`` says what it did.
- Default (``pacer=None``): ``"hybrid"`` when the period is below
  :data:`HYBRID_BELOW_PERIOD_NS` (500 µs, i.e. rates above 2 kHz), ``"sleep"`` otherwise
  (:func:`default_pacer`).

``cpu=N`` pins the loop thread to CPU N (``sched_setaffinity``) for the run and reports
whether that CPU is isolated (``isolcpus``/``nohz_full``), with a one-line warning in
``report["warnings"]`` when it is not; no system setting is changed.

When the process may, the run thread gets ``SCHED_FIFO``, memory is locked (``mlockall``)
and the timer slack is set to 1 ns, all given back afterwards; when not, the run goes on and
``report["warnings"]`` has one line saying what was refused. Root is never needed. Under the
kernel's RT throttling (by default real-time tasks get 950 ms of every second, and a loop that
spins would be stopped for the other 50 ms), a loop that has been busy for 90 ms of a 100 ms
window leaves SCHED_FIFO for the rest of it; a warning says how often.

Ctrl-C: while Python's default SIGINT handler is in place, SIGINT stops the loop at the next
tick and :func:`run` raises :class:`Interrupted`, a :class:`KeyboardInterrupt` whose
``report`` is the report of the ticks that ran (``report["interrupted"]`` is True). From a
thread other than the main one, the main thread also gets its KeyboardInterrupt. With another
SIGINT handler (or SIGINT ignored), the run is left alone and the handler runs when it returns.

Overrun policies (:data:`POLICIES`; slot k is released at t0 + k/rate and must complete
before the next release):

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

import _thread
import json
import signal
import threading
from collections.abc import Mapping
from typing import Any, Literal, cast

import numpy as np

from . import _ddwmr, interrupts

__all__ = ["DEFAULT_CATCH_UP_MAX", "DEFAULT_COMPUTE_BIN_NS", "DEFAULT_LATENCY_BIN_NS", "DEFAULT_WATCHDOG_S",
           "HYBRID_BELOW_PERIOD_NS", "MAX_SECONDS", "PACERS", "POLICIES", "Interrupted", "Pacer", "Policy",
           "default_pacer", "dumps", "format_report", "run", "to_json"]

# The names come from the Rust side (one source); the Literal types repeat them for type
# checkers only, and a test checks that they agree.
POLICIES: tuple[str, ...] = tuple(_ddwmr.RT_POLICIES)
PACERS: tuple[str, ...] = tuple(_ddwmr.RT_PACERS)
Policy = Literal["skip", "catch-up", "fault"]
Pacer = Literal["sleep", "spin", "hybrid"]
MAX_SECONDS: float = _ddwmr.RT_MAX_SECONDS  # longest run accepted, s (one day)
HYBRID_BELOW_PERIOD_NS: int = _ddwmr.RT_HYBRID_BELOW_PERIOD_NS  # default pacer threshold, ns
DEFAULT_CATCH_UP_MAX = 16  # ticks
DEFAULT_WATCHDOG_S = 0.005  # s without a valid measurement before the safe state
DEFAULT_LATENCY_BIN_NS = 1000  # 10 000 bins of 1 µs: 0-10 ms, longer wake-up latencies overflow
DEFAULT_COMPUTE_BIN_NS = 100  # 10 000 bins of 100 ns: 0-1 ms


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a :func:`run`; :attr:`report` is the report of what ran."""

    def __init__(self, report: dict[str, Any]) -> None:
        super().__init__(f"real-time run interrupted after {report['ticks_scheduled']} of "
                         f"{report['ticks_planned']} planned ticks")
        self.report = report


def default_pacer(rate_hz: float) -> Pacer:
    """The pacer :func:`run` uses at `rate_hz` [Hz] when none is given: ``"hybrid"`` when the
    period is below :data:`HYBRID_BELOW_PERIOD_NS`, ``"sleep"`` otherwise."""
    return cast(Pacer, _ddwmr.realtime_default_pacer(float(rate_hz)))


def _sigint_is_python_default() -> bool:
    return interrupts.is_python_default(signal.getsignal(signal.SIGINT))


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
    pacer: Pacer | None = None,
    cpu: int | None = None,
) -> dict[str, Any]:
    """Run `simulation`'s closed loop in real time at `rate_hz` [Hz] for `seconds` [s] of
    wall-clock time (at most :data:`MAX_SECONDS`) and return the timing report.

    A `rate_hz` different from the simulation's base rate rebuilds the loop at `rate_hz`
    (level rates keep their values in Hz and must divide it). ``privileges=False`` asks for
    none of SCHED_FIFO, mlockall and the timer slack (to measure the unprivileged case).
    `pacer` is one of :data:`PACERS` (None: :func:`default_pacer`); ``"spin"`` keeps one core
    at 100 %. `cpu` pins the loop thread to that CPU for the run.

    Raises :class:`Interrupted` (a KeyboardInterrupt carrying the partial report) on Ctrl-C,
    ``ConfigError`` for an invalid setting (a `cpu` the process may not run on included) and
    ``TypeError`` for a `pacer` that is not a string or a `cpu` that is not an int.

    The report (all times in ns unless the key says otherwise):

    - ``ticks_planned`` (round(seconds·rate)), ``ticks_scheduled`` = ``ticks_run`` +
      ``ticks_skipped``; ``ticks_scheduled == ticks_planned`` unless ``faulted`` or
      ``interrupted``; ``ticks_on_time`` (ticks run that woke less than one period after
      their release and completed by their deadline);
    - ``overruns`` (ticks that completed after their deadline), ``late_wakes`` (wake-ups a
      whole period or more after a release), ``caught_up`` (ticks run behind schedule),
      ``max_backlog`` [periods], ``faults`` (0 or 1), ``faulted``, ``fault_tick``,
      ``interrupted`` (stopped by SIGINT);
    - ``elapsed_s`` (from the first release; the warm-up excluded), ``achieved_rate_hz``
      (ticks run / elapsed), ``rate_hz``, ``period_ns``, ``seconds``, ``policy``,
      ``catch_up_max``;
    - ``pacer``; ``margin`` (``"hybrid"`` only, else None): ``final_ns``, ``initial_ns`` (from
      the warm-up), ``low_ns``/``peak_ns`` (smallest/largest used), ``min_ns``/``max_ns``
      (bounds), ``guard_ns``, ``sleeps``, ``spin_only`` (waits with no time to sleep),
      ``late_sleeps`` (sleeps that woke after the release), ``raises``, ``lowers``,
      ``max_oversleep_ns``, ``warmup`` (``sleeps``, ``sleep_ns``, ``p50_ns``, ``p999_ns``,
      ``max_ns`` of the lateness, ``elapsed_s``);
    - ``cpu`` (int or None), ``isolated`` (the CPU is in ``isolcpus``; None when not
      pinned), ``nohz_full`` (None when not pinned or the kernel has no ``nohz_full``);
    - ``latency`` (wake-up time minus the release the loop slept towards, so a stall that
      makes "skip" drop ticks shows in full) and ``compute`` (wake-up to end of the tick), one
      sample per tick run, in 10 000 bins of ``latency_bin_ns`` / ``compute_bin_ns`` from 0:
      ``count``, ``min_ns``, ``mean_ns``, ``p50_ns``, ``p99_ns``, ``p999_ns``, ``max_ns``
      (percentiles are the upper edge of the bin holding the nearest-rank sample, clamped to
      [min, max]; None when no tick ran), ``counts`` (numpy uint64, one per bin), ``edges_ns``
      (numpy uint64, bins + 1 edges), ``underflow``, ``overflow``, ``bin_width_ns``;
    - ``privileges``: ``mlockall``, ``sched_fifo``, ``timer_slack`` ("granted",
      "not requested" or "denied (EPERM)"…), ``fifo_priority``, ``rt_throttle_us``
      ((runtime, period) of the kernel's RT throttling, or None when off), ``fifo_budget``
      (under SCHED_FIFO and RT throttling, else None: ``window_ns``, ``budget_ns``,
      ``demotions`` — times the loop left SCHED_FIFO for the rest of a window to stay under
      the budget —, ``normal_s``, ``switch_failures``); ``warnings`` (list of one-line
      strings: privileges refused, SCHED_FIFO left for RT throttling, pinned CPU not isolated);
    - ``loop``: ``controller``, ``sim_ticks`` (plant ticks simulated: one per tick run, plus
      one holding the safe state after a fault), ``sim_time_s``, ``pos_err_end_m``,
      ``controller_faults``, ``watchdog_trips``, ``held_ticks``, ``safe_cause`` (None,
      "watchdog", "controller" or "fault-policy").
    """
    if pacer is not None and not isinstance(pacer, str):
        raise TypeError(f"pacer must be one of {', '.join(PACERS)} or None, got {type(pacer).__name__}")
    if cpu is not None and (isinstance(cpu, bool) or not isinstance(cpu, int)):
        raise TypeError(f"cpu must be an int or None, got {type(cpu).__name__}")
    # Python's own handler would only run after the loop returns: catch SIGINT in the loop
    # instead, unless the program installed a handler of its own (or ignores SIGINT).
    catch = _sigint_is_python_default()
    report: dict[str, Any] = _ddwmr.realtime_run(
        simulation, rate_hz, seconds, policy, int(catch_up_max), float(watchdog_s),
        int(latency_bin_ns), int(compute_bin_ns), bool(privileges), pacer, cpu, catch,
    )
    if report["interrupted"]:
        if threading.current_thread() is not threading.main_thread():
            _thread.interrupt_main()  # the signal was caught here; the main thread gets it too
        raise Interrupted(report)
    return report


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
    return (f"  {name:<11}p50 {_us(h['p50_ns'])}  p99 {_us(h['p99_ns'])}  p99.9 {_us(h['p999_ns'])}  "
            f"max {_us(h['max_ns'])}  (mean {_us(h['mean_ns'])}, {h['overflow']} above {_us(h['edges_ns'][-1])})")


def _pacing_line(r: Mapping[str, Any]) -> str:
    text = f"  {'pacer':<11}{r['pacer']}"
    if r["pacer"] == "spin":
        text += " (one core at 100 %)"
    m = r["margin"]
    if m is not None:
        w = m["warmup"]
        text += (f", margin {_us(m['final_ns'])} (from {_us(m['initial_ns'])}: warm-up p99.9 "
                 f"{_us(w['p999_ns'])} of {w['sleeps']} sleeps; range used {_us(m['low_ns'])}-"
                 f"{_us(m['peak_ns'])}, {m['late_sleeps']} sleeps woke late)")
    if r["cpu"] is not None:
        iso = "isolated" if r["isolated"] else "not isolated"
        text += f"; cpu {r['cpu']} ({iso})"
    return text


def format_report(report: Mapping[str, Any]) -> str:
    """A short human-readable summary of a :func:`run` report (ends with a newline)."""
    r = report
    lp = r["loop"]
    pv = r["privileges"]
    if r["faulted"]:
        status = f"stopped in the safe state at tick {r['fault_tick']}"
    elif r["interrupted"]:
        status = "interrupted (Ctrl-C)"
    else:
        status = "completed"
    on_time = 100.0 * r["ticks_on_time"] / r["ticks_planned"] if r["ticks_planned"] else 0.0
    lines = [
        f"real-time run: {lp['controller']} controller, {r['rate_hz']:g} Hz for {r['seconds']:g} s, "
        f"policy {r['policy']}: {status}",
        _pacing_line(r),
        f"  {'ticks':<11}{r['ticks_planned']} planned, {r['ticks_scheduled']} scheduled = "
        f"{r['ticks_run']} run + {r['ticks_skipped']} skipped; {r['ticks_on_time']} on time "
        f"({on_time:.2f} % of planned)",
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
