"""The value classes: parameters, gains, trajectories, events and scenarios.

Frozen dataclasses, validated by the core on construction (invalid values raise
:class:`ConfigError`, a ``ValueError`` naming the parameter and the value, with them as
attributes). Their defaults are the core's (the paper's values, docs/model.md §2). SI units;
suffix ``_r`` = right wheel, ``_l`` = left.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

from . import _ddwmr
from ._ddwmr import ConfigError

__all__ = [
    "BUILTIN_SCENARIOS",
    "CONTROLLERS",
    "PLANTS",
    "AdcChannel",
    "AverageGains",
    "Buck",
    "ConfigError",
    "ConverterName",
    "Event",
    "Motor",
    "Params",
    "PowerStage",
    "Quantity",
    "Rectifier",
    "Scenario",
    "SegmentTuple",
    "Sensors",
    "SwitchedGains",
    "Trajectory",
]

_D = _ddwmr.defaults()

SegmentTuple = tuple[float, float, float, float, float, float]

#: Names of the controllers and plant models (the core's lists).
CONTROLLERS: tuple[str, ...] = _ddwmr.CONTROLLERS
PLANTS: tuple[str, ...] = _ddwmr.PLANTS


class _Replace:
    def replace(self, **changes: object) -> _Replace:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)  # type: ignore[type-var]


@dataclass(frozen=True)
class Motor(_Replace):
    """DC motor: first-order fit ``(tau [s], K [(rad/s)/V])`` of eq. 12–16 plus the full
    armature model's ``ke`` [V·s/rad], ``Ra`` [Ω], ``La`` [H] (``km`` defaults to ``ke``).

    b and J are derived from eq. 14 so that the fit is exactly (tau, K):
    ``b = (km/K − ke·km)/Ra``, ``J = tau·(km/K)/Ra``; K > 1/ke would need b < 0 and is rejected.
    """

    tau: float
    K: float
    ke: float = _D["motor_r"][2]
    Ra: float = _D["motor_r"][3]
    La: float = _D["motor_r"][4]
    km: float | None = None

    def __post_init__(self) -> None:
        b, j = _ddwmr.check_motor(self)
        object.__setattr__(self, "_bj", (b, j))

    @property
    def b(self) -> float:
        """Derived viscous friction, N·m·s/rad."""
        return self._bj[0]  # type: ignore[attr-defined, no-any-return]

    @property
    def J(self) -> float:  # noqa: N802
        """Derived inertia, kg·m²."""
        return self._bj[1]  # type: ignore[attr-defined, no-any-return]


@dataclass(frozen=True)
class Buck(_Replace):
    """DC/DC Buck converter: ``L`` [H], ``C`` [F], load ``R`` [Ω], supply ``E`` [V]."""

    L: float
    C: float
    R: float
    E: float

    def __post_init__(self) -> None:
        _ddwmr.check_buck(self)


def _motor(name: str) -> Motor:
    tau, k, ke, ra, la = _D[name]
    return Motor(tau, k, ke=ke, Ra=ra, La=la)


def _buck(name: str) -> Buck:
    return Buck(*_D[name])


@dataclass(frozen=True)
class Params(_Replace):
    """Everything physical: wheel radius ``r`` and half track ``l`` [m], both motors and both
    converters. Defaults are the paper's (§3.2)."""

    r: float = _D["r"]
    l: float = _D["l"]
    motor_r: Motor = field(default_factory=lambda: _motor("motor_r"))
    motor_l: Motor = field(default_factory=lambda: _motor("motor_l"))
    buck_r: Buck = field(default_factory=lambda: _buck("buck_r"))
    buck_l: Buck = field(default_factory=lambda: _buck("buck_l"))

    def __post_init__(self) -> None:
        _ddwmr.check_params(self)


_SW = _D["switched"]
_AV = _D["average"]


@dataclass(frozen=True)
class SwitchedGains(_Replace):
    """Gains of the switched hierarchy: K1 [1/s], K2 [1/m], K3 [1/s] (α = 1/K3), ζ1, ωn1
    [rad/s] (kp = 2ζ1ωn1, ki = ωn1²), Kp [A/V], Ki [A/(V·s)], and an optional hysteresis
    half-band [A] on the sliding surface (0 = the paper's law)."""

    K1: float = _SW[0]
    K2: float = _SW[1]
    K3: float = _SW[2]
    zeta1: float = _SW[3]
    wn1: float = _SW[4]
    Kp: float = _SW[5]
    Ki: float = _SW[6]
    hysteresis: float = _SW[7]

    def __post_init__(self) -> None:
        _ddwmr.check_switched_gains(self)


