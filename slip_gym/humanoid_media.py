"""Video, plots, the viewer and a summary of a G1 run, for ``slip-gym run-humanoid``, the
humanoid envs and the humanoid benchmarks.

:class:`VideoRecorder` is called with the loop (anything with MuJoCo ``data``: a
:class:`~slip_gym.controllers.g1_loop.G1Loop` or a runner) at each frame and writes an
mp4; :class:`LiveViewer` shows a run in MuJoCo's passive viewer in simulated time;
:func:`plot_run` draws a stand or hop run from its log, :func:`plot_strides` a run's
strides from their ``info``; :func:`summarise` gives a run's figures. MuJoCo, imageio,
Pillow and matplotlib are imported when first used, so importing this module costs
nothing.

Headless machines: MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` when it is first
imported, GLFW where the variable is not set, and GLFW needs a display.
:func:`select_gl_backend` sets ``MUJOCO_GL`` to the first of :data:`GL_BACKENDS` that
opens a context on a Linux machine without a display where it is not set; the humanoid
envs call it when made with an offscreen render mode, ``run-humanoid --video`` before it
simulates (where MuJoCo was imported before, its renderer is pointed at the chosen
backend). Where none opens, :func:`offscreen_renderer` raises
:class:`RenderingUnavailableError`, whose one-line message names the variable.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.io import atomic_path
from slip_gym.plots import save_figure

__all__ = ["GL_BACKENDS", "LiveViewer", "RenderingUnavailableError", "VideoRecorder",
           "draw_caption", "follow_pelvis", "has_display", "offscreen_renderer", "plot_run",
           "plot_steering", "plot_strides", "select_gl_backend", "summarise"]

_GL_HINT = ("set MUJOCO_GL=egl (a GPU or Mesa's EGL) or MUJOCO_GL=osmesa (software "
            "rendering) before starting")

#: the offscreen backends :func:`select_gl_backend` tries, in this order
GL_BACKENDS = ("egl", "osmesa")
#: what a probe runs in a fresh interpreter: open an 8 x 8 context and make it current
_PROBE = "import mujoco; c = mujoco.GLContext(8, 8); c.make_current(); c.free()"
#: seconds a probe may take (importing MuJoCo, loading the GL library)
_PROBE_TIMEOUT = 60.0
#: the backends probed in this process and whether each opened a context
_probed: dict[str, bool] = {}


class RenderingUnavailableError(OSError):
    """MuJoCo cannot open an OpenGL context on this machine; the message says which
    ``MUJOCO_GL`` backend to set, or that the viewer needs a display."""


def has_display() -> bool:
    """Whether GLFW can reach a display: anywhere but Linux, or ``DISPLAY`` or
    ``WAYLAND_DISPLAY`` set."""
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _opens(backend: str) -> bool:
    """Whether MuJoCo opens an OpenGL context with ``MUJOCO_GL=backend``, tried in a
    fresh interpreter (a failed backend can take its process down or leave PyOpenGL
    bound to its platform); remembered for the process."""
    if backend not in _probed:
        env = {**os.environ, "MUJOCO_GL": backend}
        env.pop("PYOPENGL_PLATFORM", None)
        try:
            proc = subprocess.run([sys.executable, "-c", _PROBE], env=env,
                                  capture_output=True, timeout=_PROBE_TIMEOUT)
            _probed[backend] = proc.returncode == 0
        except (OSError, subprocess.TimeoutExpired):
            _probed[backend] = False
    return _probed[backend]


#: MuJoCo's modules that pick the OpenGL context class from ``MUJOCO_GL`` when imported
#: (MuJoCo 3: ``mujoco.gl_context``; 4: ``mujoco.rendering.classic.gl_context``, which the
#: former then re-exports)
_GL_CONTEXT_MODULES = ("mujoco.rendering.classic.gl_context", "mujoco.gl_context")


def select_gl_backend() -> str | None:
    """``MUJOCO_GL`` for offscreen rendering: where it is not set, on a Linux machine
    without a display, set to the first of :data:`GL_BACKENDS` that opens a context.
    MuJoCo reads the variable when it is imported; where it was imported already (with
    GLFW, which cannot render without a display), its context modules are imported again
    so that its renderer uses the chosen backend. Returns the variable as it then is,
    None where it stays unset (GLFW; :func:`offscreen_renderer` then says what to set
    where GLFW cannot render). Call it only where something will be rendered: a probe
    costs about half a second."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    if has_display():
        return None
    for backend in GL_BACKENDS:
        if _opens(backend):
            os.environ["MUJOCO_GL"] = backend
            _rebind_gl_context()
            return backend
    return None


