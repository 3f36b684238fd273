"""The spatial SLIP return map ``(v, alpha, psi) -> (v', dtheta)`` and one stride's path.

Conventions:

- Apex state: horizontal speed ``v`` [m/s] and heading ``theta`` [rad] of the horizontal
  velocity, counter-clockwise seen from above. The energy of
  :class:`~slip_gym.slip.params.SlipParams` is constant, as in 2D, so the apex height
  follows from ``v``.
- Action: touchdown angle ``alpha`` from the horizontal ground [rad] (as in 2D) and leg
  azimuth ``psi`` [rad] measured from the apex velocity, positive to the left, valid for
  ``|psi| < pi/2``. At touchdown the foot is at
  ``CoM + l0 (cos a cos(theta + psi), cos a sin(theta + psi), -sin a)``.
- Stance: ``m p'' = k (l0 - |p|) p / |p| - m g e_z`` with the foot fixed at the origin.
- Result: the next apex speed ``v'`` and the heading change ``dtheta = theta' - theta``,
  in (-pi, pi]. The heading drops out (rotation invariance), so the map is
  ``(v, alpha, psi) -> (v', dtheta)``; ``v'`` is even and ``dtheta`` odd in ``psi``, and
  ``psi = 0`` is the planar :func:`~slip_gym.slip.return_map.return_map`.
- Failure statuses as in 2D; ``backward`` when ``|dtheta| > pi/2`` (the lift-off velocity
  points backwards), ``invalid_state`` also for ``|psi| >= pi/2``.

With the foot to the left (``psi > 0``) the leg pushes the runner to the right: for the
human runner (5 m/s, 68 deg, psi 10 deg) -> (5.111955 m/s, -3.3483 deg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slip_gym.slip import dynamics as _dyn
from slip_gym.slip import dynamics_3d as _dyn3
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import REAL_SCALAR_TYPES, _check_params, as_real_array
from slip_gym.slip.status import STATUS_NAMES, status_names

__all__ = [
    "Stride3D",
    "StrideTrajectory3D",
    "return_map_3d",
    "return_map_3d_codes",
    "rotate_z",
    "stride_3d",
    "stride_trajectory_3d",
    "wrap_angle",
]


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """An angle [rad] wrapped to (-pi, pi]."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def rotate_z(vectors: np.ndarray, angle: float) -> np.ndarray:
    """Rotate the rows ``(x, y, ...)`` of ``vectors`` by ``angle`` [rad] about the vertical
    (counter-clockwise seen from above); further columns are left as they are."""
    c, s = math.cos(angle), math.sin(angle)
    out = np.array(vectors, dtype=np.float64, copy=True)
    x, y = out[..., 0].copy(), out[..., 1].copy()
    out[..., 0] = c * x - s * y
    out[..., 1] = s * x + c * y
    return out


