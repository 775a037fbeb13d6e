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


# --------------------------------------------------------------------------- ensembles


def spread(median: float, lo: float, hi: float) -> dict[str, float]:
    return {"median": median, "min": lo, "max": hi}


def tight(metrics: dict[str, float], rel: float = 0.01) -> dict[str, dict[str, float]]:
    """A narrow ensemble around each value: keeps every single-run verdict of SWITCHED/AVERAGE."""
    return {k: spread(v, v * (1 - rel), v * (1 + rel)) for k, v in metrics.items()}


def ensemble_runs(
    sw_ens: dict[str, dict[str, float]], av_ens: dict[str, dict[str, float]], scenario: str = "load-steps"
) -> list[dict[str, Any]]:
    data = runs(scenario=scenario)
    data[0]["ensemble"], data[1]["ensemble"] = sw_ens, av_ens
    return data


# pos_err_rms: medians 17 % apart, ranges apart -> switched.
# pos_err_end: medians 60 % apart but the ranges overlap -> overlapping (single-run rule: switched).
# heading_err_max: medians 20 % apart for average, ranges apart -> average.
# pos_err_max: medians 3 % apart, ranges apart -> still similar (similarity is tested first).
SW_ENS = {
    **tight(SWITCHED),
    "pos_err_rms": spread(0.010, 0.0090, 0.0110),
    "pos_err_end": spread(0.004, 0.0030, 0.0120),
    "heading_err_max": spread(0.050, 0.0480, 0.0550),
    "pos_err_max": spread(0.030, 0.0299, 0.0300),
}
AV_ENS = {
    **tight(AVERAGE),
    "pos_err_rms": spread(0.012, 0.0118, 0.0130),
    "pos_err_end": spread(0.010, 0.0080, 0.0110),
    "heading_err_max": spread(0.040, 0.0380, 0.0450),
    "pos_err_max": spread(0.029, 0.0285, 0.0290),
}
ENS_META = {**META, "ensemble_size": 5, "ensemble_offsets_m": [0.0, 1e-9, 2e-9, 3e-9, 4e-9]}


@pytest.mark.parametrize(
    ("switched", "average", "verdict"),
    [
        ((1.0, 0.9, 1.1), (2.0, 1.8, 2.2), "switched"),  # ranges apart
        ((2.0, 1.8, 2.2), (1.0, 0.9, 1.1), "average"),
        ((1.0, 0.5, 1.9), (2.0, 1.8, 2.2), "overlapping"),  # medians 2x apart, ranges overlap
        ((1.0, 0.9, 1.8), (2.0, 1.8, 2.2), "overlapping"),  # touching ends count as overlapping
        ((2.0, 1.8, 2.2), (1.0, 0.5, 3.0), "overlapping"),  # one range inside the other
        ((1.0, 0.99, 1.0), (1.05, 1.05, 1.06), "similar"),  # apart, but medians within 10 %
        ((1.0, 0.5, 2.0), (1.05, 0.4, 3.0), "similar"),
        (None, (1.0, 1.0, 1.0), "n/a"),
        ((1.0, 1.0, 1.0), None, "n/a"),
    ],
)
def test_compare_ranges(switched: tuple | None, average: tuple | None, verdict: str) -> None:
    sw = None if switched is None else report.Spread(*switched)
    av = None if average is None else report.Spread(*average)
    assert report.compare_ranges(sw, av) == verdict


@pytest.mark.parametrize(
    ("switched", "average"),
    [(1.0, 1.2), (1.2, 1.0), (1.0, 1.09), (1.0, 1.1), (1.0, 1.12), (0.0, 0.0), (0.0, 1e-9), (None, 1.0)],
)
def test_zero_width_ranges_are_the_single_run_rule(switched: float | None, average: float | None) -> None:
    sw = None if switched is None else report.Spread(switched, switched, switched)
    av = None if average is None else report.Spread(average, average, average)
    assert report.compare_ranges(sw, av) == report.compare(switched, average)


def test_ensemble_summary() -> None:
    members = [
        {"pos_err_rms": 3.0, "pos_err_end": 1.0, "samples": 10},
        {"pos_err_rms": 1.0, "pos_err_end": math.nan, "samples": 10},
        {"pos_err_rms": 2.0, "pos_err_end": 2.0, "samples": 10},
    ]
    stats = report.ensemble_summary(members)
    assert set(stats) == {"pos_err_rms", "pos_err_end"}  # metrics only, not the sample count
    assert stats["pos_err_rms"] == {"median": 2.0, "min": 1.0, "max": 3.0}
    # A member without a value: no range at all rather than one that leaves it out.
    assert all(math.isnan(v) for v in stats["pos_err_end"].values())
    even = report.ensemble_summary([{"pos_err_rms": x} for x in (4.0, 1.0, 2.0, 10.0)])
    assert even["pos_err_rms"] == {"median": 3.0, "min": 1.0, "max": 10.0}


