"""SLIP embedding: the stance reference the CoM follows and the swing-foot trajectory.

Stance (the template). The virtual leg runs from the stance point ``p_foot`` (one
sole, or the midpoint of both soles when hopping on two legs) to the centre of mass
``p``, ``r = p - p_foot``. The massless spring of stiffness ``k`` [N/m] and rest
length ``l0`` [m] pushes along it while compressed, so the commanded CoM acceleration
[m/s^2] is

    a = k / m * max(l0 - |r|, 0) * r / |r| - g e_z.                      (1)

:class:`StanceReference` integrates (1) from the measured touchdown state (RK4) until
lift-off (``|r| >= l0`` and ``r . v > 0`` after the spring has been compressed; a
touchdown with ``|r| > l0`` falls ballistically until the spring engages), giving the
CoM trajectory the whole-body controller tracks. The template is conservative, the
robot is not (impacts, leg masses); to hop at a steady height the reference may start
from the touchdown velocity that gives the template's energy ``E`` [J] (*energy regulation*):

    1/2 m |v|^2 = E - m g r_z - 1/2 k max(l0 - |r|, 0)^2,                 (2)

keeping the direction of the measured velocity.

Flight. The CoM is ballistic, ``a = -g e_z``; only the feet and trunk are controlled.
The touchdown foot position relative to the CoM follows from the touchdown angle
``alpha`` (from the horizontal, in the running direction ``e_h``) and ``l0``:

    p_foot - p = l0 (cos(alpha) e_h - sin(alpha) e_z).                    (3)

:class:`SwingTrajectory` moves each sole (world frame) from its lift-off state to that
touchdown point, reached at the predicted touchdown time with the CoM's vertical
velocity, with a clearance bump on top so the sole does not scuff the ground.
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from slip_gym.controllers import _wbc
from slip_gym.slip import SlipParams

__all__ = [
    "StanceReference",
    "SwingTrajectory",
    "flight_time",
    "slip_com_acceleration",
    "time_to_height",
    "touchdown_offset",
]

_EZ = np.array([0.0, 0.0, 1.0])


def slip_com_acceleration(r: np.ndarray, params: SlipParams) -> np.ndarray:
    """Equation (1): CoM acceleration [m/s^2] for the leg vector ``r`` [m] (foot to CoM)."""
    length = float(np.linalg.norm(r))
    compression = max(params.rest_length - length, 0.0)
    spring = params.stiffness / params.mass * compression / max(length, 1e-9) * r
    return spring - params.gravity * _EZ


@nb.njit(cache=True)
def _acceleration(r0, r1, r2, k, m, l0, g):
    """Equation (1) in scalars (``slip_com_acceleration`` for the compiled integrator)."""
    length = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    compression = max(l0 - length, 0.0)
    c = k / m * compression / max(length, 1e-9)
    return c * r0, c * r1, c * r2 - g


@nb.njit(cache=True)
def _derivative(state, foot, k, m, l0, g, out):
    ax, ay, az = _acceleration(state[0] - foot[0], state[1] - foot[1], state[2] - foot[2],
                               k, m, l0, g)
    out[0], out[1], out[2] = state[3], state[4], state[5]
    out[3], out[4], out[5] = ax, ay, az


#: ways :func:`_integrate_stance` regulates the energy at maximum compression
_KEEP, _STIFFNESS, _REST_LENGTH = 0, 1, 2
_REGULATIONS = {"none": _KEEP, "touchdown": _KEEP, "bottom": _STIFFNESS,
                "push": _REST_LENGTH}


@nb.njit(cache=True)
def _integrate_stance(foot, p, v, m, k, l0, g, energy, mode, dt, steps):
    """RK4 of equation (1) from ``(p, v)`` until lift-off (``|r|`` back at the rest length
    while extending, interpolated within the last step) or ``steps`` steps. At maximum
    compression (``r . v`` turning positive) ``mode`` :data:`_STIFFNESS` switches the
    stiffness, :data:`_REST_LENGTH` the rest length, so that the decompression returns
    ``energy``; :data:`_KEEP` changes nothing. Returns ``(t, state [n, 6],
    acceleration [n, 3], lifted_off, rest length at lift-off)``."""
    states = np.empty((steps + 1, 6))
    stiffness = np.empty(steps + 1)
    rest = np.empty(steps + 1)
    ts = np.empty(steps + 1)
    state = np.empty(6)
    state[:3] = p
    state[3:] = v
    states[0] = state
    stiffness[0] = k
    rest[0] = l0
    ts[0] = 0.0
    k1, k2, k3, k4, tmp = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    active = k
    length0 = l0
    lifted_off = False
    compressed = False
    switched = mode == _KEEP
    n = 1
    for i in range(steps):
        _derivative(state, foot, active, m, length0, g, k1)
        for j in range(6):
            tmp[j] = state[j] + 0.5 * dt * k1[j]
        _derivative(tmp, foot, active, m, length0, g, k2)
        for j in range(6):
            tmp[j] = state[j] + 0.5 * dt * k2[j]
        _derivative(tmp, foot, active, m, length0, g, k3)
        for j in range(6):
            tmp[j] = state[j] + dt * k3[j]
        _derivative(tmp, foot, active, m, length0, g, k4)
        for j in range(6):
            state[j] = state[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        ts[n] = (i + 1) * dt
        states[n] = state
        r0, r1, r2 = state[0] - foot[0], state[1] - foot[1], state[2] - foot[2]
        length = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        extending = r0 * state[3] + r1 * state[4] + r2 * state[5]
        compressed = compressed or length < l0
        if not switched and compressed and extending >= 0.0:
            delta = l0 - length
            speed2 = state[3] * state[3] + state[4] * state[4] + state[5] * state[5]
            if mode == _STIFFNESS:
                e_now = m * g * r2 + 0.5 * m * speed2 + 0.5 * k * delta * delta
                if delta > 1e-4:
                    active = max(k + 2.0 * (energy - e_now) / (delta * delta), 0.25 * k)
            else:
                # the spring holds what the mass lacks of `energy`; none left: no push
                spring = energy - m * g * r2 - 0.5 * m * speed2
                length0 = length + math.sqrt(2.0 * spring / k) if spring > 0.0 else length
            switched = True
        stiffness[n] = active
        rest[n] = length0
        n += 1
        if compressed and length >= length0 and extending > 0.0:
            # end exactly at |r| = rest length: interpolate within the last step
            prev = states[n - 2]
            b0, b1, b2 = prev[0] - foot[0], prev[1] - foot[1], prev[2] - foot[2]
            before = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
            w = (length0 - before) / max(length - before, 1e-15)
            w = min(max(w, 0.0), 1.0)
            for j in range(6):
                states[n - 1, j] = prev[j] + w * (state[j] - prev[j])
            ts[n - 1] = i * dt + w * dt
            lifted_off = True
            break
    acc = np.empty((n, 3))
    for i in range(n):
        s_ = states[i]
        acc[i, 0], acc[i, 1], acc[i, 2] = _acceleration(
            s_[0] - foot[0], s_[1] - foot[1], s_[2] - foot[2], stiffness[i], m, rest[i], g)
    return ts[:n].copy(), states[:n].copy(), acc, lifted_off, length0


def touchdown_offset(
    alpha: float, rest_length: float, heading: np.ndarray | None = None
) -> np.ndarray:
    """Equation (3): foot position relative to the CoM [m] at touchdown angle ``alpha`` [rad]."""
    e_h = np.array([1.0, 0.0, 0.0]) if heading is None else np.asarray(heading, dtype=float)
    return rest_length * (math.cos(alpha) * e_h - math.sin(alpha) * _EZ)


def flight_time(vertical_speed: float, gravity: float) -> float:
    """Ballistic flight time [s] between equal lift-off and touchdown heights: ``2 v_z / g``."""
    return max(2.0 * vertical_speed / gravity, 0.0)


def time_to_height(z: float, vz: float, height: float, gravity: float) -> float:
    """Time [s] until a ballistic CoM at height ``z`` [m] rising at ``vz`` [m/s] comes
    down to ``height`` [m]: the larger root of ``z + vz t - g t^2 / 2 = height``
    (0 when it never gets there)."""
    disc = vz * vz + 2.0 * gravity * (z - height)
    if disc < 0.0:
        return 0.0
    return max((vz + math.sqrt(disc)) / gravity, 0.0)


@dataclass(frozen=True)
class StanceReference:
    """The SLIP stance trajectory of the CoM from a touchdown state.

    ``t`` [s] from touchdown; ``position``/``velocity``/``acceleration`` [m, m/s, m/s^2]
    in the world frame, one row per sample; ``foot`` the stance point [m]. The last
    sample is the lift-off (or the sample at ``max_duration``); ``gravity`` [m/s^2]
    continues it ballistically after the lift-off.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    foot: np.ndarray
    lifted_off: bool
    gravity: float
    #: the leg length at lift-off [m]: ``l0``, or ``l0 + d`` after a push
    liftoff_length: float = math.nan

    @classmethod
    def from_touchdown(
        cls,
        foot: np.ndarray,
        com_position: np.ndarray,
        com_velocity: np.ndarray,
        params: SlipParams,
        *,
        regulation: str = "touchdown",
        energy: float | None = None,
        dt: float = 5e-4,
        max_duration: float = 1.0,
    ) -> StanceReference:
        """Integrate equation (1) with RK4 at ``dt`` [s] from the touchdown state.

        ``regulation`` brings the template to the energy ``E`` (``energy`` [J], default
        the template's ``params.energy``):

        - ``"none"``: the measured touchdown state as it is (conservative SLIP);
        - ``"touchdown"``: the initial speed from equation (2) (direction of
          ``com_velocity``, or straight down when it is zero);
        - ``"bottom"``: the measured touchdown state, and at maximum compression
          ``delta_b`` (where ``r . v`` turns positive) the stiffness switches to
          ``k' = k + 2 (E - E_b) / delta_b^2`` (``E_b`` the energy there), so the
          decompression returns ``E`` with position and velocity continuous;
        - ``"push"``: the measured touchdown state, and at maximum compression (leg
          length ``r_b``, the mass's kinetic and potential energy ``T_b``, ``V_b``) the
          rest length jumps to ``l0 + d = r_b + sqrt(2 (E - T_b - V_b) / k)`` (the
          energy-regulating SLIP of :mod:`slip_gym.slip.dynamics_energy`): no work on
          the mass, the spring then holds ``E - T_b - V_b``, and the stance lifts off at
          ``|r| = l0 + d`` with energy ``E`` (with ``E <= T_b + V_b`` nothing is left
          to push with: the leg stays at ``r_b``).
        """
        if regulation not in _REGULATIONS:
            raise ValueError(f"regulation must be none/touchdown/bottom/push, got "
                             f"{regulation!r}")
        target = params.energy if energy is None else float(energy)
        if not (math.isfinite(target) and target > 0.0):
            raise ValueError(f"energy must be finite and > 0 [J], got {energy!r}")
        foot = np.asarray(foot, dtype=float)
        p = np.asarray(com_position, dtype=float).copy()
        v = np.asarray(com_velocity, dtype=float).copy()
        if regulation == "touchdown":
            r = p - foot
            compression = max(params.rest_length - float(np.linalg.norm(r)), 0.0)
            kinetic = (
                target - params.mass * params.gravity * r[2]
                - 0.5 * params.stiffness * compression**2
            )
            speed = math.sqrt(max(2.0 * kinetic / params.mass, 0.0))
            norm = float(np.linalg.norm(v))
            direction = v / norm if norm > 1e-9 else -_EZ
            v = speed * direction

        ts, states, acc, lifted_off, length = _integrate_stance(
            foot, p, v, params.mass, params.stiffness, params.rest_length, params.gravity,
            target, _REGULATIONS[regulation], dt, math.ceil(max_duration / dt),
        )
        return cls(ts, states[:, :3], states[:, 3:], acc, foot, lifted_off, params.gravity,
                   float(length))

    @functools.cached_property
    def duration(self) -> float:
        """Stance time of the template [s] (read once: the arrays are not changed after the
        reference is made)."""
        return float(self.t[-1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(position, velocity, acceleration)`` at ``t`` [s] (linear interpolation;
        after the lift-off the template's ballistic flight)."""
        if t > self.duration:
            # past the template's lift-off: continue its ballistic flight
            dt = t - self.duration
            g = np.array([0.0, 0.0, -self.gravity])
            p, v = self.position[-1], self.velocity[-1]
            return p + v * dt + 0.5 * g * dt * dt, v + g * dt, g
        t = max(t, 0.0)
        times, rows = self._samples
        n = len(times)
        # bisect_right on the same floats: numpy's searchsorted(side="right")
        i = max(min(bisect.bisect_right(times, t) - 1, n - 2), 0)
        w = (t - times[i]) / (times[i + 1] - times[i]) if n > 1 else 0.0
        # position, velocity and acceleration interpolated as one row of nine
        row = (1.0 - w) * rows[i] + w * rows[min(i + 1, n - 1)]
        return row[:3], row[3:6], row[6:]

    def sample_values(self, t: float) -> list[float]:
        """:meth:`sample` as nine floats, ``[position, velocity, acceleration]``: the same
        roundings, without the arrays (one tick's CoM reference reads a few of them)."""
        if t > self.duration:
            dt = t - self.duration
            p, v = self._last
            g = -self.gravity
            # as sample's p + v dt + 0.5 g dt dt, v + g dt, g per axis (g = (0, 0, -gravity))
            return [p[0] + v[0] * dt + 0.5 * 0.0 * dt * dt, p[1] + v[1] * dt + 0.5 * 0.0 * dt * dt,
                    p[2] + v[2] * dt + 0.5 * g * dt * dt, v[0] + 0.0 * dt, v[1] + 0.0 * dt,
                    v[2] + g * dt, 0.0, 0.0, g]
        t = max(t, 0.0)
        times, rows = self._samples[0], self._rows
        n = len(times)
        i = max(min(bisect.bisect_right(times, t) - 1, n - 2), 0)
        w = (t - times[i]) / (times[i + 1] - times[i]) if n > 1 else 0.0
        a, b = rows[i], rows[min(i + 1, n - 1)]
        u = 1.0 - w
        return [u * x + w * y for x, y in zip(a, b, strict=True)]

    @property
    def rows(self) -> np.ndarray:
        """``[position, velocity, acceleration]`` per sample time, ``(n, 9)`` (made once;
        not to be changed)."""
        return self._samples[1]

    @functools.cached_property
    def _rows(self) -> list[list[float]]:
        """The rows of :attr:`_samples` as lists of floats."""
        return self._samples[1].tolist()

    @functools.cached_property
    def _last(self) -> tuple[list[float], list[float]]:
        """The last sample's position and velocity as floats."""
        return self.position[-1].tolist(), self.velocity[-1].tolist()

    @functools.cached_property
    def _samples(self) -> tuple[list[float], np.ndarray]:
        """The sample times as floats and ``[position, velocity, acceleration]`` as the
        rows of one (n, 9) array, made at the first :meth:`sample` (the arrays are not
        changed after the reference is made)."""
        return (np.asarray(self.t, dtype=float).tolist(),
                np.hstack([self.position, self.velocity, self.acceleration]).astype(float))


@dataclass(frozen=True)
class SwingTrajectory:
    """Swing-foot position [m] (world frame) from lift-off to touchdown.

    A quintic Hermite curve from ``start`` with velocity ``start_velocity`` [m/s] (the
    sole's measured velocity at lift-off) to ``end`` with velocity ``end_velocity``
    (the CoM's predicted vertical velocity at touchdown, so the leg length does not
    change as the sole meets the ground), zero acceleration at both ends, plus an
    upward clearance bump ``h c(s)``, ``c(s) = 64 s^3 (1 - s)^3`` (zero velocity and
    acceleration at both ends), ``s = t / duration``:

        p(s) = h0(s) p0 + h1(s) v0 T + h4(s) v1 T + h5(s) p1 + h c(s) e_z,
        h0 = 1 - 10 s^3 + 15 s^4 - 6 s^5,   h1 = s - 6 s^3 + 8 s^4 - 3 s^5,
        h4 = -4 s^3 + 7 s^4 - 3 s^5,        h5 = 10 s^3 - 15 s^4 + 6 s^5.

    After ``duration`` the target moves on at ``end_velocity`` (a late touchdown).
    """

    start: np.ndarray
    end: np.ndarray
    duration: float
    clearance: float
    start_velocity: np.ndarray | None = None
    end_velocity: np.ndarray | None = None

    @functools.cached_property
    def _terms(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``T``, ``p1``, ``v1``, the Hermite basis rows ``[p0, v0 T, v1 T, p1]`` and the
        clearance vector, made at the first :meth:`sample` (the curve's arrays
        are not changed after it is made)."""
        T = max(self.duration, 1e-6)
        p0 = np.asarray(self.start, dtype=float)
        p1 = np.asarray(self.end, dtype=float)
        v0 = np.zeros(3) if self.start_velocity is None else np.asarray(self.start_velocity)
        v1 = np.zeros(3) if self.end_velocity is None else np.asarray(self.end_velocity)
        return T, p1, v1, np.array([p0, v0 * T, v1 * T, p1]), self.clearance * _EZ

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(position, velocity, acceleration)`` at ``t`` [s] after lift-off."""
        T, p1, v1, basis, up = self._terms
        if t >= T:
            return p1 + v1 * (t - T), v1.copy(), np.zeros(3)
        s = max(t / T, 0.0)
        # h.basis + up c, dh.basis / T + up dc, ddh.basis / T^2 + up ddc (h the Hermite
        # weights, c the clearance bump) in C (controllers/_wbc.c): the roundings of the
        # written-out polynomials on floats and of numpy's products with the basis
        return _wbc.swing_curve(basis, up, s, T)
