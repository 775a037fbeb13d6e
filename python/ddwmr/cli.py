"""The `ddwmr` console script: `ddwmr reproduce`, `ddwmr run`, `ddwmr rt` and `ddwmr sweep`
(:mod:`ddwmr.sweep_cli`).

Presentation only: arguments, progress lines, output files and tables. Running
the experiments (sampled traces, metrics, ensembles) is :mod:`ddwmr.experiment`.

User errors (bad arguments, invalid scenario files, values the runtime rejects,
output paths that cannot be written) end as one line ``ddwmr: error: ...`` on
stderr and exit status 2, never a traceback. Scenario files and output paths are
checked completely before anything runs. Exit status: 0 success, 1 the compiled
module is missing, 2 a user error, 3 a run faulted (its safe state latched: a
warning line gives the time; its metrics are written but not ranked), 130
interrupted (Ctrl-C). Outputs are written to temporary names and renamed when
complete, so an interrupted or failed command leaves no partial files.

`ddwmr reproduce` runs each (controller, scenario) as an ensemble of start poses
(see :data:`ddwmr.experiment.ENSEMBLE_STEP_M`): the k = 0 run is the one plotted
and the only one that keeps a trace; the others are run for their metrics alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import platform
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ddwmr import _ddwmr, interrupts, sweep_cli
from ddwmr import experiment as ex
from ddwmr import scenario_file as sf
from ddwmr.config import ConfigError, Scenario
from ddwmr.files import OutputError, Staging, check_writable, staged
from ddwmr.report import ensemble_summary, printable, summary_table, write_metrics_json, write_report_md
from ddwmr.simulation import Simulation

__all__ = ["build_parser", "main"]

PROG = "ddwmr"
RT_RATE_HZ = 10_000  # `ddwmr rt` defaults: 2 s at 10 kHz
RT_SECONDS = 2.0
ENSEMBLE_DEFAULT = ex.ENSEMBLE_DEFAULT
ENSEMBLE_STEP_M = ex.ENSEMBLE_STEP_M
SAVE_SUFFIXES = (".npz", ".csv")
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
REPRODUCE_FILES = ("metrics.json", "report.md", *(f"{n}.png" for n in sf.BUILTIN_SCENARIOS))

# Exit status (README "Exit status", `ddwmr --help`).
EXIT_OK = 0
EXIT_NO_MODULE = 1
EXIT_USAGE = 2
EXIT_FAULT = 3
EXIT_INTERRUPTED = 130
EPILOG = (
    "exit status: 0 success; 1 the compiled module is missing; 2 a user error (one line "
    "'ddwmr: error: ...'); 3 a run faulted (its safe state latched; a warning line gives the time, "
    "its metrics are written but not ranked); 130 interrupted (Ctrl-C)"
)


# --------------------------------------------------------------------------- errors


class UsageError(Exception):
    """A user error found by the CLI itself (not by argparse or a scenario file)."""


class _Parser(argparse.ArgumentParser):
    """argparse prints usage plus the error; we want the single promised line."""

    def error(self, message: str) -> NoReturn:
        print(f"{PROG}: error: {message} (see '{self.prog} --help')", file=sys.stderr)
        raise SystemExit(2)


def _fail(message: str) -> int:
    text = printable(" ".join(str(message).split()))  # one line of plain text, whatever it held
    print(f"{PROG}: error: {text}", file=sys.stderr)
    return EXIT_USAGE


# --------------------------------------------------------------------------- arguments


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a CPU number (0, 1, ...), got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a CPU number (0, 1, ...), got {text!r}")
    return value


def _at_most(limit: float, unit: str) -> Callable[[str], float]:
    def check(text: str) -> float:
        value = _positive_float(text)
        if value > limit:
            raise argparse.ArgumentTypeError(f"expected at most {limit:g} {unit}, got {text!r}")
        return value

    return check


def _suffixed(suffixes: Sequence[str]) -> Callable[[str], Path]:
    def check(text: str) -> Path:
        path = Path(text)
        if path.suffix.lower() not in suffixes:
            wanted = " or ".join(suffixes)
            raise argparse.ArgumentTypeError(f"expected a file ending in {wanted}, got {text!r}")
        return path

    return check


def _common_options(p: argparse.ArgumentParser, defaults: bool) -> None:
    """--rate/--plant/--seconds; `run` has no defaults so a file's values survive."""
    p.add_argument("--rate", type=_positive_int, default=sf.DEFAULT_RATE_HZ if defaults else None,
                   metavar="HZ", help="base rate in Hz (default: %s)" % (
                       sf.DEFAULT_RATE_HZ if defaults else f"the file's rate_hz, else {sf.DEFAULT_RATE_HZ}"))
    p.add_argument("--plant", choices=sf.PLANTS, default="coupled" if defaults else None,
                   help="plant model: coupled (converter feeds the motor, default) or design "
                        "(the model the controllers were designed on)")
    p.add_argument("--seconds", type=_positive_float, default=None, metavar="S",
                   help="simulated time (default: the whole trajectory, 16.8 s for the paper's)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Simulate the hierarchical switched and average "
                     "tracking controllers of a Buck-driven differential-drive robot.", epilog=EPILOG)
    parser.add_argument("--version", action="store_true", help="print the ddwmr version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    rep = sub.add_parser("reproduce", help="run both controllers on the 3 built-in scenarios; "
                         "write figures, metrics.json and report.md",
                         description="Reproduce the paper's comparison: switched and average "
                         "controllers on nominal, load-steps (Table 2) and supply-steps (Table 3).",
                         epilog=EPILOG)
    rep.add_argument("--out", type=Path, default=Path("ddwmr-reproduce"), metavar="DIR",
                     help="output folder (default: ./ddwmr-reproduce); a folder that already holds a "
                          "reproduction is refused unless --force")
    rep.add_argument("--force", action="store_true",
                     help="replace the files of an earlier reproduction in --out (each is replaced only "
                          "once every output is complete)")
    rep.add_argument("--ensemble", type=_positive_int, default=ENSEMBLE_DEFAULT, metavar="N",
                     help=f"runs per controller and scenario, the k-th starting k*{ENSEMBLE_STEP_M:g} m "
                          "further along x (far below any physical tolerance; it only decorrelates the "
                          "switching, whose chaos moves single-run metrics by up to 2x). Report medians "
                          "and min-max ranges; 'better' only when the ranges are apart "
                          f"(default: {ENSEMBLE_DEFAULT}; 1: a single run, no ensemble)")
    rep.add_argument("--precision", choices=sf.PRECISIONS, default="f64",
                     help="f32: also run each controller once computing in single precision (as on a "
                          "Cortex-M4F) and add its column to the report, each metric marked inside or "
                          "outside the f64 range widened by 10 %% (default: f64 only)")
    rep.add_argument("--hardware", choices=ex.HARDWARE, default="ideal",
                     help="ideal: the controller reads the plant state, ideal converters (default); "
                          "prototype: the paper's prototype, its sensors (encoders, odometry, 16-bit ADC, "
                          "one-tick delay) and a diode power stage with losses (docs/model.md §9)")
    _common_options(rep, defaults=True)
    rep.set_defaults(func=cmd_reproduce)

    abl = sub.add_parser("ablation", help="switched vs average under each of the prototype's non-idealities "
                         "alone and all together; write ablation.md, ablation.json and ablation.png",
                         description="Which of the prototype's non-idealities (delay, encoders, odometry, ADC "
                         "noise, the diode stage in discontinuous conduction, losses) change the ranking of "
                         "the two controllers, and by how much: every built-in scenario, both controllers, "
                         "an ensemble of start poses per configuration (metrics only).")
    abl.add_argument("--out", type=Path, default=Path("ddwmr-ablation"), metavar="DIR",
                     help="output folder (default: ./ddwmr-ablation)")
    abl.add_argument("--ensemble", type=_positive_int, default=ENSEMBLE_DEFAULT, metavar="N",
                     help=f"runs per controller, scenario and configuration (default: {ENSEMBLE_DEFAULT})")
    _common_options(abl, defaults=True)
    abl.set_defaults(func=cmd_ablation)

    run = sub.add_parser("run", help="run one scenario (built-in name or TOML file) and print its metrics",
                         description="Run one scenario and print its metrics. Command-line "
                         "options override the scenario file's values.", epilog=EPILOG)
    run.add_argument("scenario", metavar="SCENARIO",
                     help=f"a built-in scenario ({', '.join(sf.BUILTIN_SCENARIOS)}) or a .toml file")
    run.add_argument("--controller", choices=sf.CONTROLLER_CHOICES, default=None,
                     help="controller(s) to run (default: the file's controller, else switched)")
    _common_options(run, defaults=False)
    run.add_argument("--out", type=_suffixed(SAVE_SUFFIXES), default=None, metavar="TRACE",
                     help="write the trace to TRACE.npz or TRACE.csv (with two controllers, "
                          "keys/columns are prefixed 'switched.' / 'average.')")
    run.add_argument("--decimate", type=_positive_int, default=1, metavar="N",
                     help="keep every N-th step in --out (default 1: every step; "
                          "16.8 s at 50 kHz is 840 000 rows)")
    run.add_argument("--plot", type=_suffixed(PLOT_SUFFIXES), default=None, metavar="FIG",
                     help="write a Fig. 5/6-style figure (.png, .pdf or .svg)")
    run.set_defaults(func=cmd_run)

    _rt_options(sub)
    sweep_cli.add_parser(sub)
    return parser


