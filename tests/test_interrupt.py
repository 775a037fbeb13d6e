"""Ctrl-C stops long Simulation.run / iter_run / Plant.run calls between two ticks.

The GIL is re-taken about every 20 ms of work to run Python's signal handlers; a
KeyboardInterrupt ends the call there, the object having stepped whole ticks only. Each case
runs in a child process that sends itself SIGINT (a signal in the test runner itself would
disturb pytest)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

from children import default_sigint

PRELUDE = """
import os, signal, threading, time
import numpy as np, ddwmr

def interrupt_after(seconds):
    threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT)).start()
"""


def in_child(body: str) -> str:
    code = PRELUDE + textwrap.dedent(body)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False,
                          preexec_fn=default_sigint)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_simulation_run_stops_at_a_tick_boundary() -> None:
    out = in_child("""
    sim = ddwmr.Simulation("average", "load-steps", rate_hz=50_000)
    interrupt_after(0.5)
    started = time.monotonic()
    try:
        sim.run(steps=10**10, decimate=10**10, signals=["t"])  # ~10 minutes of work
        print("not interrupted")
    except KeyboardInterrupt:
        print("interrupted after", round(time.monotonic() - started, 1) < 5.0)
    k = sim.tick
    # The object is where a run of k ticks leaves it: the same next record and metrics.
    ref = ddwmr.Simulation("average", "load-steps", rate_hz=50_000)
    ref.run(steps=k, decimate=k, signals=["t"])
    a, b = sim.step(), ref.step()
    print("tick", k > 0, a.tick == b.tick == k)
    print("same", a.as_dict() == b.as_dict(), sim.metrics() == ref.metrics())
    """)
    assert out.split("\n")[:3] == ["interrupted after True", "tick True True", "same True True"], out


def test_iter_run_stops_inside_a_chunk_and_can_go_on() -> None:
    out = in_child("""
    sim = ddwmr.Simulation(rate_hz=50_000)
    chunks = sim.iter_run(steps=10**10, chunk_steps=10**9, signals=["t"], decimate=10**9)
    interrupt_after(0.5)
    try:
        next(chunks)
    except KeyboardInterrupt:
        print("interrupted", 0 < sim.tick < 10**9, chunks.remaining == 10**10 - sim.tick)
    """)
    assert out.strip() == "interrupted True True", out


def test_plant_run_stops_and_keeps_its_ticks() -> None:
    out = in_child("""
    plant = ddwmr.Plant(rate_hz=50_000)
    u = np.broadcast_to(np.array([[1.0, 0.5]]), (6_000_000, 2))
    signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt))
    signal.setitimer(signal.ITIMER_REAL, 0.02)
    try:
        plant.run(u)
        print("not interrupted")
    except KeyboardInterrupt:
        k = plant.tick
        ref = ddwmr.Plant(rate_hz=50_000)
        ref.run(u[:k])
        print("interrupted", 0 < k < 6_000_000, plant.state() == ref.state())
    """)
    assert out.strip() == "interrupted True True", out
