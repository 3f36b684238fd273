"""Input a careless or hostile user gives: refused with an error naming it, never silently
converted or answered.

- strings, bytes and complex numbers are a ``TypeError`` in the return maps, every env's
  action and the agents (never parsed, never cut to their real part);
- an agent answers NaN for a state that is not physical (a negative speed, one faster
  than the template's apex can be, a non-finite one), where the return map says
  ``invalid_state``;
- bounds and sizes checked before any work: ``max_episode_steps=-1``, plot angles and
  speed ranges, ``run-humanoid --seconds``, table sizes, saved tables' answers;
- no surprise: a step after the episode ended, a ``reset_mask`` before the first reset,
  an agent with a mode that uses none, a symbolically linked output folder, a dashboard
  over a folder without runs, ``agent.json`` holding what JSON has no number for.
"""

from __future__ import annotations

import itertools
import json
import math
import os

import gymnasium as gym
import numpy as np
import pytest

import slip_gym  # noqa: F401  (registers the envs)
from slip_gym import agents
from slip_gym.agents.base import DIGEST_KEY, METADATA_FILE, payload_digest
from slip_gym.agents.mlp import MlpWeights
from slip_gym.cli import main
from slip_gym.slip import SlipParams, energy_return_map, return_map, return_map_3d

SLIP_ENVS = ("slip_gym/SlipReturnMap-v0", "slip_gym/SlipReturnMap3D-v0",
             "slip_gym/SlipReturnMapEnergy-v0")
NOT_REAL = ("5", b"5", 5 + 1j, np.complex128(5 + 0j), np.str_("5"))


# -- strings, bytes and complex numbers ------------------------------------------------------


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_return_maps_refuse_what_is_not_a_real_number(bad):
    p = SlipParams()
    a = math.radians(68.0)
    calls = [lambda: return_map(bad, a, p), lambda: return_map(5.0, bad, p),
             lambda: return_map_3d(bad, a, 0.0, p), lambda: return_map_3d(5.0, a, bad, p),
             lambda: energy_return_map(bad, a, p.energy, p),
             lambda: energy_return_map(5.0, a, bad, p),
             lambda: energy_return_map(5.0, a, p.energy, p, energy=bad)]
    for call in calls:
        with pytest.raises(TypeError, match="must be numeric"):
            call()
    # real scalars of every kind still take the scalar path
    for v in (5, 5.0, np.float32(5.0), np.int64(5)):
        v_next, status = return_map(v, a, p)
        assert isinstance(v_next, float) and status == "ok"


def _bad_actions(env: gym.Env) -> list:
    good = [float(x) for x in env.action_space.low]
    return ["1.1", b"1.1", [1.1 + 1j, *good[1:]], np.array([1.1 + 1j, *good[1:]]),
            [str(x) for x in good], np.array(good, dtype="U8"), [complex(x) for x in good]]


