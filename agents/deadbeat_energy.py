"""``deadbeat_energy``: the touchdown angle that lands a stride of the energy-regulating
SLIP on the commanded speed, at constant apex height.

On the template of :mod:`slip_gym.slip.return_map_energy` with the policy
:class:`~slip_gym.slip.energy_policy.ApexHeightPolicy` (``h*``, ``dv_max``) a stride from
the apex ``(v, E)`` toward the target ``v*`` ends with the energy

    v_cmd = v + clip(v* - v, -dv_max, dv_max),    E' = min(m g h* + m v_cmd^2 / 2, E_max),

and the deadbeat angle solves ``f(v, alpha, E'; E) = v_cmd`` for ``alpha`` in the bounds:
the stride then ends at the apex ``(v_cmd, h*)``. From the observation ``[v, v*]`` alone
the current energy is taken to be that of an apex at ``h*``, ``E = m g h* + m v^2 / 2``
(where every landed stride ends); :meth:`DeadbeatEnergyAgent.touchdown_angle_at_energy`
takes ``E`` as a third input.

Algorithm (compiled, on the energy map's kernel):

1. scan ``n_scan`` angles evenly over the bounds;
2. the first pair of neighbouring valid angles across which ``f - v_cmd`` rises through
   zero brackets the root on the increasing branch (as :mod:`slip_gym.agents.deadbeat`);
   Illinois regula falsi with a bisection every fourth iteration refines it to
   ``speed_tol``;
3. without such a pair the command is out of reach: the scanned angle whose stride comes
   closest, outcome ``UNREACHED``; with no valid angle, ``NO_VALID_ANGLE`` and the middle
   of the bounds.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np

from slip_gym.agents.base import (
    AgentConfig,
    FootPlacementAgent,
    ParamsMismatchError,
    check_counts,
    check_sizes,
    physical_speeds,
)
from slip_gym.agents.deadbeat import Solutions
from slip_gym.config import find_slip_config, load_energy_policy
from slip_gym.slip.dynamics_energy import energy_stride_scalar
from slip_gym.slip.energy_policy import ApexHeightPolicy
from slip_gym.slip.params import SlipParams
from slip_gym.slip.return_map import as_real_array

__all__ = [
    "NO_VALID_ANGLE",
    "REACHED",
    "UNREACHED",
    "DeadbeatEnergyAgent",
    "DeadbeatEnergyConfig",
    "DeadbeatEnergyResult",
    "EnergyAgent",
    "solve_energy_batch",
]

#: Outcome codes of :func:`solve_energy_batch`.
REACHED = 0
UNREACHED = 1  # no angle in the bounds lands on the commanded speed: the closest one
NO_VALID_ANGLE = 3  # no angle in the bounds gives a successful stride


@dataclass(frozen=True)
class DeadbeatEnergyConfig(AgentConfig):
    """Deadbeat options and the energy policy the agent answers for.

    ``n_scan``: angles of the initial scan; ``speed_tol`` [m/s]: stop when
    ``|f - v_cmd|`` is below it; ``angle_tol`` [rad]: stop when the bracket is narrower.
    ``apex_height`` [m] and ``speed_step`` [m/s]: the policy's ``h*`` and ``dv_max``;
    None takes them from the ``energy_policy`` section of the agent's SLIP set.
    """

    n_scan: int = 48
    speed_tol: float = 1e-10
    angle_tol: float = 1e-13
    apex_height: float | None = None
    speed_step: float | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        check_counts(self, 3, "n_scan")
        check_sizes(self, n_scan="solver.n_scan")
        if not (self.speed_tol > 0.0 and self.angle_tol > 0.0):
            raise ValueError(f"{type(self).__name__}.speed_tol and angle_tol must be "
                             f"positive, got {self.speed_tol!r}, {self.angle_tol!r}")
        if self.apex_height is not None or self.speed_step is not None:
            ApexHeightPolicy(0.5 if self.apex_height is None else self.apex_height,
                             0.1 if self.speed_step is None else self.speed_step)


@nb.njit(cache=True)
def _f(v, a, e_next, e, m, k, l0, g):
    out = energy_stride_scalar(v, a, e_next, m, k, l0, g, e)
    return out[0] if out[1] == 0 else math.nan


@nb.njit(cache=True)
def _refine(v, target, e_next, e, lo, r_lo, hi, r_hi, speed_tol, angle_tol, m, k, l0, g):
    """Root of f - target in [lo, hi], r_lo < 0 < r_hi: (angle, residual)."""
    best_a, best_r = (lo, r_lo) if -r_lo < r_hi else (hi, r_hi)
    side = 0
    for it in range(200):
        if hi - lo <= angle_tol or abs(best_r) <= speed_tol:
            break
        x = 0.5 * (lo + hi) if it % 4 == 3 else lo - r_lo * (hi - lo) / (r_hi - r_lo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
        fx = _f(v, x, e_next, e, m, k, l0, g)
        if math.isnan(fx):  # inside a valid bracket: round-off at a boundary
            break
        rx = fx - target
        if abs(rx) < abs(best_r):
            best_a, best_r = x, rx
        if rx < 0.0:
            lo, r_lo = x, rx
            if side == -1:
                r_hi *= 0.5
            side = -1
        else:
            hi, r_hi = x, rx
            if side == 1:
                r_lo *= 0.5
            side = 1
    return best_a, best_r


@nb.njit(cache=True)
def _solve_energy_one(v, target, e_next, e, amin, amax, n_scan, speed_tol, angle_tol,
                      m, k, l0, g):
    """(angle, residual f - target, outcome) for one query."""
    a_prev = r_prev = math.nan
    best_a = best_r = math.nan
    for i in range(n_scan):
        a = amin + (amax - amin) * i / (n_scan - 1)
        r = _f(v, a, e_next, e, m, k, l0, g) - target
        if math.isnan(r):
            a_prev = r_prev = math.nan
            continue
        if math.isnan(best_r) or abs(r) < abs(best_r):
            best_a, best_r = a, r
        if r == 0.0:
            return a, r, REACHED
        if r_prev < 0.0 < r:
            a, r = _refine(v, target, e_next, e, a_prev, r_prev, a, r, speed_tol, angle_tol,
                           m, k, l0, g)
            return a, r, REACHED if abs(r) <= 1e3 * speed_tol else UNREACHED
        a_prev, r_prev = a, r
    if math.isnan(best_r):
        return 0.5 * (amin + amax), math.nan, NO_VALID_ANGLE
    return best_a, best_r, REACHED if abs(best_r) <= 1e3 * speed_tol else UNREACHED


@nb.njit(cache=True, nogil=True)
def _solve_energy_many(v, target, e_next, e, amin, amax, n_scan, speed_tol, angle_tol,
                       m, k, l0, g, out_a, out_r, out_c):
    for i in range(v.shape[0]):
        out_a[i], out_r[i], out_c[i] = _solve_energy_one(
            v[i], target[i], e_next[i], e[i], amin, amax, n_scan, speed_tol, angle_tol,
            m, k, l0, g)


@dataclass(frozen=True)
class DeadbeatEnergyResult(Solutions):
    """Solutions of a batch of queries (arrays of the broadcast shape): ``angle`` [rad],
    ``commanded_speed`` ``v_cmd`` [m/s], ``next_energy`` ``E'`` [J], ``residual``
    ``f(v, angle, E'; E) - v_cmd`` [m/s] and ``outcome`` (:data:`REACHED`,
    :data:`UNREACHED`, :data:`NO_VALID_ANGLE`)."""

    angle: np.ndarray
    commanded_speed: np.ndarray
    next_energy: np.ndarray
    residual: np.ndarray
    outcome: np.ndarray


def solve_energy_batch(apex_speed: np.ndarray | float, target_speed: np.ndarray | float,
                       energy: np.ndarray | float, params: SlipParams, policy: ApexHeightPolicy,
                       angle_min: float, angle_max: float, n_scan: int = 48,
                       speed_tol: float = 1e-10, angle_tol: float = 1e-13) -> DeadbeatEnergyResult:
    """Deadbeat angles [rad] for every (apex speed [m/s], target [m/s], current energy
    [J]) triple (broadcast), for the stride ``policy`` asks of ``params``."""
    v, t, e = np.broadcast_arrays(*(np.asarray(x, np.float64)
                                    for x in (apex_speed, target_speed, energy)))
    shape = v.shape
    vf, tf, ef = (np.ascontiguousarray(x, dtype=np.float64).ravel() for x in (v, t, e))
    v_cmd = np.asarray(policy.commanded_speed(vf, tf), np.float64).reshape(vf.shape)
    e_next = np.asarray(policy.energy_at(v_cmd, params), np.float64).reshape(vf.shape)
    out_a, out_r = np.empty((2, vf.shape[0]))
    out_c = np.empty(vf.shape[0], np.int8)
    p = params
    _solve_energy_many(vf, v_cmd, e_next, ef, float(angle_min), float(angle_max), int(n_scan),
                       float(speed_tol), float(angle_tol), p.mass, p.stiffness,
                       p.rest_length, p.gravity, out_a, out_r, out_c)
    return DeadbeatEnergyResult(out_a.reshape(shape), v_cmd.reshape(shape),
                                e_next.reshape(shape), out_r.reshape(shape),
                                out_c.reshape(shape))


def _resolve_policy(params: SlipParams, config: DeadbeatEnergyConfig,
                    kind: str) -> ApexHeightPolicy:
    base = None
    named = find_slip_config(params)
    if named is not None:
        base = load_energy_policy(named.name)
    height = config.apex_height if config.apex_height is not None else (
        None if base is None else base.apex_height)
    if height is None:
        raise ValueError(
            f"{kind} needs {type(config).__name__}.apex_height: the SLIP parameters "
            f"({params}) belong to no set with an energy_policy section")
    step = config.speed_step if config.speed_step is not None else (
        0.1 if base is None else base.speed_step)
    return ApexHeightPolicy(apex_height=height, speed_step=step)


class EnergyAgent(FootPlacementAgent):
    """Base of the agents of the energy-regulating SLIP: the policy, resolved at
    construction from the config or the SLIP set (the config then holds its
    ``apex_height`` and ``speed_step``, so a saved agent keeps them), the third input
    ``energy`` (:meth:`touchdown_angle_at_energy`) and, from ``[v, v*]`` alone, the
    energy of an apex at ``h*``. Subclasses implement :meth:`_angles_at_energy`."""

    config_class: ClassVar[type[AgentConfig]] = DeadbeatEnergyConfig
    config: DeadbeatEnergyConfig
    template_kind: ClassVar[str] = "energy"

    def __init__(self, params: SlipParams, config: AgentConfig) -> None:
        super().__init__(params, config)
        self.policy = _resolve_policy(params, self.config, self.kind)
        self.policy.check_template(params, self.config.angle_min)
        self.config = dataclasses.replace(self.config, apex_height=self.policy.apex_height,
                                          speed_step=self.policy.speed_step)

    def check_policy(self, policy: ApexHeightPolicy, where: str = "the environment") -> None:
        """Raise :class:`ParamsMismatchError` naming both energy policies if ``policy``
        is not the agent's: sets such as ``g1_energy`` and ``g1_v2`` share the SLIP
        parameters but not the policy, and an agent of the other would ask each stride
        for another energy than the env."""
        if policy != self.policy:
            raise ParamsMismatchError(
                f"{self.kind} agent was built for the energy policy (apex_height "
                f"{self.policy.apex_height:g} m, speed_step {self.policy.speed_step:g} m/s) "
                f"but {where} uses (apex_height {policy.apex_height:g} m, speed_step "
                f"{policy.speed_step:g} m/s)")

    def solve(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        energy: np.ndarray | float | None = None,
    ) -> DeadbeatEnergyResult:
        """Deadbeat angles with their commands, energies, residuals and outcomes;
        ``energy`` [J] the current one (default: that of an apex at ``h*``)."""
        c = self.config
        if energy is None:
            energy = self.policy.energy_at(apex_speed, self.params)
        return solve_energy_batch(apex_speed, target_speed, energy, self.params, self.policy,
                                  c.angle_min, c.angle_max, c.n_scan, c.speed_tol,
                                  c.angle_tol)

    def apex_height_of(self, apex_speed: Any, energy: Any) -> Any:
        """The apex height [m] of an apex at ``apex_speed`` [m/s] holding ``energy`` [J]:
        ``y = (E - m v^2/2) / (m g)`` (numpy-friendly)."""
        p = self.params
        return (energy - 0.5 * p.mass * apex_speed * apex_speed) / (p.mass * p.gravity)

    def energy_of(self, apex_speed: Any, apex_height: Any) -> Any:
        """The energy [J] of an apex at ``apex_speed`` [m/s] and ``apex_height`` [m]:
        ``E = m g y + m v^2/2`` (numpy-friendly)."""
        p = self.params
        return p.mass * p.gravity * apex_height + 0.5 * p.mass * apex_speed * apex_speed

    def touchdown_angle_at_energy(
        self,
        apex_speed: np.ndarray | float,
        target_speed: np.ndarray | float,
        energy: np.ndarray | float,
    ) -> np.ndarray | float:
        """The touchdown angle [rad] from the apex ``(apex_speed, energy)`` [m/s, J]
        toward ``target_speed`` [m/s], broadcast; NaN where the input is not physical:
        a speed outside :func:`~slip_gym.agents.base.physical_speeds`, or an energy that
        is not finite or below the apex's kinetic energy ``m v^2 / 2`` (no apex height
        at or above the ground; the template's ``invalid_state``)."""
        v, t, e = np.broadcast_arrays(*(as_real_array(x, name) for x, name in (
            (apex_speed, "apex_speed"), (target_speed, "target_speed"), (energy, "energy"))))
        ok = (physical_speeds(v, t, self.speed_max) & np.isfinite(e)
              & (0.5 * self.params.mass * np.square(v) <= e))
        out = np.full(v.shape, np.nan)
        out[ok] = self._angles_at_energy(v[ok], t[ok], e[ok])
        return float(out) if out.ndim == 0 else out

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        """Touchdown angles [rad] for flat float64 arrays of finite inputs."""
        raise NotImplementedError

    def _angles(self, apex_speed: np.ndarray, target_speed: np.ndarray) -> np.ndarray:
        return self._angles_at_energy(apex_speed, target_speed,
                                      np.asarray(self.policy.energy_at(apex_speed, self.params)))


class DeadbeatEnergyAgent(EnergyAgent):
    """Solves ``f(v, alpha, E'; E) = v_cmd`` online for every query (see the module
    docstring)."""

    kind: ClassVar[str] = "deadbeat_energy"

    def _angles_at_energy(self, apex_speed: np.ndarray, target_speed: np.ndarray,
                          energy: np.ndarray) -> np.ndarray:
        res = self.solve(apex_speed, target_speed, energy)
        c = self.config
        return np.where(res.outcome == NO_VALID_ANGLE, 0.5 * (c.angle_min + c.angle_max),
                        res.angle)

    def _angle(self, apex_speed: float, target_speed: float) -> float:
        c, p, pol = self.config, self.params, self.policy
        v_cmd = pol.commanded_speed(apex_speed, target_speed)
        a, _, code = _solve_energy_one(apex_speed, v_cmd, pol.energy_at(v_cmd, p),
                                       pol.energy_at(apex_speed, p), c.angle_min, c.angle_max,
                                       c.n_scan, c.speed_tol, c.angle_tol, p.mass,
                                       p.stiffness, p.rest_length, p.gravity)
        return a if code != NO_VALID_ANGLE else 0.5 * (c.angle_min + c.angle_max)
