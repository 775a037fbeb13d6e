"""Tracking metrics of docs/model.md §7 on any trace (computed by the core's accumulator).

Over t ≥ ``t_start`` (2 s by default): position error ‖(x*−x, y*−y)‖ RMS and max [m], heading
error |wrap(φ*−φ)| max [rad], wheel-speed error RMS |ω_j − ω_j*| [rad/s], voltage error RMS
|v_j − ϑ_j| [V], switching frequency = transitions of u_j / 2 / duration [Hz]; the end
position error is the last sample's. On a decimated trace the switching frequency undercounts:
use :meth:`ddwmr.Simulation.metrics`, accumulated at the full rate, for that.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from . import _ddwmr

#: Metric names with their units.
UNITS: dict[str, str] = {
    "pos_err_rms": "m",
    "pos_err_max": "m",
    "pos_err_end": "m",
    "heading_err_max": "rad",
    "omega_err_rms_r": "rad/s",
    "omega_err_rms_l": "rad/s",
    "v_err_rms_r": "V",
    "v_err_rms_l": "V",
    "switch_freq_r": "Hz",
    "switch_freq_l": "Hz",
}

_NEEDED = (
    "t", "x", "y", "phi", "x_ref", "y_ref", "phi_ref", "omega_r", "omega_l", "omega_r_ref", "omega_l_ref",
    "v_r", "v_l", "v_r_ref", "v_l_ref", "u_r", "u_l",
)


def compute(trace: Mapping[str, np.ndarray], t_start: float = 2.0) -> dict[str, float]:
    """Metrics of a closed-loop trace (signal name → 1-D array, all the same length)."""
    missing = [k for k in _NEEDED if k not in trace]
    if missing:
        raise KeyError(f"trace lacks {', '.join(missing)}")
    cols = {k: np.ascontiguousarray(trace[k], dtype=np.float64).reshape(-1) for k in _NEEDED}
    out: dict[str, float] = _ddwmr.compute_metrics(cols, t_start=t_start)
    return out


__all__ = ["UNITS", "compute"]