@dataclass(frozen=True)
class AverageGains(_Replace):
    """Gains of the average hierarchy: K1, K2, K3, ζ1, ωn1 as in :class:`SwitchedGains`, and
    a2 [1/s], ξ2, ωn2 [rad/s] giving β2 = a2 + 2ξ2ωn2, β1 = 2ξ2ωn2·a2 + ωn2², β0 = a2·ωn2²."""

    K1: float = _AV[0]
    K2: float = _AV[1]
    K3: float = _AV[2]
    zeta1: float = _AV[3]
    wn1: float = _AV[4]
    a2: float = _AV[5]
    xi2: float = _AV[6]
    wn2: float = _AV[7]

    def __post_init__(self) -> None:
        _ddwmr.check_average_gains(self)

    @property
    def betas(self) -> tuple[float, float, float]:
        """(β2, β1, β0)."""
        return tuple(_ddwmr.check_average_gains(self)[2:])  # type: ignore[return-value]


@dataclass(frozen=True)
class Trajectory:
    """Reference velocities as segments ``(t0, t1, v0, v1, w0, w1)``: over [t0, t1] v_ref
    blends v0→v1 and ω_ref blends w0→w1 with ψ of eq. 47 (equal ends hold). Contiguous,
    strictly increasing times; after the last segment its end values hold."""

    segments: tuple[SegmentTuple, ...]

    def __init__(self, segments: Iterable[Sequence[float]]) -> None:
        # The core checks the rows as given (6 real numbers each, not bools), then they are
        # kept as floats.
        object.__setattr__(self, "segments", tuple(segments))
        _ddwmr.check_trajectory(self)
        object.__setattr__(self, "segments", tuple(tuple(float(v) for v in s) for s in self.segments))

    @classmethod
    def paper(cls) -> Trajectory:
        """Table 1: the 16.8 s figure-eight."""
        return cls(_D["paper_segments"])

    @property
    def duration(self) -> float:
        """End of the last segment, s."""
        return self.segments[-1][1]


Quantity = Literal["R", "E"]
ConverterName = Literal["both", "right", "left"]


@dataclass(frozen=True)
class Event:
    """From time ``t`` [s] on, ``quantity`` ("R" load or "E" supply) of ``converter`` is
    ``scale`` × its nominal value (absolute, not cumulative). Validated by the core on
    construction: t finite and ≥ 0, an R factor > 0, an E factor ≥ 0 (0: supply lost)."""

    t: float
    quantity: Quantity
    scale: float
    converter: ConverterName = "both"

    def __post_init__(self) -> None:
        _ddwmr.check_event(self)


Rectifier = Literal["synchronous", "diode"]

#: Field names of :class:`PowerStage` after ``rectifier``, in the core's order.
_STAGE_FIELDS = ("R_on", "V_F", "R_D", "DCR", "ESR", "V_F_body", "R_D_body")


def _stage(name: str) -> dict[str, object]:
    rectifier, *values = _D[f"power_stage:{name}"]
    return {"rectifier": rectifier, **dict(zip(_STAGE_FIELDS, values, strict=True))}


@dataclass(frozen=True)
class PowerStage(_Replace):
    """The converters' power stage (both wheels): ``rectifier`` "synchronous" (low-side switch;
    ideal when the resistances are 0) or "diode" (MOSFET + freewheeling diode: discontinuous
    conduction at light load, located exactly inside the tick); MOSFET on-resistance ``R_on``
    [Ω]; freewheeling diode drop ``V_F`` [V] and resistance ``R_D`` [Ω]; inductor ``DCR`` [Ω];
    capacitor ``ESR`` [Ω]; the MOSFET's body diode ``V_F_body`` [V], ``R_D_body`` [Ω]. All ≥ 0.

    The default is :meth:`ideal` (the ideal converter of eq. 26–27, bit for bit);
    :meth:`prototype` is a diode Buck like the paper's, every value an assumption documented in
    docs/power-stage.md. With an ESR the output voltage ``v`` differs from the capacitor
    voltage ``vc``."""

    rectifier: Rectifier = "synchronous"
    R_on: float = 0.0
    V_F: float = 0.0
    R_D: float = 0.0
    DCR: float = 0.0
    ESR: float = 0.0
    V_F_body: float = 0.0
    R_D_body: float = 0.0

    def __post_init__(self) -> None:
        _ddwmr.check_power_stage(self)

    @classmethod
    def ideal(cls) -> PowerStage:
        """Synchronous, ideal switches, no parasitics (eq. 26–27)."""
        return cls(**_stage("ideal"))  # type: ignore[arg-type]

    @classmethod
    def prototype(cls) -> PowerStage:
        """A diode Buck like the paper's: IRF540N-class MOSFET, 1N5822-class Schottky, assumed
        DCR and ESR (docs/power-stage.md)."""
        return cls(**_stage("prototype"))  # type: ignore[arg-type]


