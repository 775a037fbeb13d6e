"""Running experiments: simulations built from scenario specs, run for their metrics, with a
sampled trace, or as an ensemble of start poses.

The functions take a :class:`~ddwmr.scenario_file.BuiltScenario` (from a scenario file via
:func:`ddwmr.scenario_file.build`, or a built-in via :func:`ddwmr.scenario_file.builtin`) and
return plain data (dicts of floats, numpy arrays), so that they compose into studies and
sweeps: :func:`metrics_of` is a pure, picklable function of its arguments, suited to a process
pool or a cluster scheduler.

Sampling (:func:`plan_sampling`, :func:`run_sampled`): a run is stepped in chunks of at most
:data:`CHUNK_STEPS` ticks at the full base rate (so memory holds one chunk, however long the
run); the trace kept for a figure is decimated to about :data:`PLOT_POINTS` samples by the
compiled core (with the mean of u over each window, so the duty cycle is exact; windows run on
across chunks), while an optional saved trace keeps every N-th step and a short zoom window
keeps the raw switch states. The metrics are accumulated by the core at the full rate.

Faults: a run whose safe state latched (a non-finite measurement or command) carries a
:class:`Fault` (the tick and time of the latch, from ``Simulation.fault_tick``); its metrics are
not comparable with a healthy run's and the reports do not rank them.

Ensembles (:func:`run_ensemble`): both closed loops are switched systems, chaotic at the
ripple level, so run k of an ensemble starts :data:`ENSEMBLE_STEP_M` · k further along x
(far below any physical tolerance); the spread of the members' metrics shows how much of a
metric is that noise.

Hardware realism (:class:`Hardware`, :func:`with_hardware`, :func:`ablation`,
:func:`run_comparison`, :func:`run_ablation`): the same runs with the prototype's measurement
chain and power stage (docs/model.md §9, docs/power-stage.md), or with each of their
non-idealities alone, compared switched vs average by the same ensemble rule.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections import defaultdict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import _ddwmr
from . import scenario_file as sf
from .config import PowerStage, Sensors
from .report import Verdict, ensemble_summary, paper_verdict
from .simulation import Simulation

__all__ = [
    "CHUNK_STEPS",
    "ENSEMBLE_DEFAULT",
    "ENSEMBLE_STEP_M",
    "HARDWARE",
    "METRICS_FROM_S",
    "PLOT_POINTS",
    "AblationRow",
    "Ensemble",
    "Fault",
    "Hardware",
    "Metrics",
    "Outcome",
    "RunResult",
    "Sampling",
    "SamplingError",
    "ablation",
    "ensemble_offsets",
    "fault_of",
    "hardware",
    "metrics_of",
    "outcome_of",
    "plan_sampling",
    "run_ablation",
    "run_comparison",
    "run_ensemble",
    "run_metrics",
    "run_outcome",
    "run_sampled",
    "shifted",
    "simulation",
    "with_hardware",
]

PLOT_POINTS = 20_000  # per run: enough for a 1400 px wide panel, small enough to draw fast
CHUNK_STEPS = 50_000  # 1 s at 50 kHz: ~11 MB of full-rate trace in memory at a time, at most
ZOOM_AT_S = 4.0  # 1 s after the first Table 2/3 step, in the steady left turn
ZOOM_S = 0.002
METRICS_FROM_S = 2.0  # docs/model.md §7: metrics over t >= 2 s
# Run k = 0..N-1 of an ensemble starts with the initial x moved by k * ENSEMBLE_STEP_M. A 1e-12 m
# change of the start changes which tick each switch flips on and the docs/model.md §7 metrics by
# up to 2x (5x for the average hierarchy's heading max; benches/python/sensitivity.py). 1 nm is far
# below any physical tolerance of the robot (its tracking errors are ~0.1-1 mm), so the offset
# changes nothing physical; it only decorrelates the switching.
ENSEMBLE_DEFAULT = 5
ENSEMBLE_STEP_M = 1e-9

#: Metrics by name (``ddwmr.Simulation.metrics()`` keys); the windowed ones are NaN when no
#: sample fell in the window (a run shorter than the 2 s window).
Metrics = dict[str, float]

#: The longest run, in ticks (the core's ``MAX_STEPS``, 2**53).
MAX_STEPS: int = _ddwmr.MAX_STEPS


class SamplingError(ValueError):
    """A run too short to sample (less than one step), or longer than :data:`MAX_STEPS`."""


@dataclass(frozen=True)
class Fault:
    """The safe state latched at tick ``tick``, time ``t`` = tick·dt [s] (and held after)."""

    tick: int
    t: float

    def as_dict(self) -> dict[str, float]:
        return {"tick": self.tick, "t": self.t}


def fault_of(sim: Simulation) -> Fault | None:
    """The latch of `sim`'s safe state since construction or reset, or None."""
    tick, t = sim.fault_tick, sim.fault_time
    return None if tick is None or t is None else Fault(tick, t)


