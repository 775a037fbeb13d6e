"""Stub of the compiled module ddwmr._ddwmr (Rust, pyo3). Users should import from ``ddwmr``.

Checked against the built module by ``python -m mypy.stubtest ddwmr._ddwmr`` (tests/test_stub.py).
"""

from collections.abc import Mapping, Sequence
from typing import Any, final

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Self, disjoint_base

_F64 = NDArray[np.float64]

__all__ = [
    "BUILTIN_SCENARIOS",
    "CONTROLLERS",
    "CONVERTERS",
    "MAX_STEPS",
    "MOUNTS",
    "OMEGA_REF_DOT",
    "PLANTS",
    "PLANT_SIGNALS",
    "PRECISIONS",
    "POSE_SOURCES",
    "QUANTITIES",
    "REASONS",
    "RECTIFIERS",
    "RT_HYBRID_BELOW_PERIOD_NS",
    "RT_MAX_SECONDS",
    "RT_PACERS",
    "RT_POLICIES",
    "SIGNALS",
    "SPEED_SOURCES",
    "TRACE_SIGNALS",
    "ConfigError",
    "Plant",
    "Record",
    "Simulation",
    "TraceChunks",
    "TraceDecimator",
    "__version__",
    "_panic_for_test",
    "builtin_events",
    "check_adc",
    "check_average_gains",
    "check_buck",
    "check_event",
    "check_events",
    "check_motor",
    "check_name",
    "check_params",
    "check_power_stage",
    "check_scenario",
    "check_sensors",
    "check_switched_gains",
    "check_trajectory",
    "compute_metrics",
    "decimate",
    "defaults",
    "law_adc_read",
    "law_average_duty",
    "law_average_gains",
    "law_bezier_psi",
    "law_encoder_counts",
    "law_flatness_gains",
    "law_flatness_voltage",
    "law_gaussian",
    "law_kinematic_errors",
    "law_sigma_delta",
    "law_switched_current_ref",
    "law_switched_u",
    "law_trajectory_eval",
    "law_wheel_speed_refs",
    "realtime_default_pacer",
    "realtime_run",
    "record_hash",
]

__version__: str
SIGNALS: list[str]
TRACE_SIGNALS: list[str]
MAX_STEPS: int
PLANT_SIGNALS: list[str]
RT_POLICIES: tuple[str, ...]
RT_PACERS: tuple[str, ...]
RT_MAX_SECONDS: float
RT_HYBRID_BELOW_PERIOD_NS: int
BUILTIN_SCENARIOS: tuple[str, ...]
CONTROLLERS: tuple[str, ...]
PLANTS: tuple[str, ...]
OMEGA_REF_DOT: tuple[str, ...]
QUANTITIES: tuple[str, ...]
CONVERTERS: tuple[str, ...]
RECTIFIERS: tuple[str, ...]
PRECISIONS: tuple[str, ...]
POSE_SOURCES: tuple[str, ...]
SPEED_SOURCES: tuple[str, ...]
MOUNTS: tuple[str, ...]
REASONS: tuple[str, ...]

class ConfigError(ValueError):
    """An invalid configuration value, as data: the parameter, its table index, the rejected
    value (a number, or a name as given) and the reason's stable identifier (one of
    ``REASONS``); ``allowed`` lists the accepted names of an ``unknown_name`` error."""

    param: str | None
    index: int | None
    value: float | str | None
    reason: str | None
    allowed: tuple[str, ...] | None

