"""The figure of a 3-D follow: the route and the sensor's path in 3-D with its axis, and the errors along it."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def follow_trajectory_3d(route: np.ndarray, tips: np.ndarray, axes: np.ndarray, progress: np.ndarray,
                         errors: dict[str, np.ndarray], title: str, every: int = 4, tick_mm: float = 8.0) -> plt.Figure:
    """The route and contacts (m, drawn in mm) in 3-D with the sensor axis every ``every`` contacts as a tick of
    ``tick_mm``, beside each error (already in its display unit, keyed by its label) against the progress (m)."""
    route_mm, tips_mm = np.asarray(route) * 1e3, np.asarray(tips) * 1e3
    fig = plt.figure(figsize=(12, 5.5), constrained_layout=True)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*route_mm.T, color="0.2", lw=2, label="route")
    ax.plot(*tips_mm.T, ".-", color="tab:blue", ms=3, lw=0.8, label="pad tip")
    shown = np.arange(0, len(tips_mm), max(1, int(every)))
    ax.quiver(*tips_mm[shown].T, *(np.asarray(axes)[shown] * tick_mm).T, color="tab:red", lw=0.8,
              label="sensor axis")
    ax.plot(*tips_mm[0], "o", color="tab:green", ms=8, label="start")
    ax.plot(*tips_mm[-1], "s", color="tab:orange", ms=8, label="end")
    span = np.ptp(np.vstack([route_mm, tips_mm]), axis=0)
    ax.set_box_aspect(np.maximum(span, 0.3 * span.max()))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(title, fontsize=9)
    panel = fig.add_subplot(1, 2, 2)
    for label, values in errors.items():
        panel.plot(np.asarray(progress) * 1e3, values, ".-", ms=3, lw=0.8, label=label)
    panel.axhline(0.0, color="0.5", lw=0.5)
    panel.set_xlabel("progress along the route (mm)")
    panel.set_ylabel("true error")
    panel.legend(fontsize=8)
    return fig