def return_map_3d_codes(
    apex_speed: np.ndarray | float,
    touchdown_angle: np.ndarray | float,
    azimuth: np.ndarray | float,
    params: SlipParams,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Like :func:`return_map_3d` but with integer status codes (``int8``, indices into
    :data:`~slip_gym.slip.status.STATUS_NAMES`) and always arrays; the fast path for
    internal batch users."""
    m, k, l0, g, E = _check_params(params)
    v = as_real_array(apex_speed, "apex_speed")
    a = as_real_array(touchdown_angle, "touchdown_angle")
    psi = as_real_array(azimuth, "azimuth")
    v, a, psi = np.broadcast_arrays(v, a, psi)
    shape = v.shape
    flat = [np.ascontiguousarray(x).ravel() for x in (v, a, psi)]
    n = flat[0].shape[0]
    out_v = np.empty(n, dtype=np.float64)
    out_dtheta = np.empty(n, dtype=np.float64)
    out_s = np.empty(n, dtype=np.int8)
    _dyn3.return_map_3d_batch(*flat, m, k, l0, g, E, out_v, out_dtheta, out_s)
    return out_v.reshape(shape), out_dtheta.reshape(shape), out_s.reshape(shape)


def return_map_3d(
    apex_speed: np.ndarray | float,
    touchdown_angle: np.ndarray | float,
    azimuth: np.ndarray | float,
    params: SlipParams,
) -> tuple[np.ndarray | float, np.ndarray | float, np.ndarray | str]:
    """Next apex horizontal speed and heading change after one spatial stride.

    Args:
        apex_speed: horizontal speed at the current flight apex [m/s].
        touchdown_angle: leg angle at touchdown [rad] from the horizontal ground; valid in
            (0, pi/2].
        azimuth: leg azimuth at touchdown [rad] from the apex velocity, positive to the
            left; valid in (-pi/2, pi/2).
        params: the SLIP whose energy fixes the apex height at each speed.

    Returns:
        ``(next_apex_speed, heading_change, status)``, broadcast over the inputs. For
        three Python/numpy scalars: two ``float`` and a ``str``; otherwise float64 arrays
        (NaN where the stride failed) and an array of status strings. Never raises for
        numeric input: NaN, inf, negative or too-fast speeds and out-of-range angles give
        ``invalid_state``.
    """
    if all(isinstance(x, REAL_SCALAR_TYPES) for x in (apex_speed, touchdown_angle, azimuth)):
        m, k, l0, g, E = _check_params(params)
        try:
            v, a, psi = float(apex_speed), float(touchdown_angle), float(azimuth)  # type: ignore[arg-type]
        except (TypeError, ValueError) as err:
            raise TypeError(
                f"apex_speed, touchdown_angle and azimuth must be numeric, got "
                f"{apex_speed!r}, {touchdown_angle!r}, {azimuth!r}"
            ) from err
        out = _dyn3.stride_scalar_3d(v, a, psi, m, k, l0, g, E)
        return out[0], out[1], STATUS_NAMES[out[2]]
    v_next, dtheta, codes = return_map_3d_codes(apex_speed, touchdown_angle, azimuth, params)
    return v_next, dtheta, status_names(codes)


@dataclass(frozen=True)
class Stride3D:
    """The facts of one spatial stride, in the velocity frame of its first apex (x along
    the apex velocity, y to the left, the first apex above the origin).

    ``foot`` and ``next_apex`` are horizontal positions [m] (NaN where they do not
    exist); ``stride_time`` [s] runs apex to apex; ``angular_momentum_z`` [kg m^2/s] is
    ``L_z = m v l0 cos(a) sin(psi)`` about the vertical through the foot.
    """

    next_apex_speed: float
    heading_change: float
    status: str
    foot: tuple[float, float]
    next_apex: tuple[float, float]
    stride_time: float
    angular_momentum_z: float


def stride_3d(
    apex_speed: float, touchdown_angle: float, azimuth: float, params: SlipParams
) -> Stride3D:
    """One spatial stride with its positions and times (see :class:`Stride3D`); the same
    kernel and numbers as :func:`return_map_3d`."""
    m, k, l0, g, E = _check_params(params)
    v, a, psi = float(apex_speed), float(touchdown_angle), float(azimuth)
    out = _dyn3.stride_scalar_3d(v, a, psi, m, k, l0, g, E)
    v_next, dtheta, code, t_fall, t_stance = out[:5]
    nan = math.nan
    foot = next_apex = (nan, nan)
    stride_time = lz = nan
    if math.isfinite(t_fall):
        c = l0 * math.cos(a)
        foot = (v * t_fall + c * math.cos(psi), c * math.sin(psi))
        lz = m * v * c * math.sin(psi)
    if code == _dyn.OK:
        x, y, _z, vx, vy, vz = out[5:11]
        t_up = vz / g
        next_apex = (foot[0] + x + vx * t_up, foot[1] + y + vy * t_up)
        stride_time = t_fall + t_stance + t_up
    return Stride3D(next_apex_speed=v_next, heading_change=dtheta, status=STATUS_NAMES[code],
                    foot=foot, next_apex=next_apex, stride_time=stride_time,
                    angular_momentum_z=lz)


@dataclass(frozen=True)
class StrideTrajectory3D:
    """One spatial apex-to-apex stride, sampled in the world frame (x, y horizontal, z up).

    The stride starts at ``start`` (the apex CoM position's horizontal part; z is the
    apex height) with heading ``heading``. ``phase`` is 0 in flight and 1 in stance;
    ``foot`` is the foot position (NaN when there was no touchdown). Times in s,
    positions in m, velocities in m/s. When the stride fails the samples end where it
    failed (for ``no_touchdown`` and ``invalid_state``: the first apex alone).
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    phase: np.ndarray
    touchdown_time: float
    liftoff_time: float
    apex_time: float
    foot: np.ndarray
    touchdown_angle: float
    azimuth: float
    heading: float
    next_apex_speed: float
    heading_change: float
    status: str
    params: SlipParams

    def energy(self) -> np.ndarray:
        """Total mechanical energy [J] at every sample (spring energy in stance)."""
        p = self.params
        kinetic = 0.5 * p.mass * np.sum(self.velocity**2, axis=1)
        potential = p.mass * p.gravity * self.position[:, 2]
        leg = np.linalg.norm(self.position - self.foot, axis=1) if self.phase.any() else 0.0
        spring = np.where(self.phase == 1, 0.5 * p.stiffness * (p.rest_length - leg) ** 2, 0.0)
        return kinetic + potential + spring

    def angular_momentum_z(self) -> np.ndarray:
        """``L_z = m ((x - x_f) y' - (y - y_f) x')`` [kg m^2/s] about the vertical through the
        foot at every sample; conserved through stance (the force is central about the
        foot, gravity is vertical) and equal to ``m v l0 cos(a) sin(psi)``."""
        rel = self.position - self.foot
        vel = self.velocity
        return self.params.mass * (rel[:, 0] * vel[:, 1] - rel[:, 1] * vel[:, 0])


def _ballistic(p0: np.ndarray, v0: np.ndarray, g: float, t: np.ndarray):
    pos = p0[None, :] + v0[None, :] * t[:, None]
    pos[:, 2] -= 0.5 * g * t**2
    vel = np.repeat(v0[None, :], len(t), axis=0)
    vel[:, 2] -= g * t
    return pos, vel


def stride_trajectory_3d(
    apex_speed: float,
    touchdown_angle: float,
    azimuth: float,
    params: SlipParams,
    heading: float = 0.0,
    start: tuple[float, float] = (0.0, 0.0),
    dt: float = 1e-3,
) -> StrideTrajectory3D:
    """Sample one spatial stride from apex to apex every ``dt`` seconds (at most).

    The stride is computed in the velocity frame with the kernel of
    :func:`return_map_3d` (at a step no larger than the map's own, so the next apex agrees
    with it to integration accuracy, about 1e-10) and then rotated by ``heading`` about
    the vertical and shifted to ``start``: the path at heading ``theta`` is the path at
    heading 0 rotated by ``theta``. Touchdown, lift-off and apex are always samples.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be finite and positive, got {dt!r}")
    if not math.isfinite(heading):
        raise ValueError(f"heading must be finite, got {heading!r}")
    m, k, l0, g, E = _check_params(params)
    v, alpha, psi = float(apex_speed), float(touchdown_angle), float(azimuth)
    code, t_fall, stance = _dyn3.stance_samples_3d(v, alpha, psi, m, k, l0, g, E, dt)
    nan = math.nan
    origin = np.array([float(start[0]), float(start[1]), 0.0])

    def world(points: np.ndarray, shift: bool) -> np.ndarray:
        out = rotate_z(points, heading)
        return out + origin if shift else out

    if stance.shape[0] == 0:
        z = params.apex_height(v) if math.isfinite(v) else nan
        return StrideTrajectory3D(
            t=np.zeros(1), position=world(np.array([[0.0, 0.0, z]]), True),
            velocity=world(np.array([[v, 0.0, 0.0]]), False), phase=np.zeros(1, np.int8),
            touchdown_time=nan, liftoff_time=nan, apex_time=nan, foot=np.full(3, nan),
            touchdown_angle=alpha, azimuth=psi, heading=float(heading), next_apex_speed=nan,
            heading_change=nan, status=STATUS_NAMES[code], params=params,
        )
    z_apex = params.apex_height(v)
    n_down = max(2, math.ceil(t_fall / dt) + 1)
    t_down = np.linspace(0.0, t_fall, n_down)
    pos_down, vel_down = _ballistic(np.array([0.0, 0.0, z_apex]), np.array([v, 0.0, 0.0]), g,
                                    t_down)
    foot = np.array([v * t_fall + l0 * math.cos(alpha) * math.cos(psi),
                     l0 * math.cos(alpha) * math.sin(psi), 0.0])
    t_st = t_fall + stance[:, 6]
    pos_st = foot[None, :] + stance[:, 0:3]
    vel_st = stance[:, 3:6]
    parts_t, parts_p = [t_down[:-1], t_st], [pos_down[:-1], pos_st]
    parts_v = [vel_down[:-1], vel_st]
    parts_phase = [np.zeros(n_down - 1, np.int8), np.ones(len(t_st), np.int8)]
    liftoff_time = float(t_st[-1]) if code != _dyn.FALL else nan
    apex_time = next_speed = dtheta = nan
    if code == _dyn.OK:
        t_up = vel_st[-1, 2] / g
        n_up = max(2, math.ceil(t_up / dt) + 1)
        tau = np.linspace(0.0, t_up, n_up)[1:]
        pos_up, vel_up = _ballistic(pos_st[-1], vel_st[-1], g, tau)
        parts_t.append(liftoff_time + tau)
        parts_p.append(pos_up)
        parts_v.append(vel_up)
        parts_phase.append(np.zeros(len(tau), np.int8))
        apex_time = liftoff_time + t_up
        vx, vy = vel_st[-1, 0], vel_st[-1, 1]
        next_speed, dtheta = math.hypot(vx, vy), math.atan2(vy, vx) + 0.0
    return StrideTrajectory3D(
        t=np.concatenate(parts_t), position=world(np.concatenate(parts_p), True),
        velocity=world(np.concatenate(parts_v), False), phase=np.concatenate(parts_phase),
        touchdown_time=float(t_fall), liftoff_time=liftoff_time, apex_time=apex_time,
        foot=world(foot[None, :], True)[0], touchdown_angle=alpha, azimuth=psi,
        heading=float(heading), next_apex_speed=next_speed, heading_change=dtheta,
        status=STATUS_NAMES[code], params=params,
    )
