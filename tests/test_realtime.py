"""ddwmr.realtime and `ddwmr rt`: short real-time runs (0.2 s at 1 kHz), every pacer, pinning,
and Ctrl-C sent to real subprocesses.

Only structure and count consistency are checked, never a timing value: on a shared machine
without a real-time kernel, how late a wake-up is (and so how many ticks are skipped or
overrun) is the scheduler's business.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import typing
from pathlib import Path

import ddwmr
import ddwmr._ddwmr as compiled
import numpy as np
import pytest
from children import default_sigint
from ddwmr import realtime

RATE = 1000
SECONDS = 0.2
PLANNED = round(RATE * SECONDS)
TIMING_KEYS = {"count", "min_ns", "mean_ns", "p50_ns", "p99_ns", "p999_ns", "max_ns", "underflow", "overflow",
               "bin_width_ns", "counts", "edges_ns"}
TOP_KEYS = {"rate_hz", "period_ns", "seconds", "policy", "catch_up_max", "pacer", "margin", "cpu", "isolated",
            "nohz_full", "ticks_planned", "ticks_scheduled", "ticks_run", "ticks_on_time", "ticks_skipped",
            "overruns", "late_wakes", "caught_up", "max_backlog", "faults", "faulted", "fault_tick", "interrupted",
            "elapsed_s", "achieved_rate_hz", "latency", "compute", "privileges", "warnings", "loop"}
MARGIN_KEYS = {"final_ns", "initial_ns", "low_ns", "peak_ns", "min_ns", "max_ns", "guard_ns", "sleeps", "spin_only",
               "late_sleeps", "raises", "lowers", "max_oversleep_ns", "warmup"}
WARMUP_KEYS = {"sleeps", "sleep_ns", "p50_ns", "p999_ns", "max_ns", "elapsed_s"}


def check_report(r: dict, planned: int = PLANNED) -> None:
    assert set(r) == TOP_KEYS
    assert r["ticks_planned"] == planned
    assert r["ticks_run"] + r["ticks_skipped"] == r["ticks_scheduled"]
    assert not (r["faulted"] and r["interrupted"])
    if r["faulted"]:
        assert r["policy"] == "fault" and r["faults"] == 1
        assert r["ticks_scheduled"] <= planned and 0 <= r["fault_tick"] < planned
        assert r["loop"]["safe_cause"] == "fault-policy"
    elif r["interrupted"]:
        assert r["ticks_scheduled"] < planned and r["faults"] == 0 and r["fault_tick"] is None
        assert r["loop"]["safe_cause"] is None
    else:
        assert r["ticks_scheduled"] == planned and r["faults"] == 0 and r["fault_tick"] is None
        assert r["loop"]["safe_cause"] is None
    assert 0 <= r["ticks_on_time"] <= r["ticks_run"]
    assert 0 <= r["overruns"] <= r["ticks_run"]
    assert 0 <= r["caught_up"] <= r["ticks_run"]
    assert 0 <= r["late_wakes"] <= r["ticks_scheduled"]
    assert (r["late_wakes"] == 0) == (r["max_backlog"] == 0)
    if r["policy"] != "catch-up":
        assert r["caught_up"] == 0
    assert r["period_ns"] == round(1e9 / r["rate_hz"])
    assert r["elapsed_s"] > 0 and r["achieved_rate_hz"] > 0 or r["ticks_run"] == 0
    for name in ("latency", "compute"):
        h = r[name]
        assert set(h) == TIMING_KEYS
        counts, edges = h["counts"], h["edges_ns"]
        assert isinstance(counts, np.ndarray) and isinstance(edges, np.ndarray)
        assert counts.ndim == 1 and counts.size >= 1000 and edges.shape == (counts.size + 1,)
        assert np.all(np.diff(edges.astype(np.int64)) == h["bin_width_ns"]) and edges[0] == 0
        assert h["count"] == r["ticks_run"]
        assert int(counts.sum()) + h["underflow"] + h["overflow"] == h["count"]
        if h["count"]:
            assert h["min_ns"] <= h["p50_ns"] <= h["p99_ns"] <= h["p999_ns"] <= h["max_ns"]
            assert h["min_ns"] <= h["mean_ns"] <= h["max_ns"]
        else:
            assert h["min_ns"] is h["p50_ns"] is h["p99_ns"] is h["p999_ns"] is h["max_ns"] is h["mean_ns"] is None
    lp = r["loop"]
    # One plant tick per tick run, plus the one over which the Fault policy's safe state is held.
    assert lp["sim_ticks"] == r["ticks_run"] + r["faults"]
    assert lp["sim_time_s"] == pytest.approx(lp["sim_ticks"] / r["rate_hz"])
    assert lp["controller_faults"] == 0 and lp["watchdog_trips"] == 0 and lp["held_ticks"] == 0
    assert isinstance(r["warnings"], list)
    assert all(isinstance(w, str) and w and "\n" not in w for w in r["warnings"])
    pv = r["privileges"]
    assert set(pv) == {"mlockall", "sched_fifo", "fifo_priority", "timer_slack", "rt_throttle_us", "fifo_budget"}
    budget = pv["fifo_budget"]
    # The budget is kept exactly when SCHED_FIFO was granted under RT throttling.
    assert (budget is not None) == (pv["sched_fifo"] == "granted" and pv["rt_throttle_us"] is not None)
    if budget is not None:
        assert set(budget) == {"window_ns", "budget_ns", "demotions", "normal_s", "switch_failures"}
        assert 0 < budget["budget_ns"] < budget["window_ns"] and budget["switch_failures"] == 0
        assert (budget["demotions"] == 0) == (budget["normal_s"] == 0)
    demoted = budget is not None and budget["demotions"] > 0
    assert any(w.startswith("RT throttling (kernel.sched_rt_runtime_us = ") for w in r["warnings"]) == demoted
    assert r["pacer"] in realtime.PACERS
    m = r["margin"]
    if r["pacer"] == "hybrid":
        assert set(m) == MARGIN_KEYS and set(m["warmup"]) == WARMUP_KEYS
        assert m["min_ns"] <= m["low_ns"] <= m["final_ns"] <= m["peak_ns"] <= m["max_ns"]
        assert m["low_ns"] <= m["initial_ns"] <= m["peak_ns"]
        w = m["warmup"]
        assert w["sleeps"] >= 1 and w["sleep_ns"] >= 1 and w["elapsed_s"] > 0
        assert w["p50_ns"] <= w["p999_ns"] <= w["max_ns"]
        # One wait per tick run (skipped slots are not waited for); one more if the last wake-up
        # found every remaining slot passed or faulted; the end of the last window if completed.
        waits, run = m["sleeps"] + m["spin_only"], r["ticks_run"]
        if r["interrupted"]:
            assert waits == run
        elif r["faulted"]:
            assert run <= waits <= run + 1
        else:
            assert run + 1 <= waits <= run + 2
        assert m["raises"] <= m["late_sleeps"] <= m["sleeps"]
    else:
        assert m is None
    if r["cpu"] is None:
        assert r["isolated"] is None and r["nohz_full"] is None
    else:
        assert isinstance(r["isolated"], bool) and r["nohz_full"] in (None, True, False)
        assert any("is not isolated" in w for w in r["warnings"]) == (not r["isolated"])


@pytest.mark.parametrize("policy", realtime.POLICIES)
def test_run_report_is_consistent(policy: str) -> None:
    sim = ddwmr.Simulation(rate_hz=RATE)
    r = realtime.run(sim, RATE, SECONDS, policy)
    check_report(r)
    assert r["policy"] == policy and r["rate_hz"] == RATE and r["seconds"] == SECONDS
    assert r["loop"]["controller"] == "switched"
    assert sim.tick == 0  # the simulation supplies the configuration; it is not advanced


def test_average_controller_and_load_steps() -> None:
    sim = ddwmr.Simulation("average", "load-steps", rate_hz=RATE)
    r = realtime.run(sim, RATE, SECONDS, "catch-up", catch_up_max=4)
    check_report(r)
    assert r["loop"]["controller"] == "average" and r["catch_up_max"] == 4


def test_without_privileges() -> None:
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, SECONDS, privileges=False)
    check_report(r)
    throttle = r["privileges"].pop("rt_throttle_us")
    assert r["privileges"] == {"mlockall": "not requested", "sched_fifo": "not requested", "fifo_priority": 0,
                               "timer_slack": "not requested", "fifo_budget": None}
    assert throttle is None or (isinstance(throttle, tuple) and 0 <= throttle[0] < throttle[1])
    assert r["warnings"] == []


def test_other_rate_and_bin_widths() -> None:
    # Built at the default 50 kHz, run at 2 kHz: the loop is rebuilt at 2 kHz.
    r = realtime.run(ddwmr.Simulation(), 2000, 0.1, latency_bin_ns=2000, compute_bin_ns=50)
    check_report(r, planned=200)
    assert (r["latency"]["bin_width_ns"], r["compute"]["bin_width_ns"]) == (2000, 50)
    assert r["latency"]["edges_ns"][-1] == 2000 * r["latency"]["counts"].size
    # Level rates keep their values in Hz, so they must divide the new rate.
    sim = ddwmr.Simulation(rate_hz=10_000, rates_hz=(1000, 5000, 10_000))
    check_report(realtime.run(sim, 20_000, 0.05), planned=1000)
    with pytest.raises(ddwmr.ConfigError, match="rates.medium_hz"):
        realtime.run(sim, 2000, 0.05)


@pytest.mark.parametrize("pacer", realtime.PACERS)
def test_every_pacer(pacer: str) -> None:
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, SECONDS, pacer=pacer)
    check_report(r)
    assert r["pacer"] == pacer
    assert (r["margin"] is not None) == (pacer == "hybrid")


def _rt_throttle() -> tuple[int, int] | None:
    try:
        runtime, period = (int(Path("/proc/sys/kernel", n).read_text()) for n in ("sched_rt_runtime_us",
                                                                                  "sched_rt_period_us"))
    except OSError:
        return None
    return (runtime, period) if 0 <= runtime < period else None


def test_spinning_under_rt_throttling_leaves_fifo_in_each_window() -> None:
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, 0.25, pacer="spin")
    check_report(r, planned=250)
    pv = r["privileges"]
    assert pv["rt_throttle_us"] == _rt_throttle()
    if pv["sched_fifo"] == "granted" and _rt_throttle():
        # Busy all the time for 2.5 windows of 100 ms: out of SCHED_FIFO in the first two.
        assert pv["fifo_budget"]["demotions"] == 2 and pv["fifo_budget"]["window_ns"] == 100_000_000
    else:
        assert pv["fifo_budget"] is None


def test_default_pacer_follows_the_rate() -> None:
    assert realtime.HYBRID_BELOW_PERIOD_NS == 500_000
    assert [realtime.default_pacer(hz) for hz in (1000, 2000, 2001, 10_000, 50_000)] == [
        "sleep", "sleep", "hybrid", "hybrid", "hybrid"]
    assert realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, 0.01)["pacer"] == "sleep"
    assert realtime.run(ddwmr.Simulation(rate_hz=20_000), 20_000, 0.01)["pacer"] == "hybrid"
    with pytest.raises(ddwmr.ConfigError, match="rate_hz"):
        realtime.default_pacer(0)


def test_names_have_one_source() -> None:
    # The tuples are the compiled module's; the Literal types and the CLI's choices follow them.
    assert realtime.POLICIES == compiled.RT_POLICIES == ("skip", "catch-up", "fault")
    assert realtime.PACERS == compiled.RT_PACERS == ("sleep", "spin", "hybrid")
    assert typing.get_args(realtime.Policy) == realtime.POLICIES
    assert typing.get_args(realtime.Pacer) == realtime.PACERS
    from ddwmr import cli

    rt = next(a for a in cli.build_parser()._subparsers._group_actions[0].choices.items() if a[0] == "rt")[1]
    choices = {a.dest: a.choices for a in rt._actions if a.choices}
    assert tuple(choices["policy"]) == realtime.POLICIES and tuple(choices["pacer"]) == realtime.PACERS
    assert not hasattr(cli, "RT_POLICIES")


def _allowed_cpus() -> list[int]:
    return sorted(os.sched_getaffinity(0))


def _sysfs_list(name: str) -> set[int] | None:
    try:
        text = Path("/sys/devices/system/cpu", name).read_text().strip()
    except OSError:
        return None
    cpus: set[int] = set()
    for item in filter(None, text.split(",")):
        lo, _, hi = item.partition("-")
        cpus.update(range(int(lo), int(hi or lo) + 1))
    return cpus


def test_pinned_to_a_cpu() -> None:
    cpu = _allowed_cpus()[-1]
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, SECONDS, pacer="spin", cpu=cpu)
    check_report(r)
    assert r["cpu"] == cpu
    # Isolation as the kernel lists it, read independently here.
    assert r["isolated"] == (cpu in (_sysfs_list("isolated") or set()))
    nohz = _sysfs_list("nohz_full")
    assert r["nohz_full"] == (None if nohz is None else cpu in nohz)
    assert os.sched_getaffinity(0) == set(_allowed_cpus())  # given back


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"cpu": 4096}, ddwmr.ConfigError, r"cpu = 4096: not a CPU this process may run on \(allowed: "),
        ({"cpu": -1}, ddwmr.ConfigError, "cpu = -1"),
        ({"cpu": True}, TypeError, "cpu must be an int or None, got bool"),
        ({"cpu": 1.0}, TypeError, "cpu must be an int or None, got float"),
        ({"pacer": "busy"}, ddwmr.ConfigError, "pacer = 'busy': must be one of sleep, spin, hybrid"),
        ({"pacer": 3}, TypeError, "pacer must be one of sleep, spin, hybrid or None, got int"),
        ({"seconds": realtime.MAX_SECONDS * 1.5}, ddwmr.ConfigError, "seconds = 129600"),
    ],
)
def test_invalid_pacing_arguments(kwargs: dict, error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, kwargs.pop("seconds", SECONDS), **kwargs)


def test_zero_seconds() -> None:
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, 0.0)
    assert (r["ticks_planned"], r["ticks_scheduled"], r["ticks_run"]) == (0, 0, 0)
    assert r["latency"]["p99_ns"] is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"policy": "sometimes"}, "policy = 'sometimes': must be one of skip, catch-up, fault"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": float("nan")}, "rate_hz"),
        ({"seconds": -1.0}, "seconds"),
        ({"seconds": float("inf")}, "seconds"),
        ({"catch_up_max": -1}, "catch_up_max"),
        ({"latency_bin_ns": 0}, "latency_bin_ns"),
        ({"compute_bin_ns": -5}, "compute_bin_ns"),
        ({"watchdog_s": 0.0}, "watchdog.timeout_s"),
    ],
)
def test_invalid_arguments(kwargs: dict, match: str) -> None:
    args = {"rate_hz": RATE, "seconds": SECONDS, **kwargs}
    with pytest.raises(ddwmr.ConfigError, match=match):
        realtime.run(ddwmr.Simulation(rate_hz=RATE), **args)


def test_not_a_simulation() -> None:
    with pytest.raises(TypeError, match="ddwmr.Simulation"):
        realtime.run(object(), RATE, SECONDS)  # type: ignore[arg-type]


def test_json_and_text() -> None:
    r = realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, SECONDS)
    j = json.loads(json.dumps(realtime.to_json(r)))
    assert len(j["latency"]["counts"]) == r["latency"]["counts"].size == len(j["compute"]["edges_ns"]) - 1
    assert j["ticks_run"] == r["ticks_run"]
    assert json.loads(realtime.dumps(r)) == j
    assert realtime.dumps(r).count("\n") < 100  # arrays on one line each
    text = realtime.format_report(r)
    assert text.endswith("\n") and "p99.9" in text and f"{PLANNED} planned" in text
    assert "pacer      sleep" in text


# ---- the command line -----------------------------------------------------------------------


def _env() -> dict[str, str]:
    package_parent = Path(compiled.__file__).resolve().parents[1]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(package_parent), env.get("PYTHONPATH")]))
    return env


def ddwmr_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ddwmr.cli", *args], capture_output=True, text=True,
                          env=_env(), timeout=120, check=False)


def _warnings_are_one_line_each(stderr: str) -> None:
    for line in stderr.splitlines():
        assert line.startswith("ddwmr: "), line


def _from_json(text: str) -> dict:
    r = json.loads(text)
    for name in ("latency", "compute"):
        r[name]["counts"] = np.array(r[name]["counts"])
        r[name]["edges_ns"] = np.array(r[name]["edges_ns"])
    return r


@pytest.mark.parametrize("policy", realtime.POLICIES)
def test_cli_json(policy: str) -> None:
    proc = ddwmr_cli("rt", "--rate", str(RATE), "--seconds", str(SECONDS), "--policy", policy, "--json")
    assert proc.returncode == 0, proc.stderr
    _warnings_are_one_line_each(proc.stderr)
    r = _from_json(proc.stdout)
    check_report(r)
    assert r["policy"] == policy


@pytest.mark.parametrize("pacer", realtime.PACERS)
def test_cli_pacer_and_cpu(pacer: str) -> None:
    cpu = _allowed_cpus()[0]
    proc = ddwmr_cli("rt", "--rate", str(RATE), "--seconds", str(SECONDS), "--pacer", pacer, "--cpu", str(cpu),
                     "--json")
    assert proc.returncode == 0, proc.stderr
    _warnings_are_one_line_each(proc.stderr)
    r = _from_json(proc.stdout)
    check_report(r)
    assert (r["pacer"], r["cpu"]) == (pacer, cpu)
    assert f"pacer {pacer} on cpu {cpu}" in proc.stderr
    # The isolation warning is printed exactly when the CPU is not isolated.
    assert ("is not isolated" in proc.stderr) == (not r["isolated"])


def test_cli_help_says_spin_takes_a_core() -> None:
    proc = ddwmr_cli("rt", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    assert "keeps one core at 100 %" in text and "at most 86400 s" in text and "exits 130" in text


def test_cli_text_average_unprivileged() -> None:
    proc = ddwmr_cli("rt", "--rate", str(RATE), "--seconds", str(SECONDS), "--controller", "average",
                     "--scenario", "supply-steps", "--no-privileges")
    assert proc.returncode == 0, proc.stderr
    assert "average controller" in proc.stdout and "SCHED_FIFO not requested" in proc.stdout
    assert "warning" not in proc.stderr


def test_cli_rejects_bad_arguments() -> None:
    for args in (["--policy", "never"], ["--rate", "0"], ["--seconds", "-2"], ["--seconds", "86401"],
                 ["--seconds", "1e300"], ["--pacer", "busy"], ["--cpu", "-1"], ["--cpu", "x"]):
        proc = ddwmr_cli("rt", *args)
        assert proc.returncode == 2
        assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("ddwmr: error:"), proc.stderr
    proc = ddwmr_cli("rt", "--seconds", "86401")
    assert "argument --seconds: expected at most 86400 s, got '86401'" in proc.stderr
    # A CPU the process may not use is found when the run starts: one error line after the
    # progress line.
    proc = ddwmr_cli("rt", "--cpu", "4096", "--seconds", "0.01")
    assert proc.returncode == 2
    assert proc.stderr.splitlines()[-1].startswith("ddwmr: error: cpu = 4096: not a CPU this process may run on")


# ---- Ctrl-C, sent to real processes --------------------------------------------------------

LONG_S = 60  # never reached: each run below is interrupted within seconds


def _interrupt(proc: subprocess.Popen[str], ready: str) -> tuple[str, str]:
    """Waits for the line `ready` on the process's stderr, lets the loop start, sends SIGINT."""
    assert proc.stderr is not None
    line = proc.stderr.readline()
    assert ready in line, line
    time.sleep(1.5)  # the loop starts within milliseconds of that line; this covers a busy machine
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    return out, line + err


