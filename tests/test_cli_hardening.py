"""The command line under hostile or unlucky input, each in a subprocess as a user runs it:
faults are visible (warning, no ranking, exit 3, in the trace and the reports), every bad input
is one `ddwmr: error:` line with exit 2, names cannot inject terminal control sequences,
outputs are whole or absent, and Ctrl-C stops a run."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import ddwmr
import ddwmr._ddwmr as compiled
import numpy as np
import pytest
from children import default_sigint
from ddwmr import report

ROOT = Path(__file__).resolve().parents[1]
PAPER = '[trajectory]\npreset = "paper"\n'
# A reference speed that ramps to 1e300 m/s over [1, 2] s: the loop overflows and latches the
# safe state at tick 10002 at 10 kHz (t = 1.0002 s), whatever the controller.
FAULTING = (
    'name = "runaway"\ncontroller = "both"\nrate_hz = 10000\nseconds = 1.5\n'
    "[trajectory]\nsegments = [[0.0, 1.0, 0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 0.0, 1e300, 0.0, 0.0]]\n"
)


def _env() -> dict[str, str]:
    package_parent = Path(compiled.__file__).resolve().parents[1]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(package_parent), env.get("PYTHONPATH")]))
    env["MPLBACKEND"] = "Agg"
    return env


def ddwmr_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ddwmr.cli", *args], capture_output=True, text=True,
                          env=_env(), cwd=cwd, timeout=timeout, check=False)


def one_error_line(proc: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ddwmr: error: "), proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def write(tmp_path: Path, text: str, name: str = "x.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---- item 3: faults are visible --------------------------------------------------------


def test_a_faulted_run_warns_is_not_ranked_and_exits_3(tmp_path: Path) -> None:
    trace = tmp_path / "trace.npz"
    proc = ddwmr_cli("run", str(write(tmp_path, FAULTING)), "--out", str(trace))
    assert proc.returncode == 3, proc.stderr
    for controller in ("switched", "average"):
        warning = (f"ddwmr: warning: [{1 if controller == 'switched' else 2}/2] runaway / {controller}: "
                   "the safe state latched at t = 1.0002 s (tick 10002)")
        assert warning in proc.stderr, proc.stderr
        assert f"FAULT {controller}: the safe state latched at t = 1.0002 s (tick 10002); not ranked" in proc.stdout
    row = next(line for line in proc.stdout.splitlines() if "position error RMS" in line)
    assert row.split()[-1] == "faulted"
    assert "agrees" not in proc.stdout  # no verdict from faulted runs
    with np.load(trace) as data:
        fault = data["switched.fault"]
        assert fault.dtype == np.float64 and len(fault) == 15_000
        assert not fault[:10_002].any() and fault[10_002:].all()
        assert "switched.saturation" in data.files


def test_a_healthy_run_exits_0_with_fault_and_saturation_columns(tmp_path: Path) -> None:
    csv = tmp_path / "t.csv"
    proc = ddwmr_cli("run", "load-steps", "--seconds", "0.2", "--rate", "10000", "--out", str(csv))
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr
    header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert {"fault", "saturation"} <= set(header)


def test_reports_and_metrics_json_show_faults(tmp_path: Path) -> None:
    metrics = {k: 0.01 for k in ("pos_err_rms", "pos_err_max", "pos_err_end", "heading_err_max")} | {"samples": 5}
    fault = [{"member": 0, "tick": 150_000, "t": 3.0}]
    runs = [
        {"scenario": "nominal", "controller": "switched", "metrics": metrics, "faults": fault},
        {"scenario": "nominal", "controller": "average", "metrics": metrics, "faults": []},
    ]
    meta = {"rate_hz": 50_000, "plant": "coupled", "seconds": 16.8}
    report.write_metrics_json(tmp_path / "metrics.json", runs, meta)
    doc = json.loads((tmp_path / "metrics.json").read_text(encoding="utf-8"))
    assert [r["faults"] for r in doc["runs"]] == [fault, []]
    report.write_report_md(tmp_path / "report.md", runs, meta)
    text = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "**Faults**: nominal / switched: the safe state latched at t = 3 s (tick 150000)" in text
    assert "nothing is ranked" in text
    assert "| position error RMS | m | 0.01 | 0.01 | faulted |" in text
    assert report.paper_verdict(runs).compared == 0  # a faulted scenario is not counted


def test_an_empty_metrics_window_is_nan_not_perfect() -> None:
    sim = ddwmr.Simulation(rate_hz=10_000)
    sim.run(seconds=1.0, signals=["t"])
    m = sim.metrics()
    assert m["samples"] == 0
    assert all(math.isnan(v) for k, v in m.items() if k not in ("samples", "pos_err_end"))
    assert math.isfinite(m["pos_err_end"])  # the last step's error, not windowed
    sim.run(seconds=1.5, signals=["t"])
    assert sim.metrics()["samples"] > 0 and all(math.isfinite(v) for v in sim.metrics().values())


def test_exit_codes_are_documented() -> None:
    proc = ddwmr_cli("--help")
    help_text = " ".join(proc.stdout.split())
    assert "exit status: 0 success; 1 the compiled module is missing; 2 a user error" in help_text
    assert "3 a run faulted" in help_text and "130 interrupted" in help_text
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "## Exit status" in readme
    for line in ("| 0 |", "| 1 |", "| 2 |", "| 3 |", "| 130 |"):
        assert line in readme, line


# ---- item 7: every bad input is one error line -------------------------------------------


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["run", "nominal", "--seconds", "1e300"], "is 5e+304 steps, more than the 9007199254740992"),
        (["run", "nominal", "--seconds", "1e305"], "is inf steps"),
        (["run", "nominal", "--seconds", "1e12", "--rate", "20000"], "more than the 9007199254740992"),
    ],
)
def test_absurd_lengths_are_one_error_line(args: list[str], fragment: str) -> None:
    one_error_line(ddwmr_cli(*args), fragment)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("rate_hz = 1e300\n" + PAPER, "steps, more than the"),
        ("[trajectory]\nsegments = [[0.0, 1e300, 0.0, 0.3, 0.0, 0.0]]\n", "steps, more than the"),
        ("x = " + "[" * 1000 + "1" + "]" * 1000 + "\n" + PAPER, "nested deeper than 16 levels"),
        ("x = " + "[" * 20 + "1" + "]" * 20 + "\n" + PAPER, "nested deeper than 16 levels"),
        ("# " + "x" * (2 << 20) + "\n" + PAPER, "larger than 1024 KiB"),
    ],
)
def test_hostile_files_are_one_error_line(tmp_path: Path, text: str, fragment: str) -> None:
    one_error_line(ddwmr_cli("run", str(write(tmp_path, text))), fragment)


def test_only_regular_files_are_read(tmp_path: Path) -> None:
    zero = tmp_path / "zero.toml"
    zero.symlink_to("/dev/zero")
    one_error_line(ddwmr_cli("run", str(zero), timeout=60), "not a regular file")
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    one_error_line(ddwmr_cli("run", str(fifo), timeout=60), "not a regular file")  # and no hang
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    one_error_line(ddwmr_cli("run", str(folder), timeout=60))


# ---- item 10: names are printed escaped --------------------------------------------------


def test_control_characters_in_names_are_escaped(tmp_path: Path) -> None:
    text = 'name = "evil\\u001b[2J\\nnext\\u202eline"\nseconds = 0.05\nrate_hz = 10000\n' + PAPER
    path = write(tmp_path, text)
    proc = ddwmr_cli("run", str(path), "--controller", "both")
    assert proc.returncode == 0, proc.stderr
    shown = "evil\\x1b[2J\\x0anext\\u202eline"
    assert shown in proc.stdout and shown in proc.stderr
    for out in (proc.stdout, proc.stderr):
        assert "\x1b" not in out and "\u202e" not in out
    assert not any(line.startswith("next") for line in (proc.stdout + proc.stderr).splitlines())
    # ... and in an error line about a key the file made up.
    bad = write(tmp_path, '"k\\u001b[31m" = 1\n' + PAPER, "bad.toml")
    line = one_error_line(ddwmr_cli("run", str(bad)))
    assert "k\\x1b[31m" in line and "\x1b" not in line


# ---- item 11: outputs are checked first and written whole ---------------------------------


def test_output_paths_are_checked_before_simulating(tmp_path: Path) -> None:
    for flag, path in (("--out", tmp_path / "missing" / "t.npz"), ("--plot", tmp_path / "missing" / "f.png")):
        proc = ddwmr_cli("run", "nominal", "--seconds", "0.1", flag, str(path))
        one_error_line(proc, str(path), "does not exist")
    folder = tmp_path / "taken.png"
    folder.mkdir()
    one_error_line(ddwmr_cli("run", "nominal", "--plot", str(folder)), "is a folder")


def test_reproduce_does_not_overwrite_without_force(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    out.mkdir()
    (out / "metrics.json").write_text("earlier", encoding="utf-8")
    args = ["reproduce", "--ensemble", "1", "--seconds", "0.05", "--rate", "10000", "--out", str(out)]
    one_error_line(ddwmr_cli(*args), "already holds a reproduction (metrics.json)", "--force")
    assert (out / "metrics.json").read_text(encoding="utf-8") == "earlier"
    proc = ddwmr_cli(*args, "--force")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "metrics.json").read_text(encoding="utf-8"))["runs"]
    assert sorted(p.name for p in out.iterdir()) == sorted(["metrics.json", "report.md", "nominal.png",
                                                             "load-steps.png", "supply-steps.png"])


def test_an_interrupted_reproduce_leaves_no_partial_outputs(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    proc = subprocess.Popen(
        [sys.executable, "-m", "ddwmr.cli", "reproduce", "--ensemble", "1", "--rate", "20000", "--out", str(out)],
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=_env(), preexec_fn=default_sigint,
    )
    assert proc.stderr is not None
    for line in proc.stderr:  # the first figure is written (to its temporary name) by now
        if "wrote" in line:
            break
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    assert proc.wait(timeout=120) == 130, rest
    assert "interrupted; no partial output was written" in rest
    assert list(out.iterdir()) == []  # no figure, no report, no temporary file


# ---- item 6 and 2: Ctrl-C stops a long run, whose chunks are bounded --------------------


def test_ctrl_c_stops_a_long_run_with_bounded_memory() -> None:
    # 1e8 s at 20 kHz: 2e12 steps. Under a 3 GB address-space limit (the CLI once reserved about
    # 20 GB per chunk for this) it must run, and stop at Ctrl-C.
    limit = 3 << 30
    code = (
        "import resource, sys\n"
        f"resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))\n"
        "from ddwmr.cli import main\n"
        "sys.exit(main(['run', 'nominal', '--rate', '20000', '--seconds', '1e8']))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, env=_env(), preexec_fn=default_sigint)
    assert proc.stderr is not None
    first = proc.stderr.readline()
    assert "2000000000000 steps" in first, first
    time.sleep(3.0)
    assert proc.poll() is None, proc.stderr.read()  # still running: no MemoryError, no abort
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    assert proc.wait(timeout=60) == 130, rest
    assert time.monotonic() - sent < 30
    assert "interrupted" in rest and "Traceback" not in rest


def test_reproduce_with_a_faulted_member_reports_it_and_exits_3(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # The built-in scenarios never fault; pretend the switched runs' member k = 1 does (the
    # fault is read from the simulation after each run, so this is the one place to fake it).
    from ddwmr import cli
    from ddwmr import experiment as ex

    real_outcome = ex.run_outcome

    def outcome(sim: ddwmr.Simulation, steps: int, started: float | None = None) -> ex.Outcome:
        o = real_outcome(sim, steps, started)
        if sim.controller != "switched":
            return o
        return dataclasses.replace(o, fault_count=1, fault=ex.Fault(7, 7 * sim.dt))

    monkeypatch.setattr(ex, "run_outcome", outcome)
    out = tmp_path / "rep"
    status = cli.main(["reproduce", "--ensemble", "2", "--seconds", "0.05", "--rate", "10000", "--out", str(out)])
    captured = capsys.readouterr()
    assert status == 3
    assert "ddwmr: warning: [1/6] nominal / switched: the safe state latched at t = 0.0007 s (tick 7) in run k = 1" \
        in captured.err
    doc = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    faulted = {(r["scenario"], r["controller"]): r["faults"] for r in doc["runs"]}
    assert faulted[("nominal", "switched")] == [{"member": 1, "tick": 7, "t": 0.0007}]
    assert faulted[("nominal", "average")] == []
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "**Faults**" in text and "in run k = 1" in text
    assert "could not be checked" in text  # every scenario has a faulted controller: no verdict


def test_a_ctrl_c_whose_exception_is_swallowed_still_stops_the_outputs(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A KeyboardInterrupt raised inside a compiled call's argument conversion is reported as
    # "Exception ignored" and lost (seen once in `reproduce`, at the TraceDecimator of a run):
    # the staged outputs must still not be committed, and the command exits 130.
    from ddwmr import files, interrupts

    target = tmp_path / "out.txt"
    with pytest.raises(KeyboardInterrupt), interrupts.watched():
        with files.Staging() as stage:
            stage.path(target).write_text("partial", encoding="utf-8")
            try:
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                pass  # swallowed, as the compiled call did
    assert list(tmp_path.iterdir()) == []
    # Outside the block the note is gone; with the program's own handler nothing is noted.
    interrupts.check()
    seen: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda *_: seen.append(1))
    try:
        with interrupts.watched():
            signal.raise_signal(signal.SIGINT)
            interrupts.check()
        assert seen == [1]
    finally:
        signal.signal(signal.SIGINT, previous)
    # The command line: a swallowed Ctrl-C during a run ends it with 130 and no outputs.
    out = tmp_path / "rep"

    def swallowing(*args: object, **kwargs: object) -> object:
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass
        return real(*args, **kwargs)

    from ddwmr import cli
    from ddwmr import experiment as ex

    real = ex._ddwmr.TraceDecimator
    monkeypatch.setattr(ex._ddwmr, "TraceDecimator", swallowing)
    status = cli.main(["reproduce", "--ensemble", "1", "--seconds", "0.05", "--rate", "10000", "--out", str(out)])
    assert status == 130
    assert list(out.iterdir()) == []
