"""The Ray backend without a cluster: the ``RayVecEnv`` over an in-process stand-in for
Ray's actor API, the address checks and the command line's refusals and messages.

The stand-in (:class:`_InProcessRay`) runs each actor's methods in this process and sends
every argument and result through cloudpickle, as Ray does between processes, so what
is tested is ``RayVecEnv``'s own work: splitting the environments over actors, the
seeds, the actions, the order of what comes back. ``tests/test_ray_cluster.py`` (slow)
runs the same code on a real two-node cluster.
"""

from __future__ import annotations

import socket
import sys

import cloudpickle
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from slip_gym import agents
from slip_gym.agents import ray_backend
from slip_gym.agents.builder import agent_config
from slip_gym.agents.ray_backend import BackendUnavailableError, RayVecEnv, parse_address
from slip_gym.cli import main
from slip_gym.config import load_slip_config


def _through_pickle(value):
    return cloudpickle.loads(cloudpickle.dumps(value))


class _RayActorError(Exception):
    pass


class _Ref:
    def __init__(self, value=None, error=None):
        self.value, self.error = value, error


class _Method:
    def __init__(self, actor, name):
        self.actor, self.name = actor, name

    def remote(self, *args, **kwargs):
        if self.actor.dead:
            return _Ref(error=_RayActorError("The actor died unexpectedly"))
        out = getattr(self.actor.instance, self.name)(*_through_pickle(args),
                                                      **_through_pickle(kwargs))
        return _Ref(_through_pickle(out))


class _Actor:
    def __init__(self, instance, options):
        self.instance, self.options, self.dead = instance, options, False

    def __getattr__(self, name):
        return _Method(self, name)


class _ActorClass:
    def __init__(self, cls, options):
        self.cls, self.opts = cls, options

    def options(self, **options):
        return _ActorClass(self.cls, {**self.opts, **options})

    def remote(self, *args):
        return _Actor(self.cls(*_through_pickle(args)), self.opts)


class _InProcessRay:
    """Ray's actor API in this process (see the module docstring)."""

    class exceptions:  # the name of Ray's module
        RayActorError = _RayActorError

    def __init__(self, cpus):
        self.cpus, self.killed, self.shut_down = cpus, [], False

    def is_initialized(self):
        return True

    def init(self, **kwargs):
        raise AssertionError(f"ray.init must not be called here ({kwargs})")

    def cluster_resources(self):
        return {"CPU": float(self.cpus)}

    def remote(self, **options):
        return lambda cls: _ActorClass(cls, options)

    def get(self, refs):
        for r in refs if isinstance(refs, list) else [refs]:
            if r.error is not None:
                raise r.error
        return [r.value for r in refs] if isinstance(refs, list) else refs.value

    def kill(self, actor):
        self.killed.append(actor)

    def shutdown(self):
        self.shut_down = True


@pytest.fixture
def fake_ray(monkeypatch):
    ray = _InProcessRay(cpus=3)
    monkeypatch.setitem(sys.modules, "ray", ray)
    return ray


def _ppo(**overrides):
    cfg = agent_config("ppo", "human", None, {"n_steps": 64, "batch_size": 64, "n_epochs": 2,
                                              "eval_episodes": 0, "eval_pairs": 100,
                                              **overrides})
    return agents.make("ppo", params=load_slip_config("human").params, **cfg)


def test_ray_vec_env_gives_the_transitions_of_a_dummy_vec_env(fake_ray):
    factory = _ppo()._env_factory()
    ray_env = make_vec_env(factory, n_envs=5, seed=3, vec_env_cls=RayVecEnv)
    plain = make_vec_env(factory, n_envs=5, seed=3, vec_env_cls=DummyVecEnv)
    # 3 CPUs for 5 envs: 3 actors of 2, 2 and 1 envs, each reserving one CPU, spread
    assert ray_env.slices == [(0, 2), (2, 4), (4, 5)]
    assert all(a.options == {"num_cpus": 1.0, "scheduling_strategy": "SPREAD"}
               for a in ray_env.actors)
    assert np.array_equal(ray_env.reset(), plain.reset())
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(60):
        actions = rng.uniform(-1.0, 1.0, (5, 1)).astype(np.float32)
        got, want = ray_env.step(actions), plain.step(actions)
        for a, b in zip(got[:3], want[:3], strict=True):
            assert np.array_equal(a, b)
        for a, b in zip(got[3], want[3], strict=True):
            assert a.keys() == b.keys()
            if "terminal_observation" in a:  # an episode ended: reset in its actor
                ends += 1
                assert np.array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["episode"]["r"] == b["episode"]["r"]
    assert ends > 0
    assert ray_env.env_is_wrapped(Monitor) == [True] * 5
    specs = ray_env.env_method("get_wrapper_attr", "spec", indices=[4, 1])
    assert [s.id for s in specs] == ["slip_gym/SlipReturnMap-v0"] * 2
    ray_env.set_attr("marker", 7, indices=[3])
    assert ray_env.get_attr("marker", [3]) == [7]
    ray_env.close()
    plain.close()
    assert len(fake_ray.killed) == 3 and not fake_ray.shut_down  # the connection is not ours


