"""plot.py on synthetic traces: a real PNG of the expected size, event shading,
and the duty-cycle helper."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
from ddwmr import plot

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TABLE_2 = [(3.0, "R", 0.09, "both"), (8.0, "R", 1.0, "both"), (13.0, "R", 0.09, "both")]


def synthetic_trace(
    offset: float, n: int = 4_000, seconds: float = 16.8, raw_u: bool = False
) -> dict[str, np.ndarray]:
    """A figure-eight-ish trace with the keys of Simulation.run() (+ duty/zoom)."""
    t = np.linspace(0.0, seconds, n)
    s = 2 * np.pi * t / seconds
    tr = {
        "t": t,
        "x_ref": np.sin(s),
        "y_ref": np.sin(s) * np.cos(s),
        "phi_ref": 0.9 * np.sin(s),
    }
    tr["x"] = tr["x_ref"] + offset
    tr["y"] = tr["y_ref"] - offset
    tr["phi"] = tr["phi_ref"] + offset
    for side, sign in (("r", 1.0), ("l", -1.0)):
        tr[f"omega_{side}_ref"] = 4 + sign * 3 * np.sin(s)
        tr[f"omega_{side}"] = tr[f"omega_{side}_ref"] + offset * np.cos(5 * s)
        tr[f"v_{side}_ref"] = 10 + sign * 4 * np.sin(s)
        tr[f"v_{side}"] = tr[f"v_{side}_ref"] + offset
        tr[f"i_{side}"] = 0.2 + 0.05 * np.sin(9 * s)
        tr[f"ia_{side}"] = tr[f"i_{side}"]
        duty = tr[f"v_{side}"] / 28
        rng = np.random.default_rng(1)
        tr[f"u_{side}"] = (rng.random(n) < duty).astype(float)
        if not raw_u:
            tr[f"duty_{side}"] = duty
    if not raw_u:
        tz = 4.0 + np.arange(100) / 50_000
        tr["zoom_t"] = tz
        tr["zoom_u_r"] = (np.arange(100) % 7 < 3).astype(float)
        tr["zoom_u_l"] = (np.arange(100) % 5 < 3).astype(float)
    return tr


def check_png(path: Path) -> np.ndarray:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 20_000
    image = mpimg.imread(path)
    assert image.shape[:2] == (1600, 1400)  # 14 x 16 in at 100 dpi
    return image


def test_comparison_figure_is_a_real_png(tmp_path: Path) -> None:
    path = tmp_path / "load-steps.png"
    traces = {"switched": synthetic_trace(0.01), "average": synthetic_trace(0.05)}
    assert plot.plot_comparison(traces, TABLE_2, path, title="load-steps") == path
    image = check_png(path)
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_single_controller_raw_u_and_event_objects(tmp_path: Path) -> None:
    class Event:  # duck-typed like ddwmr.Event
        def __init__(self, t: float, quantity: str, scale: float, converter: str) -> None:
            self.t, self.quantity, self.scale, self.converter = t, quantity, scale, converter

    path = tmp_path / "one.png"
    events = [Event(3.0, "E", 0.65, "left"), {"t": 8.0, "quantity": "E", "scale": 1.0, "converter": "left"}]
    plot.plot_comparison({"switched": synthetic_trace(0.0, raw_u=True)}, events, path)
    check_png(path)


def test_no_traces_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="at least one trace"):
        plot.plot_comparison({}, [], tmp_path / "x.png")


def test_active_intervals_follow_absolute_scales() -> None:
    assert plot.active_intervals(TABLE_2, ("right", "left"), 16.8) == [
        (3.0, 8.0, "R×0.09"),
        (13.0, 16.8, "R×0.09"),
    ]
    # A run that ends at 10 s does not shade past its end, nor the step at 13 s.
    assert plot.active_intervals(TABLE_2, ("right",), 10.0) == [(3.0, 8.0, "R×0.09")]


def test_active_intervals_per_converter() -> None:
    events = [(1.0, "E", 0.65, "left"), (2.0, "R", 0.5, "right"), (4.0, "E", 1.0, "left")]
    assert plot.active_intervals(events, ("right",), 5.0) == [(2.0, 5.0, "R×0.5")]
    assert plot.active_intervals(events, ("left",), 5.0) == [(1.0, 4.0, "E×0.65")]
    assert plot.active_intervals(events, ("right", "left"), 5.0) == [
        (1.0, 2.0, "E_l×0.65"),
        (2.0, 4.0, "R_r×0.5, E_l×0.65"),
        (4.0, 5.0, "R_r×0.5"),
    ]
    assert plot.active_intervals([], ("right",), 5.0) == []


def test_moving_mean() -> None:
    u = np.tile([1.0, 0.0, 0.0, 0.0], 50)
    assert np.allclose(plot.moving_mean(u, 8)[8:-8], 0.25)
    # Ends are averaged over the samples that exist, not padded with zeros.
    assert plot.moving_mean(np.ones(10), 4).tolist() == [1.0] * 10
    assert plot.moving_mean(np.array([2.0, 4.0]), 1).tolist() == [2.0, 4.0]
    assert plot.moving_mean(np.array([]), 5).size == 0