def _rebind_gl_context() -> None:
    """Where MuJoCo was imported before ``MUJOCO_GL`` was set: its context modules (and
    ``mujoco.GLContext``) again, now on the variable's backend."""
    import importlib

    mujoco = sys.modules.get("mujoco")
    if mujoco is None:
        return
    for name in _GL_CONTEXT_MODULES:
        module = sys.modules.get(name)
        if module is not None:
            importlib.reload(module)
            if hasattr(module, "GLContext"):
                mujoco.GLContext = module.GLContext


def offscreen_renderer(model: Any, height: int, width: int) -> Any:
    """A ``mujoco.Renderer`` of ``height`` x ``width`` pixels for ``model``, or
    :class:`RenderingUnavailableError` naming the ``MUJOCO_GL`` backend to set where
    none can be opened (a machine without a display where neither backend of
    :data:`GL_BACKENDS` opens, a backend whose library is missing)."""
    select_gl_backend()
    backend = os.environ.get("MUJOCO_GL", "").strip().lower()
    if backend in ("", "glfw") and not has_display():
        why = (f" and neither {' nor '.join(GL_BACKENDS)} opens an OpenGL context here"
               if not backend else "")
        raise RenderingUnavailableError(
            f"MuJoCo cannot render offscreen: MUJOCO_GL is {backend or 'not set'} (GLFW, "
            f"which needs a display), there is no display (DISPLAY is not set){why}; "
            f"{_GL_HINT}"
        )
    import mujoco

    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # MuJoCo's and PyOpenGL's errors share no base class
        raise RenderingUnavailableError(
            f"MuJoCo cannot open an OpenGL context with MUJOCO_GL={backend or 'glfw'} "
            f"({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}); "
            f"{_GL_HINT}"
        ) from err


class VideoRecorder:
    """Frames of a run through MuJoCo's offscreen renderer, a camera following the pelvis.

    ``caption(loop) -> str``, when given, is drawn in the top-left corner of each frame
    (e.g. the CoM speed and the target).
    """

    def __init__(self, model: Any, width: int = 640, height: int = 480,
                 caption: Any = None) -> None:
        self.renderer = offscreen_renderer(model, height, width)
        self.camera = free_camera(2.2)
        self.caption = caption
        self.frames: list[np.ndarray] = []

    def __call__(self, loop: Any) -> None:
        follow_pelvis(self.camera, loop.data)
        self.renderer.update_scene(loop.data, camera=self.camera)
        frame = self.renderer.render().copy()
        if self.caption is not None:
            frame = draw_caption(frame, self.caption(loop))
        self.frames.append(frame)

    def save(self, path: Path, fps: float = 30.0) -> Path:
        import imageio.v2 as imageio

        with atomic_path(path) as tmp, imageio.get_writer(
                tmp, fps=fps, codec="libx264", quality=7, macro_block_size=1) as writer:
            for frame in self.frames:
                writer.append_data(frame)
        return path


def follow_pelvis(camera: Any, data: Any) -> None:
    """Point ``camera`` (a free ``mujoco.MjvCamera``) at the pelvis of ``data`` (its
    floating base, ``qpos[:3]``) seen from 0.55 m above the floor."""
    pelvis = data.qpos[:3]
    camera.lookat[:] = [pelvis[0], pelvis[1], 0.55]