def _rt_options(sub: Any) -> None:
    """The `rt` subcommand. The names of pacers and policies, and the limits, come from the
    compiled module (the Rust side is their one source)."""
    from ddwmr import realtime  # needs the compiled module; main() reports it missing

    threshold_us = realtime.HYBRID_BELOW_PERIOD_NS / 1000
    rt = sub.add_parser("rt", help="run the closed loop in real time and print a timing report",
                        description="Run the paper's closed loop (controller and simulated plant) paced "
                        "by the wall clock on absolute deadlines, and report wake-up latency, compute "
                        "time, overruns and skipped ticks. Uses SCHED_FIFO and mlockall when the "
                        "process may (one warning line when not); never needs root. Ctrl-C stops the "
                        "run at the next tick, prints the report of what ran and exits 130.")
    rt.add_argument("--rate", type=_positive_int, default=RT_RATE_HZ, metavar="HZ",
                    help=f"tick rate in Hz (default: {RT_RATE_HZ})")
    rt.add_argument("--seconds", type=_at_most(realtime.MAX_SECONDS, "s"), default=RT_SECONDS, metavar="S",
                    help=f"wall-clock duration, at most {realtime.MAX_SECONDS:g} s (default: {RT_SECONDS:g})")
    rt.add_argument("--policy", choices=realtime.POLICIES, default="skip",
                    help="on a late wake-up: skip the missed ticks keeping the phase (default), "
                         "catch-up (run them back to back, bounded), or fault (safe state, stop)")
    rt.add_argument("--pacer", choices=realtime.PACERS, default=None,
                    help="how to wait for each tick: sleep (clock_nanosleep; no CPU while waiting, "
                         "pays the wake-up lateness), spin (busy-wait on the clock; keeps one core at "
                         "100 %%), hybrid (sleep to a margin measured in a warm-up and adapted while "
                         f"running, then spin). Default: hybrid when the period is below {threshold_us:g} "
                         f"µs (rates above {1e6 / threshold_us:g} Hz), sleep otherwise")
    rt.add_argument("--cpu", type=_non_negative_int, default=None, metavar="N",
                    help="pin the loop thread to CPU N for the run (sched_setaffinity); warns when that "
                         "CPU is not isolated (isolcpus/nohz_full); changes no system setting")
    rt.add_argument("--controller", choices=sf.CONTROLLERS, default="switched",
                    help="controller (default: switched)")
    rt.add_argument("--scenario", choices=sf.BUILTIN_SCENARIOS, default="nominal",
                    help="built-in scenario (default: nominal)")
    rt.add_argument("--plant", choices=sf.PLANTS, default="coupled", help="plant model (default: coupled)")
    rt.add_argument("--no-privileges", action="store_true",
                    help="do not ask for SCHED_FIFO, mlockall or a 1 ns timer slack")
    rt.add_argument("--json", action="store_true", help="print the report as JSON (histograms included)")
    rt.set_defaults(func=cmd_rt)


