"""Offscreen drawings of SLIP strides (matplotlib, Agg backend)."""

from __future__ import annotations

import math

import numpy as np

from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import stride_trajectory

__all__ = ["render_stride"]


def render_stride(
    params: SlipParams,
    apex_speed: float,
    touchdown_angle: float | None,
    width: int = 480,
    height: int = 320,
) -> np.ndarray:
    """RGB image (height, width, 3) of one stride: mass path, leg at touchdown and
    lift-off, ground. With ``touchdown_angle=None``, the mass at its apex alone."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.08, 0.96, 0.84))
    l0 = params.rest_length
    y_apex = float(params.apex_height(apex_speed)) if math.isfinite(apex_speed) else l0
    title = f"apex {apex_speed:.3f} m/s"
    x_end = 1.5 * l0
    if touchdown_angle is None:
        ax.plot([0.0], [y_apex], "o", color="tab:blue", ms=14)
    else:
        tr = stride_trajectory(apex_speed, touchdown_angle, params, dt=2e-3)
        pos = tr.position
        ax.plot(pos[:, 0], pos[:, 1], "-", color="tab:gray", lw=1.5)
        if math.isfinite(tr.touchdown_time):
            for t_event, color in ((tr.touchdown_time, "tab:green"), (tr.liftoff_time, "tab:red")):
                if not math.isfinite(t_event):
                    continue
                i = int(np.argmin(np.abs(tr.t - t_event)))
                ax.plot([tr.foot_x, pos[i, 0]], [0.0, pos[i, 1]], "-", color=color, lw=3)
                ax.plot([pos[i, 0]], [pos[i, 1]], "o", color="tab:blue", ms=14)
        ax.plot([pos[-1, 0]], [pos[-1, 1]], "o", color="tab:blue", ms=10, alpha=0.5)
        x_end = max(x_end, float(pos[:, 0].max()) + 0.3 * l0)
        title += f", angle {math.degrees(touchdown_angle):.1f} deg -> {tr.status}"
        if tr.status == "ok":
            title += f", next apex {tr.next_apex_speed:.3f} m/s"
    ax.axhline(0.0, color="black", lw=2)
    ax.set_xlim(-0.3 * l0, x_end)
    ax.set_ylim(-0.05 * l0, max(y_apex, l0) * 1.2)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=8)
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return image
