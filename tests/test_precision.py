"""The single-precision controller from Python: ``Simulation(..., precision="f32")``, a scenario
file's ``precision = "f32"``, ``ddwmr reproduce --precision f32`` and the report's f32 column.

The wheel's f32 record stream is checked against the golden file's ``runs_f32`` (its
``simulation_hash``: the same table the host, the C API and the Cortex-M4F/M33 firmware check).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import ddwmr
import ddwmr._ddwmr as compiled
import pytest
from ddwmr import cli
from ddwmr import scenario_file as sf
from ddwmr.report import F32_WIDEN, f32_inside, f32_statement, write_report_md

GOLDEN = Path(__file__).resolve().parent / "golden" / "record_hashes.json"
RUNS_F32 = [r for r in json.loads(GOLDEN.read_text())["runs_f32"] if r["ticks"] == 100_000]


def test_precision_is_chosen_at_construction() -> None:
    assert compiled.PRECISIONS == ("f64", "f32")
    assert ddwmr.Simulation().precision == "f64"
    sim = ddwmr.Simulation("average", "load-steps", precision="f32")
    assert sim.precision == "f32"
    assert "precision='f32'" in repr(sim)


@pytest.mark.parametrize("run", RUNS_F32, ids=lambda r: f"{r['scenario']}-{r['controller']}")
def test_wheel_f32_matches_the_golden_hash(run: dict[str, object]) -> None:
    sim = ddwmr.Simulation(str(run["controller"]), str(run["scenario"]), precision="f32")
    got = compiled.record_hash(sim, int(run["ticks"]))  # type: ignore[call-overload]
    assert f"{got:016x}" == run["simulation_hash"]


def test_f32_differs_from_f64_but_tracks_as_well() -> None:
    """Not the f64 loop under another name: other bits, the same tracking to within a few %."""
    a, b = ddwmr.Simulation(precision="f64"), ddwmr.Simulation(precision="f32")
    assert compiled.record_hash(a, 150_000) != compiled.record_hash(b, 150_000)
    ma, mb = a.metrics(), b.metrics()
    assert mb["samples"] == ma["samples"] > 0
    assert math.isclose(mb["pos_err_rms"], ma["pos_err_rms"], rel_tol=0.5)
    assert b.fault_count == 0


@pytest.mark.parametrize("bad", ["f16", "F32", "double", ""])
def test_unknown_precision_names_the_parameter_and_value(bad: str) -> None:
    with pytest.raises(ddwmr.ConfigError) as info:
        ddwmr.Simulation(precision=bad)  # type: ignore[arg-type]
    assert (info.value.param, info.value.value) == ("precision", bad)
    assert "f64, f32" in str(info.value)


def test_non_string_precision_is_a_type_error_naming_it() -> None:
    with pytest.raises(TypeError, match="precision"):
        ddwmr.Simulation(precision=32)  # type: ignore[arg-type]


def test_reset_keeps_the_precision() -> None:
    sim = ddwmr.Simulation(precision="f32")
    first = compiled.record_hash(sim, 2_000)
    sim.reset()
    assert sim.precision == "f32" and compiled.record_hash(sim, 2_000) == first


def test_scenario_file_precision(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('precision = "f32"\n[trajectory]\npreset = "paper"\n')
    built = sf.build(sf.load(path))
    assert built.options["precision"] == "f32"
    assert sf.make_simulation(built, "switched").precision == "f32"
    path.write_text('[trajectory]\npreset = "paper"\n')
    assert sf.make_simulation(sf.build(sf.load(path)), "switched").precision == "f64"


@pytest.mark.parametrize("value", ['"f16"', "32"])
def test_scenario_file_bad_precision_names_the_key(tmp_path: Path, value: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(f'precision = {value}\n[trajectory]\npreset = "paper"\n')
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.load(path)
    assert info.value.key == "precision"
    assert "f64" in str(info.value) and "f32" in str(info.value)


# --------------------------------------------------------------------------- the report's rule


def _run(lo: float, hi: float, value: float, faulted: bool = False) -> dict[str, object]:
    ensemble = {"pos_err_rms": {"median": 0.5 * (lo + hi), "min": lo, "max": hi}}
    return {
        "scenario": "nominal",
        "controller": "switched",
        "metrics": {"pos_err_rms": lo},
        "ensemble": ensemble,
        "faults": [],
        "f32": {"metrics": {"pos_err_rms": value}, "faults": [{"member": 0, "tick": 5, "t": 1e-4}] if faulted else []},
    }


def test_f32_inside_the_widened_range() -> None:
    # [1, 2] widened by 10 % of each end: [0.9, 2.2].
    assert F32_WIDEN == 0.10
    assert f32_inside(_run(1.0, 2.0, 0.9))["pos_err_rms"] is True
    assert f32_inside(_run(1.0, 2.0, 2.2))["pos_err_rms"] is True
    assert f32_inside(_run(1.0, 2.0, 0.89))["pos_err_rms"] is False
    assert f32_inside(_run(1.0, 2.0, 2.21))["pos_err_rms"] is False
    assert f32_inside(_run(1.0, 2.0, 1.5, faulted=True))["pos_err_rms"] is False
    assert f32_inside(_run(1.0, 2.0, math.nan))["pos_err_rms"] is None
    assert f32_inside({"metrics": {}}) == {}


def test_f32_statement_and_column(tmp_path: Path) -> None:
    ok, out = _run(1.0, 2.0, 1.5), _run(1.0, 2.0, 3.0)
    assert "every metric of the f32 controller lay inside" in f32_statement("nominal", {"switched": ok})
    said = f32_statement("nominal", {"switched": out})
    assert "switched controller's f32 position error RMS fell outside" in said
    report = tmp_path / "report.md"
    write_report_md(report, [out], {"ensemble_size": 2})
    text = report.read_text()
    assert "| metric | unit | switched | switched f32 | better |" in text
    assert "3.0e0 (**outside**)" in text


def test_reproduce_precision_f32_adds_the_column(tmp_path: Path) -> None:
    out = tmp_path / "rep"
    args = ["reproduce", "--ensemble", "2", "--seconds", "2.5", "--rate", "10000", "--precision", "f32"]
    assert cli.main([*args, "--out", str(out)]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    for run in doc["runs"]:
        block = run["f32"]
        assert block["faults"] == [] and block["metrics"]["samples"] > 0
        assert set(block["inside_widened_f64_range"]) == {m for m in run["ensemble"]}
    report = (out / "report.md").read_text()
    assert "| metric | unit | switched | average | switched f32 | average f32 | better |" in report
    assert "Single precision: the f32 columns" in report


def test_reproduce_rejects_an_unknown_precision(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["reproduce", "--precision", "f16"]) == 2
    assert "--precision: invalid choice: 'f16'" in capsys.readouterr().err


def test_realtime_runs_the_loop_in_the_simulation_s_precision() -> None:
    from ddwmr import realtime

    for precision in ("f64", "f32"):
        sim = ddwmr.Simulation(rate_hz=10_000, precision=precision)  # type: ignore[arg-type]
        r = realtime.run(sim, rate_hz=10_000, seconds=0.05, privileges=False, pacer="sleep")
        lp = r["loop"]
        assert lp["precision"] == precision
        assert lp["sim_ticks"] == r["ticks_run"] + r["faults"] > 0
        assert lp["controller_faults"] == 0 and lp["safe_cause"] is None
