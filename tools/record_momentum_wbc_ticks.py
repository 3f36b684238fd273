"""Record ticks of the momentum-aware QP: its inputs and its solutions, as a test fixture.

Each tick recorded is what :class:`~slip_gym.controllers.momentum_wbc.MomentumWbc` sees
when the loop calls its ``solve``: the pinocchio state ``q``, ``qd`` and every target set
between ticks (contacts, sole, CoM, trunk and CAM targets, force targets, sole
stiffnesses, swing weights, arm weight, trunk yaw free), and what it returns (``ok``,
``qdd``, each sole's wrench, the torques, whether the joint-limit fallback gave them).
The episodes are HumanoidRun-v2's and -v1's as ``gymnasium.make`` gives them, reset with
:data:`SEED` and stepped by the deadbeat agent of their SLIP set, and
:data:`STAND_SECONDS` of standing on both soles (``G1Loop``'s stand gait) with v2's
controller and a push; the ticks kept are every tick within two of a contact change,
every tick the joint-limit fallback solved and an evenly spread sample of the rest. The
gains and the posture bend of each episode's controller are stored with its ticks.

    python tools/record_momentum_wbc_ticks.py --out tests/data/momentum_wbc_ticks.npz

``tests/test_momentum_wbc_ticks.py`` replays the recorded inputs and checks the QP's
solutions against the recorded ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from slip_gym.io import atomic_path

SEED = 7
#: episode: (SLIP set of its deadbeat agent, agent name, strides, ticks kept)
EPISODES = {
    "v2": ("g1_v2", "deadbeat_energy", 12, 200),
    "v1": ("g1_v1", "deadbeat", 2, 50),
    "stand": (None, None, 0, 30),
}
#: the standing episode [s]: v2's controller on both soles, pushed from 0.1 s to 0.2 s
STAND_SECONDS = 0.3
#: the per-tick input arrays, in the order :func:`inputs` writes them
INPUT_KEYS = ("q", "qd", "contact", "foot_target", "foot_rotation", "com_target",
              "com_active", "trunk_target", "trunk_yaw_free", "cam_target", "force_target",
              "foot_kp", "swing_weights", "arm_weight")
OUTPUT_KEYS = ("ok", "qdd", "wrench", "tau", "joint_limit_fallback")
SIDES = ("left", "right")


def inputs(wbc: Any) -> dict[str, np.ndarray]:
    """What one ``solve`` of ``wbc`` reads: its state and targets (a force target of None
    is NaN)."""
    return {
        "q": np.array(wbc.robot.state.q, float),
        "qd": np.array(wbc.robot.state.qd, float),
        "contact": np.array([wbc.contact[s] for s in SIDES]),
        "foot_target": np.array([np.stack(wbc.foot_target[s]) for s in SIDES]),
        "foot_rotation": np.array([wbc.foot_rotation[s] for s in SIDES]),
        "com_target": np.stack(wbc.com_target),
        "com_active": np.array(wbc.com_active),
        "trunk_target": np.array(wbc.trunk_target, float),
        "trunk_yaw_free": np.array(wbc.trunk_yaw_free),
        "cam_target": np.array(wbc.cam_target, float),
        "force_target": np.array([np.full(3, np.nan) if wbc.force_target[s] is None
                                  else wbc.force_target[s] for s in SIDES]),
        "foot_kp": np.array([wbc.foot_kp[s] for s in SIDES]),
        "swing_weights": np.array([wbc.swing_weights[s] for s in SIDES]),
        "arm_weight": np.array(wbc.arm_weight),
    }


def outputs(result: Any) -> dict[str, np.ndarray]:
    """A ``MomentumWbcResult``'s solution."""
    return {
        "ok": np.array(result.ok),
        "qdd": np.array(result.qdd, float),
        "wrench": np.array([result.wrench[s] for s in SIDES]),
        "tau": np.array(result.tau, float),
        "joint_limit_fallback": np.array(result.joint_limit_fallback),
    }