def test_verdict_counts_overlapping_as_neither() -> None:
    verdict = report.paper_verdict(ensemble_runs(SW_ENS, AV_ENS))
    # 8 ranked: better on rms, omega r/l, v r/l; similar on max; worse on heading; overlapping on end.
    assert (verdict.compared, verdict.switched_better, verdict.similar, verdict.overlapping) == (8, 5, 1, 1)
    assert verdict.average_better == [("load-steps", "heading_err_max")]
    assert verdict.ranged and not verdict.agrees
    # The same k = 0 values without the ensemble: the end error counts as better again.
    single = report.paper_verdict(runs())
    assert (single.switched_better, single.similar, single.overlapping, single.ranged) == (6, 1, 0, False)


def test_report_with_ensembles_shows_ranges_and_the_rule(tmp_path: Path) -> None:
    path = tmp_path / "report.md"
    report.write_report_md(path, ensemble_runs(SW_ENS, AV_ENS), ENS_META)
    text = path.read_text(encoding="utf-8")
    assert _row(text, "position error RMS") == [
        "position error RMS", "m", "1.0e-2 (9.0e-3–1.1e-2)", "1.2e-2 (1.2e-2–1.3e-2)", "switched",
    ]
    assert _row(text, "position error at end")[-1] == "overlapping"
    assert _row(text, "position error max")[-1] == "similar"
    assert _row(text, "heading error max")[-1] == "average"
    assert _row(text, "right switching frequency")[2:] == ["9,000 (8,910–9,090)", "12,000 (11,880–12,120)",
                                                           "(not ranked)"]
    # What was run: the ensemble, its offsets and why they are harmless.
    assert "5 times" in text and "(0, 1e-09, 2e-09, 3e-09, 4e-09 m)" in text
    assert "far below any physical tolerance" in text and "decorrelates the switching" in text
    statement = next(x for x in text.splitlines() if x.startswith("On load-steps,"))
    assert "the ranges overlapped, so the ensemble does not decide, on position error at end" in statement
    assert "similar (medians within 10 %) on position error max" in statement
    closing = text[text.index("## Against the paper") :]
    assert "agrees only in part" in closing
    assert ("better (ranges apart) on 5, similar (medians within 10 %) on 1, worse (ranges apart) on 1 "
            "and undecided (ranges overlap) on 1") in closing
    assert "whole range below the switched controller's on heading error max on load-steps." in closing
    # The rule itself.
    assert "only if its whole min–max range lies below the other's whole range" in closing
    assert "counted neither as better nor as worse" in closing


def test_verdict_without_losses_but_undecided_does_not_claim_agreement() -> None:
    sw = {**SW_ENS, "heading_err_max": spread(0.035, 0.030, 0.037)}  # now better, ranges apart
    verdict = report.paper_verdict(ensemble_runs(sw, AV_ENS))
    assert verdict.overlapping == 1 and not verdict.average_better and not verdict.agrees
    text = report.verdict_sentence(verdict)
    assert text.startswith("The simulation does not contradict the paper's claim")
    assert "undecided (ranges overlap) on 1" in text
    # With every range apart (or similar) it agrees.
    decided = report.paper_verdict(ensemble_runs({**sw, "pos_err_end": spread(0.004, 0.003, 0.005)}, AV_ENS))
    assert decided.agrees
    assert report.verdict_sentence(decided).startswith("The simulation agrees with the paper's claim")


def test_metrics_json_keeps_k0_metrics_and_writes_the_ensemble(tmp_path: Path) -> None:
    sw = {**SW_ENS, "pos_err_rms": spread(math.nan, math.nan, math.nan)}
    data = ensemble_runs(sw, AV_ENS) + runs(scenario="nominal")
    path = tmp_path / "metrics.json"
    report.write_metrics_json(path, data, ENS_META)
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc["meta"]["ensemble_size"] == 5 and doc["meta"]["ensemble_offsets_m"][1] == 1e-9
    first, second = doc["runs"][:2]
    assert first["metrics"] == SWITCHED  # the k = 0 run, as without an ensemble
    assert first["ensemble"]["pos_err_end"] == {"median": 0.004, "min": 0.003, "max": 0.012}
    assert first["ensemble"]["pos_err_rms"] == {"median": None, "min": None, "max": None}
    assert set(second["ensemble"]) == set(KEYS)
    assert all("ensemble" not in r for r in doc["runs"][2:])  # single runs: no block


def test_summary_table_shows_medians_for_ensembles() -> None:
    sw = {**SW_ENS, "pos_err_rms": spread(0.0105, 0.0090, 0.0110)}  # median differs from the k = 0 0.010
    text = report.summary_table(ensemble_runs(sw, AV_ENS), ENS_META)
    lines = text.splitlines()
    assert lines[0].startswith("Values are medians of 5 runs")
    row = next(x for x in lines if "position error RMS [m]" in x)
    assert row.split()[-3:] == ["0.0105", "0.012", "switched"]
    end = next(x for x in lines if "position error at end [m]" in x)
    assert end.split()[-1] == "overlapping"
    assert lines[-1].startswith("The simulation agrees only in part")
