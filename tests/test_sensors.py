"""The measurement chain (docs/model.md §9): properties of its parts (the core's own code, through
``ddwmr.laws``) and of the closed loop that uses them (``ddwmr.Simulation(sensors=...)``)."""

from __future__ import annotations

import math

import ddwmr
import numpy as np
import pytest
from ddwmr import laws
from hypothesis import given, settings
from hypothesis import strategies as st

RATE = 10_000
finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(
    theta=st.lists(finite, min_size=1, max_size=50),
    cpr=st.integers(1, 100_000),
    mount=st.sampled_from(["motor", "wheel"]),
    gear=st.floats(0.5, 200.0),
)
def test_quantised_angles_are_within_one_count_of_the_truth(theta: list[float], cpr: int, mount: str,
                                                             gear: float) -> None:
    t = np.array(theta)
    counts, q = laws.encoder_counts(t, counts_per_rev=cpr, mount=mount, gear_ratio=gear)
    n = cpr * (gear if mount == "motor" else 1.0)
    assert q == pytest.approx(2 * math.pi / n, rel=1e-15)
    assert np.all(counts == np.floor(counts))  # whole counts
    # The 32-bit counter register wraps modulo 2³²; unwrapped, it is within one count.
    assert np.all((counts >= -(2**31)) & (counts < 2**31))
    unwrapped = counts + 2.0**32 * np.round((t / q - counts) / 2.0**32)
    err = t - unwrapped * q
    # 0 <= θ - c·q < q, up to the rounding of θ·N/(2π) and of c·q.
    slack = 4e-16 * np.maximum(np.abs(t), q)
    assert np.all(err >= -slack) and np.all(err < q + slack), (err.min(), err.max(), q)


@settings(max_examples=100, deadline=None)
@given(x=st.lists(st.floats(allow_nan=False), min_size=1, max_size=50), bits=st.just(0),
       gain=st.floats(1e-3, 1e3), n=st.floats(-8.0, 8.0))
def test_zero_noise_leaves_a_signal_unchanged(x: list[float], bits: int, gain: float, n: float) -> None:
    arr = np.array(x)
    out = laws.adc_read(arr, np.full_like(arr, n), bits=bits, full_scale=10.0, gain=gain, noise=0.0)
    assert np.array_equal(out.view(np.uint64), arr.view(np.uint64))  # bit for bit, -0.0 too


@settings(max_examples=100, deadline=None)
@given(x=st.lists(st.floats(-400.0, 400.0), min_size=1, max_size=50), bits=st.integers(4, 24),
       gain=st.floats(0.01, 1.0), offset=st.floats(-1.0, 1.0))
def test_quantised_reading_is_within_half_a_code(x: list[float], bits: int, gain: float, offset: float) -> None:
    arr = np.array(x)
    fs = 10.0
    q = 2 * fs / (gain * 2.0**bits)
    out = laws.adc_read(arr, np.zeros_like(arr), bits=bits, full_scale=fs, gain=gain, offset=offset)
    inside = np.abs(arr + offset) < fs / gain - q
    assert np.all(np.abs(out[inside] - (arr[inside] + offset)) <= 0.5 * q * (1 + 1e-12))
    assert np.all(out <= fs / gain - q * (1 - 1e-12)) and np.all(out >= -fs / gain * (1 + 1e-12))
    assert np.allclose(out / q, np.round(out / q), rtol=0, atol=1e-6)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**64 - 1))
def test_noise_sample_statistics_over_1e5_samples(seed: int) -> None:
    n = 100_000
    z = laws.gaussian(seed, n)
    assert z.shape == (n,) and np.all(np.isfinite(z))
    # Standard errors of the mean, the variance and the fourth moment of N(0, 1): 1/√n, √(2/n),
    # √(96/n); 5 of them (a false alarm about once in 10⁶ per bound).
    assert abs(z.mean()) < 5 / math.sqrt(n)
    assert abs(z.var() - 1) < 5 * math.sqrt(2 / n)
    assert abs(np.mean(z**4) - 3) < 5 * math.sqrt(96 / n)
    # Lag-1 correlation of independent samples: standard error 1/√n.
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 5 / math.sqrt(n)


def test_noise_is_deterministic_per_seed() -> None:
    a, b, c = laws.gaussian(1, 1000), laws.gaussian(1, 1000), laws.gaussian(2, 1000)
    assert np.array_equal(a, b) and not np.any(a == c)