@dataclass(frozen=True)
class Sampling:
    """What to keep from a run; all indices are global step indices."""

    total_steps: int
    plot_every: int
    save_every: int | None
    zoom: tuple[int, int]  # [start, stop) of the raw-u window


@dataclass
class RunResult:
    """One sampled run: the decimated trace with duty means and the zoom window (`plot`), the
    saved trace (`saved`, when asked for), the full-rate metrics, and the wall time."""

    plot: dict[str, np.ndarray]
    saved: dict[str, np.ndarray] | None
    metrics: Metrics
    wall_s: float
    fault: Fault | None = None


@dataclass
class Ensemble:
    """One controller's ensemble: run k = 0 in full, and every member's metrics and fault (k = 0
    first)."""

    controller: str
    first: RunResult
    members: list[Metrics]
    faults: list[Fault | None] = dataclasses.field(default_factory=list)


# --------------------------------------------------------------------------- building


def shifted(built: sf.BuiltScenario, dx: float) -> sf.BuiltScenario:
    """The same scenario with the robot's start moved by `dx` (m) along x."""
    x, y, phi = built.initial_pose
    return dataclasses.replace(built, initial_pose=(x + dx, y, phi))


def simulation(built: sf.BuiltScenario, controller: str, dx: float = 0.0) -> Simulation:
    """A fresh simulation of `built` for `controller`, starting `dx` m further along x. A
    rejected value is reported against the scenario file and key where it has one."""
    return sf.make_simulation(shifted(built, dx) if dx else built, controller)


def ensemble_offsets(n: int) -> list[float]:
    """Initial x offsets of an n-run ensemble: k * ENSEMBLE_STEP_M for k = 0..n-1, rounded
    to the double nearest the decimal value (3e-09, not 3.0000000000000004e-09)."""
    return [round(k * ENSEMBLE_STEP_M, 15) for k in range(n)]