def free_camera(distance: float) -> Any:
    """A free ``mujoco.MjvCamera`` at ``distance`` [m], from the front left (azimuth
    135 deg) and 12 deg above, as the humanoid's frames and the viewer show it."""
    import mujoco

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance = distance
    camera.azimuth = 135.0
    camera.elevation = -12.0
    return camera


class LiveViewer:
    """MuJoCo's passive viewer (``mujoco.viewer.launch_passive``, GLFW: it needs a
    display) on ``model``, its camera following the pelvis as the humanoid's frames do.

    :meth:`show` copies a state into the viewer's own ``MjData`` (the simulation's data
    is never handed to the viewer, so neither the viewer nor a mouse drag in it changes
    the run) and paces the caller in simulated time: it returns once as much wall-clock
    time has passed since the first frame as simulated time (a simulation slower than
    real time is shown as it comes). Closing the window stops the showing, not the run.

    Raises:
        RenderingUnavailableError: no display (``DISPLAY`` not set), or GLFW cannot
            open the window.
    """

    #: seconds to wait for the viewer's window to open
    OPEN_TIMEOUT = 30.0

    def __init__(self, model: Any) -> None:
        if not has_display():
            raise RenderingUnavailableError(
                "render_mode='human' opens MuJoCo's viewer, which needs a display and DISPLAY "
                "is not set (run under a desktop or xvfb-run, or record with "
                "render_mode='rgb_array_list')")
        import glfw
        import mujoco
        import mujoco.viewer

        if not glfw.init():
            raise RenderingUnavailableError(
                f"render_mode='human': GLFW cannot open the display "
                f"DISPLAY={os.environ.get('DISPLAY', '')!r} for MuJoCo's viewer")
        self.mujoco = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        before = set(threading.enumerate())
        handles: list[Any] = []
        # launch_passive waits for the window, forever where the viewer's thread fails
        opener = threading.Thread(target=lambda: handles.append(mujoco.viewer.launch_passive(
            model, self.data, show_left_ui=False, show_right_ui=False)), daemon=True)
        opener.start()
        opener.join(self.OPEN_TIMEOUT)
        if not handles:
            raise RenderingUnavailableError(
                f"render_mode='human': MuJoCo's viewer did not open a window within "
                f"{self.OPEN_TIMEOUT:g} s (DISPLAY={os.environ.get('DISPLAY', '')!r})")
        self.handle = handles[0]
        self._threads = [t for t in threading.enumerate() if t not in before and t is not opener]
        camera = free_camera(2.4)
        with self.handle.lock():
            for name in ("type", "distance", "azimuth", "elevation"):
                setattr(self.handle.cam, name, getattr(camera, name))
        self._origin: tuple[float, float] | None = None

    def is_running(self) -> bool:
        """Whether the window is open."""
        return self.handle.is_running()

    def restart_clock(self) -> None:
        """Pace the next :meth:`show` as a first frame (a new episode from time 0)."""
        self._origin = None

    def show(self, data: Any, sim_time: float, pace: bool = True) -> None:
        """Show the state ``data`` (of this viewer's model) at ``sim_time`` [s]; with
        ``pace``, first wait until the wall clock has caught up with it."""
        if not self.handle.is_running():
            return
        if pace:
            now = time.perf_counter()
            if self._origin is None or sim_time < self._origin[1]:
                self._origin = (now, sim_time)
            delay = self._origin[0] + (sim_time - self._origin[1]) - now
            if delay > 0.0:
                time.sleep(delay)
            elif delay < -0.1:  # slower than real time: show it as it comes
                self._origin = (now, sim_time)
        with self.handle.lock():
            self.mujoco.mj_copyData(self.data, self.model, data)
            follow_pelvis(self.handle.cam, self.data)
        self.handle.sync()

    def close(self) -> None:
        """Close the window and wait (up to 10 s) for the viewer's threads to end: an
        interpreter that exits while they still draw can crash."""
        self.handle.close()
        for thread in self._threads:
            thread.join(10.0)