def _sim(sensors: ddwmr.Sensors, seed: int = 0, **kw: object) -> ddwmr.Simulation:
    return ddwmr.Simulation(rate_hz=RATE, sensors=sensors, seed=seed, **kw)  # type: ignore[arg-type]


@settings(max_examples=8, deadline=None)
@given(x=st.floats(-2.0, 2.0), y=st.floats(-2.0, 2.0), phi=st.floats(-3.0, 3.0),
       controller=st.sampled_from(["switched", "average"]))
def test_odometry_with_infinite_resolution_is_the_true_pose(x: float, y: float, phi: float,
                                                            controller: str) -> None:
    s = ddwmr.Sensors(pose="odometry")  # no encoder: exact increments
    tr = _sim(s, controller=controller, initial_pose=(x, y, phi)).run(seconds=1.5)
    for k in ("x", "y", "phi"):
        assert np.array_equal(tr[f"{k}_meas"], tr[k]), k
    # ...and the run is the ideal one.
    ideal = _sim(ddwmr.Sensors.ideal(), controller=controller, initial_pose=(x, y, phi)).run(seconds=1.5)
    assert np.array_equal(ideal["x"], tr["x"])


@settings(max_examples=5, deadline=None)
@given(cpr=st.integers(100, 8_000), sigma=st.floats(0.001, 0.5), seed=st.integers(0, 2**32))
def test_closed_loop_readings_stay_near_the_truth(cpr: int, sigma: float, seed: int) -> None:
    s = ddwmr.Sensors(counts_per_rev=cpr, pose="odometry",
                      adc_v=ddwmr.AdcChannel(bits=0, noise=sigma))
    tr = _sim(s, seed=seed).run(seconds=1.0)
    q = 2 * math.pi / (cpr * 30.0)
    p = ddwmr.Params()
    assert np.max(np.abs(tr["phi_meas"] - tr["phi"])) <= p.r / (2 * p.l) * q + 1e-9
    noise = tr["v_r_meas"] - tr["v_r"]
    assert abs(noise.std() - sigma) < 5 * sigma / math.sqrt(len(noise) / 2)
    assert np.array_equal(tr["i_r_meas"], tr["i_r"])  # no current channel: exact


def test_same_seed_same_run_other_seed_other_noise() -> None:
    proto = ddwmr.Sensors.prototype()
    a, b, c = (_sim(proto, seed).run(seconds=0.5) for seed in (9, 9, 10))
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["v_r_meas"], c["v_r_meas"])


def test_sensors_validation_names_the_value() -> None:
    cases = [
        (dict(sample_delay=16), "sensors.sample_delay", "out_of_range"),
        (dict(actuation_delay=-1), "sensors.actuation_delay", "negative"),
        (dict(counts_per_rev=0), "sensors.counts_per_rev", "not_positive"),
        (dict(counts_per_rev=1000, gear_ratio=0.0), "sensors.gear_ratio", "not_positive"),
        (dict(speed_filter=math.nan), "sensors.speed_filter", "not_finite"),
        (dict(pose="gps"), "sensors.pose", "unknown_name"),
        (dict(speed="tacho"), "sensors.speed", "unknown_name"),
        (dict(mount="axle"), "sensors.mount", "unknown_name"),
        (dict(gear_ratio=-30.0), "sensors.gear_ratio", "not_positive"),
    ]
    for kwargs, param, reason in cases:
        with pytest.raises(ddwmr.ConfigError) as e:
            ddwmr.Sensors(**kwargs)  # type: ignore[arg-type]
        assert (e.value.param, e.value.reason) == (param, reason), kwargs
    with pytest.raises(ddwmr.ConfigError) as e:
        ddwmr.AdcChannel(bits=40)
    assert (e.value.param, e.value.value) == ("adc.bits", 40.0)
    with pytest.raises(ddwmr.ConfigError) as e:
        ddwmr.AdcChannel(gain=-0.1)
    assert (e.value.param, e.value.reason) == ("adc.gain", "not_positive")
    with pytest.raises(TypeError, match="adc_v"):
        ddwmr.Sensors(adc_v=3)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="sensors"):
        ddwmr.Simulation(sensors="prototype")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="seed"):
        ddwmr.Simulation(seed=-1)