def test_envs_per_actor_is_kept_and_checked(fake_ray):
    factory = _ppo()._env_factory()
    env = RayVecEnv([factory] * 4, envs_per_actor=3)
    assert env.slices == [(0, 3), (3, 4)]
    env.close()
    with pytest.raises(ValueError, match="envs_per_actor must be an integer >= 1 or None, got 0"):
        RayVecEnv([factory], envs_per_actor=0)
    with pytest.raises(ValueError, match="at least one"):
        RayVecEnv([])


def test_a_lost_actor_is_an_error_naming_the_envs(fake_ray):
    env = RayVecEnv([_ppo()._env_factory()] * 2)
    env.reset()
    env.actors[1].dead = True
    env.step_async(np.zeros((2, 1), np.float32))
    with pytest.raises(ConnectionError, match=r"envs 0-0, 1-1 in 2 actors\) failed or is gone"):
        env.step_wait()


def test_ppo_trains_to_the_same_weights_on_ray_as_in_this_process(fake_ray, tmp_path):
    weights = []
    for vec_env in ("ray", "dummy"):
        agent = _ppo(n_envs=3, vec_env=vec_env)
        agent.train(out_dir=tmp_path / vec_env, total_timesteps=192, progress=False)
        weights.append(agent._model().policy.state_dict())
    ray_weights, local = weights
    assert ray_weights.keys() == local.keys()
    assert all((ray_weights[k] == local[k]).all() for k in local)


def test_addresses_are_checked():
    assert parse_address("auto") is None
    assert parse_address("10.0.0.5:6379") == ("10.0.0.5", 6379)
    assert parse_address("ray://head.example:10001") == ("head.example", 10001)
    for bad in ("head", "head:", ":6379", "head:0", "head:70000", "ray://head", "http://h:1/x"):
        with pytest.raises(ValueError, match=f"--address {bad!r}: not a Ray address"):
            parse_address(bad)


def _closed_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_no_cluster_at_the_address_is_named(monkeypatch):
    ray = _InProcessRay(cpus=1)
    ray.is_initialized = lambda: False
    monkeypatch.setitem(sys.modules, "ray", ray)
    port = _closed_port()
    with pytest.raises(BackendUnavailableError,
                       match=f"--address '127.0.0.1:{port}': no Ray cluster there"):
        ray_backend.connect(f"127.0.0.1:{port}")
    with pytest.raises(BackendUnavailableError, match=f"ray://127.0.0.1:{port}"):
        ray_backend.connect(f"ray://127.0.0.1:{port}")


def _cli(capsys, *argv):
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr().err.strip().splitlines()


def test_train_on_ray_without_ray_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if not installed
    rc, err = _cli(capsys, "train", "ppo", "--out", tmp_path / "p", "--backend", "ray",
                   "--workers", "2", "--quiet")
    assert rc == 2 and len(err) == 1 and "pip install 'slip-gym[ray]'" in err[0]
    assert not (tmp_path / "p").exists()


def test_train_on_an_absent_cluster_names_its_address(tmp_path, capsys, monkeypatch):
    ray = _InProcessRay(cpus=1)
    ray.is_initialized = lambda: False
    monkeypatch.setitem(sys.modules, "ray", ray)
    port = _closed_port()
    rc, err = _cli(capsys, "train", "ppo", "--out", tmp_path / "p", "--backend", "ray",
                   "--address", f"127.0.0.1:{port}", "--workers", "2", "--total-steps", "64",
                   "--quiet")
    assert rc == 2 and len(err) == 1
    assert f"--address '127.0.0.1:{port}': no Ray cluster there" in err[0]
    assert not (tmp_path / "p").exists()


def test_train_refuses_backend_options_that_do_not_apply(tmp_path, capsys, fake_ray):
    rc, err = _cli(capsys, "train", "deadbeat", "--out", tmp_path / "d", "--backend", "ray")
    assert rc == 2 and len(err) == 1 and "--backend" in err[0] and "deadbeat" in err[0]
    rc, err = _cli(capsys, "train", "ppo", "--out", tmp_path / "p", "--address", "auto")
    assert rc == 2 and len(err) == 1 and "--address 'auto'" in err[0]
    assert "--backend ray only" in err[0]
    rc, err = _cli(capsys, "train", "ppo", "--out", tmp_path / "p", "--backend", "ray",
                   "--address", "nowhere")
    assert rc == 2 and len(err) == 1 and "--address 'nowhere': not a Ray address" in err[0]
    assert not (tmp_path / "p").exists() and not (tmp_path / "d").exists()


def test_compare_takes_the_address_and_checks_it(tmp_path):
    # imported on use: the command module under test
    from slip_gym.cli import build_parser
    from slip_gym.commands.compare import config_from_args

    args = build_parser().parse_args(["compare", "--config", "humanoid", "--backend", "ray",
                                      "--address", "ray://head:10001"])
    config = config_from_args(args)
    assert (config.backend, config.ray_address) == ("ray", "ray://head:10001")
    old = build_parser().parse_args(["compare", "--config", "humanoid", "--ray-address", "auto"])
    assert config_from_args(old).ray_address == "auto"
    bad = build_parser().parse_args(["compare", "--config", "humanoid", "--address", "head"])
    with pytest.raises(ValueError, match="compare config: ray_address 'head': not a Ray"):
        config_from_args(bad)