Mount = Literal["motor", "wheel"]
SpeedSource = Literal["truth", "encoder"]
PoseSource = Literal["truth", "odometry"]


@dataclass(frozen=True)
class AdcChannel(_Replace):
    """One analog measurement path (both wheels' channels of a quantity): a sensor and its
    conditioning of ``gain`` [ADC volts per SI unit: V/V for a voltage probe, V/A for a current
    probe], then a bipolar ADC of ``bits`` over ±``full_scale`` [V at the ADC] (``bits = 0``: not
    quantised); ``offset`` and white Gaussian ``noise`` (σ) in SI units of the quantity, referred
    to the input. The controller reads round((x + offset + σ·n)/q)·q with q = 2·full_scale/(gain·2^bits),
    saturated at the ADC's codes (docs/model.md §9)."""

    bits: int = 16
    full_scale: float = 10.0
    gain: float = 1.0
    offset: float = 0.0
    noise: float = 0.0

    def __post_init__(self) -> None:
        _ddwmr.check_adc(self)


def _sensors(name: str) -> dict[str, object]:
    values = dict(_D[f"sensors:{name}"])
    for key in ("adc_v", "adc_i"):
        if values[key] is not None:
            values[key] = AdcChannel(**values[key])
    return values


@dataclass(frozen=True)
class Sensors(_Replace):
    """The measurement chain between the plant and the controller (docs/model.md §9); the
    metrics always use the true signals.

    - ``sample_delay``, ``actuation_delay``: whole base ticks (0–15); the controller at tick k
      sees the sample of t_(k−sample_delay), and its command is applied from
      t_(k+actuation_delay) (1: "sample at t_k, apply at t_(k+1)").
    - Encoders: ``counts_per_rev`` counts per revolution of their shaft after quadrature (None:
      exact wheel angles), on the ``mount`` "motor" shaft (behind the ``gear_ratio`` gearbox,
      motor revolutions per wheel revolution) or on the "wheel".
    - ``speed``: "truth", or "encoder": count differences over the speed level's period,
      filtered with time constant ``speed_filter`` [s] (0: no filter).
    - ``pose``: "truth" (an external tracker), or "odometry" from the measured wheel-angle
      increments with the plant's exact-arc update.
    - ``adc_v``, ``adc_i``: the output-voltage and inductor-current channels (None: exact).

    :meth:`ideal` (the default) is today's behaviour; :meth:`prototype` is the paper's hardware
    as far as it is described, every other value an assumption stated in docs/model.md §9."""

    sample_delay: int = 0
    actuation_delay: int = 0
    counts_per_rev: int | None = None
    mount: Mount = "motor"
    gear_ratio: float = 30.0
    speed: SpeedSource = "truth"
    speed_filter: float = 0.0
    pose: PoseSource = "truth"
    adc_v: AdcChannel | None = None
    adc_i: AdcChannel | None = None

    def __post_init__(self) -> None:
        for key in ("adc_v", "adc_i"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, AdcChannel):
                raise TypeError(f"{key} must be a ddwmr.AdcChannel or None, got {type(value).__name__}")
        _ddwmr.check_sensors(self)

    @classmethod
    def ideal(cls) -> Sensors:
        """No delays, exact signals: the controller reads the plant state."""
        return cls(**_sensors("ideal"))  # type: ignore[arg-type]

    @classmethod
    def prototype(cls) -> Sensors:
        """The paper's prototype: E6B2-CWZ6C encoders (1,000 P/R, 4,000 counts) on the motor
        shafts behind 30:1 gearboxes, filtered count-difference speeds and odometry, a
        DS1104-like 16-bit ADC behind P5200A and A622 probes, a one-tick actuation delay."""
        return cls(**_sensors("prototype"))  # type: ignore[arg-type]


#: Names of the built-in scenarios (the core's list).
BUILTIN_SCENARIOS: tuple[str, ...] = _ddwmr.BUILTIN_SCENARIOS


@dataclass(frozen=True)
class Scenario:
    """A trajectory and piecewise-constant R/E events (they perturb the plant only), and a
    ``name`` (a string with a visible character). Two events that set the same quantity of the
    same converter at the same time are rejected (their order would decide the result); a
    simulation applies the same rule per tick at its rate."""

    trajectory: Trajectory = field(default_factory=Trajectory.paper)
    events: tuple[Event, ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        object.__setattr__(self, "events", tuple(self.events))
        _ddwmr.check_scenario(self)

    @classmethod
    def builtin(cls, name: str) -> Scenario:
        """``nominal``, ``load-steps`` (Table 2) or ``supply-steps`` (Table 3)."""
        events = tuple(Event(t, q, s, c) for (t, q, s, c) in _ddwmr.builtin_events(name))  # type: ignore[arg-type]
        return cls(Trajectory.paper(), events, name)
