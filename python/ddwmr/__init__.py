"""ddwmr: the hierarchical tracking controller of a differential-drive robot with DC motors fed
by Buck converters (kinematic → flatness → sliding-mode/PI or average + sigma-delta), on a Rust
core. SI units; index/suffix ``_r`` = right wheel, ``_l`` = left; angles in rad.

The value classes (:mod:`ddwmr.config`) are frozen dataclasses validated by the core on
construction (invalid values raise :class:`ConfigError`, a ``ValueError`` naming the parameter
and the value); the classes that step, :class:`Simulation` and :class:`Plant`
(:mod:`ddwmr.simulation`), are the compiled core. :mod:`ddwmr.experiment` runs experiments
(sampled traces, metrics, ensembles) from scenario specs.
"""

from __future__ import annotations

from . import _ddwmr, laws, metrics, realtime
from ._ddwmr import ConfigError, Record
from .config import (
    BUILTIN_SCENARIOS,
    AdcChannel,
    AverageGains,
    Buck,
    Event,
    Motor,
    Params,
    PowerStage,
    Scenario,
    Sensors,
    SwitchedGains,
    Trajectory,
)
from .simulation import Plant, Simulation, Trace

__version__: str = _ddwmr.__version__

__all__ = [
    "AdcChannel",
    "AverageGains",
    "BUILTIN_SCENARIOS",
    "Buck",
    "ConfigError",
    "Event",
    "Motor",
    "Params",
    "Plant",
    "PowerStage",
    "Record",
    "Scenario",
    "Sensors",
    "Simulation",
    "SwitchedGains",
    "Trace",
    "Trajectory",
    "__version__",
    "laws",
    "metrics",
    "realtime",
]
