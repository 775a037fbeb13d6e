"""Runs that cannot fit in memory raise MemoryError, never abort or meet the OOM killer.

Each case runs in a child process under an address-space limit (RLIMIT_AS, 6 GiB), so nothing
here can hurt the machine: the child's allocations fail where the limit says, whatever memory
the machine has."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

LIMIT = 6 << 30


def in_child(body: str) -> subprocess.CompletedProcess[str]:
    code = "import resource\n" f"resource.setrlimit(resource.RLIMIT_AS, ({LIMIT}, {LIMIT}))\n" + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False)


def expect(body: str, *lines: str) -> None:
    proc = in_child(body)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-2000:])  # SIGABRT would be -6
    for line in lines:
        assert line in proc.stdout, (proc.stdout, proc.stderr[-2000:])


@pytest.mark.parametrize(
    "make_u",
    [
        "np.zeros((100_000_000, 2))",  # the reproducer: 1.6 GB of input, 11 GB of trace
        "np.broadcast_to(np.zeros((1, 2)), (100_000_000, 2))",  # zero-stride: no input memory at all
    ],
)
def test_plant_run_beyond_memory_is_a_memory_error(make_u: str) -> None:
    expect(
        f"""
        import numpy as np, ddwmr
        plant = ddwmr.Plant()
        u = {make_u}
        try:
            plant.run(u)
        except MemoryError as e:
            print("MemoryError", "does not fit" in str(e), plant.tick)
        """,
        "MemoryError True 0",
    )


def test_plant_run_reads_a_broadcast_input_in_place() -> None:
    # Plant.run reads the array through its view, whatever the strides (a zero-stride
    # broadcast is not copied into rows first): the same results as from a contiguous array.
    expect(
        """
        import numpy as np, ddwmr
        n = 200_000
        row = np.array([[1.0, 0.5]])
        a = ddwmr.Plant(rate_hz=20_000).run(np.broadcast_to(row, (n, 2)))
        b = ddwmr.Plant(rate_hz=20_000).run(np.repeat(row, n, axis=0))
        print("same", all(np.array_equal(a[k], b[k]) for k in a), len(a["t"]))
        """,
        f"same True {200_001}",
    )


def test_simulation_run_checks_the_whole_trace_up_front() -> None:
    # 5400 s at 50 kHz: 270 million ticks x 37 signals, 80 GB; every column alone (2.2 GB)
    # would be granted. One reservation of the total is refused before anything is stepped.
    expect(
        """
        import ddwmr
        sim = ddwmr.Simulation(rate_hz=50_000)
        try:
            sim.run(seconds=5400)
        except MemoryError as e:
            print("MemoryError", str(e).split(" does not fit")[0], sim.tick)
        """,
        "MemoryError a trace of 270000000 samples x 37 signals (79.920 GB) 0",
    )


def test_the_same_hour_fits_with_few_signals_or_as_a_stream() -> None:
    expect(
        """
        import ddwmr
        sim = ddwmr.Simulation(rate_hz=10_000)
        t = sim.run(seconds=60, signals=["t", "x"])          # 600k ticks x 2 columns
        print("kept", sorted(t), len(t["t"]))
        chunks = sim.iter_run(steps=30_000_000, chunk_steps=1_000_000, signals=["u_r"])
        first = next(chunks)
        print("streamed", len(first["u_r"]), chunks.remaining)
        """,
        "kept ['t', 'x'] 600000",
        "streamed 1000000 29000000",
    )
