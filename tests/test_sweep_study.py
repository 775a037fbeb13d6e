"""ddwmr.sweep.study: the study file's schema and errors, case ids, seeds and draws."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import ddwmr._ddwmr  # noqa: F401  # the compiled module must be there
import pyarrow  # noqa: F401  # the sweep extra must be installed
import pytest
from ddwmr import scenario_file as sf
from ddwmr.sweep import study as st

ROOT = Path(__file__).resolve().parents[1]
BASE = {"builtin": "nominal", "scenario": {"seconds": 0.3, "rate_hz": 10000}}


def parse(**top: object) -> st.Study:
    return st.parse({"base": BASE, **top}, "s.toml")


def error(**top: object) -> st.StudyFileError:
    with pytest.raises(st.StudyFileError) as info:
        parse(**top)
    return info.value


def test_study_error_is_a_scenario_file_error_with_file_and_key() -> None:
    e = error(axes=[{"path": "params.buck_r.RR", "values": [1.0]}])
    assert isinstance(e, sf.ScenarioFileError)
    assert e.path == "s.toml" and e.key == "axes[0].path"
    assert "did you mean 'R'?" in e.message and "valid keys here: L, C, R, E" in e.message


@pytest.mark.parametrize(("axes", "key", "text"), [
    ([{"path": "actuators.noise", "values": [1.0]}], "axes[0].path", 'not a scenario key: actuators: unknown key'),
    ([{"path": "gains.switched.kp", "values": [1.0]}], "axes[0].path", "did you mean 'Kp'?"),
    ([{"path": "params..R", "values": [1.0]}], "axes[0].path", "expected a scenario key"),
    ([{"path": "events[5].scale", "values": [1.0]}], "axes[0].path", "events has 0 items"),
    ([{"path": "controller", "values": ["average"]}], "axes[0].path", "set by the study"),
    ([{"path": "rate_hz", "values": []}], "axes[0].values", "at least one value"),
    ([{"path": "rate_hz", "values": [10000, 10000]}], "axes[0].values[1]", "repeats axes[0].values[0]"),
    ([{"path": "rate_hz", "linspace": [1e4, 2e4, 0]}], "axes[0].linspace[2]", "expected a positive integer"),
    ([{"path": "rate_hz", "logspace": [0, 2e4, 3]}], "axes[0].logspace[0]", "geometrically"),
    ([{"path": "rate_hz", "values": [10000.5]}], "axes[0].values[0]", "rate_hz: expected a positive integer (Hz)"),
    ([{"path": "params.buck_r.R", "values": [100.0, -5.0]}], "axes[0].values[1]",
     "params.buck_r.R: expected a positive number, got -5.0"),
    ([{"path": "rate_hz", "values": [1], "linspace": [1, 2, 2]}], "axes[0]", "exactly one of"),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "gamma"}}], "axes[0].distribution.kind",
     'expected one of "uniform", "normal", "lognormal"'),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "normal", "mean": 100}}],
     "axes[0].distribution.std", "missing required key of a normal distribution"),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "uniform", "low": 2, "high": 1}}],
     "axes[0].distribution.high", "above low = 2"),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "uniform", "low": 1, "high": 2, "std": 1}}],
     "axes[0].distribution.std", "not a parameter of a uniform distribution"),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "normal", "mean": 100, "std": 1, "low": 200,
                                                    "high": 300}}], "axes[0].distribution", "probability"),
    ([{"path": "params.buck_r.R", "distribution": {"kind": "normal", "mean": 100, "std": 100}}],
     "axes[0].distribution", "low end"),  # unbounded: negative resistances reach the schema
    ([{"path": "params.buck_r.R", "values": [1.0]}, {"path": "params.buck_r", "values": [{}]}],
     "axes[1].path", "overlaps axes[0].path"),
])
def test_axis_errors_name_the_key_and_the_expectation(axes: list, key: str, text: str) -> None:
    e = error(axes=axes, samples=3) if any("distribution" in a for a in axes) else error(axes=axes)
    assert e.key == key, e
    assert text in e.message, e


def test_top_level_and_base_errors() -> None:
    assert error(axes=[], samples=3).key == "samples"  # no distribution to sample
    e = error(axes=[{"path": "params.buck_r.R", "distribution": {"kind": "uniform", "low": 1, "high": 2}}])
    assert e.key == "samples" and "missing required key" in e.message
    assert error(controllers=["switched", "switched"]).key == "controllers[1]"
    assert "did you mean 'average'?" in error(controllers=["averag"]).message
    assert error(seed=-1).key == "seed"
    assert error(colour=1).key == "colour"
    with pytest.raises(st.StudyFileError) as info:
        st.parse({"base": {"builtin": "nominall"}}, "s.toml")
    assert info.value.key == "base.builtin" and "did you mean 'nominal'?" in info.value.message
    with pytest.raises(st.StudyFileError) as info:
        st.parse({"base": {"builtin": "nominal", "scenario": {"rate_hz": -1}}}, "s.toml")
    assert info.value.key == "base.scenario.rate_hz"
    with pytest.raises(st.StudyFileError) as info:
        st.parse({"base": {"builtin": "nominal"}, "report": {"metric": "pos_err_mx"}}, "s.toml")
    assert "did you mean 'pos_err_max'?" in info.value.message


def test_file_base_is_resolved_next_to_the_study(tmp_path: Path) -> None:
    (tmp_path / "sc.toml").write_text('[trajectory]\npreset = "paper"\n[params.buck_r]\nR = 80.0\n')
    (tmp_path / "study.toml").write_text('[base]\nfile = "sc.toml"\n[[axes]]\npath = "params.buck_r.R"\n'
                                         'distribution = { kind = "uniform", low = 0.9, high = 1.1, '
                                         'relative = true }\n[base.scenario]\nseconds = 0.3\n'
                                         'samples = 4\n'.replace("samples = 4\n", ""))
    text = (tmp_path / "study.toml").read_text()
    (tmp_path / "study.toml").write_text("samples = 4\n" + text)
    s = st.load(tmp_path / "study.toml")
    assert s.axes[0].base_values == (80.0,)  # the file's R, not the paper's 100
    values = [c.values["params.buck_r.R"] for c in s.cases()]
    assert len(values) == 4 and all(72.0 <= v <= 88.0 for v in values)
    (tmp_path / "bad.toml").write_text('[base]\nfile = "missing.toml"\n')
    with pytest.raises(sf.ScenarioFileError, match="cannot read file"):
        st.load(tmp_path / "bad.toml")


def test_grids_linspace_logspace_exact_ends() -> None:
    s = parse(axes=[{"path": "gains.switched.Kp", "logspace": [0.5, 45.0, 4]},
                    {"path": "td", "linspace": [1e-3, 2e-3, 3]}])
    kp, td = s.axes
    assert kp.values is not None and td.values is not None
    assert kp.values[0] == 0.5 and kp.values[-1] == 45.0  # the ends exactly as written
    assert kp.values == pytest.approx((0.5, 0.5 * 90 ** (1 / 3), 0.5 * 90 ** (2 / 3), 45.0), rel=1e-15)
    assert td.values == pytest.approx((1e-3, 1.5e-3, 2e-3), rel=1e-15) and td.values[-1] == 2e-3
    assert s.n_cases == 12 == len(list(s.cases()))


def test_case_ids_depend_on_values_not_order() -> None:
    a = parse(axes=[{"path": "rate_hz", "values": [10000, 20000]}, {"path": "td", "values": [1e-3, 2e-3]}])
    b = parse(axes=[{"path": "td", "values": [2e-3, 1e-3]}, {"path": "rate_hz", "values": [20000, 10000]}])
    ids_a = {c.id: c.values for c in a.cases()}
    ids_b = {c.id: c.values for c in b.cases()}
    assert ids_a == ids_b and len(ids_a) == 4
    seeds = [c.seed for c in a.cases()]
    assert len(set(seeds)) == 4 and all(0 <= s < 2**63 for s in seeds)
    assert [c.seed for c in st.parse({"base": BASE, "seed": 1, "axes": [{"path": "td", "values": [1e-3]}]},
                                     "s").cases()] != [c.seed for c in st.parse(
        {"base": BASE, "seed": 2, "axes": [{"path": "td", "values": [1e-3]}]}, "s").cases()]


def test_runs_of_the_controller_that_does_not_read_an_axis_are_shared() -> None:
    s = parse(axes=[{"path": "gains.switched.Kp", "values": [10.0, 20.0, 30.0]},
                    {"path": "rate_hz", "values": [10000, 20000]}])
    runs = list(s.unique_runs())
    assert sum(r.controller == "switched" for r in runs) == 6
    assert sum(r.controller == "average" for r in runs) == 2
    avg = [r for r in runs if r.controller == "average"][0]
    assert avg.values == {"rate_hz": 10000} and "gains" not in avg.doc
    assert [r.doc["gains"] for r in runs if r.controller == "switched"][0] == {"switched": {"Kp": 10.0}}


def test_distributions_hit_their_moments_and_bounds() -> None:
    n = 4000
    uni = parse(samples=n, axes=[{"path": "params.buck_r.R", "distribution":
                                  {"kind": "uniform", "low": 0.8, "high": 1.2, "relative": True}}])
    r = [c.values["params.buck_r.R"] for c in uni.cases()]
    assert min(r) >= 80.0 and max(r) <= 120.0
    assert abs(statistics.fmean(r) - 100.0) < 4 * 40 / math.sqrt(12 * n)
    nor = parse(samples=n, axes=[{"path": "params.buck_r.L", "distribution":
                                  {"kind": "normal", "mean": 1e-2, "std": 1e-3, "low": 9e-3, "high": 1.2e-2}}])
    x = [c.values["params.buck_r.L"] for c in nor.cases()]
    assert min(x) >= 9e-3 and max(x) <= 1.2e-2
    # Truncated normal on [mean - std, mean + 2 std]: mean = mu + std (phi(-1) - phi(2)) / (Phi(2) - Phi(-1)).
    nd = statistics.NormalDist()
    expected = 1e-2 + 1e-3 * (nd.pdf(-1) - nd.pdf(2)) / (nd.cdf(2) - nd.cdf(-1))
    assert abs(statistics.fmean(x) - expected) < 4 * 1e-3 / math.sqrt(n)
    logn = parse(samples=n, axes=[{"path": "params.buck_r.C", "distribution":
                                   {"kind": "lognormal", "median": 2.2e-4, "sigma": 0.1}}])
    c = [cc.values["params.buck_r.C"] for cc in logn.cases()]
    assert abs(statistics.median(c) / 2.2e-4 - 1) < 0.02
    assert abs(statistics.stdev(math.log(v) for v in c) - 0.1) < 0.01


def test_sample_k_is_the_same_robot_at_every_grid_point() -> None:
    s = parse(samples=5, axes=[{"path": "rate_hz", "values": [10000, 20000]},
                               {"path": "params.buck_r.R", "distribution": {"kind": "uniform", "low": 50,
                                                                             "high": 150}}])
    by_rate: dict[int, list[float]] = {}
    for case in s.cases():
        by_rate.setdefault(case.values["rate_hz"], []).append(case.values["params.buck_r.R"])
    assert by_rate[10000] == by_rate[20000] and len(set(by_rate[10000])) == 5
    # and a pure function of (seed, sample, axis): the draw is its documented hash
    assert st.uniform(7, 3, 1) == st.uniform(7, 3, 1) != st.uniform(7, 3, 2)
    assert 0.0 < st.uniform(0, 0, 0) < 1.0


def test_builtin_studies_load_and_fit_their_purpose() -> None:
    kp = st.load(st.builtin_path("kp-rate"))
    assert [a.path for a in kp.grid_axes] == ["gains.switched.Kp", "rate_hz", "initial_pose"]
    kp_values = kp.axes[0].values or ()
    assert kp_values[0] == 0.5 and kp_values[-1] == 45.0
    assert kp.axes[1].values == (10000, 20000, 50000, 100000)
    assert [b.label for b in kp.bases] == ["nominal", "load-steps"]
    tol = st.load(st.builtin_path("tolerance"))
    assert tol.samples == 1000 and len(tol.mc_axes) == 10
    assert all(a.path.startswith("truth.") and a.distribution is not None and a.distribution.relative
               for a in tol.axes)
    assert (ROOT / "studies" / "kp-rate.toml").is_file()  # the repository's studies/ is the package's