def _record(wbc: Any, ticks: list[dict]) -> None:
    """Make ``wbc.solve`` append each tick's inputs and outputs to ``ticks``."""
    solve = wbc.solve

    def recording_solve():
        tick = inputs(wbc)
        result = solve()
        tick.update(outputs(result))
        ticks.append(tick)
        return result

    wbc.solve = recording_solve


def record_episode(episode: str) -> tuple[list[dict], Any, float]:
    """Every tick of ``episode`` (a key of :data:`EPISODES`): inputs and outputs, the
    controller's gains and the posture bend."""
    import gymnasium as gym

    import slip_gym  # noqa: F401  (registers the envs)
    from slip_gym.agents.builder import build_agent
    from slip_gym.config import CONFIG_DIR
    from slip_gym.controllers.g1_loop import G1Loop
    from slip_gym.controllers.running import load_run_config
    from slip_gym.envs.humanoid_run import VERSIONS

    ticks: list[dict] = []
    if episode == "stand":
        config = load_run_config(CONFIG_DIR / "humanoid" / VERSIONS["v2"].run_config).humanoid
        loop = G1Loop(config, "stand", controller="momentum_wbc")
        loop.add_push(0.1, 0.1, np.array([40.0, 10.0, 0.0]))
        _record(loop.wbc, ticks)
        loop.run(STAND_SECONDS)
        return ticks, loop.wbc.gains, config.bend
    slip_set, agent_name, strides, _ = EPISODES[episode]
    agent = build_agent(agent_name, None, slip_set)
    env = gym.make(f"slip_gym/HumanoidRun-{episode}", max_episode_steps=strides)
    obs, _ = env.reset(seed=SEED)
    runner = env.unwrapped.runner
    _record(runner.wbc, ticks)
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(agent.predict(obs, deterministic=True)[0])
        done = terminated or truncated
    gains, bend = runner.wbc.gains, runner.config.bend
    env.close()
    return ticks, gains, bend


def select(ticks: list[dict], count: int) -> np.ndarray:
    """Indices of the ticks kept: within two ticks of a contact change, every tick
    solved by the joint-limit fallback or failed, then evenly spread over the rest up to
    ``count``."""
    contact = np.array([t["contact"] for t in ticks])
    change = np.flatnonzero(np.any(contact[1:] != contact[:-1], axis=1)) + 1
    near = {int(i + d) for i in change for d in range(-2, 3) if 0 <= i + d < len(ticks)}
    near |= {i for i, t in enumerate(ticks) if t["joint_limit_fallback"] or not t["ok"]}
    rest = np.array([i for i in range(len(ticks)) if i not in near])
    spread = rest[np.linspace(0, rest.size - 1, max(count - len(near), 0)).astype(int)]
    return np.unique(np.concatenate([sorted(near), spread]).astype(int))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="the .npz to write")
    args = parser.parse_args(argv)
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {"seed": SEED, "episodes": {}}
    for version, (_, _, _, count) in EPISODES.items():
        ticks, gains, bend = record_episode(version)
        keep = select(ticks, count)
        for key in (*INPUT_KEYS, *OUTPUT_KEYS):
            arrays[f"{version}/{key}"] = np.array([ticks[i][key] for i in keep])
        meta["episodes"][version] = {"gains": dataclasses.asdict(gains), "bend": bend,
                                     "ticks": len(keep), "episode_ticks": len(ticks),
                                     "tick_index": keep.tolist()}
        print(f"{version}: {len(keep)} of {len(ticks)} ticks, "
              f"{int(np.sum(~arrays[f'{version}/ok']))} failed, "
              f"{int(np.sum(arrays[f'{version}/joint_limit_fallback']))} fallbacks, "
              f"contacts {sorted({tuple(c) for c in arrays[f'{version}/contact'].tolist()})}")
    arrays["meta"] = np.array(json.dumps(meta))
    with atomic_path(args.out) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
