"""The Ray backend on a real cluster of two nodes on this machine (slow).

The cluster is started with the venv's ``ray start`` (a head node and a second node
joining it, one CPU each, in a temporary folder, on free ports) and each node's
``ray start --block`` is ended with SIGTERM, which stops that node's processes (a
plain ``ray stop`` would stop every Ray on the machine). On it: robot PPO training
through ``slip-gym train ppo --backend ray --address HEAD`` gives the weights of
``--backend subprocess``, the actors and the comparison's tasks land on both nodes, and
a small humanoid comparison on the cluster writes the process pool's ``summary.csv``.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from slip_gym import agents
from slip_gym.cli import main

pytestmark = pytest.mark.slow

RAY = Path(sys.executable).parent / "ray"
HUMANOID = "slip_gym/HumanoidRun-v2"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """``ray start ARGS --block`` in a session of its own (its processes, its group)."""
    with open(log, "wb") as out:
        return subprocess.Popen(
            [str(RAY), "start", *args, "--num-cpus", "1", "--node-ip-address", "127.0.0.1",
             "--dashboard-agent-listen-port", str(_free_port()), "--disable-usage-stats",
             "--block"],
            stdout=out, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(node: subprocess.Popen) -> None:
    """SIGTERM to the node's ``ray start --block`` (it stops the node's processes), then
    SIGKILL to whatever of its process group is left."""
    if node.poll() is None:
        node.terminate()
        try:
            node.wait(60)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(node.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    node.wait()


def _wait_for(condition, seconds: float, what: str, logs: list[Path]) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            text = "\n".join(p.read_text(errors="replace")[-2000:] for p in logs)
            raise RuntimeError(f"the test's Ray cluster: {what} within {seconds} s\n{text}")
        time.sleep(1.0)


def _listening(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=1.0).close()
        return True
    except OSError:
        return False


@pytest.fixture(scope="module")
def cluster():
    """The head node's address (``127.0.0.1:PORT``) of a two-node cluster, 1 CPU each."""
    ray = pytest.importorskip("ray", reason="the Ray backend needs the optional extra: "
                              "pip install 'slip-gym[ray]'")
    if not RAY.is_file():
        pytest.skip(f"no ray executable beside {sys.executable}")
    temp = Path(tempfile.mkdtemp(prefix="rt", dir="/tmp"))  # Ray's socket paths are short
    port = _free_port()
    address = f"127.0.0.1:{port}"
    logs = [temp / "head.log", temp / "node.log"]
    nodes = [_start(["--head", "--port", str(port), "--temp-dir", str(temp / "ray"),
                     "--include-dashboard=false",
                     "--ray-client-server-port", str(_free_port())], logs[0])]
    try:
        _wait_for(lambda: _listening(port), 90, "the head node listens", logs)
        nodes.append(_start(["--address", address, "--temp-dir", str(temp / "ray")], logs[1]))
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
        try:
            _wait_for(lambda: ray.cluster_resources().get("CPU", 0) == 2 and
                      sum(n["Alive"] for n in ray.nodes()) == 2, 90, "two nodes", logs)
        finally:
            ray.shutdown()
        yield address
    finally:
        for node in reversed(nodes):
            _stop(node)
        subprocess.run(["rm", "-rf", str(temp)], check=False)


def _train(out: Path, config: Path, *backend: str):
    rc = main(["train", "ppo", "--env", HUMANOID, "--config", str(config), "--workers", "2",
               *backend, "--total-steps", "64", "--eval-pairs", "100", "--quiet",
               "--out", str(out)])
    assert rc == 0
    return agents.load(out)


def test_robot_ppo_trains_on_the_cluster_to_the_subprocess_weights(cluster, tmp_path):
    config = tmp_path / "ppo_robot_tiny.yaml"  # one rollout of 32 strides x 2 envs
    config.write_text(yaml.safe_dump({
        "n_steps": 32, "batch_size": 32, "n_epochs": 2, "learning_rate": 1.0e-4,
        "log_std_init": -2.0, "eval_episodes": 0, "eval_pairs": 100, "eval_freq": 10**6,
        "checkpoint_freq": 10**6}))
    on_ray = _train(tmp_path / "ray", config, "--backend", "ray", "--address", cluster)
    assert (on_ray.config.env_id, on_ray.config.vec_env, on_ray.config.n_envs) == \
        (HUMANOID, "ray", 2)
    assert on_ray.info["training"]["robot_strides"]["strides"] == 64
    local = _train(tmp_path / "subprocess", config, "--backend", "subprocess")
    assert local.config.vec_env == "subproc"
    mine, theirs = on_ray._model().policy.state_dict(), local._model().policy.state_dict()
    assert mine.keys() == theirs.keys()
    assert all((mine[k] == theirs[k]).all() for k in mine)


def test_actors_and_jobs_spread_over_both_nodes(cluster):
    import ray

    from slip_gym.agents.ray_backend import RayVecEnv, connect
    from slip_gym.compare.executor import RayExecutor

    # defined here, so that they travel by value (the workers cannot import this module)
    def node_id(seconds: float) -> str:
        time.sleep(seconds)  # both tasks hold their CPU at once
        return ray.get_runtime_context().get_node_id()

    def template_env():
        import gymnasium as gym

        import slip_gym  # noqa: F401  (registers the environments)

        return gym.make("slip_gym/SlipReturnMap-v0")

    with RayExecutor(cluster) as executor:
        assert len(set(executor.map(node_id, [2.0, 2.0]))) == 2
    assert not ray.is_initialized()
    assert connect(cluster)
    try:
        env = RayVecEnv([template_env] * 2)
        try:
            assert env.slices == [(0, 1), (1, 2)] and len(set(env.nodes())) == 2
            assert env.reset().shape == (2, 2)
        finally:
            env.close()
    finally:
        ray.shutdown()


def test_humanoid_comparison_on_the_cluster_writes_the_process_pools_summary(cluster,
                                                                             tmp_path):
    preset = yaml.safe_load((Path(__file__).resolve().parents[1] / "configs" / "compare" /
                             "humanoid.yaml").read_text())
    preset |= {"agents": {"deadbeat": {}, "raibert": {}}, "seeds": 2, "episodes": 1,
               "strides": 4, "target_hold": 2, "latency_queries": 50, "bootstrap_reps": 50,
               "tensorboard": False}
    summaries = []
    for backend in (["--backend", "process"], ["--backend", "ray", "--address", cluster]):
        name = backend[1]
        config = tmp_path / f"humanoid_tiny_{name}.yaml"
        config.write_text(yaml.safe_dump({**preset, "artifacts": str(tmp_path / name / "a")}))
        out = tmp_path / name / "results"
        assert main(["compare", "--config", str(config), *backend, "--out", str(out),
                     "--quiet"]) == 0
        summaries.append((out / "summary.csv").read_bytes())
        assert yaml.safe_load((out / "config.yaml").read_text())["backend"] == name
    process, on_ray = summaries
    assert on_ray == process
    assert process.decode().count("\n") == 3  # the header and one row per agent
