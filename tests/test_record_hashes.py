"""The installed wheel against the golden record hashes (tests/golden/record_hashes.json).

The hash is the core's ``RecordHash`` of every field of every tick of the paper's six runs; the
same file is checked on the host (crates/ddwmr-core/tests/golden.rs), through the C API and on
the Cortex-M4F, M7 and M33 firmware under QEMU (scripts/firmware.sh). Equal hashes mean the
wheel computes the same bits as all of them.
"""

from __future__ import annotations

import json
from pathlib import Path

import ddwmr
import ddwmr._ddwmr as compiled
import pytest

GOLDEN = Path(__file__).resolve().parent / "golden" / "record_hashes.json"
RUNS = json.loads(GOLDEN.read_text())["runs"]


def test_golden_file_covers_the_six_paper_runs() -> None:
    keys = {(r["scenario"], r["controller"]) for r in RUNS}
    assert keys == {(s, c) for s in ("nominal", "load-steps", "supply-steps") for c in ("switched", "average")}
    assert {r["ticks"] for r in RUNS} == {100_000, 175_000, 840_000}


@pytest.mark.parametrize("run", RUNS, ids=lambda r: f"{r['scenario']}-{r['controller']}-{r['ticks']}")
def test_wheel_matches_the_golden_hash(run: dict[str, object]) -> None:
    sim = ddwmr.Simulation(str(run["controller"]), str(run["scenario"]), rate_hz=float(run["rate_hz"]))
    ticks = int(run["ticks"])  # type: ignore[call-overload]
    got = compiled.record_hash(sim, ticks)
    assert f"{got:016x}" == run["hash"]
    assert sim.tick == ticks


def test_record_hash_continues_where_the_simulation_is() -> None:
    """Hashing in two stretches differs from one stretch (the hash restarts) but both stretches
    advance the same simulation: 50 000 + 50 000 ticks end where 100 000 do."""
    a = ddwmr.Simulation("switched", "nominal")
    compiled.record_hash(a, 50_000)
    compiled.record_hash(a, 50_000)
    b = ddwmr.Simulation("switched", "nominal")
    compiled.record_hash(b, 100_000)
    assert a.tick == b.tick == 100_000
    assert a.step().x == b.step().x
    fresh = ddwmr.Simulation("switched", "nominal")
    assert compiled.record_hash(fresh, 0) == 0xCBF29CE484222325  # FNV-1a offset basis: no records
