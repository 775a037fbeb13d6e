"""The classes that step: :class:`Simulation` (the closed loop) and :class:`Plant` (the open-loop
plant), thin Python faces of the compiled core with the documented defaults."""

from __future__ import annotations

from typing import Literal

import numpy as np

from . import _ddwmr
from .config import AverageGains, Params, PowerStage, Scenario, Sensors, SwitchedGains

__all__ = ["Plant", "Simulation", "Trace"]

#: A trace: signal name → 1-D array, all of one length.
Trace = dict[str, np.ndarray]


class Simulation(_ddwmr.Simulation):
    """The closed loop: reference robot → hierarchy → plant, one base tick per :meth:`step`.

    The controller designs itself from ``params`` (nominal); scenario events perturb only the
    plant, whose parameters are ``truth`` (default: ``params``) and whose converters have the
    ``power_stage`` (default :meth:`PowerStage.ideal`; the controller never sees it). The
    controller reads the plant through ``sensors`` (default :meth:`Sensors.ideal`: the state
    itself), whose noise is drawn from ``seed`` (the same seed gives the same run); the trace's
    ``*_meas`` columns hold what it saw, the metrics use the truth.
    ``rates_hz`` = (high, medium, low) level rates, each dividing ``rate_hz``; ``td`` is the
    dirty-derivative time constant; ``omega_ref_dot`` = "dirty" or "analytic" (eq. 5). Metrics
    accumulate from ``metrics_from`` seconds on. ``precision`` = "f64" (the default) or "f32":
    the controller and its reference robot in single precision, as on a Cortex-M4F (the plant,
    the records' reference pose and the metrics stay double precision; docs/model.md §10).
    """

    controller: str
    scenario: Scenario

    def __new__(
        cls,
        controller: Literal["switched", "average"] = "switched",
        scenario: Scenario | str | None = None,
        params: Params | None = None,
        gains: SwitchedGains | AverageGains | None = None,
        plant: Literal["coupled", "design"] = "coupled",
        rate_hz: float = 50_000,
        initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        truth: Params | None = None,
        td: float | None = None,
        omega_ref_dot: Literal["dirty", "analytic"] = "dirty",
        rates_hz: tuple[float, float, float] | None = None,
        metrics_from: float = 2.0,
        power_stage: PowerStage | None = None,
        sensors: Sensors | None = None,
        seed: int = 0,
        precision: Literal["f64", "f32"] = "f64",
    ) -> Simulation:
        if scenario is None:
            scenario = Scenario.builtin("nominal")
        elif isinstance(scenario, str):
            scenario = Scenario.builtin(scenario)
        elif not isinstance(scenario, Scenario):
            raise TypeError(
                f"scenario must be a ddwmr.Scenario, a built-in scenario's name or None, got {type(scenario).__name__}"
            )
        if gains is None:
            gains = AverageGains() if controller == "average" else SwitchedGains()
        expected = AverageGains if controller == "average" else SwitchedGains
        if controller in ("switched", "average") and not isinstance(gains, expected):
            raise TypeError(f"gains for controller={controller!r} must be {expected.__name__}")
        # Numbers go to the core as given: it rejects a bool (True is not 1 Hz) and names the
        # parameter of anything that is not a number.
        self = super().__new__(
            cls, controller, scenario, Params() if params is None else params, gains, plant, rate_hz,
            initial_pose, truth, td, omega_ref_dot, rates_hz, metrics_from, _checked_stage(power_stage),
            _checked_sensors(sensors), _checked_seed(seed),
            precision,
        )
        self.controller = controller
        self.scenario = scenario
        return self

    def __init__(self, *args: object, **kwargs: object) -> None:
        """Arguments are taken by ``__new__``."""

    def __repr__(self) -> str:
        return (
            f"Simulation(controller={self.controller!r}, scenario={self.scenario.name!r}, "
            f"rate_hz={1.0 / self.dt:g}, precision={self.precision!r}, tick={self.tick})"
        )


class Plant(_ddwmr.Plant):
    """The open-loop plant (both wheel drive trains and the pose), exact ZOH of held switch
    states, with the converters' ``power_stage`` (default ideal). :meth:`run` takes an (n, 2)
    float64 array of switch states and returns n + 1 samples, the current state first; ``v_*``
    is the output voltage, ``vc_*`` the capacitor's (they differ with an ESR). A fractional
    switch state averages in a synchronous stage and is a PWM pulse (on for u·dt at the start of
    the tick) in a diode stage. :meth:`set_state` sets the wheels' states."""

    def __new__(
        cls,
        model: Literal["coupled", "design"] = "coupled",
        params: Params | None = None,
        rate_hz: float = 50_000,
        initial_pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
        *,
        power_stage: PowerStage | None = None,
    ) -> Plant:
        return super().__new__(
            cls, model, Params() if params is None else params, rate_hz, initial_pose, _checked_stage(power_stage)
        )

    def __init__(self, *args: object, **kwargs: object) -> None:
        """Arguments are taken by ``__new__``."""


def _checked_sensors(sensors: object) -> Sensors | None:
    if sensors is not None and not isinstance(sensors, Sensors):
        raise TypeError(f"sensors must be a ddwmr.Sensors or None, got {type(sensors).__name__}")
    return sensors


def _checked_seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64), got {seed!r}")
    return seed


def _checked_stage(stage: object) -> PowerStage | None:
    if stage is not None and not isinstance(stage, PowerStage):
        raise TypeError(f"power_stage must be a ddwmr.PowerStage or None, got {type(stage).__name__}")
    return stage
