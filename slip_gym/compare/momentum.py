"""Where the G1's centroidal angular momentum (CAM) comes from, measured on a
``HumanoidRun`` env: what ``benchmarks/bench_humanoid_momentum.py`` prints.

Per stride, the pitch component ``k_y`` [kg m^2/s] of the CAM ``k = A_G,ang(q) qd``
about the CoM (world axes):

- **impact**: its change from the last tick before the stance sole's first MuJoCo
  contact force to ``impact_ms`` after it (the touchdown impulse);
- **stance**: its change from there to the controller's lift-off (the ground moment
  about the CoM integrated over the stance);
- **lift-off split**: ``k`` at lift-off as the sum of the columns of ``A_G,ang`` times
  the joint velocities of each group of :data:`GROUPS`: the floating base (the whole
  body turning and moving as one), the stance leg's joints, the swing leg's, the
  waist's and the arms'.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym.agents.builder import build_agent
from slip_gym.config import CONFIG_DIR
from slip_gym.robots import g1

__all__ = ["GROUPS", "measure"]

#: the groups of joints the lift-off CAM is split by
GROUPS = ("base", "stance_leg", "swing_leg", "waist", "arms")


def measure(env_id: str, speed: float, strides: int, impact_ms: float) -> list[dict]:
    """One steady episode of ``env_id`` (a ``HumanoidRun`` id) at ``speed`` [m/s],
    ``strides`` strides placed by deadbeat for the env's own SLIP set: per completed
    stride the pitch CAM ``k_y`` [kg m^2/s] changes over the touchdown impact
    (``impact_ms`` [ms] from the stance sole's first contact) and over the stance, its
    value at the controller's lift-off, the same as the env reports it, and the lift-off
    value split by :data:`GROUPS` (see the module docstring)."""
    env = gym.make(env_id, max_episode_steps=strides)
    # deadbeat for the env's own SLIP set (v0: g1, v1: g1_v1)
    agent = build_agent("deadbeat", CONFIG_DIR / "agents" / "deadbeat_g1.yaml",
                        env.unwrapped.PARAMS)
    obs, _ = env.reset(seed=0, options={"apex_speed": speed, "target_schedule": [speed]})
    runner = env.unwrapped.runner
    robot = runner.robot

    def v_index(names) -> np.ndarray:
        return np.array([robot.get_joint_v_offset(n) for n in names], dtype=int)

    columns = {
        "left": v_index(g1.LEG_JOINTS["left"]), "right": v_index(g1.LEG_JOINTS["right"]),
        "waist": v_index(g1.WAIST_JOINTS),
        "arms": v_index((*g1.ARM_JOINTS["left"], *g1.ARM_JOINTS["right"])),
    }
    ticks: list[tuple[float, np.ndarray, dict[str, float], bool]] = []
    step = runner.step

    def recorded_step() -> None:
        # the tick's start time (the gait's events are stamped with it) and the state it
        # sensed; state.qd is a view of Placo's state that the next tick overwrites
        t0 = runner.t
        step()
        A = np.asarray(robot.centroidal_map())[3:]
        qd = np.array(robot.state.qd)
        force = runner.log.force[-1]
        ticks.append((t0, A, qd, {"left": force[0], "right": force[1]}))

    runner.step = recorded_step
    for _ in range(strides):
        action, _ = agent.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()
    t = np.array([x[0] for x in ticks])
    rows = []
    for stride in runner.strides:
        if not stride.complete:
            continue
        side = stride.side
        i_td = int(np.searchsorted(t, stride.t_touchdown))
        # the stance sole's first contact: back from the controller's touchdown
        i0 = i_td
        while i0 > 0 and ticks[i0 - 1][3][side] > 0.0:
            i0 -= 1
        i1 = min(i0 + round(impact_ms), len(ticks) - 1)
        i_lo = min(int(np.searchsorted(t, stride.t_liftoff)), len(ticks) - 1)

        def k(i: int) -> np.ndarray:
            return ticks[i][1] @ ticks[i][2]

        before = k(max(i0 - 1, 0))
        A, qd = ticks[i_lo][1], ticks[i_lo][2]
        other = "left" if side == "right" else "right"
        split = {
            "base": A[:, :6] @ qd[:6],
            "stance_leg": A[:, columns[side]] @ qd[columns[side]],
            "swing_leg": A[:, columns[other]] @ qd[columns[other]],
            "waist": A[:, columns["waist"]] @ qd[columns["waist"]],
            "arms": A[:, columns["arms"]] @ qd[columns["arms"]],
        }
        rows.append({
            "impact_y": float(k(i1)[1] - before[1]),
            "stance_y": float(k(i_lo)[1] - k(i1)[1]),
            "liftoff_y": float(k(i_lo)[1]),
            # the same tick's value as the env reports it (info["angular_momentum_liftoff"])
            "liftoff_controller_y": float(stride.angular_momentum_liftoff[1]),
            **{f"liftoff_{g}_y": float(v[1]) for g, v in split.items()},
        })
    return rows