def test_presets_come_from_the_core() -> None:
    p = ddwmr.Sensors.prototype()
    assert (p.counts_per_rev, p.mount, p.gear_ratio, p.pose, p.speed) == (4000, "motor", 30.0, "odometry", "encoder")
    assert (p.actuation_delay, p.sample_delay, p.speed_filter) == (1, 0, 1e-3)
    assert p.adc_v is not None and p.adc_i is not None
    assert (p.adc_v.bits, p.adc_v.full_scale, p.adc_v.gain) == (16, 10.0, 0.02)
    assert p.adc_i.gain == 0.1
    assert ddwmr.Sensors.ideal() == ddwmr.Sensors()
    # The trace carries what the controller saw next to the truth.
    tr = _sim(p).run(steps=10)
    for k in ("x", "y", "phi", "omega_r", "omega_l", "v_r", "v_l", "i_r", "i_l"):
        assert f"{k}_meas" in tr


# --------------------------------------------------------------------------- [sensors] in TOML

MINIMAL = '[trajectory]\npreset = "paper"\n'


def _build(tmp_path: object, text: str) -> object:
    from pathlib import Path

    from ddwmr import scenario_file as sf

    path = Path(str(tmp_path)) / "x.toml"
    path.write_text(text, encoding="utf-8")
    return sf.build(sf.load(path))


def test_sensors_table_is_a_preset_plus_overrides(tmp_path: object) -> None:
    text = 'seed = 4\n' + MINIMAL + '[sensors]\npreset = "prototype"\nspeed_filter = 0\nadc_i = false\n' \
        "counts_per_rev = 2000\n[sensors.adc_v]\nnoise = 0.01\n"
    built = _build(tmp_path, text)
    proto = ddwmr.Sensors.prototype()
    assert proto.adc_v is not None
    want = proto.replace(speed_filter=0.0, adc_i=None, counts_per_rev=2000, adc_v=proto.adc_v.replace(noise=0.01))
    assert built.options == {"seed": 4, "sensors": want}  # type: ignore[attr-defined]
    # A channel the preset lacks starts from AdcChannel's defaults.
    built = _build(tmp_path, MINIMAL + "[sensors]\nadc_i = {bits = 12, gain = 0.1}\n")
    assert built.options["sensors"] == ddwmr.Sensors(adc_i=ddwmr.AdcChannel(bits=12, gain=0.1))  # type: ignore[attr-defined]
    # The file's run is the one the options give.
    from ddwmr import scenario_file as sf

    a = sf.make_simulation(_build(tmp_path, 'seed = 7\n' + MINIMAL + '[sensors]\npreset = "prototype"\n'),  # type: ignore[arg-type]
                           "switched").run(steps=3_000)
    b = ddwmr.Simulation(sensors=ddwmr.Sensors.prototype(), seed=7).run(steps=3_000)
    assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize(("text", "key", "fragment"), [
    ("[sensors]\nsample_delay = 16\n", "sensors.sample_delay", "integer from 0 to 15, got 16"),
    ("[sensors]\nactuation_delay = 0.5\n", "sensors.actuation_delay", "got 0.5"),
    ('[sensors]\npose = "gps"\n', "sensors.pose", '"truth", "odometry"'),
    ('[sensors]\nspeed = "tacho"\n', "sensors.speed", '"truth", "encoder"'),
    ('[sensors]\nmount = "axle"\n', "sensors.mount", '"motor", "wheel"'),
    ("[sensors]\ncounts_per_rev = 0\n", "sensors.counts_per_rev", "got 0"),
    ("[sensors]\ngear_ratio = -30\n", "sensors.gear_ratio", "positive number"),
    ("[sensors]\nspeed_filter = -1\n", "sensors.speed_filter", ">= 0"),
    ("[sensors]\nadc_v = true\n", "sensors.adc_v", "or false"),
    ("[sensors.adc_v]\nnois = 1\n", "sensors.adc_v.nois", "did you mean 'noise'"),
    ("[sensors.adc_i]\nbits = 40\n", "sensors.adc_i.bits", "from 0 to 32"),
    ("[sensors.adc_i]\ngain = 1e-320\n", "sensors.adc_i.gain", "out of range"),
    ('[sensors]\nprest = "ideal"\n', "sensors.prest", "did you mean 'preset'"),
    ("[sensors]\ngear_ratio = 1e300\ncounts_per_rev = 4000\n", "sensors.gear_ratio", "out of range"),
    ("seed = -1\n", "seed", "integer from 0"),
])
def test_sensors_table_errors_name_the_key(tmp_path: object, text: str, key: str, fragment: str) -> None:
    from ddwmr import scenario_file as sf

    head, _, rest = text.partition("[")
    body = head + MINIMAL + ("[" + rest if rest else "")
    with pytest.raises(sf.ScenarioFileError) as e:
        _build(tmp_path, body)
    assert e.value.key == key, str(e.value)
    assert fragment in str(e.value), str(e.value)
