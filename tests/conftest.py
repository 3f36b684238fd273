import base64
import json
import os
import pickle
import zipfile

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("MUJOCO_GL", "egl")


class _Payload:
    """Unpickling it creates a file: evidence that code from a zip ran."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _tamper_zip(src, dst, marker):
    """Copy the SB3 zip ``src`` to ``dst`` with a ``policy_class`` whose unpickling
    creates the file ``marker``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "data":
                meta = json.loads(data)
                meta["policy_class"] = {
                    ":type:": "<class 'abc.ABCMeta'>",
                    ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode(),
                }
                data = json.dumps(meta).encode()
            zout.writestr(item, data)


@pytest.fixture
def tamper_ppo_zip():
    """``tamper_ppo_zip(src, dst, marker)``: a PPO zip that runs code if unpickled."""
    return _tamper_zip


#: A PPO run that exercises training, checkpoints and saving in seconds.
TINY_PPO = dict(total_timesteps=128, n_envs=2, n_steps=64, batch_size=64, n_epochs=1,
                eval_freq=10_000, checkpoint_freq=64, eval_pairs=20, eval_episodes=0,
                net_arch=(8, 8))


@pytest.fixture(scope="session")
def ppo_dir(tmp_path_factory):
    """A saved PPO agent trained with :data:`TINY_PPO` (with its checkpoints); tests copy
    it before changing anything."""
    from slip_gym import agents

    out = tmp_path_factory.mktemp("ppo") / "agent"
    agent = agents.make("ppo", **TINY_PPO)
    agent.train(out, progress=False)
    agent.save(out)
    return out
