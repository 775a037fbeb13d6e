"""ddwmr.PowerStage: the dataclass, its validation, the presets, and the plumbing into
ddwmr.Plant / ddwmr.Simulation and the scenario files' [power_stage] table."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import ddwmr
import numpy as np
import pytest
from ddwmr import scenario_file as sf

MINIMAL = '[trajectory]\npreset = "paper"\n'
FIELDS = ("R_on", "V_F", "R_D", "DCR", "ESR", "V_F_body", "R_D_body")


def test_presets() -> None:
    ideal = ddwmr.PowerStage.ideal()
    assert ideal == ddwmr.PowerStage()
    assert ideal.rectifier == "synchronous"
    assert all(getattr(ideal, k) == 0.0 for k in FIELDS)
    proto = ddwmr.PowerStage.prototype()
    # The documented assumptions (docs/power-stage.md), as the core defines them.
    assert (proto.rectifier, proto.R_on, proto.V_F, proto.R_D) == ("diode", 0.044, 0.326, 0.0664)
    assert (proto.DCR, proto.ESR, proto.V_F_body, proto.R_D_body) == (0.2, 0.1, 0.8, 0.025)
    # The Schottky line through the 1N5822 maxima: 0.525 V at 3 A, 0.95 V at 9.4 A (to 1 mV).
    assert proto.V_F + 3.0 * proto.R_D == pytest.approx(0.525, abs=1e-3)
    assert proto.V_F + 9.4 * proto.R_D == pytest.approx(0.95, abs=1e-3)
    assert proto.V_F_body + 16.0 * proto.R_D_body == pytest.approx(1.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        proto.ESR = 0.0  # type: ignore[misc]
    assert proto.replace(ESR=0.0).ESR == 0.0


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize(
    ("bad", "shown"), [(-0.01, "-0.01: must not be negative"), (math.nan, "NaN: must be finite"), (math.inf, "inf")]
)
def test_validation_names_the_field_and_the_value(field: str, bad: float, shown: str) -> None:
    with pytest.raises(ddwmr.ConfigError) as info:
        ddwmr.PowerStage(**{field: bad})  # type: ignore[arg-type]
    assert str(info.value).startswith(f"power_stage.{field} = {shown}")


def test_bad_rectifier_and_types() -> None:
    unknown = "power_stage.rectifier = 'schottky': must be one of synchronous, diode"
    with pytest.raises(ddwmr.ConfigError, match=unknown):
        ddwmr.PowerStage(rectifier="schottky")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="R_on must be a real number"):
        ddwmr.PowerStage(R_on="0.1")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="power_stage must be a ddwmr.PowerStage"):
        ddwmr.Plant(power_stage="prototype")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="power_stage must be a ddwmr.PowerStage"):
        ddwmr.Simulation(power_stage={"rectifier": "diode"})  # type: ignore[arg-type]


def test_too_slow_a_rate_for_the_diode_stage_is_rejected() -> None:
    with pytest.raises(ddwmr.ConfigError, match="^rate_hz = 50: is too low for the diode power stage"):
        ddwmr.Plant(rate_hz=50, power_stage=ddwmr.PowerStage.prototype())
    ddwmr.Plant(rate_hz=50, power_stage=ddwmr.PowerStage.prototype().replace(rectifier="synchronous"))


def test_ideal_stage_is_todays_plant_bit_for_bit() -> None:
    u = (np.random.default_rng(3).random((2000, 2)) < 0.5).astype(np.float64)
    a = ddwmr.Plant().run(u)
    b = ddwmr.Plant(power_stage=ddwmr.PowerStage.ideal()).run(u)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert np.array_equal(a["v_r"], a["vc_r"])
    s1 = ddwmr.Simulation("switched").run(seconds=0.5)
    s2 = ddwmr.Simulation("switched", power_stage=ddwmr.PowerStage()).run(seconds=0.5)
    assert all(np.array_equal(s1[k], s2[k]) for k in s1)
    assert ddwmr.Plant().power_stage_stats() is None


def test_plant_with_prototype_stage_enters_dcm_and_reports_it() -> None:
    plant = ddwmr.Plant(power_stage=ddwmr.PowerStage.prototype())
    plant.set_state(i=(5e-3, 1.5), vc=(10.0, 10.0), ia=(1.0, 1.4), omega=(10.0, 8.0))
    out = plant.run(np.zeros((3, 2)))
    assert out["i_r"][-1] == 0.0  # blocked: the diode cannot carry a negative current
    assert out["i_l"][-1] > 1.4  # still freewheeling (continuous conduction)
    # The output includes the ESR drop: it differs from the capacitor voltage.
    assert out["v_r"][-1] != out["vc_r"][-1]
    stats = plant.power_stage_stats()
    assert stats is not None
    assert (stats["blocking"], stats["degenerate"], stats["truncated"]) == ((1, 0), (0, 0), (0, 0))
    with pytest.raises(ddwmr.ConfigError, match=r"state\.omega\[1\] = NaN: must be finite"):
        plant.set_state(i=(0, 0), vc=(0, 0), ia=(0, 0), omega=(0, math.nan))


def test_simulation_with_prototype_stage_runs_without_faults() -> None:
    sim = ddwmr.Simulation("average", "load-steps", power_stage=ddwmr.PowerStage.prototype())
    tr = sim.run(seconds=4.0, decimate=100)
    assert sim.fault_count == 0
    assert all(np.isfinite(v).all() for v in tr.values())
    m = sim.metrics()
    assert m["pos_err_max"] < 0.05
    stats = sim.power_stage_stats()
    assert stats is not None and min(stats["blocking"]) > 0 and stats["truncated"] == (0, 0)
    sim.reset()
    assert sim.power_stage_stats()["located"] == (0, 0)  # type: ignore[index]


# --------------------------------------------------------------------------- [power_stage] in TOML


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "x.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_table_builds_preset_plus_overrides(tmp_path: Path) -> None:
    text = MINIMAL + '[power_stage]\npreset = "prototype"\nESR = 0.05\nrectifier = "synchronous"\n'
    spec = sf.load(write(tmp_path, text))
    assert spec.power_stage == {"preset": "prototype", "rectifier": "synchronous", "ESR": 0.05}
    built = sf.build(spec)
    assert built.options == {"power_stage": ddwmr.PowerStage.prototype().replace(ESR=0.05, rectifier="synchronous")}
    sim = sf.make_simulation(built, "switched")
    got = sim.run(steps=5000)
    want = ddwmr.Simulation("switched", built.scenario, power_stage=built.options["power_stage"]).run(steps=5000)
    assert all(np.array_equal(got[k], want[k]) for k in got)
    # No table: the ideal stage (nothing passed); a bare table: the ideal preset.
    assert sf.build(sf.load(write(tmp_path, MINIMAL))).options == {}
    built = sf.build(sf.load(write(tmp_path, MINIMAL + "[power_stage]\nDCR = 0.1\n")))
    assert built.options == {"power_stage": ddwmr.PowerStage(DCR=0.1)}


@pytest.mark.parametrize(
    ("table", "key", "fragment"),
    [
        ('preset = "real"', "power_stage.preset", 'expected one of "ideal", "prototype", got "real" (a string)'),
        ('rectifier = "Diode"', "power_stage.rectifier", "did you mean 'diode'?"),
        ("ESR = -0.1", "power_stage.ESR", "expected a number >= 0, got -0.1"),
        ('V_F = "0.3"', "power_stage.V_F", 'expected a number >= 0, got "0.3" (a string)'),
        ("esr = 0.1", "power_stage.esr", "unknown key; did you mean 'ESR'?"),
        ("R_on = nan", "power_stage.R_on", "expected a number >= 0, got nan"),
    ],
)
def test_table_errors_name_file_and_key(tmp_path: Path, table: str, key: str, fragment: str) -> None:
    path = write(tmp_path, MINIMAL + "[power_stage]\n" + table + "\n")
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.load(path)
    assert info.value.key == key
    assert fragment in info.value.message, info.value.message


def test_table_must_be_a_table(tmp_path: Path) -> None:
    with pytest.raises(sf.ScenarioFileError, match="power_stage: expected a table, got 0.1"):
        sf.load(write(tmp_path, "power_stage = 0.1\n" + MINIMAL))


def test_core_rejections_point_at_the_file(tmp_path: Path) -> None:
    # Absurd resistances pass the file's checks (>= 0) but make the discretisation impossible;
    # the core names the component.
    path = write(tmp_path, MINIMAL + '[power_stage]\npreset = "prototype"\nR_on = 1e308\n')
    built = sf.build(sf.load(path))
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(built, "switched")
    assert info.value.key == "power_stage.R_on"
    assert info.value.message.startswith("power_stage.R_on = 1e+308: makes the plant's dynamics too fast")
    # A rate too low for the diode stage is the rate's fault.
    path = write(tmp_path, "rate_hz = 50\n" + MINIMAL + '[power_stage]\npreset = "prototype"\n')
    built = sf.build(sf.load(path))
    with pytest.raises(sf.ScenarioFileError) as info:
        sf.make_simulation(built, "switched")
    assert info.value.key == "rate_hz"


@pytest.mark.parametrize(
    ("param", "key"),
    [
        ("power_stage.ESR", "power_stage.ESR"),
        ("power_stage.rectifier", "power_stage.rectifier"),
        ("power_stage", "power_stage"),
    ],
)
def test_file_key_maps_power_stage_params(param: str, key: str) -> None:
    assert sf._file_key("power_stage", param, None) == key
