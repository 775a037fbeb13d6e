"""The hardware-realism study: configurations, the comparison under them, its outputs and the
command line (`ddwmr reproduce --hardware`, `ddwmr ablation`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import ddwmr
import pytest
from ddwmr import ablation as ab
from ddwmr import cli
from ddwmr import experiment as ex
from ddwmr import scenario_file as sf

RATE = 10_000


def built(seconds: float = 2.2) -> list[sf.BuiltScenario]:
    return [sf.builtin(n, rate_hz=RATE, seconds=seconds) for n in sf.BUILTIN_SCENARIOS]


def test_hardware_presets_and_with_hardware() -> None:
    assert ex.hardware("ideal") == ex.Hardware("ideal", "ideal sensors and power stage")
    proto = ex.hardware("prototype")
    assert (proto.sensors, proto.power_stage) == (ddwmr.Sensors.prototype(), ddwmr.PowerStage.prototype())
    with pytest.raises(ValueError, match="unknown hardware"):
        ex.hardware("bench")
    b = sf.builtin("nominal", rate_hz=RATE)
    b = ex.with_hardware(b, ex.Hardware("x", "x", power_stage=ddwmr.PowerStage.prototype()))
    assert b.options == {"power_stage": ddwmr.PowerStage.prototype()}
    # A second configuration replaces the first; the ideal one removes both.
    b = ex.with_hardware(b, proto)
    assert b.options == {"sensors": proto.sensors, "power_stage": proto.power_stage}
    assert ex.with_hardware(b, ex.hardware("ideal")).options == {}


def test_ablation_configurations_are_the_prototype_values_one_at_a_time() -> None:
    rows = ex.ablation()
    names = [r.name for r in rows]
    assert len(set(names)) == len(names)
    assert names[0] == "ideal" and names[-1] == "prototype"
    by = {r.name: r for r in rows}
    s, p = ddwmr.Sensors.prototype(), ddwmr.PowerStage.prototype()
    assert by["prototype"] == ex.Hardware("prototype", by["prototype"].label, s, p)
    assert by["delay"].sensors == ddwmr.Sensors(actuation_delay=s.actuation_delay)
    assert by["ESR alone"].power_stage == ddwmr.PowerStage(ESR=p.ESR)
    assert by["diode (DCM)"].power_stage == ddwmr.PowerStage(rectifier="diode")
    assert by["losses"].power_stage == ddwmr.PowerStage(R_on=p.R_on, DCR=p.DCR, ESR=p.ESR)
    enc = by["encoder speed"].sensors
    assert enc is not None and (enc.counts_per_rev, enc.speed, enc.speed_filter, enc.pose) == (
        s.counts_per_rev, "encoder", s.speed_filter, "truth")
    # Every configuration builds (validated by the core) and differs from the others.
    for r in rows:
        ex.simulation(ex.with_hardware(sf.builtin("nominal", rate_hz=RATE), r), "switched")
    assert len({(r.sensors, r.power_stage) for r in rows}) == len(rows)


def test_run_ablation_compares_both_controllers_per_configuration() -> None:
    configs = [ex.hardware("ideal"), ex.hardware("prototype")]
    rows = ex.run_ablation(built(), [0.0, 1e-9], configs)
    assert [r.hardware for r in rows] == configs
    for r in rows:
        assert {(x["scenario"], x["controller"]) for x in r.runs} == {
            (s, c) for s in sf.BUILTIN_SCENARIOS for c in sf.CONTROLLERS}
        assert all("ensemble" in x for x in r.runs)
        assert r.verdict.compared == 8 * 3
        rk = ab.ranking(r)
        assert set(rk) == set(sf.BUILTIN_SCENARIOS)
        for v in rk.values():
            assert v["ratio"] == pytest.approx(v["switched"].median / v["average"].median)
    # The members are the metrics of those very runs.
    first = rows[1].runs[0]
    b = ex.with_hardware(built()[0], configs[1])
    assert first["metrics"] == ex.metrics_of(b, str(first["controller"]), 0.0)
    # The ideal row is today's comparison.
    assert rows[0].runs == ex.run_comparison(built(), [0.0, 1e-9])


def test_ablation_outputs(tmp_path: Path) -> None:
    rows = ex.run_ablation(built(), [0.0], [ex.hardware("ideal"), ex.hardware("prototype")])
    meta = {"rate_hz": RATE, "seconds": 2.2, "plant": "coupled", "metrics_from_s": 2.0, "ensemble_size": 1}
    ab.write_ablation_json(tmp_path / "a.json", rows, meta)
    ab.plot_ablation(tmp_path / "a.png", rows)
    ab.write_ablation_md(tmp_path / "ablation.md", rows, meta, tmp_path / "a.png")
    doc = json.loads((tmp_path / "a.json").read_text(encoding="utf-8"))
    assert [r["name"] for r in doc["rows"]] == ["ideal", "prototype"]
    assert doc["rows"][1]["tally"]["compared"] == 24
    md = (tmp_path / "ablation.md").read_text(encoding="utf-8")
    assert "| **prototype** (prototype sensors and power stage) |" in md
    assert "![ablation](a.png)" in md
    assert (tmp_path / "a.png").stat().st_size > 10_000
    lines = ab.table(rows)
    assert len(lines) == 2 + 2  # head, rule, one line per configuration
    assert "| unchanged |" in lines[2]  # the ideal row is the baseline of the "vs ideal" column


def test_cli_reproduce_with_the_prototype_hardware(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "rep"
    argv = ["reproduce", "--seconds", "2.1", "--rate", str(RATE), "--ensemble", "1", "--out", str(out)]
    assert cli.main([*argv, "--hardware", "prototype"]) == 0
    doc = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
    assert doc["meta"]["hardware"] == "prototype"
    got = {(r["scenario"], r["controller"]): r["metrics"] for r in doc["runs"]}
    b = ex.with_hardware(sf.builtin("load-steps", rate_hz=RATE, seconds=2.1), ex.hardware("prototype"))
    want = ex.metrics_of(b, "average")
    assert all(got[("load-steps", "average")][k] == pytest.approx(want[k], rel=0, abs=0)
               or (math.isnan(want[k]) and got[("load-steps", "average")][k] is None) for k in want)
    # The default stays ideal and writes no hardware key.
    assert cli.main([*argv, "--out", str(tmp_path / "ideal")]) == 0
    assert "hardware" not in json.loads((tmp_path / "ideal" / "metrics.json").read_text(encoding="utf-8"))["meta"]
    capsys.readouterr()
    assert cli.main(["reproduce", "--hardware", "bench"]) == 2
    assert "invalid choice: 'bench'" in capsys.readouterr().err


def test_cli_ablation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "abl"
    assert cli.main(["ablation", "--seconds", "2.05", "--rate", str(RATE), "--ensemble", "1", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == ["ablation.json", "ablation.md", "ablation.png"]
    assert "| **ESR alone**" in captured.out
    doc = json.loads((out / "ablation.json").read_text(encoding="utf-8"))
    assert [r["name"] for r in doc["rows"]] == [h.name for h in ex.ablation()]