# --------------------------------------------------------------------------- running (progress lines)


def _progress(message: str) -> None:
    print(f"{PROG}: {printable(message)}", file=sys.stderr, flush=True)


def _warn_fault(tag: str, fault: ex.Fault | None, member: str = "") -> None:
    if fault is not None:
        _progress(f"warning: {tag}: the safe state latched at t = {fault.t:g} s (tick {fault.tick}){member}; "
                  "u = 0 from then on, its metrics are reported but not ranked")


def _run_all(built: sf.BuiltScenario, sims: Mapping[str, Simulation], sampling: ex.Sampling,
             counter: list[int], total: int) -> dict[str, ex.RunResult]:
    results: dict[str, ex.RunResult] = {}
    for controller, sim in sims.items():
        counter[0] += 1
        tag = f"[{counter[0]}/{total}] {built.name} / {controller}"
        _progress(f"{tag}: {sampling.total_steps / built.rate_hz:g} s at {built.rate_hz} Hz "
                  f"({sampling.total_steps} steps) ...")
        results[controller] = ex.run_sampled(sim, sampling)
        _progress(f"{tag}: done in {results[controller].wall_s:.1f} s")
        _warn_fault(tag, results[controller].fault)
    return results


def _run_ensembles(built: sf.BuiltScenario, sims: Mapping[str, Simulation], sampling: ex.Sampling,
                   offsets: Sequence[float], counter: list[int], total: int) -> list[ex.Ensemble]:
    """Per controller: the k = 0 run in full (`sims`, for the figure) and the metrics of
    every ensemble member, k = 0 first. With one offset this is exactly `_run_all`."""
    if len(offsets) == 1:
        return [ex.Ensemble(c, r, [r.metrics]) for c, r in _run_all(built, sims, sampling, counter, total).items()]
    out: list[ex.Ensemble] = []
    for controller, sim in sims.items():
        counter[0] += 1
        tag = f"[{counter[0]}/{total}] {built.name} / {controller}"
        _progress(f"{tag}: {sampling.total_steps / built.rate_hz:g} s at {built.rate_hz} Hz "
                  f"({sampling.total_steps} steps) x {len(offsets)} initial poses ...")
        started = time.perf_counter()
        out.append(ex.run_ensemble(built, controller, sampling, offsets, first=sim))
        _progress(f"{tag}: done in {time.perf_counter() - started:.1f} s")
        for k, fault in enumerate(out[-1].faults):
            _warn_fault(tag, fault, f" in run k = {k}")
    return out