@final
class Record:
    """Signals of one closed-loop tick (t_k, the state then, and the u_k chosen); read-only."""

    @property
    def tick(self) -> int: ...
    @property
    def fault(self) -> bool: ...
    @property
    def saturation(self) -> int: ...
    @property
    def low(self) -> tuple[float, float]: ...
    @property
    def t(self) -> float: ...
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def phi(self) -> float: ...
    @property
    def x_ref(self) -> float: ...
    @property
    def y_ref(self) -> float: ...
    @property
    def phi_ref(self) -> float: ...
    @property
    def e1(self) -> float: ...
    @property
    def e2(self) -> float: ...
    @property
    def e3(self) -> float: ...
    @property
    def omega_r(self) -> float: ...
    @property
    def omega_l(self) -> float: ...
    @property
    def omega_r_ref(self) -> float: ...
    @property
    def omega_l_ref(self) -> float: ...
    @property
    def v_r(self) -> float: ...
    @property
    def v_l(self) -> float: ...
    @property
    def v_r_ref(self) -> float: ...
    @property
    def v_l_ref(self) -> float: ...
    @property
    def i_r(self) -> float: ...
    @property
    def i_l(self) -> float: ...
    @property
    def ia_r(self) -> float: ...
    @property
    def ia_l(self) -> float: ...
    @property
    def u_r(self) -> float: ...
    @property
    def u_l(self) -> float: ...
    @property
    def x_meas(self) -> float: ...
    @property
    def y_meas(self) -> float: ...
    @property
    def phi_meas(self) -> float: ...
    @property
    def omega_r_meas(self) -> float: ...
    @property
    def omega_l_meas(self) -> float: ...
    @property
    def v_r_meas(self) -> float: ...
    @property
    def v_l_meas(self) -> float: ...
    @property
    def i_r_meas(self) -> float: ...
    @property
    def i_l_meas(self) -> float: ...
    def as_dict(self) -> dict[str, float]: ...