def plan_sampling(seconds: float, rate_hz: int, save_every: int | None = None,
                  plot_points: int = PLOT_POINTS, zoom_at_s: float = ZOOM_AT_S) -> Sampling:
    """Sampling of a `seconds`-long run at `rate_hz`: about `plot_points` plotted samples, every
    `save_every`-th step saved (None: no saved trace), and a 2 ms raw window at `zoom_at_s`
    (mid-run for short runs)."""
    steps = seconds * rate_hz
    if not math.isfinite(steps) or steps > MAX_STEPS:
        raise SamplingError(
            f"{seconds:g} s at {rate_hz:g} Hz is {steps:g} steps, more than the {MAX_STEPS} a run may have"
        )
    total = round(steps)
    if total < 1:
        raise SamplingError(f"--seconds {seconds:g} at {rate_hz} Hz is less than one step")
    zoom_n = max(2, round(ZOOM_S * rate_hz))
    start = round(min(zoom_at_s, 0.5 * seconds) * rate_hz)
    start = max(0, min(start, total - zoom_n))
    return Sampling(total, max(1, total // plot_points), save_every, (start, min(total, start + zoom_n)))


# --------------------------------------------------------------------------- running


@dataclass(frozen=True)
class Outcome:
    """A metrics-only run: the full-rate metrics, how often the controller latched its safe
    state (`fault_count`; docs/model.md's fault rule) and when it first did (`fault`, None if
    never), the steps run and the wall time [s] of construction plus stepping."""

    metrics: Metrics
    fault_count: int
    steps: int
    wall_s: float
    fault: Fault | None = None


def run_outcome(sim: Simulation, steps: int, started: float | None = None) -> Outcome:
    """Steps `sim` through `steps` ticks keeping no trace (one sample of one signal), then its
    full-rate metrics, its faults and the wall time since `started` (``time.perf_counter()``;
    default: now)."""
    t0 = time.perf_counter() if started is None else started
    sim.run(steps=steps, decimate=max(1, steps), signals=["t"])
    return Outcome(sim.metrics(), int(sim.fault_count), steps, time.perf_counter() - t0, fault_of(sim))


def run_metrics(sim: Simulation, steps: int) -> Metrics:
    """:func:`run_outcome`'s metrics."""
    return run_outcome(sim, steps).metrics


def outcome_of(built: sf.BuiltScenario, controller: str, steps: int | None = None, dx: float = 0.0) -> Outcome:
    """The :class:`Outcome` of one run of `built` (start moved by `dx` m) for `steps` ticks
    (default: `built.seconds`), timed from the construction of its simulation on. Builds its own
    simulation: a pure function of picklable arguments, with a plain result."""
    started = time.perf_counter()
    n = steps if steps is not None else round(built.seconds * built.rate_hz)
    return run_outcome(simulation(built, controller, dx), n, started)


def metrics_of(built: sf.BuiltScenario, controller: str, dx: float = 0.0, steps: int | None = None) -> Metrics:
    """:func:`outcome_of`'s metrics (check its `fault` before comparing them)."""
    return outcome_of(built, controller, steps, dx).metrics


class _Collector:
    """Accumulates decimated trace, duty and zoom window chunk by chunk. The plot trace and its
    duty means always come from the compiled module's decimation (while stepping, or of
    full-rate chunks when the saved trace or the zoom window need every step; its windows then
    run on across chunks, so a chunk never has to hold a whole plot window)."""

    def __init__(self, sampling: Sampling) -> None:
        self.s = sampling
        self.done = 0
        self.plot: dict[str, list[np.ndarray]] = defaultdict(list)
        self.saved: dict[str, list[np.ndarray]] = defaultdict(list)
        self.zoom: dict[str, list[np.ndarray]] = defaultdict(list)
        self.windows = _ddwmr.TraceDecimator(sampling.plot_every)

    def next_chunk(self) -> tuple[int, bool]:
        """The next chunk's length (at most CHUNK_STEPS at full rate, one plot window or an
        aligned run of them while stepping) and whether it runs at full rate."""
        every, left = self.s.plot_every, self.s.total_steps - self.done
        aligned = every * max(1, CHUNK_STEPS // every)
        if every > CHUNK_STEPS:  # a plot window longer than a chunk
            full = self.needs_full_rate(min(left, every - self.done % every))
            steps = min(CHUNK_STEPS, every - self.done % every) if full else every
            return min(left, steps), full
        return min(left, aligned), self.needs_full_rate(min(left, aligned))

    def needs_full_rate(self, steps: int) -> bool:
        """Whether the next `steps` steps feed the saved trace or the zoom window, or a plot
        window is open (begun at full rate)."""
        lo, hi = max(self.s.zoom[0], self.done), min(self.s.zoom[1], self.done + steps)
        return bool(self.s.save_every) or lo < hi or self.done % self.s.plot_every != 0

    def feed_plot(self, plot: Mapping[str, np.ndarray], steps: int) -> None:
        """The next `steps` steps decimated by plot_every (the windows are aligned globally)."""
        for key, values in plot.items():
            self.plot[key].append(np.asarray(values))
        self.done += steps

    def feed(self, chunk: Mapping[str, np.ndarray]) -> None:
        """The next steps at full rate: saved samples, the zoom window, then their plot
        decimation."""
        n = len(chunk["t"])
        if self.s.save_every:
            first = (-self.done) % self.s.save_every  # chunk need not align with save_every
            for key, values in chunk.items():
                self.saved[key].append(values[first::self.s.save_every])
        lo, hi = max(self.s.zoom[0], self.done), min(self.s.zoom[1], self.done + n)
        if lo < hi:
            window = slice(lo - self.done, hi - self.done)
            self.zoom["zoom_t"].append(chunk["t"][window])
            self.zoom["zoom_u_r"].append(chunk["u_r"][window])
            self.zoom["zoom_u_l"].append(chunk["u_l"][window])
        self.feed_plot(self.windows.feed(dict(chunk)), n)

    def result(self) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
        self.feed_plot(self.windows.finish(), 0)  # the last, shorter window, if open
        plot = {k: np.concatenate(v) for k, v in {**self.plot, **self.zoom}.items()}
        saved = {k: np.concatenate(v) for k, v in self.saved.items()} if self.s.save_every else None
        return plot, saved


#: Keys that run() adds per decimation window; at decimate=1 (a full-rate chunk) they repeat u,
#: so the saved trace leaves them out (the plot trace has its own, over its own windows).
DUTY_KEYS = frozenset({"duty_r", "duty_l"})


def _run_chunk(sim: Simulation, steps: int, every: int = 1) -> dict[str, np.ndarray]:
    raw = sim.run(steps=steps, decimate=every)
    trace = {k: np.asarray(v) for k, v in raw.items() if every > 1 or k not in DUTY_KEYS}
    if len(trace["t"]) != -(-steps // every):
        # The collector's alignment relies on one sample per window.
        raise RuntimeError(f"Simulation.run(steps={steps}, decimate={every}) returned {len(trace['t'])} samples")
    return trace


def run_sampled(sim: Simulation, sampling: Sampling) -> RunResult:
    """Steps `sim` through `sampling.total_steps` at full rate, keeping only what `sampling`
    asks for, then reads the full-rate metrics and the fault."""
    started = time.perf_counter()
    collector = _Collector(sampling)
    while collector.done < sampling.total_steps:
        steps, full_rate = collector.next_chunk()
        if full_rate:
            collector.feed(_run_chunk(sim, steps))
        else:  # decimated while stepping: nothing at full rate crosses into Python
            collector.feed_plot(_run_chunk(sim, steps, sampling.plot_every), steps)
    plot, saved = collector.result()
    return RunResult(plot, saved, sim.metrics(), time.perf_counter() - started, fault_of(sim))


def run_ensemble(built: sf.BuiltScenario, controller: str, sampling: Sampling, offsets: Sequence[float],
                 first: Simulation | None = None,
                 member_outcome: Callable[[sf.BuiltScenario, str, int, float], Outcome] = outcome_of) -> Ensemble:
    """Run k = 0 of `controller` on `built` sampled in full (`first`, or a fresh simulation),
    and the outcome of every member k (start offset `offsets[k]`), k = 0 first.
    `member_outcome(built, controller, steps, dx)` computes one member's (e.g. submitted to a
    process pool)."""
    sim = first if first is not None else simulation(built, controller, offsets[0] if offsets else 0.0)
    full = run_sampled(sim, sampling)
    others = [member_outcome(built, controller, sampling.total_steps, dx) for dx in offsets[1:]]
    members = [full.metrics] + [o.metrics for o in others]
    return Ensemble(controller, full, members, [full.fault] + [o.fault for o in others])


# --------------------------------------------------------------------------- hardware realism

#: Names accepted by :func:`hardware` (``ddwmr reproduce --hardware``).
HARDWARE: tuple[str, ...] = ("ideal", "prototype")


@dataclass(frozen=True)
class Hardware:
    """What stands between the controller and the ideal plant: its sensors (None: ideal) and
    the converters' power stage (None: ideal). `name` is a short key, `label` a description."""

    name: str
    label: str
    sensors: Sensors | None = None
    power_stage: PowerStage | None = None


def hardware(name: str) -> Hardware:
    """"ideal" (today's runs) or "prototype" (the paper's prototype: its sensors and a diode
    power stage with losses)."""
    if name == "ideal":
        return Hardware("ideal", "ideal sensors and power stage")
    if name == "prototype":
        return Hardware("prototype", "prototype sensors and power stage", Sensors.prototype(), PowerStage.prototype())
    raise ValueError(f"unknown hardware {name!r}: expected one of {', '.join(HARDWARE)}")


def with_hardware(built: sf.BuiltScenario, hw: Hardware) -> sf.BuiltScenario:
    """`built` with the sensors and power stage of `hw` (replacing any the scenario had)."""
    options = {k: v for k, v in built.options.items() if k not in ("sensors", "power_stage")}
    if hw.sensors is not None:
        options["sensors"] = hw.sensors
    if hw.power_stage is not None:
        options["power_stage"] = hw.power_stage
    return dataclasses.replace(built, options=options)


def ablation() -> list[Hardware]:
    """The ideal hardware, each of the prototype's non-idealities alone, the groups, and
    everything together (docs/model.md §9, docs/power-stage.md). Every value is the
    prototype preset's; nothing is tuned."""
    s, p = Sensors.prototype(), PowerStage.prototype()
    ideal_stage = PowerStage.ideal()
    encoder = {"counts_per_rev": s.counts_per_rev, "mount": s.mount, "gear_ratio": s.gear_ratio}
    return [
        Hardware("ideal", "ideal sensors and power stage"),
        Hardware("delay", f"actuation delay of {s.actuation_delay} tick", Sensors(actuation_delay=s.actuation_delay)),
        Hardware("encoder speed", f"wheel speeds from {s.counts_per_rev}-count encoders, "
                 f"filtered ({s.speed_filter * 1e3:g} ms)",
                 Sensors(**encoder, speed="encoder", speed_filter=s.speed_filter)),  # type: ignore[arg-type]
        Hardware("encoder speed, unfiltered", "wheel speeds from raw count differences",
                 Sensors(**encoder, speed="encoder")),  # type: ignore[arg-type]
        Hardware("odometry", "pose from encoder odometry", Sensors(**encoder, pose="odometry")),  # type: ignore[arg-type]
        Hardware("ADC", "16-bit ADC with probe gains and noise on v and i", Sensors(adc_v=s.adc_v, adc_i=s.adc_i)),
        Hardware("ADC, no noise", "16-bit ADC quantisation alone",
                 Sensors(adc_v=dataclasses.replace(s.adc_v, noise=0.0) if s.adc_v else None,
                         adc_i=dataclasses.replace(s.adc_i, noise=0.0) if s.adc_i else None)),
        Hardware("diode (DCM)", "diode rectifier, lossless: discontinuous conduction alone",
                 power_stage=PowerStage(rectifier="diode")),
        Hardware("losses", "synchronous stage with R_on, DCR and ESR",
                 power_stage=ideal_stage.replace(R_on=p.R_on, DCR=p.DCR, ESR=p.ESR)),  # type: ignore[arg-type]
        Hardware("ESR alone", "synchronous stage with the capacitor's ESR only",
                 power_stage=ideal_stage.replace(ESR=p.ESR)),  # type: ignore[arg-type]
        Hardware("losses without ESR", "synchronous stage with R_on and DCR",
                 power_stage=ideal_stage.replace(R_on=p.R_on, DCR=p.DCR)),  # type: ignore[arg-type]
        Hardware("sensors", "all prototype sensors, ideal power stage", s),
        Hardware("power stage", "prototype power stage, ideal sensors", power_stage=p),
        Hardware("prototype", "prototype sensors and power stage together", s, p),
    ]


def run_comparison(built: Sequence[sf.BuiltScenario], offsets: Sequence[float],
                   member_outcome: Callable[[sf.BuiltScenario, str, int, float], Outcome] = outcome_of,
                   progress: Callable[[str], None] | None = None) -> list[dict[str, object]]:
    """Run dicts (see :mod:`ddwmr.report`) of every controller of every scenario in `built`:
    the k = 0 member's metrics, every member's faults and, for more than one offset, the
    ensemble's summary. Metrics only (no traces); `member_outcome(built, controller, steps, dx)`
    may submit to a pool."""
    runs: list[dict[str, object]] = []
    for b in built:
        steps = round(b.seconds * b.rate_hz)
        for c in b.controllers:
            if progress is not None:
                progress(f"{b.name} / {c}")
            members = [member_outcome(b, c, steps, dx) for dx in offsets]
            faults = [{"member": k, **o.fault.as_dict()} for k, o in enumerate(members) if o.fault is not None]
            run: dict[str, object] = {"scenario": b.name, "controller": c, "metrics": members[0].metrics,
                                      "faults": faults}
            if len(members) > 1:
                run["ensemble"] = ensemble_summary([o.metrics for o in members])
            runs.append(run)
    return runs


@dataclass
class AblationRow:
    """One hardware configuration of an ablation: its runs and their verdict."""

    hardware: Hardware
    runs: list[dict[str, object]]
    verdict: Verdict


def run_ablation(built: Sequence[sf.BuiltScenario], offsets: Sequence[float],
                 configs: Sequence[Hardware] | None = None,
                 member_outcome: Callable[[sf.BuiltScenario, str, int, float], Outcome] = outcome_of,
                 progress: Callable[[str], None] | None = None) -> list[AblationRow]:
    """:func:`run_comparison` of `built` under each configuration (default :func:`ablation`)."""
    rows: list[AblationRow] = []
    for hw in configs if configs is not None else ablation():
        tell = None if progress is None else (lambda what, n=hw.name: progress(f"{n}: {what}"))
        runs = run_comparison([with_hardware(b, hw) for b in built], offsets, member_outcome, tell)
        rows.append(AblationRow(hw, runs, paper_verdict(runs)))
    return rows
