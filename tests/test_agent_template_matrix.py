"""Every agent name on every registered env: built for the env's template and run, or
refused with the one mismatch error; a saved agent refused on another template's env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401 - registers the envs
from slip_gym import agents
from slip_gym.slip.template import TemplateMismatchError

ENV_IDS = sorted(i for i in gym.registry if i.startswith("slip_gym/"))
HUMANOID_DEFAULT = "slip_gym/HumanoidRun-v2"  # the humanoid id of the default suite

#: Training budgets that exercise every code path in seconds (the configs' seeds).
_PPO_TINY = {"total_timesteps": 128, "n_envs": 1, "n_steps": 64, "batch_size": 64,
             "n_epochs": 1, "eval_freq": 128, "eval_episodes": 0, "eval_pairs": 10,
             "checkpoint_freq": 128}
TINY: dict[str, dict] = {
    "inverse_net": {"max_epochs": 1, "dataset": {"n_valid": 2000, "workers": 1}},
    "inverse_net_3d": {"max_epochs": 1, "n_samples": 2000},
    "inverse_net_energy": {"max_epochs": 1, "n_samples": 500},
    "ppo": _PPO_TINY, "ppo_3d": _PPO_TINY, "ppo_energy": _PPO_TINY,
}


def _marks(env_id: str) -> list:
    slow = env_id.startswith("slip_gym/HumanoidRun") and env_id != HUMANOID_DEFAULT
    return [pytest.mark.slow] if slow else []


_ENVS: dict[str, gym.Env] = {}


def _env(env_id: str) -> gym.Env:
    """One env per id for the whole module (a humanoid costs seconds to build)."""
    if env_id not in _ENVS:
        _ENVS[env_id] = gym.make(env_id)
    return _ENVS[env_id]


def _ready(agent: agents.AgentBase, tmp_path) -> agents.AgentBase:
    """The agent trained on its template with a tiny budget where it learns."""
    if agent.kind.startswith("ppo"):
        agent.train(out_dir=tmp_path / "ppo", progress=False)
    elif agent.kind.startswith("inverse_net"):
        agent.train(progress=False)
    return agent


@pytest.mark.parametrize("name", sorted(agents.AGENTS))
@pytest.mark.parametrize("env_id", [pytest.param(i, marks=_marks(i)) for i in ENV_IDS])
def test_every_agent_on_every_env_builds_for_its_template_or_is_refused(env_id, name,
                                                                        tmp_path):
    env = _env(env_id)
    template = env.unwrapped.template
    try:
        kind = agents.agent_for_template(name, template)
    except TemplateMismatchError as err:
        assert agents.template_kind_of(name) != template.kind
        assert str(err).count("SLIP template") == 2  # names both
        with pytest.raises(TemplateMismatchError):
            agents.make(name, env=env)
        return
    assert agents.algorithm_of(kind) == agents.algorithm_of(name)
    agent = _ready(agents.make(name, env=env, **TINY.get(kind, {})), tmp_path)
    assert agent.kind == kind and agent.template.same_as(template)
    agent.check_env(env)
    obs, _ = env.reset(seed=5)
    statuses = []
    for _ in range(5):
        action, _ = agent.predict(obs, deterministic=True)
        assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
        obs, _, terminated, truncated, info = env.step(action)
        statuses.append(info["status"])
        if terminated or truncated:
            obs, _ = env.reset()
    # on the template itself the exact answer lands every stride (a robot may still fall:
    # HumanoidRun-v0's default episodes do)
    if agents.algorithm_of(kind) == "deadbeat" and env_id.startswith("slip_gym/SlipReturnMap"):
        assert statuses == ["ok"] * 5, statuses


def _saved(name: str, env_id: str, tmp_path) -> str:
    directory = tmp_path / f"{name}-{env_id.replace('/', '_')}"
    agents.make(name, env=_env(env_id)).save(directory)
    return directory


@pytest.mark.parametrize("env_id", [pytest.param(i, marks=_marks(i)) for i in ENV_IDS])
def test_a_saved_agent_is_refused_on_an_env_of_another_template(env_id, tmp_path):
    """Deadbeat saved for each SLIP env, loaded for ``env_id``: accepted where the
    template is the same, else refused naming both templates."""
    env = _env(env_id)
    for source in ("slip_gym/SlipReturnMap-v0", "slip_gym/SlipReturnMap3D-v0",
                   "slip_gym/SlipReturnMapEnergy-v0"):
        directory = _saved("deadbeat", source, tmp_path)
        if _env(source).unwrapped.template.same_as(env.unwrapped.template):
            assert agents.load(directory, env=env).template.same_as(env.unwrapped.template)
            continue
        with pytest.raises(TemplateMismatchError, match=r"built for the .*follows the "):
            agents.load(directory, env=env)
        with pytest.raises(TemplateMismatchError):
            agents.load(directory).check_env(env)


def test_deadbeat_on_the_energy_humanoid_is_the_energy_agent():
    """The plain name on HumanoidRun-v2 builds the energy template's deadbeat, with the
    env's policy; the planar one is refused by the env's template."""
    env = _env(HUMANOID_DEFAULT)
    agent = agents.make("deadbeat", env=env)
    assert agent.kind == "deadbeat_energy" and agent.policy == env.unwrapped.policy
    planar = agents.make("deadbeat", params=env.unwrapped.slip_params)
    with pytest.raises(TemplateMismatchError, match=r"planar SLIP template.*energy-regulating"):
        planar.check_env(env)