@disjoint_base
class Simulation:
    def __new__(
        cls,
        controller: str,
        scenario: Any,
        params: Any,
        gains: Any,
        plant: str,
        rate_hz: float,
        initial_pose: Sequence[float],
        truth: Any | None = None,
        td: float | None = None,
        omega_ref_dot: str = "dirty",
        rates_hz: Sequence[float] | None = None,
        metrics_from: float | None = None,
        power_stage: Any | None = None,
        sensors: Any | None = None,
        seed: int = 0,
        precision: str = "f64",
    ) -> Self: ...
    def step(self) -> Record: ...
    def run(
        self,
        seconds: float | None = None,
        steps: int | None = None,
        decimate: int | None = None,
        signals: Sequence[str] | None = None,
    ) -> dict[str, _F64]: ...
    def iter_run(
        self,
        seconds: float | None = None,
        steps: int | None = None,
        chunk_steps: int | None = None,
        signals: Sequence[str] | None = None,
        decimate: int | None = None,
    ) -> TraceChunks: ...
    def metrics(self) -> dict[str, float]: ...
    def reset(self) -> None: ...
    @property
    def tick(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def fault_count(self) -> int: ...
    @property
    def precision(self) -> str: ...
    @property
    def fault_tick(self) -> int | None: ...
    @property
    def fault_time(self) -> float | None: ...
    def power_stage_stats(self) -> dict[str, tuple[int, int]] | None: ...

@final
class TraceChunks:
    """The iterator of ``Simulation.iter_run``: one trace chunk per ``next``."""

    def __iter__(self) -> Self: ...
    def __next__(self) -> dict[str, _F64]: ...
    @property
    def remaining(self) -> int: ...

@final
class TraceDecimator:
    """``decimate`` for a trace in chunks: windows run on across chunks."""

    def __new__(cls, every: int) -> Self: ...
    def feed(self, chunk: Mapping[str, _F64]) -> dict[str, _F64]: ...
    def finish(self) -> dict[str, _F64]: ...

@disjoint_base
class Plant:
    def __new__(
        cls,
        model: str,
        params: Any,
        rate_hz: float,
        initial_pose: Sequence[float],
        power_stage: Any | None = None,
    ) -> Self: ...
    def step(self, u_r: float, u_l: float) -> dict[str, float]: ...
    def state(self) -> dict[str, float]: ...
    def run(self, u: _F64) -> dict[str, _F64]: ...
    def set_scales(self, R: tuple[float, float] = (1.0, 1.0), E: tuple[float, float] = (1.0, 1.0)) -> None: ...
    def reset(self) -> None: ...
    def set_state(
        self,
        i: tuple[float, float],
        vc: tuple[float, float],
        ia: tuple[float, float],
        omega: tuple[float, float],
    ) -> None: ...
    def power_stage_stats(self) -> dict[str, tuple[int, int]] | None: ...
    @property
    def tick(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...

def check_motor(obj: Any) -> tuple[float, float]: ...
def check_buck(obj: Any) -> None: ...
def check_params(obj: Any) -> None: ...
def check_switched_gains(obj: Any) -> None: ...
def check_average_gains(obj: Any) -> tuple[float, float, float, float, float]: ...
def check_trajectory(obj: Any) -> float: ...
def check_scenario(obj: Any) -> None: ...
def check_event(obj: Any) -> None: ...
def check_events(events: Any, rate_hz: float | None = None) -> None: ...
def check_name(name: Any) -> None: ...
def check_power_stage(obj: Any) -> None: ...
def check_sensors(obj: Any) -> None: ...
def check_adc(obj: Any) -> None: ...
def defaults() -> dict[str, Any]: ...
def builtin_events(name: str) -> list[tuple[float, str, float, str]]: ...
def decimate(trace: Mapping[str, _F64], every: int) -> dict[str, _F64]: ...
def compute_metrics(trace: Mapping[str, _F64], t_start: float = 2.0) -> dict[str, float]: ...
def law_kinematic_errors(
    pose: tuple[_F64, _F64, _F64], reference: tuple[_F64, _F64, _F64], K2: float, K3: float, precision: str = "f64"
) -> tuple[_F64, _F64, _F64]: ...
def law_wheel_speed_refs(
    e: tuple[_F64, _F64, _F64],
    reference: tuple[_F64, _F64],
    gains: tuple[float, float, float],
    robot: tuple[float, float],
    precision: str = "f64",
) -> tuple[_F64, _F64]: ...
def law_flatness_voltage(
    speed: tuple[_F64, _F64, _F64, _F64], motor: tuple[float, float], gains: tuple[float, float],
    precision: str = "f64",
) -> _F64: ...
def law_switched_current_ref(
    voltage: tuple[_F64, _F64, _F64, _F64], converter: tuple[float, float], gains: tuple[float, float],
    precision: str = "f64",
) -> _F64: ...
def law_switched_u(i: _F64, i_star: _F64) -> _F64: ...
def law_average_duty(
    signals: tuple[_F64, _F64, _F64, _F64, _F64, _F64],
    converter: tuple[float, float, float, float],
    betas: tuple[float, float, float],
    precision: str = "f64",
) -> _F64: ...
def law_average_gains(a2: _F64, xi2: _F64, wn2: _F64) -> tuple[_F64, _F64, _F64]: ...
def law_flatness_gains(zeta1: _F64, wn1: _F64) -> tuple[_F64, _F64]: ...
def law_sigma_delta(u_av: _F64, state: float = 0.0) -> tuple[_F64, float]: ...
def law_bezier_psi(t: _F64, t0: float, t1: float) -> _F64: ...
def law_trajectory_eval(trajectory: Any, t: _F64) -> tuple[_F64, _F64, _F64, _F64]: ...
def law_encoder_counts(theta: _F64, counts_per_rev: int, mount: str, gear_ratio: float) -> tuple[_F64, float]: ...
def law_adc_read(
    x: _F64, n: _F64, bits: int, full_scale: float, gain: float, offset: float, noise: float
) -> _F64: ...
def law_gaussian(seed: int, count: int) -> _F64: ...
def realtime_run(
    simulation: Simulation, rate_hz: float, seconds: float, policy: str = "skip", catch_up_max: int = 16,
    watchdog_s: float = 0.005, latency_bin_ns: int = 1000, compute_bin_ns: int = 100, privileges: bool = True,
    pacer: str | None = None, cpu: int | None = None, stop_on_sigint: bool = False,
) -> dict[str, Any]: ...
def realtime_default_pacer(rate_hz: float) -> str: ...
def record_hash(simulation: Simulation, ticks: int) -> int: ...
def _panic_for_test(message: str) -> None:
    """Test hook: panics in Rust (seen in Python as ``PanicException``)."""