# --------------------------------------------------------------------------- outputs


def _event_dicts(scenario: Scenario) -> list[dict[str, object]]:
    return [
        {"t": float(e.t), "quantity": str(e.quantity), "scale": float(e.scale), "converter": str(e.converter)}
        for e in scenario.events
    ]


def _meta(built: Sequence[sf.BuiltScenario], seconds: float | None) -> dict[str, Any]:
    first = built[0]
    return {
        "rate_hz": first.rate_hz,
        "plant": first.plant,
        "seconds": seconds,
        "metrics_from_s": ex.METRICS_FROM_S,
        "versions": {
            "ddwmr": _ddwmr.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "scenarios": {b.name: _event_dicts(b.scenario) for b in built},
    }


def write_trace(path: Path, traces: Mapping[str, Mapping[str, np.ndarray]]) -> None:
    """One controller: plain keys. Several: keys prefixed '<controller>.' and,
    in CSV, a single shared t column (all runs use the same time base)."""
    single = len(traces) == 1
    columns: dict[str, np.ndarray] = {}
    for controller, trace in traces.items():
        for key, values in trace.items():
            columns[key if single else f"{controller}.{key}"] = values
    if path.suffix.lower() == ".npz":
        with staged(path) as tmp:
            np.savez_compressed(tmp, **columns)  # type: ignore[arg-type]  # stub: **kwds could hit allow_pickle
        return
    if not single:
        times = [tr["t"] for tr in traces.values()]
        if any(not np.array_equal(times[0], t) for t in times[1:]):
            raise RuntimeError("runs have different time bases; cannot share one CSV")
        columns = {"t": times[0], **{k: v for k, v in columns.items() if not k.endswith(".t")}}
    table = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
    with staged(path) as tmp:
        np.savetxt(tmp, table, delimiter=",", header=",".join(columns), comments="", fmt="%.10g")


def _plot(traces: Mapping[str, Mapping[str, np.ndarray]], built: sf.BuiltScenario, path: Path,
          shown: Path | None = None) -> None:
    """The figure, written to `path` (a staged name: `shown` is where it will be)."""
    from ddwmr.plot import plot_comparison  # matplotlib is imported only when plotting

    title = f"{printable(built.name)}: {built.plant} plant, {built.rate_hz} Hz"
    plot_comparison(traces, built.scenario.events, path, title=title)
    _progress(f"wrote {shown or path}")


def _fault_list(faults: Sequence[ex.Fault | None]) -> list[dict[str, Any]]:
    return [{"member": k, **f.as_dict()} for k, f in enumerate(faults) if f is not None]


def _runs(name: str, results: Mapping[str, ex.RunResult]) -> list[dict[str, Any]]:
    return [{"scenario": name, "controller": c, "metrics": r.metrics, "faults": _fault_list([r.fault])}
            for c, r in results.items()]


def _ensemble_runs(name: str, results: Sequence[ex.Ensemble]) -> list[dict[str, Any]]:
    """Run dicts with the k = 0 metrics, every member's faults and, for more than one member, the
    ensemble block."""
    runs = []
    for e in results:
        run: dict[str, Any] = {"scenario": name, "controller": e.controller, "metrics": e.first.metrics,
                               "faults": _fault_list(e.faults)}
        if len(e.members) > 1:
            run["ensemble"] = ensemble_summary(e.members)
        runs.append(run)
    return runs


def _add_precision(built: sf.BuiltScenario, sampling: ex.Sampling, runs: Sequence[dict[str, Any]],
                   precision: str) -> None:
    """Runs each controller of `runs` once (k = 0) with the controller in `precision` and adds
    its metrics and faults to the run as its "f32" block (report.py)."""
    other = dataclasses.replace(built, options={**built.options, "precision": precision})
    for run in runs:
        tag = f"{built.name} / {run['controller']} / {precision}"
        _progress(f"{tag}: {sampling.total_steps} steps ...")
        o = ex.outcome_of(other, run["controller"], sampling.total_steps)
        _progress(f"{tag}: done in {o.wall_s:.1f} s")
        _warn_fault(tag, o.fault)
        run[precision] = {"metrics": o.metrics, "faults": _fault_list([o.fault])}


def _status(runs: Sequence[Mapping[str, Any]]) -> int:
    return EXIT_FAULT if any(r.get("faults") or (r.get("f32") or {}).get("faults") for r in runs) else EXIT_OK


# --------------------------------------------------------------------------- commands


def _reproduce_folder(out: Path, force: bool) -> Path:
    """The output folder, created; an earlier reproduction in it is refused unless `force`."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder")
    earlier = [name for name in REPRODUCE_FILES if (out / name).exists()]
    if earlier and not force:
        raise OutputError(f"{out} already holds a reproduction ({', '.join(earlier)}); "
                          "give another --out or --force to replace it")
    out.mkdir(parents=True, exist_ok=True)  # fail on a bad --out before minutes of simulation
    return check_writable(out / "metrics.json").parent


def cmd_reproduce(args: argparse.Namespace) -> int:
    out = _reproduce_folder(args.out, args.force)
    hw = ex.hardware(args.hardware)
    built = [ex.with_hardware(sf.builtin(n, plant=args.plant, rate_hz=args.rate, seconds=args.seconds), hw)
             for n in sf.BUILTIN_SCENARIOS]
    samplings = [ex.plan_sampling(b.seconds, b.rate_hz) for b in built]  # a bad length fails here
    # Construct all six k = 0 simulations first, so a rejected rate fails before any run
    # (the other ensemble members differ only in the start pose).
    sims = [{c: ex.simulation(b, c) for c in b.controllers} for b in built]
    offsets = ex.ensemble_offsets(args.ensemble)
    runs: list[dict[str, Any]] = []
    figures: dict[str, Path] = {}
    counter = [0]
    # Every file goes to a temporary name; all are renamed into `out` at the end, together.
    with Staging() as stage:
        for b, per_ctrl, sampling in zip(built, sims, samplings, strict=True):
            results = _run_ensembles(b, per_ctrl, sampling, offsets, counter, 6)
            figures[b.name] = out / f"{b.name}.png"
            _plot({e.controller: e.first.plot for e in results}, b, stage.path(figures[b.name]), figures[b.name])
            these = _ensemble_runs(b.name, results)
            if args.precision != "f64":
                _add_precision(b, sampling, these, args.precision)
            runs += these
        meta = _meta(built, args.seconds if args.seconds is not None else built[0].seconds)
        if hw.name != "ideal":  # the ideal default writes exactly the files it always wrote
            meta["hardware"] = hw.name
        if len(offsets) > 1:  # --ensemble 1 writes exactly the single-run files
            meta.update(ensemble_size=len(offsets), ensemble_offsets_m=offsets)
        write_metrics_json(stage.path(out / "metrics.json"), runs, meta)
        write_report_md(stage.path(out / "report.md"), runs, meta, figures)
    _progress(f"wrote {out / 'metrics.json'} and {out / 'report.md'}")
    sys.stdout.write(summary_table(runs, meta))
    return _status(runs)


def cmd_ablation(args: argparse.Namespace) -> int:
    from ddwmr import ablation as ab  # matplotlib is imported only when plotting

    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    built = [sf.builtin(n, plant=args.plant, rate_hz=args.rate, seconds=args.seconds) for n in sf.BUILTIN_SCENARIOS]
    configs = ex.ablation()
    for hw in configs:  # a rejected configuration fails before minutes of simulation
        for b in built:
            ex.simulation(ex.with_hardware(b, hw), b.controllers[0])
    offsets = ex.ensemble_offsets(args.ensemble)
    started = time.perf_counter()
    rows = ex.run_ablation(built, offsets, configs, progress=lambda what: _progress(f"ablation: {what} ..."))
    _progress(f"ablation: {len(configs)} configurations in {time.perf_counter() - started:.0f} s")
    meta = _meta(built, args.seconds if args.seconds is not None else built[0].seconds)
    meta.update(ensemble_size=len(offsets), ensemble_offsets_m=offsets)
    ab.write_ablation_json(out / "ablation.json", rows, meta)
    ab.plot_ablation(out / "ablation.png", rows)
    ab.write_ablation_md(out / "ablation.md", rows, meta, out / "ablation.png")
    _progress(f"wrote {out / 'ablation.md'}, {out / 'ablation.json'} and {out / 'ablation.png'}")
    sys.stdout.write("\n".join(ab.table(rows)) + "\n")
    return _status([run for row in rows for run in row.runs])


def _from_file(args: argparse.Namespace) -> tuple[sf.ScenarioSpec, dict[str, str]]:
    """Load the file, then apply command-line overrides (recorded for error messages)."""
    spec = sf.load(args.scenario)
    flags = {"controller": "--controller", "rate_hz": "--rate", "plant": "--plant", "seconds": "--seconds"}
    values = {
        "controller": args.controller, "rate_hz": args.rate, "plant": args.plant, "seconds": args.seconds,
    }
    changes = {k: v for k, v in values.items() if v is not None}
    return dataclasses.replace(spec, **changes), {k: flags[k] for k in changes}


def _resolve(args: argparse.Namespace) -> sf.BuiltScenario:
    """Scenario argument -> BuiltScenario. Files are fully validated before
    any ddwmr object is built."""
    text: str = args.scenario
    if text in sf.BUILTIN_SCENARIOS and not Path(text).is_file():
        controllers = sf.CONTROLLERS if args.controller == "both" else (args.controller or "switched",)
        return sf.builtin(text, plant=args.plant or "coupled", rate_hz=args.rate or sf.DEFAULT_RATE_HZ,
                          seconds=args.seconds, controllers=controllers)
    if not (text.lower().endswith(".toml") or Path(text).is_file()):
        raise UsageError(f"unknown scenario {text!r}: expected one of "
                         f"{', '.join(sf.BUILTIN_SCENARIOS)} or a path to a .toml file")
    spec, overrides = _from_file(args)
    return dataclasses.replace(sf.build(spec), overrides=overrides)


def _available_memory() -> int | None:
    """Bytes the kernel says a new allocation can use (MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def _check_saved_size(sampling: ex.Sampling, controllers: int) -> None:
    """The --out trace is kept in memory until written: refuse one that cannot fit."""
    if not sampling.save_every:
        return
    rows = -(-sampling.total_steps // sampling.save_every)
    size = rows * len(_ddwmr.TRACE_SIGNALS) * 8 * controllers
    free = _available_memory()
    if free is not None and size > free:
        raise UsageError(f"the --out trace would hold {rows} rows x {len(_ddwmr.TRACE_SIGNALS)} signals "
                         f"({size / 1e9:.3g} GB), more than the {free / 1e9:.3g} GB of memory available; "
                         "use a larger --decimate or a shorter --seconds")


def cmd_run(args: argparse.Namespace) -> int:
    # Output paths first: a typo in --out must not cost a whole run.
    outputs = [check_writable(p) for p in (args.out, args.plot) if p is not None]
    if len(outputs) == 2 and outputs[0].resolve() == outputs[1].resolve():
        raise UsageError(f"--out and --plot are the same file, {outputs[0]}")
    built = _resolve(args)
    sampling = ex.plan_sampling(built.seconds, built.rate_hz, save_every=args.decimate if args.out else None)
    _check_saved_size(sampling, len(built.controllers))
    sims = {c: ex.simulation(built, c) for c in built.controllers}
    if built.rate_hz < 10_000:
        _progress(f"warning: {built.rate_hz} Hz is below the 10-50 kHz range the controllers are meant for")
    results = _run_all(built, sims, sampling, [0], len(sims))
    runs = _runs(built.name, results)
    sys.stdout.write(summary_table(runs))
    if args.out:
        write_trace(args.out, {c: r.saved or {} for c, r in results.items()})
        _progress(f"wrote {args.out}")
    if args.plot:
        with staged(args.plot) as tmp:
            _plot({c: r.plot for c, r in results.items()}, built, tmp, args.plot)
    return _status(runs)


def cmd_rt(args: argparse.Namespace) -> int:
    from ddwmr import realtime  # needs the compiled module; main() reports it missing

    built = sf.builtin(args.scenario, plant=args.plant, rate_hz=args.rate, seconds=args.seconds,
                       controllers=(args.controller,))
    sim = sf.make_simulation(built, args.controller)
    pacer = args.pacer or realtime.default_pacer(args.rate)
    where = "" if args.cpu is None else f" on cpu {args.cpu}"
    _progress(f"rt: {built.name} / {args.controller}: {args.seconds:g} s at {args.rate} Hz in real time, "
              f"policy {args.policy}, pacer {pacer}{where} ...")
    interrupted = False
    try:
        report = realtime.run(sim, args.rate, args.seconds, args.policy, privileges=not args.no_privileges,
                              pacer=pacer, cpu=args.cpu)
    except realtime.Interrupted as exc:
        report, interrupted = exc.report, True
    for warning in report["warnings"]:
        _progress(f"warning: {warning}")
    if args.json:
        sys.stdout.write(realtime.dumps(report) + "\n")
    else:
        sys.stdout.write(realtime.format_report(report))
    if interrupted:
        _progress(f"interrupted: stopped after {report['ticks_scheduled']} of {report['ticks_planned']} "
                  "planned ticks; the report covers the ticks that ran")
        return 130
    return 0


def _print_version() -> int:
    print(f"{PROG} {_ddwmr.__version__}")
    return 0


def _dispatch(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        return _print_version()
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    return int(args.func(args))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `ddwmr` script; returns the exit status."""
    try:
        with interrupts.watched():
            status = _dispatch(argv)
            interrupts.check()
            return status
    except SystemExit as exc:  # argparse: --help (0) and usage errors (2, already printed)
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except (sf.ScenarioFileError, UsageError, ex.SamplingError, ConfigError, OutputError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; no partial output was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except ImportError as exc:
        if exc.name not in ("ddwmr._ddwmr", "ddwmr"):
            raise
        print(f"{PROG}: error: the compiled module ddwmr._ddwmr is not available "
              "(build and install the package, e.g. `maturin develop --release`)", file=sys.stderr)
        return EXIT_NO_MODULE
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}")


if __name__ == "__main__":
    raise SystemExit(main())