def draw_caption(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` with ``text`` in white on a dark band at its top-left corner."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=max(frame.shape[0] // 24, 10))
    left, top, right, bottom = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((left - 6, top - 4, right + 6, bottom + 4), fill=(20, 20, 20))
    draw.text((10, 8), text, fill=(255, 255, 255), font=font)
    return np.asarray(image)


def plot_run(loop: Any, log: Any, path: Path, title: str = "") -> Path:
    """Top: CoM height against the SLIP stance reference (hop) or the CoM error to its
    target with the push window (stand); middle: sole normal forces; bottom: measured
    both-feet-off intervals and the controller's flight phases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = log.as_arrays()
    t = a["t"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True, dpi=110,
                             gridspec_kw={"height_ratios": [3, 2, 1]})
    ax = axes[0]
    if loop.mode == "stand":
        error_mm = (a["com"] - loop.stand_target) * 1e3
        for i, axis in enumerate("xyz"):
            ax.plot(t, error_mm[:, i], label=f"CoM {axis} - target", lw=1.2)
        for k, (start, stop, _) in enumerate(loop.push_windows):
            ax.axvspan(start, stop, color="C3", alpha=0.25, label="push" if k == 0 else None)
        ax.set_ylabel("CoM error [mm]")
        ax.legend(loc="upper right", fontsize=8)
    else:
        ax.plot(t, a["com"][:, 2], label="robot CoM height", color="C0", lw=1.2)
        ax.plot(t, a["com_ref"][:, 2], label="SLIP stance reference", color="C3", lw=1.2,
                ls="--")
        ax.axhline(loop.config.slip.rest_length, color="0.5", lw=0.8, ls=":",
                   label="SLIP rest length $l_0$")
        ax.set_ylabel("height above floor [m]")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title or f"G1, mode {loop.mode}")
    ax = axes[1]
    ax.plot(t, a["force"][:, 0], label="left sole", lw=0.8)
    ax.plot(t, a["force"][:, 1], label="right sole", lw=0.8)
    ax.set_ylabel("normal force [N]")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    airborne = (a["force"][:, 0] <= 0.0) & (a["force"][:, 1] <= 0.0)
    ax.fill_between(t, 0, airborne.astype(float), step="post", color="C2", alpha=0.6,
                    label="both feet off (measured)")
    ax.plot(t, 1.0 - a["mode"], color="k", lw=0.8, drawstyle="steps-post",
            label="controller flight")
    ax.set_yticks([0, 1])
    ax.set_yticklabels(["stance", "flight"])
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def summarise(loop: Any, log: Any) -> dict[str, float]:
    """A few figures of a run: duration, fall, QP failures, solve time, real-time factor.

    Wall-clock figures include any time the process waited for a shared core; the
    ``_cpu`` figures count only this process's CPU time (one core, unshared)."""
    a = log.as_arrays()
    sim_time = float(a["t"][-1]) if len(a["t"]) else 0.0
    solve = a["solve_time"] * 1e3
    solve_cpu = a["solve_cpu_time"] * 1e3
    return {
        "simulated_s": sim_time,
        "fell": bool(log.fell),
        "qp_failures": int(loop.wbc.failures),
        "solve_ms_median": float(np.median(solve)),
        "solve_ms_p99": float(np.percentile(solve, 99)),
        "solve_cpu_ms_median": float(np.median(solve_cpu)),
        "solve_cpu_ms_p99": float(np.percentile(solve_cpu, 99)),
        "real_time_factor": sim_time / log.wall_time if log.wall_time > 0 else float("nan"),
        "real_time_factor_cpu": sim_time / log.cpu_time if log.cpu_time > 0 else float("nan"),
        "peak_torque_ratio": float(np.max(np.abs(a["tau"]) / loop.limits)),
    }


def plot_strides(rows: list[dict], path: Path, title: str) -> Path:
    """Target, robot and SLIP-predicted next apex speed per stride of a run (the ``info``
    dicts of ``HumanoidRun-v*``), under ``title`` (the env and the agent that ran)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = range(1, len(rows) + 1)
    fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
    ax.step(n, [r["target_speed"] for r in rows], "k--", where="mid", label="target")
    ax.plot(n, [r["next_apex_speed"] for r in rows], "o-", label="robot next apex speed")
    ax.plot(n, [r["slip_prediction"] for r in rows], "x", label="SLIP prediction")
    ax.set_xlabel("stride")
    ax.set_ylabel("apex speed [m/s]")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def plot_steering(rows: list[dict], com_xy: np.ndarray, start_position: np.ndarray,
                  start_heading: float, path: Path, title: str) -> Path:
    """A steering run from above and stride by stride: the CoM's path (``com_xy``, world
    [m], every tick), the apexes and the footholds against the commanded path (from the
    start apex, each stride the robot's apex-to-apex distance along the commanded
    heading: the start heading plus the target heading changes so far); the heading per
    stride (robot, commanded, and the template's from the robot's previous heading); the
    next apex speed against its target. ``rows``: the step ``info`` dicts of a spatial
    env (``HumanoidSteer-v0``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    fig = plt.figure(figsize=(12, 5.2), dpi=110)
    top = fig.add_subplot(1, 2, 1)
    top.plot(com_xy[:, 0], com_xy[:, 1], "-", color="0.4", lw=1, label="CoM")
    apexes = np.array([start_position[:2]] + [r["apex_position"] for r in ok])
    top.plot(apexes[:, 0], apexes[:, 1], "o", ms=3, color="C0", label="apexes")
    feet = np.array([r["foot_position"] for r in rows
                     if np.all(np.isfinite(r["foot_position"]))])
    if len(feet):
        top.plot(feet[0::2, 0], feet[0::2, 1], "s", ms=5, mfc="none", color="C1",
                 label="footholds")
        top.plot(feet[1::2, 0], feet[1::2, 1], "s", ms=5, mfc="none", color="C2")
    commanded, heading, point = [apexes[0]], start_heading, apexes[0]
    for k, r in enumerate(ok):
        heading += r["target_heading_change"]
        step = float(np.linalg.norm(apexes[k + 1] - apexes[k]))
        point = point + step * np.array([math.cos(heading), math.sin(heading)])
        commanded.append(point)
    commanded = np.array(commanded)
    top.plot(commanded[:, 0], commanded[:, 1], "k--", lw=1, label="commanded path")
    top.set_aspect("equal", adjustable="datalim")
    top.set(xlabel="x [m]", ylabel="y [m]", title="from above")
    top.legend(fontsize=8)

    n = np.arange(1, len(rows) + 1)
    hd = fig.add_subplot(2, 2, 2)
    robot = [math.degrees(r["heading"]) for r in rows]
    cmd = np.degrees(start_heading + np.cumsum([r["target_heading_change"] for r in rows]))
    before = [start_heading] + [r["heading"] for r in rows[:-1]]
    template = [math.degrees(b + r["heading_change_prediction"]) for b, r in
                zip(before, rows, strict=True)]
    hd.step(n, cmd, "k--", where="mid", label="commanded")
    hd.plot(n, robot, "o-", ms=3, label="robot")
    hd.plot(n, template, "x", ms=4, label="template from the robot's last heading")
    hd.set(ylabel="heading [deg]")
    hd.legend(fontsize=7)
    sp = fig.add_subplot(2, 2, 4, sharex=hd)
    sp.step(n, [r["target_speed"] for r in rows], "k--", where="mid", label="target")
    sp.plot(n, [r["next_apex_speed"] for r in rows], "o-", ms=3, label="robot")
    sp.plot(n, [r["slip_prediction"] for r in rows], "x", ms=4, label="template")
    sp.set(xlabel="stride", ylabel="next apex speed [m/s]")
    sp.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
