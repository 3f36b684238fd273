"""Figures of the SLIP return maps, planar and spatial (PNG, matplotlib Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from slip_gym.io import atomic_path
from slip_gym.slip.analysis import fixed_points, max_touchdown_speed
from slip_gym.slip.analysis_3d import heading_multiplier, reachable_set_3d, steering_gain
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import return_map_codes
from slip_gym.slip.return_map_3d import return_map_3d_codes
from slip_gym.slip.status import STATUS_NAMES

__all__ = [
    "plot_heading_multiplier",
    "plot_reachable_set_3d",
    "plot_return_map",
    "plot_status_map",
    "plot_steering",
    "save_figure",
]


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


def plot_steering(
    params: SlipParams,
    speeds: tuple[float, ...] = (3.5, 4.0, 4.5, 5.0),
    angle_deg: float = 68.0,
    azimuth_max_deg: float = 20.0,
    samples: int = 161,
):
    """Heading change against leg azimuth at several apex speeds (one touchdown angle),
    with the steering gain ``G = d dtheta / d psi`` at ``psi = 0`` as a dashed tangent."""
    import matplotlib.pyplot as plt

    a = math.radians(angle_deg)
    psi = np.radians(np.linspace(-azimuth_max_deg, azimuth_max_deg, samples))
    fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=120)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(speeds)))
    for v, color in zip(speeds, colors, strict=True):
        _v1, dth, _codes = return_map_3d_codes(v, a, psi, params)
        gain = steering_gain(v, a, params)
        ax.plot(np.degrees(psi), np.degrees(dth), color=color, lw=1.8,
                label=f"{v:g} m/s: G = {gain:+.3f}")
        if math.isfinite(gain):
            ax.plot(np.degrees(psi), np.degrees(gain * psi), "--", color=color, lw=0.8)
    ax.axhline(0.0, color="black", lw=0.6)
    ax.axvline(0.0, color="black", lw=0.6)
    ax.set_xlabel(r"leg azimuth $\psi$ [deg, from the apex velocity, + left]")
    ax.set_ylabel(r"heading change $\Delta\theta$ [deg, + left]")
    ax.set_title(f"Steering of the spatial SLIP at {angle_deg:g} deg touchdown angle\n"
                 r"dashed: the tangent $G\,\psi$ with the steering gain "
                 r"$G = d\Delta\theta/d\psi$ at $\psi = 0$", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_reachable_set_3d(
    params: SlipParams,
    speed: float = 4.5,
    angle_range_deg: tuple[float, float] = (62.0, 74.0),
    azimuth_max_deg: float = 20.0,
    samples: int = 61,
):
    """The next apex ``(v', dtheta)`` reachable from one apex over the action box: the
    image of the grid lines of constant angle and of constant azimuth."""
    import matplotlib.pyplot as plt

    rs = reachable_set_3d(speed, params, math.radians(angle_range_deg[0]),
                          math.radians(angle_range_deg[1]), math.radians(azimuth_max_deg),
                          samples, samples)
    fig, ax = plt.subplots(figsize=(6.4, 5.0), dpi=120)
    ok = rs.status == 0
    v1 = np.where(ok, rs.next_apex_speed, np.nan)
    dth = np.degrees(np.where(ok, rs.heading_change, np.nan))
    sc = ax.scatter(v1.ravel(), dth.ravel(), c=np.degrees(rs.angle).ravel(), s=4,
                    cmap="viridis")
    for i in range(0, samples, max(1, samples // 6)):
        ax.plot(v1[i, :], dth[i, :], color="gray", lw=0.6)
        ax.plot(v1[:, i], dth[:, i], color="gray", lw=0.6, ls=":")
    fig.colorbar(sc, ax=ax, label="touchdown angle [deg]")
    ax.axvline(speed, color="black", lw=0.8, ls="--")
    ax.set_xlabel("next apex speed $v'$ [m/s]")
    ax.set_ylabel(r"heading change $\Delta\theta$ [deg]")
    failed = int((~ok).sum())
    ax.set_title(f"Reachable set from a {speed:g} m/s apex: {angle_range_deg[0]:g}-"
                 f"{angle_range_deg[1]:g} deg x +-{azimuth_max_deg:g} deg azimuth\n"
                 f"solid: constant angle, dotted: constant azimuth; {failed} of "
                 f"{ok.size} actions fail", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_heading_multiplier(
    params: SlipParams,
    speed_range: tuple[float, float] = (3.6, 5.2),
    angle_deg: float = 68.0,
    samples: int = 41,
):
    """Heading-error multiplier ``mu = delta' / delta`` over apex speed: neutral (1) with
    the azimuth measured from the velocity, ``1 - G`` with a world-fixed azimuth (both
    simulated; the line is ``1 - G`` from the steering gain)."""
    import matplotlib.pyplot as plt

    a = math.radians(angle_deg)
    v = np.linspace(*speed_range, samples)
    rel = [heading_multiplier(s, a, params) for s in v]
    fixed = [heading_multiplier(s, a, params, world_fixed=True) for s in v]
    gain = np.array([steering_gain(s, a, params) for s in v])
    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=120)
    ax.plot(v, 1.0 - gain, color="tab:red", lw=1.5, label="1 - G (steering gain)")
    ax.plot(v, fixed, "o", color="tab:red", ms=4, mfc="white",
            label="world-fixed azimuth (simulated)")
    ax.plot(v, rel, "s", color="tab:blue", ms=4, label="azimuth from the velocity (simulated)")
    ax.axhline(1.0, color="black", lw=0.8, ls="--")
    ax.set_xlabel("apex speed [m/s]")
    ax.set_ylabel(r"heading multiplier $\mu = \delta' / \delta$")
    ax.set_title(f"Propagation of a heading error over one stride ({angle_deg:g} deg, "
                 f"psi = 0)\n> 1: the error grows (unstable)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
