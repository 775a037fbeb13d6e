"""report.py on hand-made run dicts: the 'better' logic, metrics.json, report.md."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from ddwmr import report

KEYS = [m.key for m in report.METRICS]

SWITCHED = {
    "pos_err_rms": 0.010,
    "pos_err_max": 0.030,
    "pos_err_end": 0.004,
    "heading_err_max": 0.050,
    "omega_err_rms_r": 0.20,
    "omega_err_rms_l": 0.21,
    "v_err_rms_r": 0.10,
    "v_err_rms_l": 0.11,
    "switch_freq_r": 9_000.0,
    "switch_freq_l": 8_500.0,
}
# Chosen so every verdict appears: switched better (rms 0.010 vs 0.012: 17 %),
# similar (max 0.030 vs 0.029: 3 %), average better (heading 0.050 vs 0.040: 20 %).
AVERAGE = {
    "pos_err_rms": 0.012,
    "pos_err_max": 0.029,
    "pos_err_end": 0.010,
    "heading_err_max": 0.040,
    "omega_err_rms_r": 0.40,
    "omega_err_rms_l": 0.41,
    "v_err_rms_r": 0.30,
    "v_err_rms_l": 0.31,
    "switch_freq_r": 12_000.0,
    "switch_freq_l": 12_500.0,
}
META: dict[str, Any] = {
    "rate_hz": 50_000,
    "plant": "coupled",
    "seconds": 16.8,
    "versions": {"ddwmr": "0.1.0", "numpy": "2.4.6", "python": "3.11.7"},
    "date": "2026-12-12T19:00:00+00:00",
    "scenarios": {"load-steps": [{"t": 3.0, "quantity": "R", "scale": 0.09, "converter": "both"}]},
}


def runs(
    switched: dict[str, float] = SWITCHED, average: dict[str, float] = AVERAGE, scenario: str = "load-steps"
) -> list[dict[str, Any]]:
    return [
        {"scenario": scenario, "controller": "switched", "metrics": dict(switched)},
        {"scenario": scenario, "controller": "average", "metrics": dict(average)},
    ]


@pytest.mark.parametrize(
    ("switched", "average", "verdict"),
    [
        (1.0, 1.2, "switched"),
        (1.2, 1.0, "average"),
        (1.0, 1.09, "similar"),
        (1.09, 1.0, "similar"),
        (1.0, 1.1, "similar"),  # exactly 10 % of the larger value
        (1.0, 1.12, "switched"),
        (0.0, 0.0, "similar"),
        (0.0, 1e-9, "switched"),
        (None, 1.0, "n/a"),
        (1.0, None, "n/a"),
    ],
)
def test_compare(switched: float | None, average: float | None, verdict: str) -> None:
    assert report.compare(switched, average) == verdict


def test_metrics_json_round_trip_with_nan_as_null(tmp_path: Path) -> None:
    data = runs(switched={**SWITCHED, "pos_err_end": math.nan})
    path = tmp_path / "metrics.json"
    report.write_metrics_json(path, data, META)
    text = path.read_text(encoding="utf-8")
    assert "NaN" not in text  # strict JSON
    doc = json.loads(text)
    assert doc["meta"]["rate_hz"] == 50_000
    assert doc["meta"]["versions"]["numpy"] == "2.4.6"
    assert doc["units"]["v_err_rms_r"] == "V"
    assert doc["units"]["switch_freq_l"] == "Hz"
    assert [(r["scenario"], r["controller"]) for r in doc["runs"]] == [
        ("load-steps", "switched"),
        ("load-steps", "average"),
    ]
    assert doc["runs"][0]["metrics"]["pos_err_end"] is None
    assert doc["runs"][1]["metrics"] == AVERAGE
    assert set(doc["runs"][0]["metrics"]) == set(KEYS)


def _row(text: str, label: str) -> list[str]:
    line = next(x for x in text.splitlines() if x.startswith(f"| {label} |"))
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_report_tables_and_better_column(tmp_path: Path) -> None:
    path = tmp_path / "report.md"
    data = runs() + runs(scenario="nominal", average={k: v * 2 for k, v in AVERAGE.items()})
    report.write_report_md(path, data, META, {"load-steps": tmp_path / "load-steps.png"})
    text = path.read_text(encoding="utf-8")
    assert text.count("| metric | unit | switched | average | better |") == 2
    assert text.index("## Scenario: nominal") < text.index("## Scenario: load-steps")  # paper order
    section = text[text.index("## Scenario: load-steps") :]
    assert _row(section, "position error RMS") == ["position error RMS", "m", "0.01", "0.012", "switched"]
    assert _row(section, "position error max") == ["position error max", "m", "0.03", "0.029", "similar"]
    assert _row(section, "heading error max") == ["heading error max", "rad", "0.05", "0.04", "average"]
    assert _row(section, "right voltage error RMS")[-1] == "switched"
    assert _row(section, "right switching frequency") == [
        "right switching frequency",
        "Hz",
        "9,000",
        "12,000",
        "(not ranked)",
    ]
    assert "![load-steps](load-steps.png)" in text
    assert "R = 9 % of nominal from t = 3 s (both converters)" in text
    assert "50000 Hz" in text and "ddwmr 0.1.0" in text


def test_report_statements_name_the_winner_per_metric(tmp_path: Path) -> None:
    path = tmp_path / "report.md"
    report.write_report_md(path, runs(), META)
    text = path.read_text(encoding="utf-8")
    statement = next(x for x in text.splitlines() if x.startswith("On load-steps,"))
    assert "the switched controller tracked better on position error RMS, position error at end" in statement
    assert "the average controller tracked better on heading error max" in statement
    assert "similar (within 10 %) on position error max" in statement
    assert "switched 9,000 / 8,500 Hz" in statement
    closing = text[text.index("## Against the paper") :]
    assert "agrees only in part" in closing
    tally = "of 8 ranked comparisons, the switched controller was better on 6, similar (within 10 %) on 1"
    assert f"{tally} and worse on 1" in closing
    assert "better by more than 10 % on heading error max on load-steps." in closing


def test_verdict_agrees_when_never_worse_by_more_than_10_percent(tmp_path: Path) -> None:
    average = {**AVERAGE, "heading_err_max": 0.047}  # 6 % better: counts as similar
    verdict = report.paper_verdict(runs(average=average))
    assert verdict.agrees
    assert (verdict.compared, verdict.switched_better, verdict.similar) == (8, 6, 2)
    path = tmp_path / "report.md"
    report.write_report_md(path, runs(average=average), META)
    assert "The simulation agrees with the paper's claim" in path.read_text(encoding="utf-8")


def test_missing_values_and_single_controller(tmp_path: Path) -> None:
    only = [{"scenario": "nominal", "controller": "switched", "metrics": {"pos_err_rms": math.nan}}]
    verdict = report.paper_verdict(only)
    assert verdict.compared == 0 and not verdict.agrees
    path = tmp_path / "report.md"
    report.write_report_md(path, only, META)
    text = path.read_text(encoding="utf-8")
    assert "| metric | unit | switched | better |" in text
    assert _row(text, "position error RMS") == ["position error RMS", "m", "n/a", "n/a"]
    assert "only switched was run" in text
    assert "could not be checked" in text


def test_summary_table_for_the_terminal() -> None:
    text = report.summary_table(runs() + runs(scenario="nominal"))
    lines = text.splitlines()
    assert lines[0] == "nominal"
    assert "load-steps" in lines
    row = next(x for x in lines if "position error RMS [m]" in x)
    assert row.split()[-3:] == ["0.01", "0.012", "switched"]
    freq = next(x for x in lines if "right switching frequency [Hz]" in x)
    assert freq.split()[-4:] == ["9,000", "12,000", "(not", "ranked)"]
    assert lines[-1].startswith("The simulation agrees only in part")


def test_summary_table_single_controller_has_no_better_column() -> None:
    text = report.summary_table(runs()[:1])
    assert "average" not in text
    row = next(x for x in text.splitlines() if "position error RMS [m]" in x)
    assert row.split()[-1] == "0.01"


def test_verdict_does_not_agree_and_groups_by_scenario() -> None:
    worse = {k: v * 10 for k, v in AVERAGE.items()}  # switched 10x worse than average everywhere
    data = runs(switched=worse, scenario="nominal") + runs(
        switched={**worse, "pos_err_end": 0.001}, scenario="load-steps"
    )
    text = report.verdict_sentence(report.paper_verdict(data))
    assert text.startswith("The simulation does not agree with the paper's claim")
    assert "worse on 15" in text
    assert "every ranked metric on nominal" in text
    assert "all ranked metrics but position error at end on load-steps" in text


def test_empty_metrics_window_reads_as_missing_not_perfect() -> None:
    zeros = {k: 0.0 for k in KEYS} | {"pos_err_end": 0.0004, "samples": 0}
    masked = report.mask_empty_window(zeros)
    assert masked["pos_err_end"] == 0.0004  # taken at the last step, not windowed
    assert all(math.isnan(masked[k]) for k in KEYS if k != "pos_err_end")
    assert report.mask_empty_window({**SWITCHED, "samples": 5}) == {**SWITCHED, "samples": 5.0}
