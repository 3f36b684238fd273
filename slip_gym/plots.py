"""Figures of the SLIP return map (PNG, matplotlib Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from slip_gym.io import atomic_path
from slip_gym.slip.analysis import fixed_points, max_touchdown_speed
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map_codes
from slip_gym.slip.status import STATUS_NAMES

__all__ = ["plot_return_map", "plot_status_map", "save_figure"]


def save_figure(fig, path: str | Path) -> Path:
    """Save atomically (temp file, then rename) and close the figure."""
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=fig.dpi)
    plt.close(fig)
    return path


def plot_return_map(
    params: SlipParams,
    angles_deg: tuple[float, ...] = (62, 65, 68, 71, 74),
    speed_range: tuple[float, float] = (2.0, 6.0),
    samples: int = 600,
):
    """Next apex speed against apex speed for several touchdown angles, with the identity
    line and the fixed points marked (filled: stable, open: unstable)."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=120)
    v = np.linspace(*speed_range, samples)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(angles_deg)))
    for deg, color in zip(angles_deg, colors, strict=True):
        a = math.radians(deg)
        v_next, _ = return_map_codes(v, a, params)
        ax.plot(v, v_next, color=color, lw=1.8, label=f"{deg:g} deg")
        for fp in fixed_points(a, params, (speed_range[0], min(speed_range[1],
                                           max_touchdown_speed(a, params)))):
            ax.plot(fp.speed, fp.speed, "o", color=color, ms=7,
                    mfc=color if fp.stable else "white")
    ax.plot(speed_range, speed_range, "k--", lw=1, label="identity $v_{n+1}=v_n$")
    ax.set_xlim(*speed_range)
    ax.set_ylim(0.0, speed_range[1])
    ax.set_xlabel("apex speed $v_n$ [m/s]")
    ax.set_ylabel("next apex speed $v_{n+1}$ [m/s]")
    ax.set_title(
        f"SLIP apex return map (m={params.mass:g} kg, k={params.stiffness / 1000:g} kN/m, "
        f"E={params.energy:g} J)\nfilled: stable fixed point, open: unstable",
        fontsize=9,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def plot_status_map(
    params: SlipParams,
    speed_range: tuple[float, float] = (0.5, 6.6),
    angle_range_deg: tuple[float, float] = (40.0, 90.0),
    samples: int = 300,
):
    """Stride outcome over (apex speed, touchdown angle)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    v = np.linspace(*speed_range, samples)
    a = np.radians(np.linspace(*angle_range_deg, samples))
    V, A = np.meshgrid(v, a)
    _, codes = return_map_codes(V, A, params)
    colors = ["#2ca02c", "#7f7f7f", "#d62728", "#ff7f0e", "#9467bd", "#000000"]
    fig, ax = plt.subplots(figsize=(7.6, 5.0), dpi=120)
    ax.pcolormesh(v, np.degrees(a), codes, cmap=ListedColormap(colors), vmin=-0.5, vmax=5.5,
                  shading="nearest")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in colors]
    present = set(np.unique(codes).tolist())
    ax.legend([h for i, h in enumerate(handles) if i in present],
              [n for i, n in enumerate(STATUS_NAMES) if i in present], fontsize=8,
              loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_xlabel("apex speed [m/s]")
    ax.set_ylabel("touchdown angle [deg from horizontal]")
    ax.set_title("stride outcome", fontsize=9)
    fig.tight_layout()
    return fig