@pytest.mark.parametrize("env_id", SLIP_ENVS)
def test_env_actions_refuse_strings_bytes_and_complex_numbers(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    for action in _bad_actions(env):
        with pytest.raises(TypeError, match="action must be"):
            env.step(action)
    env.step(env.action_space.low)  # nothing was stepped before


def test_vector_env_actions_refuse_strings_and_complex_numbers():
    env = gym.make_vec("slip_gym/SlipReturnMap-v0", 2, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    for actions in (["1.1", "1.1"], [1.1 + 1j, 1.1], np.array([[1.1 + 0j], [1.1 + 0j]]),
                    np.array(["1.1", "1.1"])):
        with pytest.raises(TypeError, match="actions must be"):
            env.step(actions)


def test_humanoid_refuses_string_actions_and_a_step_after_the_episode_ended():
    """About 2 s of reset and two strides: the lowest angle twice from reset(seed=0)
    goes backward (as in test_stride_task)."""
    env = gym.make("slip_gym/HumanoidRun-v0", max_episode_steps=7)
    env.reset(seed=0)
    for action in ("1.1", [1.1 + 1j], np.array([1.1 + 0j])):
        with pytest.raises(TypeError, match="action must be"):
            env.step(action)
    terminated = False
    for _ in range(2):
        _, _, terminated, _, _ = env.step(env.action_space.low)
        if terminated:
            break
    assert terminated
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.low)


def _inverse_net() -> agents.AgentBase:
    """An inverse_net agent with fixed random weights: the dispatch does not depend on
    them."""
    sizes = (2, 20, 50, 20, 1)
    rng = np.random.default_rng(0)
    n = sum(a * b + b for a, b in itertools.pairwise(sizes))
    agent = agents.make("inverse_net")
    agent.weights = MlpWeights(sizes=np.array(sizes, np.int64), theta=rng.normal(0, 0.3, n),
                               x_mean=np.array([4.1, 4.1]), x_std=np.array([0.6, 0.6]),
                               y_mean=1.19, y_std=0.05)
    return agent


#: agent name -> (how to build it, a physical state [v, v*] or [v, v*, dtheta*])
AGENTS = {
    "deadbeat": (lambda: agents.make("deadbeat"), [4.5, 4.6]),
    "lookup_table": (lambda: agents.make("lookup_table"), [4.5, 4.6]),
    "raibert": (lambda: agents.make("raibert"), [4.5, 4.6]),
    "inverse_net": (_inverse_net, [4.5, 4.6]),
    "deadbeat_3d": (lambda: agents.make("deadbeat_3d"), [4.5, 4.6, 0.1]),
    "lookup_table_3d": (lambda: agents.make("lookup_table_3d", n_speed=3, n_target=3,
                                            n_heading=3), [4.5, 4.6, 0.1]),
    "raibert_3d": (lambda: agents.make("raibert_3d"), [4.5, 4.6, 0.1]),
    "deadbeat_energy": (lambda: agents.make("deadbeat_energy", slip="g1_energy"), [1.0, 1.1]),
    "lookup_table_energy": (lambda: agents.make("lookup_table_energy", slip="g1_energy"),
                            [1.0, 1.1]),
    "raibert_energy": (lambda: agents.make("raibert_energy", slip="g1_energy"), [1.0, 1.1]),
}


def _answer(agent, state):
    if len(state) == 3:
        return agent.touchdown_action(*state)
    return agent.touchdown_angle(*state)


@pytest.mark.parametrize("name", AGENTS)
def test_agents_refuse_strings_bytes_and_complex_numbers(name):
    build, state = AGENTS[name]
    agent = build()
    for bad in ([str(x) for x in state], [complex(x) for x in state],
                np.array(state, dtype="U8"), np.array(state, dtype=complex)):
        with pytest.raises(TypeError, match="observation must be numeric"):
            agent.predict(bad)
        with pytest.raises(TypeError, match="observation must be numeric"):
            agent.predict([bad, bad])
    for i, bad in itertools.product(range(len(state)), NOT_REAL):
        query = list(state)
        query[i] = bad
        with pytest.raises(TypeError, match="must be numeric"):
            _answer(agent, query)
        query[i] = [bad, bad]
        with pytest.raises(TypeError, match="must be numeric"):
            _answer(agent, query)


# -- states that are not physical ------------------------------------------------------------


@pytest.mark.parametrize("name", AGENTS)
def test_agents_answer_nan_where_the_return_map_says_invalid_state(name):
    build, state = AGENTS[name]
    agent = build()
    p = agent.params
    v_max = p.max_apex_speed
    rest = state[2:]
    nonsense = [[-4.5, -4.0], [1e300, state[1]], [state[0], 1e300], [-state[0], state[1]],
                [state[0], -state[1]], [1.01 * v_max, state[1]], [state[0], 1.01 * v_max],
                [math.inf, state[1]], [math.nan, state[1]]]
    for speeds in nonsense:
        if speeds[0] >= 0.0 and math.isfinite(speeds[0]) and speeds[0] > v_max:
            assert return_map(speeds[0], math.radians(80.0), p)[1] == "invalid_state"
        query = speeds + rest
        assert np.all(np.isnan(_answer(agent, query))), query
        assert np.all(np.isnan(agent.predict(np.array(query))[0])), query
    batch = np.array([state] + [s + rest for s in nonsense])
    actions, _ = agent.predict(batch)
    assert np.all(np.isfinite(actions[0]))  # the physical row is answered
    assert np.all(np.isnan(actions[1:]))
    # the fastest observation an env can give (its float32 bound) is answered
    top = np.nextafter(np.float32(v_max), np.float32(np.inf))
    assert np.all(np.isfinite(agent.predict(np.array([top, state[1], *rest], np.float32))[0]))


def test_energy_agents_answer_nan_for_an_energy_below_the_kinetic():
    agent = agents.make("deadbeat_energy", slip="g1_energy")
    m = agent.params.mass
    energy = agent.policy.energy_at(1.0, agent.params)
    angles = agent.touchdown_angle_at_energy(1.0, 1.1, [energy, 0.4 * m, -1.0, math.nan])
    assert np.isfinite(angles[0]) and np.all(np.isnan(angles[1:]))


# -- bounds and sizes ------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", SLIP_ENVS)
def test_gym_make_refuses_max_episode_steps_minus_one(env_id):
    with pytest.raises(ValueError, match="max_episode_steps must be an int >= 1, got -1"):
        gym.make(env_id, max_episode_steps=-1)
    assert gym.make(env_id, max_episode_steps=5).unwrapped.episode_horizon == 5


@pytest.mark.parametrize(("argv", "names"), [
    pytest.param(["plot", "return-map", *args], name, id=" ".join(args))
    for args, name in [
        (["--angles", "200"], "--angles"),
        (["--angles", "68", "-5"], "--angles"),
        (["--speed-range", "5", "1"], "--speed-range"),
        (["--speed-range", "3", "3"], "--speed-range"),
    ]] + [
    pytest.param(["plot", "return-map-3d", *args], name, id=" ".join(args))
    for args, name in [
        (["--apex-speed", "-1"], "--apex-speed"),
        (["--apex-speed", "100"], "--apex-speed"),
        (["--angle", "nan"], "--angle"),
        (["--angle", "95"], "--angle"),
        (["--speeds", "4", "nan"], "--speeds"),
    ]] + [
    # the old code ran this for ever, its log growing by 13 MB a simulated second
    pytest.param(["run-humanoid", "--seconds", "1e12"], "--seconds", id="seconds 1e12"),
])
def test_bad_plot_and_run_options_are_one_line_errors(argv, names, tmp_path, capsys):
    out = tmp_path / "out"
    extra = ["--out", str(out)] if argv[0] == "plot" else []
    try:
        code = main(argv + extra)
    except SystemExit as exit_:  # argparse's usage error
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert names in err[-1] and "Traceback" not in "\n".join(err)
    assert not out.exists()


def test_a_huge_table_is_refused_before_allocating(tmp_path):
    with pytest.raises(ValueError, match=r"n_speed x n_target\) is 10000000000"):
        agents.make("lookup_table", n_speed=100_000, n_target=100_000)
    with pytest.raises(ValueError, match=r"n_speed x n_target x n_heading\) is 8000000000"):
        agents.make("lookup_table_3d", n_speed=2000, n_target=2000, n_heading=2000)
    # a saved agent whose config asks for one is refused before its table is read
    small = agents.make("lookup_table", n_speed=3, n_target=3)
    small.save(tmp_path / "a")
    _edit_metadata(tmp_path / "a", lambda meta: meta["config"].update(n_speed=100_000,
                                                                       n_target=100_000))
    with pytest.raises(agents.AgentFileError, match=r"n_speed x n_target\) is 10000000000"):
        agents.load(tmp_path / "a")


def _edit_metadata(directory, edit) -> None:
    """Edit ``agent.json`` and digest it again, as a user who knows the format can."""
    meta = json.loads((directory / METADATA_FILE).read_text())
    edit(meta)
    meta[DIGEST_KEY] = payload_digest(directory, meta)
    (directory / METADATA_FILE).write_text(json.dumps(meta))


@pytest.mark.parametrize(("name", "entry"), [("lookup_table", (0, 0)),
                                             ("lookup_table_3d", (0, 0, 0, 1)),
                                             ("lookup_table_energy", (0, 0, 0))])
def test_a_saved_table_answering_outside_the_action_bounds_is_refused(name, entry, tmp_path):
    kwargs = {"slip": "g1_energy"} if name.endswith("_energy") else {}
    if name == "lookup_table_3d":
        kwargs = {"n_speed": 3, "n_target": 3, "n_heading": 3}
    agent = agents.make(name, **kwargs)
    agent.save(tmp_path / "a")
    agents.load(tmp_path / "a")  # as saved: inside the bounds
    table = np.load(tmp_path / "a" / "table.npy")
    table[entry] = 10.0  # rad
    np.save(tmp_path / "a" / "table.npy", table)
    _edit_metadata(tmp_path / "a", lambda meta: None)
    with pytest.raises(agents.AgentFileError, match="outside the config's action bounds"):
        agents.load(tmp_path / "a")


# -- no surprises ----------------------------------------------------------------------------


@pytest.mark.parametrize("env_id", SLIP_ENVS)
def test_step_after_the_episode_ended_is_refused(env_id):
    env = gym.make(env_id)
    start = {"apex_speed": float(env.unwrapped.config.speed_min)}
    env.reset(seed=0, options=start)
    _, _, terminated, _, info = env.step(env.action_space.low)  # goes backward
    assert terminated, info["status"]
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(env.action_space.low)
    env.reset(seed=0, options=start)
    assert env.step(env.action_space.high)[2] is False  # a new episode steps again


def test_reset_mask_before_the_first_reset_is_refused():
    env = gym.make_vec("slip_gym/SlipReturnMap-v0", 3, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=r"never reset.*\[1, 2\]|\[1, 2\].*never reset"):
        env.reset(seed=0, options={"reset_mask": np.array([True, False, False])})
    obs, _ = env.reset(seed=0)
    obs, _ = env.reset(options={"reset_mask": np.array([True, False, False])})
    assert np.all(np.isfinite(obs))


@pytest.mark.parametrize("mode", ["hop", "stand"])
def test_run_humanoid_refuses_an_agent_in_a_mode_without_one(mode, capsys):
    assert main(["run-humanoid", "--mode", mode, "--agent", "deadbeat"]) == 2
    err = capsys.readouterr().err
    assert "--agent" in err and f"--mode {mode}" in err


def test_a_symlinked_out_stays_a_link(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real, target_is_directory=True)
    for _ in range(2):  # a new folder, then the agent saved there before
        assert main(["train", "deadbeat", "--out", str(link)]) == 0
        assert link.is_symlink() and os.readlink(link) == str(real)
        assert (real / METADATA_FILE).is_file()
    assert agents.load(link).kind == "deadbeat"


def test_the_dashboard_says_when_a_folder_holds_no_runs(tmp_path, monkeypatch, capsys):
    import slip_gym.commands.dashboard as dashboard

    def fake_execv(path, argv):
        raise SystemExit(0)

    monkeypatch.setattr(dashboard.os, "execv", fake_execv)
    with pytest.raises(SystemExit):
        main(["dashboard", str(tmp_path)])
    assert "no runs" in capsys.readouterr().err
    run = tmp_path / "tensorboard" / "run"
    run.mkdir(parents=True)
    (run / "events.out.tfevents.1.host").write_bytes(b"")
    with pytest.raises(SystemExit):
        main(["dashboard", str(tmp_path)])
    assert "no runs" not in capsys.readouterr().err


def test_agent_json_is_standard_json_and_reads_back_non_finite_numbers(tmp_path):
    agent = agents.make("deadbeat")
    agent.info.update(best=math.inf, worst=-math.inf, missing=math.nan,
                      errors=[1.5, np.float64(np.inf)], note="Inf")
    agent.save(tmp_path / "a")

    def refuse(constant: str) -> None:
        raise ValueError(f"not standard JSON: {constant}")

    meta = json.loads((tmp_path / "a" / METADATA_FILE).read_text(), parse_constant=refuse)
    assert meta["info"]["best"] == "Infinity" and meta["info"]["missing"] == "NaN"
    info = agents.load(tmp_path / "a").info
    assert info["best"] == math.inf and info["worst"] == -math.inf
    assert math.isnan(info["missing"]) and info["errors"] == [1.5, math.inf]
    assert info["note"] == "Inf"


def test_a_compare_with_observation_noise_larger_than_the_speeds_runs(tmp_path):
    """Noise of 20 m/s makes the observed speed negative half the time: it is kept inside
    the observation space, so the agents (which answer NaN for a negative speed) always
    answer."""
    from slip_gym.compare import AgentSpec, CompareConfig, VariantSpec, run_compare

    cfg = CompareConfig(
        agents=(AgentSpec("deadbeat", "deadbeat"),),
        variants=(VariantSpec("noisy", obs_noise_std=20.0),), seeds=1, episodes=2,
        strides=6, backend="serial", workers=1, artifacts=str(tmp_path / "artifacts"),
        latency_queries=10, bootstrap_reps=10, tensorboard=False)
    result = run_compare(cfg, tmp_path / "out", progress=False)
    (per_seed,) = result.records[("deadbeat", "noisy")]  # one train seed
    for records in per_seed:
        assert records["angle"].size and np.all(np.isfinite(records["angle"]))
