"""Tracking-error figures of an agent of the energy-regulating SLIP, measured on the energy
map.

The held-out set is ``n`` queries ``(v, v*, E)``: apex speeds and targets uniform over
``[speed_min, speed_max]^2`` and apex heights ``y`` uniform over
``h* +- height_span`` (``E = m g y + m v^2/2``), drawn with their own seed and kept when
the commanded speed ``v_cmd`` of the agent's policy is *feasible*: the deadbeat finds an
angle whose stride lands on it within ``1e-9`` m/s. The agent's angle for each query
(:meth:`~slip_gym.agents.deadbeat_energy.EnergyAgent.touchdown_angle_at_energy`) is
simulated with :func:`slip_gym.slip.energy_return_map_codes` at the policy's ``E'``; the
relative tracking error is ``|f(v, alpha, E'; E) - v_cmd| / v_cmd``, infinite where the
stride fails (:func:`slip_gym.agents.evaluation.tracking_stats` summarises them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slip_gym.agents.deadbeat_energy import EnergyAgent, solve_energy_batch
from slip_gym.agents.evaluation import TrackingStats, tracking_stats
from slip_gym.slip import energy_return_map_codes
from slip_gym.slip.params import SlipParams

__all__ = ["EnergyQueries", "energy_agent_stats", "energy_errors", "feasible_energy_queries"]


@dataclass(frozen=True)
class EnergyQueries:
    """Held-out queries: apex speed ``v`` [m/s], target ``target`` [m/s], current energy
    ``energy`` [J], the policy's ``commanded_speed`` [m/s] and ``next_energy`` [J], and
    the deadbeat ``angle`` [rad] that lands on the command."""

    v: np.ndarray
    target: np.ndarray
    energy: np.ndarray
    commanded_speed: np.ndarray
    next_energy: np.ndarray
    angle: np.ndarray


def feasible_energy_queries(agent: EnergyAgent, n: int, height_span: float = 0.015,
                            seed: int = 12345) -> EnergyQueries:
    """``n`` feasible held-out queries for ``agent``'s SLIP, bounds and policy."""
    c, p = agent.config, agent.params
    rng = np.random.default_rng(seed)
    parts: list[tuple[np.ndarray, ...]] = []
    have = 0
    while have < n:
        m = max(64, int(1.2 * (n - have)))
        v = rng.uniform(c.speed_min, c.speed_max, m)
        t = rng.uniform(c.speed_min, c.speed_max, m)
        y = rng.uniform(agent.policy.apex_height - height_span,
                        agent.policy.apex_height + height_span, m)
        e = agent.energy_of(v, y)
        res = solve_energy_batch(v, t, e, p, agent.policy, c.angle_min, c.angle_max)
        ok = res.reachable & (np.abs(res.residual) <= 1e-9)
        parts.append((v[ok], t[ok], e[ok], res.commanded_speed[ok], res.next_energy[ok],
                      res.angle[ok]))
        have += int(ok.sum())
    columns = [np.concatenate(col)[:n] for col in zip(*parts, strict=True)]
    return EnergyQueries(*columns)


def energy_errors(params: SlipParams, queries: EnergyQueries, angle: np.ndarray) -> np.ndarray:
    """``|f(v, angle, E'; E) - v_cmd| / v_cmd`` of each query's stride at ``angle`` [rad]
    on the energy map of ``params``; infinite where the stride fails."""
    q = queries
    v_next, codes, _ = energy_return_map_codes(q.v, np.asarray(angle, np.float64),
                                               q.next_energy, params, energy=q.energy)
    err = np.abs(v_next - q.commanded_speed) / q.commanded_speed
    return np.where(codes == 0, err, np.inf)


def energy_agent_stats(agent: EnergyAgent, queries: EnergyQueries) -> TrackingStats:
    """Tracking figures of ``agent`` on ``queries`` (its vectorised
    ``touchdown_angle_at_energy``, simulated)."""
    q = queries
    angle = agent.touchdown_angle_at_energy(q.v, q.target, q.energy)
    return tracking_stats(energy_errors(agent.params, q, angle))