def test_cli_ctrl_c_prints_the_report_and_exits_130() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "ddwmr.cli", "rt", "--rate", str(RATE), "--seconds", str(LONG_S),
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(),
                            preexec_fn=default_sigint)
    out, err = _interrupt(proc, "ddwmr: rt:")
    assert proc.returncode == 130, err
    r = _from_json(out)
    check_report(r, planned=RATE * LONG_S)
    assert r["interrupted"] and 0 < r["ticks_scheduled"] < RATE * LONG_S
    lines = err.splitlines()
    assert lines[-1] == (f"ddwmr: interrupted: stopped after {r['ticks_scheduled']} of {RATE * LONG_S} planned "
                         "ticks; the report covers the ticks that ran")
    _warnings_are_one_line_each(err)


def test_cli_ctrl_c_text_report() -> None:
    proc = subprocess.Popen([sys.executable, "-m", "ddwmr.cli", "rt", "--rate", str(RATE), "--seconds", str(LONG_S),
                             "--pacer", "hybrid"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env(), preexec_fn=default_sigint)
    out, err = _interrupt(proc, "ddwmr: rt:")
    assert proc.returncode == 130, err
    assert "policy skip: interrupted (Ctrl-C)" in out and "pacer      hybrid, margin" in out


_API_CHILD = """
import json, sys, threading
import ddwmr
from ddwmr import realtime
mode, long_s = sys.argv[1], float(sys.argv[2])
sim = ddwmr.Simulation(rate_hz=1000)
print("ready", file=sys.stderr, flush=True)
if mode == "main":
    try:
        realtime.run(sim, 1000, long_s)
    except realtime.Interrupted as exc:
        r = exc.report
        print(json.dumps({"keyboard": isinstance(exc, KeyboardInterrupt), "msg": str(exc),
                          "interrupted": r["interrupted"], "scheduled": r["ticks_scheduled"],
                          "run": r["ticks_run"], "skipped": r["ticks_skipped"], "sim_tick": sim.tick}))
elif mode == "thread":
    got = {}
    def work():
        try:
            realtime.run(sim, 1000, long_s)
        except realtime.Interrupted as exc:
            got["worker"] = exc.report["ticks_scheduled"]
    t = threading.Thread(target=work)
    t.start()
    try:
        t.join()
    except KeyboardInterrupt:
        got["main"] = "KeyboardInterrupt"
        t.join()
    print(json.dumps(got))
elif mode == "handler":
    import signal
    seen = []
    signal.signal(signal.SIGINT, lambda *a: seen.append(1))
    r = realtime.run(sim, 1000, 3.0)
    print(json.dumps({"interrupted": r["interrupted"], "scheduled": r["ticks_scheduled"], "seen": len(seen)}))
"""


def _api_child(mode: str) -> dict:
    proc = subprocess.Popen([sys.executable, "-c", _API_CHILD, mode, str(LONG_S)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(), preexec_fn=default_sigint)
    out, err = _interrupt(proc, "ready")
    assert proc.returncode == 0, err
    result: dict = json.loads(out)
    return result


def test_api_ctrl_c_raises_interrupted_with_the_report() -> None:
    r = _api_child("main")
    assert r["keyboard"] and r["interrupted"]
    assert 0 < r["scheduled"] < 1000 * LONG_S and r["run"] + r["skipped"] == r["scheduled"]
    assert r["msg"] == f"real-time run interrupted after {r['scheduled']} of {1000 * LONG_S} planned ticks"
    assert r["sim_tick"] == 0  # the Simulation object is untouched, as for a complete run


def test_api_ctrl_c_in_a_thread_reaches_the_main_thread_too() -> None:
    r = _api_child("thread")
    assert r["main"] == "KeyboardInterrupt" and 0 < r["worker"] < 1000 * LONG_S


def test_api_own_sigint_handler_is_left_alone() -> None:
    # With a handler of the program's own, the run is not stopped; the handler runs after it.
    r = _api_child("handler")
    assert r == {"interrupted": False, "scheduled": 3000, "seen": 1}


@pytest.mark.parametrize(
    ("kwargs", "param", "reason", "value", "allowed"),
    [
        ({"pacer": "busy"}, "pacer", "unknown_name", "busy", realtime.PACERS),
        ({"policy": "never"}, "policy", "unknown_name", "never", realtime.POLICIES),
        ({"cpu": -3}, "cpu", "negative", -3.0, None),
        ({"catch_up_max": -1}, "catch_up_max", "negative", -1.0, None),
        ({"latency_bin_ns": 0}, "latency_bin_ns", "not_positive", 0.0, None),
        ({"cpu": 4096}, "cpu", "out_of_range", 4096.0, None),
    ],
)
def test_invalid_arguments_are_errors_as_data(
    kwargs: dict, param: str, reason: str, value: object, allowed: object
) -> None:
    """The real-time entry point's errors carry the core's reason as data, like every other."""
    with pytest.raises(ddwmr.ConfigError) as info:
        realtime.run(ddwmr.Simulation(rate_hz=RATE), RATE, SECONDS, **kwargs)
    e = info.value
    assert (e.param, e.reason, e.value, e.allowed) == (param, reason, value, allowed)
